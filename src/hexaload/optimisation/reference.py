"""Reference optimisers of the comparison (paper Table 3 and Figure A1, SPEC §7).

NSGA-III, SPEA2 and MOEA/D are pymoo 0.6.2's; MOPSO is :class:`hexaload.optimisation.mopso.MOPSO`.
They are configured so that the comparison with our NSGA-II (:func:`make_nsga2`) is fair:

* **Same variation** for the three genetic algorithms: :class:`VectorSBX` with η_c = 20 and
  p_c = 0.9 (per-variable probability 0.5) and :class:`VectorPM` with η_m = 20 and
  p_m = 1/n_var — exactly the operators of the unweighted NSGA-II (pymoo's own defaults differ:
  NSGA-III uses SBX η = 30 with p_c = 1, MOEA/D p_c = 1).
* **Same budget**: ``pop_size · n_gen`` function evaluations (NSGA-II's count: generation 1 is
  the evaluated initial population). NSGA-III, SPEA2 and MOPSO run ``pop_size`` individuals
  for ``n_gen`` generations; MOEA/D, whose population is its number of weight vectors, runs
  until the same number of evaluations is spent.
* **Same initialisation**: uniform random in the bounds from the run's seeded generator.

Algorithm specifics:

* **NSGA-III** (Deb & Jain 2014): Das–Dennis reference directions with the largest number of
  divisions H whose ``C(H + m − 1, m − 1)`` directions do not exceed the population (3
  objectives: pop 200 → H = 18, 190 directions; pop 100 → H = 12, 91), population ``pop_size``;
  tournament by constraint violation then random, as pymoo.
* **SPEA2** (Zitzler, Laumanns & Thiele 2001): archive = population = ``pop_size``, k-th
  nearest neighbour density with k = √(2·pop) as pymoo, normalised objectives (pymoo default).
* **MOEA/D** (Zhang & Li 2007): the same Das–Dennis directions as NSGA-III, T = 20 neighbours,
  mating within the neighbourhood with probability δ = 0.9, **Tchebycheff decomposition on
  objectives normalised by the ideal and nadir points** (``max_k λ_k |f_k − z*_k| /
  (z^nad_k − z*_k)``, zero weights replaced by 1e-6; Zhang & Li's normalisation, PlatEMO's
  "normalised Tchebycheff"): z* is the best value seen (updated after every offspring), z^nad
  the worst value in the population at the start of each generation. Normalising matters here because the objectives have different
  units (degrees, kN/µm, a ratio); every other algorithm of the comparison is scale-invariant
  (crowding, hyperplane normalisation, adaptive grid). No external population: the result is
  the final population's non-dominated feasible set.
* **MOPSO** (Coello Coello, Pulido & Lechuga 2004): ``pop_size`` particles and a repository
  of ``pop_size`` members, the paper's w = 0.4, c1 = c2 = 1, mutation rate 0.5, adaptive grid
  of 30 divisions for two objectives and 7 for three (see :mod:`hexaload.optimisation.mopso`
  for why 30 fails with three objectives).

Constraints (WSI ≥ 25°, ``G <= 0``): NSGA-III and SPEA2 use pymoo's feasibility-first
survival (feasible solutions ranked by the algorithm's own criteria, infeasible ones after, by
total violation ``CV``) and CV-first tournaments — Deb's constraint-domination, as NSGA-II.
pymoo's MOEA/D refuses constrained problems; :class:`ConstrainedMOEAD` replaces a neighbour by
the offspring under constraint-domination (Jan & Khanum 2013, "CDP" in MOEA/D): both feasible →
smaller decomposed value, feasible beats infeasible, both infeasible → smaller CV; the ideal and
nadir points come from feasible solutions once any exists. MOPSO uses constraint-domination for
its personal bests and repository (the authors' rule).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike
from pymoo.algorithms.moo.moead import MOEAD
from pymoo.algorithms.moo.nsga3 import NSGA3
from pymoo.algorithms.moo.spea2 import SPEA2
from pymoo.core.algorithm import Algorithm
from pymoo.core.problem import Problem
from pymoo.util.ref_dirs import get_reference_directions
from scipy.spatial.distance import cdist

from hexaload.optimisation.labels import ProblemLabels, generation_summary, problem_labels
from hexaload.optimisation.mopso import MOPSO, default_divisions
from hexaload.optimisation.operators import VectorPM, VectorSBX, check_bounds
from hexaload.optimisation.pareto import nondominated_feasible
from hexaload.validation import MAX_POPULATION, check_int, check_seed, check_size, check_type, population_bytes

__all__ = [
    "REFERENCE_LABELS",
    "REFERENCE_OPTIMISERS",
    "ConstrainedMOEAD",
    "OptimiserRun",
    "das_dennis_directions",
    "make_reference_optimiser",
    "run_reference",
]

#: Names of the reference optimisers, in the order of the paper's Table 3.
REFERENCE_OPTIMISERS: tuple[str, ...] = ("nsga3", "spea2", "moead", "mopso")
#: Display names.
REFERENCE_LABELS: dict[str, str] = {"nsga3": "NSGA-III", "spea2": "SPEA2", "moead": "MOEA/D", "mopso": "MOPSO"}




def das_dennis_directions(n_obj: int, max_points: int) -> tuple[np.ndarray, int]:
    """Das–Dennis directions with the most divisions ``H`` giving at most ``max_points``.

    Returns
    -------
    directions : numpy.ndarray, shape (C(H + n_obj − 1, n_obj − 1), n_obj)
    H : int
        At least 1 (for very small ``max_points`` this may exceed ``max_points``: ``n_obj``
        directions).
    """
    n_obj = check_int(n_obj, "n_obj", 2)
    max_points = check_int(max_points, "max_points", 1)
    H = 1
    while math.comb(H + 1 + n_obj - 1, n_obj - 1) <= max_points:
        H += 1
    return get_reference_directions("das-dennis", n_obj, n_partitions=H), H


# ---------------------------------------------------------------------------------------------
# MOEA/D with constraint-domination and normalised Tchebycheff
# ---------------------------------------------------------------------------------------------


class ConstrainedMOEAD(MOEAD):
    """pymoo's MOEA/D with constraint-domination replacement and normalised Tchebycheff.

    Parameters
    ----------
    ref_dirs : numpy.ndarray, shape (N, n_obj)
        Weight vectors (N subproblems = population size).
    n_neighbors : int
        Neighbourhood size T (capped at N).
    prob_neighbor_mating : float
        δ, probability of choosing both parents in the neighbourhood.
    normalise : bool
        Divide by ``nadir − ideal`` in the Tchebycheff function (default). False gives the
        plain Tchebycheff ``max_k λ_k |f_k − z*_k|`` of Zhang & Li, which lets the objective
        with the largest numbers dominate (for comparison only).
    **kwargs
        Passed to :class:`pymoo.algorithms.moo.moead.MOEAD` (crossover, mutation, sampling).
    """

    #: Smallest weight used in the Tchebycheff function.
    MIN_WEIGHT = 1.0e-6

    def __init__(
        self, ref_dirs, n_neighbors: int = 20, prob_neighbor_mating: float = 0.9, normalise: bool = True, **kwargs
    ) -> None:
        n_neighbors = min(int(n_neighbors), len(ref_dirs))
        super().__init__(ref_dirs=ref_dirs, n_neighbors=n_neighbors, prob_neighbor_mating=prob_neighbor_mating, **kwargs)
        self.nadir = None
        self.normalise = bool(normalise)

    def _setup(self, problem, **kwargs):
        # as MOEAD._setup, without refusing constrained problems
        if self.ref_dirs.shape[1] != problem.n_obj:
            raise ValueError(f"reference directions have {self.ref_dirs.shape[1]} objectives, the problem {problem.n_obj}")
        self.pop_size = len(self.ref_dirs)
        self.neighbors = np.argsort(cdist(self.ref_dirs, self.ref_dirs), axis=1, kind="quicksort")[:, : self.n_neighbors]
        self._weights = np.maximum(self.ref_dirs, self.MIN_WEIGHT)

    def _reference_points(self) -> None:
        F, CV = self.pop.get("F"), self.pop.get("CV").reshape(-1)
        feas = CV <= 0
        use = F[feas] if feas.any() else F
        self.nadir = use.max(axis=0)
        self.ideal = np.minimum(self.ideal, use.min(axis=0)) if self.ideal is not None else use.min(axis=0)

    def _initialize_advance(self, infills=None, **kwargs):
        super()._initialize_advance(infills, **kwargs)
        self.ideal = None
        self._reference_points()

    def _next(self):
        pop = self.pop
        self._reference_points()
        for k in self.random_state.permutation(len(pop)):
            P = self.selection.do(
                self.problem,
                pop,
                1,
                self.mating.crossover.n_parents,
                neighbors=[self.neighbors[k]],
                random_state=self.random_state,
            )
            off = self.random_state.choice(
                self.mating.do(self.problem, pop, 1, parents=P, n_max_iterations=1, random_state=self.random_state)
            )
            off = yield off
            if off.CV[0] <= 0 or not np.any(pop.get("CV") <= 0):
                self.ideal = np.minimum(self.ideal, off.F)
            self._replace(k, off)

    def _tchebycheff(self, F: np.ndarray, W: np.ndarray) -> np.ndarray:
        span = self.nadir - self.ideal
        span = np.where(span > 0, span, 1.0) if self.normalise else 1.0
        return np.max(W * np.abs(F - self.ideal) / span, axis=1)

    def _replace(self, k, off):
        pop = self.pop
        N = self.neighbors[k]
        W = self._weights[N]
        F, CV = pop[N].get("F"), pop[N].get("CV").reshape(-1)
        off_cv = float(off.CV[0])
        g_old = self._tchebycheff(F, W)
        g_new = self._tchebycheff(np.repeat(off.F[None, :], len(N), axis=0), W)
        feas_old = CV <= 0
        if off_cv <= 0:
            better = ~feas_old | (g_new < g_old)
        else:
            better = ~feas_old & (off_cv < CV)
        pop[N[better]] = off


# ---------------------------------------------------------------------------------------------
# Factory
# ---------------------------------------------------------------------------------------------


def make_reference_optimiser(
    name: str,
    n_var: int,
    n_obj: int,
    *,
    pop_size: int = 200,
    eta_c: ArrayLike = 20.0,
    eta_m: ArrayLike = 20.0,
    prob_crossover: float = 0.9,
    prob_mutation: ArrayLike | None = None,
    n_neighbors: int = 20,
    prob_neighbor_mating: float = 0.9,
    moead_normalise: bool = True,
) -> tuple[Algorithm, dict[str, Any]]:
    """A reference optimiser configured as the module docstring describes.

    Parameters
    ----------
    name : {"nsga3", "spea2", "moead", "mopso"}
    n_var, n_obj : int
    pop_size : int
        Population (MOEA/D: the upper bound of its number of weight vectors; MOPSO: particles
        and repository size).
    eta_c, eta_m, prob_crossover, prob_mutation
        SBX/PM settings of the genetic algorithms (ignored by MOPSO).
    n_neighbors, prob_neighbor_mating, moead_normalise
        MOEA/D's T, δ and whether its Tchebycheff function normalises the objectives.

    Returns
    -------
    algorithm : pymoo Algorithm
        Not yet set up.
    settings : dict
        JSON-able description (population, directions, operators).
    """
    if name not in REFERENCE_OPTIMISERS:
        raise ValueError(f"optimiser must be one of {', '.join(REFERENCE_OPTIMISERS)}, got {name!r}")
    n_var = check_int(n_var, "n_var", 1)
    n_obj = check_int(n_obj, "n_obj", 2)
    pop_size = check_size(pop_size, "pop_size", MAX_POPULATION, 0, minimum=4, items="individuals", memory=population_bytes)
    settings: dict[str, Any] = {"algorithm": REFERENCE_LABELS[name], "pop_size": pop_size}
    if name == "mopso":
        alg = MOPSO(pop_size=pop_size, n_div=default_divisions(n_obj))
        settings.update(alg.settings())
        return alg, settings

    crossover = VectorSBX(eta_c, prob=prob_crossover, prob_var=0.5)
    mutation = VectorPM(eta_m, prob=1.0, prob_var=prob_mutation)
    crossover.check(n_var)
    pm = mutation.check(n_var)
    settings.update(
        {
            "crossover": "VectorSBX",
            "eta_c": np.asarray(eta_c, dtype=float).tolist(),
            "prob_crossover": float(prob_crossover),
            "prob_var_crossover": 0.5,
            "mutation": "VectorPM",
            "eta_m": np.asarray(eta_m, dtype=float).tolist(),
            "prob_mutation": pm["prob_var"].tolist(),
        }
    )
    if name == "spea2":
        from hexaload.optimisation._spea2 import FastSPEA2Survival

        # a fresh survival object: pymoo's default argument is one SPEA2Survival instance shared by
        # every SPEA2, and its normalisation state would carry over from one run to the next.
        # FastSPEA2Survival is pymoo's SPEA2Survival with an exact O(n)-per-removal archive
        # truncation (same survivors in the same order, see hexaload.optimisation._spea2)
        alg = SPEA2(pop_size=pop_size, crossover=crossover, mutation=mutation, eliminate_duplicates=True,
                    survival=FastSPEA2Survival(normalize=True))
        settings.update({"archive_size": pop_size, "survival": "SPEA2 (normalised distances)"})
        return alg, settings
    dirs, H = das_dennis_directions(n_obj, pop_size)
    settings.update({"ref_dirs": "das-dennis", "n_partitions": H, "n_ref_dirs": len(dirs)})
    if name == "nsga3":
        alg = NSGA3(ref_dirs=dirs, pop_size=max(pop_size, len(dirs)), crossover=crossover, mutation=mutation,
                    eliminate_duplicates=True)
        settings["pop_size"] = max(pop_size, len(dirs))
        return alg, settings
    alg = ConstrainedMOEAD(
        dirs,
        n_neighbors=n_neighbors,
        prob_neighbor_mating=prob_neighbor_mating,
        normalise=moead_normalise,
        crossover=crossover,
        mutation=mutation,
    )
    settings.update(
        {
            "pop_size": len(dirs),
            "n_neighbors": min(int(n_neighbors), len(dirs)),
            "prob_neighbor_mating": float(prob_neighbor_mating),
            "decomposition": "Tchebycheff on objectives normalised by the ideal and nadir points"
            if moead_normalise
            else "Tchebycheff (not normalised)",
            "constraints": "constraint-domination replacement (Jan & Khanum 2013)",
        }
    )
    return alg, settings


# ---------------------------------------------------------------------------------------------
# Running
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class OptimiserRun:
    """Result of :func:`run_reference`.

    Attributes
    ----------
    name : str
    seed : int
    n_eval : int
        Function evaluations spent.
    n_gen : int
        Generations completed (pymoo's count).
    X, F, G, CV : numpy.ndarray
        The final population (MOPSO: the swarm), shapes (n, n_var), (n, n_obj) raw minimised,
        (n, n_ieq), (n,).
    front_X, front_F, front_G, front_CV : numpy.ndarray
        The final non-dominated feasible set: of the population for the genetic algorithms,
        the repository for MOPSO (when nothing is feasible: the least-infeasible solution,
        with CV > 0).
    labels : ProblemLabels
    settings : dict
    history : list of dict
        One row per generation: generation, n_eval, n_feasible, n_front, min_cv, best_<obj>.
    seconds : float
        Wall-clock time of the run.
    """

    name: str
    seed: int
    n_eval: int
    n_gen: int
    X: np.ndarray
    F: np.ndarray
    G: np.ndarray
    CV: np.ndarray
    front_X: np.ndarray
    front_F: np.ndarray
    front_G: np.ndarray
    front_CV: np.ndarray
    labels: ProblemLabels
    settings: dict[str, Any] = field(default_factory=dict)
    history: list[dict[str, float]] = field(default_factory=list)
    seconds: float = 0.0

    @property
    def front_objectives(self) -> np.ndarray:
        """Shape (n_front, n_obj): the front in natural sign."""
        return self.labels.report(self.front_F)

    @property
    def feasible(self) -> bool:
        """True when the front is feasible."""
        return bool(len(self.front_CV) and np.all(self.front_CV <= 0))


def _arrays(pop, problem: Problem) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    n = len(pop)
    X = np.asarray(pop.get("X"), dtype=float).reshape(n, problem.n_var)
    F = np.asarray(pop.get("F"), dtype=float).reshape(n, problem.n_obj)
    G = np.asarray(pop.get("G"), dtype=float).reshape(n, problem.n_ieq_constr) if problem.n_ieq_constr else np.zeros((n, 0))
    CV = np.asarray(pop.get("CV"), dtype=float).reshape(n)
    return X, F, G, CV


def run_reference(
    problem: Problem,
    name: str,
    *,
    seed: int,
    pop_size: int = 200,
    n_gen: int = 100,
    labels: ProblemLabels | None = None,
    callback: Callable[[int, int], None] | None = None,
    **options: Any,
) -> OptimiserRun:
    """Run one reference optimiser on ``problem`` with the budget ``pop_size · n_gen``.

    Parameters
    ----------
    problem : pymoo Problem
        Bounded; minimises ``F`` with constraints ``G <= 0``.
    name : {"nsga3", "spea2", "moead", "mopso"}
    seed : int
        Seed (>= 0) of the algorithm's ``numpy.random.default_rng``; same seed, same run.
    pop_size, n_gen : int
        As NSGA-II (generation 1 = the initial population).
    labels : ProblemLabels, optional
    callback : callable, optional
        ``callback(generation, n_eval)`` after each completed generation.
    **options
        Passed to :func:`make_reference_optimiser` (``eta_c``, ``eta_m``, ...).

    Returns
    -------
    OptimiserRun
    """
    check_seed(seed)
    check_type(problem, "problem", Problem, "a pymoo Problem")
    if problem.xl is None or problem.xu is None:
        raise ValueError(f"{type(problem).__name__} has no bounds (xl/xu)")
    check_bounds(problem.xl, problem.xu, int(problem.n_var))
    n_gen = check_int(n_gen, "n_gen", 1)
    labels = problem_labels(problem) if labels is None else labels
    alg, settings = make_reference_optimiser(name, problem.n_var, problem.n_obj, pop_size=pop_size, **options)
    budget = int(pop_size) * n_gen
    termination = ("n_eval", budget) if name == "moead" else ("n_gen", n_gen)
    settings["budget_evaluations"] = budget
    settings["termination"] = list(termination)
    alg.setup(problem, termination=termination, seed=int(seed), verbose=False)
    t0 = time.perf_counter()
    history: list[dict[str, float]] = []
    last_gen = 0
    while alg.has_next() and alg.evaluator.n_eval < budget:
        alg.next()
        gen = int(alg.n_iter) - 1
        if gen > last_gen and alg.pop is not None and len(alg.pop):
            last_gen = gen
            _, F, _, CV = _arrays(alg.pop, problem)
            history.append(generation_summary(gen, int(alg.evaluator.n_eval), labels, F, CV))
            if callback is not None:
                callback(gen, int(alg.evaluator.n_eval))
    seconds = time.perf_counter() - t0
    X, F, G, CV = _arrays(alg.pop, problem)
    if name == "mopso":
        fX, fF, fG, fCV = _arrays(alg.repository, problem)
        keep = nondominated_feasible(fF, fCV)
    else:
        fX, fF, fG, fCV = X, F, G, CV
        keep = nondominated_feasible(F, CV)
    n_gen_done = int(alg.n_iter) - 1
    if not history or history[-1]["n_eval"] != int(alg.evaluator.n_eval):
        # MOEA/D stops inside a generation when the budget is spent: count it as one more
        n_gen_done = (history[-1]["generation"] + 1) if history else max(n_gen_done, 1)
        history.append(generation_summary(n_gen_done, int(alg.evaluator.n_eval), labels, F, CV))
    return OptimiserRun(
        name=name,
        seed=int(seed),
        n_eval=int(alg.evaluator.n_eval),
        n_gen=n_gen_done,
        X=X,
        F=F,
        G=G,
        CV=CV,
        front_X=fX[keep],
        front_F=fF[keep],
        front_G=fG[keep],
        front_CV=fCV[keep],
        labels=labels,
        settings=settings,
        history=history,
        seconds=seconds,
    )
