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

import functools
import json
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from hexaload.execution import resolve
from hexaload.io import atomic_write_text, progress, read_numeric_csv, table_to_markdown, write_csv
from hexaload.io.jsonio import dumps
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
from hexaload.runs.steps import StepLog, read_step, run_stages, write_step
from hexaload.studies.study_file import Study
from hexaload.surrogate.fitting import cross_validate, fit_surrogates
from hexaload.surrogate.surrogates import SurrogateSet
from hexaload.validation import check_int

__all__ = [
    "DESIGN_STAGES",
    "NO_FEASIBLE_DESIGN",
    "DesignResult",
    "SurrogateFit",
    "Verification",
    "constraints_met",
    "fit_study_surrogates",
    "optimisation_rounds",
    "plan_selected",
    "read_study_table",
    "run_design_study",
    "sample_study",
    "select_verified",
    "selection_document",
    "study_eta",
    "study_problem",
    "study_table",
    "verify_designs",
]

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
# Reusable steps (the stages below, and the individual commands with a study file, use them)


def study_table(space: DesignSpace, X: np.ndarray, values: dict[str, np.ndarray], *, extra: dict[str, Any] | None = None):
    """Table columns: ``extra``, the free variables, the fixed genes (constant), every index, the WSI limit."""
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


def read_study_table(path: str | Path, space: DesignSpace) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """The free variables (shape (n, n_free)) and every index of a table of :func:`study_table`."""
    names = _index_names()
    cols = read_numeric_csv(path, [*space.free, *names], allow_nan=True)
    n = len(cols[names[0]])
    X = np.column_stack([cols[v] for v in space.free]) if n else np.zeros((0, space.n_free))
    return X, {k: cols[k] for k in names}


def sample_study(study: Study, *, n: int | None = None, seed: int | None = None, settings: IndexSettings | None = None,
                 jobs: int = 1, scheduler=None, show_progress: bool = False) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """A Latin hypercube over the study's free variables, every index by the full model.

    ``n`` and ``seed`` default to the study's ``search.samples`` and ``study.seed``.
    """
    n = study.search.samples if n is None else check_int(n, "n", 1)
    seed = study.info.seed if seed is None else check_int(seed, "seed", 0)
    X = study.space.lhs(n, seed)
    with progress("sampling the design space (full model)", X.shape[0], enabled=show_progress) as bar:
        values = evaluate_space(study.space, X, settings, jobs=jobs, scheduler=scheduler, on_progress=bar.advance)
    return X, values


@dataclass(frozen=True)
class SurrogateFit:
    """The surrogates of a study fitted on data: models, cross-validation, sensitivities.

    Attributes
    ----------
    models : SurrogateSet
        One MARS per objective and constrained index, inputs the free variables.
    cv : dict
        Per index: ``r2``, ``mse``, ``nrmse``, ``gcv`` of the k-fold cross-validation.
    importance : dict
        Per index: the MARS gcv importance over the free variables (the η sensitivities).
    rows_undefined : int
        Data rows left out because an index was undefined.
    """

    models: SurrogateSet
    cv: dict[str, dict[str, float]]
    importance: dict[str, np.ndarray]
    rows_undefined: int

    def write(self, folder: str | Path) -> Path:
        """The surrogate folder (``SurrogateSet.save``) with ``cv.csv`` and ``importance.csv``."""
        folder = Path(folder)
        self.models.save(folder)
        outputs = list(self.cv)
        write_csv(folder / "cv.csv", {"index": outputs, **{k: [self.cv[o][k] for o in outputs] for k in ("r2", "mse", "nrmse", "gcv")}})
        inputs = list(self.models.inputs)
        write_csv(folder / "importance.csv", {"index": outputs, **{v: [float(self.importance[o][j]) for o in outputs]
                                                                    for j, v in enumerate(inputs)}})
        return folder


