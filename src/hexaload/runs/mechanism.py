"""Mechanism optimisation run folders: a scheme's η on a mechanism problem, written and read.

:func:`run_scheme` is what ``hexaload optimize`` calls; it wires :mod:`hexaload.optimisation.schemes`,
:mod:`hexaload.optimisation.problem` and :func:`hexaload.runs.nsga2.run_nsga2` together and
records the choices in ``run.json`` (``config.extra``), where :func:`read_run_front` (used by
``hexaload compare-schemes`` and ``hexaload select``) finds them.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from hexaload.model.design import Rig
from hexaload.model.vocabulary import GENE_NAMES, OBJECTIVES
from hexaload.optimisation.nsga2 import GenerationReport, RunResult
from hexaload.optimisation.problem import MechanismProblem
from hexaload.optimisation.schemes import SCHEME_LABELS, Scheme
from hexaload.runs.checkpoint import load_checkpoint
from hexaload.runs.fronts import FrontTable, read_front
from hexaload.runs.metadata import read_run_info
from hexaload.runs.nsga2 import CHECKPOINT_SECONDS, PreparedRun, prepare_nsga2, run_nsga2
from hexaload.validation import check_type, plain

__all__ = ["RUN_KIND", "RunFront", "check_front_is_final", "prepare_scheme", "read_run_front", "run_scheme", "scheme_config"]

#: ``config.extra.kind`` of a run folder written by :func:`run_scheme`.
RUN_KIND = "hexaload.mechanism-optimisation"


def scheme_config(problem: MechanismProblem, scheme: Scheme, rig: Rig | None = None) -> dict[str, Any]:
    """The ``config.extra`` a scheme's run records (and a resume must match)."""
    check_type(problem, "problem", MechanismProblem, "a hexaload MechanismProblem")
    check_type(scheme, "scheme", Scheme, "a Scheme")
    the_rig = getattr(problem, "rig", None) or (Rig() if rig is None else rig)
    return {
        "kind": RUN_KIND,
        "scheme": scheme.name,
        "scheme_label": scheme.label,
        "eta": scheme.eta.tolist(),
        "model": problem.source,
        "wsi_min_deg": problem.wsi_min,
        "rig": the_rig.model_dump(mode="json"),
    }


def run_scheme(
    problem: MechanismProblem,
    scheme: Scheme,
    out_dir: str | Path,
    *,
    seed: int,
    pop_size: int = 200,
    n_gen: int = 100,
    rig: Rig | None = None,
    resume: bool = False,
    callback: Callable[[GenerationReport], None] | None = None,
    show_progress: bool = True,
    command: str = "optimize",
    checkpoint_seconds: float = CHECKPOINT_SECONDS,
) -> RunResult:
    """NSGA-II on ``problem`` with the scheme's per-gene η for SBX and PM.

    Parameters
    ----------
    problem : MechanismProblem
        :class:`SurrogateProblem` or :class:`FullModelProblem`.
    scheme : Scheme
    out_dir : path
        The run folder (see :func:`run_nsga2`).
    seed, pop_size, n_gen, resume, callback, show_progress, command, checkpoint_seconds
        As :func:`run_nsga2` (paper: 200 × 100; ``p_c = 0.9``, ``p_m = 1/5``).
    rig : Rig, optional
        The rig the designs are for, recorded for the full-model verification of
        ``hexaload select`` (for a surrogate run: the rig the surrogate is meant to stand
        for). Default ``Rig()``; a full-model problem's own rig takes precedence.

    Returns
    -------
    RunResult
    """
    extra = scheme_config(problem, scheme, rig)
    return run_nsga2(
        problem,
        out_dir,
        seed=seed,
        pop_size=pop_size,
        n_gen=n_gen,
        eta_c=scheme.eta_c,
        eta_m=scheme.eta_m,
        resume=resume,
        callback=callback,
        show_progress=show_progress,
        command=command,
        extra_config=extra,
        checkpoint_seconds=checkpoint_seconds,
    )


def prepare_scheme(
    problem: MechanismProblem,
    scheme: Scheme,
    out_dir: str | Path,
    *,
    seed: int,
    pop_size: int = 200,
    n_gen: int = 100,
    rig: Rig | None = None,
    resume: bool = False,
    command: str = "optimize",
) -> PreparedRun:
    """The run of :func:`run_scheme`, prepared to be computed elsewhere
    (:func:`hexaload.runs.nsga2.compute_nsga2`, then :func:`hexaload.runs.nsga2.record_nsga2`)."""
    return prepare_nsga2(
        problem, out_dir, seed=seed, pop_size=pop_size, n_gen=n_gen, eta_c=scheme.eta_c, eta_m=scheme.eta_m,
        resume=resume, command=command, extra_config=scheme_config(problem, scheme, rig),
    )  # fmt: skip


