"""The :class:`Scheduler`: one object that runs independent tasks in this process, in a warm
local pool or on a Dask cluster, and gives the results back in submission order.

Everything that evaluates many designs or makes many independent runs takes ``scheduler=`` (a
:class:`Scheduler` or a specification such as ``"local:2"``) beside the older ``jobs=N``
(the same as ``"local:N"``). A :class:`Scheduler` passed in is left open, so one pool serves a
whole run or study; a specification is opened for the call and closed after it. ``jobs=N``
with N > 1 uses a pool kept for the whole process (:func:`shared_pool`), so repeated calls
(one per generation of an optimisation) find it warm.

Results never depend on the scheduler: tasks are pure functions of their arguments (a task's
randomness comes from a seed in its arguments), results are gathered in submission order, and
inside a worker every nested map runs in-process.
"""

from __future__ import annotations

import atexit
import contextlib
import math
import threading
from collections.abc import Callable, Iterable, Iterator, Sequence
from pathlib import Path
from typing import Any, TypeVar

from hexaload.execution.spec import SchedulerError, SchedulerSpec, TaskFailed, available_cpus, parse_scheduler
from hexaload.execution.worker import in_worker

T = TypeVar("T")

__all__ = [
    "Scheduler",
    "TaskFailed",
    "balanced_chunks",
    "map_tasks",
    "resolve",
    "scheduler",
    "shared_pool",
    "shutdown_shared_pools",
]


