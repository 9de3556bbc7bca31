"""FastSPEA2Survival selects exactly pymoo 0.6.2's SPEA2Survival survivors (issue 13, item 3)."""

from __future__ import annotations

import numpy as np
import pytest
from pymoo.algorithms.moo.spea2 import SPEA2, SPEA2Survival, _truncation_candidate
from pymoo.core.evaluator import Evaluator
from pymoo.core.population import Population
from pymoo.core.problem import Problem
from pymoo.optimize import minimize
from pymoo.problems import get_problem
from pymoo.util.misc import vectorized_cdist

import hexaload.optimisation._spea2 as spea2_module
from hexaload.optimisation._spea2 import FastSPEA2Survival, spea2_truncation, spea2_truncation_reference
from hexaload.optimisation.reference import make_reference_optimiser
from tests.test_reference import ConstrainedDTLZ2


class Lookup(Problem):
    """The variables are the objectives (and then the constraints): ``F = x[:, :m]``, ``G = x[:, m:]``."""

    def __init__(self, n_obj: int, n_ieq: int):
        super().__init__(n_var=n_obj + n_ieq, n_obj=n_obj, n_ieq_constr=n_ieq, xl=-10.0, xu=10.0)

    def _evaluate(self, x, out, *args, **kwargs):
        out["F"] = x[:, : self.n_obj]
        if self.n_ieq_constr:
            out["G"] = x[:, self.n_obj :]


def _population(problem: Problem, F: np.ndarray, G: np.ndarray | None) -> Population:
    X = F if G is None else np.hstack([F, G])
    return Evaluator().eval(problem, Population.new(X=X))


