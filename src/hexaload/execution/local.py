"""``local:N``: a warm pool of N worker processes on this machine.

Each worker is its own single-process :class:`concurrent.futures.ProcessPoolExecutor` (a
*slot*); the pool hands the next task to whichever slot is free, one task at a time. So a worker
that dies (killed, out of memory, a crash in a C extension) loses only the task it was running:
its slot is started again and that task is retried (up to ``retries`` times, then
:class:`~hexaload.execution.spec.TaskFailed` names it); the other workers go on. The
workers stay up between calls (a warm pool: a whole run or study starts each worker once) until
the pool is closed.

Start method: ``forkserver`` on Linux (a clean server process forks the workers: they inherit
neither the parent's threads nor its open files, so a lock the parent holds is never held by a
worker), ``spawn`` elsewhere (macOS, Windows); ``HEXALOAD_START_METHOD`` or ``start_method=``
chooses another. The fork server preloads NumPy and the model, so a worker starts in tens of
milliseconds.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
import signal
import sys
import threading
import warnings
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from typing import Any

from hexaload.execution.spec import SchedulerError, TaskFailed, available_cpus
from hexaload.execution.worker import setup_worker

__all__ = ["DEFAULT_RETRIES", "LocalPool", "available_cpus", "default_start_method"]

#: How often a task whose worker died is run again before the map fails.
DEFAULT_RETRIES = 2
#: Modules the fork server imports once, so that forked workers start warm (the last one loads
#: the compiled index kernel, see :mod:`hexaload.model._warm_kernel`).
FORKSERVER_PRELOAD = ("hexaload.execution._forkserver_init", "numpy", "hexaload.model.evaluate",
                      "hexaload.model._warm_kernel")


def default_start_method() -> str:
    """``HEXALOAD_START_METHOD`` if set, else ``forkserver`` on Linux and ``spawn`` elsewhere."""
    env = os.environ.get("HEXALOAD_START_METHOD")
    if env:
        return env
    return "forkserver" if sys.platform.startswith("linux") else "spawn"


def _context(start_method: str):
    methods = multiprocessing.get_all_start_methods()
    if start_method not in methods:
        raise SchedulerError(
            "scheduler", f"start method must be one of {', '.join(methods)} on this platform, got {start_method!r}"
        )
    ctx = multiprocessing.get_context(start_method)
    if start_method == "forkserver":
        ctx.set_forkserver_preload(list(FORKSERVER_PRELOAD))
    return ctx


@contextlib.contextmanager
def _interrupts_deferred():
    """Hold SIGINT and SIGTERM back while a worker is being started (main thread only).

    A signal that arrived between the start of a worker process and its registration with the
    executor would leave a worker that nobody ends: it would still be reading its start-up data
    from the parent after the parent had gone (and print the traceback of that failure). While
    the block runs, the Python handlers are replaced by one that notes the signal; afterwards the
    original handlers are back and a noted signal is handed to its handler (which raises, e.g.
    ``KeyboardInterrupt``) or, for the default action, sent again. Masking the signal with
    ``pthread_sigmask`` would not do: another thread of the process would take it.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    noted: list[int] = []
    previous: dict[int, Any] = {}
    for name in ("SIGINT", "SIGTERM"):
        if hasattr(signal, name):
            signum = getattr(signal, name)
            with contextlib.suppress(ValueError, OSError):
                previous[signum] = signal.signal(signum, lambda s, _frame: noted.append(s))
    try:
        yield
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)
        for signum in dict.fromkeys(noted):
            handler = previous.get(signum)
            if callable(handler):
                handler(signum, None)
            elif handler != signal.SIG_IGN:  # the default action, now that the worker is known
                os.kill(os.getpid(), signum)


def _init_worker(owner: int, pdeathsig: bool) -> None:
    setup_worker(owner, die_with_parent=True, pdeathsig=pdeathsig)


class _Slot:
    """One worker process: a single-process executor, started on first use."""

    def __init__(self, ctx, owner: int) -> None:
        self._ctx = ctx
        self._owner = owner
        self.executor: ProcessPoolExecutor | None = None
        self._procs: list = []

    def submit(self, fn, task) -> Future:
        with _interrupts_deferred():
            return self._submit(fn, task)

    def _submit(self, fn, task) -> Future:
        if self.executor is not None and getattr(self.executor, "_broken", False):
            self.kill()  # its idle worker died since the last task: start a new one
        if self.executor is None:
            # PDEATHSIG follows the thread that forks the worker: the fork server's main thread,
            # or (spawn, fork) this thread, which must then live as long as the pool
            pdeathsig = self._ctx.get_start_method() == "forkserver" or threading.current_thread() is threading.main_thread()
            self.executor = ProcessPoolExecutor(
                max_workers=1, mp_context=self._ctx, initializer=_init_worker, initargs=(self._owner, pdeathsig)
            )
        try:
            fut = self.executor.submit(fn, task)
        except BrokenProcessPool:  # the worker died between the check and the submission
            self.kill()
            return self._submit(fn, task)
        self._procs = list((getattr(self.executor, "_processes", None) or {}).values())
        return fut

    def pids(self) -> list[int]:
        procs = getattr(self.executor, "_processes", None) or {}
        return [p.pid for p in list(procs.values()) if p.pid is not None and p.is_alive()]

    def exitcodes(self) -> list[int | None]:
        """Exit codes of this slot's worker processes (after a death: waits a moment for them).

        A forked worker's status comes from the fork server through a pipe that can be read
        once; the executor's manager thread reads it when it winds a broken pool down, and a
        second reader at the same moment gets nothing (multiprocessing then reports 255). So the
        manager thread is let finish first, and the status it read is the one returned.
        """
        manager = getattr(self.executor, "_executor_manager_thread", None)
        if manager is not None and manager is not threading.current_thread():
            manager.join(2)
        out = []
        for p in self._procs:
            with contextlib.suppress(Exception):
                if p.exitcode is None:
                    p.join(2)
            out.append(p.exitcode)
        return out

    def kill(self) -> None:
        """End the worker at once (an interrupt, or a broken slot)."""
        ex, self.executor = self.executor, None
        if ex is None:
            return
        procs = list((getattr(ex, "_processes", None) or {}).values())
        for p in procs:
            with contextlib.suppress(Exception):
                p.kill()
        with contextlib.suppress(Exception):
            ex.shutdown(wait=False, cancel_futures=True)
        for p in procs:
            with contextlib.suppress(Exception):
                p.join(5)

    def close(self) -> None:
        ex, self.executor = self.executor, None
        if ex is not None:
            ex.shutdown(wait=True, cancel_futures=True)


