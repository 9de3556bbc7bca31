"""The optimiser comparison of paper Table 3 and Figure A1 (SPEC §7).

Eight methods, each over several seeds, on the same problem and budget:

* the four NSGA-II weighting schemes ``nsga2-unweighted``, ``nsga2-gsi``, ``nsga2-wsi``,
  ``nsga2-gli`` (NSGA-II with the scheme's per-gene η for SBX and PM), and
* the reference optimisers ``nsga3``, ``spea2``, ``moead``, ``mopso``
  (:mod:`hexaload.optimisation.reference`, unweighted η = 20 for the genetic ones).

Every run's final non-dominated feasible set is collected (identical objective vectors counted
once: MOEA/D, which has no duplicate elimination, often keeps several copies of a solution,
which would count twice in ``n`` and give zero nearest-neighbour distances in Spacing); the
reference front is the non-dominated union of all of them (every method and seed of the
study), and each run is scored with :func:`hexaload.optimisation.indicators.quality_indicators`
on objectives normalised by the reference front's ideal and nadir (maximised objectives
negated first; HV reference point 1.1).

The study is a compute step, :func:`compare_optimisers`, which returns an
:class:`OptimiserStudy` (in memory, or with every run kept in a run store so that an
interrupted study resumes), and a writer, :func:`write_optimiser_study`.
:func:`run_optimiser_study` does both into one folder::

    OUT/study.json                         settings of the last invocation, normalisation
    OUT/runs/<method>/seed_<s>/            one folder per run (NSGA-II: the run folder of
                                           hexaload.runs.run_nsga2, for the mechanism problem
                                           that of ``hexaload optimize``, so compare-schemes and
                                           select read it; others: run.json, generations.csv,
                                           population.csv, front.csv) and done.json when the
                                           run finished
    OUT/reference_front.csv                the reference front (natural sign), with the
                                           method and seed each point came from
    OUT/indicators.csv                     HV, HV ratio, IGD, GD, Spacing, n of every run
    OUT/table3.csv, OUT/table3.md          mean ± std per method beside the paper's Table 3
    OUT/figure_a1.png                      pairwise projections per method (median-HV run)

Resuming: a run whose ``done.json`` exists is not redone (its recorded settings must match,
otherwise a ``ValueError`` names the differences); an unfinished NSGA-II run continues from
its last checkpoint; an unfinished reference run starts again (they are not checkpointed).

Runs as tasks: with a parallel scheduler (``scheduler="local:2"``, a Dask cluster; or
``jobs=2``) each (method, seed) run is one task, computed in memory on a worker; this process
records it in the store as it comes back (the same files as a run made here, checkpoint
included), so the study needs no shared file system and an interrupted study keeps every run
that came back. The problem is sent with each task; a full-model problem evaluates on the
worker, in-process. In process (the default) the runs are made one after another, NSGA-II
checkpointed as it runs (:class:`hexaload.runs.nsga2.RunRecorder`).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from itertools import combinations
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike
from pymoo.core.problem import Problem

from hexaload import paper
from hexaload.execution import resolve
from hexaload.io import atomic_write_text, progress, table_to_markdown, write_csv
from hexaload.model.vocabulary import OBJECTIVE_LABELS
from hexaload.optimisation.indicators import HV_REFERENCE, Normalisation, quality_indicators, to_minimisation
from hexaload.optimisation.labels import ProblemLabels, problem_labels
from hexaload.optimisation.nsga2 import NSGA2Run
from hexaload.optimisation.pareto import nondominated
from hexaload.optimisation.problem import MechanismProblem
from hexaload.optimisation.reference import (
    REFERENCE_LABELS,
    REFERENCE_OPTIMISERS,
    OptimiserRun,
    make_reference_optimiser,
    run_reference,
)
from hexaload.optimisation.schemes import Scheme
from hexaload.runs.fronts import population_columns, read_front
from hexaload.runs.mechanism import prepare_scheme, run_scheme
from hexaload.runs.metadata import write_run_info
from hexaload.runs.nsga2 import NSGA2Task, compute_nsga2, prepare_nsga2, record_nsga2, run_nsga2
from hexaload.runs.settings import normalise, problem_fingerprint
from hexaload.runs.steps import read_step, write_step
from hexaload.validation import MAX_SEEDS, check_int, check_size, check_subset, check_type

__all__ = [
    "DONE_FILE",
    "METHODS",
    "METHOD_LABELS",
    "NSGA2_SCHEMES",
    "OptimiserStudy",
    "compare_optimisers",
    "objective_pairs",
    "run_dir_for",
    "run_optimiser_study",
    "write_optimiser_study",
]

#: Weighting schemes of the NSGA-II rows (keys of the η mapping).
NSGA2_SCHEMES: tuple[str, ...] = ("unweighted", "gsi", "wsi", "gli")
#: All methods, in the row order of the paper's Table 3.
METHODS: tuple[str, ...] = (*(f"nsga2-{s}" for s in NSGA2_SCHEMES), *REFERENCE_OPTIMISERS)
#: Row names of Table 3.
METHOD_LABELS: dict[str, str] = {
    "nsga2-unweighted": "Unweighted NSGA-II",
    "nsga2-gsi": "GSI-based NSGA-II",
    "nsga2-wsi": "WSI-based NSGA-II",
    "nsga2-gli": "GLI-based NSGA-II",
    **REFERENCE_LABELS,
}
#: Marker written into a run folder when the run has finished.
DONE_FILE = "done.json"
#: Format tag of the marker (kept from hexaload 0.1 so that its study folders resume).
DONE_FORMAT = "hexaload.optimizer-study-run"

_INDICATOR_COLUMNS = ("hv", "hv_ratio", "igd", "gd", "spacing")
#: Relative cost of one run per method at the same budget (measured on the surrogate problem,
#: pymoo 0.6.2): runs as tasks are submitted longest first, so that the workers finish together.
_RELATIVE_COST = {"moead": 20.0, "spea2": 4.5, "nsga3": 1.8, "mopso": 1.2}


def run_dir_for(store: str | Path, method: str, seed: int) -> Path:
    """The folder of one run: ``STORE/runs/<method>/seed_<seed>``."""
    return Path(store) / "runs" / method / f"seed_{int(seed)}"


def objective_pairs(labels: ProblemLabels) -> list[tuple[int, int]]:
    """Projection pairs of Figure A1: (GLI, WSI), (GLI, GSI), (WSI, GSI) when the objectives
    are the mechanism's, else every pair of the first three objectives."""
    idx = {}
    for i, name in enumerate(labels.objectives):
        key = name.split("_")[0].lower()
        idx.setdefault(key, i)
    if all(k in idx for k in ("gli", "wsi", "gsi")):
        return [(idx["gli"], idx["wsi"]), (idx["gli"], idx["gsi"]), (idx["wsi"], idx["gsi"])]
    n = min(3, len(labels.objectives))
    return list(combinations(range(n), 2))