def fit_study_surrogates(study: Study, X: np.ndarray, values: dict[str, np.ndarray], *, jobs: int = 1,
                         scheduler=None, info: dict[str, Any] | None = None) -> SurrogateFit:
    """One MARS per objective and constrained index on the rows whose indices are all defined."""
    outputs = study.surrogate_outputs()
    Y = np.column_stack([values[o] for o in outputs])
    ok = np.all(np.isfinite(Y), axis=1)
    need = max(study.search.folds, 20)
    if ok.sum() < need:
        raise ValueError(
            f"only {int(ok.sum())} of {len(ok)} designs have defined indices; the surrogates need at least "
            f"{need} (widen the design space or change the rig)"
        )
    models = fit_surrogates(X[ok], Y[ok], degree=study.search.degree, jobs=jobs, scheduler=scheduler,
                            inputs=study.space.free,
                            outputs=outputs, info={"rows": int(ok.sum()), **(info or {})})
    cv = cross_validate(X[ok], Y[ok], degree=study.search.degree, folds=study.search.folds, seed=0, jobs=jobs,
                        scheduler=scheduler, inputs=study.space.free, outputs=outputs)
    importance = {o: np.asarray(models.models[o].importance("gcv"), dtype=float) for o in outputs}
    return SurrogateFit(models, {o: cv.metrics[o] for o in outputs}, importance, int((~ok).sum()))


def study_problem(study: Study, surrogates: SurrogateSet | None = None, *, settings: IndexSettings | None = None,
                  jobs: int = 1, scheduler=None):
    """The study's pymoo problem: on ``surrogates`` if given, else on the full model (evaluated
    in ``jobs`` processes or on ``scheduler``)."""
    if surrogates is not None:
        return DesignSurrogateProblem(study.space, study.objectives, study.constraints, surrogates)
    return DesignFullModelProblem(study.space, study.objectives, study.constraints, settings=settings, jobs=jobs,
                                  scheduler=scheduler)


def study_eta(study: Study, importance: dict[str, np.ndarray] | None) -> tuple[np.ndarray, dict[str, Any]]:
    """η per free variable and the record of where it came from (``eta.json``).

    Without sensitivities (a full-model search) a ``"sensitivity"`` setting falls back to η = 20.
    """
    index = study.eta_index()
    space = study.space
    if index is not None and importance is None:
        eta = np.full(space.n_free, 20.0)
        return eta, {"variables": list(space.free), "eta": eta.tolist(),
                     "from": "unweighted (no surrogate to take sensitivities from)", "index": None, "sensitivity": None}
    eta = study.eta(importance)
    return eta, {"variables": list(space.free), "eta": eta.tolist(), "from": study.search.eta, "index": index,
                 "sensitivity": None if index is None else np.asarray(importance[index], dtype=float).tolist()}


