"""A real-coded single-objective genetic algorithm with four variation settings (paper §3.2.2).

==============  ================================================================================
``standard``    SBX and PM with η = 20 for every variable (Deb's NSGA-II setting)
``weighted``    SBX and PM with a given per-variable η vector (the study uses the objective's own
                sensitivity-weighted vector, paper Eq. 22)
``sa-sbx``      self-adaptive SBX (Deb, Karthik & Okabe 2007, GECCO): every individual carries
                one η per variable (start 20); a child inherits the mean of its parents' η and
                after evaluation updates it from its own spread factor β and whether it is
                better or worse than both parents (:func:`sa_sbx_update`); PM with η = 20
``dynamic-pm``  SBX with η = 20 and polynomial mutation whose index grows with the generation,
                ``η_m(t) = 100 + t`` (Deb's dynamic rule for real-parameter GAs, e.g. Deb 2000,
                *An efficient constraint handling method for genetic algorithms*, CMAME 186)
==============  ================================================================================

:func:`run_ga`: uniform random initial population (the same for every variant of a seed: it is
the first draw of ``numpy.random.default_rng(seed)``), binary tournaments, SBX with p_c = 0.9
per mating and probability 0.5 per variable, PM with p_m = 1/n_var, and (μ + λ) survival of the
best ``pop_size`` of parents and offspring. "Better" is Deb's feasibility rule throughout
(smaller total constraint violation first, then the objective), for tournaments, survival and
the SA-SBX comparisons. Generations follow pymoo's count (generation 1 = the initial
population), so a run evaluates ``pop_size · n_gen`` designs. Best-so-far: the best feasible
objective value found up to each generation (natural sign; NaN before the first feasible design).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from numbers import Real

import numpy as np
from numpy.typing import ArrayLike
from pymoo.core.problem import Problem

from hexaload.optimisation.labels import problem_labels
from hexaload.optimisation.operators import _sbx_kernel, check_bounds, per_variable, polynomial_mutation, sbx
from hexaload.validation import (
    MAX_GENERATIONS,
    MAX_POPULATION,
    check_option,
    check_real,
    check_seed,
    check_size,
    population_bytes,
)

__all__ = [
    "SA_SBX_ALPHA",
    "SA_SBX_ETA_BOUNDS",
    "VARIANTS",
    "GAResult",
    "SingleObjectiveProblem",
    "dynamic_pm_eta",
    "objective_index",
    "run_ga",
    "sa_sbx_update",
    "sbx_per_entry",
]

#: The operator settings of the GA.
VARIANTS: tuple[str, ...] = ("standard", "weighted", "sa-sbx", "dynamic-pm")
#: SA-SBX update factor α (Deb, Karthik & Okabe 2007 use 1.5).
SA_SBX_ALPHA = 1.5
#: Range SA-SBX keeps each η in (our choice; the paper's runs stay well inside it).
SA_SBX_ETA_BOUNDS: tuple[float, float] = (0.0, 100.0)
#: Spread factors this close to 1 carry no direction and leave η unchanged.
_BETA_TOL = 1.0e-9


# ---------------------------------------------------------------------------------------------
# Problem wrapper
# ---------------------------------------------------------------------------------------------


def objective_index(labels, task: str) -> int:
    """Column of ``task`` (``gli``/``gsi``/``wsi``) among the objectives: the first objective
    whose name starts with the task name (``wsi_deg`` for ``wsi``), or an exact name."""
    names = list(labels.objectives)
    if task in names:
        return names.index(task)
    for i, n in enumerate(names):
        if n.split("_")[0].lower() == task.lower():
            return i
    raise ValueError(f"task {task!r} matches none of the objectives {names}")


class SingleObjectiveProblem(Problem):
    """One objective of a multi-objective pymoo problem, with or without its constraints.

    Parameters
    ----------
    base : pymoo Problem
    index : int
        Objective column (``F`` of ``base`` is minimised; a maximised objective stays negated).
    constrained : bool
        Keep the base problem's inequality constraints.
    """

    def __init__(self, base: Problem, index: int, *, constrained: bool = True) -> None:
        if not isinstance(base, Problem):
            raise ValueError(f"base must be a pymoo Problem, got {type(base).__name__}")
        if not 0 <= int(index) < base.n_obj:
            raise ValueError(f"index must be in [0, {base.n_obj - 1}], got {index!r}")
        self.base = base
        self.index = int(index)
        self.constrained = bool(constrained)
        labels = problem_labels(base)
        self.variable_names = labels.variables
        self.objective_names = (labels.objectives[self.index],)
        self.objective_senses = (labels.senses[self.index],)
        self.constraint_names = labels.constraints if self.constrained else ()
        super().__init__(
            n_var=base.n_var,
            n_obj=1,
            n_ieq_constr=base.n_ieq_constr if self.constrained else 0,
            xl=np.asarray(base.xl, dtype=float),
            xu=np.asarray(base.xu, dtype=float),
        )

    def _evaluate(self, x, out, *args, **kwargs):
        res = self.base.evaluate(x, return_as_dictionary=True)
        out["F"] = np.asarray(res["F"], dtype=float)[:, [self.index]]
        if self.constrained and self.base.n_ieq_constr:
            out["G"] = np.asarray(res["G"], dtype=float)


# ---------------------------------------------------------------------------------------------
# Operators of the adaptive variants
# ---------------------------------------------------------------------------------------------


def sbx_per_entry(
    parents_a: np.ndarray,
    parents_b: np.ndarray,
    xl: np.ndarray,
    xu: np.ndarray,
    eta: np.ndarray,
    rng: np.random.Generator,
    *,
    prob_var: float = 0.5,
    prob_exch: float = 0.5,
    eps: float = 1.0e-14,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Bounded SBX (as :func:`hexaload.optimisation.operators.sbx`) with one η per mating and
    variable, also returning each child's spread factor.

    Parameters
    ----------
    parents_a, parents_b : numpy.ndarray, shape (n, n_var)
    xl, xu : numpy.ndarray, shape (n_var,)
    eta : numpy.ndarray, shape (n, n_var)
        Distribution index of each mating and variable (>= 0).
    rng : numpy.random.Generator
    prob_var, prob_exch : float
        Per-variable crossover and exchange probabilities.

    Returns
    -------
    children_a, children_b : numpy.ndarray, shape (n, n_var)
    beta_a, beta_b : numpy.ndarray, shape (n, n_var)
        Spread factor ``β = |2c − (p_a + p_b)| / |p_a − p_b|`` of each child in each crossed
        variable (> 1: the child lies outside the parents, expanding; < 1: between them,
        contracting); NaN where the variable was not crossed.

    Notes
    -----
    Random numbers are drawn in the order of :func:`~hexaload.optimisation.operators.sbx`, so a
    matrix η with equal rows gives exactly that function's children.
    """
    a = np.asarray(parents_a, dtype=float)
    b = np.asarray(parents_b, dtype=float)
    n, n_var = a.shape
    lo, hi = check_bounds(xl, xu, n_var)
    eta = np.asarray(eta, dtype=float)
    if eta.shape != (n, n_var) or not np.all(np.isfinite(eta)) or np.any(eta < 0):
        raise ValueError(f"eta must be finite values >= 0 of shape {(n, n_var)}, got shape {eta.shape}")
    pv = np.full(n_var, float(prob_var))
    pe = np.full(n_var, float(prob_exch))
    out_a, out_b, cross = _sbx_kernel(a, b, lo, hi, eta, pv, pe, rng, eps)
    beta_a = np.full((n, n_var), np.nan)
    beta_b = np.full((n, n_var), np.nan)
    mid, spread = (a + b)[cross], np.abs(a - b)[cross]
    beta_a[cross] = np.abs(2.0 * out_a[cross] - mid) / spread
    beta_b[cross] = np.abs(2.0 * out_b[cross] - mid) / spread
    return out_a, out_b, beta_a, beta_b


