"""``hexaload design``: a designer's whole pipeline on a study file, stage by stage, resumable.

The paper's method, for any design space, objectives and constraints (:mod:`hexaload.studies.study_file`):

1. ``samples``: a Latin hypercube of ``search.samples`` free-variable vectors over the design
   space (seed = the study's seed), evaluated with the full model: every registered index.
2. ``rounds``: round 0 fits one MARS per objective and constrained index on the samples (10-fold
   cross-validated; rows whose indices are undefined are left out and counted), takes the
   per-variable η of ``search.eta`` (paper Eq. 22 from the MARS gcv importance), and runs
   NSGA-II (``search.pop`` × ``search.gen``, seed + round) on the surrogates, every constraint
   by constraint-domination; the final front is evaluated with the full model. Each of the
   ``search.refine_rounds`` further rounds re-fits the surrogates on all data so far plus the
   full-model values of the previous fronts, and runs NSGA-II again (η fixed from round 0).
   With ``search.model = "full"`` there is one round, on the full model, and no surrogate.
3. ``verification``: the last round's front by the full model: every index, which constraints
   each design meets, which designs are non-dominated among those meeting all of them.
4. ``selection``: ``selection.rule`` among the designs that meet every constraint under the full
   model only: ``max:<index>``/``min:<index>``, or ``compromise`` (nearest the ideal point of
   those designs' objectives, normalised by their ideal and nadir). Written to
   ``selected.json`` (genes, complete rig, every index, constraints met), with the comparison
   against ``selection.reference``. When no design meets every constraint, ``selected.json``
   says so and names the constraint violated most often on the final front.
5. ``campaign``: the test-campaign plan (:mod:`hexaload.campaign.plan`) of the selected design.

Run folder::

    DIR/run.json, DIR/stages.json        the study, its settings, the finished stages
    DIR/study.toml                       the study file as read
    DIR/01_samples/samples.csv           free variables, fixed genes, every index
    DIR/02_rounds/round_<k>/             surrogates/ (MARS JSON, cv.csv), run/ (NSGA-II run folder),
                                         front_full.csv (the front by the full model)
    DIR/02_rounds/eta.json               η per free variable and where it came from
    DIR/03_verification/front.csv        the final front, every index, constraints met
    DIR/selected.json                    the selected design (or why there is none)
    DIR/05_campaign/plan.csv             the campaign plan of the selected design
    DIR/report.md                        the study's report

Finished stages (and finished rounds, and the generations of an interrupted NSGA-II run) are
not redone when the same command runs again; another study into the same folder is refused.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from hexaload.io import atomic_write_text, progress, read_numeric_csv, table_to_markdown, write_csv
from hexaload.model.design_space import DesignSpace
from hexaload.model.indices import IndexSettings
from hexaload.model.vocabulary import GENE_NAMES
from hexaload.optimisation.design_problem import (
    UNDEFINED_CONSTRAINT,
    DesignFullModelProblem,
    DesignSurrogateProblem,
    evaluate_space,
)
from hexaload.optimisation.pareto import nondominated
from hexaload.runs.guard import output_guard
from hexaload.runs.metadata import write_run_info
from hexaload.runs.nsga2 import run_nsga2
from hexaload.runs.steps import StepLog, read_step, write_step
from hexaload.studies.study_file import Study
from hexaload.surrogate.fitting import cross_validate, fit_surrogates
from hexaload.validation import check_int

__all__ = ["DESIGN_STAGES", "NO_FEASIBLE_DESIGN", "DesignResult", "run_design_study", "select_verified"]

STATUS = "stages.json"
#: The stages, in order.
DESIGN_STAGES: tuple[str, ...] = ("samples", "rounds", "verification", "selection", "campaign")
#: ``selected.json`` → ``status`` when no design meets every constraint.
NO_FEASIBLE_DESIGN = "no design meets every constraint"
_ROUND_FORMAT = "hexaload.design-round"


def _index_names() -> tuple[str, ...]:
    from hexaload.model.registry import INDICES

    return tuple(INDICES)


@dataclass(frozen=True)
class DesignResult:
    """What :func:`run_design_study` did.

    Attributes
    ----------
    out : pathlib.Path
    selected : dict
        The content of ``selected.json``.
    feasible : bool
        A design meets every constraint under the full model.
    stages : dict
        Per stage: done, seconds, result.
    """

    out: Path
    selected: dict[str, Any]
    feasible: bool
    stages: dict[str, Any] = field(default_factory=dict)


# ---------------------------------------------------------------------------------------------
# Tables


def _table(space: DesignSpace, X: np.ndarray, values: dict[str, np.ndarray], *, extra: dict[str, Any] | None = None):
    """Columns: the free variables, the fixed genes (constant), every index, the WSI limit."""
    cols: dict[str, Any] = dict(extra or {})
    for j, name in enumerate(space.free):
        cols[name] = X[:, j]
    for g, v in space.genes.items():
        cols[g] = np.full(X.shape[0], v)
    for name in _index_names():
        if name in values:
            cols[name] = values[name]
    if "wsi_limit" in values:
        cols["wsi_limit"] = values["wsi_limit"]
    return cols


def _read_table(path: Path, space: DesignSpace) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    names = _index_names()
    cols = read_numeric_csv(path, [*space.free, *names], allow_nan=True)
    n = len(cols[names[0]])
    X = np.column_stack([cols[v] for v in space.free]) if n else np.zeros((0, space.n_free))
    return X, {k: cols[k] for k in names}


# ---------------------------------------------------------------------------------------------
# Stages


@dataclass
class _Context:
    study: Study
    out: Path
    settings: IndexSettings
    jobs: int
    show_progress: bool
    results: dict[str, Any] = field(default_factory=dict)


def _stage_samples(ctx: _Context) -> dict[str, Any]:
    st, space = ctx.study, ctx.study.space
    X = space.lhs(st.search.samples, st.info.seed)
    with progress("design: sampling (full model)", X.shape[0], enabled=ctx.show_progress) as bar:
        values = evaluate_space(space, X, ctx.settings, jobs=ctx.jobs, on_progress=bar.advance)
    d = ctx.out / "01_samples"
    write_csv(d / "samples.csv", _table(space, X, values, extra={"sample": np.arange(X.shape[0])}))
    undefined = int((~np.isfinite(np.column_stack([values[n] for n in st.surrogate_outputs()]))).any(axis=1).sum())
    return {"n": int(X.shape[0]), "seed": st.info.seed, "undefined_rows": undefined}


def _fit_round(study: Study, X: np.ndarray, values: dict[str, np.ndarray], folder: Path, jobs: int, rnd: int):
    outputs = study.surrogate_outputs()
    Y = np.column_stack([values[o] for o in outputs])
    ok = np.all(np.isfinite(Y), axis=1)
    if ok.sum() < max(study.search.folds, 20):
        raise ValueError(
            f"only {int(ok.sum())} of {len(ok)} designs have defined indices; the surrogates need at least "
            f"{max(study.search.folds, 20)} (widen the design space or change the rig)"
        )
    models = fit_surrogates(X[ok], Y[ok], degree=study.search.degree, jobs=jobs, inputs=study.space.free,
                            outputs=outputs, info={"design_round": rnd, "rows": int(ok.sum())})
    cv = cross_validate(X[ok], Y[ok], degree=study.search.degree, folds=study.search.folds, seed=0, jobs=jobs,
                        inputs=study.space.free, outputs=outputs)
    models.save(folder / "surrogates")
    rows = {"index": list(outputs)}
    for key in ("r2", "mse", "nrmse", "gcv"):
        rows[key] = [cv.metrics[o][key] for o in outputs]
    write_csv(folder / "surrogates" / "cv.csv", rows)
    importance = {o: np.asarray(models.models[o].importance("gcv"), dtype=float) for o in outputs}
    return models, {o: cv.metrics[o] for o in outputs}, importance, int((~ok).sum())


def _stage_rounds(ctx: _Context) -> dict[str, Any]:
    st, space = ctx.study, ctx.study.space
    root = ctx.out / "02_rounds"
    X, values = _read_table(ctx.out / "01_samples" / "samples.csv", space)
    surrogate = st.search.model == "surrogate"
    n_rounds = 1 + (st.search.refine_rounds if surrogate else 0)
    eta = None
    eta_doc_path = root / "eta.json"
    summaries = []
    with progress("design: optimisation rounds", n_rounds, enabled=ctx.show_progress) as bar:
        for rnd in range(n_rounds):
            folder = root / f"round_{rnd}"
            config = {"round": rnd, "study": st.settings_record(), "rows": int(X.shape[0])}
            done = read_step(folder / "done.json", config, kind=_ROUND_FORMAT, what="round",
                             hint="use a new output folder")
            if done is not None:
                summaries.append(done["summary"])
                eta = np.asarray(json.loads(eta_doc_path.read_text(encoding="utf-8"))["eta"], dtype=float)
                Xf, vf = _read_table(folder / "front_full.csv", space)
                X = np.vstack([X, Xf])
                values = {k: np.concatenate([values[k], vf[k]]) for k in values}
                bar.advance(1)
                continue
            summary: dict[str, Any] = {"round": rnd, "rows_fitted": int(X.shape[0])}
            if surrogate:
                models, cv, importance, dropped = _fit_round(st, X, values, folder, ctx.jobs, rnd)
                summary["rows_undefined"] = dropped
                summary["cv_r2"] = {k: v["r2"] for k, v in cv.items()}
                problem = DesignSurrogateProblem(space, st.objectives, st.constraints, models)
                if eta is None:
                    eta = st.eta(importance)
                    atomic_write_text(eta_doc_path, json.dumps({
                        "variables": list(space.free), "eta": eta.tolist(), "from": st.search.eta,
                        "index": st.eta_index(),
                        "sensitivity": None if st.eta_index() is None else importance[st.eta_index()].tolist(),
                    }, indent=2) + "\n")
            else:
                problem = DesignFullModelProblem(space, st.objectives, st.constraints, settings=ctx.settings, jobs=ctx.jobs)
                eta = st.eta(None) if st.eta_index() is None else np.full(space.n_free, 20.0)
                atomic_write_text(eta_doc_path, json.dumps({
                    "variables": list(space.free), "eta": eta.tolist(),
                    "from": st.search.eta if st.eta_index() is None else "unweighted (no surrogate to take sensitivities from)",
                    "index": None, "sensitivity": None,
                }, indent=2) + "\n")
            res = run_nsga2(
                problem, folder / "run", seed=st.info.seed + rnd, pop_size=st.search.pop, n_gen=st.search.gen,
                eta_c=eta, eta_m=eta, resume=True, show_progress=False, command="design",
                extra_config={"kind": "hexaload.design-study", "round": rnd, "study": st.info.name},
            )
            Xf = res.front_X
            vf = res_values = evaluate_space(space, Xf, ctx.settings, jobs=ctx.jobs)
            write_csv(folder / "front_full.csv", _table(space, Xf, res_values))
            met = _constraints_met(st, vf)
            summary.update({
                "front": int(Xf.shape[0]),
                "meet_all_constraints_full": int(np.all(list(met.values()), axis=0).sum()) if met else int(Xf.shape[0]),
                "nsga2_evaluations": int(res.n_eval),
            })
            if surrogate:
                pred = problem.index_values(Xf)
                for j, name in enumerate(problem.needed):
                    ok = np.isfinite(vf[name])
                    err = pred[ok, j] - vf[name][ok]
                    summary[f"bias_{name}"] = float(err.mean()) if err.size else math.nan
            write_step(folder / "done.json", config, {"summary": summary}, kind=_ROUND_FORMAT)
            summaries.append(summary)
            X = np.vstack([X, Xf])
            values = {k: np.concatenate([values[k], vf[k]]) for k in values}
            bar.advance(1)
    return {"rounds": summaries, "eta": eta.tolist(), "last_round": n_rounds - 1}


def _constraints_met(study: Study, values: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Per constraint (named ``<index> >= min`` / ``<= max``), whether each design meets it."""
    out = {}
    for c in study.constraints:
        out[_constraint_label(c)] = c.met(values[c.index])
    return out


