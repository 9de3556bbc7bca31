"""Fitting and validating the three MARS surrogates: Table 1, Figure 5 and the surrogate
folder of ``hexaload fit`` (paper §3.2.1; SPEC §6).

The definitions of the cross-validated metrics and the hold-out residuals are those of
:mod:`hexaload.surrogate.fitting` (also in ``docs/surrogate.md``). Compute step
:func:`fit_study` (in memory), writer :func:`write_fit`, both :func:`run_fit`.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from hexaload import paper
from hexaload.io import atomic_write_text, progress, save_figure, staged_dir, write_csv
from hexaload.model.vocabulary import OBJECTIVE_LABELS, OBJECTIVES
from hexaload.runs.metadata import write_run_info
from hexaload.surrogate.fitting import (
    CVResult,
    SampleSet,
    cross_validate,
    fit_surrogates,
    fold_indices,
    holdout_metrics,
    mars_parameters,
    read_samples,
)
from hexaload.surrogate.surrogates import SurrogateSet

__all__ = [
    "TABLE1_METRICS",
    "FitReport",
    "fit_study",
    "holdout_markdown",
    "run_fit",
    "table1_markdown",
    "table1_rows",
    "write_fit",
]

#: Rows of Table 1: the paper's four, then ours only.
TABLE1_METRICS: tuple[tuple[str, str], ...] = (
    ("mse", "MSE (10-fold CV)"),
    ("r2", "R² (10-fold CV)"),
    ("gcv", "GCV (mean of the fold models)"),
    ("nrmse", "NRMSE (10-fold CV)"),
    ("gcv_full", "GCV (model on all rows)"),
    ("rsq_full", "RSq (model on all rows)"),
    ("grsq_full", "GRSq (model on all rows)"),
    ("terms_full", "terms (model on all rows)"),
    ("range", "max y − min y"),
    ("rows", "rows"),
)


# ---------------------------------------------------------------------------------------------
# the fit command's run folder


@dataclass
class FitReport:
    """What :func:`fit_study` computed (:func:`write_fit` writes all of it).

    Attributes
    ----------
    cv : CVResult
        The k-fold cross-validation (Table 1).
    full_metrics : dict
        Per objective: GCV, RSq, GRSq and terms of the model fitted on all training rows.
    holdout : dict
        Per objective: the hold-out metrics (Figure 5).
    train, holdout_set : SampleSet
    models : SurrogateSet
        The models fitted on all training rows.
    predictions : numpy.ndarray, shape (n_holdout, 3)
        The models' predictions of the hold-out designs.
    seconds : dict
    settings : dict
        The inputs (files, degree, MARS parameters, folds, seeds, ...).
    out : pathlib.Path or None
        The folder written by :func:`run_fit` (None before writing).
    """

    cv: CVResult
    full_metrics: dict[str, dict[str, float]]
    holdout: dict[str, dict[str, float]]
    train: SampleSet
    holdout_set: SampleSet
    models: SurrogateSet
    predictions: np.ndarray
    seconds: dict[str, float]
    settings: dict[str, Any] = field(default_factory=dict)
    out: Path | None = None

    def figure(self):
        """Figure 5: hold-out residuals per objective with μ and μ ± 1.96σ."""
        from hexaload.plotting.surrogate import residuals_figure

        ho = self.holdout_set
        return residuals_figure(ho.sample, ho.Y - self.predictions, self.holdout)


def table1_rows(cv: CVResult, full: dict[str, dict[str, float]]) -> tuple[list[str], list[list[Any]]]:
    """Header and rows of Table 1 (CSV form): metric, ours per objective, the paper's per objective."""
    header = ["metric", *OBJECTIVES, *(f"paper_{o}" for o in OBJECTIVES)]
    rows = []
    for key, _label in TABLE1_METRICS:
        ours = [cv.metrics[o][key] if key in cv.metrics[o] else full[o][key] for o in OBJECTIVES]
        published = [paper.TABLE1[o].get(key, "") for o in OBJECTIVES]
        rows.append([key, *ours, *published])
    return header, rows