def _check_seeds(seeds: Sequence[int]) -> tuple[int, ...]:
    seeds = check_subset(seeds, "seeds")
    check_size(len(seeds), "seeds", MAX_SEEDS, 0, items="seeds")
    return tuple(check_int(s, "seeds", 0) for s in seeds)


# ---------------------------------------------------------------------------------------------
# One run
# ---------------------------------------------------------------------------------------------


def _run_config(method: str, seed: int, pop_size: int, n_gen: int, eta: Mapping[str, np.ndarray], fp: dict) -> dict:
    cfg: dict[str, Any] = {"method": method, "seed": seed, "pop_size": pop_size, "n_gen": n_gen, "problem": fp}
    if method.startswith("nsga2-"):
        cfg["eta"] = np.asarray(eta[method.removeprefix("nsga2-")], dtype=float).tolist()
    else:
        cfg["algorithm"] = make_reference_optimiser(method, fp["n_var"], fp["n_obj"], pop_size=pop_size)[1]
    return normalise(cfg)


def _natural_front(F_natural: np.ndarray, cv: np.ndarray) -> np.ndarray:
    """The feasible rows of a front, identical objective vectors once (first occurrence)."""
    F = F_natural[cv <= 0]
    if len(F):
        _, first = np.unique(F, axis=0, return_index=True)
        F = F[np.sort(first)]
    return F


