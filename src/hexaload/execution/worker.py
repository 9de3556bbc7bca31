"""What every worker process does before its first task, and the wrapper around each task.

A worker (a process of a ``local:N`` pool or a Dask worker)

* limits BLAS and OpenMP to one thread (:mod:`threadpoolctl`): the hot paths are many small
  matrix operations, and a worker is one of several on the machine;
* marks itself as a worker (:func:`in_worker`), so a task that would map further tasks runs them
  in-process: workers never start pools of their own;
* ignores Ctrl-C (SIGINT goes to the whole foreground process group; the parent handles it and
  ends the workers), except on an existing Dask cluster, whose workers keep their own handling;
* dies with its parent (:func:`watch_parent`).

Dying with the parent, per platform: on Linux ``prctl(PR_SET_PDEATHSIG, SIGKILL)`` makes the
kernel kill the worker the moment its parent dies, however it died (SIGKILL included). On every
platform a daemon thread also watches the parent: on POSIX it polls every
:data:`PARENT_POLL_SECONDS` whether the worker has been re-parented or the process that
started the pool is gone (on Linux also: a zombie, killed but not yet reaped; macOS has no
PDEATHSIG, so there a worker outlives a killed parent by at most that interval, once the
parent's own parent has reaped it); on Windows it waits on the parent's process handle, which
multiprocessing opens for every spawned child.
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys
import threading
import time
from typing import Any

__all__ = [
    "PARENT_POLL_SECONDS",
    "VersionMismatch",
    "in_worker",
    "package_versions",
    "run_task",
    "setup_worker",
    "watch_parent",
]

#: How often the parent watch looks at the parent (POSIX), seconds.
PARENT_POLL_SECONDS = 0.5

#: The packages whose versions must match between the client and the workers.
VERSION_PACKAGES = ("hexaload", "numpy", "scipy", "pymoo")

_STATE: dict[str, Any] = {"worker": False, "setup": False}


def in_worker() -> bool:
    """True inside a hexaload worker process (a task there maps its own tasks in-process)."""
    return bool(_STATE["worker"])


def package_versions() -> dict[str, str]:
    """Versions of :data:`VERSION_PACKAGES` and Python in this process."""
    from importlib.metadata import PackageNotFoundError, version

    out = {"python": ".".join(map(str, sys.version_info[:3]))}
    for name in VERSION_PACKAGES:
        try:
            out[name] = version(name)
        except PackageNotFoundError:  # pragma: no cover - a broken install
            out[name] = "missing"
    return out


class VersionMismatch(RuntimeError):
    """A worker runs other versions of the packages than the client that sent it a task."""


def _limit_threads() -> None:
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "VECLIB_MAXIMUM_THREADS"):
        os.environ[var] = "1"
    from threadpoolctl import threadpool_limits

    threadpool_limits(1)


def _set_pdeathsig() -> bool:
    """Linux: SIGKILL this process when its parent dies. False where unavailable."""
    if not sys.platform.startswith("linux"):
        return False
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        PR_SET_PDEATHSIG = 1
        return libc.prctl(PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0) == 0
    except (OSError, AttributeError):
        return False


def _pid_alive(pid: int) -> bool:
    """Whether ``pid`` runs (a zombie, dead but not yet reaped by its parent, does not)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # alive, another user's
        return True
    try:  # Linux: a killed process stays a zombie until its parent waits for it
        with open(f"/proc/{pid}/stat", "rb") as fh:
            stat = fh.read()
        return stat[stat.rindex(b")") + 2 : stat.rindex(b")") + 3] not in (b"Z", b"X")
    except (OSError, ValueError):
        return True


def watch_parent(owner_pid: int | None = None, *, poll: float = PARENT_POLL_SECONDS, pdeathsig: bool = True) -> None:
    """Make this process die with its parent (see the module docstring).

    Parameters
    ----------
    owner_pid : int, optional
        The process that started the pool (with the forkserver start method the direct parent
        is the fork server; the owner is the process the pool belongs to). Default: the parent.
    poll : float
        Seconds between two looks at the parent (POSIX).
    pdeathsig : bool
        Also ask Linux for ``PR_SET_PDEATHSIG`` (the signal follows the death of the parent
        *thread* that started this process, so only for pools whose workers are started by a
        thread that lives as long as the pool: the fork server, the pool's owner thread).
    """
    parent = os.getppid()
    owner = parent if owner_pid is None else int(owner_pid)
    if pdeathsig:
        _set_pdeathsig()
    if os.name == "nt":  # pragma: no cover - Windows
        import multiprocessing
        from multiprocessing.connection import wait

        proc = multiprocessing.parent_process()
        if proc is None or proc.sentinel is None:
            return

        def _wait_nt() -> None:
            wait([proc.sentinel])
            os._exit(1)

        threading.Thread(target=_wait_nt, name="hexaload-parent-watch", daemon=True).start()
        return
    if os.getppid() != parent or not _pid_alive(owner):  # the parent died before the watch was set
        os._exit(1)

    def _poll() -> None:
        while True:
            time.sleep(poll)
            if os.getppid() != parent or not _pid_alive(owner):
                os._exit(1)

    threading.Thread(target=_poll, name="hexaload-parent-watch", daemon=True).start()


def setup_worker(owner_pid: int | None = None, *, die_with_parent: bool = True, pdeathsig: bool = True) -> None:
    """Prepare this process to run hexaload tasks (idempotent; see the module docstring).

    Parameters
    ----------
    owner_pid : int, optional
        See :func:`watch_parent`.
    die_with_parent : bool
        Watch the parent (local pools and LocalCluster workers; not the workers of an existing
        cluster, whose lifetime their own ``dask worker`` process manages).
    pdeathsig : bool
        See :func:`watch_parent`.
    """
    _STATE["worker"] = True
    if _STATE["setup"]:
        return
    _STATE["setup"] = True
    if die_with_parent:  # our own workers; an existing cluster's keep their Ctrl-C
        with contextlib.suppress(ValueError, OSError):  # not the main thread
            signal.signal(signal.SIGINT, signal.SIG_IGN)
    _limit_threads()
    if die_with_parent:
        watch_parent(owner_pid, pdeathsig=pdeathsig)


def run_task(fn, task, versions: dict[str, str] | None = None):
    """``fn(task)`` on a worker: after checking the worker's versions against the client's.

    Raises
    ------
    VersionMismatch
        ``versions`` (the client's) differ from this worker's.
    """
    if versions is not None:
        mine = package_versions()
        diff = {k: (v, mine.get(k)) for k, v in versions.items() if mine.get(k) != v}
        if diff:
            detail = ", ".join(f"{k} {theirs} here, {ours} on the client" for k, (ours, theirs) in diff.items())
            raise VersionMismatch(
                f"worker pid {os.getpid()} runs other package versions than the client ({detail}); "
                "install the same versions of hexaload and its dependencies on the workers"
            )
    setup_worker(die_with_parent=False)
    return fn(task)
