"""Dask backends: ``dask-local:N`` (a :class:`distributed.LocalCluster` on 127.0.0.1) and an
existing cluster (``tcp://HOST:PORT`` or a scheduler file).

Tasks are submitted with unique keys and ``pure=False``: Dask never merges two tasks because
their arguments hash alike, and a task is never served from an earlier result. Each task runs
through :func:`hexaload.execution.worker.run_task`, which checks the worker's package versions
against the client's (a worker that joins later is checked too). A worker that dies while
running a task is replaced by Dask (a LocalCluster's nanny starts it again) and the scheduler
runs the task elsewhere; after ``distributed.scheduler.allowed-failures`` deaths it gives up and
:class:`~hexaload.execution.spec.TaskFailed` names the task.

Dask is optional: ``pip install "hexaload[cluster]"``.
"""

from __future__ import annotations

import contextlib
import logging
import os
import uuid
import warnings
from collections.abc import Callable, Sequence
from typing import Any

from hexaload.execution import worker
from hexaload.execution.spec import SchedulerError, SchedulerSpec, TaskFailed, available_cpus
from hexaload.execution.worker import package_versions, run_task

__all__ = ["CONNECT_TIMEOUT", "DaskPool", "require_dask"]

#: Seconds to wait for an existing cluster's scheduler to answer (``HEXALOAD_CONNECT_TIMEOUT``
#: overrides it).
CONNECT_TIMEOUT = 15.0
#: Seconds to wait for a LocalCluster's workers to come up.
START_TIMEOUT = 120.0


def require_dask(spec: str):
    """Import ``distributed`` or raise a :class:`SchedulerError` naming the extra to install."""
    try:
        import distributed
    except ImportError:
        raise SchedulerError(
            "scheduler",
            f"scheduler {spec} needs Dask, which is not installed; install the extra: pip install \"hexaload[cluster]\" "
            "(or use scheduler local:N)",
        ) from None
    return distributed


def _safe(name: str) -> str:
    return "".join(c if c.isalnum() or c in "-_." else "-" for c in name)[:80]


