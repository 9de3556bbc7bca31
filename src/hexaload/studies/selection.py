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
       :mod:`hexaload.studies.schemes`);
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

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from hexaload import paper
from hexaload.io.jsonio import dumps
from hexaload.model.design import Design, Rig
from hexaload.model.indices import IndexSettings
from hexaload.model.vocabulary import GENE_NAMES, OBJECTIVE_LABELS, OBJECTIVES
from hexaload.optimisation.pareto import nondominated
from hexaload.optimisation.ranking import rank_front
from hexaload.optimisation.selection import SELECTION_RULES, VALUE_SOURCES, improvements, select_index, validation_stats
from hexaload.runs.mechanism import RunFront, read_run_front
from hexaload.validation import check_int, check_option

__all__ = [
    "N_VALIDATION",
    "Selection",
    "run_rig_and_settings",
    "select_design",
    "selection_markdown",
    "table4_markdown",
    "table4_rows",
    "write_selection",
]

#: Number of Pareto-region validation points (paper Figure 9).
N_VALIDATION = 50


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
    pb, po = paper.TABLE4["baseline"], paper.TABLE4["paper-optimum"]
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
    cols["paper_improvement_pct"] = [paper.IMPROVEMENTS_PCT[o] for o in OBJECTIVES]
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
                "baseline": dict(zip(OBJECTIVES, paper.TABLE4["baseline"], strict=True)),
                "optimised": dict(zip(OBJECTIVES, paper.TABLE4["paper-optimum"], strict=True)),
                "improvement_pct": paper.IMPROVEMENTS_PCT,
                "validation_mean_rel_error_pct": paper.VALIDATION_MRE_PCT,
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
    scheduler=None,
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
    scheduler : Scheduler or str, optional
        Where the re-evaluation runs instead (:mod:`hexaload.execution`).
    n_validation : int
        Pareto-region points of Figure 9 (50).
    baseline : Design, optional
        Default ``Design.from_name("baseline")`` (x_init).
    wsi_min : float, optional
        Default: the run's constraint threshold.
    """
    from hexaload.optimisation.problem import FullModelProblem

    check_option(rule, "rule", SELECTION_RULES)
    check_option(values, "values", VALUE_SOURCES)
    check_int(n_validation, "n_validation", 1)
    front = run_dir if isinstance(run_dir, RunFront) else read_run_front(run_dir)
    run_rig, run_settings = run_rig_and_settings(front)
    rig = run_rig if rig is None else rig
    settings = run_settings if settings is None else settings
    extra = front.info.get("config", {}).get("extra") or {}
    if wsi_min is None:
        wsi_min = float(extra.get("wsi_min_deg", 25.0))
    base = (Design.from_name("baseline") if baseline is None else baseline).to_array()

    full_problem = FullModelProblem(rig, settings, jobs=jobs, scheduler=scheduler, wsi_min=wsi_min)
    try:
        evaluated = full_problem.objectives(np.vstack([front.X, base[None, :]]))
    finally:
        full_problem.close()
    front_full, baseline_full = evaluated[:-1], evaluated[-1]
    feasible_full = front_full[:, 0] >= wsi_min
    nd_mask = np.zeros(len(front_full), dtype=bool)
    feas_idx = np.flatnonzero(feasible_full)
    nd_mask[feas_idx[nondominated(-front_full[feas_idx])]] = True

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
        nondominated_full=nd_mask,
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
                f"{paper.VALIDATION_MRE_PCT[o]:.2f} %",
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
    from hexaload.io import atomic_write_text, save_figure, staged_dir, write_csv
    from hexaload.runs.metadata import write_run_info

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
        atomic_write_text(tmp / "selected.json", dumps(sel.summary(), indent=2) + "\n")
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
            st["paper_mean_rel_error_pct"].append(paper.VALIDATION_MRE_PCT[o])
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

        from hexaload.plotting.fronts import validation_figure

        what = "MARS surrogate" if f.model == "surrogate" else f"{f.model} model (run values)"
        fig = validation_figure(f.objectives[sel.validation], sel.front_full[sel.validation], sel.stats, what=what, title=f.label)
        save_figure(fig, tmp / "figure9.png")
        atomic_write_text(tmp / "summary.md", selection_markdown(sel))
        write_run_info(tmp, command=command, config=config or {"run": str(f.run_dir), "rule": sel.rule}, seed=None)
    return [out_dir / n for n in names]
