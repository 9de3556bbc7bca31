"""The mechanism's optimisation problem for pymoo (paper §3.1, SPEC §5 and §7).

Decision variables: the five genes of :data:`hexaload.model.GENE_NAMES` inside
:data:`hexaload.model.GENE_BOUNDS`. Objectives: maximise WSI (deg), GSI (kN/µm) and GLI, in the
order of :data:`hexaload.surrogate.surrogates.OBJECTIVES`; pymoo minimises, so ``F = -value``
and the problem declares ``objective_senses = ("max", "max", "max")`` (the run folder reports
natural signs). Constraint: ``WSI >= wsi_min`` (25° by default) as ``G = wsi_min - WSI <= 0``,
handled by pymoo's constraint-domination.

Two sources of the objectives:

* :class:`SurrogateProblem` — the three MARS models of a :class:`SurrogateSet` (the default of
  the study). The constraint uses the surrogate's WSI, as the objectives do.
* :class:`FullModelProblem` — the full model (:func:`hexaload.model.evaluate.evaluate_designs`),
  the whole population per call, optionally in ``jobs`` worker processes.

Designs without a home pose (the legs cannot close at ``home_fraction`` of the stroke) have
WSI = 0 and GSI = GLI = NaN in the full model. The problem maps NaN objectives to 0, the
physical worst value of each index (no workspace, no stiffness, no load capacity), so such
designs violate the constraint by ``wsi_min`` (they are infeasible whenever ``wsi_min > 0``) and
are dominated by every design with a home pose; nothing NaN reaches pymoo or the run folder.
:attr:`FullModelProblem.n_nan` counts the designs so treated.
"""

from __future__ import annotations

import hashlib
from pathlib import Path
from typing import Any

import numpy as np
from pymoo.core.problem import Problem

from hexaload.model.design import GENE_BOUNDS, Rig, check_design_array
from hexaload.model.indices import IndexSettings
from hexaload.model.vocabulary import GENE_NAMES, OBJECTIVES
from hexaload.surrogate.eta import read_eta_file
from hexaload.surrogate.surrogates import SurrogateSet
from hexaload.validation import ParameterError, check_int, check_option, check_real, check_type

__all__ = [
    "CONSTRAINT_NAME",
    "DEFAULT_WSI_MIN",
    "MODEL_SOURCES",
    "FullModelProblem",
    "MechanismProblem",
    "SurrogateProblem",
    "default_eta_file",
    "load_surrogates",
    "make_problem",
    "mechanism_problem",
    "surrogate_fingerprint",
]

#: Paper §3.1: WSI(x) >= 25°.
DEFAULT_WSI_MIN = 25.0
#: Column name of the constraint ``G = wsi_min - WSI`` in the run folder.
CONSTRAINT_NAME = "wsi_shortfall_deg"
#: Sources of the objectives.
MODEL_SOURCES = ("surrogate", "full")


def _check_wsi_min(value: Any) -> float:
    return check_real(value, "wsi_min", 0.0, 90.0, unit="deg")


def surrogate_fingerprint(surrogates: SurrogateSet, outputs=OBJECTIVES) -> str:
    """SHA-256 of the models' JSON (identifies the surrogate in ``run.json`` and on resume).

    ``outputs``: the modelled indices that enter, in order (default the paper's three).
    """
    h = hashlib.sha256()
    for o in outputs:
        h.update(o.encode())
        h.update(surrogates.models[o].to_json(indent=None).encode())
    return h.hexdigest()


