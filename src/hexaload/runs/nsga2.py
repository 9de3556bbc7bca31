"""A resumable NSGA-II run folder: the in-memory :class:`~hexaload.optimisation.nsga2.NSGA2Run`
with a recorder that checkpoints it as it runs.

The run folder receives (all atomic writes, no pickle)::

    run.json                         config, seed, versions (hexaload.runs.metadata)
    generations.csv                  one row per generation (n_eval, feasibility, best values)
    history/generation_0001.csv      the population of every generation (hexaload.runs.fronts)
    checkpoint/population_0001.npz   the algorithm's population (raw pymoo arrays)
    checkpoint/state.json            generation, n_eval, generator state, config fingerprint
    front.csv                        the final non-dominated feasible set (at the end)

The generations are written together at most :data:`CHECKPOINT_SECONDS` apart (and at the
last generation; :class:`RunRecorder`), each generation's history file and ``generations.csv``
before the checkpoint of the newest. An exception or Ctrl-C writes the generations finished so
far; a killed process loses at most those of the last interval. A run interrupted at any point
is resumed with ``resume=True`` from the last complete checkpoint and reaches exactly
the same result as an uninterrupted run (:meth:`NSGA2Run.restore`).

A run can also be computed elsewhere (a worker process, a Dask worker) and recorded here:
:func:`prepare_nsga2` reads the folder (checkpoint, settings) and gives a picklable
:class:`NSGA2Task`; :func:`compute_nsga2` runs it in memory and returns every generation's
report; :func:`record_nsga2` writes the folder from them, with the same content as
:func:`run_nsga2` writes generation by generation (only times differ). Only this process
writes files; the worker needs no shared file system.

Objective signs: pymoo minimises. A problem that maximises a quantity returns its negative in
``F`` and declares ``objective_senses`` (``"max"``); every file in the run folder except the
raw checkpoint reports such objectives with their natural sign.
"""

from __future__ import annotations

import contextlib
import dataclasses
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike
from pymoo.core.problem import Problem

from hexaload.io import progress, read_numeric_csv, write_csv
from hexaload.optimisation.labels import ProblemLabels, generation_summary
from hexaload.optimisation.nsga2 import AlgorithmState, GenerationReport, NSGA2Run, RunResult
from hexaload.runs.checkpoint import Checkpoint, load_checkpoint, write_checkpoint
from hexaload.runs.fronts import population_columns
from hexaload.runs.guard import output_guard
from hexaload.runs.metadata import RUN_INFO, note_resume, read_run_info, write_run_info
from hexaload.runs.settings import check_same_settings, normalise, problem_fingerprint
from hexaload.validation import check_bool, check_real

__all__ = [
    "ComputedRun",
    "NSGA2Task",
    "PreparedRun",
    "RunRecorder",
    "compute_nsga2",
    "prepare_nsga2",
    "record_nsga2",
    "run_nsga2",
]


def _history_columns(generation: int, labels: ProblemLabels, arrays: Mapping[str, np.ndarray], cv: np.ndarray):
    n = len(cv)
    cols = {"generation": [generation] * n,
            **population_columns(labels, arrays["X"], arrays["F"], arrays["G"], arrays["H"], cv, np.arange(n))}
    if "data.rank" in arrays:
        rank = np.where(arrays["present.rank"], arrays["data.rank"], -1)
    else:
        rank = np.full(n, -1)
    cols["rank"] = rank.astype(int)
    return cols


def _read_summary(run_dir: Path, generation: int, labels: ProblemLabels) -> list[dict[str, float]]:
    names = ["generation", "n_eval", "n_feasible", "n_front", "min_cv", *(f"best_{o}" for o in labels.objectives)]
    data = read_numeric_csv(run_dir / "generations.csv", names, allow_nan=True)
    keep = data["generation"] <= generation
    gens = data["generation"][keep]
    if not np.array_equal(gens, np.arange(1, generation + 1)):
        raise ValueError(
            f"{run_dir / 'generations.csv'}: expected generations 1..{generation} before resuming, "
            f"found {gens.astype(int).tolist()[:10]}{'...' if len(gens) > 10 else ''}"
        )
    ints = {"generation", "n_eval", "n_feasible", "n_front"}
    return [{k: (int(data[k][i]) if k in ints else float(data[k][i])) for k in names} for i in np.flatnonzero(keep)]


