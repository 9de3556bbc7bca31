"""Design selection from a final front and its full-model verification (paper §3.3, Figure 9,
Table 4; SPEC §7).

Steps of :func:`select_design`:

1. Candidates: the feasible points of the run's final front (``front.csv``).
2. The whole front is re-evaluated with the full model (the run's rig and index settings);
   NaN indices (no home pose) are 0, as in :mod:`hexaload.optimisation.problem`.
3. A selection rule picks one candidate, on the run's own objective values (``values="run"``,
   the paper's procedure: the surrogate's values for a surrogate run) or on the full-model values
   of the points that are feasible under the full model (``values="full"``):

   ``max-gsi`` (default, the paper's rule)
       highest GSI;
   ``max-wsi`` / ``max-gli``
       highest WSI / GLI;
   ``compromise``
       nearest to the ideal point of the front, objectives normalised by the front's ideal and
       nadir (the first point of the ``ideal-distance`` ranking of
       :mod:`hexaload.optimisation.comparison`);
   ``max-gsi-improving``
       highest GSI among the candidates better than the baseline design on all three indices
       (baseline by the full model); an error when there is none.

   Ties are broken by the ideal distance, then by the front order.
4. Figure 9: the 50 Pareto-region points are the top 50 of the front by the ``ideal-distance``
   ranking (the front's own normalisation, run values); for each index, R², bias (mean of
   run − full), RMSE and the mean relative error ``mean(|run − full| / |full|)``.
5. Table 4: baseline against the selected design, both by the full model, improvement
   ``100·(selected − baseline)/baseline`` %, beside the paper's values.
6. Front verification: how many front points are feasible under the full model, and how many
   of those stay non-dominated among them.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from hexaload.model.design import GENE_NAMES, Design, Rig
from hexaload.paper import TABLE4 as PAPER_TABLE4
from hexaload.model.indices import IndexSettings
from hexaload.optimisation.comparison import RunFront, ideal_distance, ideal_nadir, rank_front, read_run_front
from hexaload.surrogate.surrogates import OBJECTIVE_LABELS, OBJECTIVES

__all__ = [
    "PAPER_IMPROVEMENTS",
    "PAPER_VALIDATION_MRE",
    "SELECTION_RULES",
    "VALUE_SOURCES",
    "Selection",
    "improvements",
    "run_rig_and_settings",
    "select_design",
    "select_index",
    "selection_markdown",
    "table4_markdown",
    "table4_rows",
    "validation_stats",
    "write_selection",
]

#: Selection rules (see the module docstring).
SELECTION_RULES = ("max-gsi", "max-wsi", "max-gli", "compromise", "max-gsi-improving")
#: Whose values the rule reads.
VALUE_SOURCES = ("run", "full")
#: The paper's stated improvements of x_opt over x_init, % (Table 4).
PAPER_IMPROVEMENTS: dict[str, float] = {"wsi_deg": 45.4, "gsi_kn_per_um": 15.4, "gli": 27.1}
#: The paper's mean relative errors of MARS on its 50 Pareto-region points, % (§3.3).
PAPER_VALIDATION_MRE: dict[str, float] = {"wsi_deg": 3.65, "gsi_kn_per_um": 1.14, "gli": 2.47}
#: Number of Pareto-region validation points (paper Figure 9).
N_VALIDATION = 50

_MAX_COLUMN = {"max-gsi": 1, "max-wsi": 0, "max-gli": 2, "max-gsi-improving": 1}


def select_index(F, rule: str = "max-gsi", *, reference=None) -> int:
    """Index of the point of ``F`` chosen by ``rule``.

    Parameters
    ----------
    F : array_like, shape (n, 3)
        Candidates' WSI, GSI, GLI (natural sign), all feasible.
    rule : str
        One of :data:`SELECTION_RULES`.
    reference : array_like, shape (3,), optional
        The baseline's indices, required by ``max-gsi-improving`` (a candidate qualifies when
        it is strictly better in all three).

    Raises
    ------
    ValueError
        Unknown rule, no candidates, or no candidate improving on the reference.
    """
    if rule not in SELECTION_RULES:
        raise ValueError(f"rule must be one of {', '.join(SELECTION_RULES)}, got {rule!r}")
    F = np.asarray(F, dtype=float)
    if F.ndim != 2 or F.shape[1] != len(OBJECTIVES):
        raise ValueError(f"F must have shape (n, {len(OBJECTIVES)}), got {F.shape}")
    if len(F) == 0:
        raise ValueError("no feasible candidate to select from")
    ideal, nadir = ideal_nadir([F])
    dist = ideal_distance(F, ideal, nadir)
    order = np.arange(len(F))
    if rule == "compromise":
        return int(np.lexsort((order, dist))[0])
    mask = np.ones(len(F), dtype=bool)
    if rule == "max-gsi-improving":
        if reference is None:
            raise ValueError("rule max-gsi-improving needs the reference (baseline) indices")
        ref = np.asarray(reference, dtype=float).reshape(len(OBJECTIVES))
        mask = np.all(F > ref, axis=1)
        if not mask.any():
            best = ", ".join(f"{OBJECTIVE_LABELS[o]} {F[:, j].max():.4g} (baseline {ref[j]:.4g})" for j, o in enumerate(OBJECTIVES))
            raise ValueError(
                "no front point is better than the baseline in all three indices "
                f"(best on the front: {best}); choose another rule"
            )
    col = _MAX_COLUMN[rule]
    key = np.where(mask, -F[:, col], np.inf)
    return int(np.lexsort((order, dist, key))[0])


def improvements(baseline, selected) -> np.ndarray:
    """``100 · (selected − baseline) / baseline`` per index, shape (3,) (NaN where baseline is 0)."""
    b = np.asarray(baseline, dtype=float)
    s = np.asarray(selected, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(b != 0, 100.0 * (s - b) / np.abs(b), np.nan)


def validation_stats(pred, full) -> dict[str, dict[str, float]]:
    """Agreement of predicted and full-model indices, per objective.

    Parameters
    ----------
    pred, full : array_like, shape (n, 3)

    Returns
    -------
    dict
        ``{objective: {"n", "r2", "bias", "rmse", "mean_rel_error_pct", "max_abs_error"}}``;
        ``r2 = 1 − SS_res/SS_tot`` about the full-model mean (NaN when the full values are all
        equal), ``bias = mean(pred − full)``.
    """
    P = np.asarray(pred, dtype=float)
    T = np.asarray(full, dtype=float)
    if P.shape != T.shape or P.ndim != 2 or P.shape[1] != len(OBJECTIVES):
        raise ValueError(f"pred and full must both have shape (n, {len(OBJECTIVES)}), got {P.shape} and {T.shape}")
    out = {}
    for j, o in enumerate(OBJECTIVES):
        p, t = P[:, j], T[:, j]
        err = p - t
        ss_tot = float(np.sum((t - t.mean()) ** 2)) if len(t) else 0.0
        with np.errstate(divide="ignore", invalid="ignore"):
            rel = np.abs(err) / np.abs(t)
        rel = rel[np.isfinite(rel)]
        out[o] = {
            "n": int(len(t)),
            "r2": float(1.0 - np.sum(err**2) / ss_tot) if ss_tot > 0 else float("nan"),
            "bias": float(err.mean()) if len(t) else float("nan"),
            "rmse": float(np.sqrt(np.mean(err**2))) if len(t) else float("nan"),
            "mean_rel_error_pct": float(100.0 * rel.mean()) if len(rel) else float("nan"),
            "max_abs_error": float(np.abs(err).max()) if len(t) else float("nan"),
        }
    return out


def table4_rows(baseline, selected, selected_run=None) -> dict[str, list[Any]]:
    """Table 4 as columns: index, baseline, selected (full model), improvement %, paper's values.

    Parameters
    ----------
    baseline, selected : array_like, shape (3,)
        Full-model WSI, GSI, GLI.
    selected_run : array_like, shape (3,), optional
        The selected design's indices by the run's model (surrogate), as an extra column.
    """
    b = np.asarray(baseline, dtype=float)
    s = np.asarray(selected, dtype=float)
    imp = improvements(b, s)
    pb, po = PAPER_TABLE4["baseline"], PAPER_TABLE4["paper-optimum"]
    cols: dict[str, list[Any]] = {
        "index": list(OBJECTIVES),
        "baseline": b.tolist(),
        "selected": s.tolist(),
        "improvement_pct": imp.tolist(),
    }
    if selected_run is not None:
        cols["selected_run_model"] = np.asarray(selected_run, dtype=float).tolist()
    cols["paper_baseline"] = list(pb)
    cols["paper_optimised"] = list(po)
    cols["paper_improvement_pct"] = [PAPER_IMPROVEMENTS[o] for o in OBJECTIVES]
    return cols


def table4_markdown(rows: dict[str, list[Any]], *, model: str = "") -> str:
    """Table 4 in Markdown (``rows`` from :func:`table4_rows`)."""
    from hexaload.io.tables import table_to_markdown

    has_run = "selected_run_model" in rows
    header = ["index", "baseline", "selected", "improvement"]
    if has_run:
        header.append(f"selected ({model or 'run'} model)")
    header += ["paper baseline", "paper optimised", "paper improvement"]
    fmt = {"wsi_deg": "{:.2f}", "gsi_kn_per_um": "{:.4f}", "gli": "{:.3f}"}
    out = []
    for i, o in enumerate(rows["index"]):
        f = fmt[o]
        row = [OBJECTIVE_LABELS[o], f.format(rows["baseline"][i]), f.format(rows["selected"][i]), f"{rows['improvement_pct'][i]:+.1f} %"]
        if has_run:
            row.append(f.format(rows["selected_run_model"][i]))
        row += [f"{rows['paper_baseline'][i]:g}", f"{rows['paper_optimised'][i]:g}", f"{rows['paper_improvement_pct'][i]:+.1f} %"]
        out.append(row)
    text = (
        "**Table 4.** Baseline design (x_init) against the selected design, both by the full model; "
        "improvement = 100·(selected − baseline)/baseline, beside the paper's Table 4.\n\n"
    )
    return text + table_to_markdown(header, out)


def _nondominated_max(F: np.ndarray) -> np.ndarray:
    from pymoo.util.nds.non_dominated_sorting import NonDominatedSorting

    if len(F) == 0:
        return np.zeros(0, dtype=int)
    return np.sort(np.asarray(NonDominatedSorting().do(-F, only_non_dominated_front=True), dtype=int))


@dataclass(frozen=True)
class Selection:
    """Result of :func:`select_design` (arrays over the run's feasible front unless noted).

    Attributes
    ----------
    front : RunFront
    rule, values : str
    index : int
        Selected point (index into the front).
    front_full : numpy.ndarray, shape (n, 3)
        Full-model WSI, GSI, GLI of every front point.
    feasible_full : numpy.ndarray of bool, shape (n,)
        ``WSI_full >= wsi_min``.
    nondominated_full : numpy.ndarray of bool, shape (n,)
        Non-dominated (full-model values) among the points feasible under the full model.
    validation : numpy.ndarray of int, shape (n_val,)
        The Pareto-region validation points (Figure 9).
    stats : dict
        :func:`validation_stats` of the validation points (run values against full model).
    stats_front : dict
        The same over the whole front.
    baseline : numpy.ndarray, shape (5,)
    baseline_full : numpy.ndarray, shape (3,)
    wsi_min : float
    rig : Rig
    settings : IndexSettings
    """

    front: RunFront
    rule: str
    values: str
    index: int
    front_full: np.ndarray
    feasible_full: np.ndarray
    nondominated_full: np.ndarray
    validation: np.ndarray
    stats: dict
    stats_front: dict
    baseline: np.ndarray
    baseline_full: np.ndarray
    wsi_min: float
    rig: Rig = field(repr=False)
    settings: IndexSettings = field(repr=False)

    @property
    def design(self) -> np.ndarray:
        """Selected genes, shape (5,)."""
        return self.front.X[self.index]

    @property
    def run_objectives(self) -> np.ndarray:
        """Selected design's indices by the run's model, shape (3,)."""
        return self.front.objectives[self.index]

    @property
    def full_objectives(self) -> np.ndarray:
        """Selected design's indices by the full model, shape (3,)."""
        return self.front_full[self.index]

    @property
    def improvement_pct(self) -> np.ndarray:
        """Full-model improvement over the baseline, %, shape (3,)."""
        return improvements(self.baseline_full, self.full_objectives)

    @property
    def beats_baseline(self) -> bool:
        """Better than the baseline in all three full-model indices and feasible (full model)."""
        return bool(np.all(self.full_objectives > self.baseline_full) and self.feasible_full[self.index])

    def summary(self) -> dict[str, Any]:
        """JSON-ready summary (``selected.json``)."""
        f = self.front
        nd_feas = int(np.sum(self.nondominated_full & self.feasible_full))
        return {
            "run_dir": str(f.run_dir),
            "scheme": f.scheme,
            "model": f.model,
            "seed": f.seed,
            "rule": self.rule,
            "values": self.values,
            "wsi_min_deg": self.wsi_min,
            "selected": {
                "front_index": int(self.index),
                "individual": int(f.individual[self.index]),
                "design": dict(zip(GENE_NAMES, self.design.tolist(), strict=True)),
                "run_model": dict(zip(OBJECTIVES, self.run_objectives.tolist(), strict=True)),
                "full_model": dict(zip(OBJECTIVES, self.full_objectives.tolist(), strict=True)),
                "feasible_full_model": bool(self.feasible_full[self.index]),
                "improvement_pct": dict(zip(OBJECTIVES, self.improvement_pct.tolist(), strict=True)),
                "beats_baseline_all_three": self.beats_baseline,
            },
            "baseline": {
                "design": dict(zip(GENE_NAMES, self.baseline.tolist(), strict=True)),
                "full_model": dict(zip(OBJECTIVES, self.baseline_full.tolist(), strict=True)),
            },
            "paper": {
                "baseline": dict(zip(OBJECTIVES, PAPER_TABLE4["baseline"], strict=True)),
                "optimised": dict(zip(OBJECTIVES, PAPER_TABLE4["paper-optimum"], strict=True)),
                "improvement_pct": PAPER_IMPROVEMENTS,
                "validation_mean_rel_error_pct": PAPER_VALIDATION_MRE,
            },
            "front_verification": {
                "n_front": int(len(f.objectives)),
                "n_feasible_full_model": int(self.feasible_full.sum()),
                "n_nondominated_full_model": int(self.nondominated_full.sum()),
                "n_feasible_and_nondominated_full_model": nd_feas,
            },
            "validation": {
                "n_points": int(len(self.validation)),
                "points": f"top {len(self.validation)} of the front by the ideal-distance ranking "
                "(the front's own ideal and nadir, run values)",
                "stats": self.stats,
                "stats_whole_front": self.stats_front,
            },
            "rig": self.rig.model_dump(mode="json"),
            "settings": self.settings.model_dump(mode="json"),
        }


def run_rig_and_settings(front: RunFront) -> tuple[Rig, IndexSettings]:
    """The rig and index settings a run folder records (defaults when it records none)."""
    config = front.info.get("config", {})
    extra = config.get("extra") or {}
    problem = (config.get("problem") or {}).get("config") or {}
    rig_data = problem.get("rig") or extra.get("rig")
    rig = Rig.from_mapping(rig_data, source=f"{front.run_dir}/run.json rig") if rig_data else Rig()
    st_data = problem.get("settings")
    settings = IndexSettings(**st_data) if st_data else IndexSettings()
    return rig, settings


def select_design(
    run_dir: str | Path | RunFront,
    *,
    rule: str = "max-gsi",
    values: str = "run",
    rig: Rig | None = None,
    settings: IndexSettings | None = None,
    jobs: int = 1,
    n_validation: int = N_VALIDATION,
    baseline: Design | None = None,
    wsi_min: float | None = None,
) -> Selection:
    """Select a design from a run's final front and verify it with the full model.

    Parameters
    ----------
    run_dir : path or RunFront
        A finished ``hexaload optimize`` run folder.
    rule : str
        One of :data:`SELECTION_RULES` (default ``max-gsi``, the paper's).
    values : {"run", "full"}
        The rule reads the run's objective values (the paper's procedure), or the full-model
        values of the points feasible under the full model.
    rig, settings : optional
        Full-model rig and index settings; default: those recorded in the run folder.
    jobs : int
        Worker processes for the re-evaluation.
    n_validation : int
        Pareto-region points of Figure 9 (50).
    baseline : Design, optional
        Default ``Design.from_name("baseline")`` (x_init).
    wsi_min : float, optional
        Default: the run's constraint threshold.
    """
    from hexaload.optimisation.problem import FullModelProblem

    if rule not in SELECTION_RULES:
        raise ValueError(f"rule must be one of {', '.join(SELECTION_RULES)}, got {rule!r}")
    if values not in VALUE_SOURCES:
        raise ValueError(f"values must be one of {', '.join(VALUE_SOURCES)}, got {values!r}")
    if isinstance(n_validation, bool) or not isinstance(n_validation, int) or n_validation < 1:
        raise ValueError(f"n_validation must be a positive integer, got {n_validation!r}")
    front = run_dir if isinstance(run_dir, RunFront) else read_run_front(run_dir)
    run_rig, run_settings = run_rig_and_settings(front)
    rig = run_rig if rig is None else rig
    settings = run_settings if settings is None else settings
    extra = front.info.get("config", {}).get("extra") or {}
    if wsi_min is None:
        wsi_min = float(extra.get("wsi_min_deg", 25.0))
    base = (Design.from_name("baseline") if baseline is None else baseline).to_array()

    full_problem = FullModelProblem(rig, settings, jobs=jobs, wsi_min=wsi_min)
    evaluated = full_problem.objectives(np.vstack([front.X, base[None, :]]))
    front_full, baseline_full = evaluated[:-1], evaluated[-1]
    feasible_full = front_full[:, 0] >= wsi_min
    nondominated = np.zeros(len(front_full), dtype=bool)
    feas_idx = np.flatnonzero(feasible_full)
    nondominated[feas_idx[_nondominated_max(front_full[feas_idx])]] = True

    if values == "run":
        cand = np.arange(len(front.objectives))
        F = front.objectives
    else:
        cand = feas_idx
        if len(cand) == 0:
            raise ValueError(f"{front.run_dir}: no front point meets WSI >= {wsi_min:g} deg under the full model")
        F = front_full[cand]
    index = int(cand[select_index(F, rule, reference=baseline_full)])

    validation = rank_front(front.objectives, "ideal-distance")[:n_validation]
    stats = validation_stats(front.objectives[validation], front_full[validation])
    stats_front = validation_stats(front.objectives, front_full)
    return Selection(
        front=front,
        rule=rule,
        values=values,
        index=index,
        front_full=front_full,
        feasible_full=feasible_full,
        nondominated_full=nondominated,
        validation=validation,
        stats=stats,
        stats_front=stats_front,
        baseline=base,
        baseline_full=baseline_full,
        wsi_min=float(wsi_min),
        rig=rig,
        settings=settings,
    )


def _run_column(sel: Selection) -> np.ndarray | None:
    """The selected design's run-model indices, unless the run used the full model itself."""
    return None if sel.front.model == "full" else sel.run_objectives


def _stats_markdown(sel: Selection) -> str:
    from hexaload.io.tables import table_to_markdown

    header = ["index", "n", "R²", "bias", "RMSE", "mean rel. error", "whole front: mean rel. error", "paper mean rel. error"]
    rows = []
    for o in OBJECTIVES:
        s, w = sel.stats[o], sel.stats_front[o]
        rows.append(
            [
                OBJECTIVE_LABELS[o],
                s["n"],
                "n/a" if not np.isfinite(s["r2"]) else f"{s['r2']:.3f}",
                f"{s['bias']:.4g}",
                f"{s['rmse']:.4g}",
                f"{s['mean_rel_error_pct']:.2f} %",
                f"{w['mean_rel_error_pct']:.2f} % (n = {w['n']})",
                f"{PAPER_VALIDATION_MRE[o]:.2f} %",
            ]
        )
    return table_to_markdown(header, rows)


def selection_markdown(sel: Selection) -> str:
    """The human-readable report (``summary.md``)."""
    s = sel.summary()
    f = sel.front
    lines = [
        f"# Design selection: {f.label} front of {f.run_dir}",
        "",
        f"Run: scheme {f.label}, objectives from the {f.model} model, seed {f.seed}; constraint WSI >= {sel.wsi_min:g} deg.",
        f"Rule `{sel.rule}` applied to the {'run model' if sel.values == 'run' else 'full-model'} values "
        f"of {'all feasible front points' if sel.values == 'run' else 'the front points feasible under the full model'}.",
        "",
        "## Selected design",
        "",
    ]
    lines += [f"- `{g}` = {v:.6g}" for g, v in zip(GENE_NAMES, sel.design, strict=True)]
    lines += [
        "",
        f"Feasible under the full model: {'yes' if sel.feasible_full[sel.index] else 'NO'}; "
        f"better than the baseline in all three indices: {'yes' if sel.beats_baseline else 'NO'}.",
        "",
        table4_markdown(table4_rows(sel.baseline_full, sel.full_objectives, _run_column(sel)), model=f.model),
        "## Front verification (full model)",
        "",
    ]
    v = s["front_verification"]
    lines += [
        f"{v['n_front']} feasible front points (run model); under the full model {v['n_feasible_full_model']} meet "
        f"WSI >= {sel.wsi_min:g} deg and {v['n_nondominated_full_model']} of those are non-dominated among them.",
        "",
        f"## Local validation (Figure 9): {len(sel.validation)} Pareto-region points",
        "",
        "Points: the top of the front by the ideal-distance ranking (the front's own ideal and nadir, run values). "
        "bias = mean(run model − full model).",
        "",
        _stats_markdown(sel),
    ]
    return "\n".join(lines) + "\n"


def write_selection(
    sel: Selection, out_dir: str | Path, *, command: str = "select", config: dict[str, Any] | None = None
) -> list[Path]:
    """Write the selection outputs into ``out_dir`` (staged, moved in together).

    Files: ``selected.json``, ``table4.csv``, ``table4.md``, ``validation.csv`` (the Figure 9
    points), ``validation_stats.csv``, ``front_full.csv`` (every front point, run and full
    values, flags), ``figure9.png``, ``summary.md``, ``run.json``.
    """
    from hexaload.io import atomic_write_text, save_figure, staged_dir, write_csv, write_run_info

    out_dir = Path(out_dir)
    f = sel.front
    names = [
        "selected.json",
        "table4.csv",
        "table4.md",
        "validation.csv",
        "validation_stats.csv",
        "front_full.csv",
        "figure9.png",
        "summary.md",
        "run.json",
    ]
    with staged_dir(out_dir) as tmp:
        atomic_write_text(tmp / "selected.json", json.dumps(sel.summary(), indent=2) + "\n")
        rows = table4_rows(sel.baseline_full, sel.full_objectives, _run_column(sel))
        write_csv(tmp / "table4.csv", rows)
        atomic_write_text(tmp / "table4.md", table4_markdown(rows, model=f.model))

        def point_columns(idx: np.ndarray) -> dict[str, Any]:
            cols: dict[str, Any] = {"front_index": idx, "individual": f.individual[idx]}
            for j, g in enumerate(GENE_NAMES):
                cols[g] = f.X[idx, j]
            for j, o in enumerate(OBJECTIVES):
                cols[f"{o}_run"] = f.objectives[idx, j]
                cols[f"{o}_full"] = sel.front_full[idx, j]
            return cols

        val = point_columns(sel.validation)
        val["rank"] = np.arange(1, len(sel.validation) + 1)
        write_csv(tmp / "validation.csv", val)
        st: dict[str, list[Any]] = {"index": [], "n": [], "r2": [], "bias": [], "rmse": [], "mean_rel_error_pct": [],
                                    "max_abs_error": [], "front_mean_rel_error_pct": [], "paper_mean_rel_error_pct": []}
        for o in OBJECTIVES:
            st["index"].append(o)
            for k in ("n", "r2", "bias", "rmse", "mean_rel_error_pct", "max_abs_error"):
                st[k].append(sel.stats[o][k])
            st["front_mean_rel_error_pct"].append(sel.stats_front[o]["mean_rel_error_pct"])
            st["paper_mean_rel_error_pct"].append(PAPER_VALIDATION_MRE[o])
        write_csv(tmp / "validation_stats.csv", st)
        all_idx = np.arange(len(f.objectives))
        fr = point_columns(all_idx)
        fr["feasible_full"] = sel.feasible_full.tolist()
        fr["nondominated_full"] = sel.nondominated_full.tolist()
        in_val = np.zeros(len(all_idx), dtype=bool)
        in_val[sel.validation] = True
        fr["validation_point"] = in_val.tolist()
        fr["selected"] = (all_idx == sel.index).tolist()
        write_csv(tmp / "front_full.csv", fr)

        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        from hexaload.reporting.optimisation_figures import validation_figure

        what = "MARS surrogate" if f.model == "surrogate" else f"{f.model} model (run values)"
        fig = validation_figure(f.objectives[sel.validation], sel.front_full[sel.validation], sel.stats, what=what, title=f.label)
        save_figure(fig, tmp / "figure9.png")
        plt.close(fig)
        atomic_write_text(tmp / "summary.md", selection_markdown(sel))
        write_run_info(tmp, command=command, config=config or {"run": str(f.run_dir), "rule": sel.rule}, seed=None)
    return [out_dir / n for n in names]