class MechanismProblem(Problem):
    """Common part: bounds, labels, constraint, NaN treatment. Subclasses provide :meth:`indices`.

    Parameters
    ----------
    wsi_min : float
        Constraint threshold in degrees (``G = wsi_min - WSI``), paper 25°.
    """

    #: Labels read by :func:`hexaload.runs.nsga2.problem_labels`.
    variable_names: tuple[str, ...] = GENE_NAMES
    objective_names: tuple[str, ...] = OBJECTIVES
    objective_senses: tuple[str, ...] = ("max", "max", "max")
    constraint_names: tuple[str, ...] = (CONSTRAINT_NAME,)
    #: ``"surrogate"`` or ``"full"``.
    source: str = ""

    def __init__(self, *, wsi_min: float = DEFAULT_WSI_MIN) -> None:
        self.wsi_min = _check_wsi_min(wsi_min)
        self.n_nan = 0
        super().__init__(
            n_var=len(GENE_NAMES),
            n_obj=len(OBJECTIVES),
            n_ieq_constr=1,
            xl=np.array(GENE_BOUNDS[:, 0], dtype=float),
            xu=np.array(GENE_BOUNDS[:, 1], dtype=float),
            vtype=float,
        )

    # -- to be provided --------------------------------------------------------------------
    def indices(self, X: np.ndarray) -> np.ndarray:
        """Objectives in natural sign, shape (n, 3) (WSI deg, GSI kN/µm, GLI); may hold NaN."""
        raise NotImplementedError

    def run_config(self) -> dict[str, Any]:
        """JSON-able settings (recorded in ``run.json``, checked on resume)."""
        return {"source": self.source, "wsi_min_deg": self.wsi_min}

    # -- public helpers --------------------------------------------------------------------
    def objectives(self, X) -> np.ndarray:
        """Objectives in natural sign after the NaN treatment, shape (n, 3)."""
        X = np.asarray(check_design_array(X), dtype=float).reshape(-1, len(GENE_NAMES))
        values = np.array(self.indices(X), dtype=float).reshape(-1, len(OBJECTIVES))
        bad = ~np.isfinite(values)
        if bad.any():
            self.n_nan += int(bad.any(axis=1).sum())
            values[bad] = 0.0
        return values

    def constraint(self, values: np.ndarray) -> np.ndarray:
        """``G = wsi_min - WSI`` of natural-sign objectives, shape (n, 1)."""
        return (self.wsi_min - np.asarray(values, dtype=float)[:, 0])[:, None]

    def _evaluate(self, x, out, *args, **kwargs):
        values = self.objectives(x)
        out["F"] = -values
        out["G"] = self.constraint(values)


class SurrogateProblem(MechanismProblem):
    """Objectives and constraint from the MARS surrogates.

    Parameters
    ----------
    surrogates : SurrogateSet
    wsi_min : float
        Threshold of the constraint on the surrogate's WSI, degrees.
    """

    source = "surrogate"

    def __init__(self, surrogates: SurrogateSet, *, wsi_min: float = DEFAULT_WSI_MIN) -> None:
        check_type(surrogates, "surrogates", SurrogateSet, "a SurrogateSet")
        if not surrogates.is_paper:
            raise ValueError(
                f"the paper's problem needs surrogates of {', '.join(OBJECTIVES)} on the five genes; this set models "
                f"{', '.join(surrogates.outputs)} on {', '.join(surrogates.inputs)}"
            )
        self.surrogates = surrogates
        self._fingerprint = surrogate_fingerprint(surrogates)
        super().__init__(wsi_min=wsi_min)

    def indices(self, X: np.ndarray) -> np.ndarray:
        return self.surrogates.predict(X)

    def run_config(self) -> dict[str, Any]:
        return {
            **super().run_config(),
            "surrogate_sha256": self._fingerprint,
            "surrogate_info": self.surrogates.info,
        }


class FullModelProblem(MechanismProblem):
    """Objectives and constraint from the full model, the whole population per call.

    The population is split into balanced chunks over the workers of ``scheduler`` (or of a
    ``jobs``-process pool), which stay up from one generation to the next (a warm pool for the
    whole run). The results do not depend on where they were computed.

    Parameters
    ----------
    rig : Rig, optional
        Default: ``Rig()`` (the calibrated defaults).
    settings : IndexSettings, optional
    jobs : int
        Worker processes for each population evaluation (1: in this process); the process-wide
        warm pool of :func:`hexaload.execution.shared_pool`.
    scheduler : Scheduler or str, optional
        Where the chunks run instead (:mod:`hexaload.execution`); a specification string opens
        a scheduler owned by the problem (:meth:`close` stops it), a
        :class:`~hexaload.execution.Scheduler` is used as it is and left open.
    wsi_min : float

    Notes
    -----
    The scheduler is not part of the problem's fingerprint (:meth:`run_config`), so a run
    started on one scheduler resumes on another; it is not pickled either: a copy of the
    problem sent to a worker evaluates in that worker's process.
    """

    source = "full"

    def __init__(
        self,
        rig: Rig | None = None,
        settings: IndexSettings | None = None,
        *,
        jobs: int = 1,
        scheduler=None,
        wsi_min: float = DEFAULT_WSI_MIN,
    ) -> None:
        check_int(jobs, "jobs", 1)
        self.rig = Rig() if rig is None else rig
        self.settings = IndexSettings() if settings is None else settings
        self.jobs = jobs
        self._owned_scheduler = None
        if scheduler is not None and not hasattr(scheduler, "map"):
            from hexaload.execution import Scheduler

            if jobs != 1:
                raise ParameterError("jobs", f"give either jobs or scheduler, not both (jobs={jobs}, scheduler={scheduler!r})")
            scheduler = self._owned_scheduler = Scheduler(scheduler)
        self.scheduler = scheduler
        super().__init__(wsi_min=wsi_min)

    def __getstate__(self):
        state = dict(self.__dict__)
        state["scheduler"] = None
        state["_owned_scheduler"] = None
        state["jobs"] = 1
        return state

    def close(self) -> None:
        """Stop the workers of a scheduler this problem opened itself (idempotent)."""
        owned, self._owned_scheduler = self._owned_scheduler, None
        if owned is not None:
            owned.close()
            self.scheduler = None

    def indices(self, X: np.ndarray) -> np.ndarray:
        from hexaload.model.evaluate import evaluate_designs

        if self.scheduler is not None:
            res = evaluate_designs(X, self.rig, self.settings, scheduler=self.scheduler)
        else:
            res = evaluate_designs(X, self.rig, self.settings, jobs=self.jobs)
        return np.column_stack([res[o] for o in OBJECTIVES])

    def run_config(self) -> dict[str, Any]:
        # jobs and scheduler are left out on purpose: they do not change any result, so a
        # resume may use others
        return {
            **super().run_config(),
            "rig": self.rig.model_dump(mode="json"),
            "settings": self.settings.model_dump(mode="json"),
        }