def _nsga2_record(res, seconds: float) -> dict[str, Any]:
    feasible = bool(np.all(res.CV[res.front] <= 0)) and len(res.front) > 0
    return {
        "n_eval": int(res.n_eval),
        "n_gen": int(res.generation),
        "n_front": int(len(res.front)) if feasible else 0,
        "feasible": feasible,
        "seconds": seconds,
    }


def _run_nsga2(problem, method, seed, run_dir, pop_size, n_gen, eta, labels):
    """One NSGA-II run (in memory when ``run_dir`` is None); returns (record, natural front, cv)."""
    scheme = method.removeprefix("nsga2-")
    vec = np.asarray(eta[scheme], dtype=float)
    t0 = time.perf_counter()
    if run_dir is None:
        res = NSGA2Run(problem, seed=seed, pop_size=pop_size, n_gen=n_gen, eta_c=vec, eta_m=vec, labels=labels).run()
    elif isinstance(problem, MechanismProblem):
        # the folder of `hexaload optimize`, so that compare-schemes and select can read it
        res = run_scheme(problem, _scheme(problem, scheme, vec), run_dir, seed=seed, pop_size=pop_size, n_gen=n_gen,
                         resume=True, show_progress=False, command="compare-optimizers")  # fmt: skip
    else:
        res = run_nsga2(problem, run_dir, **_nsga2_options(method, seed, pop_size, n_gen, vec, labels), resume=True,
                        show_progress=False)  # fmt: skip
    return _nsga2_record(res, time.perf_counter() - t0), res.front_objectives, res.CV[res.front]


def _scheme(problem, scheme: str, vec: np.ndarray) -> Scheme:
    return Scheme(scheme, np.broadcast_to(vec, (problem.n_var,)).copy(), "compare-optimizers")


def _nsga2_options(method, seed, pop_size, n_gen, vec, labels) -> dict[str, Any]:
    """:func:`run_nsga2` settings of a generic problem's run (the folder's extra config included)."""
    scheme = method.removeprefix("nsga2-")
    return dict(seed=seed, pop_size=pop_size, n_gen=n_gen, eta_c=vec, eta_m=vec, labels=labels,
                command="compare-optimizers",
                extra_config={"study": "compare-optimizers", "method": method, "scheme": scheme})  # fmt: skip


def _prepare_task(problem, method, seed, run_dir, pop_size, n_gen, eta, labels):
    """The task of one run and what recording it needs (the prepared NSGA-II folder, or None)."""
    if not method.startswith("nsga2-"):
        return ("reference", problem, method, seed, pop_size, n_gen, labels), None
    scheme = method.removeprefix("nsga2-")
    vec = np.asarray(eta[scheme], dtype=float)
    if run_dir is None:
        options = dict(seed=seed, pop_size=pop_size, n_gen=n_gen, eta_c=vec, eta_m=vec, labels=labels)
        return ("nsga2", NSGA2Task(problem, options)), None
    if isinstance(problem, MechanismProblem):
        prepared = prepare_scheme(problem, _scheme(problem, scheme, vec), run_dir, seed=seed, pop_size=pop_size,
                                  n_gen=n_gen, resume=True, command="compare-optimizers")  # fmt: skip
    else:
        prepared = prepare_nsga2(problem, run_dir, **_nsga2_options(method, seed, pop_size, n_gen, vec, labels),
                                 resume=True)  # fmt: skip
    return ("nsga2", prepared.task), prepared