def _constraint_label(c) -> str:
    parts = []
    if c.min is not None:
        parts.append(f"{c.index} >= {c.min:g}")
    if c.max is not None:
        parts.append(f"{c.index} <= {c.max:g}")
    return " and ".join(parts)


def _stage_verification(ctx: _Context) -> dict[str, Any]:
    st, space = ctx.study, ctx.study.space
    last = ctx.results["rounds"]["last_round"]
    Xf, vf = _read_table(ctx.out / "02_rounds" / f"round_{last}" / "front_full.csv", space)
    met = _constraints_met(st, vf)
    defined = np.all(np.isfinite(np.column_stack([vf[n] for n in st.surrogate_outputs()])), axis=1) if len(Xf) else np.zeros(0, bool)
    all_met = defined & (np.all(np.column_stack(list(met.values())), axis=1) if met else np.ones(len(Xf), bool))
    nd = np.zeros(len(Xf), dtype=bool)
    idx = np.flatnonzero(all_met)
    if idx.size:
        F = np.column_stack([-vf[o.index][idx] if o.sense == "max" else vf[o.index][idx] for o in st.objectives])
        nd[idx[nondominated(F)]] = True
    cols = _table(space, Xf, vf, extra={"front_index": np.arange(len(Xf))})
    for label, m in met.items():
        cols[f"meets: {label}"] = m.tolist()
    cols["meets_all"] = all_met.tolist()
    cols["nondominated_among_feasible"] = nd.tolist()
    write_csv(ctx.out / "03_verification" / "front.csv", cols)
    violated = {label: int((~m).sum()) for label, m in met.items()}
    if not defined.all():
        violated[UNDEFINED_CONSTRAINT] = int((~defined).sum())
    binding = max(violated, key=violated.get) if violated and max(violated.values()) > 0 else None
    return {"front": int(len(Xf)), "meet_all": int(all_met.sum()), "nondominated_feasible": int(nd.sum()),
            "violations": violated, "most_violated": binding}