def _random_case(rng: np.random.Generator, case: int) -> tuple[np.ndarray, np.ndarray | None, int]:
    """Objectives with many mutually non-dominated points, ties on a grid and duplicated rows."""
    n = int(rng.integers(12, 90))
    m = int(rng.choice([2, 3]))
    W = rng.random((n, m))
    F = W / W.sum(axis=1, keepdims=True)  # on a simplex: all non-dominated
    F += 0.05 * rng.random((n, m)) * (rng.random((n, 1)) < 0.3)  # some dominated ones
    if case % 3 != 2:
        grid = int(rng.choice([8, 16, 32]))
        F = np.round(F * grid) / grid  # a coarse grid: equal distances
    dup = rng.integers(0, n, size=n // 4)
    F[rng.integers(0, n, size=n // 4)] = F[dup]  # duplicated points
    G = None
    if case % 2 == 1:
        G = np.where(rng.random((n, 1)) < 0.25, rng.random((n, 1)), -rng.random((n, 1)))
    n_survive = int(rng.integers(2, max(3, n // 2)))
    return F, G, n_survive


def _survivors(survival, problem, F, G, n_survive):
    pop = _population(problem, F, G)
    idx = survival.do(problem, pop, n_survive=n_survive, return_indices=True)
    return idx, pop.get("SPEA_F")


@pytest.mark.parametrize("normalize", [True, False])
def test_same_survivors_as_pymoo_on_random_cases(normalize):
    rng = np.random.default_rng(20240613 + normalize)
    n_truncated = n_constrained = 0
    for case in range(40):
        F, G, n_survive = _random_case(rng, case)
        problem = Lookup(F.shape[1], 0 if G is None else 1)
        # both survivals called twice in a row: the normalisation state carries over the same way
        ref, fast = SPEA2Survival(normalize=normalize), FastSPEA2Survival(normalize=normalize)
        for call in range(2):
            Fc = F if call == 0 else F[::-1].copy()
            Gc = G if (call == 0 or G is None) else G[::-1].copy()
            i_ref, spea_ref = _survivors(ref, problem, Fc, Gc, n_survive)
            i_fast, spea_fast = _survivors(fast, problem, Fc, Gc, n_survive)
            assert i_fast == i_ref, f"case {case}, call {call}"
            np.testing.assert_array_equal(spea_fast, spea_ref)
        if normalize:
            np.testing.assert_array_equal(fast.norm.ideal_point, ref.norm.ideal_point)
            np.testing.assert_array_equal(fast.norm.nadir_point, ref.norm.nadir_point)
        feas = np.ones(len(F), bool) if G is None else G[:, 0] <= 0
        n_truncated += int(_dominance_free(F[feas]) > min(n_survive, feas.sum()))
        n_constrained += G is not None
    # the cases exercise what they are meant to: truncation of the archive, and constraints
    assert n_truncated >= 30 and n_constrained >= 15


def _dominance_free(F: np.ndarray) -> int:
    """Number of non-dominated rows of ``F`` (minimised)."""
    le = np.all(F[:, None, :] <= F[None, :, :], axis=2)
    lt = np.any(F[:, None, :] < F[None, :, :], axis=2)
    dominated = np.any(le & lt, axis=0)
    return int((~dominated).sum())


def _pymoo_loop(dists, survivors, n_survive):
    """pymoo 0.6.2's own loop around its own ``_truncation_candidate``."""
    survivors = list(survivors)
    while len(survivors) > n_survive:
        i = _truncation_candidate(dists, survivors)
        survivors = [survivors[j] for j in range(len(survivors)) if j != i]
    return survivors


def test_truncation_matches_pymoo_loop_with_ties_and_duplicates():
    rng = np.random.default_rng(7)
    for case in range(60):
        n = int(rng.integers(2, 120))
        F = rng.random((n, int(rng.choice([2, 3]))))
        if case % 2 == 0:
            F = np.round(F * 4) / 4  # many equal distances, many exact duplicates
        F[rng.integers(0, n, size=n // 3)] = F[rng.integers(0, n, size=n // 3)]
        dists = vectorized_cdist(F, F, fill_diag_with_inf=True)
        survivors = list(np.sort(rng.choice(n, size=int(rng.integers(1, n + 1)), replace=False)))
        n_survive = int(rng.integers(0, len(survivors) + 1))
        expected = _pymoo_loop(dists, survivors, n_survive)
        assert spea2_truncation(dists, survivors, n_survive) == expected
        assert spea2_truncation_reference(dists, survivors, n_survive) == expected


def test_truncation_all_points_equal_keeps_the_first():
    dists = vectorized_cdist(np.zeros((6, 2)), np.zeros((6, 2)), fill_diag_with_inf=True)
    assert spea2_truncation(dists, [0, 2, 3, 5], 2) == _pymoo_loop(dists, [0, 2, 3, 5], 2) == [3, 5]


def test_truncation_with_nan_and_inf_distances_matches_pymoo():
    rng = np.random.default_rng(3)
    F = rng.random((30, 3))
    F[4] = np.nan  # NaN distances: the fallback to pymoo's loop
    F[9, 1] = np.inf  # inf distances
    with np.errstate(invalid="ignore"):
        dists = vectorized_cdist(F, F, fill_diag_with_inf=True)
    for n_survive in (1, 10, 25):
        assert spea2_truncation(dists, range(30), n_survive) == _pymoo_loop(dists, list(range(30)), n_survive)
    with np.errstate(invalid="ignore"):
        dists = vectorized_cdist(F[5:], F[5:], fill_diag_with_inf=True)  # inf without NaN: the fast path
    assert not np.isnan(dists).any()
    assert spea2_truncation(dists, range(25), 7) == _pymoo_loop(dists, list(range(25)), 7)


def test_truncation_arguments():
    dists = np.full((3, 3), 1.0)
    assert spea2_truncation(dists, [0, 1], 5) == [0, 1]
    with pytest.raises(ValueError, match="dists"):
        spea2_truncation(np.ones((3, 2)), [0, 1], 1)
    with pytest.raises(ValueError, match="n_survive"):
        spea2_truncation(dists, [0, 1], -1)


def _run(algorithm, problem, n_gen, seed):
    res = minimize(problem, algorithm, ("n_gen", n_gen), seed=seed, verbose=False)
    return res.algorithm.pop


@pytest.mark.parametrize(
    "problem", [get_problem("dtlz2", n_var=7, n_obj=3), ConstrainedDTLZ2()], ids=["dtlz2", "constrained-dtlz2"]
)
def test_whole_spea2_run_identical(problem, monkeypatch):
    calls = []
    fast_truncation = spea2_module.spea2_truncation

    def counting(*args):
        calls.append(1)
        return fast_truncation(*args)

    monkeypatch.setattr(spea2_module, "spea2_truncation", counting)
    ref = _run(SPEA2(pop_size=40, survival=SPEA2Survival(normalize=True)), problem, 30, 4)
    fast = _run(SPEA2(pop_size=40, survival=FastSPEA2Survival(normalize=True)), problem, 30, 4)
    assert len(calls) >= 20  # the archive was truncated in most generations
    for key in ("X", "F", "CV", "SPEA_F"):
        np.testing.assert_array_equal(fast.get(key), ref.get(key))


def test_project_spea2_uses_fast_survival_and_runs_identically():
    problem = ConstrainedDTLZ2()
    fast, _ = make_reference_optimiser("spea2", problem.n_var, problem.n_obj, pop_size=30)
    ref, _ = make_reference_optimiser("spea2", problem.n_var, problem.n_obj, pop_size=30)
    assert type(fast.survival) is FastSPEA2Survival and fast.survival.normalize
    other, _ = make_reference_optimiser("spea2", problem.n_var, problem.n_obj, pop_size=30)
    assert other.survival is not fast.survival  # a fresh survival (normalisation state) per run
    ref.survival = SPEA2Survival(normalize=True)
    a, b = _run(fast, problem, 25, 11), _run(ref, problem, 25, 11)
    for key in ("X", "F", "G", "CV"):
        np.testing.assert_array_equal(a.get(key), b.get(key))