def table1_markdown(cv: CVResult, full: dict[str, dict[str, float]], *, folds: int) -> str:
    from hexaload.io.tables import format_number, table_to_markdown

    header = ["metric"]
    for o in OBJECTIVES:
        header += [f"{OBJECTIVE_LABELS[o]} ours", f"{OBJECTIVE_LABELS[o]} paper"]
    rows = []
    for key, label in TABLE1_METRICS:
        row = [label.replace("10-fold", f"{folds}-fold")]
        for o in OBJECTIVES:
            v = cv.metrics[o][key] if key in cv.metrics[o] else full[o][key]
            p = paper.TABLE1[o].get(key)
            row += [format_number(v, 4), "" if p is None else format_number(p, 4)]
        rows.append(row)
    return (
        f"Table 1: {folds}-fold cross-validation of the MARS surrogates (paper's column order differs: "
        "it is GLI, WSI, GSI)\n\n" + table_to_markdown(header, rows)
    )


def holdout_markdown(hold: dict[str, dict[str, float]]) -> str:
    from hexaload.io.tables import table_to_markdown

    keys = ["rows", "r2", "rmse", "nrmse", "mae", "max_abs_residual", "mean_residual", "std_residual",
            "inside_1.96sigma"]  # fmt: skip
    header = ["metric", *(OBJECTIVE_LABELS[o] for o in OBJECTIVES)]
    rows = [[k, *(hold[o][k] for o in OBJECTIVES)] for k in keys]
    return "Hold-out set: residuals r = y - ŷ of the models fitted on all training rows\n\n" + table_to_markdown(header, rows)


def fit_study(
    train: str | Path,
    holdout: str | Path,
    *,
    degree: int = 2,
    folds: int = 10,
    cv_seed: int = 0,
    jobs: int = 1,
    scheduler=None,
    drop_nan: bool = False,
    mars_params: dict[str, Any] | None = None,
    show_progress: bool = False,
) -> FitReport:
    """Fit, cross-validate and check the surrogates of two sample files (in memory).

    Parameters
    ----------
    train, holdout : path
        Sample files of ``hexaload sample`` (the hold-out designs must not be training designs).
    degree, folds, cv_seed, mars_params
        MARS degree, number of CV folds, seed of the fold split, further MARS parameters.
    jobs : int
        Worker processes.
    scheduler : Scheduler or str, optional
        Where the fits run instead (:mod:`hexaload.execution`).
    drop_nan : bool
        Leave out rows with a NaN objective instead of refusing them.
    """
    params = mars_parameters(degree, mars_params)
    tr = read_samples(train, drop_nan=drop_nan, min_rows=max(folds, 2), role="training")
    ho = read_samples(holdout, drop_nan=drop_nan, min_rows=2, role="hold-out")
    fold_indices(tr.n, folds, cv_seed)  # validates folds and seed before the work
    shared = _shared_designs(tr.X, ho.X)
    if shared:
        raise ValueError(
            f"{holdout}: {shared} design(s) also in the training set {train}; the hold-out set must be independent "
            "(sample it with another seed)"
        )
    seconds = {}
    with progress("fitting MARS (CV folds + final)", len(OBJECTIVES) * (folds + 1), enabled=show_progress) as bar:
        t0 = time.perf_counter()
        cv = cross_validate(tr.X, tr.Y, degree=degree, folds=folds, seed=cv_seed, jobs=jobs, scheduler=scheduler,
                            mars_params=params, on_progress=bar.advance)  # fmt: skip
        seconds["cross_validation"] = time.perf_counter() - t0
        info = {"train": str(train), "train_rows": tr.n, "excluded_train_rows": len(tr.excluded), "mars": params}
        t0 = time.perf_counter()
        models = fit_surrogates(tr.X, tr.Y, degree=degree, jobs=jobs, scheduler=scheduler, mars_params=params,
                                info=info, on_progress=bar.advance)  # fmt: skip
        seconds["final_fit"] = time.perf_counter() - t0
    full = {
        o: {"gcv_full": float(m.gcv_), "rsq_full": float(m.rsq_), "grsq_full": float(m.grsq_), "terms_full": int(m.n_terms_)}
        for o, m in models.models.items()
    }
    hold, pred = holdout_metrics(models, ho.X, ho.Y)
    settings = {"train": str(train), "holdout": str(holdout), "degree": degree, "mars": params, "folds": folds,
                "cv_seed": cv_seed, "jobs": jobs, "drop_nan": drop_nan}
    return FitReport(cv, full, hold, tr, ho, models, pred, seconds, settings)


