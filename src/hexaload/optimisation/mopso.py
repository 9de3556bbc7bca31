"""MOPSO: multi-objective particle swarm optimisation (Coello Coello, Pulido & Lechuga 2004).

C. A. Coello Coello, G. T. Pulido, M. S. Lechuga, "Handling multiple objectives with particle
swarm optimization", IEEE Trans. Evol. Comput. 8(3):256–279, 2004. pymoo has no such
algorithm; this is a :class:`pymoo.core.algorithm.Algorithm`, so it runs on any bounded pymoo
problem (``F`` minimised, ``G <= 0``) with pymoo's ``setup``/``next``/``minimize`` and draws every
random number from the algorithm's ``random_state`` (``numpy.random.default_rng(seed)``).

One iteration (all particles at once)::

    leader_i  ~ repository: roulette over the occupied hypercubes with fitness 10 / (members),
                then a uniformly chosen member of the chosen hypercube
    v_i ← w·v_i + r1∘(pbest_i − x_i) + r2∘(leader_i − x_i)     r1, r2 ~ U(0, 1) per variable
    v_i ← clip(v_i, −v_max, v_max)                               v_max = vmax_fraction·(xu − xl)
    x_i ← x_i + v_i; a variable leaving [xl, xu] is set to the bound and its velocity negated
    mutation (the paper's operator): at iteration t < T·p_mut, with probability
        m = (1 − t/(T·p_mut))^1.5 one random variable of x_i is redrawn uniformly within
        ±m·(xu − xl)/2 of its value (clipped to the bounds); none after T·p_mut
    evaluate; insert the new positions into the repository; update pbest

* **Repository** (external archive): the non-dominated feasible solutions found so far, at most
  ``archive_size``. New non-dominated solutions enter, the ones they dominate leave; when the
  repository is over-full, members of the most crowded hypercube are removed (a uniformly
  chosen member each time, counts updated after each removal), so that less crowded regions
  keep their members (the paper's adaptive-grid rule).
* **Adaptive grid**: ``n_div`` divisions per objective over the repository's objective range,
  recomputed at every update (cell width ``(max − min)/(n_div − 1)``, the range extended by
  half a cell at each end as in the authors' code). The grid is per objective, so the method is
  insensitive to the scale of each objective. Divisions (:func:`default_divisions`): the
  paper's 30 for two objectives, 7 for three or more. With 30 per objective a three-objective
  grid has 27 000 cells and a 100–200-member repository spread over a front *surface* has
  about one member per cell, so both density criteria become uniformly random: truncation then
  throws away extreme solutions at random and the repository's extent shrinks generation
  after generation (on the mechanism problem, HV 0.21 with 30 divisions against 0.47–0.48 with
  7 or 10 at 200 × 100; NSGA-II 0.48). 7 is the default of S. M. Kalami Heris's widely used MOPSO
  implementation (Yarpiz, ``nGrid = 7``).
* **pbest**: replaced by the new position when the new one dominates it, kept when it dominates
  the new one, otherwise replaced with probability 1/2.
* **Constraints** (the paper's §IV rule = constraint-domination): a feasible solution dominates
  an infeasible one, of two infeasible ones the lower total violation ``CV`` dominates, of two
  feasible ones Pareto dominance decides. It is used for pbest and the repository; while no
  feasible solution has been found the repository holds the least-violating solution.

Settings of the paper: ``w = 0.4``, ``c1 = c2 = 1`` (r1, r2 uniform in [0, 1]), 30 divisions
(two objectives; see above for more), mutation rate 0.5, repository 100 (here: the population size by default, so that the final set
is comparable with the other algorithms). Not in the paper: the velocity bound (default half the
range of each variable) and initial velocities (0, as in the paper's pseudo-code).

Evaluations: the initial swarm, then ``pop_size`` per iteration; pymoo counts ``n_gen`` as for a
genetic algorithm (generation 1 = the initial swarm). The final result (``opt``) is the
repository.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from pymoo.core.algorithm import Algorithm
from pymoo.core.population import Population
from pymoo.operators.sampling.rnd import FloatRandomSampling
from pymoo.termination.max_eval import MaximumFunctionCallTermination
from pymoo.termination.max_gen import MaximumGenerationTermination

from hexaload.optimisation.pareto import constraint_dominates, nondominated_feasible
from hexaload.validation import MAX_POPULATION, check_int, check_real, check_size, population_bytes

__all__ = [
    "MOPSO",
    "default_divisions",
    "grid_cells",
    "mopso_mutation_probability",
]


# ---------------------------------------------------------------------------------------------
# Pure helpers
# ---------------------------------------------------------------------------------------------


def grid_cells(F: np.ndarray, n_div: int) -> np.ndarray:
    """Hypercube index of each row of ``F`` in the adaptive grid of ``F`` itself.

    ``n_div`` cells per objective of width ``w = (max − min)/(n_div − 1)`` starting half a cell
    below the minimum (an objective with zero range has a single cell). Returns one integer
    per row (row-major cell number).
    """
    F = np.atleast_2d(np.asarray(F, dtype=float))
    lo, hi = F.min(axis=0), F.max(axis=0)
    width = (hi - lo) / (n_div - 1)
    width = np.where(width > 0, width, 1.0)
    start = lo - width / 2.0
    idx = np.floor((F - start) / width).astype(np.int64)
    idx = np.clip(idx, 0, n_div - 1)
    flat = np.zeros(len(F), dtype=np.int64)
    for k in range(F.shape[1]):
        flat = flat * n_div + idx[:, k]
    return flat


def default_divisions(n_obj: int) -> int:
    """Adaptive-grid divisions per objective: 30 (the paper) for two objectives, 7 for more."""
    return 30 if int(n_obj) <= 2 else 7


def mopso_mutation_probability(t: int, n_iter: int, mutation_rate: float) -> float:
    """The paper's mutation intensity ``(1 − t/(T·p_mut))^1.5`` at iteration ``t`` (0 after
    ``T·p_mut``); it is both the probability of mutating a particle and the fraction of the
    half range a mutation may move a variable."""
    if mutation_rate <= 0 or n_iter <= 0:
        return 0.0
    x = 1.0 - t / (n_iter * mutation_rate)
    return float(x**1.5) if x > 0 else 0.0


# ---------------------------------------------------------------------------------------------
# Algorithm
# ---------------------------------------------------------------------------------------------


def _check_real(value: Any, name: str, low: float, high: float | None = None, *, open_low: bool = False) -> float:
    return check_real(value, name, low, high, closed="right" if open_low else "both")


class MOPSO(Algorithm):
    """Coello Coello, Pulido & Lechuga's MOPSO as a pymoo algorithm.

    Parameters
    ----------
    pop_size : int
        Number of particles (evaluations per iteration).
    archive_size : int or None
        Repository capacity; None: ``pop_size``.
    n_div : int or None
        Adaptive-grid divisions per objective; None: :func:`default_divisions` of the
        problem (30 for two objectives as the paper, 7 for three or more).
    inertia : float
        ``w`` (paper: 0.4).
    c1, c2 : float
        Cognitive and social factors multiplying ``r1, r2 ~ U(0, 1)`` (paper: 1).
    mutation_rate : float
        ``p_mut`` in [0, 1]: mutation acts during the first ``p_mut·T`` iterations (paper: 0.5;
        0 switches mutation off).
    vmax_fraction : float
        Velocity bound as a fraction of each variable's range (not in the paper; default 0.5).
    n_iter : int or None
        ``T`` for the mutation schedule; None: taken from the termination (``("n_gen", n)``:
        ``n − 1`` iterations; ``("n_eval", e)``: ``e/pop_size − 1``).
    sampling : pymoo Sampling
        Initial positions (default uniform in the bounds).
    **kwargs
        Passed to :class:`pymoo.core.algorithm.Algorithm`.
    """

    def __init__(
        self,
        pop_size: int = 100,
        *,
        archive_size: int | None = None,
        n_div: int | None = None,
        inertia: float = 0.4,
        c1: float = 1.0,
        c2: float = 1.0,
        mutation_rate: float = 0.5,
        vmax_fraction: float = 0.5,
        n_iter: int | None = None,
        sampling=None,
        **kwargs,
    ) -> None:
        super().__init__(**kwargs)
        self.pop_size = check_size(pop_size, "pop_size", MAX_POPULATION, 0, items="particles", memory=population_bytes)
        self.archive_size = self.pop_size if archive_size is None else check_int(archive_size, "archive_size", 1)
        self.n_div = None if n_div is None else check_int(n_div, "n_div", 2)
        self.inertia = _check_real(inertia, "inertia", 0.0)
        self.c1 = _check_real(c1, "c1", 0.0)
        self.c2 = _check_real(c2, "c2", 0.0)
        self.mutation_rate = _check_real(mutation_rate, "mutation_rate", 0.0, 1.0)
        self.vmax_fraction = _check_real(vmax_fraction, "vmax_fraction", 0.0, open_low=True)
        self.n_iter_total = None if n_iter is None else check_int(n_iter, "n_iter", 1)
        self.sampling = FloatRandomSampling() if sampling is None else sampling
        self.V: np.ndarray | None = None
        self.pbest: Population | None = None
        self.repository: Population | None = None
        self.iteration = 0

    def settings(self) -> dict[str, Any]:
        """JSON-able settings (for run records)."""
        return {
            "algorithm": "MOPSO (Coello Coello, Pulido & Lechuga 2004)",
            "pop_size": self.pop_size,
            "archive_size": self.archive_size,
            "n_div": self.n_div if self.n_div is not None else "auto (30 for 2 objectives, 7 for more)",
            "inertia": self.inertia,
            "c1": self.c1,
            "c2": self.c2,
            "mutation_rate": self.mutation_rate,
            "vmax_fraction": self.vmax_fraction,
        }

    # -- setup ---------------------------------------------------------------------------------
    def _setup(self, problem, **kwargs) -> None:
        if problem.xl is None or problem.xu is None:
            raise ValueError("MOPSO needs a bounded problem (xl, xu)")
        self.xl = np.asarray(problem.xl, dtype=float) * np.ones(problem.n_var)
        self.xu = np.asarray(problem.xu, dtype=float) * np.ones(problem.n_var)
        if not (np.all(np.isfinite(self.xl)) and np.all(np.isfinite(self.xu)) and np.all(self.xl <= self.xu)):
            raise ValueError("MOPSO needs finite bounds with xl <= xu")
        self.vmax = self.vmax_fraction * (self.xu - self.xl)
        if self.n_div is None:
            self.n_div = default_divisions(problem.n_obj)
        if self.n_iter_total is None:
            term = self.termination
            if isinstance(term, MaximumGenerationTermination):
                self.n_iter_total = max(1, int(term.n_max_gen) - 1)
            elif isinstance(term, MaximumFunctionCallTermination):
                self.n_iter_total = max(1, int(term.n_max_evals) // self.pop_size - 1)
            else:
                raise ValueError(
                    "MOPSO needs the number of iterations for its mutation schedule: pass n_iter, or "
                    "terminate by ('n_gen', n) or ('n_eval', n)"
                )

    # -- initial swarm ---------------------------------------------------------------------------
    def _initialize_infill(self) -> Population:
        X = self.sampling.do(self.problem, self.pop_size, random_state=self.random_state)
        X = X.get("X") if isinstance(X, Population) else np.asarray(X, dtype=float)
        return Population.new("X", X)

    def _initialize_advance(self, infills=None, **kwargs) -> None:
        self.pop = infills
        self.V = np.zeros((len(infills), self.problem.n_var))
        self.pbest = infills[np.arange(len(infills))]
        self.repository = Population.empty()
        self.iteration = 0
        self._update_repository(infills)

    # -- one iteration ---------------------------------------------------------------------------
    def _leaders(self, n: int) -> np.ndarray:
        """``n`` repository members chosen by the adaptive-grid roulette."""
        rng = self.random_state
        F = self.repository.get("F")
        cells = grid_cells(F, self.n_div)
        occupied, inverse, counts = np.unique(cells, return_inverse=True, return_counts=True)
        fitness = 10.0 / counts
        p = fitness / fitness.sum()
        chosen = rng.choice(len(occupied), size=n, p=p)
        members = [np.flatnonzero(inverse == c) for c in range(len(occupied))]
        return np.array([members[c][rng.integers(len(members[c]))] for c in chosen], dtype=int)

    def _infill(self) -> Population:
        rng = self.random_state
        self.iteration += 1
        X = self.pop.get("X")
        n, d = X.shape
        P = self.pbest.get("X")
        L = self.repository.get("X")[self._leaders(n)]
        r1 = rng.random((n, d))
        r2 = rng.random((n, d))
        V = self.inertia * self.V + self.c1 * r1 * (P - X) + self.c2 * r2 * (L - X)
        V = np.clip(V, -self.vmax, self.vmax)
        Xn = X + V
        low, high = Xn < self.xl, Xn > self.xu
        out = low | high
        Xn = np.clip(Xn, self.xl, self.xu)
        V[out] = -V[out]
        # the paper's mutation: decreasing probability and range, one variable per particle
        m = mopso_mutation_probability(self.iteration, self.n_iter_total, self.mutation_rate)
        if m > 0:
            hit = np.flatnonzero(rng.random(n) < m)
            dims = rng.integers(d, size=len(hit))
            half = m * (self.xu[dims] - self.xl[dims]) / 2.0
            x = Xn[hit, dims]
            lo = np.maximum(x - half, self.xl[dims])
            hi = np.minimum(x + half, self.xu[dims])
            Xn[hit, dims] = lo + rng.random(len(hit)) * (hi - lo)
        self.V = V
        return Population.new("X", Xn)

    def _advance(self, infills=None, **kwargs) -> None:
        self.pop = infills
        self._update_repository(infills)
        self._update_pbest(infills)

    # -- memories --------------------------------------------------------------------------------
    def _update_pbest(self, pop: Population) -> None:
        Fn, CVn = pop.get("F"), pop.get("CV").reshape(-1)
        Fp, CVp = self.pbest.get("F"), self.pbest.get("CV").reshape(-1)
        new_wins = constraint_dominates(Fn, CVn, Fp, CVp)
        old_wins = constraint_dominates(Fp, CVp, Fn, CVn)
        coin = self.random_state.random(len(pop)) < 0.5
        replace = new_wins | (~old_wins & coin)
        for i in np.flatnonzero(replace):
            self.pbest[i] = pop[i]

    def _update_repository(self, pop: Population) -> None:
        merged = Population.merge(self.repository, pop) if len(self.repository) else pop
        F, CV = merged.get("F"), merged.get("CV").reshape(-1)
        keep = nondominated_feasible(F, CV, unique=True)
        rep = merged[keep]
        if len(rep) > self.archive_size:
            rep = rep[self._truncate(rep.get("F"), len(rep) - self.archive_size)]
        self.repository = rep

    def _truncate(self, F: np.ndarray, n_remove: int) -> np.ndarray:
        """Indices kept after removing ``n_remove`` members from the most crowded hypercubes."""
        rng = self.random_state
        cells = grid_cells(F, self.n_div)
        alive = np.ones(len(F), dtype=bool)
        _, inverse = np.unique(cells, return_inverse=True)
        counts = np.bincount(inverse)
        for _ in range(n_remove):
            top = np.flatnonzero(counts == counts.max())
            c = top[rng.integers(len(top))] if len(top) > 1 else top[0]
            members = np.flatnonzero(alive & (inverse == c))
            victim = members[rng.integers(len(members))]
            alive[victim] = False
            counts[c] -= 1
        return np.flatnonzero(alive)

    def _set_optimum(self) -> None:
        self.opt = self.repository