def sa_sbx_update(
    eta: ArrayLike,
    beta: ArrayLike,
    better: ArrayLike,
    worse: ArrayLike,
    *,
    alpha: float = SA_SBX_ALPHA,
    bounds: tuple[float, float] = SA_SBX_ETA_BOUNDS,
) -> np.ndarray:
    """Self-adaptive SBX update of a child's distribution indices (Deb, Karthik & Okabe 2007).

    The SBX spread factor of a child solves ``u = 1 − ½β^−(η+1)`` (expanding, β > 1) or
    ``u = ½β^(η+1)`` (contracting, β < 1) for its uniform ``u``. Keeping ``u`` and moving β to
    a new spread β̂ gives the η that would have produced β̂:

    * expanding, child **better** than both parents (extend the search): β̂ = 1 + α(β − 1),
      ``η̂ = −1 + (η + 1)·ln β / ln β̂`` (η decreases);
    * expanding, child **worse** than both parents: β̂ = 1 + (β − 1)/α (η increases);
    * contracting, better: β̂ = β^α, ``η̂ = (η + 1)/α − 1`` (η decreases);
    * contracting, worse: β̂ = β^(1/α), ``η̂ = α(η + 1) − 1`` (η increases);
    * otherwise (neither better nor worse than both, variable not crossed, β = 1): unchanged.

    The result is clipped to ``bounds``.

    Parameters
    ----------
    eta : array_like, shape (n, n_var)
        The child's inherited indices.
    beta : array_like, shape (n, n_var)
        Its spread factors (NaN: not crossed).
    better, worse : array_like of bool, shape (n,)
        Whether the child is better / worse than both of its parents.
    alpha : float
        > 1.
    bounds : (float, float)

    Returns
    -------
    numpy.ndarray, shape (n, n_var)
    """
    if not (isinstance(alpha, Real) and alpha > 1):
        raise ValueError(f"alpha must be a number > 1, got {alpha!r}")
    eta = np.array(eta, dtype=float)
    beta = np.asarray(beta, dtype=float)
    if beta.shape != eta.shape:
        raise ValueError(f"beta must have the shape of eta {eta.shape}, got {beta.shape}")
    better = np.asarray(better, dtype=bool).reshape(-1, 1)
    worse = np.asarray(worse, dtype=bool).reshape(-1, 1)
    if better.shape[0] != eta.shape[0] or worse.shape[0] != eta.shape[0]:
        raise ValueError("better and worse need one flag per row of eta")
    valid = np.isfinite(beta) & (np.abs(beta - 1.0) > _BETA_TOL) & (beta > 0)
    expand = valid & (beta > 1.0)
    contract = valid & (beta < 1.0)
    out = eta.copy()
    with np.errstate(divide="ignore", invalid="ignore"):
        lb = np.log(np.where(valid, beta, 2.0))
        up = expand & better
        out[up] = -1.0 + (eta[up] + 1.0) * lb[up] / np.log(1.0 + alpha * (beta[up] - 1.0))
        dn = expand & worse & ~better
        out[dn] = -1.0 + (eta[dn] + 1.0) * lb[dn] / np.log(1.0 + (beta[dn] - 1.0) / alpha)
    cb = contract & better
    out[cb] = (eta[cb] + 1.0) / alpha - 1.0
    cw = contract & worse & ~better
    out[cw] = alpha * (eta[cw] + 1.0) - 1.0
    return np.clip(out, bounds[0], bounds[1])