def default_eta_file(models: str | Path | None, eta_file: str | Path | None) -> Path | None:
    """``eta_file`` if given, else ``MODELS/eta.json`` when it exists, else None."""
    if eta_file is not None:
        return Path(eta_file)
    if models is not None and (Path(models) / "eta.json").is_file():
        return Path(models) / "eta.json"
    return None


def load_surrogates(models: str | Path | None) -> SurrogateSet:
    """The surrogate set of folder ``models`` (required by the surrogate model)."""
    if models is None:
        raise ParameterError(
            "models", "the surrogate model needs models=DIR (a surrogate folder written by `hexaload fit`)"
        )
    return SurrogateSet.load(models)


def make_problem(
    model: str = "surrogate",
    *,
    surrogates: SurrogateSet | None = None,
    rig: Rig | None = None,
    settings: IndexSettings | None = None,
    jobs: int = 1,
    scheduler=None,
    wsi_min: float = DEFAULT_WSI_MIN,
) -> MechanismProblem:
    """The problem for ``model`` (``"surrogate"`` needs ``surrogates``; ``"full"`` uses the rig,
    evaluated on ``scheduler`` or ``jobs`` processes, see :class:`FullModelProblem`)."""
    check_option(model, "model", MODEL_SOURCES)
    if model == "surrogate":
        if surrogates is None:
            raise ParameterError("surrogates", "the surrogate model needs a surrogate set (surrogates, a folder written by `hexaload fit`)")
        return SurrogateProblem(surrogates, wsi_min=wsi_min)
    return FullModelProblem(rig, settings, jobs=jobs, scheduler=scheduler, wsi_min=wsi_min)


def mechanism_problem(
    model: str = "surrogate",
    *,
    models: str | Path | None = None,
    eta_file: str | Path | None = None,
    rig=None,
    jobs: int = 1,
    scheduler=None,
    wsi_min: float = 25.0,
) -> tuple[Problem, dict[str, np.ndarray], dict[str, Any]]:
    """The mechanism problem and η vectors the studies' commands use.

    Parameters
    ----------
    model : {"surrogate", "full"}
    models : path, optional
        Surrogate folder (``hexaload fit``); required for ``surrogate``.
    eta_file : path, optional
        ``eta.json`` (``hexaload sensitivity``); default ``MODELS/eta.json``.
    rig : Rig, optional
    jobs : int
        Worker processes of the full model.
    scheduler : Scheduler or str, optional
        Where the full model's chunks run (see :class:`FullModelProblem`).
    wsi_min : float
        Constraint WSI >= wsi_min (deg).

    Returns
    -------
    problem, eta, description
        ``eta`` maps ``unweighted``, ``gsi``, ``wsi``, ``gli`` to vectors of shape (5,);
        ``description`` is JSON-able provenance for ``study.json``.
    """
    check_option(model, "model", MODEL_SOURCES)
    eta_file = default_eta_file(models, eta_file)
    if eta_file is None:
        raise ParameterError(
            "eta_file", "eta_file is needed (eta.json written by `hexaload sensitivity`), or a models folder holding one"
        )
    eta = read_eta_file(eta_file)
    surrogates = load_surrogates(models) if model == "surrogate" else None
    problem = make_problem(model, surrogates=surrogates, rig=rig, jobs=jobs, scheduler=scheduler, wsi_min=wsi_min)
    desc = {"model": model, "models": None if models is None else str(models), "eta_file": str(eta_file),
            "wsi_min_deg": float(wsi_min)}
    return problem, eta, desc