def _remove_orphans(run_dir: Path) -> None:
    """Delete run files left by an earlier start that never reached its first checkpoint.

    Only this module's own file names are touched (``history/generation_*.csv``,
    ``generations.csv``, ``front.csv``, ``checkpoint/population_*.npz``).
    """
    patterns = ("history/generation_*.csv", "generations.csv", "front.csv", "checkpoint/population_*.npz")
    for pattern in patterns:
        for path in run_dir.glob(pattern):
            path.unlink(missing_ok=True)


#: Seconds between two checkpoints of a running NSGA-II (the last generation, and an interrupted
#: run's last finished one, are always written).
CHECKPOINT_SECONDS = 2.0


class RunRecorder:
    """The per-generation callback that writes a run folder (history, summary, checkpoint).

    The generations are kept in memory and written together (each generation's history file,
    ``generations.csv``, then the checkpoint of the newest one) once ``checkpoint_seconds``
    have passed since the last write, at the last generation, and by :meth:`flush` (an
    interrupted run). Fast runs (surrogate models) thus write their folder a few times instead
    of every generation; the folder at the end is the same, and a resume starts from the newest
    checkpoint, whose generations are all on disk before it.

    Parameters
    ----------
    run_dir : pathlib.Path
    labels : ProblemLabels
    config : dict
        The run's settings (recorded in every checkpoint).
    summary : list of dict
        Rows of ``generations.csv`` already written (a resumed run).
    checkpoint_seconds : float
        Longest wall-clock time between two writes (0: every generation).
    """

    def __init__(self, run_dir: Path, labels: ProblemLabels, config: dict[str, Any], summary: list[dict[str, float]],
                 *, checkpoint_seconds: float = CHECKPOINT_SECONDS):
        self.run_dir = Path(run_dir)
        self.labels = labels
        self.config = config
        self.summary = summary
        self.checkpoint_seconds = float(checkpoint_seconds)
        self._pending: list[GenerationReport] = []
        self._last_write = time.monotonic()

    def __call__(self, report: GenerationReport) -> None:
        self._pending.append(report)
        if report.last or time.monotonic() - self._last_write >= self.checkpoint_seconds:
            self.flush()

    def record_all(self, reports: list[GenerationReport]) -> None:
        """Write the files of several generations at once (a run computed elsewhere): the same
        files as calling the recorder after each, with one summary and one checkpoint write."""
        self._pending.extend(reports)
        self.flush()

    def flush(self) -> None:
        """Write the generations kept in memory: history files, summary, then the checkpoint."""
        reports, self._pending = self._pending, []
        if not reports:
            return
        for report in reports:
            arrays = report.state.arrays
            write_csv(self.run_dir / "history" / f"generation_{report.generation:04d}.csv",
                      _history_columns(report.generation, self.labels, arrays, report.CV))
            self.summary.append(generation_summary(report.generation, report.n_eval, self.labels, arrays["F"], report.CV))
        names = list(self.summary[0])
        write_csv(self.run_dir / "generations.csv", {k: [r[k] for r in self.summary] for k in names})
        last = reports[-1]
        write_checkpoint(self.run_dir, last.state, self.config, completed=last.last)
        self._last_write = time.monotonic()

    def finish(self, result: RunResult) -> None:
        """Write ``front.csv`` of the final population."""
        write_csv(self.run_dir / "front.csv",
                  population_columns(self.labels, result.X, result.F, result.G, result.H, result.CV, result.front))


@dataclass(frozen=True)
class NSGA2Task:
    """What a worker needs to compute one NSGA-II run in memory (picklable, no paths).

    Attributes
    ----------
    problem : pymoo Problem
    options : dict
        Keyword arguments of :class:`~hexaload.optimisation.nsga2.NSGA2Run`.
    start : AlgorithmState or None
        The checkpointed state to continue from (None: a new run).
    """

    problem: Problem
    options: dict[str, Any]
    start: AlgorithmState | None = field(default=None, repr=False)


