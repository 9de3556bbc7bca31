"""A design study's optimisation problem: any design space, chosen objectives and constraints.

The decision variables are the free variables of a :class:`~hexaload.model.design_space.DesignSpace`
(genes and promoted rig parameters) within its bounds. Each objective is a registered index
(:mod:`hexaload.model.registry`) with a sense, ``"max"`` or ``"min"``; pymoo minimises, so a
maximised index enters as ``F = -value`` and the problem declares ``objective_senses`` (run
folders report natural signs). Each constraint bounds a registered index from below and/or
above and becomes one inequality per bound, by pymoo's constraint-domination:

* ``<index> >= min``: ``G = min - value`` (column ``<index>_below_min``);
* ``<index> <= max``: ``G = value - max`` (column ``<index>_above_max``).

A design whose needed indices are undefined (no home pose: the full model gives NaN) violates
one more constraint, ``indices_undefined`` (``G = 1``); its objectives and other constraints
are then 0, so it ranks by that violation alone, below every design whose indices exist.

Two sources of the index values, as for the paper's problem:
:class:`DesignSurrogateProblem` (one MARS model per needed index, inputs the free variables)
and :class:`DesignFullModelProblem` (the full model, per-design rigs for promoted parameters).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from pymoo.core.problem import Problem

from hexaload.model.design_space import DesignSpace
from hexaload.model.indices import IndexSettings
from hexaload.surrogate.surrogates import SurrogateSet
from hexaload.validation import ParameterError, check_int, check_option, check_type, plain

__all__ = [
    "UNDEFINED_CONSTRAINT",
    "Constraint",
    "DesignFullModelProblem",
    "DesignProblem",
    "DesignSurrogateProblem",
    "Objective",
    "constraint_columns",
]

#: Name of the constraint violated by designs whose indices are undefined.
UNDEFINED_CONSTRAINT = "indices_undefined"
_SENSES = ("max", "min")


def _index_names() -> tuple[str, ...]:
    from hexaload.model.registry import INDICES

    return tuple(INDICES)


@dataclass(frozen=True)
class Objective:
    """An index to maximise or minimise.

    Attributes
    ----------
    index : str
        A registered index name.
    sense : {"max", "min"}
    """

    index: str
    sense: str

    def __post_init__(self) -> None:
        check_option(self.index, "objective index", _index_names())
        check_option(self.sense, f"sense of objective {self.index}", _SENSES)


@dataclass(frozen=True)
class Constraint:
    """Bounds on an index: ``min <= value`` and/or ``value <= max``.

    Attributes
    ----------
    index : str
    min, max : float or None
    """

    index: str
    min: float | None = None
    max: float | None = None

    def __post_init__(self) -> None:
        check_option(self.index, "constraint index", _index_names())
        if self.min is None and self.max is None:
            raise ValueError(f"constraint on {self.index} needs min, max or both")
        for key in ("min", "max"):
            v = getattr(self, key)
            if v is not None and not (isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)):
                raise ValueError(f"constraint {self.index}.{key} must be a finite number, got {plain(v)}")
        if self.min is not None and self.max is not None and not self.min <= self.max:
            raise ValueError(f"constraint on {self.index} needs min <= max, got min {plain(self.min)}, max {plain(self.max)}")

    def columns(self) -> list[str]:
        """The names of this constraint's inequalities."""
        out = []
        if self.min is not None:
            out.append(f"{self.index}_below_min")
        if self.max is not None:
            out.append(f"{self.index}_above_max")
        return out

    def violations(self, values: np.ndarray) -> np.ndarray:
        """``G`` of each inequality for index values of shape (n,): shape (n, len(columns()))."""
        cols = []
        if self.min is not None:
            cols.append(self.min - values)
        if self.max is not None:
            cols.append(values - self.max)
        return np.column_stack(cols)

    def met(self, values: np.ndarray) -> np.ndarray:
        """Whether values of shape (n,) satisfy the constraint (NaN never does)."""
        ok = np.isfinite(values)
        if self.min is not None:
            ok &= values >= self.min
        if self.max is not None:
            ok &= values <= self.max
        return ok

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {k: v for k, v in (("min", self.min), ("max", self.max)) if v is not None}


