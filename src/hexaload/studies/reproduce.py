"""``hexaload reproduce``: the paper's whole study on the built-in default rig, resumably.

The study runs as a sequence of stages, each writing into its own sub-folder of the run
folder and leaving a ``summary.md``. ``stages.json`` records which stages are done (with
their durations); running again continues after the last finished stage, so an interrupted
study loses at most the stage it was in (the long stages checkpoint themselves as well).
``report.md`` collects every stage's summary; ``report.html`` (:mod:`hexaload.studies.report`)
holds the same tables with interactive figures.

Every stage shares one scheduler (:mod:`hexaload.execution`; default ``local:<jobs>``, a warm
pool of two worker processes): the samples and every full-model verification are split into
chunks of designs, the MARS fits are tasks, and the independent runs (the four schemes, the 40
runs of Table 3, the single-objective runs) are one task each. The scheduler is not part of the
study's settings: a study started on one scheduler continues on another, with the same tables.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from pydantic import BaseModel, ConfigDict, Field

from hexaload import paper
from hexaload.io import atomic_write_text
from hexaload.io.jsonio import dumps
from hexaload.model.design import Design, Rig
from hexaload.runs.guard import output_guard
from hexaload.runs.metadata import write_run_info
from hexaload.runs.steps import StepLog, check_stage_names, run_stages

__all__ = ["STAGES", "ReproduceSettings", "reproduce"]

STATUS = "stages.json"
REPORT = "report.md"


class ReproduceSettings(BaseModel):
    """Settings of the study (defaults: the paper's sizes)."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    seed: int = Field(1, ge=0, description="base seed; stages derive theirs from it")
    jobs: int = Field(2, ge=1, le=64, description="worker processes when no scheduler is given (not a setting of the study)")
    quick: bool = Field(False, description="small sizes for a smoke test (minutes → seconds)")
    workspace_phi_step_deg: float = Field(2.0, gt=0, le=30)
    posture_phi_step_deg: float = Field(5.0, gt=0, le=30)

    def sized(self, full, quick):
        """``full`` normally, ``quick`` in a smoke test."""
        return quick if self.quick else full


@dataclass
class Context:
    """What stages share: the run folder, the rig, the settings and earlier stages' results."""

    out: Path
    rig: Rig
    settings: ReproduceSettings
    show_progress: bool
    scheduler: Any = None
    results: dict[str, Any] = field(default_factory=dict)

    def stage_dir(self, name: str) -> Path:
        d = self.out / name
        d.mkdir(parents=True, exist_ok=True)
        return d


def _embed(path: Path) -> str:
    """A Markdown file's text for the report, its headings moved two levels down."""
    lines = path.read_text(encoding="utf-8").strip().splitlines()
    return "\n".join("##" + ln if ln.startswith("#") else ln for ln in lines)


# ----------------------------------------------------------------------------------------------
# stages: each returns (summary markdown, result to share with later stages (JSON-able))


def _stage_indices(ctx: Context):
    from hexaload.model.evaluate import index_records
    from hexaload.studies.calibration import score_markdown, score_rig

    d = ctx.stage_dir("01_indices")
    labels = ["baseline", "paper-optimum"]
    records = index_records(labels, [Design.from_name(n) for n in labels], ctx.rig)
    atomic_write_text(d / "indices.json", dumps(records, indent=2) + "\n")
    text = "## Indices of the paper's designs (SPEC §5) against Table 4\n\n" + score_markdown(
        score_rig(ctx.rig, refit_rigidity=False)
    )
    text += "\nWSI limits: " + "; ".join(
        f"{r['label']}: {r['wsi_limit']['constraint']} at phi = {r['wsi_limit']['azimuth_deg']:g} deg"
        + (f" (leg {r['wsi_limit']['leg']})" if r["wsi_limit"]["leg"] else "")
        for r in records
    ) + ".\n"
    return text, {"records": records}


def _stage_workspace(ctx: Context):
    from hexaload.studies.workspace import write_workspace_outputs

    d = ctx.stage_dir("02_workspace")
    labels = ["baseline", "paper-optimum"]
    write_workspace_outputs(
        d, labels, [Design.from_name(n) for n in labels], ctx.rig, phi_step_deg=ctx.settings.workspace_phi_step_deg
    )
    text = (
        "## Workspace (Figures 2 and 10)\n\n"
        "![Figure 2](02_workspace/figure2_workspace.png)\n\n![Figure 10](02_workspace/figure10_workspace.png)\n"
    )
    return text, {}


def _stage_posture(ctx: Context):
    from hexaload.studies.posture import compare_posture, run_compare_posture

    d = ctx.stage_dir("03_posture")
    lines = ["## Fixed posture against posture adjustment (Figure 3, SPEC §9)\n\n"]
    out = {}
    for name in ("baseline", "paper-optimum"):
        design = Design.from_name(name)
        comp = compare_posture(
            design, ctx.rig, phi_step_deg=ctx.settings.posture_phi_step_deg, show_progress=ctx.show_progress
        )
        run_compare_posture(
            comp, d / name, name=name, command="reproduce posture",
            config={"design": name, "rig": ctx.rig, "phi_step_deg": ctx.settings.posture_phi_step_deg},
        )
        s = comp.summary()["feasible"]
        if s is None:
            lines.append(f"- {name}: no feasible cell on the grid\n")
            continue
        a = s["largest_reduction_at"]
        lines.append(
            f"- {name}: largest reduction of the peak leg force {s['largest_reduction_N']:.0f} N "
            f"(phi {a['phi_deg']:g} deg, psi {a['psi_deg']:g} deg); largest increase {max(s['largest_increase_N'], 0.0) + 0.0:.0f} N "
            f"(paper: up to {paper.POSTURE_MAX_REDUCTION_N:.0f} N reduction)\n"
        )
        out[name] = {"largest_reduction_N": s["largest_reduction_N"], "largest_increase_N": s["largest_increase_N"]}
    lines.append("\n![Figure 3, baseline](03_posture/baseline/posture_reduction.png)\n")
    return "".join(lines), out


def _stage_sample(ctx: Context):
    from hexaload.io import progress
    from hexaload.runs.sampling import sample_designs

    d = ctx.stage_dir("04_samples")
    st = ctx.settings
    n = st.sized(1000, 120)
    out = {}
    for role, seed in (("train", st.seed), ("holdout", st.seed + 1)):
        with progress(f"sampling {role} designs", n, enabled=ctx.show_progress) as bar:
            res = sample_designs(d / f"{role}.csv", n, seed, rig=ctx.rig, scheduler=ctx.scheduler, on_progress=bar.advance)
        out[role] = {"path": str(res.path), "n": n, "seed": seed, "nan_rows": res.nan_rows}
    text = (
        "## Training and hold-out samples (SPEC §6)\n\n"
        f"Latin hypercubes of {n} designs each over the design box, evaluated with the full model: "
        f"training seed {st.seed}, hold-out seed {st.seed + 1} (`04_samples/`); "
        f"rows without a home pose: {out['train']['nan_rows']} / {out['holdout']['nan_rows']}.\n"
    )
    return text, out


def _stage_fit(ctx: Context):
    from hexaload.studies.fit import run_fit

    d = ctx.out / "05_surrogates"
    samples = ctx.out / "04_samples"
    rep = run_fit(samples / "train.csv", samples / "holdout.csv", d, scheduler=ctx.scheduler, command="reproduce fit")
    table1 = _embed(d / "table1.md")
    hold = _embed(d / "holdout_metrics.md")
    text = (
        "## MARS surrogates: Table 1 and Figure 5 (SPEC §6)\n\n"
        + table1.strip()
        + "\n\nHold-out set:\n\n"
        + hold.strip()
        + "\n\n![Figure 5](05_surrogates/figure5_residuals.png)\n"
    )
    return text, {"folder": str(d), "cv_r2": {o: rep.cv.metrics[o]["r2"] for o in rep.cv.metrics}}


def _stage_sensitivity(ctx: Context):
    from hexaload.studies.sensitivity import run_sensitivity

    d = ctx.out / "05_surrogates"
    rep = run_sensitivity(d, seed=ctx.settings.seed, sobol_n=ctx.settings.sized(4096, 256), command="reproduce sensitivity")
    rankings = _embed(d / "rankings.md")
    eta = rep.eta["eta"]
    rows = "\n".join(f"| {k} | " + " | ".join(f"{v:.3f}" for v in eta[k]) + " |" for k in ("unweighted", "gsi", "wsi", "gli"))
    text = (
        "## Sensitivity and distribution indices (Figure 6, Eq. 22)\n\n"
        + rankings.strip()
        + "\n\nη per gene (rod_length, theta_platform, theta_base, radius_ratio, stroke), "
        + f"normalisation `{rep.eta['normalisation']}`, c = {rep.eta['c']:g}:\n\n"
        + "| scheme | L_rod | θ1 | θ2 | r/R | δl |\n|---|---|---|---|---|---|\n"
        + rows
        + "\n\n![Figure 6](05_surrogates/figure6_importance.png)\n"
    )
    return text, {"eta": {k: list(map(float, v)) for k, v in eta.items()}}


_SCHEMES = ("unweighted", "gsi", "wsi", "gli")


def _stage_optimize(ctx: Context):
    from hexaload.optimisation.problem import make_problem
    from hexaload.optimisation.schemes import load_scheme
    from hexaload.runs.mechanism import prepare_scheme, run_scheme
    from hexaload.runs.nsga2 import compute_nsga2, record_nsga2
    from hexaload.surrogate.surrogates import SurrogateSet

    st = ctx.settings
    models = ctx.out / "05_surrogates"
    surrogates = SurrogateSet.load(models)
    pop, gen = st.sized(200, 40), st.sized(100, 12)
    out = {}
    problem = make_problem("surrogate", surrogates=surrogates, rig=ctx.rig)
    sched = ctx.scheduler
    if sched is None or sched.serial:
        for scheme in _SCHEMES:
            d = ctx.out / "06_optimisation" / scheme
            t0 = time.perf_counter()
            res = run_scheme(
                problem, load_scheme(scheme, models / "eta.json"), d, seed=st.seed, pop_size=pop, n_gen=gen,
                rig=ctx.rig, resume=True, show_progress=ctx.show_progress, command="reproduce optimize",
            )
            out[scheme] = {"run_dir": str(d), "front": int(len(res.front)), "seconds": time.perf_counter() - t0}
    else:  # the four runs are independent: one task each, recorded here as they come back
        prepared = {
            scheme: prepare_scheme(problem, load_scheme(scheme, models / "eta.json"), ctx.out / "06_optimisation" / scheme,
                                   seed=st.seed, pop_size=pop, n_gen=gen, rig=ctx.rig, resume=True,
                                   command="reproduce optimize")  # fmt: skip
            for scheme in _SCHEMES
        }
        tasks = [prepared[s].task for s in _SCHEMES]

        def record(task, computed) -> None:
            scheme = next(s for s, x in zip(_SCHEMES, tasks, strict=True) if x is task)
            res = record_nsga2(prepared[scheme], computed)
            out[scheme] = {"run_dir": str(res.run_dir), "front": int(len(res.front)), "seconds": computed.seconds}

        sched.map(compute_nsga2, tasks, on_done=record, ordered=False, names=[f"scheme {s}" for s in _SCHEMES])
        out = {s: out[s] for s in _SCHEMES}
    text = (
        "## Sensitivity-weighted NSGA-II on the surrogates (SPEC §7)\n\n"
        f"Population {pop}, {gen} generations, seed {st.seed}, constraint WSI ≥ 25° (surrogate WSI); "
        "SBX and PM use each scheme's per-gene η.\n\n"
        "| scheme | front points | seconds |\n|---|---|---|\n"
        + "".join(f"| {k} | {v['front']} | {v['seconds']:.1f} |\n" for k, v in out.items())
    )
    return text, out


def _stage_compare(ctx: Context):
    from hexaload.studies.schemes import load_and_compare, write_comparison

    d = ctx.out / "07_schemes"
    runs = [ctx.out / "06_optimisation" / s for s in _SCHEMES]
    comp = load_and_compare(runs)
    write_comparison(comp, d, command="reproduce compare-schemes", config={"runs": [str(r) for r in runs]})
    text = (
        "## Comparison of the weighting schemes: Table 2 and Figure 8\n\n"
        + _embed(d / "table2.md")
        + "\n\n![Figure 8](07_schemes/figure8.png)\n"
    )
    return text, {}


def _selection_text(sel, title: str, folder: str) -> str:
    s = sel.summary()["selected"]
    fv = sel.summary()["front_verification"]
    genes = ", ".join(f"{k} {v:.4g}" for k, v in s["design"].items())
    return (
        f"### {title}\n\n"
        f"Selected design: {genes}. Beats `baseline` on all three indices (full model) and feasible: "
        f"**{'yes' if s['beats_baseline_all_three'] else 'no'}**. Front re-evaluated with the full model: "
        f"{fv['n_feasible_full_model']} of {fv['n_front']} points feasible, "
        f"{fv['n_feasible_and_nondominated_full_model']} of those non-dominated.\n\n"
        + _embed(Path(folder) / "table4.md")
        + "\n"
    )


def _stage_select(ctx: Context):
    from hexaload.studies.selection import select_design, write_selection

    run = ctx.out / "06_optimisation" / "gsi"
    parts = ["## Design selection and full-model verification: Figure 9 and Table 4\n\n"]
    out = {}
    for key, rule, values, title in (
        ("paper_rule", "max-gsi", "run", "Paper's rule: highest GSI on the GSI-based front (surrogate values)"),
        ("improving", "max-gsi-improving", "full", "Highest GSI among front points that beat the baseline (full-model values)"),
    ):
        d = ctx.out / "08_selection" / key
        try:
            sel = select_design(run, rule=rule, values=values, rig=ctx.rig, scheduler=ctx.scheduler)
        except ValueError as exc:  # e.g. no front point beats the baseline under the full model
            parts.append(f"### {title}\n\nNo selection: {exc}\n\n")
            out[key] = None
            continue
        write_selection(sel, d, command="reproduce select", config={"run": str(run), "rule": rule, "values": values})
        parts.append(_selection_text(sel, title, str(d)) + "\n")
        out[key] = {"design": sel.design.tolist(), "full": sel.full_objectives.tolist(), "beats_baseline": sel.beats_baseline}
    if out.get("paper_rule"):
        parts.append("![Figure 9](08_selection/paper_rule/figure9.png)\n")
    return "".join(parts), out


def _stage_refine(ctx: Context):
    from hexaload.io import table_to_markdown
    from hexaload.optimisation.schemes import load_scheme
    from hexaload.studies.refinement import refine_surrogates
    from hexaload.studies.selection import select_design, write_selection
    from hexaload.surrogate.fitting import read_samples

    st = ctx.settings
    d = ctx.out / "09_refinement"
    train = read_samples(ctx.out / "04_samples" / "train.csv", role="training")
    pop, gen, rounds = st.sized(200, 30), st.sized(100, 8), st.sized(4, 2)
    res = refine_surrogates(
        train.X, train.Y, load_scheme("gsi", ctx.out / "05_surrogates" / "eta.json"), d, rounds=rounds, seed=st.seed,
        pop_size=pop, n_gen=gen, rig=ctx.rig, scheduler=ctx.scheduler, show_progress=ctx.show_progress,
    )
    keys = ["round", "rows_fitted", "front", "feasible_full", "beat_baseline_full", "bias_wsi_deg", "rmse_wsi_deg"]
    text = [
        "## Surrogate refinement (beyond the paper)\n\n",
        f"{rounds} rounds of: fit MARS on all data so far, GSI-based NSGA-II ({pop} × {gen}) on it, full-model "
        "evaluation of the front, which joins the data. The surrogate's WSI bias on its own front, and how many "
        "front points are feasible and better than the baseline under the full model:\n\n",
        table_to_markdown(keys, [[r[k] for k in keys] for r in res.rounds]),
        "\n",
    ]
    out = {"rounds": res.rounds}
    try:
        sel = select_design(res.last_run, rule="max-gsi-improving", values="full", rig=ctx.rig, scheduler=ctx.scheduler)
    except ValueError as exc:
        text.append(f"Last round, rule max-gsi-improving: no selection ({exc}).\n")
        out["improving"] = None
    else:
        write_selection(sel, d / "improving", command="reproduce refine select", config={"run": str(res.last_run)})
        text.append(_selection_text(sel, "Last round, rule max-gsi-improving (full-model values)", str(d / "improving")))
        out["improving"] = {"design": sel.design.tolist(), "full": sel.full_objectives.tolist(), "beats_baseline": sel.beats_baseline}
    return "".join(text), out


def _stage_direct(ctx: Context):
    from hexaload.optimisation.problem import make_problem
    from hexaload.optimisation.schemes import load_scheme
    from hexaload.runs.mechanism import run_scheme
    from hexaload.studies.selection import select_design, write_selection

    st = ctx.settings
    pop, gen = st.sized(200, 30), st.sized(100, 8)
    d = ctx.out / "10_direct"
    problem = make_problem("full", rig=ctx.rig, scheduler=ctx.scheduler)
    t0 = time.perf_counter()
    run_scheme(
        problem, load_scheme("gsi", ctx.out / "05_surrogates" / "eta.json"), d / "run", seed=st.seed, pop_size=pop,
        n_gen=gen, rig=ctx.rig, resume=True, show_progress=ctx.show_progress, command="reproduce direct",
    )
    seconds = time.perf_counter() - t0
    text = [
        "## Direct NSGA-II on the full model\n\n",
        f"GSI-based scheme, population {pop}, {gen} generations, scheduler {ctx.scheduler or 'local:1'}: "
        f"{seconds:.0f} s for {pop * gen} full-model evaluations (the paper's direct run: about {paper.DIRECT_RUN_HOURS:.0f} h).\n\n",
    ]
    out = {"seconds": seconds}
    for key, rule in (("paper_rule", "max-gsi"), ("improving", "max-gsi-improving")):
        try:
            sel = select_design(d / "run", rule=rule, values="full", rig=ctx.rig, scheduler=ctx.scheduler)
        except ValueError as exc:
            text.append(f"### rule {rule}\n\nNo selection: {exc}\n\n")
            out[key] = None
            continue
        write_selection(sel, d / key, command="reproduce select", config={"run": str(d / "run"), "rule": rule})
        text.append(_selection_text(sel, f"rule {rule}", str(d / key)) + "\n")
        out[key] = {"design": sel.design.tolist(), "full": sel.full_objectives.tolist(), "beats_baseline": sel.beats_baseline}
    return "".join(text), out


def _stage_optimisers(ctx: Context):
    from hexaload.optimisation.problem import mechanism_problem
    from hexaload.studies.optimisers import run_optimiser_study

    st = ctx.settings
    d = ctx.out / "12_optimisers"
    models = ctx.out / "05_surrogates"
    problem, eta, desc = mechanism_problem("surrogate", models=models, eta_file=models / "eta.json", rig=ctx.rig)
    seeds = tuple(range(st.seed, st.seed + st.sized(5, 2)))
    pop, gen = st.sized(200, 30), st.sized(100, 8)
    run_optimiser_study(problem, d, eta=eta, seeds=seeds, pop_size=pop, n_gen=gen, show_progress=ctx.show_progress,
                        description=desc, scheduler=ctx.scheduler)  # fmt: skip
    text = (
        "## NSGA-II schemes against reference optimisers: Table 3 and Figure A1 (SPEC §7)\n\n"
        + _embed(d / "table3.md")
        + "\n\n![Figure A1](12_optimisers/figure_a1.png)\n"
    )
    return text, {"seeds": list(seeds), "pop": pop, "gen": gen}


def _stage_single_objective(ctx: Context):
    from hexaload.optimisation.problem import mechanism_problem
    from hexaload.studies.single_objective import run_single_objective_study

    st = ctx.settings
    d = ctx.out / "13_single_objective"
    models = ctx.out / "05_surrogates"
    problem, eta, desc = mechanism_problem("surrogate", models=models, eta_file=models / "eta.json", rig=ctx.rig)
    seeds = tuple(range(st.seed, st.seed + st.sized(10, 2)))
    sizes = None if not st.quick else {"gli": (16, 6), "gsi": (16, 6), "wsi": (16, 6)}
    run_single_objective_study(problem, d, eta=eta, seeds=seeds, settings=sizes, show_progress=ctx.show_progress,
                               description=desc, scheduler=ctx.scheduler)  # fmt: skip
    text = (
        "## Single-objective study: standard η, weighted η, SA-SBX, Dynamic-PM (Figure 7)\n\n"
        + _embed(d / "summary.md")
        + "\n\n![Figure 7](13_single_objective/figure_7.png)\n"
    )
    return text, {"seeds": list(seeds)}


def _campaign_design(ctx: Context) -> tuple[str, Design]:
    """The design the test campaign is planned for: the first selection that beats the baseline."""
    order = (("direct", "improving"), ("refine", "improving"), ("select", "improving"), ("direct", "paper_rule"), ("select", "paper_rule"))
    for stage, key in order:
        r = (ctx.results.get(stage) or {}).get(key)
        if r and r.get("beats_baseline"):
            return f"{stage}/{key}", Design.from_array(r["design"])
    return "paper-optimum", Design.from_name("paper-optimum")


def _stage_campaign(ctx: Context):
    import numpy as np

    from hexaload.campaign.analysis import analyse, read_log, run_analysis
    from hexaload.campaign.bench import load_bench, simulate, write_measurement
    from hexaload.campaign.plan import build_plan, read_plan, write_plan

    d = ctx.stage_dir("11_campaign")
    label, design = _campaign_design(ctx)
    plan = build_plan(design, ctx.rig)
    cfg = {"design": label, "design_vector": design.to_array().tolist(), "rig": ctx.rig}
    write_plan(plan, d / "plan.csv", command="reproduce campaign plan", config=cfg)
    plan_file = read_plan(d / "plan.csv")
    from hexaload.model.geometry import mechanism

    bench = load_bench()
    seed = ctx.settings.seed
    meas = simulate(mechanism(design, ctx.rig), plan_file, bench, np.random.default_rng(seed))
    write_measurement(meas, d / "measured.csv", command="reproduce campaign simulate", config={**cfg, "bench": bench}, seed=seed)
    log = read_log(d / "measured.csv", plan_file.conditions)
    an = analyse(log, plan_file.conditions)
    run_analysis(an, d / "analysis", command="reproduce campaign analyze", config={"measured": str(d / "measured.csv")})
    n = plan.counts()
    m, g = an.magnitude, an.direction
    ref = paper.CAMPAIGN_RESULTS
    text = (
        "## Loaded-pose test campaign on the virtual bench (Figure 13, SPEC §10)\n\n"
        f"Design: {label} ({', '.join(f'{v:.4g}' for v in design.to_array())}); {n['conditions']} conditions, "
        f"{n['out_of_stroke']} set-points outside the stroke, {n['infeasible']} infeasible poses. "
        f"Virtual bench with the default error model, seed {seed}: magnitude error RMSE {m['rmse']:.3g} N "
        f"(max {m['max']:.3g} N), direction error RMSE {g['rmse']:.3g}° (max {g['max']:.3g}°); "
        f"the paper's prototype: {ref['magnitude_rmse_N']:g} N ({ref['magnitude_max_N']:g} N), "
        f"{ref['direction_rmse_deg']:g}° ({ref['direction_max_deg']:g}°).\n\n"
        "![Figure 13](11_campaign/analysis/figure13.png)\n"
    )
    return text, {"design": label, "magnitude": m, "direction": g}


#: The stages, in order: (name, function).
STAGES: list[tuple[str, Callable[[Context], tuple[str, Any]]]] = [
    ("indices", _stage_indices),
    ("workspace", _stage_workspace),
    ("posture", _stage_posture),
    ("sample", _stage_sample),
    ("fit", _stage_fit),
    ("sensitivity", _stage_sensitivity),
    ("optimize", _stage_optimize),
    ("compare", _stage_compare),
    ("select", _stage_select),
    ("refine", _stage_refine),
    ("direct", _stage_direct),
    ("campaign", _stage_campaign),
    ("optimisers", _stage_optimisers),
    ("single_objective", _stage_single_objective),
]


def reproduce(
    out: str | Path,
    rig: Rig | None = None,
    settings: ReproduceSettings | None = None,
    *,
    only: list[str] | None = None,
    redo: bool = False,
    show_progress: bool = True,
    on_stage: Callable[[str, str], None] | None = None,
    scheduler=None,
) -> dict[str, Any]:
    """Run (or continue) the study in folder ``out``.

    Parameters
    ----------
    out : path
        Run folder; created if needed.
    rig, settings : optional
        Defaults: the built-in rig and :class:`ReproduceSettings`.
    only : list of str, optional
        Run just these stages (names of :data:`STAGES`).
    redo : bool
        Run stages again even if ``stages.json`` marks them done. The rig and settings must be
        the recorded ones (a study is never relabelled; other settings need a new folder).
    on_stage : callable, optional
        Called with ``(stage name, "start" | "done" | "skip")``.
    scheduler : Scheduler or str, optional
        Where the work runs (:mod:`hexaload.execution`); default ``local:<settings.jobs>``.
        Not part of the study's settings (the tables do not depend on it).

    Returns
    -------
    dict
        The status: per stage ``done``, ``seconds``, ``result``.
    """
    from hexaload.studies.study_file import load_study

    paper_study = load_study("paper")  # the paper's problem as a study file: its rig unless one is given
    if not paper_study.is_paper:  # pragma: no cover - guards the shipped file
        raise ValueError("the built-in study 'paper' does not describe the paper's problem")
    rig = paper_study.rig if rig is None else rig
    settings = ReproduceSettings() if settings is None else settings
    check_stage_names(only, [n for n, _ in STAGES])  # before the guard: nothing is written
    out = Path(out)
    with output_guard(out, kind="reproduce", check_run_folders=False):
        return _reproduce(out, rig, settings, only=only, redo=redo, show_progress=show_progress, on_stage=on_stage,
                          scheduler=scheduler)


def _reproduce(out: Path, rig: Rig, settings: ReproduceSettings, *, only, redo, show_progress, on_stage,
               scheduler) -> dict[str, Any]:
    out.mkdir(parents=True, exist_ok=True)
    log = StepLog(out / STATUS, steps_key="stages")
    config = {"rig": rig.model_dump(), "settings": settings.model_dump(exclude={"jobs"})}
    recorded = log.config
    if isinstance(recorded, dict) and isinstance(recorded.get("settings"), dict):
        recorded["settings"].pop("jobs", None)  # recorded by hexaload 0.1; the worker count is no setting
    # redo reruns stages with the study's own settings; other settings would leave the stages
    # not redone labelled with settings they were not made with, so they are always refused
    log.check_config(config, what=f"{out} holds a study with another rig or settings",
                     hint="use a new folder (redo=True reruns stages with the recorded settings only)")
    log.set_config(config)
    write_run_info(out, command="reproduce", config={**config, "study": "builtin:paper"}, seed=settings.seed)
    from hexaload.execution import resolve

    with resolve(scheduler, None if scheduler is not None else settings.jobs) as sched:
        ctx = Context(out=out, rig=rig, settings=settings, show_progress=show_progress, scheduler=sched)
        _run_stages(ctx, log, only, redo, on_stage)
    status = log.doc
    _write_report(out, status)
    _write_html_report(out)
    return status


def _run_stages(ctx: Context, log: StepLog, only, redo: bool, on_stage) -> None:
    def stage(name: str, fn: Callable[[Context], tuple[str, Any]]) -> Callable[[], Any]:
        def run() -> Any:
            summary, result = fn(ctx)
            atomic_write_text(ctx.out / f"{name}.summary.md", summary)
            return result

        return run

    run_stages(log, [(name, stage(name, fn)) for name, fn in STAGES], results=ctx.results, only=only, redo=redo,
               on_stage=on_stage)  # fmt: skip


def _write_html_report(out: Path) -> None:
    """``report.html`` beside ``report.md``: the interactive report, read from the run folder."""
    from hexaload.studies.report import write_html_report

    write_html_report(out)


def _write_report(out: Path, status: dict[str, Any]) -> None:
    parts = ["# hexaload reproduce\n\n", "Rig and settings: see `run.json`; stage status: `stages.json`.\n\n"]
    for name, _ in STAGES:
        path = out / f"{name}.summary.md"
        if path.exists():
            secs = status["stages"].get(name, {}).get("seconds")
            parts.append(path.read_text(encoding="utf-8").rstrip() + "\n")
            if secs is not None:
                parts.append(f"\n*stage `{name}`: {secs:.1f} s*\n")
            parts.append("\n")
    atomic_write_text(out / REPORT, "".join(parts))