class LocalPool:
    """A warm pool of worker processes (see the module docstring).

    Parameters
    ----------
    workers : int
        Worker processes wanted; more than the CPUs available warns and is capped at them.
    start_method : str, optional
        ``forkserver``, ``spawn`` or ``fork`` (default :func:`default_start_method`).
    retries : int
        Runs of a task whose worker died, after the first, before giving up.
    """

    def __init__(self, workers: int, *, start_method: str | None = None, retries: int = DEFAULT_RETRIES) -> None:
        cpus = available_cpus()
        if workers > cpus:
            warnings.warn(
                f"scheduler local:{workers} asks for more workers than the {cpus} CPUs available; using {cpus}",
                RuntimeWarning,
                stacklevel=3,
            )
        self.requested = workers
        self.workers = max(1, min(workers, cpus))
        self.start_method = start_method or default_start_method()
        self.retries = int(retries)
        self._ctx = _context(self.start_method)
        if self.start_method == "forkserver":
            # the fork server starts now and preloads while this process goes on; the first
            # worker is then forked at once
            from multiprocessing import forkserver

            forkserver.ensure_running()
        self._slots = [_Slot(self._ctx, os.getpid()) for _ in range(self.workers)]
        self._closed = False

    # ------------------------------------------------------------------ information
    def worker_pids(self) -> list[int]:
        """Process ids of the running workers."""
        return [pid for s in self._slots for pid in s.pids()]

    # ------------------------------------------------------------------ mapping
    def map(
        self,
        fn: Callable[[Any], Any],
        tasks: Sequence[Any],
        *,
        names: Sequence[str],
        on_result: Callable[[int, Any], None],
    ) -> None:
        """Run ``fn`` on every task; ``on_result(index, result)`` in completion order.

        An exception of a task (or of ``on_result``) ends the other workers' tasks and is raised.
        """
        if self._closed:
            raise RuntimeError("the pool is closed")
        n = len(tasks)
        queue = list(range(n))
        queue.reverse()  # pop() takes the first task
        attempts = [0] * n
        slots = self._slots[: max(1, min(self.workers, n))]
        running: dict[Future, tuple[int, _Slot]] = {}
        free = list(reversed(slots))
        submitting: _Slot | None = None  # a slot between its submission and its entry in running

        def refill() -> None:
            nonlocal submitting
            while queue and free:
                slot = submitting = free.pop()
                i = queue.pop()
                fut = slot.submit(fn, tasks[i])
                running[fut] = (i, slot)
                submitting = None

        try:
            while queue or running:
                refill()
                done, _ = wait(list(running), return_when=FIRST_COMPLETED)
                for fut in sorted(done, key=lambda f: running[f][0]):
                    i, slot = running.pop(fut)
                    exc = fut.exception()
                    if isinstance(exc, BrokenProcessPool):
                        codes = [c for c in slot.exitcodes() if c is not None]
                        slot.kill()
                        attempts[i] += 1
                        if attempts[i] > self.retries:
                            how = f" (exit code {codes[0]})" if codes else ""
                            hint = ""
                            if self.start_method != "fork" and codes and codes[0] == 1:
                                hint = (
                                    f"; if the worker failed while starting: the {self.start_method} start method "
                                    "imports the main module in every worker, so a script must guard its main code "
                                    "with `if __name__ == \"__main__\":`"
                                )
                            raise TaskFailed(
                                f"task {names[i]!r}: its worker process died{how} {attempts[i]} times; "
                                f"the tasks finished before it are kept{hint}"
                            ) from exc
                        queue.append(i)
                        free.append(slot)
                        continue
                    if exc is not None:
                        with contextlib.suppress(Exception):
                            exc.add_note(f"(in hexaload task {names[i]!r})")
                        raise exc
                    free.append(slot)
                    refill()  # the worker goes on while the result is recorded
                    on_result(i, fut.result())
        except BaseException:
            # a failed task, a failing callback or an interrupt: end the busy workers at once
            for _fut, (_i, slot) in running.items():
                slot.kill()
            if submitting is not None:
                submitting.kill()
            raise

    def close(self) -> None:
        """Stop the workers (they are idle between maps)."""
        self._closed = True
        for s in self._slots:
            with contextlib.suppress(Exception):
                s.close()

    def kill(self) -> None:
        """End every worker at once."""
        self._closed = True
        for s in self._slots:
            s.kill()
