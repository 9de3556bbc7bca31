"""Calibration of the rig defaults against the paper's Table 4 (SPEC §8).

The paper publishes neither R, the dead length, the joint limits, EA nor where Q lies, so
its Table 4 cannot be reproduced exactly. This study searches those rig parameters over
physical ranges for the values whose indices of ``baseline`` (x_init) and ``paper-optimum``
(x_opt) come closest to Table 4:

* a Latin hypercube over the continuous parameters, for each loading side;
* Nelder-Mead refinement from the best few samples (in the unit cube of the ranges);
* the leg rigidity EA enters GSI linearly and nothing else, so for every candidate it is
  solved in closed form (least squares on the two relative GSI errors), then clipped to its
  physical range.

The residual is the root-mean-square of the six relative errors (WSI, GSI, GLI of both
designs); the largest relative error is reported too. Separately the study reports the best
rig for the question "does any rig make x_opt better than x_init on all three indices?" (the
largest smallest relative improvement), because that is what the paper's claim rests on.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, model_validator

from hexaload.execution import resolve
from hexaload.io.tables import table_to_markdown
from hexaload.model.design import Design, Rig
from hexaload.model.indices import IndexSettings, compute_indices
from hexaload.paper import TABLE4 as PAPER_TABLE4
from hexaload.validation import MAX_MONTE_CARLO, check_size

__all__ = [
    "CONTINUOUS_PARAMETERS",
    "CalibrationResult",
    "CalibrationSpace",
    "calibrate",
    "calibration_markdown",
    "score_markdown",
    "score_rig",
    "write_calibration",
]

#: Rig parameters searched continuously, in the order of the unit-cube coordinates.
CONTINUOUS_PARAMETERS: tuple[str, ...] = (
    "base_radius",
    "dead_length",
    "home_fraction",
    "u_joint_max",
    "s_joint_max",
    "min_inverse_condition",
)

_DESIGNS = ("baseline", "paper-optimum")


class CalibrationSpace(BaseModel):
    """Physical ranges of the calibration search (SPEC units).

    ``leg_rigidity`` is solved for, then clipped to ``leg_rigidity_range``.
    """

    model_config = ConfigDict(extra="forbid", frozen=True)

    base_radius: tuple[float, float] = (200.0, 1500.0)
    dead_length: tuple[float, float] = (50.0, 800.0)
    home_fraction: tuple[float, float] = (0.2, 0.8)
    u_joint_max: tuple[float, float] = (30.0, 60.0)
    s_joint_max: tuple[float, float] = (40.0, 90.0)
    min_inverse_condition: tuple[float, float] = (0.001, 0.05)
    leg_rigidity_range: tuple[float, float] = (2e7, 1e9)
    loading_sides: tuple[str, ...] = ("outboard", "inboard")
    test_force: float = Field(10_000.0, gt=0)
    psi_search_max: float = Field(60.0, gt=0, le=90)

    @model_validator(mode="after")
    def _check(self) -> CalibrationSpace:
        for name in (*CONTINUOUS_PARAMETERS, "leg_rigidity_range"):
            lo, hi = getattr(self, name)
            if not lo < hi:
                raise ValueError(f"calibration range {name} must have low < high, got ({lo}, {hi})")
        bad = [s for s in self.loading_sides if s not in ("outboard", "inboard")]
        if bad or not self.loading_sides:
            raise ValueError(f"loading_sides must be a non-empty subset of (outboard, inboard), got {self.loading_sides}")
        return self

    def bounds(self) -> np.ndarray:
        """Ranges of :data:`CONTINUOUS_PARAMETERS`, shape (6, 2)."""
        return np.array([getattr(self, n) for n in CONTINUOUS_PARAMETERS], dtype=float)

    def rig(self, u, side: str, leg_rigidity: float = 1.4e8) -> Rig:
        """The rig at unit-cube point ``u`` (6,) on ``side``."""
        b = self.bounds()
        v = b[:, 0] + np.clip(u, 0.0, 1.0) * (b[:, 1] - b[:, 0])
        kw = dict(zip(CONTINUOUS_PARAMETERS, map(float, v), strict=True))
        return Rig(
            **kw,
            loading_side=side,
            leg_rigidity=float(leg_rigidity),
            test_force=self.test_force,
            psi_search_max=self.psi_search_max,
        )


def _targets() -> np.ndarray:
    return np.array([PAPER_TABLE4[n] for n in _DESIGNS], dtype=float)  # (2, 3)


def score_rig(
    rig: Rig,
    space: CalibrationSpace | None = None,
    settings: IndexSettings | None = None,
    *,
    refit_rigidity: bool = True,
) -> dict:
    """Indices of x_init and x_opt under ``rig`` (EA re-fitted unless told not to); errors
    against Table 4.

    Returns
    -------
    dict
        ``rig`` (with the fitted EA), ``values`` (2, 3) WSI/GSI/GLI, ``rel_error`` (2, 3),
        ``rms``, ``max_abs``, ``min_improvement`` (smallest relative improvement of x_opt
        over x_init across the three indices).
    """
    space = CalibrationSpace() if space is None else space
    X = np.stack([Design.from_name(n).to_array() for n in _DESIGNS])
    res = compute_indices(X, rig, settings)
    T = _targets()
    # GSI is proportional to EA: fit the scale c minimising the squared relative GSI errors
    g = res.gsi_kn_per_um / T[:, 1]
    c = float(np.sum(g) / np.sum(g * g)) if np.all(np.isfinite(g)) and np.sum(g * g) > 0 else 1.0
    ea = float(np.clip(rig.leg_rigidity * c, *space.leg_rigidity_range)) if refit_rigidity else rig.leg_rigidity
    c = ea / rig.leg_rigidity
    V = np.column_stack([res.wsi_deg, res.gsi_kn_per_um * c, res.gli])
    rel = V / T - 1.0
    rel = np.where(np.isfinite(rel), rel, 10.0)
    with np.errstate(invalid="ignore", divide="ignore"):
        improvement = V[1] / V[0] - 1.0
    improvement = np.where(np.isfinite(improvement), improvement, -1.0)
    return {
        "rig": rig.model_copy(update={"leg_rigidity": ea}),
        "values": V,
        "rel_error": rel,
        "rms": float(np.sqrt(np.mean(rel**2))),
        "max_abs": float(np.max(np.abs(rel))),
        "min_improvement": float(np.min(improvement)),
    }


def _score_task(args):
    space, points, settings = args
    out = []
    for u, side in points:
        s = score_rig(space.rig(u, side), space, settings)
        out.append((s["rms"], s["max_abs"], s["min_improvement"], s["values"].ravel(), s["rig"].leg_rigidity))
    return out


def _refine_rows(space, settings, u0, side, refine_iter, on_progress=None) -> list[tuple]:
    """One Nelder-Mead refinement from ``u0``: the rows of every rig it evaluated, in order."""
    from scipy.optimize import minimize

    rows: list[tuple] = []

    def objective(u):
        s = score_rig(space.rig(u, side), space, settings)
        rows.append((np.clip(u, 0, 1), side, s["rms"], s["max_abs"], s["min_improvement"], s["values"].ravel(),
                     s["rig"].leg_rigidity, "refine"))  # fmt: skip
        if on_progress is not None:
            on_progress(1)
        # leaving the unit cube is penalised smoothly so the simplex comes back
        return s["rms"] + 10.0 * float(np.sum(np.clip(u - 1, 0, None) + np.clip(-u, 0, None)))

    minimize(
        objective,
        u0,
        method="Nelder-Mead",
        options={"maxfev": refine_iter, "xatol": 1e-3, "fatol": 1e-5, "initial_simplex": _simplex(u0)},
    )
    return rows


def _refine_task(args) -> list[tuple]:
    return _refine_rows(*args)


@dataclass(frozen=True)
class CalibrationResult:
    """Outcome of :func:`calibrate`.

    Attributes
    ----------
    samples : dict of arrays
        Every evaluated rig (LHS samples and refinement steps): parameters, EA, the six index
        values, ``rms``, ``max_abs``, ``min_improvement``, ``stage``.
    best : dict
        :func:`score_rig` of the rig with the lowest residual.
    best_ordering : dict
        :func:`score_rig` of the rig with the largest smallest improvement of x_opt over x_init.
    """

    samples: dict[str, np.ndarray]
    best: dict
    best_ordering: dict


def calibrate(
    space: CalibrationSpace | None = None,
    *,
    n_samples: int = 2000,
    refine: int = 4,
    refine_iter: int = 150,
    seed: int = 0,
    jobs: int = 1,
    scheduler=None,
    settings: IndexSettings | None = None,
    on_progress: Callable[[int], None] | None = None,
) -> CalibrationResult:
    """Search the rig parameters for the closest match to Table 4 (see module docstring).

    Parameters
    ----------
    space : CalibrationSpace, optional
    n_samples : int
        Latin-hypercube samples per loading side.
    refine : int
        Nelder-Mead refinements, started from the best samples (0: none).
    refine_iter : int
        Largest number of objective evaluations per refinement.
    seed : int
        Seed of the Latin hypercube (``numpy.random.default_rng(seed)``).
    jobs : int
        Worker processes for the sampling stage and the refinements (one task each).
    scheduler : Scheduler or str, optional
        Where they run instead (:mod:`hexaload.execution`). The result does not depend on it.
    on_progress : callable, optional
        Called with the number of rigs evaluated.
    """
    from scipy.stats import qmc

    check_size(n_samples, "n_samples", MAX_MONTE_CARLO, 2048, items="rigs per loading side")
    if refine < 0:
        raise ValueError(f"refine must be non-negative, got {refine}")
    space = CalibrationSpace() if space is None else space
    rng = np.random.default_rng(seed)
    points = []
    for side in space.loading_sides:
        lhs = qmc.LatinHypercube(d=len(CONTINUOUS_PARAMETERS), seed=rng).random(n_samples)
        points += [(u, side) for u in lhs]
    chunk = 16
    tasks = [(space, points[i : i + chunk], settings) for i in range(0, len(points), chunk)]
    done = None if on_progress is None else (lambda t, _r: on_progress(len(t[1])))
    names = [f"rigs {i}-{min(i + chunk, len(points)) - 1}" for i in range(0, len(points), chunk)]
    with resolve(scheduler, jobs) as sched:
        scored = [s for part in sched.map(_score_task, tasks, on_done=done, names=names) for s in part]

        rows = [(u, side, *s, "lhs") for (u, side), s in zip(points, scored, strict=True)]
        order = np.argsort([r[2] for r in rows])
        starts = [(rows[k][0], rows[k][1]) for k in order[:refine]]
        if sched.serial or len(starts) <= 1:  # in-process: progress per evaluation
            for u0, side in starts:
                rows += _refine_rows(space, settings, u0, side, refine_iter, on_progress)
        else:  # the refinements are independent: one task each, rows kept in start order
            rtasks = [(space, settings, u0, side, refine_iter) for u0, side in starts]
            rdone = None if on_progress is None else (lambda _t, r: on_progress(len(r)))
            rnames = [f"refinement {k + 1} ({side})" for k, (_u, side) in enumerate(starts)]
            for part in sched.map(_refine_task, rtasks, on_done=rdone, names=rnames):
                rows += part

    bounds = space.bounds()
    U = np.array([r[0] for r in rows])
    vals = bounds[:, 0] + U * (bounds[:, 1] - bounds[:, 0])
    samples = {name: vals[:, j] for j, name in enumerate(CONTINUOUS_PARAMETERS)}
    samples["loading_side"] = np.array([r[1] for r in rows], dtype=object)
    samples["leg_rigidity"] = np.array([r[6] for r in rows])
    V = np.array([r[5] for r in rows])
    for j, name in enumerate(("wsi_init", "gsi_init", "gli_init", "wsi_opt", "gsi_opt", "gli_opt")):
        samples[name] = V[:, j]
    samples["rms"] = np.array([r[2] for r in rows])
    samples["max_abs"] = np.array([r[3] for r in rows])
    samples["min_improvement"] = np.array([r[4] for r in rows])
    samples["stage"] = np.array([r[7] for r in rows], dtype=object)

    i_best = int(np.argmin(samples["rms"]))
    i_ord = int(np.argmax(samples["min_improvement"]))
    best = score_rig(space.rig(U[i_best], rows[i_best][1]), space, settings)
    best_ord = score_rig(space.rig(U[i_ord], rows[i_ord][1]), space, settings)
    return CalibrationResult(samples=samples, best=best, best_ordering=best_ord)


def _simplex(u0: np.ndarray, step: float = 0.08) -> np.ndarray:
    """Initial Nelder-Mead simplex around ``u0`` that stays inside the unit cube."""
    n = u0.size
    simplex = np.tile(u0, (n + 1, 1))
    for j in range(n):
        simplex[j + 1, j] = u0[j] + step if u0[j] + step <= 1 else u0[j] - step
    return simplex


# ---------------------------------------------------------------------------------------------
# Report

_INDEX = (("WSI (deg)", 0), ("GSI (kN/um)", 1), ("GLI", 2))


def _table(score: dict) -> str:
    rows = []
    for i, name in enumerate(("baseline", "paper-optimum")):
        for label, j in _INDEX:
            paper = PAPER_TABLE4[name][j]
            ours = score["values"][i, j]
            rows.append([name, label, paper, ours, f"{100 * score['rel_error'][i, j]:+.1f} %"])
    return table_to_markdown(["design", "index", "paper (Table 4)", "hexaload", "relative error"], rows)


def _rig_lines(rig) -> str:
    return "\n".join(f"- `{k}` = {v!r}" for k, v in rig.model_dump().items()) + "\n"


def calibration_markdown(result, *, n_samples: int, seed: int) -> str:
    """Report: the closest rig, its six values beside the paper's, and the ordering question."""
    best, ordm = result.best, result.best_ordering
    imp = best["values"][1] / best["values"][0] - 1
    imp_o = ordm["values"][1] / ordm["values"][0] - 1
    n = len(result.samples["rms"])
    text = [
        "# Calibration of the rig defaults (SPEC §8)\n\n",
        f"{n} rigs evaluated ({n_samples} Latin-hypercube samples per loading side, seed {seed}, "
        "then Nelder-Mead refinement). EA is fitted in closed form for each rig.\n\n",
        "## Closest rig to Table 4\n\n",
        f"Residual: RMS relative error {100 * best['rms']:.1f} %, largest {100 * best['max_abs']:.1f} %.\n\n",
        _rig_lines(best["rig"]),
        "\n",
        _table(best),
        "\n",
        "Improvement of x_opt over x_init under this rig: "
        + ", ".join(f"{k} {100 * v:+.1f} %" for k, v in zip(("WSI", "GSI", "GLI"), imp, strict=True))
        + " (paper: +45.4 %, +15.4 %, +27.1 %).\n",
        "\n## Can any rig make x_opt better than x_init on all three indices?\n\n",
    ]
    if ordm["min_improvement"] > 0:
        text.append(
            "Yes: the rig below gives improvements "
            + ", ".join(f"{k} {100 * v:+.1f} %" for k, v in zip(("WSI", "GSI", "GLI"), imp_o, strict=True))
            + f" (its Table-4 residual: RMS {100 * ordm['rms']:.1f} %).\n\n"
        )
    else:
        text.append(
            "No rig among those evaluated does: the best smallest improvement is "
            f"{100 * ordm['min_improvement']:+.1f} % ("
            + ", ".join(f"{k} {100 * v:+.1f} %" for k, v in zip(("WSI", "GSI", "GLI"), imp_o, strict=True))
            + ").\n\n"
        )
    text += [_rig_lines(ordm["rig"]), "\n", _table(ordm)]
    return "".join(text)