def select_verified(study: Study, values: dict[str, np.ndarray], feasible: np.ndarray) -> int | None:
    """Index of the design ``study.selection.rule`` picks among the feasible rows (None if none).

    ``values``: full-model indices of the candidates (arrays of length n); ``feasible``: which
    meet every constraint. Ties are broken by the order of the candidates.
    """
    cand = np.flatnonzero(feasible)
    if cand.size == 0:
        return None
    rule = study.selection.rule
    if rule == "compromise":
        F = np.column_stack([values[o.index][cand] * (1.0 if o.sense == "max" else -1.0) for o in study.objectives])
        ideal, nadir = F.max(axis=0), F.min(axis=0)
        span = np.where(ideal > nadir, ideal - nadir, 1.0)
        dist = np.sqrt(np.sum(((ideal - F) / span) ** 2, axis=1))
        return int(cand[np.lexsort((np.arange(cand.size), dist))[0]])
    sense, index = rule.split(":", 1)
    v = values[index][cand]
    key = -v if sense == "max" else v
    return int(cand[np.lexsort((np.arange(cand.size), key))[0]])


def _stage_selection(ctx: _Context) -> dict[str, Any]:
    st, space = ctx.study, ctx.study.space
    Xf, vf = _read_table(ctx.out / "03_verification" / "front.csv", space)
    met = _constraints_met(st, vf)
    defined = np.all(np.isfinite(np.column_stack([vf[n] for n in st.surrogate_outputs()])), axis=1) if len(Xf) else np.zeros(0, bool)
    feasible = defined & (np.all(np.column_stack(list(met.values())), axis=1) if met else np.ones(len(Xf), bool))
    k = select_verified(st, vf, feasible)
    ver = ctx.results["verification"]
    doc: dict[str, Any] = {"study": st.info.name, "rule": st.selection.rule, "source": st.source}
    if k is None:
        doc.update({
            "status": NO_FEASIBLE_DESIGN,
            "selected": None,
            "most_violated_constraint": ver["most_violated"],
            "violations_on_final_front": ver["violations"],
            "front": ver["front"],
        })
    else:
        x = Xf[k]
        rig = space.full_rig(x)
        indices = {n: _json_number(vf[n][k]) for n in _index_names()}
        doc.update({
            "status": "selected",
            "front_index": int(k),
            "variables": dict(zip(space.free, x.tolist(), strict=True)),
            "genes": space.genes_of(x),
            "rig": rig.model_dump(mode="json"),
            "indices": indices,
            "constraints_met": {label: bool(m[k]) for label, m in met.items()},
            "objectives": {o.index: o.sense for o in st.objectives},
        })
        ref = st.reference_design()
        if ref is not None:
            label, xr = ref
            vr = evaluate_space(space, xr[None, :], ctx.settings)
            rv = {n: float(vr[n][0]) for n in _index_names()}
            doc["reference"] = {
                "label": label,
                "genes": space.genes_of(xr),
                "indices": {n: _json_number(v) for n, v in rv.items()},
                "change_pct": {
                    n: _json_number(100.0 * (indices[n] - rv[n]) / abs(rv[n]))
                    if rv[n] != 0.0 and math.isfinite(rv[n]) and indices[n] is not None else None
                    for n in _index_names()
                },
            }
    atomic_write_text(ctx.out / "selected.json", json.dumps(doc, indent=2) + "\n")
    return {"selected": k is not None, "front_index": None if k is None else int(k)}