class Scheduler:
    """Where tasks run; a context manager (closing it stops the workers it started).

    Parameters
    ----------
    spec : str or SchedulerSpec, optional
        ``"local:N"`` (default ``"local:1"``: in this process), ``"dask-local:N"`` or
        ``"tcp://HOST:PORT"``; see :func:`hexaload.execution.parse_scheduler`.
    scheduler_file : path, optional
        A Dask scheduler file instead of ``spec``.
    dashboard : bool
        ``dask-local``: serve Dask's dashboard on 127.0.0.1.
    start_method : str, optional
        ``local``: the multiprocessing start method (default ``forkserver`` on Linux, ``spawn``
        elsewhere; ``HEXALOAD_START_METHOD`` overrides it).
    retries : int
        ``local``: runs of a task whose worker died, after the first (Dask: the scheduler's
        ``allowed-failures``).

    Notes
    -----
    Workers are started on first use. The object is not thread-safe: map from one thread.
    """

    def __init__(
        self,
        spec: str | SchedulerSpec | None = None,
        *,
        scheduler_file: str | Path | None = None,
        dashboard: bool = False,
        start_method: str | None = None,
        retries: int | None = None,
    ) -> None:
        self.spec = parse_scheduler(spec, scheduler_file=scheduler_file)
        self.dashboard = bool(dashboard)
        self.start_method = start_method
        self.retries = retries
        self._backend = None
        self._closed = False
        if self.spec.kind == "dask-local" or self.spec.kind == "dask":
            from hexaload.execution.cluster import require_dask

            require_dask(str(self.spec))

    def __repr__(self) -> str:
        return f"Scheduler({str(self.spec)!r})"

    def __str__(self) -> str:
        return str(self.spec)

    def __enter__(self) -> Scheduler:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __getstate__(self):
        raise TypeError("a Scheduler cannot be sent to a worker (tasks never start pools of their own)")

    # ------------------------------------------------------------------ backends
    def _get_backend(self):
        if self._closed:
            raise RuntimeError(f"scheduler {self.spec} is closed")
        if self._backend is None:
            if self.spec.kind == "local":
                from hexaload.execution.local import DEFAULT_RETRIES, LocalPool

                retries = DEFAULT_RETRIES if self.retries is None else self.retries
                self._backend = LocalPool(int(self.spec.workers or 1), start_method=self.start_method, retries=retries)
            else:
                from hexaload.execution.cluster import DaskPool

                self._backend = DaskPool(self.spec, dashboard=self.dashboard)
        return self._backend

    def start(self) -> Scheduler:
        """Start the workers now (otherwise at the first map)."""
        if not self.serial:
            self._get_backend()
        return self

    @property
    def serial(self) -> bool:
        """Tasks run in this process (``local:1``, or inside a worker)."""
        return self.spec.is_serial or in_worker()

    @property
    def is_dask(self) -> bool:
        """Tasks go to Dask."""
        return self.spec.is_dask

    @property
    def workers(self) -> int:
        """How many tasks run at once (1 when serial; for a cluster, its worker threads now)."""
        if self.serial:
            return 1
        if self.spec.kind == "local":
            return max(1, min(int(self.spec.workers or 1), available_cpus()))
        return self._get_backend().workers

    def worker_pids(self) -> list[int]:
        """Process ids of the workers started so far (empty when serial)."""
        if self.serial or self._backend is None:
            return []
        return self._backend.worker_pids()

    def dashboard_link(self) -> str | None:
        """``dask-local`` with ``dashboard=True``: the dashboard's address."""
        backend = self._backend
        return backend.dashboard_link() if backend is not None and hasattr(backend, "dashboard_link") else None

    # ------------------------------------------------------------------ mapping
    def map(
        self,
        fn: Callable[[Any], T],
        tasks: Iterable[Any],
        *,
        on_done: Callable[[Any, T], None] | None = None,
        ordered: bool = True,
        names: Sequence[str] | None = None,
    ) -> list[T]:
        """``[fn(t) for t in tasks]``, in submission order, on this scheduler's workers.

        Parameters
        ----------
        fn : callable
            A module-level function (it is sent to the workers by reference).
        tasks : iterable
            Its arguments, one per task (sent to the workers: picklable, and small enough).
        on_done : callable, optional
            ``on_done(task, result)``, called in this process: in task order when
            ``ordered`` (a result waits for the ones before it), else as the tasks finish.
        ordered : bool
            See ``on_done``; the returned list is in task order either way.
        names : sequence of str, optional
            One name per task for messages (a failed task is named); default ``task <i>``.

        Returns
        -------
        list
            The results, in task order.

        Raises
        ------
        TaskFailed
            A task's workers kept dying (named in the message).
        Exception
            The first exception a task raised (the other tasks are cancelled), with a note
            naming the task.
        """
        tasks = list(tasks)
        n = len(tasks)
        names = [f"task {i}" for i in range(n)] if names is None else [str(s) for s in names]
        if len(names) != n:
            raise ValueError(f"names must give one name per task ({n}), got {len(names)}")
        results: list[Any] = [None] * n
        if n == 0:
            return results
        if self.serial or (n == 1 and not self.is_dask):
            from threadpoolctl import threadpool_limits

            with threadpool_limits(1):
                for i, t in enumerate(tasks):
                    results[i] = r = fn(t)
                    if on_done is not None:
                        on_done(t, r)
            return results

        done = [False] * n
        next_i = [0]

        def on_result(i: int, r: Any) -> None:
            results[i] = r
            done[i] = True
            if on_done is None:
                return
            if not ordered:
                on_done(tasks[i], r)
                return
            while next_i[0] < n and done[next_i[0]]:
                k = next_i[0]
                next_i[0] += 1
                on_done(tasks[k], results[k])

        self._get_backend().map(fn, tasks, names=names, on_result=on_result)
        return results

    def close(self) -> None:
        """Stop the workers this scheduler started (idempotent)."""
        self._closed = True
        backend, self._backend = self._backend, None
        if backend is not None:
            backend.close()

    def kill(self) -> None:
        """End the local workers at once (after an interrupt); Dask: close."""
        self._closed = True
        backend, self._backend = self._backend, None
        if backend is None:
            return
        if hasattr(backend, "kill"):
            backend.kill()
        else:
            backend.close()


def scheduler(
    spec: str | SchedulerSpec | None = None,
    *,
    scheduler_file: str | Path | None = None,
    jobs: int | None = None,
    dashboard: bool = False,
    start_method: str | None = None,
) -> Scheduler:
    """A new :class:`Scheduler` (use it as a context manager).

    Examples
    --------
    >>> from hexaload.execution import scheduler
    >>> with scheduler("local:2") as s:                     # doctest: +SKIP
    ...     evaluate_designs(X, scheduler=s)
    """
    the_spec = parse_scheduler(spec, scheduler_file=scheduler_file, jobs=jobs)
    return Scheduler(the_spec, dashboard=dashboard, start_method=start_method)


