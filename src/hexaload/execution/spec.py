"""Scheduler specifications: the text a user gives (``local:2``, ``dask-local:4``,
``tcp://HOST:PORT``, a scheduler file) parsed into a :class:`SchedulerSpec`; the layer's two
errors and the CPUs a specification's workers may use.

Every bad specification raises :class:`SchedulerError` (a ``ValueError``) whose message names
the parameter (``scheduler`` or ``scheduler_file``), the allowed forms and the value given. A
task whose workers keep dying raises :class:`TaskFailed`. The backends (``local``, ``cluster``)
import these from here, and :mod:`~hexaload.execution.scheduler` imports the backends, so the
modules of the layer import each other in one direction only.
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass
from pathlib import Path

__all__ = ["ALLOWED_FORMS", "SchedulerError", "SchedulerSpec", "TaskFailed", "available_cpus", "parse_scheduler"]

#: The forms a scheduler specification may take (for messages and help texts).
ALLOWED_FORMS = "local:N (a process pool), dask-local:N (a Dask LocalCluster) or tcp://HOST:PORT (a Dask scheduler)"

#: Kinds of :class:`SchedulerSpec`.
KINDS = ("local", "dask-local", "dask")

_LOCAL = re.compile(r"^(local|dask-local):(\d+)$")
_TCP = re.compile(r"^tcp://(\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9_.-]+):(\d+)$")


class SchedulerError(ValueError):
    """A bad scheduler argument or an unusable scheduler; ``parameter`` names the argument.

    Attributes
    ----------
    parameter : str
        ``"scheduler"``, ``"scheduler_file"`` or ``"jobs"`` (the Python names; the command line
        shows its flags).
    """

    def __init__(self, parameter: str, message: str) -> None:
        super().__init__(message)
        self.parameter = parameter


class TaskFailed(RuntimeError):
    """A task could not be finished: the worker processes running it kept dying."""


def available_cpus() -> int:
    """CPUs this process may run on (its affinity mask where the platform has one)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):  # macOS, Windows
        return max(1, os.cpu_count() or 1)


@dataclass(frozen=True)
class SchedulerSpec:
    """Where tasks run.

    Attributes
    ----------
    kind : {"local", "dask-local", "dask"}
        ``local``: a pool of worker processes on this machine (``local:1``: in this process);
        ``dask-local``: a :class:`distributed.LocalCluster` on 127.0.0.1; ``dask``: an existing
        Dask cluster, reached by ``address`` or ``scheduler_file``.
    workers : int or None
        Worker processes of ``local`` and ``dask-local`` (None for an existing cluster).
    address : str or None
        ``tcp://HOST:PORT`` of an existing cluster's scheduler.
    scheduler_file : pathlib.Path or None
        The JSON file a ``dask scheduler --scheduler-file FILE`` wrote.
    """

    kind: str
    workers: int | None = None
    address: str | None = None
    scheduler_file: Path | None = None

    def __str__(self) -> str:
        if self.kind in ("local", "dask-local"):
            return f"{self.kind}:{self.workers}"
        return self.address if self.address is not None else f"scheduler file {self.scheduler_file}"

    @property
    def is_dask(self) -> bool:
        """The tasks go to Dask (a LocalCluster or an existing cluster)."""
        return self.kind != "local"

    @property
    def is_serial(self) -> bool:
        """``local:1``: every task in this process, one after another."""
        return self.kind == "local" and self.workers == 1


def _bad(value: object) -> SchedulerError:
    return SchedulerError("scheduler", f"scheduler must be {ALLOWED_FORMS}, got {value!r}")


def parse_scheduler(
    scheduler: str | SchedulerSpec | None = None, *, scheduler_file: str | Path | None = None, jobs: int | None = None
) -> SchedulerSpec:
    """The :class:`SchedulerSpec` of a user's arguments.

    Parameters
    ----------
    scheduler : str or SchedulerSpec, optional
        ``local:N``, ``dask-local:N`` (N >= 1) or ``tcp://HOST:PORT``.
    scheduler_file : path, optional
        A Dask scheduler file (instead of ``scheduler``).
    jobs : int, optional
        The older ``jobs=N``: the same as ``local:N``. Used when neither of the others is given.

    Returns
    -------
    SchedulerSpec

    Raises
    ------
    SchedulerError
        A malformed specification, both ``scheduler`` and ``scheduler_file``, a missing
        scheduler file, or a ``jobs`` that is not a positive integer.
    """
    if isinstance(scheduler, SchedulerSpec):
        if scheduler_file is not None:
            raise SchedulerError("scheduler_file", "give either scheduler or scheduler_file, not both")
        return scheduler
    if scheduler_file is not None:
        if scheduler is not None:
            raise SchedulerError("scheduler_file", "give either scheduler or scheduler_file, not both")
        path = Path(scheduler_file)
        if not path.is_file():
            raise SchedulerError(
                "scheduler_file",
                f"scheduler_file must be the JSON file written by `dask scheduler --scheduler-file FILE`, "
                f"got {str(path)!r} (no such file)",
            )
        return SchedulerSpec("dask", scheduler_file=path)
    if scheduler is None:
        if jobs is None:
            return SchedulerSpec("local", workers=1)
        if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
            raise SchedulerError("jobs", f"jobs must be an integer >= 1, got {jobs!r}")
        return SchedulerSpec("local", workers=int(jobs))
    if not isinstance(scheduler, str):
        raise _bad(scheduler)
    text = scheduler.strip()
    m = _LOCAL.match(text)
    if m:
        n = int(m.group(2))
        if n < 1:
            raise _bad(scheduler)
        return SchedulerSpec(m.group(1), workers=n)
    m = _TCP.match(text)
    if m:
        port = int(m.group(2))
        if not 1 <= port <= 65535:
            raise SchedulerError("scheduler", f"scheduler port must lie in [1, 65535], got {port} (in {scheduler!r})")
        return SchedulerSpec("dask", address=text)
    raise _bad(scheduler)
