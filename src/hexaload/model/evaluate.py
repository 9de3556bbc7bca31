"""Evaluating many designs: chunks over the workers of a scheduler, a progress callback, a table out."""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence

import numpy as np

from hexaload.execution import balanced_chunks, resolve
from hexaload.model.design import GENE_NAMES, Rig, check_design_array
from hexaload.model.indices import LIMIT_NAMES, IndexSettings, compute_indices
from hexaload.model.vocabulary import INDEX_NAMES

__all__ = ["INDEX_COLUMNS", "evaluate_designs", "index_records", "indices_table"]

#: Columns added to a design table by :func:`indices_table`.
INDEX_COLUMNS: tuple[str, ...] = ("wsi_deg", "gsi_kn_per_um", "gli", "wsi_limit", "limit_azimuth_deg", "limit_leg")


def _chunk_indices(args):
    X, rig, settings, rig_arrays, names = args
    r = compute_indices(X, rig, settings, rig_arrays=rig_arrays) if rig_arrays else compute_indices(X, rig, settings)
    if names == INDEX_NAMES:
        values = [r.wsi_deg, r.gsi_kn_per_um, r.gli]
    else:
        from hexaload.model.registry import INDICES

        values = [INDICES[n].read(r) for n in names]
    return np.column_stack([*values, r.limit, r.limit_azimuth_deg, r.limit_leg])


def evaluate_designs(
    designs,
    rig: Rig | None = None,
    settings: IndexSettings | None = None,
    *,
    jobs: int = 1,
    scheduler=None,
    chunk: int | None = None,
    on_progress: Callable[[int], None] | None = None,
    rig_arrays: Mapping[str, np.ndarray] | None = None,
    indices: Sequence[str] = INDEX_NAMES,
) -> dict[str, np.ndarray]:
    """Indices of a batch of designs, in chunks over the workers of a scheduler.

    The results do not depend on the scheduler nor on the chunks (each design's indices are
    computed independently of the others in its batch, bit for bit).

    Parameters
    ----------
    designs : array_like, shape (n, 5)
    rig : Rig, optional
    settings : IndexSettings, optional
    jobs : int
        Worker processes of a local pool (1: in this process); the same as
        ``scheduler="local:<jobs>"``.
    scheduler : Scheduler or str, optional
        Where the chunks run (:mod:`hexaload.execution`: ``"local:N"``, ``"dask-local:N"``,
        ``"tcp://HOST:PORT"`` or a :class:`~hexaload.execution.Scheduler`, left open).
    chunk : int, optional
        Designs per task (progress is reported per task). Default: balanced over the
        scheduler's workers (:func:`hexaload.execution.balanced_chunks`, 10 to 50 designs per
        task, smaller ones last, so the workers finish together).
    on_progress : callable, optional
        Called with the number of designs finished by each task.
    rig_arrays : mapping of str to array_like, shape (n,), optional
        Rig parameters that differ design by design (see :func:`hexaload.model.mechanism`).
    indices : sequence of str
        Registered indices to return (:mod:`hexaload.model.registry`; default the paper's three).

    Returns
    -------
    dict
        The ``indices`` and ``wsi_limit`` (strings), ``limit_azimuth_deg``, ``limit_leg``, each of
        length n (for the default indices: the columns :data:`INDEX_COLUMNS`).
    """
    X = check_design_array(designs).reshape(-1, len(GENE_NAMES))
    rig = Rig() if rig is None else rig
    settings = IndexSettings() if settings is None else settings
    names = tuple(indices)
    ra = {k: np.asarray(v, dtype=float).reshape(-1) for k, v in (rig_arrays or {}).items()}
    n = X.shape[0]
    done = None if on_progress is None else (lambda task, _res: on_progress(task[0].shape[0]))
    with resolve(scheduler, jobs) as sched:
        if chunk is None:
            slices = balanced_chunks(n, sched.workers, smallest=20 if sched.is_dask else 10)
        else:
            chunk = int(chunk)
            if chunk < 1:
                raise ValueError(f"chunk must be an integer >= 1, got {chunk}")
            slices = [(i, min(n, i + chunk)) for i in range(0, n, chunk)]
        tasks = [(X[a:b], rig, settings, {k: v[a:b] for k, v in ra.items()}, names) for a, b in slices]
        task_names = [f"designs {a}-{b - 1}" for a, b in slices]
        parts = sched.map(_chunk_indices, tasks, on_done=done, names=task_names)
    k = len(names)
    out = np.concatenate(parts, axis=0) if parts else np.zeros((0, k + 3))
    limit_names = np.asarray(LIMIT_NAMES, dtype=object)
    cols = {name: out[:, j] for j, name in enumerate(names)}
    cols["wsi_limit"] = limit_names[out[:, k].astype(int)]
    cols["limit_azimuth_deg"] = out[:, k + 1]
    cols["limit_leg"] = out[:, k + 2].astype(int)
    return cols


def indices_table(designs, results: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Design columns (gene names) followed by the index columns."""
    X = np.asarray(designs, dtype=float).reshape(-1, len(GENE_NAMES))
    table = {g: X[:, j] for j, g in enumerate(GENE_NAMES)}
    table.update(results)
    return table


def index_records(labels, designs, rig: Rig | None = None, settings: IndexSettings | None = None) -> list[dict]:
    """One JSON-ready record per design: every registered index (NaN where undefined), the WSI
    limit, the design, and the paper's Table 4 values for the built-in designs.

    Parameters
    ----------
    labels : sequence of str
    designs : sequence of Design
    """
    from hexaload.model.bodies import pair_name
    from hexaload.model.registry import index_values
    from hexaload.paper import TABLE4 as PAPER_TABLE4

    rig = Rig() if rig is None else rig
    X = np.stack([d.to_array() for d in designs])
    res = compute_indices(X, rig, settings)
    values = index_values(res)
    records = []
    for i, (label, d) in enumerate(zip(labels, designs, strict=True)):
        rec = {
            "label": label,
            **{name: float(v[i]) for name, v in values.items()},
            "wsi_limit": {
                "constraint": LIMIT_NAMES[int(res.limit[i])],
                "azimuth_deg": float(res.limit_azimuth_deg[i]),
                "leg": int(res.limit_leg[i]) or None,
                "pair": pair_name(int(res.limit_pair[i])) if res.limit_pair[i] >= 0 else None,
            },
            "design": d.model_dump(),
        }
        if label in PAPER_TABLE4:
            p = PAPER_TABLE4[label]
            rec["paper_table4"] = {"wsi_deg": p[0], "gsi_kn_per_um": p[1], "gli": p[2]}
        records.append(rec)
    return records