def _json_number(x: float) -> float | None:
    x = float(x)
    return x if math.isfinite(x) else None


def _stage_campaign(ctx: _Context) -> dict[str, Any]:
    from hexaload.campaign.plan import build_plan, write_plan
    from hexaload.model.design import Design, Rig

    doc = json.loads((ctx.out / "selected.json").read_text(encoding="utf-8"))
    if doc.get("selected", "") is None:
        return {"planned": False}
    design = Design(**doc["genes"])
    rig = Rig.from_mapping(doc["rig"])
    plan = build_plan(design, rig)
    write_plan(plan, ctx.out / "05_campaign" / "plan.csv", command="design campaign plan",
               config={"design": doc["genes"], "rig": doc["rig"], "study": ctx.study.info.name})
    return {"planned": True, **plan.counts()}


_STAGES: dict[str, Callable[[_Context], dict[str, Any]]] = {
    "samples": _stage_samples,
    "rounds": _stage_rounds,
    "verification": _stage_verification,
    "selection": _stage_selection,
    "campaign": _stage_campaign,
}


def run_design_study(
    study: Study,
    out: str | Path,
    *,
    settings: IndexSettings | None = None,
    jobs: int = 1,
    show_progress: bool = True,
    on_stage: Callable[[str, str], None] | None = None,
) -> DesignResult:
    """Run (or continue) the design pipeline of the module docstring in folder ``out``.

    Parameters
    ----------
    study : Study
        From :func:`hexaload.studies.study_file.load_study`.
    out : path
    settings : IndexSettings, optional
        Accuracy of the full model (default: the SPEC's).
    jobs : int
        Worker processes of the full-model evaluations and the fits.
    on_stage : callable, optional
        ``on_stage(name, "start" | "done" | "skip")``.
    """
    jobs = check_int(jobs, "jobs", 1)
    settings = IndexSettings() if settings is None else settings
    out = Path(out)
    with output_guard(out, kind="design", check_run_folders=False):
        return _run_design_study(study, out, settings, jobs, show_progress, on_stage)