@dataclass(frozen=True)
class ComputedRun:
    """What :func:`compute_nsga2` sends back: each generation's report and the result."""

    reports: list[GenerationReport] = field(repr=False)
    result: RunResult = field(repr=False)
    seconds: float = 0.0


@dataclass(frozen=True)
class PreparedRun:
    """A run folder read and checked by :func:`prepare_nsga2`, ready to be computed anywhere.

    Attributes
    ----------
    run_dir : pathlib.Path
    task : NSGA2Task
    fingerprint : dict
        The settings every checkpoint records (a resume must match them).
    checkpoint : Checkpoint or None
        The checkpoint the run continues from.
    labels : ProblemLabels
    command : str
    seed, n_gen : int
    """

    run_dir: Path
    task: NSGA2Task
    fingerprint: dict[str, Any] = field(repr=False)
    checkpoint: Checkpoint | None = field(repr=False)
    labels: ProblemLabels = field(repr=False)
    command: str = "nsga2"
    seed: int = 0
    n_gen: int = 0
    run: NSGA2Run | None = field(default=None, repr=False, compare=False)


def prepare_nsga2(
    problem: Problem,
    out_dir: str | Path,
    *,
    seed: int,
    pop_size: int = 200,
    n_gen: int = 100,
    eta_c: ArrayLike = 20.0,
    eta_m: ArrayLike = 20.0,
    prob_crossover: float = 0.9,
    prob_var_crossover: ArrayLike = 0.5,
    prob_mutation: ArrayLike | None = None,
    eliminate_duplicates: bool = True,
    resume: bool = False,
    labels: ProblemLabels | None = None,
    command: str = "nsga2",
    extra_config: Mapping[str, Any] | None = None,
) -> PreparedRun:
    """Check the settings against ``out_dir`` and build the run's :class:`NSGA2Task`; writes nothing.

    Parameters and errors as :func:`run_nsga2`.
    """
    check_bool(resume, "resume")
    options: dict[str, Any] = dict(
        seed=seed,
        pop_size=pop_size,
        n_gen=n_gen,
        eta_c=eta_c,
        eta_m=eta_m,
        prob_crossover=prob_crossover,
        prob_var_crossover=prob_var_crossover,
        prob_mutation=prob_mutation,
        eliminate_duplicates=eliminate_duplicates,
        labels=labels,
    )
    run = NSGA2Run(problem, **options)
    labels = run.labels
    options["labels"] = labels
    run_dir = Path(out_dir)
    fingerprint = normalise(
        {
            **run.settings(),
            "problem": problem_fingerprint(problem),
            "labels": labels.to_dict(),
            "extra": dict(extra_config) if extra_config is not None else None,
        }
    )
    ck: Checkpoint | None = load_checkpoint(run_dir)
    if ck is not None and not resume:
        raise ValueError(
            f"{run_dir} already holds a run checkpointed at generation {ck.generation}; "
            "pass resume=True to continue it, or choose an empty folder"
        )
    start = None
    if ck is not None:
        check_same_settings(ck.config, fingerprint, what=f"cannot resume {run_dir}: the settings differ from the checkpoint")
        if run.n_gen < ck.generation:
            raise ValueError(f"n_gen must be >= the checkpointed generation {ck.generation}, got {run.n_gen}")
        start = ck.algorithm_state()
        _check_run_info(run_dir, fingerprint, run.seed)
    return PreparedRun(run_dir=run_dir, task=NSGA2Task(problem, options, start), fingerprint=fingerprint,
                       checkpoint=ck, labels=labels, command=command, seed=run.seed, n_gen=run.n_gen,
                       run=run)  # fmt: skip