@dataclass(frozen=True)
class RunFront:
    """The final front of one run folder.

    Attributes
    ----------
    run_dir : pathlib.Path
    scheme : str
        Scheme name from ``run.json`` (``config.extra.scheme``), or ``"unknown"``.
    label : str
        Display label (the scheme's, with the folder name when two runs share a scheme).
    model : str
        ``surrogate`` or ``full`` (``"unknown"`` for a foreign run folder).
    seed : int or None
    X : numpy.ndarray, shape (n, 5)
    objectives : numpy.ndarray, shape (n, 3)
        WSI deg, GSI kN/µm, GLI in natural sign, as the run's model computed them.
    individual : numpy.ndarray of int, shape (n,)
        Index in the final population.
    info : dict
        ``run.json`` contents.
    """

    run_dir: Path
    scheme: str
    label: str
    model: str
    seed: int | None
    X: np.ndarray
    objectives: np.ndarray
    individual: np.ndarray
    info: dict[str, Any] = field(repr=False)


def check_front_is_final(run_dir: str | Path, info: dict[str, Any], table: FrontTable) -> None:
    """Refuse a ``front.csv`` that is not the front of the run's last generation.

    A folder without a checkpoint (a front exported on its own) is not checked. Otherwise the
    run must have finished (its checkpoint marked complete at the generation ``run.json``
    asks for: a run extended with ``resume`` and interrupted is not), and the front's rows must
    be members of the checkpointed final population.

    Raises
    ------
    ValueError
        Naming the run folder, the generations and what to do.
    """
    run_dir = Path(run_dir)
    ck = load_checkpoint(run_dir)
    if ck is None:
        return  # a front exported without its checkpoint: nothing to check it against
    n_gen = (info.get("config") or {}).get("n_gen")
    if not ck.completed or (isinstance(n_gen, int) and ck.generation != n_gen):
        raise ValueError(
            f"{run_dir}: the run is unfinished (checkpoint at generation {ck.generation} of {plain(n_gen)}), so its "
            "front.csv is not the final front; finish it first (optimize --resume with the same settings)"
        )
    X = np.asarray(ck.arrays["X"], dtype=float)
    idx = table.individual
    if idx.size and (idx.min() < 0 or idx.max() >= len(X) or not np.array_equal(X[idx], table.X)):
        raise ValueError(
            f"{run_dir / 'front.csv'}: its designs are not those of the final population in "
            f"{run_dir / 'checkpoint'} (generation {ck.generation}); the file is stale or was edited"
        )


def read_run_front(run_dir: str | Path) -> RunFront:
    """Read ``front.csv`` and ``run.json`` of a finished ``hexaload optimize`` run folder.

    Only feasible rows are kept (a front of a run without any feasible point is the single
    least-infeasible member; such a run is refused).

    Raises
    ------
    ValueError
        Not a run folder, a run not finished (no ``front.csv``, or a checkpoint ahead of it:
        :func:`check_front_is_final`), other objectives or genes, or no feasible point.
    """
    run_dir = Path(run_dir)
    info = read_run_info(run_dir)
    labels = info.get("config", {}).get("labels", {})
    if labels.get("objectives") != list(OBJECTIVES) or labels.get("variables") != list(GENE_NAMES):
        raise ValueError(
            f"{run_dir}: not a mechanism optimisation run (objectives {labels.get('objectives')}, "
            f"variables {labels.get('variables')}; expected {list(OBJECTIVES)} and {list(GENE_NAMES)})"
        )
    path = run_dir / "front.csv"
    if not path.is_file():
        raise ValueError(f"{run_dir}: no front.csv (the run has not finished; resume it: resume=True)")
    table = read_front(path, GENE_NAMES, OBJECTIVES)
    check_front_is_final(run_dir, info, table)
    feasible = table.feasible
    if not feasible.any():
        raise ValueError(f"{path}: no feasible point in the final front (no design met the WSI constraint)")
    extra = info.get("config", {}).get("extra") or {}
    scheme = str(extra.get("scheme", "unknown"))
    X = table.X[feasible]
    F = table.objectives[feasible]
    return RunFront(
        run_dir=run_dir,
        scheme=scheme,
        label=SCHEME_LABELS.get(scheme, scheme),
        model=str(extra.get("model", "unknown")),
        seed=info.get("seed"),
        X=X,
        objectives=F,
        individual=table.individual[feasible],
        info=info,
    )
