"""Fitting and cross-validating the MARS surrogates of the indices (paper §3.2.1; SPEC §6).

Definitions (also in ``docs/surrogate.md``); ``y`` is one objective of the training set of
``n`` rows, ``ŷ_cv(i)`` the prediction of row ``i`` by the model fitted without its fold:

* folds: ``numpy.random.default_rng(cv_seed).permutation(n)`` split by ``numpy.array_split``
  into ``k`` folds of sizes differing by at most one (default ``k = 10``, ``cv_seed = 0``);
* ``MSE = mean_i (y_i - ŷ_cv(i))²`` over all n out-of-fold predictions (pooled);
* ``R² = 1 - Σ (y_i - ŷ_cv(i))² / Σ (y_i - ȳ)²``;
* ``NRMSE = sqrt(MSE) / (max y - min y)`` (range of the training set);
* ``GCV`` = mean over the k folds of earth's GCV of the fold model on its own training part,
  ``RSS / (n_k (1 - C/n_k)²)``. The GCV of the model fitted on all n rows is reported as well
  (``gcv_full``), with its RSq, GRSq and number of terms.

Hold-out (Figure 5): residual ``r = y - ŷ`` of the model fitted on all training rows; ``R²``
and ``RMSE`` on the hold-out set; ``μ``, ``σ`` (ddof 1) of the residuals and the share of
residuals inside ``μ ± 1.96 σ``.

Rows with a NaN objective (designs without a home pose) are an error, naming the lines,
unless ``drop_nan``; then they are left out of the fit and listed (:attr:`SampleSet.excluded`).

Table 1, Figure 5 and the surrogate folder of ``hexaload fit`` are :mod:`hexaload.studies.fit`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from hexaload.model.design import GENE_BOUNDS
from hexaload.model.vocabulary import GENE_NAMES, GENE_UNITS, OBJECTIVES
from hexaload.surrogate.mars import MARS
from hexaload.surrogate.surrogates import SurrogateSet
from hexaload.validation import check_int, check_seed

__all__ = [
    "CVResult",
    "SampleSet",
    "cross_validate",
    "fit_surrogates",
    "fold_indices",
    "holdout_metrics",
    "mars_parameters",
    "read_samples",
]


# ---------------------------------------------------------------------------------------------
# reading


@dataclass
class SampleSet:
    """Designs and objectives of a sample file.

    Attributes
    ----------
    path : Path
    X : ndarray, shape (n, 5)
    Y : ndarray, shape (n, 3)
        Objectives in the order of :data:`OBJECTIVES`.
    sample : ndarray of int, shape (n,)
        The ``sample`` column (row order 0, 1, ... when the file has none).
    excluded : list of dict
        Rows left out because an objective is NaN: ``line``, ``sample``, ``columns``.
    """

    path: Path
    X: np.ndarray
    Y: np.ndarray
    sample: np.ndarray
    excluded: list[dict[str, Any]] = field(default_factory=list)

    @property
    def n(self) -> int:
        return int(self.X.shape[0])


def read_samples(path: str | Path, *, drop_nan: bool = False, min_rows: int = 2, role: str = "samples") -> SampleSet:
    """Read a sample file (``hexaload sample`` output, or any CSV with the gene and objective columns).

    Raises
    ------
    ValueError
        Missing file or column, a value that is not a number, a gene outside its bounds, an
        infinite objective, NaN objectives (unless ``drop_nan``; the message lists the
        lines), fewer than ``min_rows`` usable rows. Messages name the file and line (1 = header).
    """
    from hexaload.io.tables import read_numeric_csv

    path = Path(path)
    cols = read_numeric_csv(path, (*GENE_NAMES, *OBJECTIVES), optional=("sample",), allow_nan=True)
    n = cols[GENE_NAMES[0]].size
    X = np.column_stack([cols[g] for g in GENE_NAMES]) if n else np.zeros((0, 5))
    Y = np.column_stack([cols[o] for o in OBJECTIVES]) if n else np.zeros((0, 3))
    sample = cols["sample"] if "sample" in cols else np.arange(n, dtype=float)
    for j, gene in enumerate(GENE_NAMES):
        low, high = GENE_BOUNDS[j]
        bad = ~((X[:, j] >= low) & (X[:, j] <= high))
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            unit = f" {GENE_UNITS[j]}" if GENE_UNITS[j] else ""
            raise ValueError(f"{path}, line {i + 2}: {gene} must lie in [{low:g}, {high:g}]{unit}, got {float(X[i, j]):g}")
    bad = ~np.isfinite(sample) | (sample != np.round(sample))
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise ValueError(f"{path}, line {i + 2}, column sample: must be an integer, got {sample[i]!r}")
    inf = np.isinf(Y)
    if inf.any():
        i, j = (int(v[0]) for v in np.nonzero(inf))
        raise ValueError(f"{path}, line {i + 2}, column {OBJECTIVES[j]}: objective must be finite or NaN, got {Y[i, j]!r}")
    nan_rows = np.flatnonzero(np.isnan(Y).any(axis=1))
    excluded = [
        {"line": int(i + 2), "sample": int(sample[i]), "columns": [o for j, o in enumerate(OBJECTIVES) if np.isnan(Y[i, j])]}
        for i in nan_rows
    ]
    if excluded and not drop_nan:
        shown = ", ".join(f"line {e['line']} ({'/'.join(e['columns'])})" for e in excluded[:5])
        more = f" and {len(excluded) - 5} more" if len(excluded) > 5 else ""
        raise ValueError(
            f"{path}: {len(excluded)} row(s) with a NaN objective (designs without a home pose): {shown}{more}; "
            "pass drop_nan=True to leave them out of the fit (they are then listed in excluded_rows.csv)"
        )
    keep = np.setdiff1d(np.arange(n), nan_rows)
    if keep.size < min_rows:
        raise ValueError(f"{path}: {keep.size} usable {role} row(s), at least {min_rows} needed")
    return SampleSet(path, X[keep], Y[keep], sample[keep].astype(int), excluded)


# ---------------------------------------------------------------------------------------------
# cross-validation and fitting


def fold_indices(n: int, folds: int = 10, seed: int = 0) -> list[np.ndarray]:
    """Test rows of each fold: a seeded permutation of ``range(n)`` split into ``folds`` parts."""
    check_int(folds, "folds", 2)
    check_seed(seed, "cv_seed")
    if n < folds:
        raise ValueError(f"{folds}-fold cross-validation needs at least {folds} rows, got {n}")
    perm = np.random.default_rng(seed).permutation(n)
    return [np.sort(part) for part in np.array_split(perm, folds)]


def _fit_task(task):
    X, y, params, test, names = task
    model = MARS(**params).fit(X, y, feature_names=list(names))
    pred = None if test is None else model.predict(test)
    return model, pred


@dataclass
class CVResult:
    """k-fold cross-validation of one MARS per objective.

    Attributes
    ----------
    metrics : dict
        ``metrics[objective]`` → ``mse``, ``r2``, ``gcv``, ``nrmse``, ``range``, ``rows``.
    folds : list of dict
        One row per (objective, fold): ``objective``, ``fold``, ``n_train``, ``n_test``,
        ``mse``, ``gcv``, ``terms``.
    predictions : ndarray, shape (n, 3)
        Out-of-fold predictions.
    fold_of_row : ndarray of int, shape (n,)
    """

    metrics: dict[str, dict[str, float]]
    folds: list[dict[str, Any]]
    predictions: np.ndarray
    fold_of_row: np.ndarray


def mars_parameters(degree: int, mars_params: dict[str, Any] | None) -> dict[str, Any]:
    """The MARS settings of a fit: ``degree`` and the extra parameters, validated."""
    check_int(degree, "degree", 1, 5)
    params = {"degree": degree, **(mars_params or {})}
    params.pop("feature_names", None)
    return params


def cross_validate(
    X,
    Y,
    *,
    degree: int = 2,
    folds: int = 10,
    seed: int = 0,
    jobs: int = 1,
    scheduler=None,
    mars_params: dict[str, Any] | None = None,
    on_progress: Callable[[int], None] | None = None,
    inputs=GENE_NAMES,
    outputs=None,
) -> CVResult:
    """k-fold cross-validation of a MARS per objective column of ``Y`` (see the module docstring);
    the fits run in ``jobs`` processes or on ``scheduler`` (:mod:`hexaload.execution`).

    ``inputs`` names the columns of ``X`` (default the five genes); ``outputs`` the columns of
    ``Y`` (default :data:`OBJECTIVES` for three columns, else ``"0"``, ``"1"``, ...).
    """
    from hexaload.execution import map_tasks

    X = np.asarray(X, dtype=float)
    Y = np.asarray(Y, dtype=float).reshape(X.shape[0], -1)
    params = mars_parameters(degree, mars_params)
    parts = fold_indices(X.shape[0], folds, seed)
    fold_of_row = np.empty(X.shape[0], dtype=int)
    for k, idx in enumerate(parts):
        fold_of_row[idx] = k
    tasks, keys = [], []
    for j in range(Y.shape[1]):
        for k, test in enumerate(parts):
            train = fold_of_row != k
            tasks.append((X[train], Y[train, j], params, X[test], tuple(inputs)))
            keys.append((j, k))
    done = None if on_progress is None else (lambda _t, _r: on_progress(1))
    results = map_tasks(_fit_task, tasks, jobs=jobs, scheduler=scheduler, on_done=done)
    if outputs is None:
        outputs = OBJECTIVES if Y.shape[1] == len(OBJECTIVES) else tuple(str(j) for j in range(Y.shape[1]))
    if len(outputs) != Y.shape[1]:
        raise ValueError(f"outputs must name the {Y.shape[1]} columns of Y, got {list(outputs)}")
    pred = np.empty_like(Y)
    rows = []
    gcvs: dict[int, list[float]] = {j: [] for j in range(Y.shape[1])}
    for (j, k), (model, p) in zip(keys, results, strict=True):
        test = parts[k]
        pred[test, j] = p
        gcvs[j].append(float(model.gcv_))
        rows.append({
            "objective": outputs[j],
            "fold": k, "n_train": int(X.shape[0] - test.size), "n_test": int(test.size),
            "mse": float(np.mean((Y[test, j] - p) ** 2)), "gcv": float(model.gcv_), "terms": int(model.n_terms_),
        })  # fmt: skip
    metrics = {}
    for j in range(Y.shape[1]):
        y, e = Y[:, j], Y[:, j] - pred[:, j]
        mse = float(np.mean(e**2))
        sst = float(np.sum((y - y.mean()) ** 2))
        rng = float(y.max() - y.min())
        metrics[outputs[j]] = {
            "mse": mse,
            "r2": 1.0 - float(np.sum(e**2)) / sst if sst > 0 else float("nan"),
            "gcv": float(np.mean(gcvs[j])),
            "nrmse": math.sqrt(mse) / rng if rng > 0 else float("nan"),
            "range": rng,
            "rows": int(y.size),
        }
    return CVResult(metrics, rows, pred, fold_of_row)


def fit_surrogates(
    X,
    Y,
    *,
    degree: int = 2,
    jobs: int = 1,
    scheduler=None,
    mars_params: dict[str, Any] | None = None,
    info: dict[str, Any] | None = None,
    on_progress: Callable[[int], None] | None = None,
    inputs=GENE_NAMES,
    outputs=OBJECTIVES,
) -> SurrogateSet:
    """One MARS per column of ``Y`` on all rows of ``X``; the fits run in ``jobs`` processes or on
    ``scheduler`` (:mod:`hexaload.execution`).

    Parameters
    ----------
    X : array_like, shape (n, len(inputs))
    Y : array_like, shape (n, len(outputs))
    inputs, outputs : sequence of str
        Names of the columns (default: the five genes; the paper's three objectives).
    """
    from hexaload.execution import map_tasks

    X = np.asarray(X, dtype=float)
    Y = np.asarray(Y, dtype=float)
    outputs, inputs = tuple(outputs), tuple(inputs)
    if Y.ndim != 2 or Y.shape != (X.shape[0], len(outputs)):
        raise ValueError(f"Y must have shape ({X.shape[0]}, {len(outputs)}), got {Y.shape}")
    if X.ndim != 2 or X.shape[1] != len(inputs):
        raise ValueError(f"X must have shape (n, {len(inputs)}) ({', '.join(inputs)}), got {X.shape}")
    params = mars_parameters(degree, mars_params)
    tasks = [(X, Y[:, j], params, None, inputs) for j in range(len(outputs))]
    done = None if on_progress is None else (lambda _t, _r: on_progress(1))
    results = map_tasks(_fit_task, tasks, jobs=jobs, scheduler=scheduler, on_done=done)
    return SurrogateSet({o: m for o, (m, _) in zip(outputs, results, strict=True)}, info=dict(info or {}), inputs=inputs)


def holdout_metrics(models: SurrogateSet, X, Y) -> tuple[dict[str, dict[str, float]], np.ndarray]:
    """Hold-out metrics per objective and the predictions (shape (n, 3)).

    Per objective: ``rows``, ``r2``, ``rmse``, ``nrmse`` (hold-out range), ``mae``,
    ``max_abs_residual``, ``mean_residual`` μ, ``std_residual`` σ (ddof 1), ``inside_1.96sigma``
    (share of residuals ``r = y - ŷ`` in ``[μ - 1.96σ, μ + 1.96σ]``), ``inside_count``.
    """
    X = np.asarray(X, dtype=float)
    Y = np.asarray(Y, dtype=float)
    pred = models.predict(X)
    out = {}
    for j, o in enumerate(OBJECTIVES):
        y, r = Y[:, j], Y[:, j] - pred[:, j]
        mu = float(np.mean(r))
        sd = float(np.std(r, ddof=1)) if r.size > 1 else 0.0
        inside = np.abs(r - mu) <= 1.96 * sd
        sst = float(np.sum((y - y.mean()) ** 2))
        rng = float(y.max() - y.min())
        rmse = float(np.sqrt(np.mean(r**2)))
        out[o] = {
            "rows": int(y.size),
            "r2": 1.0 - float(np.sum(r**2)) / sst if sst > 0 else float("nan"),
            "rmse": rmse,
            "nrmse": rmse / rng if rng > 0 else float("nan"),
            "mae": float(np.mean(np.abs(r))),
            "max_abs_residual": float(np.max(np.abs(r))),
            "mean_residual": mu,
            "std_residual": sd,
            "inside_1.96sigma": float(np.mean(inside)),
            "inside_count": int(np.count_nonzero(inside)),
        }
    return out, pred