def _check_run_info(run_dir: Path, fingerprint: dict[str, Any], seed: int) -> None:
    """Refuse to resume a folder whose ``run.json`` records other settings than its checkpoint.

    The settings of the checkpoint and of the call agree (checked before); a ``run.json`` edited
    by hand (another seed or population size) would claim settings the results do not have. Its
    ``n_gen`` is not compared: every resume records the ``n_gen`` it runs to. A missing
    ``run.json`` is no refusal: the resume writes it again from the checkpoint (:func:`_open_folder`).
    """
    path = run_dir / RUN_INFO
    if not path.exists():
        return
    info = read_run_info(run_dir)
    config = info.get("config") if isinstance(info, dict) else None
    if not isinstance(config, dict):
        raise ValueError(f"{path}: not the run metadata of an NSGA-II run (no 'config' table); "
                         "delete it and resume: it is then written again from the checkpoint")
    recorded = {"seed": info.get("seed"), "config": {k: v for k, v in config.items() if k != "n_gen"}}
    check_same_settings(
        recorded, {"seed": seed, "config": fingerprint},
        what=f"cannot resume {run_dir}: {path} records other settings than the checkpoint and this call "
             "(recorded -> checkpoint)",
        hint=f"restore {RUN_INFO}, or delete it and resume: it is then written again from the checkpoint",
    )


def compute_nsga2(task: NSGA2Task) -> ComputedRun:
    """Run ``task`` in memory (on a worker): every generation's report and the final result."""
    t0 = time.perf_counter()
    run = NSGA2Run(task.problem, **task.options)
    if task.start is not None:
        run.restore(task.start)
    reports: list[GenerationReport] = []
    result = run.run(reports.append)
    return ComputedRun(reports=reports, result=result, seconds=time.perf_counter() - t0)


def _open_folder(prepared: PreparedRun) -> list[dict[str, float]]:
    """Write ``run.json`` of a new run (or the resume note); the summary rows so far."""
    run_dir, ck = prepared.run_dir, prepared.checkpoint
    if ck is not None:
        summary = _read_summary(run_dir, ck.generation, prepared.labels)
        if prepared.n_gen > ck.generation:  # the front of an earlier finish would be stale from now on
            (run_dir / "front.csv").unlink(missing_ok=True)
        note = {}
        if not (run_dir / RUN_INFO).exists():  # deleted: written again from what runs (= the checkpoint)
            write_run_info(run_dir, command=prepared.command, config={**prepared.fingerprint, "n_gen": prepared.n_gen},
                           seed=prepared.seed)  # fmt: skip
            note = {"run_info": f"{RUN_INFO} was missing; written again from the checkpoint"}
        note_resume(run_dir, at_generation=ck.generation, n_gen=prepared.n_gen, **note)
        return summary
    run_dir.mkdir(parents=True, exist_ok=True)
    _remove_orphans(run_dir)
    write_run_info(run_dir, command=prepared.command, config={**prepared.fingerprint, "n_gen": prepared.n_gen},
                   seed=prepared.seed)  # fmt: skip
    return []


def _close_folder(prepared: PreparedRun, recorder: RunRecorder, result: RunResult) -> RunResult:
    ck = prepared.checkpoint
    if ck is not None and result.generation == ck.generation and not ck.completed:
        write_checkpoint(prepared.run_dir, result.state, prepared.fingerprint, completed=True)
    recorder.finish(result)
    return dataclasses.replace(result, run_dir=prepared.run_dir)


def record_nsga2(prepared: PreparedRun, computed: ComputedRun) -> RunResult:
    """Write the run folder of a run computed elsewhere (:func:`compute_nsga2`).

    The folder ends as :func:`run_nsga2` would have left it: ``run.json``, the history of
    every generation, ``generations.csv``, the last checkpoint and ``front.csv``.
    """
    with output_guard(prepared.run_dir, kind=prepared.command, check_run_folders=False):
        summary = _open_folder(prepared)
        recorder = RunRecorder(prepared.run_dir, prepared.labels, prepared.fingerprint, summary)
        recorder.record_all(computed.reports)
        return _close_folder(prepared, recorder, computed.result)