def write_fit(report: FitReport, out: str | Path, *, command: str = "fit") -> Path:
    """Write the surrogate folder ``out`` of a fit (staged, moved in together at the end).

    ``out`` becomes a surrogate folder (:meth:`SurrogateSet.save`) with, beside the models:
    ``table1.csv``, ``table1.md``, ``cv_folds.csv``, ``cv_predictions.csv``,
    ``holdout_metrics.csv``, ``holdout_metrics.md``, ``holdout_residuals.csv``,
    ``figure5_residuals.png``, ``<objective>.summary.txt``, ``excluded_rows.csv`` (only when
    rows were dropped) and ``run.json``.
    """
    cv, full, hold, tr, ho = report.cv, report.full_metrics, report.holdout, report.train, report.holdout_set
    models, pred, st = report.models, report.predictions, report.settings
    with staged_dir(out) as tmp:
        models.save(tmp)
        header, rows = table1_rows(cv, full)
        write_csv(tmp / "table1.csv", {h: [r[i] for r in rows] for i, h in enumerate(header)})
        atomic_write_text(tmp / "table1.md", table1_markdown(cv, full, folds=st["folds"]))
        write_csv(tmp / "cv_folds.csv", {k: [r[k] for r in cv.folds] for k in cv.folds[0]})
        cvp = {"sample": tr.sample, "fold": cv.fold_of_row}
        for j, o in enumerate(OBJECTIVES):
            cvp[o], cvp[f"{o}_cv_pred"] = tr.Y[:, j], cv.predictions[:, j]
        write_csv(tmp / "cv_predictions.csv", cvp)
        keys = list(next(iter(hold.values())))
        write_csv(tmp / "holdout_metrics.csv", {"metric": keys, **{o: [hold[o][k] for k in keys] for o in OBJECTIVES}})
        atomic_write_text(tmp / "holdout_metrics.md", holdout_markdown(hold))
        res = {"sample": ho.sample}
        for j, o in enumerate(OBJECTIVES):
            res[o], res[f"{o}_pred"], res[f"{o}_residual"] = ho.Y[:, j], pred[:, j], ho.Y[:, j] - pred[:, j]
        write_csv(tmp / "holdout_residuals.csv", res)
        for o, m in models.models.items():
            atomic_write_text(tmp / f"{o}.summary.txt", f"MARS surrogate of {OBJECTIVE_LABELS[o]}\n\n{m.summary()}\n")
        excluded = [{"file": "train", **e} for e in tr.excluded] + [{"file": "holdout", **e} for e in ho.excluded]
        if excluded:
            write_csv(tmp / "excluded_rows.csv", {
                "file": [e["file"] for e in excluded], "line": [e["line"] for e in excluded],
                "sample": [e["sample"] for e in excluded], "nan_columns": [" ".join(e["columns"]) for e in excluded],
            })  # fmt: skip
        save_figure(report.figure(), tmp / "figure5_residuals.png")
        config = {
            **st,
            "train_rows": tr.n, "holdout_rows": ho.n, "excluded_rows": excluded,
            "table1": {o: {**cv.metrics[o], **full[o]} for o in OBJECTIVES}, "holdout_metrics": hold,
            "seconds": {k: round(v, 3) for k, v in report.seconds.items()},
            "sample_files": {"train": _sample_info(st["train"]), "holdout": _sample_info(st["holdout"])},
        }  # fmt: skip
        write_run_info(tmp, command=command, config=config, seed=st["cv_seed"])
    return Path(out)


def run_fit(
    train: str | Path,
    holdout: str | Path,
    out: str | Path,
    *,
    degree: int = 2,
    folds: int = 10,
    cv_seed: int = 0,
    jobs: int = 1,
    scheduler=None,
    drop_nan: bool = False,
    mars_params: dict[str, Any] | None = None,
    command: str = "fit",
    show_progress: bool = False,
) -> FitReport:
    """:func:`fit_study`, then :func:`write_fit` into ``out`` (what ``hexaload fit`` does)."""
    report = fit_study(train, holdout, degree=degree, folds=folds, cv_seed=cv_seed, jobs=jobs, scheduler=scheduler,
                       drop_nan=drop_nan, mars_params=mars_params, show_progress=show_progress)
    write_fit(report, out, command=command)
    return dataclasses.replace(report, out=Path(out))


def _shared_designs(A: np.ndarray, B: np.ndarray) -> int:
    a = {tuple(r) for r in A.tolist()}
    return sum(1 for r in B.tolist() if tuple(r) in a)


def _sample_info(path: str | Path) -> dict[str, Any] | None:
    """n, seed, rig of a sample file from its ``.run.json`` (None when there is none)."""
    import json

    from hexaload.runs.sampling import run_info_path

    try:
        info = json.loads(run_info_path(path).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    cfg = info.get("config", {})
    return {k: cfg.get(k) for k in ("n", "seed", "rig", "settings", "designs_sha256")}