def score_markdown(score: dict) -> str:
    """The six values of one rig beside the paper's, with the residual."""
    imp = score["values"][1] / score["values"][0] - 1
    return "".join(
        [
            f"Residual against Table 4: RMS relative error {100 * score['rms']:.1f} %, "
            f"largest {100 * score['max_abs']:.1f} %.\n\n",
            _table(score),
            "\nImprovement of x_opt over x_init: "
            + ", ".join(f"{k} {100 * v:+.1f} %" for k, v in zip(("WSI", "GSI", "GLI"), imp, strict=True))
            + " (paper: +45.4 %, +15.4 %, +27.1 %).\n",
        ]
    )


def write_calibration(result: CalibrationResult, out, *, space: CalibrationSpace, settings: dict[str, Any], seed: int) -> str:
    """Write ``samples.csv``, ``best_rig.toml``, ``ordering_rig.toml``, ``report.md`` and
    ``run.json`` into folder ``out``; returns the report (Markdown)."""
    from pathlib import Path

    import tomli_w

    from hexaload.io import atomic_write_text, write_csv
    from hexaload.runs.metadata import write_run_info

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    write_csv(out / "samples.csv", result.samples)
    atomic_write_text(out / "best_rig.toml", tomli_w.dumps({"rig": result.best["rig"].model_dump()}))
    atomic_write_text(out / "ordering_rig.toml", tomli_w.dumps({"rig": result.best_ordering["rig"].model_dump()}))
    report = calibration_markdown(result, n_samples=settings["samples"], seed=seed)
    atomic_write_text(out / "report.md", report)
    write_run_info(out, command="calibrate", config={"space": space, **settings}, seed=seed)
    return report