def run_nsga2(
    problem: Problem,
    out_dir: str | Path,
    *,
    seed: int,
    pop_size: int = 200,
    n_gen: int = 100,
    eta_c: ArrayLike = 20.0,
    eta_m: ArrayLike = 20.0,
    prob_crossover: float = 0.9,
    prob_var_crossover: ArrayLike = 0.5,
    prob_mutation: ArrayLike | None = None,
    eliminate_duplicates: bool = True,
    resume: bool = False,
    callback: Callable[[GenerationReport], None] | None = None,
    show_progress: bool = True,
    labels: ProblemLabels | None = None,
    command: str = "nsga2",
    extra_config: Mapping[str, Any] | None = None,
    checkpoint_seconds: float = CHECKPOINT_SECONDS,
) -> RunResult:
    """Run (or resume) NSGA-II on ``problem``, checkpointed into ``out_dir`` (:class:`RunRecorder`).

    Parameters
    ----------
    problem : pymoo.core.problem.Problem
        Any bounded problem; minimises ``F``, constraints ``G <= 0`` (and ``H = 0``).
    out_dir : str or pathlib.Path
        The run folder (created if needed).
    seed, pop_size, n_gen, eta_c, eta_m, prob_crossover, prob_var_crossover, prob_mutation,
    eliminate_duplicates, labels
        As :class:`~hexaload.optimisation.nsga2.NSGA2Run`.
    resume : bool
        Continue the run checkpointed in ``out_dir``. Every setting must match the checkpoint
        except ``n_gen``, which may be raised to extend a run (the result equals a run made with
        the larger ``n_gen`` from the start). Without a checkpoint a new run starts. With
        ``resume=False`` a folder that already holds a checkpoint is refused.
    callback : callable, optional
        ``callback(report: GenerationReport)`` after each generation. An exception in it (or an
        interrupt) stops the run; the generations finished so far are written, so the folder
        resumes from the last one.
    show_progress : bool
        Show a progress bar (stderr, only on a terminal).
    command : str
        Recorded in ``run.json``.
    extra_config : mapping, optional
        JSON-able settings of the caller (scheme, surrogate, ...), recorded in ``run.json`` and
        part of the configuration a resume must match.
    checkpoint_seconds : float
        Longest wall-clock time between two writes of the folder (default 2 s; 0: every
        generation). Not a setting of the run: the files at the end do not depend on it.

    Returns
    -------
    RunResult

    Raises
    ------
    ValueError
        Invalid settings, a problem without bounds, an existing run with ``resume=False``, a
        checkpoint whose configuration differs, or ``n_gen`` below the checkpointed generation.
    """
    seconds = check_real(checkpoint_seconds, "checkpoint_seconds", 0.0, unit="s")
    # one writer per run folder (re-entered when the command holds it already)
    with output_guard(out_dir, kind=command, check_run_folders=False):
        prepared = prepare_nsga2(
            problem, out_dir, seed=seed, pop_size=pop_size, n_gen=n_gen, eta_c=eta_c, eta_m=eta_m,
            prob_crossover=prob_crossover, prob_var_crossover=prob_var_crossover, prob_mutation=prob_mutation,
            eliminate_duplicates=eliminate_duplicates, resume=resume, labels=labels, command=command,
            extra_config=extra_config,
        )  # fmt: skip
        run = prepared.run
        if prepared.task.start is not None:
            run.restore(prepared.task.start)
        summary = _open_folder(prepared)
        recorder = RunRecorder(prepared.run_dir, prepared.labels, prepared.fingerprint, summary,
                               checkpoint_seconds=seconds)
        with progress("NSGA-II", total=run.n_gen, enabled=show_progress, completed=run.start) as bar:

            def each_generation(report: GenerationReport) -> None:
                recorder(report)
                bar.advance(1)
                if callback is not None:
                    callback(report)

            try:
                result = run.run(each_generation)
            except BaseException:
                # an interrupt or a failure: keep every generation finished so far for the resume
                with contextlib.suppress(Exception):
                    recorder.flush()
                raise
        return _close_folder(prepared, recorder, result)