def dynamic_pm_eta(generation: int, eta0: float = 100.0) -> float:
    """Dynamic-PM distribution index ``η_m = eta0 + t`` for offspring generation ``t`` (>= 1)."""
    return float(eta0) + float(generation)


# ---------------------------------------------------------------------------------------------
# The GA
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class GAResult:
    """Result of :func:`run_ga`.

    Attributes
    ----------
    variant : str
    seed : int
    best : numpy.ndarray, shape (n_gen,)
        Best-so-far feasible objective value (natural sign) after each generation; NaN before
        the first feasible design.
    n_eval : numpy.ndarray of int, shape (n_gen,)
        Evaluations after each generation.
    best_x : numpy.ndarray, shape (n_var,)
        The best design at the end (the least infeasible one if nothing is feasible).
    best_cv : float
    mean_eta : numpy.ndarray, shape (n_gen, n_var) or (0, n_var)
        SA-SBX only: the population's mean η per variable after each generation.
    """

    variant: str
    seed: int
    best: np.ndarray
    n_eval: np.ndarray
    best_x: np.ndarray
    best_cv: float
    mean_eta: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))


def _evaluate(problem: Problem, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    res = problem.evaluate(X, return_as_dictionary=True)
    F = np.asarray(res["F"], dtype=float).reshape(len(X), -1)[:, 0]
    if problem.n_ieq_constr:
        G = np.asarray(res["G"], dtype=float).reshape(len(X), -1)
        CV = np.maximum(G, 0.0).sum(axis=1)
    else:
        CV = np.zeros(len(X))
    if not np.all(np.isfinite(F)):
        raise ValueError("the problem returned a non-finite objective value")
    return F, CV


def _better(Fa, CVa, Fb, CVb) -> np.ndarray:
    """Deb's feasibility rule, element-wise: ``a`` strictly better than ``b``."""
    return (CVa < CVb) | ((CVa == CVb) & (Fa < Fb))


def _tournament(F, CV, n, rng) -> np.ndarray:
    i = rng.integers(len(F), size=n)
    j = rng.integers(len(F), size=n)
    return np.where(_better(F[j], CV[j], F[i], CV[i]), j, i)


def run_ga(
    problem: Problem,
    *,
    seed: int,
    pop_size: int,
    n_gen: int,
    variant: str = "standard",
    eta: ArrayLike = 20.0,
    prob_crossover: float = 0.9,
    prob_mutation: ArrayLike | None = None,
    sa_alpha: float = SA_SBX_ALPHA,
    sa_eta0: float = 20.0,
    dynamic_eta0: float = 100.0,
) -> GAResult:
    """One run of the single-objective GA with one of the :data:`VARIANTS`.

    Parameters
    ----------
    problem : pymoo Problem
        One objective (``n_obj == 1``, minimised; a maximised objective returns its negative
        and declares ``objective_senses = ("max",)``), constraints ``G <= 0`` optional.
    seed : int
        Seed of ``numpy.random.default_rng``; the initial population is its first draw.
    pop_size, n_gen : int
        Generation 1 is the initial population.
    variant : {"standard", "weighted", "sa-sbx", "dynamic-pm"}
    eta : float or array_like, shape (n_var,)
        η of SBX and PM for ``standard`` and ``weighted`` (SA-SBX and Dynamic-PM use 20 for the
        operator they do not adapt).
    prob_crossover : float
        p_c per mating (0.9).
    prob_mutation : float or array_like, optional
        Per-variable PM probability (default 1/n_var).
    sa_alpha, sa_eta0 : float
        SA-SBX factor α and initial η.
    dynamic_eta0 : float
        Dynamic-PM: ``η_m = dynamic_eta0 + t``.
    """
    check_option(variant, "variant", VARIANTS)
    if problem.n_obj != 1:
        raise ValueError(f"run_ga needs a single-objective problem, got n_obj = {problem.n_obj}")
    check_seed(seed)
    check_size(pop_size, "pop_size", MAX_POPULATION, 0, minimum=2, items="individuals", memory=population_bytes)
    check_size(n_gen, "n_gen", MAX_GENERATIONS, 0, items="generations")
    check_real(prob_crossover, "prob_crossover", 0.0, 1.0)
    n = int(problem.n_var)
    xl, xu = check_bounds(problem.xl, problem.xu, n)
    eta_v = per_variable(eta, n, "eta")
    pm = per_variable(1.0 / n if prob_mutation is None else prob_mutation, n, "prob_mutation", high=1.0)
    sense = problem_labels(problem).senses[0]
    sign = -1.0 if sense == "max" else 1.0

    rng = np.random.default_rng(int(seed))
    N = int(pop_size)
    X = xl + rng.random((N, n)) * (xu - xl)
    F, CV = _evaluate(problem, X)
    E = np.full((N, n), float(sa_eta0)) if variant == "sa-sbx" else None
    n_eval = N
    best_f = math.inf

    def record(F, CV, hist, evals):
        nonlocal best_f
        feas = CV <= 0
        if feas.any():
            best_f = min(best_f, float(F[feas].min()))
        hist.append(sign * best_f if math.isfinite(best_f) else math.nan)
        evals.append(n_eval)

    hist: list[float] = []
    evals: list[int] = []
    etas: list[np.ndarray] = []
    record(F, CV, hist, evals)
    if E is not None:
        etas.append(E.mean(axis=0))

    n_mat = (N + 1) // 2
    for t in range(1, int(n_gen)):
        sel = _tournament(F, CV, 2 * n_mat, rng)
        ia, ib = sel[0::2], sel[1::2]
        A, B = X[ia].copy(), X[ib].copy()
        crossed = rng.random(n_mat) < prob_crossover
        beta_a = np.full((n_mat, n), np.nan)
        beta_b = np.full((n_mat, n), np.nan)
        if variant == "sa-sbx":
            Ec = 0.5 * (E[ia] + E[ib])
            if crossed.any():
                ca, cb, ba, bb = sbx_per_entry(A[crossed], B[crossed], xl, xu, Ec[crossed], rng)
                A[crossed], B[crossed] = ca, cb
                beta_a[crossed], beta_b[crossed] = ba, bb
        elif crossed.any():
            eta_c = 20.0 if variant == "dynamic-pm" else eta_v
            ca, cb = sbx(A[crossed], B[crossed], xl, xu, eta_c, rng=rng)
            A[crossed], B[crossed] = ca, cb
        children = np.vstack([A, B])[:N]
        if variant == "dynamic-pm":
            eta_m: ArrayLike = dynamic_pm_eta(t, dynamic_eta0)
        elif variant == "sa-sbx":
            eta_m = 20.0
        else:
            eta_m = eta_v
        children = polynomial_mutation(children, xl, xu, eta_m, pm, rng)
        Fc, CVc = _evaluate(problem, children)
        n_eval += len(children)
        if variant == "sa-sbx":
            pa = np.concatenate([ia, ia])[:N]
            pb = np.concatenate([ib, ib])[:N]
            beta = np.vstack([beta_a, beta_b])[:N]
            Ec2 = np.vstack([Ec, Ec])[:N]
            better = _better(Fc, CVc, F[pa], CV[pa]) & _better(Fc, CVc, F[pb], CV[pb])
            worse = _better(F[pa], CV[pa], Fc, CVc) & _better(F[pb], CV[pb], Fc, CVc)
            Echild = sa_sbx_update(Ec2, beta, better, worse, alpha=sa_alpha)
        # (mu + lambda) survival by the feasibility rule (stable: parents first on ties)
        Xall = np.vstack([X, children])
        Fall = np.concatenate([F, Fc])
        CVall = np.concatenate([CV, CVc])
        order = np.lexsort((Fall, CVall))[:N]
        X, F, CV = Xall[order], Fall[order], CVall[order]
        if variant == "sa-sbx":
            E = np.vstack([E, Echild])[order]
            etas.append(E.mean(axis=0))
        record(Fc, CVc, hist, evals)

    k = int(np.lexsort((F, CV))[0])
    return GAResult(
        variant=variant,
        seed=int(seed),
        best=np.asarray(hist, dtype=float),
        n_eval=np.asarray(evals, dtype=int),
        best_x=X[k].copy(),
        best_cv=float(CV[k]),
        mean_eta=np.asarray(etas, dtype=float) if etas else np.zeros((0, n)),
    )