def constraints_met(study: Study, values: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Per constraint (named ``<index> >= min`` / ``<= max``), whether each design meets it."""
    return {_constraint_label(c): c.met(values[c.index]) for c in study.constraints}


def _constraint_label(c) -> str:
    parts = []
    if c.min is not None:
        parts.append(f"{c.index} >= {c.min:g}")
    if c.max is not None:
        parts.append(f"{c.index} <= {c.max:g}")
    return " and ".join(parts)


@dataclass(frozen=True)
class Verification:
    """Designs checked with the full model against the study's constraints.

    Attributes
    ----------
    met : dict constraint label → numpy.ndarray of bool, shape (n,)
    defined : numpy.ndarray of bool, shape (n,)
        Every objective and constrained index is defined.
    feasible : numpy.ndarray of bool, shape (n,)
        Defined and meeting every constraint.
    nondominated : numpy.ndarray of bool, shape (n,)
        Non-dominated among the feasible (full-model objectives).
    violations : dict constraint label → int
    most_violated : str or None
    """

    met: dict[str, np.ndarray]
    defined: np.ndarray
    feasible: np.ndarray
    nondominated: np.ndarray
    violations: dict[str, int]
    most_violated: str | None


def verify_designs(study: Study, values: dict[str, np.ndarray]) -> Verification:
    """Which designs (full-model ``values``) meet every constraint, and which of those are non-dominated."""
    n = len(next(iter(values.values())))
    met = constraints_met(study, values)
    defined = np.all(np.isfinite(np.column_stack([values[k] for k in study.surrogate_outputs()])), axis=1) if n else np.zeros(0, bool)
    feasible = defined & (np.all(np.column_stack(list(met.values())), axis=1) if met else np.ones(n, bool))
    nd = np.zeros(n, dtype=bool)
    idx = np.flatnonzero(feasible)
    if idx.size:
        F = np.column_stack([-values[o.index][idx] if o.sense == "max" else values[o.index][idx] for o in study.objectives])
        nd[idx[nondominated(F)]] = True
    violated = {label: int((~m).sum()) for label, m in met.items()}
    if not defined.all():
        violated[UNDEFINED_CONSTRAINT] = int((~defined).sum())
    binding = max(violated, key=violated.get) if violated and max(violated.values()) > 0 else None
    return Verification(met, defined, feasible, nd, violated, binding)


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


def selection_document(study: Study, X: np.ndarray, values: dict[str, np.ndarray], *,
                       settings: IndexSettings | None = None) -> dict[str, Any]:
    """The content of ``selected.json`` for candidate designs ``X`` with full-model ``values``."""
    space = study.space
    ver = verify_designs(study, values)
    k = select_verified(study, values, ver.feasible)
    doc: dict[str, Any] = {"study": study.info.name, "rule": study.selection.rule, "source": study.source}
    if k is None:
        doc.update({
            "status": NO_FEASIBLE_DESIGN,
            "selected": None,
            "most_violated_constraint": ver.most_violated,
            "violations_on_final_front": ver.violations,
            "front": int(len(X)),
        })
        return doc
    x = X[k]
    indices = {n: _json_number(values[n][k]) for n in _index_names()}
    doc.update({
        "status": "selected",
        "front_index": int(k),
        "variables": dict(zip(space.free, x.tolist(), strict=True)),
        "genes": space.genes_of(x),
        "rig": space.full_rig(x).model_dump(mode="json"),
        "indices": indices,
        "constraints_met": {label: bool(m[k]) for label, m in ver.met.items()},
        "objectives": {o.index: o.sense for o in study.objectives},
    })
    ref = study.reference_design()
    if ref is not None:
        label, xr = ref
        vr = evaluate_space(space, xr[None, :], settings)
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
    return doc


def _json_number(x: float) -> float | None:
    x = float(x)
    return x if math.isfinite(x) else None


# ---------------------------------------------------------------------------------------------
# Stages


@dataclass
class _Context:
    study: Study
    out: Path
    settings: IndexSettings
    scheduler: Any
    show_progress: bool
    results: dict[str, Any] = field(default_factory=dict)


def _stage_samples(ctx: _Context) -> dict[str, Any]:
    st = ctx.study
    X, values = sample_study(st, settings=ctx.settings, scheduler=ctx.scheduler, show_progress=ctx.show_progress)
    write_csv(ctx.out / "01_samples" / "samples.csv", study_table(st.space, X, values, extra={"sample": np.arange(X.shape[0])}))
    undefined = int((~np.isfinite(np.column_stack([values[n] for n in st.surrogate_outputs()]))).any(axis=1).sum())
    return {"n": int(X.shape[0]), "seed": st.info.seed, "undefined_rows": undefined}


def optimisation_rounds(
    study: Study,
    X: np.ndarray,
    values: dict[str, np.ndarray],
    root: str | Path,
    *,
    rounds: int | None = None,
    seed: int | None = None,
    settings: IndexSettings | None = None,
    jobs: int = 1,
    scheduler=None,
    show_progress: bool = False,
    command: str = "design",
) -> dict[str, Any]:
    """The optimisation rounds of a study (stage 2 of the module docstring) into folder ``root``.

    Parameters
    ----------
    study : Study
    X, values : numpy.ndarray, dict
        The data so far: free variables (n, n_free) and every index by the full model.
    root : path
        ``round_<k>/`` per round and ``eta.json``; finished rounds are reused, an interrupted
        NSGA-II run resumes.
    rounds : int, optional
        Number of rounds (default: 1 + ``search.refine_rounds``; always 1 on the full model).
    seed : int, optional
        NSGA-II of round k uses ``seed + k`` (default the study's seed).
    jobs, scheduler
        Where the full-model evaluations and the fits run (:mod:`hexaload.execution`); the
        results do not depend on it.

    Returns
    -------
    dict
        ``rounds`` (one summary per round), ``eta``, ``last_round``.
    """
    st, space = study, study.space
    root = Path(root)
    surrogate = st.search.model == "surrogate"
    n_rounds = (1 + st.search.refine_rounds if rounds is None else check_int(rounds, "rounds", 1)) if surrogate else 1
    seed = st.info.seed if seed is None else check_int(seed, "seed", 0)
    eta = None
    eta_doc_path = root / "eta.json"
    summaries = []
    with progress("optimisation rounds", n_rounds, enabled=show_progress) as bar:
        for rnd in range(n_rounds):
            folder = root / f"round_{rnd}"
            config = {"round": rnd, "study": st.settings_record(), "rows": int(X.shape[0]), "seed": seed}
            done = read_step(folder / "done.json", config, kind=_ROUND_FORMAT, what="round",
                             hint="use a new output folder")
            if done is not None:
                summaries.append(done["summary"])
                eta = np.asarray(json.loads(eta_doc_path.read_text(encoding="utf-8"))["eta"], dtype=float)
                Xf, vf = read_study_table(folder / "front_full.csv", space)
                X = np.vstack([X, Xf])
                values = {k: np.concatenate([values[k], vf[k]]) for k in values}
                bar.advance(1)
                continue
            summary: dict[str, Any] = {"round": rnd, "rows_fitted": int(X.shape[0])}
            if surrogate:
                fit = fit_study_surrogates(st, X, values, jobs=jobs, scheduler=scheduler, info={"design_round": rnd})
                fit.write(folder / "surrogates")
                summary["rows_undefined"] = fit.rows_undefined
                summary["cv_r2"] = {k: v["r2"] for k, v in fit.cv.items()}
                problem = study_problem(st, fit.models)
                if eta is None:
                    eta, doc = study_eta(st, fit.importance)
                    atomic_write_text(eta_doc_path, dumps(doc, indent=2) + "\n")
            else:
                problem = study_problem(st, settings=settings, jobs=jobs, scheduler=scheduler)
                eta, doc = study_eta(st, None)
                atomic_write_text(eta_doc_path, dumps(doc, indent=2) + "\n")
            res = run_nsga2(
                problem, folder / "run", seed=seed + rnd, pop_size=st.search.pop, n_gen=st.search.gen,
                eta_c=eta, eta_m=eta, resume=True, show_progress=False, command=command,
                extra_config={"kind": "hexaload.design-study", "round": rnd, "study": st.info.name},
            )
            Xf = res.front_X
            vf = evaluate_space(space, Xf, settings, jobs=jobs, scheduler=scheduler)
            write_csv(folder / "front_full.csv", study_table(space, Xf, vf))
            ver = verify_designs(st, vf)
            summary.update({
                "front": int(Xf.shape[0]),
                "meet_all_constraints_full": int(ver.feasible.sum()),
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


def _stage_rounds(ctx: _Context) -> dict[str, Any]:
    X, values = read_study_table(ctx.out / "01_samples" / "samples.csv", ctx.study.space)
    return optimisation_rounds(ctx.study, X, values, ctx.out / "02_rounds", settings=ctx.settings, scheduler=ctx.scheduler,
                               show_progress=ctx.show_progress)


def _stage_verification(ctx: _Context) -> dict[str, Any]:
    st, space = ctx.study, ctx.study.space
    last = ctx.results["rounds"]["last_round"]
    Xf, vf = read_study_table(ctx.out / "02_rounds" / f"round_{last}" / "front_full.csv", space)
    ver = verify_designs(st, vf)
    cols = study_table(space, Xf, vf, extra={"front_index": np.arange(len(Xf))})
    for label, m in ver.met.items():
        cols[f"meets: {label}"] = m.tolist()
    cols["meets_all"] = ver.feasible.tolist()
    cols["nondominated_among_feasible"] = ver.nondominated.tolist()
    write_csv(ctx.out / "03_verification" / "front.csv", cols)
    return {"front": int(len(Xf)), "meet_all": int(ver.feasible.sum()), "nondominated_feasible": int(ver.nondominated.sum()),
            "violations": ver.violations, "most_violated": ver.most_violated}


def _stage_selection(ctx: _Context) -> dict[str, Any]:
    st = ctx.study
    Xf, vf = read_study_table(ctx.out / "03_verification" / "front.csv", st.space)
    doc = selection_document(st, Xf, vf, settings=ctx.settings)
    atomic_write_text(ctx.out / "selected.json", dumps(doc, indent=2) + "\n")
    return {"selected": doc["status"] == "selected", "front_index": doc.get("front_index")}


def plan_selected(selected: dict[str, Any], out: str | Path, *, command: str, study_name: str = "") -> dict[str, Any]:
    """The campaign plan (``campaign.plan``) of a ``selected.json`` document's design and rig."""
    from hexaload.campaign.plan import build_plan, write_plan
    from hexaload.model.design import Design, Rig

    if selected.get("status") != "selected":
        return {"planned": False}
    design = Design(**selected["genes"])
    rig = Rig.from_mapping(selected["rig"])
    plan = build_plan(design, rig)
    write_plan(plan, Path(out), command=command,
               config={"design": selected["genes"], "rig": selected["rig"], "study": study_name})
    return {"planned": True, **plan.counts()}


def _stage_campaign(ctx: _Context) -> dict[str, Any]:
    doc = json.loads((ctx.out / "selected.json").read_text(encoding="utf-8"))
    return plan_selected(doc, ctx.out / "05_campaign" / "plan.csv", command="design campaign plan",
                         study_name=ctx.study.info.name)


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
    scheduler=None,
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
        Worker processes of the full-model evaluations and the fits (one warm pool).
    scheduler : Scheduler or str, optional
        Where they run instead (:mod:`hexaload.execution`: ``"local:N"``, ``"dask-local:N"``,
        ``"tcp://HOST:PORT"``). Not part of the study's settings: a study resumes on another
        scheduler with the same files.
    on_stage : callable, optional
        ``on_stage(name, "start" | "done" | "skip")``.
    """
    jobs = check_int(jobs, "jobs", 1)
    settings = IndexSettings() if settings is None else settings
    out = Path(out)
    with output_guard(out, kind="design", check_run_folders=False):
        with resolve(scheduler, jobs) as sched:
            return _run_design_study(study, out, settings, sched, show_progress, on_stage)


def _run_design_study(study, out: Path, settings, scheduler, show_progress, on_stage) -> DesignResult:
    out.mkdir(parents=True, exist_ok=True)
    log = StepLog(out / STATUS, steps_key="stages")
    config = {"study": study.settings_record(), "index_settings": settings.model_dump(mode="json")}
    log.check_config(config, what=f"{out} holds another design study", hint="use a new output folder")
    log.set_config(config)
    write_run_info(out, command="design", config={**config, "source": study.source, "document": study.document},
                   seed=study.info.seed)
    import tomli_w

    atomic_write_text(out / "study.toml", tomli_w.dumps(study.document))
    ctx = _Context(study, out, settings, scheduler, show_progress)
    run_stages(log, [(name, functools.partial(_STAGES[name], ctx)) for name in DESIGN_STAGES], results=ctx.results,
               on_stage=on_stage)  # fmt: skip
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