class DaskPool:
    """A Dask client (and, for ``dask-local``, its cluster) that maps hexaload tasks.

    Parameters
    ----------
    spec : SchedulerSpec
        ``dask-local`` or ``dask``.
    dashboard : bool
        ``dask-local``: serve the dashboard on 127.0.0.1 (a free port); off by default.
    """

    def __init__(self, spec: SchedulerSpec, *, dashboard: bool = False) -> None:
        distributed = require_dask(str(spec))
        self.spec = spec
        self.dashboard = bool(dashboard)
        self.cluster = None
        self.client = None
        self.owned = spec.kind == "dask-local"
        try:
            if spec.kind == "dask-local":
                cpus = available_cpus()
                n = int(spec.workers or 1)
                if n > cpus:
                    warnings.warn(
                        f"scheduler dask-local:{n} asks for more workers than the {cpus} CPUs available; using {cpus}",
                        RuntimeWarning,
                        stacklevel=4,
                    )
                    n = cpus
                # Dask's scheduler always serves HTTP (health and metrics routes): on 127.0.0.1, a
                # free port, and without the dashboard's pages unless asked
                self.cluster = distributed.LocalCluster(
                    n_workers=n,
                    threads_per_worker=1,
                    processes=True,
                    host="127.0.0.1",
                    dashboard_address="127.0.0.1:0",
                    worker_dashboard_address="127.0.0.1:0",
                    scheduler_kwargs={"dashboard": bool(dashboard)},
                    silence_logs=logging.ERROR,
                )
                self.client = distributed.Client(self.cluster, set_as_default=False)
                self.client.wait_for_workers(n, timeout=START_TIMEOUT)
            else:
                timeout = float(os.environ.get("HEXALOAD_CONNECT_TIMEOUT", CONNECT_TIMEOUT))
                kwargs: dict[str, Any] = {"timeout": timeout, "set_as_default": False}
                if spec.scheduler_file is not None:
                    kwargs["scheduler_file"] = str(spec.scheduler_file)
                    where = f"the scheduler of {spec.scheduler_file}"
                else:
                    kwargs["address"] = spec.address
                    where = spec.address
                try:
                    self.client = distributed.Client(**kwargs)
                except (OSError, TimeoutError) as exc:
                    param = "scheduler_file" if spec.scheduler_file is not None else "scheduler"
                    raise SchedulerError(
                        param,
                        f"{param}: cannot reach the Dask scheduler at {where} within {timeout:g} s ({exc}); "
                        "start one with `dask scheduler` and `dask worker`, or use scheduler local:N or dask-local:N",
                    ) from None
            from hexaload.execution._dask_plugin import HexaloadWorkerPlugin

            self.client.register_plugin(HexaloadWorkerPlugin(die_with_parent=self.owned))
            self._check_versions()
        except BaseException:
            self.close()
            raise
        self.versions = package_versions()

    # ------------------------------------------------------------------ information
    def _check_versions(self) -> None:
        try:
            self.client.get_versions(check=True)
        except ValueError as exc:
            raise SchedulerError("scheduler", f"scheduler {self.spec}: Dask's version check failed: {exc}") from None
        ours = package_versions()
        theirs = self.client.run(worker.package_versions)
        for addr, v in sorted(theirs.items()):
            diff = [f"{k} {v.get(k)} on the worker, {ours[k]} here" for k in ours if v.get(k) != ours[k]]
            if diff:
                raise SchedulerError(
                    "scheduler",
                    f"scheduler {self.spec}: worker {addr} runs other versions than this client ({'; '.join(diff)}); "
                    "install the same versions of hexaload and its dependencies on every worker",
                )

    @property
    def workers(self) -> int:
        """Worker threads in the cluster now (1 when none has joined yet)."""
        try:
            return max(1, sum(self.client.nthreads().values()))
        except Exception:  # noqa: BLE001 - a client in trouble: the value only sizes chunks
            return 1

    def worker_pids(self) -> list[int]:
        """Process ids of the workers (by address order)."""
        return [pid for _addr, pid in sorted(self.client.run(os.getpid).items())]

    def dashboard_link(self) -> str | None:
        """The dashboard's address, if one is served."""
        if self.cluster is None or not self.dashboard:
            return None
        port = (self.cluster.scheduler_info.get("services") or {}).get("dashboard")
        return None if port is None else f"http://127.0.0.1:{port}/status"

    # ------------------------------------------------------------------ mapping
    def map(
        self,
        fn: Callable[[Any], Any],
        tasks: Sequence[Any],
        *,
        names: Sequence[str],
        on_result: Callable[[int, Any], None],
    ) -> None:
        """Run ``fn`` on every task on the cluster; ``on_result(index, result)`` as they finish."""
        distributed = require_dask(str(self.spec))
        token = uuid.uuid4().hex[:12]
        futures = [
            self.client.submit(run_task, fn, t, self.versions, key=f"hexaload-{_safe(names[i])}-{token}-{i}", pure=False)
            for i, t in enumerate(tasks)
        ]
        index = {f.key: i for i, f in enumerate(futures)}
        try:
            for fut in distributed.as_completed(futures, loop=self.client.loop):
                i = index[fut.key]
                try:
                    result = fut.result()
                except distributed.KilledWorker as exc:
                    raise TaskFailed(
                        f"task {names[i]!r}: the workers running it died too often ({exc}); "
                        "the tasks finished before it are kept"
                    ) from None
                except Exception as exc:
                    with contextlib.suppress(Exception):
                        exc.add_note(f"(in hexaload task {names[i]!r})")
                    raise
                on_result(i, result)
                fut.release()
        except BaseException:
            with contextlib.suppress(Exception):
                self.client.cancel(futures)
            raise

    def close(self) -> None:
        """Close the client (and the LocalCluster this pool started)."""
        client, self.client = self.client, None
        cluster, self.cluster = self.cluster, None
        if client is not None:
            with contextlib.suppress(Exception):
                client.close()
        if cluster is not None:
            with contextlib.suppress(Exception):
                cluster.close()
