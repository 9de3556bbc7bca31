"""Single-objective operator study (paper §3.2.2, Figure 7; SPEC §7).

Each of GLI, GSI and WSI is maximised alone by the GA of :mod:`hexaload.optimisation.ga` with
four variation settings (``standard``, ``weighted``, ``sa-sbx``, ``dynamic-pm``), over the same
seeds. The ``weighted`` variant of a task uses the objective's own per-gene η vector
(``eta.json``: the GLI task uses the GLI-based vector, and so on; paper Eq. 22).

Constraints: the GLI and GSI tasks keep the constraint WSI ≥ 25° of the multi-objective
problem. The WSI task has no constraint: under the feasibility rule the constraint
``G = 25 − WSI`` orders every pair of designs exactly as the objective WSI itself does (the
infeasible ones by their WSI, all below every feasible one), so it could not change any
selection; leaving it out only makes the best-so-far defined from the first generation.

The study is a compute step, :func:`single_objective_study` (in memory, or with every run kept
in a run store so that an interrupted study resumes), and a writer,
:func:`write_single_objective_study`; :func:`run_single_objective_study` does both into one folder.
With a parallel scheduler (:mod:`hexaload.execution`) each (task, variant, seed) run is one
task computed on a worker; this process records each as it comes back.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike
from pymoo.core.problem import Problem

from hexaload.execution import resolve
from hexaload.io import atomic_write_text, progress, table_to_markdown, write_csv
from hexaload.optimisation.ga import (
    SA_SBX_ALPHA,
    SA_SBX_ETA_BOUNDS,
    VARIANTS,
    SingleObjectiveProblem,
    objective_index,
    run_ga,
)
from hexaload.optimisation.labels import problem_labels
from hexaload.runs.metadata import write_run_info
from hexaload.runs.settings import normalise, problem_fingerprint
from hexaload.runs.steps import read_step, write_step
from hexaload.validation import MAX_SEEDS, check_int, check_size, check_subset, check_type

__all__ = [
    "DEFAULT_TASK_SETTINGS",
    "TASKS",
    "TASK_LABELS",
    "VARIANT_LABELS",
    "SingleObjectiveStudy",
    "run_single_objective_study",
    "single_objective_study",
    "write_single_objective_study",
]

#: The three single-objective tasks.
TASKS: tuple[str, ...] = ("gli", "gsi", "wsi")
#: Display names of the tasks.
TASK_LABELS: dict[str, str] = {"gli": "GLI", "gsi": "GSI", "wsi": "WSI"}
#: Display names of the settings.
VARIANT_LABELS: dict[str, str] = {
    "standard": "Standard (η = 20)",
    "weighted": "Weighted η",
    "sa-sbx": "SA-SBX",
    "dynamic-pm": "Dynamic-PM",
}
#: Default (population, generations) per task. GLI and WSI saturate within a few tens of
#: generations on the surrogate, GSI keeps improving much longer (see docs/optimisers.md).
DEFAULT_TASK_SETTINGS: dict[str, tuple[int, int]] = {"gli": (40, 60), "gsi": (60, 150), "wsi": (40, 60)}
#: Format tag of a finished run's record.
RUN_FORMAT = "hexaload.single-objective-run"


# ---------------------------------------------------------------------------------------------
# Study
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class SingleObjectiveStudy:
    """Result of :func:`single_objective_study`.

    Attributes
    ----------
    store : pathlib.Path or None
        Where the runs are kept (None: the study ran in memory).
    tasks, variants : tuple of str
    seeds : tuple of int
    settings : dict task → (pop_size, n_gen)
    histories : dict task → dict variant → numpy.ndarray, shape (n_seeds, n_gen)
        Best-so-far per generation (NaN before the first feasible design).
    evaluations : dict task → dict variant → numpy.ndarray of int, shape (n_seeds, n_gen)
    summary : list of dict
        One row per (task, variant): pop_size, n_gen, final mean/std/min/max, mean at a quarter
        and half of the window, seeds with a feasible design.
    eta : dict
    problem : dict
        The problem's fingerprint.
    ran, skipped : list of (task, variant, seed)
    """

    store: Path | None
    tasks: tuple[str, ...]
    variants: tuple[str, ...]
    seeds: tuple[int, ...]
    settings: dict[str, tuple[int, int]]
    histories: dict[str, dict[str, np.ndarray]]
    evaluations: dict[str, dict[str, np.ndarray]]
    summary: list[dict[str, Any]]
    eta: dict[str, Any] = field(default_factory=dict, repr=False)
    problem: dict[str, Any] = field(default_factory=dict, repr=False)
    ran: list[tuple[str, str, int]] = field(default_factory=list)
    skipped: list[tuple[str, str, int]] = field(default_factory=list)

    def figure(self, *, n_bars: int = 8):
        """Figure 7: mean best-so-far per task and variant, min–max bars."""
        from hexaload.plotting.optimisers import convergence_figure

        return convergence_figure(self.histories, task_labels=TASK_LABELS, method_labels=VARIANT_LABELS, n_bars=n_bars,
                                  title=f"Mean best-so-far over {len(self.seeds)} seeds (bars: min–max)")


def _task_settings(settings: Mapping[str, tuple[int, int]] | None, tasks) -> dict[str, tuple[int, int]]:
    out = dict(DEFAULT_TASK_SETTINGS)
    for k, v in (settings or {}).items():
        if k not in TASKS:
            raise ValueError(f"settings: unknown task {k!r} (tasks: {', '.join(TASKS)})")
        pop, gen = v
        out[k] = (check_int(pop, f"population of task {k}", 2), check_int(gen, f"generations of task {k}", 1))
    return {t: out[t] for t in tasks}


def _run_task(args) -> dict[str, Any]:
    """One GA run in memory (a worker's task); the record of the run."""
    subproblem, seed, pop, gen, variant, eta = args
    res = run_ga(subproblem, seed=seed, pop_size=pop, n_gen=gen, variant=variant, eta=eta)
    return {
        "best": [None if not math.isfinite(x) else float(x) for x in res.best],
        "n_eval": res.n_eval.tolist(),
        "best_x": res.best_x.tolist(),
        "best_cv": res.best_cv,
        "mean_eta": res.mean_eta.tolist(),
    }


def single_objective_study(
    problem: Problem,
    *,
    eta: Mapping[str, ArrayLike],
    seeds: Sequence[int] = tuple(range(10)),
    tasks: Sequence[str] = TASKS,
    variants: Sequence[str] = VARIANTS,
    settings: Mapping[str, tuple[int, int]] | None = None,
    store: str | Path | None = None,
    show_progress: bool = True,
    scheduler=None,
    jobs: int = 1,
) -> SingleObjectiveStudy:
    """Run every (task, variant, seed) of the single-objective study.

    Parameters
    ----------
    problem : pymoo Problem
        The multi-objective mechanism problem; each task uses one of its objectives
        (:func:`~hexaload.optimisation.ga.objective_index`), constrained for GLI and GSI,
        unconstrained for WSI.
    eta : mapping
        The η vectors of ``eta.json`` (keys ``gli``, ``gsi``, ``wsi``): the weighted variant of
        each task uses its own.
    seeds : sequence of int
        The same seeds for every variant (paper: 10).
    tasks, variants : sequences
        Subsets of :data:`TASKS` and :data:`~hexaload.optimisation.ga.VARIANTS`.
    settings : mapping task → (pop_size, n_gen), optional
        Overrides of :data:`DEFAULT_TASK_SETTINGS`.
    store : path, optional
        Keep one record per finished run in ``STORE/runs/<task>/<variant>/seed_<s>.json`` and
        reuse those whose settings match; None runs everything in memory.
    show_progress : bool
    scheduler : Scheduler or str, optional
        Where the runs are made, one task per run (:mod:`hexaload.execution`); the result does
        not depend on it.
    jobs : int
        Worker processes instead (``scheduler="local:<jobs>"``).
    """
    check_type(problem, "problem", Problem, "a pymoo Problem")
    tasks = check_subset(tasks, "tasks", TASKS)
    variants = check_subset(variants, "variants", VARIANTS)
    seeds = tuple(check_int(s, "seeds", 0) for s in check_subset(seeds, "seeds"))
    check_size(len(seeds), "seeds", MAX_SEEDS, 0, items="seeds")
    per_task = _task_settings(settings, tasks)
    if "weighted" in variants:
        missing = [t for t in tasks if t not in eta]
        if missing:
            raise ValueError(f"the weighted variant needs the η vector of task(s) {', '.join(missing)} (eta file)")
    labels = problem_labels(problem)
    fp = normalise(problem_fingerprint(problem))
    store = None if store is None else Path(store)
    if store is not None:
        store.mkdir(parents=True, exist_ok=True)

    subproblems = {}
    for t in tasks:
        j = objective_index(labels, t)
        subproblems[t] = SingleObjectiveProblem(problem, j, constrained=(t != "wsi"))

    work = [(t, v, s) for t in tasks for v in variants for s in seeds]
    results: dict[tuple[str, str, int], dict[str, Any]] = {}
    pending = []
    for t, v, s in work:
        pop, gen = per_task[t]
        cfg = normalise({
            "task": t, "variant": v, "seed": int(s), "pop_size": pop, "n_gen": gen,
            "objective": labels.objectives[objective_index(labels, t)], "constrained": t != "wsi",
            "eta": np.asarray(eta[t], dtype=float).tolist() if v == "weighted" else 20.0,
            "problem": fp,
        })
        path = None if store is None else store / "runs" / t / v / f"seed_{int(s)}.json"
        done = None if path is None else read_step(path, cfg, kind=RUN_FORMAT, what="run",
                                                   hint="use another output folder or delete it")
        if done is not None:
            results[(t, v, s)] = done
        else:
            pending.append((t, v, s, cfg, path))
    skipped = [k for k in work if k in results]
    ran = []

    def task_of(t, v, s):
        pop, gen = per_task[t]
        return (subproblems[t], int(s), pop, gen, v, np.asarray(eta[t], dtype=float) if v == "weighted" else 20.0)

    def keep(key, cfg, path, result) -> None:
        if path is not None:
            path.parent.mkdir(parents=True, exist_ok=True)
            write_step(path, cfg, result, kind=RUN_FORMAT)
        results[key] = result
        ran.append(key)

    with resolve(scheduler, jobs) as sched, progress(
        "single-objective", total=len(work), enabled=show_progress, completed=len(skipped)
    ) as bar:
        if sched.serial or (len(pending) <= 1 and not sched.is_dask):
            for t, v, s, cfg, path in pending:
                bar.update(description=f"single-objective {t} {v} seed {s}")
                keep((t, v, s), cfg, path, _run_task(task_of(t, v, s)))
                bar.advance(1)
        else:
            run_tasks = [task_of(t, v, s) for t, v, s, _cfg, _path in pending]
            slot = {id(task): k for k, task in enumerate(run_tasks)}
            bar.update(description=f"single-objective ({sched.workers} at once)")

            def arrived(task, result) -> None:
                t, v, s, cfg, path = pending[slot[id(task)]]
                keep((t, v, s), cfg, path, result)
                bar.advance(1)

            sched.map(_run_task, run_tasks, on_done=arrived, ordered=False,
                      names=[f"{t} {v} seed {s}" for t, v, s, *_ in pending])  # fmt: skip
        # the records in study order, whatever order the runs came back in
        ran.sort(key=work.index)

    histories: dict[str, dict[str, np.ndarray]] = {}
    evaluations: dict[str, dict[str, np.ndarray]] = {}
    for t in tasks:
        histories[t], evaluations[t] = {}, {}
        for v in variants:
            H, E = [], []
            for s in seeds:
                doc = results[(t, v, s)]
                H.append(np.array([math.nan if x is None else x for x in doc["best"]], dtype=float))
                E.append(np.asarray(doc["n_eval"], dtype=int))
            histories[t][v] = np.vstack(H)
            evaluations[t][v] = np.vstack(E)

    summary = []
    for t in tasks:
        pop, gen = per_task[t]
        for v in variants:
            H = histories[t][v]
            fin = H[:, -1]
            ok = fin[np.isfinite(fin)]
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)
                q = np.nanmean(H[:, max(0, gen // 4 - 1)])
                h = np.nanmean(H[:, max(0, gen // 2 - 1)])
            summary.append({
                "task": t, "variant": v, "label": VARIANT_LABELS[v], "pop_size": pop, "n_gen": gen,
                "n_seeds": len(seeds), "n_feasible": int(len(ok)),
                "final_mean": float(ok.mean()) if len(ok) else math.nan,
                "final_std": float(ok.std(ddof=1)) if len(ok) > 1 else math.nan,
                "final_min": float(ok.min()) if len(ok) else math.nan,
                "final_max": float(ok.max()) if len(ok) else math.nan,
                "mean_at_quarter": float(q), "mean_at_half": float(h),
            })
    return SingleObjectiveStudy(
        store=store, tasks=tasks, variants=variants, seeds=seeds, settings=per_task, histories=histories,
        evaluations=evaluations, summary=summary, eta={k: np.asarray(v, dtype=float).tolist() for k, v in eta.items()},
        problem=fp, ran=ran, skipped=skipped,
    )


def write_single_objective_study(
    study: SingleObjectiveStudy,
    out_dir: str | Path,
    *,
    description: Mapping[str, Any] | None = None,
    figure: bool = True,
    n_bars: int = 8,
) -> list[Path]:
    """Write ``histories.csv``, ``summary.csv``, ``summary.md``, ``study.json`` and ``figure_7.png``."""
    from hexaload.io import save_figure

    out_dir = Path(out_dir)
    rows: dict[str, list[Any]] = {"task": [], "variant": [], "seed": [], "generation": [], "n_eval": [], "best": []}
    for t in study.tasks:
        for v in study.variants:
            for k, s in enumerate(study.seeds):
                best = study.histories[t][v][k]
                g = len(best)
                rows["task"] += [t] * g
                rows["variant"] += [v] * g
                rows["seed"] += [int(s)] * g
                rows["generation"] += list(range(1, g + 1))
                rows["n_eval"] += study.evaluations[t][v][k].tolist()
                rows["best"] += best.tolist()
    summary = study.summary
    written = [write_csv(out_dir / "histories.csv", rows)]
    written.append(write_csv(out_dir / "summary.csv", {k: [r[k] for r in summary] for k in summary[0]}))
    written.append(atomic_write_text(out_dir / "summary.md", _summary_markdown(summary, study.seeds)))
    written.append(write_run_info(out_dir, command="single-objective", seed=None, filename="study.json", config={
        "format": "hexaload.single-objective-study", "tasks": list(study.tasks), "variants": list(study.variants),
        "seeds": [int(s) for s in study.seeds], "settings": {t: list(study.settings[t]) for t in study.tasks},
        "eta": study.eta,
        "sa_sbx": {"alpha": SA_SBX_ALPHA, "eta0": 20.0, "bounds": list(SA_SBX_ETA_BOUNDS)},
        "dynamic_pm": "eta_m = 100 + t", "problem": study.problem, "description": dict(description or {}),
    }))
    if figure:
        written.append(save_figure(study.figure(n_bars=n_bars), out_dir / "figure_7.png"))
    return written


def run_single_objective_study(
    problem: Problem,
    out_dir: str | Path,
    *,
    eta: Mapping[str, ArrayLike],
    seeds: Sequence[int] = tuple(range(10)),
    tasks: Sequence[str] = TASKS,
    variants: Sequence[str] = VARIANTS,
    settings: Mapping[str, tuple[int, int]] | None = None,
    show_progress: bool = True,
    n_bars: int = 8,
    description: Mapping[str, Any] | None = None,
    figure: bool = True,
    scheduler=None,
    jobs: int = 1,
) -> SingleObjectiveStudy:
    """:func:`single_objective_study` with its runs kept in ``out_dir``, then
    :func:`write_single_objective_study` into the same folder (``hexaload single-objective``)."""
    study = single_objective_study(problem, eta=eta, seeds=seeds, tasks=tasks, variants=variants, settings=settings,
                                   store=out_dir, show_progress=show_progress, scheduler=scheduler, jobs=jobs)
    write_single_objective_study(study, out_dir, description=description, figure=figure, n_bars=n_bars)
    return study


def _summary_markdown(summary, seeds) -> str:
    header = ["task", "variant", "pop × gen", "final mean", "min", "max", "std", "mean at ¼", "mean at ½", "feasible"]
    rows = []
    for r in summary:
        rows.append([
            TASK_LABELS[r["task"]], r["label"], f"{r['pop_size']} × {r['n_gen']}",
            r["final_mean"], r["final_min"], r["final_max"], r["final_std"],
            r["mean_at_quarter"], r["mean_at_half"], f"{r['n_feasible']}/{r['n_seeds']}",
        ])
    head = (
        "# Single-objective study (Figure 7)\n\n"
        f"Best feasible value after the last generation over {len(seeds)} seeds "
        f"({', '.join(map(str, seeds))}), the same seeds for every variant; 'mean at ¼/½' is the "
        "mean best-so-far a quarter and half way through the window (convergence speed).\n\n"
    )
    return head + table_to_markdown(header, rows, digits=5)