def _run_design_study(study, out: Path, settings, jobs, show_progress, on_stage) -> DesignResult:
    out.mkdir(parents=True, exist_ok=True)
    log = StepLog(out / STATUS, steps_key="stages")
    config = {"study": study.settings_record(), "index_settings": settings.model_dump(mode="json")}
    log.check_config(config, what=f"{out} holds another design study", hint="use a new output folder")
    log.set_config(config)
    write_run_info(out, command="design", config={**config, "source": study.source, "document": study.document},
                   seed=study.info.seed)
    import tomli_w

    atomic_write_text(out / "study.toml", tomli_w.dumps(study.document))
    ctx = _Context(study, out, settings, jobs, show_progress)
    for name in DESIGN_STAGES:
        if log.done(name):
            ctx.results[name] = log.result(name)
            if on_stage is not None:
                on_stage(name, "skip")
            continue
        if on_stage is not None:
            on_stage(name, "start")
        t0 = time.perf_counter()
        result = _STAGES[name](ctx)
        ctx.results[name] = result
        log.mark_done(name, result, seconds=time.perf_counter() - t0)
        if on_stage is not None:
            on_stage(name, "done")
    selected = json.loads((out / "selected.json").read_text(encoding="utf-8"))
    atomic_write_text(out / "report.md", design_report(study, log.doc, selected))
    return DesignResult(out, selected, selected.get("status") == "selected", log.doc)


