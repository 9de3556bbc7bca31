"""The Dask worker plugin that prepares every worker for hexaload tasks (imported only with Dask)."""

from __future__ import annotations

from distributed.diagnostics.plugin import WorkerPlugin

from hexaload.execution.worker import setup_worker

__all__ = ["HexaloadWorkerPlugin"]


class HexaloadWorkerPlugin(WorkerPlugin):
    """Runs :func:`hexaload.execution.worker.setup_worker` on every worker, also on workers
    that join (or are restarted) later.

    Parameters
    ----------
    die_with_parent : bool
        Watch the worker's parent process (a LocalCluster's workers, whose parent is the
        client process); not for an existing cluster's workers.
    """

    idempotent = True
    name = "hexaload-worker-setup"

    def __init__(self, die_with_parent: bool = False) -> None:
        self.die_with_parent = die_with_parent

    def setup(self, worker) -> None:
        # Dask's own pipe from the nanny already ends a LocalCluster worker whose parent died;
        # the watch adds the re-parenting check (no PDEATHSIG: Dask starts workers from a
        # helper thread whose end is not the parent's)
        setup_worker(die_with_parent=self.die_with_parent, pdeathsig=False)
