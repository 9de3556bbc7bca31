"""NSGA-II with per-variable SBX and polynomial mutation, run in memory generation by generation.

pymoo 0.6.2's :class:`~pymoo.algorithms.moo.nsga2.NSGA2` with :class:`VectorSBX` (``p_c`` per
mating) and :class:`VectorPM` (``p_m = 1/n_var`` by default) on any bounded pymoo problem
(minimising ``F``, constraints ``G <= 0``, optional equalities ``H = 0``); constraints by
pymoo's constraint-domination (feasible before infeasible, infeasible by total violation).

:class:`NSGA2Run` is the algorithm alone: it touches no file. Per-generation side effects go
through a callback (as pymoo's ``Callback``): it receives a :class:`GenerationReport`, whose
:attr:`~GenerationReport.state` holds everything needed to continue the run later
(:meth:`NSGA2Run.restore`) — the population arrays, the per-individual data NSGA-II uses
(rank, crowding distance), the evaluation count and the ``bit_generator.state`` of the
algorithm's generator, from which pymoo draws every random number. A run restored from a state
reaches exactly the result of an uninterrupted run. The run folder that records these states
(checkpoints, history, fronts) is :func:`hexaload.runs.run_nsga2`.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from numbers import Integral
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike
from pymoo.algorithms.moo.nsga2 import NSGA2
from pymoo.core.population import Population
from pymoo.core.problem import Problem

from hexaload.optimisation.labels import ProblemLabels, problem_labels
from hexaload.optimisation.operators import VectorPM, VectorSBX, check_bounds
from hexaload.optimisation.pareto import nondominated_feasible
from hexaload.validation import (
    MAX_GENERATIONS,
    MAX_POPULATION,
    check_bool,
    check_int,
    check_seed,
    check_size,
    check_type,
    population_bytes,
)

__all__ = [
    "ALGORITHM_NAME",
    "AlgorithmState",
    "GenerationReport",
    "NSGA2Run",
    "RunResult",
    "make_nsga2",
    "population_arrays",
]

#: How the algorithm is described in run settings (part of a run's fingerprint).
ALGORITHM_NAME = "NSGA-II (pymoo) with hexaload VectorSBX/VectorPM"


def make_nsga2(
    n_var: int,
    *,
    pop_size: int = 200,
    eta_c: ArrayLike = 20.0,
    eta_m: ArrayLike = 20.0,
    prob_crossover: float = 0.9,
    prob_var_crossover: ArrayLike = 0.5,
    prob_mutation: ArrayLike | None = None,
    eliminate_duplicates: bool = True,
) -> NSGA2:
    """pymoo NSGA-II with :class:`VectorSBX` and :class:`VectorPM`.

    Parameters
    ----------
    n_var : int
        Number of variables (to validate the vectors now rather than mid-run).
    pop_size : int
        Population size (also the number of offspring per generation).
    eta_c, eta_m : float or array_like, shape () or (n_var,)
        SBX and PM distribution indices (finite, >= 0).
    prob_crossover : float
        ``p_c``: probability that a mating is crossed (default 0.9).
    prob_var_crossover : float or array_like, shape () or (n_var,)
        Per-variable SBX probability within a crossed mating (default 0.5, Deb/pymoo).
    prob_mutation : float, array_like of shape (n_var,), or None
        Per-variable mutation probability ``p_m``; None: ``1/n_var``.
    eliminate_duplicates : bool
        pymoo's duplicate elimination of offspring (default on, as pymoo's NSGA-II).

    Returns
    -------
    pymoo.algorithms.moo.nsga2.NSGA2
        Not yet set up; binary tournament by constraint-domination/crowding, rank-and-crowding
        survival with constraint-domination (pymoo defaults).

    Raises
    ------
    ValueError
        Invalid settings, e.g. an η vector whose length is not ``n_var``.
    """
    n_var = check_int(n_var, "n_var", 1)
    pop_size = check_size(pop_size, "pop_size", MAX_POPULATION, 0, minimum=2, items="individuals", memory=population_bytes)
    check_bool(eliminate_duplicates, "eliminate_duplicates")
    crossover = VectorSBX(eta_c, prob=prob_crossover, prob_var=prob_var_crossover)
    mutation = VectorPM(eta_m, prob=1.0, prob_var=prob_mutation)
    crossover.check(n_var)
    mutation.check(n_var)
    return NSGA2(
        pop_size=pop_size, crossover=crossover, mutation=mutation, eliminate_duplicates=bool(eliminate_duplicates)
    )


# ---------------------------------------------------------------------------------------------
# State and reports
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class AlgorithmState:
    """Everything a run needs to continue: population arrays, counters, generator state.

    Attributes
    ----------
    generation : int
        Completed generations (1 = the evaluated initial population, pymoo's ``n_gen``).
    n_eval : int
        Function evaluations so far.
    rng : dict
        ``bit_generator.state`` of the algorithm's generator (JSON-able).
    arrays : dict of str to numpy.ndarray
        ``X, F, G, H`` of the population and ``data.<key>``/``present.<key>`` for the
        per-individual data (see :func:`population_arrays`).
    """

    generation: int
    n_eval: int
    rng: dict[str, Any]
    arrays: dict[str, np.ndarray] = field(repr=False)


@dataclass(frozen=True)
class GenerationReport:
    """What a per-generation callback receives.

    Attributes
    ----------
    generation : int
        Completed generations (1 = the evaluated initial population, pymoo's ``n_gen``).
    n_gen : int
        Target number of generations.
    n_eval : int
        Function evaluations so far.
    X : numpy.ndarray, shape (pop, n_var)
    F : numpy.ndarray, shape (pop, n_obj)
        Raw (minimised) objectives.
    CV : numpy.ndarray, shape (pop,)
    labels : ProblemLabels
    state : AlgorithmState or None
        The state after this generation (restore it to continue from here).
    last : bool
        This is the run's last generation.
    """

    generation: int
    n_gen: int
    n_eval: int
    X: np.ndarray
    F: np.ndarray
    CV: np.ndarray
    labels: ProblemLabels
    state: AlgorithmState | None = field(default=None, repr=False)
    last: bool = False

    @property
    def objectives(self) -> np.ndarray:
        """Shape (pop, n_obj): objectives in their natural sign."""
        return self.labels.report(self.F)


@dataclass(frozen=True)
class RunResult:
    """Final state of a run.

    Attributes
    ----------
    run_dir : pathlib.Path or None
        The run folder (None for a run in memory).
    generation, n_gen, n_eval : int
    completed : bool
        True when the run reached ``n_gen`` (or pymoo terminated it early).
    X : numpy.ndarray, shape (pop, n_var)
    F : numpy.ndarray, shape (pop, n_obj)
        Raw minimised objectives (pymoo sign).
    G : numpy.ndarray, shape (pop, n_ieq_constr)
    H : numpy.ndarray, shape (pop, n_eq_constr)
    CV : numpy.ndarray, shape (pop,)
    front : numpy.ndarray of int, shape (n_front,)
        Indices of the non-dominated feasible individuals (the least infeasible one when none
        is feasible; :func:`hexaload.optimisation.pareto.nondominated_feasible`).
    labels : ProblemLabels
    state : AlgorithmState or None
        The final state (a run may be extended from it with a larger ``n_gen``).
    """

    run_dir: Path | None
    generation: int
    n_gen: int
    n_eval: int
    completed: bool
    X: np.ndarray
    F: np.ndarray
    G: np.ndarray
    H: np.ndarray
    CV: np.ndarray
    front: np.ndarray
    labels: ProblemLabels
    state: AlgorithmState | None = field(default=None, repr=False)

    @property
    def objectives(self) -> np.ndarray:
        """Shape (pop, n_obj): objectives in their natural sign."""
        return self.labels.report(self.F)

    @property
    def front_X(self) -> np.ndarray:
        """Shape (n_front, n_var)."""
        return self.X[self.front]

    @property
    def front_objectives(self) -> np.ndarray:
        """Shape (n_front, n_obj), natural sign."""
        return self.objectives[self.front]


# ---------------------------------------------------------------------------------------------
# Population <-> arrays
# ---------------------------------------------------------------------------------------------


def population_arrays(pop: Population, problem: Problem) -> dict[str, np.ndarray]:
    """The population as plain arrays (everything NSGA-II needs to continue).

    Returns ``X, F, G, H`` and, for each key of the individuals' ``data`` (rank, crowding),
    ``data.<key>`` (int64 or float) and ``present.<key>`` (bool: the individual has it).
    """
    n = len(pop)
    X = np.asarray(pop.get("X"), dtype=float).reshape(n, problem.n_var)
    F = np.asarray(pop.get("F"), dtype=float).reshape(n, problem.n_obj)
    G = np.asarray(pop.get("G"), dtype=float).reshape(n, problem.n_ieq_constr)
    H = np.asarray(pop.get("H"), dtype=float).reshape(n, problem.n_eq_constr)
    out = {"X": X, "F": F, "G": G, "H": H}
    keys = sorted({k for ind in pop for k in ind.data})
    for k in keys:
        vals = [ind.data.get(k) for ind in pop]
        present = np.array([v is not None for v in vals])
        ok = [v for v in vals if v is not None]
        if not all(isinstance(v, Integral | float | np.floating) and not isinstance(v, bool) for v in ok):
            raise ValueError(f"cannot checkpoint individual data {k!r}: values are not numbers")
        is_int = all(isinstance(v, Integral) for v in ok)
        arr = np.array([v if v is not None else 0 for v in vals], dtype=np.int64 if is_int else float)
        out[f"data.{k}"] = arr
        out[f"present.{k}"] = present
    return out


def population_from_arrays(arrays: Mapping[str, np.ndarray]) -> Population:
    """The inverse of :func:`population_arrays`."""
    pop = Population.new("X", arrays["X"], "F", arrays["F"], "G", arrays["G"], "H", arrays["H"])
    for key in arrays:
        if not key.startswith("data."):
            continue
        name = key[5:]
        vals, present = arrays[key], arrays[f"present.{name}"]
        is_int = np.issubdtype(vals.dtype, np.integer)
        for ind, v, p in zip(pop, vals, present, strict=True):
            if p:
                ind.data[name] = int(v) if is_int else np.float64(v)
    for ind in pop:
        ind.evaluated = {"F", "G", "H"}
    return pop


def _cv(pop: Population) -> np.ndarray:
    return np.asarray(pop.get("CV"), dtype=float).reshape(-1)


def _vector_setting(value: Any) -> Any:
    arr = np.asarray(value, dtype=float)
    return float(arr) if arr.ndim == 0 else arr.tolist()


# ---------------------------------------------------------------------------------------------
# The run
# ---------------------------------------------------------------------------------------------


class NSGA2Run:
    """One NSGA-II run on ``problem`` in memory; see the module docstring.

    Parameters
    ----------
    problem : pymoo.core.problem.Problem
        Any bounded problem; minimises ``F``, constraints ``G <= 0`` (and ``H = 0``).
    seed : int
        Seed (>= 0; 0 is a seed like any other) of the algorithm's ``numpy`` generator, the only
        source of randomness.
    pop_size : int
        Population size (paper: 200).
    n_gen : int
        Generations in pymoo's count: generation 1 is the evaluated initial population, so the
        run makes ``n_gen - 1`` offspring generations and about ``pop_size * n_gen`` evaluations
        (paper: 100).
    eta_c, eta_m, prob_crossover, prob_var_crossover, prob_mutation, eliminate_duplicates
        See :func:`make_nsga2`.
    labels : ProblemLabels, optional
        Column names and senses (default :func:`problem_labels` of the problem).
    """

    def __init__(
        self,
        problem: Problem,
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
        labels: ProblemLabels | None = None,
    ) -> None:
        self.seed = check_seed(seed)
        self.n_gen = check_size(n_gen, "n_gen", MAX_GENERATIONS, 0, items="generations")
        check_type(problem, "problem", Problem, "a pymoo Problem")
        if problem.xl is None or problem.xu is None:
            raise ValueError(f"{type(problem).__name__} has no bounds (xl/xu); SBX/PM need a bounded problem")
        check_bounds(problem.xl, problem.xu, int(problem.n_var))
        if labels is None:
            labels = problem_labels(problem)
        check_type(labels, "labels", ProblemLabels, "a ProblemLabels")
        self.problem = problem
        self.labels = labels
        self.algorithm = make_nsga2(
            problem.n_var,
            pop_size=pop_size,
            eta_c=eta_c,
            eta_m=eta_m,
            prob_crossover=prob_crossover,
            prob_var_crossover=prob_var_crossover,
            prob_mutation=prob_mutation,
            eliminate_duplicates=eliminate_duplicates,
        )
        self._settings = {
            "algorithm": ALGORITHM_NAME,
            "seed": self.seed,
            "pop_size": int(pop_size),
            "eta_c": _vector_setting(eta_c),
            "eta_m": _vector_setting(eta_m),
            "prob_crossover": float(prob_crossover),
            "prob_var_crossover": _vector_setting(prob_var_crossover),
            "prob_mutation": None if prob_mutation is None else _vector_setting(prob_mutation),
            "prob_mutation_effective": _vector_setting(self.algorithm.mating.mutation.check(problem.n_var)["prob_var"]),
            "eliminate_duplicates": bool(eliminate_duplicates),
        }
        self.algorithm.setup(problem, termination=("n_gen", self.n_gen), seed=self.seed, verbose=False)
        self.start = 0

    def settings(self) -> dict[str, Any]:
        """The algorithm's settings (JSON-able; what a resumed run must match, with the problem's)."""
        return dict(self._settings)

    def restore(self, state: AlgorithmState) -> None:
        """Continue from ``state`` (taken from a run with the same settings) instead of starting anew.

        Raises
        ------
        ValueError
            ``n_gen`` is below the state's generation.
        """
        if self.n_gen < state.generation:
            raise ValueError(f"n_gen must be >= the checkpointed generation {state.generation}, got {self.n_gen}")
        algorithm = self.algorithm
        algorithm._initialize()  # start time, empty population (pymoo's own first step)
        algorithm.pop = population_from_arrays(state.arrays)
        algorithm.random_state.bit_generator.state = state.rng
        algorithm.evaluator.n_eval = int(state.n_eval)
        algorithm.is_initialized = True
        # pymoo updates the termination with n_iter == generation, then increments n_iter
        algorithm.n_iter = state.generation
        algorithm._set_optimum()
        algorithm.termination.update(algorithm)
        algorithm.n_iter = state.generation + 1
        self.start = state.generation

    def _state(self, arrays: dict[str, np.ndarray], generation: int) -> AlgorithmState:
        algorithm = self.algorithm
        return AlgorithmState(
            generation=generation,
            n_eval=int(algorithm.evaluator.n_eval),
            rng=algorithm.random_state.bit_generator.state,
            arrays=arrays,
        )

    def run(self, callback: Callable[[GenerationReport], None] | None = None) -> RunResult:
        """Run the remaining generations; ``callback(report)`` after each one.

        An exception in the callback stops the run (the last report's state continues it).
        """
        algorithm, problem = self.algorithm, self.problem
        while algorithm.has_next():
            algorithm.next()
            gen = int(algorithm.n_iter) - 1
            if callback is not None:
                arrays = population_arrays(algorithm.pop, problem)
                state = self._state(arrays, gen)
                callback(
                    GenerationReport(
                        gen, self.n_gen, state.n_eval, arrays["X"], arrays["F"], _cv(algorithm.pop), self.labels,
                        state=state, last=not algorithm.has_next(),
                    )
                )
        gen = int(algorithm.n_iter) - 1
        arrays = population_arrays(algorithm.pop, problem)
        cv = _cv(algorithm.pop)
        return RunResult(
            run_dir=None,
            generation=gen,
            n_gen=self.n_gen,
            n_eval=int(algorithm.evaluator.n_eval),
            completed=True,
            X=arrays["X"],
            F=arrays["F"],
            G=arrays["G"],
            H=arrays["H"],
            CV=cv,
            front=nondominated_feasible(arrays["F"], cv),
            labels=self.labels,
            state=self._state(arrays, gen),
        )