# ---------------------------------------------------------------------------------------------
# Process-wide warm pools for jobs=N

_SHARED: dict[int, Scheduler] = {}
_SHARED_LOCK = threading.Lock()


def shared_pool(jobs: int) -> Scheduler:
    """The process-wide ``local:jobs`` scheduler (started once, stopped at exit).

    ``jobs=N`` arguments use it, so that a library caller that evaluates one population per
    call still finds warm workers. :func:`shutdown_shared_pools` stops them earlier.
    """
    with _SHARED_LOCK:
        s = _SHARED.get(jobs)
        if s is None or s._closed:
            s = _SHARED[jobs] = Scheduler(SchedulerSpec("local", workers=jobs))
        return s


def shutdown_shared_pools() -> None:
    """Stop the workers of every :func:`shared_pool`."""
    with _SHARED_LOCK:
        pools = list(_SHARED.values())
        _SHARED.clear()
    for s in pools:
        with contextlib.suppress(Exception):
            s.close()


atexit.register(shutdown_shared_pools)


@contextlib.contextmanager
def resolve(scheduler: Scheduler | str | SchedulerSpec | None = None, jobs: int | None = None) -> Iterator[Scheduler]:
    """The scheduler of a library call's ``scheduler=``/``jobs=`` arguments, for a ``with`` block.

    A :class:`Scheduler` is used as it is (left open); a specification opens a new one, closed
    at the end of the block; ``jobs=N`` gives :func:`shared_pool` (N > 1) or the in-process
    scheduler. Giving both ``scheduler`` and ``jobs`` > 1 is refused.
    """
    if scheduler is not None and jobs not in (None, 1):
        raise SchedulerError("jobs", f"give either jobs or scheduler, not both (jobs={jobs!r}, scheduler={str(scheduler)!r})")
    if isinstance(scheduler, Scheduler):
        yield scheduler
        return
    if scheduler is None:
        spec = parse_scheduler(None, jobs=1 if jobs is None else jobs)
        if spec.is_serial:
            yield _SERIAL
        else:
            yield shared_pool(int(spec.workers))
        return
    s = Scheduler(scheduler)
    try:
        yield s
    finally:
        s.close()


_SERIAL = Scheduler(SchedulerSpec("local", workers=1))


def map_tasks(
    fn: Callable[[Any], T],
    tasks: Sequence[Any] | Iterable[Any],
    *,
    jobs: int = 1,
    scheduler: Scheduler | str | SchedulerSpec | None = None,
    on_done: Callable[[Any, T], None] | None = None,
    ordered: bool = True,
    names: Sequence[str] | None = None,
) -> list[T]:
    """``[fn(t) for t in tasks]`` in task order, on ``scheduler`` (or ``jobs`` processes).

    See :meth:`Scheduler.map` for ``on_done``, ``ordered`` and ``names``, and :func:`resolve`
    for ``scheduler`` and ``jobs``.
    """
    with resolve(scheduler, jobs) as s:
        return s.map(fn, tasks, on_done=on_done, ordered=ordered, names=names)


def balanced_chunks(n: int, workers: int, *, largest: int = 50, smallest: int = 10) -> list[tuple[int, int]]:
    """Slices ``(start, stop)`` of ``n`` items for ``workers`` parallel workers.

    One slice when ``workers`` is 1 and ``n <= largest`` (else slices of ``largest``). In
    parallel, guided self-scheduling: each slice takes about ``1 / (2 workers)`` of what is left,
    between ``smallest`` and ``largest`` items, so the first slices are large (little overhead)
    and the last ones small (the workers finish together).
    """
    if n <= 0:
        return []
    out = []
    start = 0
    if workers <= 1:
        while start < n:
            stop = min(n, start + largest)
            out.append((start, stop))
            start = stop
        return out
    while start < n:
        left = n - start
        size = max(smallest, min(largest, math.ceil(left / (2 * workers))))
        stop = min(n, start + size)
        out.append((start, stop))
        start = stop
    return out
