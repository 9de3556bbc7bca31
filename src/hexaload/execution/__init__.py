"""The execution layer: where independent tasks run (this process, a warm local pool, Dask).

At the bottom of the layers, beside ``io``, ``paper`` and ``validation``: it imports no other
part of hexaload. The model, the algorithms and the studies hand it module-level functions and
picklable arguments; it hands back the results in submission order, so a result never depends
on where it was computed.

Specifications (:func:`parse_scheduler`):

* ``local:N`` — a warm pool of N worker processes (``local:1``: in this process); ``jobs=N``
  is the same;
* ``dask-local:N`` — a :class:`distributed.LocalCluster` of N single-threaded workers on
  127.0.0.1, no dashboard unless asked;
* ``tcp://HOST:PORT`` or ``scheduler_file=FILE`` — an existing Dask cluster.

API map:

* :class:`Scheduler` / :func:`scheduler` — the object passed as ``scheduler=`` (a context
  manager; one pool for a whole run or study);
* :func:`map_tasks` — ``[fn(t) for t in tasks]`` on a scheduler or ``jobs`` processes;
* :func:`resolve` — a library call's ``scheduler=``/``jobs=`` arguments as a scheduler;
* :func:`balanced_chunks` — slices of a population for the workers (guided self-scheduling);
* :func:`shared_pool`, :func:`shutdown_shared_pools` — the process-wide warm pools of ``jobs=N``;
* :func:`in_worker`, :func:`setup_worker` — worker set-up (one BLAS thread, no nested pools,
  heap kept, dies with its parent; :mod:`hexaload.execution.worker`);
* :class:`SchedulerError` (a ``ValueError`` naming the parameter), :class:`TaskFailed`.

Dask is optional (``pip install "hexaload[cluster]"``); ``dask-*`` and ``tcp://`` without it
raise a :class:`SchedulerError` naming the extra.
"""

from hexaload.execution.scheduler import (
    Scheduler,
    TaskFailed,
    balanced_chunks,
    map_tasks,
    resolve,
    scheduler,
    shared_pool,
    shutdown_shared_pools,
)
from hexaload.execution.spec import ALLOWED_FORMS, SchedulerError, SchedulerSpec, parse_scheduler
from hexaload.execution.worker import in_worker, setup_worker

__all__ = [
    "ALLOWED_FORMS",
    "Scheduler",
    "SchedulerError",
    "SchedulerSpec",
    "TaskFailed",
    "balanced_chunks",
    "in_worker",
    "map_tasks",
    "parse_scheduler",
    "resolve",
    "scheduler",
    "setup_worker",
    "shared_pool",
    "shutdown_shared_pools",
]