def _compute_run(task):
    """A worker's task: one run in memory (NSGA-II: every generation's report; reference: the run)."""
    if task[0] == "nsga2":
        return compute_nsga2(task[1])
    _, problem, method, seed, pop_size, n_gen, labels = task
    return run_reference(problem, method, seed=seed, pop_size=pop_size, n_gen=n_gen, labels=labels)


def _record_run(method, run_dir, prepared, outcome, cfg):
    """Record a run computed on a worker (in ``run_dir`` unless None); (record, natural front, cv)."""
    if method.startswith("nsga2-"):
        res = outcome.result if prepared is None else record_nsga2(prepared, outcome)
        return _nsga2_record(res, outcome.seconds), res.front_objectives, res.CV[res.front]
    run = outcome
    if run_dir is not None:
        _clear_reference_run(run_dir)
        _write_reference_run(run_dir, run, cfg)
    return _reference_record(run), run.front_objectives, run.front_CV


def _write_reference_run(run_dir: Path, run: OptimiserRun, cfg: dict) -> None:
    labels = run.labels
    write_run_info(run_dir, command="compare-optimizers", config={**cfg, "settings": run.settings,
                                                                  "labels": labels.to_dict()}, seed=run.seed)
    if run.history:
        names = list(run.history[0])
        write_csv(run_dir / "generations.csv", {k: [r[k] for r in run.history] for k in names})
    write_csv(run_dir / "population.csv", population_columns(labels, run.X, run.F, run.G, None, run.CV))
    write_csv(run_dir / "front.csv", population_columns(labels, run.front_X, run.front_F, run.front_G, None, run.front_CV))


def _clear_reference_run(run_dir: Path) -> None:
    for name in ("run.json", "generations.csv", "population.csv", "front.csv"):
        (run_dir / name).unlink(missing_ok=True)


def _run_one(problem, method, seed, run_dir, pop_size, n_gen, eta, labels, cfg):
    """Run ``method`` with ``seed`` (recording it in ``run_dir`` unless None)."""
    if method.startswith("nsga2-"):
        return _run_nsga2(problem, method, seed, run_dir, pop_size, n_gen, eta, labels)
    if run_dir is not None:
        _clear_reference_run(run_dir)
    run = run_reference(problem, method, seed=seed, pop_size=pop_size, n_gen=n_gen, labels=labels)
    if run_dir is not None:
        _write_reference_run(run_dir, run, cfg)
    return _reference_record(run), run.front_objectives, run.front_CV


def _reference_record(run: OptimiserRun) -> dict[str, Any]:
    return {
        "n_eval": run.n_eval,
        "n_gen": run.n_gen,
        "n_front": int(len(run.front_F)) if run.feasible else 0,
        "feasible": run.feasible,
        "seconds": run.seconds,
    }