def design_report(study: Study, status: dict[str, Any], selected: dict[str, Any]) -> str:
    """The study's report (Markdown): the problem, the rounds, the verification, the selection."""
    from hexaload.studies.study_file import describe_study

    stages = status.get("stages", {})
    parts = [f"# Design study: {study.info.name}\n\n", "```\n" + describe_study(study) + "```\n\n"]
    s = stages.get("samples", {}).get("result") or {}
    if s:
        parts.append(f"## Samples\n\n{s['n']} Latin-hypercube designs (seed {s['seed']}) by the full model; "
                     f"{s['undefined_rows']} with undefined indices (no home pose).\n\n")
    r = stages.get("rounds", {}).get("result") or {}
    if r:
        rows = r["rounds"]
        keys = [k for k in ("round", "rows_fitted", "front", "meet_all_constraints_full", "nsga2_evaluations") if k in rows[0]]
        parts.append("## Optimisation rounds\n\n" + table_to_markdown(keys, [[row[k] for k in keys] for row in rows]) + "\n")
        if "cv_r2" in rows[0]:
            names = list(rows[0]["cv_r2"])
            parts.append("Cross-validated R² of the surrogates per round:\n\n" + table_to_markdown(
                ["round", *names], [[row["round"], *(row["cv_r2"][n] for n in names)] for row in rows]) + "\n")
        parts.append("η per free variable (" + ", ".join(study.space.free) + "): "
                     + ", ".join(f"{v:.3g}" for v in r["eta"]) + "\n\n")
    v = stages.get("verification", {}).get("result") or {}
    if v:
        parts.append(f"## Verification (full model)\n\n{v['meet_all']} of {v['front']} designs of the final front meet every "
                     f"constraint; {v['nondominated_feasible']} of those are non-dominated.\n\n")
        if v["violations"]:
            parts.append(table_to_markdown(["constraint", "designs violating it"], [[k, n] for k, n in v["violations"].items()]) + "\n")
    parts.append("## Selection\n\n")
    if selected.get("status") != "selected":
        parts.append(f"**{NO_FEASIBLE_DESIGN}.** The constraint violated most often on the final front: "
                     f"`{selected.get('most_violated_constraint')}`.\n")
    else:
        parts.append(f"Rule `{selected['rule']}` among the designs meeting every constraint under the full model.\n\n")
        parts.append(table_to_markdown(["variable", "value"], [[k, val] for k, val in selected["genes"].items()]
                                       + [[k, val] for k, val in selected["variables"].items() if k not in GENE_NAMES]))
        ref = selected.get("reference")
        header = ["index", "selected"] + ([f"reference ({ref['label']})", "change"] if ref else [])
        rows = []
        for name, val in selected["indices"].items():
            row = [name, val]
            if ref:
                ch = ref["change_pct"].get(name)
                row += [ref["indices"][name], "" if ch is None else f"{ch:+.1f} %"]
            rows.append(row)
        parts.append("\n" + table_to_markdown(header, rows))
        parts.append("\nConstraints: " + ", ".join(f"{k}: {'met' if m else 'NOT met'}" for k, m in selected["constraints_met"].items())
                     + ".\n" if selected["constraints_met"] else "")
    c = stages.get("campaign", {}).get("result") or {}
    if c.get("planned"):
        parts.append(f"\n## Campaign plan\n\n`05_campaign/plan.csv`: {c['conditions']} conditions, {c['out_of_stroke']} "
                     f"set-points outside the stroke, {c['infeasible']} infeasible poses.\n")
    return "".join(parts)