def constraint_columns(constraints: Sequence[Constraint]) -> tuple[str, ...]:
    """Every inequality column of the constraints, then :data:`UNDEFINED_CONSTRAINT`."""
    return (*(c for con in constraints for c in con.columns()), UNDEFINED_CONSTRAINT)


class DesignProblem(Problem):
    """Common part of the design-study problems. Subclasses provide :meth:`index_values`.

    Parameters
    ----------
    space : DesignSpace
    objectives : sequence of Objective
        At least one; distinct indices.
    constraints : sequence of Constraint
        Distinct indices (may be empty).
    """

    #: ``"surrogate"`` or ``"full"``.
    source: str = ""

    def __init__(self, space: DesignSpace, objectives: Sequence[Objective], constraints: Sequence[Constraint] = ()) -> None:
        check_type(space, "space", DesignSpace, "a DesignSpace")
        objectives, constraints = tuple(objectives), tuple(constraints)
        if not objectives:
            raise ValueError("objectives must hold at least one objective, got none")
        for what, items in (("objectives", [o.index for o in objectives]), ("constraints", [c.index for c in constraints])):
            dup = sorted({i for i in items if items.count(i) > 1})
            if dup:
                raise ValueError(f"{what} name an index more than once: {', '.join(dup)}")
        if space.n_free == 0:
            raise ValueError("the design space has no free variable: nothing to optimise")
        self.space = space
        self.objectives = objectives
        self.constraints = constraints
        #: Indices the problem needs, objectives first, each once.
        self.needed: tuple[str, ...] = tuple(dict.fromkeys([*(o.index for o in objectives), *(c.index for c in constraints)]))
        self.variable_names = space.free
        self.objective_names = tuple(o.index for o in objectives)
        self.objective_senses = tuple(o.sense for o in objectives)
        self.constraint_names = constraint_columns(constraints)
        self.n_undefined = 0
        super().__init__(
            n_var=space.n_free,
            n_obj=len(objectives),
            n_ieq_constr=len(self.constraint_names),
            xl=np.array(space.lower, dtype=float),
            xu=np.array(space.upper, dtype=float),
            vtype=float,
        )

    # -- to be provided --------------------------------------------------------------------------
    def index_values(self, X: np.ndarray) -> np.ndarray:
        """Values of :attr:`needed` (natural sign) of free-variable vectors, shape (n, len(needed)); may hold NaN."""
        raise NotImplementedError

    def run_config(self) -> dict[str, Any]:
        """JSON-able settings (recorded in ``run.json``, checked on resume)."""
        return {
            "source": self.source,
            "space": self.space.to_dict(),
            "objectives": {o.index: o.sense for o in self.objectives},
            "constraints": {c.index: c.to_dict() for c in self.constraints},
        }

    # -- pymoo ----------------------------------------------------------------------------------
    def columns(self, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``F`` (minimised) and ``G`` of index values of shape (n, len(needed))."""
        values = np.asarray(values, dtype=float)
        undefined = ~np.isfinite(values).all(axis=1)
        self.n_undefined += int(undefined.sum())
        v = np.where(np.isfinite(values), values, 0.0)
        col = {name: v[:, j] for j, name in enumerate(self.needed)}
        F = np.column_stack([-col[o.index] if o.sense == "max" else col[o.index] for o in self.objectives])
        G_parts = [c.violations(col[c.index]) for c in self.constraints]
        G_parts.append(undefined.astype(float)[:, None])
        G = np.hstack(G_parts)
        F[undefined] = 0.0
        G[undefined, :-1] = 0.0
        return F, G

    def _evaluate(self, x, out, *args, **kwargs):
        out["F"], out["G"] = self.columns(self.index_values(np.asarray(x, dtype=float)))


class DesignSurrogateProblem(DesignProblem):
    """Index values from MARS surrogates: one model per needed index, inputs the free variables.

    Parameters
    ----------
    space, objectives, constraints
        As :class:`DesignProblem`.
    surrogates : SurrogateSet
        Its inputs must be the space's free variables, its outputs include every needed index.
    """

    source = "surrogate"

    def __init__(self, space: DesignSpace, objectives, constraints, surrogates: SurrogateSet) -> None:
        check_type(surrogates, "surrogates", SurrogateSet, "a SurrogateSet")
        super().__init__(space, objectives, constraints)
        if tuple(surrogates.inputs) != space.free:
            raise ValueError(
                f"the surrogates were fitted on {', '.join(surrogates.inputs)}; the design space's free variables "
                f"are {', '.join(space.free)}"
            )
        missing = [n for n in self.needed if n not in surrogates.models]
        if missing:
            raise ValueError(f"the surrogate set has no model of {', '.join(missing)}")
        self.surrogates = surrogates
        from hexaload.optimisation.problem import surrogate_fingerprint

        self._fingerprint = surrogate_fingerprint(surrogates, self.needed)

    def index_values(self, X: np.ndarray) -> np.ndarray:
        return self.surrogates.predict(X, outputs=self.needed)

    def run_config(self) -> dict[str, Any]:
        return {**super().run_config(), "surrogate_sha256": self._fingerprint, "surrogate_info": self.surrogates.info}


class DesignFullModelProblem(DesignProblem):
    """Index values from the full model (a per-design rig where rig parameters are free).

    Parameters
    ----------
    space, objectives, constraints
        As :class:`DesignProblem`.
    settings : IndexSettings, optional
    jobs : int
        Worker processes per population evaluation (a warm pool kept for the process).
    scheduler : Scheduler, optional
        Where the population's chunks run instead (:mod:`hexaload.execution`; left open). Not
        pickled: a copy of the problem sent to a worker evaluates in that worker.
    """

    source = "full"

    def __init__(self, space: DesignSpace, objectives, constraints=(), *, settings: IndexSettings | None = None,
                 jobs: int = 1, scheduler=None) -> None:
        self.settings = IndexSettings() if settings is None else settings
        self.jobs = check_int(jobs, "jobs", 1)
        self.scheduler = scheduler
        super().__init__(space, objectives, constraints)

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        state["scheduler"] = None
        state["jobs"] = 1
        return state

    def index_values(self, X: np.ndarray) -> np.ndarray:
        res = evaluate_space(self.space, X, self.settings, names=self.needed, jobs=self.jobs, scheduler=self.scheduler)
        return np.column_stack([res[n] for n in self.needed])

    def run_config(self) -> dict[str, Any]:
        # jobs and scheduler are left out on purpose: they do not change any result, so a resume may use others
        return {**super().run_config(), "settings": self.settings.model_dump(mode="json")}


def evaluate_space(
    space: DesignSpace,
    X,
    settings: IndexSettings | None = None,
    *,
    names: Sequence[str] | None = None,
    jobs: int = 1,
    scheduler=None,
    on_progress=None,
) -> dict[str, np.ndarray]:
    """Full-model indices of free-variable vectors of ``space``.

    Parameters
    ----------
    space : DesignSpace
    X : array_like, shape (n, n_free)
    settings : IndexSettings, optional
    names : sequence of str, optional
        Registered indices to return (default: every one).
    jobs : int
        Worker processes (1: in this process; more: the process's warm pool).
    scheduler : Scheduler or str, optional
        Where the chunks run instead (:mod:`hexaload.execution`). The values do not depend on it.
    on_progress : callable, optional
        Called with the number of designs finished by each task.

    Returns
    -------
    dict
        The requested indices and ``wsi_limit``, ``limit_azimuth_deg``, ``limit_leg``; each of length n.
    """
    from hexaload.model.evaluate import evaluate_designs

    designs, rig_arrays = space.model_inputs(X)
    # in this process: one chunk; on workers: balanced chunks (hexaload.execution.balanced_chunks)
    chunk = max(1, designs.shape[0]) if scheduler is None and jobs == 1 else None
    return evaluate_designs(designs, space.rig, settings, jobs=jobs, scheduler=scheduler, chunk=chunk,
                            rig_arrays=rig_arrays, indices=_index_names() if names is None else tuple(names),
                            on_progress=on_progress)


def parse_objectives(table: Mapping[str, Any], *, source: str = "objectives") -> tuple[Objective, ...]:
    """``{index: "max" | "min"}`` → objectives (ValueError naming the key)."""
    out = []
    for name, sense in table.items():
        try:
            out.append(Objective(name, sense))
        except ParameterError as exc:
            raise ValueError(f"{source}: {exc}") from None
    return tuple(out)