# ---------------------------------------------------------------------------------------------
# Study
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class OptimiserStudy:
    """Result of :func:`compare_optimisers`.

    Attributes
    ----------
    store : pathlib.Path or None
        Where the runs are kept (None: the study ran in memory).
    methods : tuple of str
    seeds : tuple of int
    labels : ProblemLabels
    runs : list of dict
        One record per (method, seed): method, seed, n_eval, n_gen, n_front, feasible, seconds
        and the indicators hv, hv_ratio, igd, gd, spacing.
    table : list of dict
        One row per method: method, label, n_runs, <indicator>_mean, <indicator>_std,
        n_front_mean, n_eval_mean, seconds_mean and paper_<indicator>.
    reference : numpy.ndarray, shape (n_ref, n_obj)
        The reference front (natural sign), rows in lexicographic order.
    reference_origin : list of (method, seed)
        The run each reference point came from.
    normalisation : Normalisation
        Ideal and nadir in minimisation space.
    fronts : dict (method, seed) → numpy.ndarray, shape (n_k, n_obj)
        Each run's feasible front (natural sign, identical points once).
    pop_size, n_gen : int
    eta : dict
        The η vectors of the schemes.
    problem : dict
        The problem's fingerprint.
    ran, skipped : list of (method, seed)
        Runs made by this call and runs found finished in the store.
    """

    store: Path | None
    methods: tuple[str, ...]
    seeds: tuple[int, ...]
    labels: ProblemLabels
    runs: list[dict[str, Any]]
    table: list[dict[str, Any]]
    reference: np.ndarray
    reference_origin: list[tuple[str, int]]
    normalisation: Normalisation
    fronts: dict[tuple[str, int], np.ndarray] = field(repr=False)
    pop_size: int = 200
    n_gen: int = 100
    eta: dict[str, Any] = field(default_factory=dict, repr=False)
    problem: dict[str, Any] = field(default_factory=dict, repr=False)
    ran: list[tuple[str, int]] = field(default_factory=list)
    skipped: list[tuple[str, int]] = field(default_factory=list)

    def row(self, method: str) -> dict[str, Any]:
        """The Table 3 row of ``method``."""
        for r in self.table:
            if r["method"] == method:
                return r
        raise KeyError(method)

    def figure(self):
        """Figure A1: the median-HV run of each method against the reference front."""
        from hexaload.plotting.optimisers import projections_figure

        shown, notes = {}, {}
        for m in self.methods:
            rs = sorted((r for r in self.runs if r["method"] == m), key=lambda r: (r["hv"], r["seed"]))
            pick = rs[(len(rs) - 1) // 2]
            shown[m] = self.fronts[(m, pick["seed"])]
            notes[m] = f"seed {pick['seed']} (median HV)"
        axis_labels = [OBJECTIVE_LABELS.get(o, o) for o in self.labels.objectives]
        return projections_figure(
            shown, self.reference, objective_pairs(self.labels), axis_labels, method_labels=METHOD_LABELS, notes=notes,
            title=f"Final non-dominated sets (grey: reference front), pop {self.pop_size} × {self.n_gen} generations",
        )


def compare_optimisers(
    problem: Problem,
    *,
    eta: Mapping[str, ArrayLike] | None = None,
    seeds: Sequence[int] = (0, 1, 2, 3, 4),
    pop_size: int = 200,
    n_gen: int = 100,
    methods: Sequence[str] = METHODS,
    store: str | Path | None = None,
    show_progress: bool = True,
    on_run: Callable[[str, int, dict[str, Any]], None] | None = None,
    scheduler=None,
    jobs: int = 1,
) -> OptimiserStudy:
    """Run every method over the same seeds and budget and score the runs (Table 3).

    Parameters
    ----------
    problem : pymoo Problem
        The problem every method solves (the mechanism problem: surrogate or full model).
    eta : mapping scheme → array_like, shape (n_var,) or ()
        η vectors of the NSGA-II schemes (keys ``unweighted``, ``gsi``, ``wsi``, ``gli``, as
        :func:`hexaload.surrogate.eta.read_eta_file` returns); only the schemes of the chosen
        methods are needed. Default: ``unweighted`` = 20 only.
    seeds : sequence of int
        The same seeds for every method.
    pop_size, n_gen : int
        Population and generations of every method (budget ``pop_size · n_gen`` evaluations).
    methods : sequence of str
        Subset of :data:`METHODS` (Table 3 order is kept as given).
    store : path, optional
        Keep every run in ``STORE/runs/<method>/seed_<s>/`` and reuse the finished ones (see the
        module docstring); None runs everything in memory.
    show_progress : bool
        Progress bar over the runs (stderr, terminals only).
    on_run : callable, optional
        ``on_run(method, seed, record)`` after each run made by this call.
    scheduler : Scheduler or str, optional
        Where the runs are made, one task per run (:mod:`hexaload.execution`); the study's
        result does not depend on it.
    jobs : int
        Worker processes instead (``scheduler="local:<jobs>"``).

    Returns
    -------
    OptimiserStudy
    """
    check_type(problem, "problem", Problem, "a pymoo Problem")
    pop_size = check_int(pop_size, "pop_size", 4)
    n_gen = check_int(n_gen, "n_gen", 1)
    seeds = _check_seeds(seeds)
    methods = check_subset(methods, "methods", METHODS)
    eta = {"unweighted": 20.0} if eta is None else dict(eta)
    for m in methods:
        if m.startswith("nsga2-") and m.removeprefix("nsga2-") not in eta:
            raise ValueError(f"method {m} needs the η vector of scheme {m.removeprefix('nsga2-')!r} (give an eta file)")
    labels = problem_labels(problem)
    fp = normalise(problem_fingerprint(problem))
    store = None if store is None else Path(store)
    if store is not None:
        store.mkdir(parents=True, exist_ok=True)

    work = [(m, s) for m in methods for s in seeds]
    records: dict[tuple[str, int], dict[str, Any]] = {}
    fronts: dict[tuple[str, int], np.ndarray] = {}
    pending = []
    for m, s in work:
        cfg = _run_config(m, s, pop_size, n_gen, eta, fp)
        rd = None if store is None else run_dir_for(store, m, s)
        done = None if rd is None else read_step(rd / DONE_FILE, cfg, kind=DONE_FORMAT, what="run",
                                                 hint="use another output folder or delete that run")
        if done is not None:
            records[(m, s)] = done["result"]
            table = read_front(rd / "front.csv", labels.variables, labels.objectives)
            fronts[(m, s)] = _natural_front(table.objectives, table.cv)
        else:
            pending.append((m, s, rd, cfg))
    skipped = [k for k in work if k in records]

    ran = []

    def keep(m, s, rd, cfg, result, front_nat, front_cv) -> None:
        if rd is not None:
            write_step(rd / DONE_FILE, cfg, {"result": result}, kind=DONE_FORMAT)
        records[(m, s)] = result
        fronts[(m, s)] = _natural_front(np.asarray(front_nat, dtype=float), np.asarray(front_cv, dtype=float))
        ran.append((m, s))
        if on_run is not None:
            on_run(m, s, result)

    with resolve(scheduler, jobs) as sched, progress(
        "compare-optimizers", total=len(work), enabled=show_progress, completed=len(skipped)
    ) as bar:
        if sched.serial or (len(pending) <= 1 and not sched.is_dask):
            for m, s, rd, cfg in pending:
                bar.update(description=f"compare-optimizers {m} seed {s}")
                if rd is not None:
                    rd.mkdir(parents=True, exist_ok=True)
                keep(m, s, rd, cfg, *_run_one(problem, m, s, rd, pop_size, n_gen, eta, labels, cfg))
                bar.advance(1)
        else:
            pending = sorted(pending, key=lambda p: -_RELATIVE_COST.get(p[0], 1.0))  # longest first (stable)
            tasks, preps = [], []
            for m, s, rd, cfg in pending:
                if rd is not None:
                    rd.mkdir(parents=True, exist_ok=True)
                task, prepared = _prepare_task(problem, m, s, rd, pop_size, n_gen, eta, labels)
                tasks.append(task)
                preps.append((m, s, rd, cfg, prepared))
            slot = {id(task): k for k, task in enumerate(tasks)}
            bar.update(description=f"compare-optimizers ({sched.workers} at once)")

            def arrived(task, outcome) -> None:
                m, s, rd, cfg, prepared = preps[slot[id(task)]]
                keep(m, s, rd, cfg, *_record_run(m, rd, prepared, outcome, cfg))
                bar.advance(1)

            sched.map(_compute_run, tasks, on_done=arrived, ordered=False,
                      names=[f"{m} seed {s}" for m, s, *_ in pending])  # fmt: skip
        ran.sort(key=work.index)  # study order, whatever order the runs came back in

    return _score(store, labels, methods, seeds, records, fronts, pop_size, n_gen, eta, fp, ran, skipped)


def _score(store, labels, methods, seeds, records, fronts, pop_size, n_gen, eta, fp, ran, skipped) -> OptimiserStudy:
    # fronts in minimisation space, feasible points only
    minimised = {
        k: to_minimisation(F, labels.senses) if len(F) else np.zeros((0, len(labels.objectives)))
        for k, F in ((k, fronts[k]) for m in methods for s in seeds for k in [(m, s)])
    }
    keys = [k for k in minimised if len(minimised[k])]
    if not keys:
        raise ValueError("no run found a feasible solution; there is no reference front to score the runs against")
    stacked = np.vstack([minimised[k] for k in keys])
    origin = [k for k in keys for _ in range(len(minimised[k]))]
    ref_idx = nondominated(stacked, unique=True)
    ref_min = stacked[ref_idx]
    norm = Normalisation.from_front(ref_min)
    ref_nat = labels.report(ref_min)
    order = np.lexsort(ref_nat.T[::-1])

    runs = []
    for m in methods:
        for s in seeds:
            ind = quality_indicators(minimised[(m, s)], ref_min, normalisation=norm)
            rec = {"method": m, "seed": s, **records[(m, s)]}
            rec.update({k: ind[k] for k in _INDICATOR_COLUMNS})
            rec["n_front"] = ind["n"]
            runs.append(rec)

    table = []
    for m in methods:
        rs = [r for r in runs if r["method"] == m]
        row: dict[str, Any] = {"method": m, "label": METHOD_LABELS[m], "n_runs": len(rs)}
        for k in _INDICATOR_COLUMNS:
            v = np.array([r[k] for r in rs], dtype=float)
            v = v[np.isfinite(v)]
            row[f"{k}_mean"] = float(v.mean()) if len(v) else math.nan
            row[f"{k}_std"] = float(v.std(ddof=1)) if len(v) > 1 else math.nan
        row["n_front_mean"] = float(np.mean([r["n_front"] for r in rs]))
        row["n_eval_mean"] = float(np.mean([r["n_eval"] for r in rs]))
        row["seconds_mean"] = float(np.mean([r["seconds"] for r in rs]))
        ref = paper.TABLE3.get(m)
        for k, v in zip(("hv", "igd", "gd", "spacing"), ref or (math.nan,) * 4, strict=True):
            row[f"paper_{k}"] = v
        table.append(row)

    return OptimiserStudy(
        store=store, methods=methods, seeds=seeds, labels=labels, runs=runs, table=table,
        reference=ref_nat[order], reference_origin=[origin[ref_idx[i]] for i in order], normalisation=norm,
        fronts=fronts, pop_size=pop_size, n_gen=n_gen,
        eta={k: np.asarray(v, dtype=float).tolist() for k, v in eta.items()}, problem=fp, ran=ran, skipped=skipped,
    )


def write_optimiser_study(
    study: OptimiserStudy,
    out_dir: str | Path,
    *,
    description: Mapping[str, Any] | None = None,
    figure: bool = True,
) -> list[Path]:
    """Write Table 3, the indicators, the reference front, ``study.json`` and Figure A1.

    Parameters
    ----------
    study : OptimiserStudy
    out_dir : path
    description : mapping, optional
        JSON-able notes recorded in ``study.json`` (surrogate folder, η file, ...).
    figure : bool
        Write Figure A1.
    """
    from hexaload.io import save_figure

    out_dir = Path(out_dir)
    labels = study.labels
    cols: dict[str, Any] = {o: study.reference[:, j] for j, o in enumerate(labels.objectives)}
    cols["method"] = [m for m, _ in study.reference_origin]
    cols["seed"] = [s for _, s in study.reference_origin]
    written = [write_csv(out_dir / "reference_front.csv", cols)]
    written.append(write_csv(out_dir / "indicators.csv", {k: [r[k] for r in study.runs] for k in (
        "method", "seed", "n_eval", "n_gen", "n_front", "feasible", "seconds", *_INDICATOR_COLUMNS)}))
    written.append(write_csv(out_dir / "table3.csv", {k: [r[k] for r in study.table] for k in study.table[0]}))
    written.append(atomic_write_text(out_dir / "table3.md", table3_markdown(study)))
    norm = study.normalisation
    info = {
        "format": "hexaload.optimizer-study",
        "methods": list(study.methods),
        "seeds": list(study.seeds),
        "pop_size": study.pop_size,
        "n_gen": study.n_gen,
        "budget_evaluations": study.pop_size * study.n_gen,
        "eta": study.eta,
        "problem": study.problem,
        "labels": labels.to_dict(),
        "reference_front_size": int(len(study.reference)),
        "normalisation": {
            "space": "minimisation (maximised objectives negated)",
            **norm.to_dict(),
            "ideal_natural": labels.report(norm.ideal[None, :])[0].tolist(),
            "nadir_natural": labels.report(norm.nadir[None, :])[0].tolist(),
        },
        "hv_reference_point": HV_REFERENCE,
        "description": dict(description or {}),
    }
    written.append(write_run_info(out_dir, command="compare-optimizers", config=info, seed=None, filename="study.json"))
    if figure:
        written.append(save_figure(study.figure(), out_dir / "figure_a1.png"))
    return written


def run_optimiser_study(
    problem: Problem,
    out_dir: str | Path,
    *,
    eta: Mapping[str, ArrayLike] | None = None,
    seeds: Sequence[int] = (0, 1, 2, 3, 4),
    pop_size: int = 200,
    n_gen: int = 100,
    methods: Sequence[str] = METHODS,
    show_progress: bool = True,
    description: Mapping[str, Any] | None = None,
    on_run: Callable[[str, int, dict[str, Any]], None] | None = None,
    figure: bool = True,
    scheduler=None,
    jobs: int = 1,
) -> OptimiserStudy:
    """:func:`compare_optimisers` with its runs kept in ``out_dir``, then
    :func:`write_optimiser_study` into the same folder (what ``hexaload compare-optimizers`` does)."""
    study = compare_optimisers(
        problem, eta=eta, seeds=seeds, pop_size=pop_size, n_gen=n_gen, methods=methods, store=out_dir,
        show_progress=show_progress, on_run=on_run, scheduler=scheduler, jobs=jobs,
    )
    write_optimiser_study(study, out_dir, description=description, figure=figure)
    return study


def _fmt(mean: float, std: float) -> str:
    if not math.isfinite(mean):
        return "–"
    return f"{mean:.4f} ± {std:.4f}" if math.isfinite(std) else f"{mean:.4f}"


def table3_markdown(study: OptimiserStudy) -> str:
    """Table 3 in Markdown with its caption."""
    header = ["Method", "HV ↑", "paper", "IGD ↓", "paper", "GD ↓", "paper", "Spacing ↓", "paper", "HV / HV(ref)", "n"]
    rows = []
    for r in study.table:
        rows.append([
            r["label"],
            _fmt(r["hv_mean"], r["hv_std"]), r["paper_hv"],
            _fmt(r["igd_mean"], r["igd_std"]), r["paper_igd"],
            _fmt(r["gd_mean"], r["gd_std"]), r["paper_gd"],
            _fmt(r["spacing_mean"], r["spacing_std"]), r["paper_spacing"],
            _fmt(r["hv_ratio_mean"], r["hv_ratio_std"]),
            f"{r['n_front_mean']:.1f}",
        ])
    seeds, pop_size, n_gen = study.seeds, study.pop_size, study.n_gen
    head = (
        "# Table 3 — normalised Pareto-quality indicators\n\n"
        f"Mean ± sample standard deviation over {len(seeds)} seed(s) ({', '.join(map(str, seeds))}); "
        f"population {pop_size}, {n_gen} generations ({pop_size * n_gen} evaluations) for every method. "
        f"Objectives normalised by the ideal and nadir of the reference front (non-dominated union of "
        f"all runs, {len(study.reference)} points); HV reference point 1.1 per objective in normalised minimisation space. "
        "`paper` = the paper's Table 3. `n` = mean size of the final non-dominated feasible set.\n\n"
    )
    return head + table_to_markdown(header, rows, digits=4)
