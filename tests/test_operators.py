"""Per-variable SBX and polynomial mutation (hexaload.optimisation.operators)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from pymoo.core.population import Population
from pymoo.core.problem import Problem
from pymoo.operators.crossover.sbx import cross_sbx
from pymoo.operators.mutation.pm import mut_pm

from hexaload.optimisation.operators import VectorPM, VectorSBX, check_bounds, per_variable, polynomial_mutation, sbx

N_VAR = 5
XL = np.array([-1.0, 0.0, 10.0, -5.0, 2.0])
XU = np.array([1.0, 3.0, 20.0, 5.0, 2.5])


def _uniform(rng, n, xl=XL, xu=XU):
    return xl + rng.random((n, len(xl))) * (xu - xl)


class _Box(Problem):
    def __init__(self, xl=XL, xu=XU):
        super().__init__(n_var=len(xl), n_obj=1, xl=xl, xu=xu)

    def _evaluate(self, x, out, *args, **kwargs):
        out["F"] = x[:, :1]


# --------------------------------------------------------------------------------------------
# Equality with pymoo's reference implementation
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("seed", [0, 1, 7])
@pytest.mark.parametrize("eta", [0.5, 3.0, 20.0])
def test_sbx_scalar_eta_equals_pymoo_cross_sbx(seed, eta):
    """With parents_a <= parents_b pymoo's exchange rule and ours coincide draw for draw."""
    rng = np.random.default_rng(100 + seed)
    n = 60
    a, b = _uniform(rng, n), _uniform(rng, n)
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    lo[:3] = hi[:3]  # identical parents are copied
    X = np.stack([lo, hi])
    col = np.ones((n, 1))
    Q = cross_sbx(X.copy(), XL, XU, eta * col, 0.5 * col, 0.5 * col, random_state=np.random.default_rng(seed))
    ca, cb = sbx(lo, hi, XL, XU, eta, 0.5, 0.5, np.random.default_rng(seed))
    np.testing.assert_array_equal(ca, Q[0])
    np.testing.assert_array_equal(cb, Q[1])


@pytest.mark.parametrize("seed", [0, 3])
@pytest.mark.parametrize(("eta", "prob", "once"), [(20.0, 1 / N_VAR, False), (1.0, 0.5, False), (5.0, 0.1, True)])
def test_pm_scalar_eta_equals_pymoo_mut_pm(seed, eta, prob, once):
    rng = np.random.default_rng(200 + seed)
    n = 80
    X = _uniform(rng, n)
    ref = mut_pm(X.copy(), XL, XU, np.full(n, eta), np.full(n, prob), once, random_state=np.random.default_rng(seed))
    ours = polynomial_mutation(X, XL, XU, eta, prob, np.random.default_rng(seed), at_least_once=once)
    np.testing.assert_array_equal(ours, ref)
    assert np.any(ours != X)


def test_sbx_vector_eta_acts_per_variable():
    """Column i with η vector equals column i of the scalar run with η_i (the draws do not depend on η)."""
    etas = np.array([0.2, 1.0, 5.0, 30.0, 500.0])
    rng = np.random.default_rng(11)
    a, b = _uniform(rng, 100), _uniform(rng, 100)
    va, vb = sbx(a, b, XL, XU, etas, 0.7, 0.5, np.random.default_rng(4))
    for i, e in enumerate(etas):
        sa, sb = sbx(a, b, XL, XU, e, 0.7, 0.5, np.random.default_rng(4))
        np.testing.assert_array_equal(va[:, i], sa[:, i])
        np.testing.assert_array_equal(vb[:, i], sb[:, i])


def test_pm_vector_eta_and_prob_act_per_variable():
    etas = np.array([0.0, 2.0, 10.0, 100.0, 1000.0])
    rng = np.random.default_rng(12)
    X = _uniform(rng, 100)
    v = polynomial_mutation(X, XL, XU, etas, 0.4, np.random.default_rng(5))
    for i, e in enumerate(etas):
        s = polynomial_mutation(X, XL, XU, e, 0.4, np.random.default_rng(5))
        np.testing.assert_array_equal(v[:, i], s[:, i])
    # per-variable probability: 0 never mutates, 1 always does
    pv = np.array([0.0, 1.0, 0.0, 1.0, 0.0])
    m = polynomial_mutation(X, XL, XU, 20.0, pv, np.random.default_rng(6))
    assert np.array_equal(m[:, pv == 0], X[:, pv == 0])
    assert np.all(m[:, pv == 1] != X[:, pv == 1])


def test_scalar_equals_constant_vector():
    rng = np.random.default_rng(13)
    a, b = _uniform(rng, 50), _uniform(rng, 50)
    s = sbx(a, b, XL, XU, 15.0, 0.5, 0.5, np.random.default_rng(0))
    v = sbx(a, b, XL, XU, np.full(N_VAR, 15.0), np.full(N_VAR, 0.5), np.full(N_VAR, 0.5), np.random.default_rng(0))
    np.testing.assert_array_equal(s[0], v[0])
    np.testing.assert_array_equal(s[1], v[1])
    pm_s = polynomial_mutation(a, XL, XU, 7.0, 0.3, np.random.default_rng(0))
    pm_v = polynomial_mutation(a, XL, XU, [7.0] * N_VAR, [0.3] * N_VAR, np.random.default_rng(0))
    np.testing.assert_array_equal(pm_s, pm_v)


# --------------------------------------------------------------------------------------------
# Behaviour
# --------------------------------------------------------------------------------------------


def _relative_moves_sbx(eta):
    rng = np.random.default_rng(21)
    a, b = _uniform(rng, 400), _uniform(rng, 400)
    ca, cb = sbx(a, b, XL, XU, eta, 1.0, 0.5, np.random.default_rng(22))
    # distance of each child to its nearest parent, relative to the parents' distance
    d = np.minimum(np.abs(ca - a), np.abs(ca - b)) / np.abs(a - b)
    return d.mean(axis=0)


def test_sbx_large_eta_stays_small_eta_moves():
    moves = _relative_moves_sbx(np.array([1e6, 0.1, 1e6, 0.1, 20.0]))
    assert np.all(moves[[0, 2]] < 1e-5)
    assert np.all(moves[[1, 3]] > 0.2)
    assert moves[[0, 2]].max() < moves[4] < moves[[1, 3]].min()


def test_pm_large_eta_stays_small_eta_moves():
    rng = np.random.default_rng(23)
    X = _uniform(rng, 400)
    Y = polynomial_mutation(X, XL, XU, np.array([1e6, 0.1, 1e6, 0.1, 20.0]), 1.0, np.random.default_rng(24))
    moves = (np.abs(Y - X) / (XU - XL)).mean(axis=0)
    assert np.all(moves[[0, 2]] < 1e-5)
    assert np.all(moves[[1, 3]] > 0.1)
    assert moves[[0, 2]].max() < moves[4] < moves[[1, 3]].min()


def test_sbx_mean_preserving_far_from_bounds():
    """Without active bounds the two children are symmetric about the parents' mean."""
    rng = np.random.default_rng(25)
    xl, xu = np.full(3, -1e7), np.full(3, 1e7)
    a, b = rng.random((200, 3)), rng.random((200, 3))
    ca, cb = sbx(a, b, xl, xu, [0.5, 5.0, 50.0], 1.0, 0.5, np.random.default_rng(26))
    np.testing.assert_allclose(ca + cb, a + b, rtol=0, atol=1e-6)


def test_sbx_exchange_probability():
    """prob_exch = 0 keeps each child on its parent's side, 1 always swaps."""
    rng = np.random.default_rng(27)
    a, b = _uniform(rng, 300), _uniform(rng, 300)
    far = np.abs(a - b) > 0.2 * (XU - XL)
    for pe, near_own in ((0.0, True), (1.0, False)):
        ca, cb = sbx(a, b, XL, XU, 30.0, 1.0, pe, np.random.default_rng(28))
        own = np.abs(ca - a) < np.abs(ca - b)
        assert np.all(own[far] == near_own)


def test_fixed_variable_never_changes():
    xl, xu = XL.copy(), XU.copy()
    xl[2] = xu[2] = 15.0
    rng = np.random.default_rng(29)
    a, b = _uniform(rng, 50, xl, xu), _uniform(rng, 50, xl, xu)
    ca, cb = sbx(a, b, xl, xu, 1.0, 1.0, 0.5, np.random.default_rng(0))
    m = polynomial_mutation(a, xl, xu, 1.0, 1.0, np.random.default_rng(0))
    assert np.all(ca[:, 2] == 15.0) and np.all(cb[:, 2] == 15.0) and np.all(m[:, 2] == 15.0)


def test_same_seed_same_output_other_seed_differs():
    rng = np.random.default_rng(30)
    a, b = _uniform(rng, 40), _uniform(rng, 40)
    eta = np.array([1.0, 2.0, 3.0, 4.0, 5.0])
    r1 = sbx(a, b, XL, XU, eta, 0.5, 0.5, np.random.default_rng(0))
    r2 = sbx(a, b, XL, XU, eta, 0.5, 0.5, np.random.default_rng(0))
    r3 = sbx(a, b, XL, XU, eta, 0.5, 0.5, np.random.default_rng(1))
    assert np.array_equal(r1[0], r2[0]) and np.array_equal(r1[1], r2[1])
    assert not np.array_equal(r1[0], r3[0])
    m1 = polynomial_mutation(a, XL, XU, eta, 0.5, np.random.default_rng(0))
    m2 = polynomial_mutation(a, XL, XU, eta, 0.5, np.random.default_rng(0))
    m3 = polynomial_mutation(a, XL, XU, eta, 0.5, np.random.default_rng(1))
    assert np.array_equal(m1, m2) and not np.array_equal(m1, m3)


def test_inputs_not_modified():
    rng = np.random.default_rng(31)
    a, b = _uniform(rng, 20), _uniform(rng, 20)
    a0, b0 = a.copy(), b.copy()
    sbx(a, b, XL, XU, 1.0, 1.0, 0.5, np.random.default_rng(0))
    polynomial_mutation(a, XL, XU, 1.0, 1.0, np.random.default_rng(0))
    assert np.array_equal(a, a0) and np.array_equal(b, b0)


@st.composite
def _case(draw):
    n_var = draw(st.integers(1, 6))
    n = draw(st.integers(1, 12))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    xl = rng.uniform(-100, 100, n_var)
    width = rng.uniform(0, 50, n_var) * (rng.random(n_var) > 0.1)  # some zero-width variables
    xu = xl + width
    # parents inside, some exactly on the bounds
    a = xl + rng.random((n, n_var)) * width
    b = xl + rng.random((n, n_var)) * width
    a = np.where(rng.random((n, n_var)) < 0.2, xl, a)
    b = np.where(rng.random((n, n_var)) < 0.2, xu, b)
    eta = draw(st.one_of(st.floats(0.0, 1e4), st.lists(st.floats(0.0, 1e4), min_size=n_var, max_size=n_var)))
    pv = draw(st.floats(0.0, 1.0))
    return xl, xu, a, b, eta, pv, seed


@given(_case())
def test_children_and_mutants_within_bounds(case):
    xl, xu, a, b, eta, pv, seed = case
    ca, cb = sbx(a, b, xl, xu, eta, pv, 0.5, np.random.default_rng(seed))
    m = polynomial_mutation(a, xl, xu, eta, pv, np.random.default_rng(seed))
    for arr in (ca, cb, m):
        assert arr.shape == a.shape
        assert np.all(np.isfinite(arr))
        assert np.all(arr >= xl) and np.all(arr <= xu)


@given(st.integers(1, 8), st.floats(0.0, 1e3), st.integers(0, 2**32 - 1))
def test_parents_on_bounds_stay_finite(n_var, eta, seed):
    rng = np.random.default_rng(seed)
    xl, xu = np.zeros(n_var), np.ones(n_var)
    a = (rng.random((10, n_var)) < 0.5).astype(float)  # every entry on a bound
    b = rng.random((10, n_var))
    ca, cb = sbx(a, b, xl, xu, eta, 1.0, 0.5, rng)
    m = polynomial_mutation(a, xl, xu, eta, 1.0, rng)
    for arr in (ca, cb, m):
        assert np.all(np.isfinite(arr)) and np.all((arr >= 0) & (arr <= 1))


# --------------------------------------------------------------------------------------------
# Validation
# --------------------------------------------------------------------------------------------


def _ab():
    rng = np.random.default_rng(40)
    return _uniform(rng, 4), _uniform(rng, 4)


def test_eta_of_wrong_length_rejected_with_clear_message():
    a, b = _ab()
    with pytest.raises(ValueError, match=r"eta must be a scalar or an array of shape \(5,\).*3 values for 5 variables"):
        sbx(a, b, XL, XU, [1.0, 2.0, 3.0], 0.5, 0.5, np.random.default_rng(0))
    with pytest.raises(ValueError, match=r"eta .*shape \(5,\)"):
        polynomial_mutation(a, XL, XU, [1.0, 2.0, 3.0], 0.2, np.random.default_rng(0))
    # a length-1 vector is not broadcast either
    with pytest.raises(ValueError, match=r"eta .*got shape \(1,\)"):
        sbx(a, b, XL, XU, [20.0], 0.5, 0.5, np.random.default_rng(0))


@pytest.mark.parametrize(
    ("kwargs", "pattern"),
    [
        ({"eta": -1.0}, r"eta must be finite and >= 0, got \[-1.0\]"),
        ({"eta": [1.0, 2.0, -3.0, 4.0, 5.0]}, r"eta must be finite and >= 0, got \[-3.0\] at variable index \[2\]"),
        ({"eta": np.nan}, r"eta must be finite"),
        ({"eta": np.inf}, r"eta must be finite"),
        ({"eta": np.ones((5, 1))}, r"eta must be a scalar or a 1-D array.*\(5, 1\)"),
        ({"eta": "20"}, r"eta must be numeric"),
        ({"prob_var": 1.5}, r"prob_var must be in \[0, 1\], got \[1.5\]"),
        ({"prob_var": [0.5] * 4}, r"prob_var must be a scalar or an array of shape \(5,\)"),
        ({"prob_exch": -0.1}, r"prob_exch must be in \[0, 1\]"),
    ],
)
def test_sbx_rejects_bad_parameters(kwargs, pattern):
    a, b = _ab()
    args = {"eta": 20.0, "prob_var": 0.5, "prob_exch": 0.5, **kwargs}
    with pytest.raises(ValueError, match=pattern):
        sbx(a, b, XL, XU, args["eta"], args["prob_var"], args["prob_exch"], np.random.default_rng(0))


def test_rejects_bad_arrays_and_rng():
    a, b = _ab()
    g = np.random.default_rng(0)
    with pytest.raises(ValueError, match=r"parents_b must have the shape of parents_a"):
        sbx(a, b[:3], XL, XU, 1.0, 0.5, 0.5, g)
    with pytest.raises(ValueError, match=r"parents_a must have shape \(n, n_var\)"):
        sbx(a[0], b[0], XL, XU, 1.0, 0.5, 0.5, g)
    with pytest.raises(ValueError, match=r"xl must have shape \(5,\)"):
        sbx(a, b, XL[:4], XU, 1.0, 0.5, 0.5, g)
    with pytest.raises(ValueError, match=r"xl must be <= xu.*\[1\]"):
        sbx(a, b, XL, np.where(np.arange(5) == 1, -1.0, XU), 1.0, 0.5, 0.5, g)
    bad = a.copy()
    bad[2, 3] = XU[3] + 1.0
    with pytest.raises(ValueError, match=r"parents_a must lie within \[xl, xu\]; row 2, variable 3"):
        sbx(bad, b, XL, XU, 1.0, 0.5, 0.5, g)
    with pytest.raises(ValueError, match=r"X must lie within"):
        polynomial_mutation(bad, XL, XU, 1.0, 0.5, g)
    for not_a_generator in (None, 0, np.random.RandomState(0)):
        with pytest.raises(ValueError, match=r"rng must be a numpy.random.Generator"):
            sbx(a, b, XL, XU, 1.0, 0.5, 0.5, not_a_generator)
        with pytest.raises(ValueError, match=r"rng must be a numpy.random.Generator"):
            polynomial_mutation(a, XL, XU, 1.0, 0.5, not_a_generator)


def test_per_variable_helper():
    np.testing.assert_array_equal(per_variable(2.0, 3, "eta"), [2.0, 2.0, 2.0])
    np.testing.assert_array_equal(per_variable(np.float32(2.0), 2, "eta"), [2.0, 2.0])
    np.testing.assert_array_equal(per_variable([1, 2, 3], 3, "eta"), [1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match=r"weights must be in \[0, 1\]"):
        per_variable([0.5, 2.0], 2, "weights", high=1.0)
    with pytest.raises(ValueError, match=r"eta must be real numbers"):
        per_variable(True, 1, "eta")


# --------------------------------------------------------------------------------------------
# pymoo classes
# --------------------------------------------------------------------------------------------


def _parents_pop(rng, n_matings):
    pop = Population.new("X", _uniform(rng, 2 * n_matings))
    parents = np.arange(2 * n_matings).reshape(n_matings, 2)
    return pop, parents


def test_classes_reject_settings_early():
    with pytest.raises(ValueError, match=r"eta must be finite and >= 0"):
        VectorSBX(eta=-2.0)
    with pytest.raises(ValueError, match=r"eta must be finite and >= 0"):
        VectorPM(eta=[1.0, -1.0])
    with pytest.raises(ValueError, match=r"prob must be a number in \[0, 1\]"):
        VectorSBX(eta=20.0, prob=1.2)
    with pytest.raises(ValueError, match=r"n_offsprings must be 1 or 2"):
        VectorSBX(eta=20.0, n_offsprings=3)
    with pytest.raises(ValueError, match=r"eta \(SBX\) must be a scalar or an array of shape \(5,\).*3 values"):
        VectorSBX(eta=[1.0, 2.0, 3.0]).check(5)
    with pytest.raises(ValueError, match=r"prob_var \(PM\) must be a scalar or an array of shape \(5,\)"):
        VectorPM(eta=20.0, prob_var=[0.1, 0.2]).check(5)


def test_sbx_class_rejects_eta_matching_batch_not_n_var():
    """The pitfall of pymoo's SBX: a vector as long as the batch is *not* taken per mating."""
    rng = np.random.default_rng(41)
    pop, parents = _parents_pop(rng, 3)
    op = VectorSBX(eta=[1.0, 2.0, 3.0], prob=1.0)
    with pytest.raises(ValueError, match=r"eta \(SBX\).*shape \(5,\).*3 values for 5 variables"):
        op.do(_Box(), pop, parents, random_state=np.random.default_rng(0))
    pm = VectorPM(eta=[1.0] * 6)
    with pytest.raises(ValueError, match=r"eta \(PM\).*shape \(5,\)"):
        pm.do(_Box(), Population.new("X", _uniform(rng, 6)), random_state=np.random.default_rng(0))


@pytest.mark.parametrize("n_offsprings", [1, 2])
def test_sbx_class_in_pymoo(n_offsprings):
    rng = np.random.default_rng(42)
    pop, parents = _parents_pop(rng, 10)
    op = VectorSBX(eta=[0.5, 1.0, 2.0, 30.0, 100.0], prob=0.9, n_offsprings=n_offsprings)
    off1 = op.do(_Box(), pop, parents, random_state=np.random.default_rng(3)).get("X")
    off2 = op.do(_Box(), pop, parents, random_state=np.random.default_rng(3)).get("X")
    assert off1.shape == (10 * n_offsprings, N_VAR)
    assert np.array_equal(off1, off2)
    assert np.all((off1 >= XL) & (off1 <= XU))


def test_pm_class_in_pymoo_defaults_to_one_over_n_var():
    rng = np.random.default_rng(43)
    X = _uniform(rng, 2000)
    pm = VectorPM(eta=20.0)
    Y = pm.do(_Box(), Population.new("X", X), random_state=np.random.default_rng(4)).get("X")
    frac = np.mean(Y != X)
    # 10000 Bernoulli(0.2) draws: standard error 0.004
    assert abs(frac - 1 / N_VAR) < 0.02
    Y2 = pm.do(_Box(), Population.new("X", X), random_state=np.random.default_rng(4)).get("X")
    assert np.array_equal(Y, Y2)


# --------------------------------------------------------------------------------------------
# Every invalid argument refused with its name, its allowed range and the value (the full
# message, so that a check on the wrong argument, with the wrong limit or without its value
# fails; these close gaps that a mutation run showed, docs/testing.md)
# --------------------------------------------------------------------------------------------


class _Unbounded(Problem):
    def __init__(self):
        super().__init__(n_var=3, n_obj=1, xl=0.0)  # xu missing


def _changed_after_construction(op, name, value):
    setattr(op, name, value)
    return op


_NAN, _INF = float("nan"), float("inf")
_NEEDS_RNG = "needs the random_state (numpy Generator) passed by pymoo"

INVALID = {
    "xl missing": (lambda: check_bounds(None, [1, 1, 1], 3),
                   "xl and xu (variable bounds) are required by bounded SBX/PM, got None"),
    "xu missing": (lambda: check_bounds([0, 0, 0], None, 3),
                   "xl and xu (variable bounds) are required by bounded SBX/PM, got None"),
    "xl text": (lambda: check_bounds(["a", "b", "c"], [1, 1, 1], 3),
                "xl must be numeric, got shape (3,) ['a', 'b', 'c'] of dtype <U1"),
    "xu text": (lambda: check_bounds([0, 0, 0], ["a", "b", "c"], 3),
                "xu must be numeric, got shape (3,) ['a', 'b', 'c'] of dtype <U1"),
    "xu short": (lambda: check_bounds([0, 0, 0], [1, 1], 3),
                 "xu must have shape (3,) (one bound per variable), got shape (2,)"),
    "xl nan": (lambda: check_bounds([0, _NAN, 0], [1, 1, 1], 3), "xl must be finite, got shape (3,) [ 0., nan,  0.]"),
    "xu inf": (lambda: check_bounds([0, 0, 0], [1, _INF, 1], 3), "xu must be finite, got shape (3,) [ 1., inf,  1.]"),
    # variable 0 has xl == xu (allowed), variable 1 xl > xu
    "xl above xu": (lambda: check_bounds([1, 5, 0], [1, 1, 1], 3),
                    "xl must be <= xu for every variable, violated at variable index [1]"),
    "SBX prob": (lambda: VectorSBX(10, prob=1.5), "prob must be a number in [0, 1], got 1.5"),
    "SBX prob_var": (lambda: VectorSBX(10, prob_var=1.5), "prob_var must be in [0, 1], got [1.5]"),
    "SBX prob_exch": (lambda: VectorSBX(10, prob_exch=1.5), "prob_exch must be in [0, 1], got [1.5]"),
    "SBX prob_var vector": (lambda: VectorSBX(10, prob_var=[0.5, 1.5, 0.5]),
                            "prob_var must be in [0, 1], got [1.5] at variable index [1]"),
    "SBX prob_var length": (lambda: VectorSBX(10, prob_var=[0.5, 0.5]).check(3),
                            "prob_var (SBX) must be a scalar or an array of shape (3,) (one value per variable), "
                            "got shape (2,): 2 values for 3 variables"),
    "SBX prob_exch length": (lambda: VectorSBX(10, prob_exch=[0.5, 0.5]).check(3),
                             "prob_exch (SBX) must be a scalar or an array of shape (3,) (one value per variable), "
                             "got shape (2,): 2 values for 3 variables"),
    "SBX prob_var changed": (lambda: _changed_after_construction(VectorSBX(10), "prob_var", 1.5).check(3),
                             "prob_var (SBX) must be in [0, 1], got [1.5]"),
    "SBX prob_exch changed": (lambda: _changed_after_construction(VectorSBX(10), "prob_exch", 1.5).check(3),
                              "prob_exch (SBX) must be in [0, 1], got [1.5]"),
    "SBX no rng": (lambda: VectorSBX(10)._do(_Box(), np.zeros((2, 4, N_VAR))), "VectorSBX " + _NEEDS_RNG),
    "SBX no bounds": (lambda: VectorSBX(10)._do(_Unbounded(), np.zeros((2, 4, 3)), random_state=np.random.default_rng(0)),
                      "_Unbounded has no bounds (xl/xu); bounded SBX/PM need both"),
    "PM prob": (lambda: VectorPM(20, prob=1.5), "prob must be a number in [0, 1], got 1.5"),
    "PM prob_var": (lambda: VectorPM(20, prob_var=1.5), "prob_var must be in [0, 1], got [1.5]"),
    "PM at_least_once": (lambda: VectorPM(20, at_least_once=1), "at_least_once must be a bool, got 1"),
    "PM n_var": (lambda: VectorPM(20).check(0), "n_var must be an integer >= 1, got 0"),
    "PM eta length": (lambda: VectorPM([1, 2, 3]).check(4),
                      "eta (PM) must be a scalar or an array of shape (4,) (one value per variable), "
                      "got shape (3,): 3 values for 4 variables"),
    "PM prob_var changed": (lambda: _changed_after_construction(VectorPM(20), "prob_var", 1.5).check(3),
                            "prob_var (PM) must be in [0, 1], got [1.5]"),
    "PM no rng": (lambda: VectorPM(20)._do(_Box(), np.zeros((4, N_VAR))), "VectorPM " + _NEEDS_RNG),
    "PM no bounds": (lambda: VectorPM(20)._do(_Unbounded(), np.zeros((4, 3)), random_state=np.random.default_rng(0)),
                     "_Unbounded has no bounds (xl/xu); bounded SBX/PM need both"),
}  # fmt: skip

_B3 = (np.zeros(3), np.array([1.0, 3.0, 1.0]))
_HALF = np.full((2, 3), 0.5)
_OUTSIDE = np.array([[0.5, 9.0, 0.5], [0.5, 0.5, 0.5]])
INVALID.update({
    "sbx parents_a text": (lambda: sbx([["a", "b", "c"]] * 2, _HALF, *_B3, 10, rng=np.random.default_rng(0)),
                           "parents_a must be numeric, got shape (2, 3) ['a', 'b', 'c', 'a', 'b', 'c'] of dtype <U1"),
    "sbx parents_b outside": (lambda: sbx(_HALF, _OUTSIDE, *_B3, 10, rng=np.random.default_rng(0)),
                              "parents_b must lie within [xl, xu]; row 0, variable 1 is 9.0 outside [0.0, 3.0]"),
    "sbx eps negative": (lambda: sbx(_HALF, _HALF, *_B3, 10, rng=np.random.default_rng(0), eps=-1),
                         "eps must be a finite number >= 0, got -1"),
    "sbx eps nan": (lambda: sbx(_HALF, _HALF, *_B3, 10, rng=np.random.default_rng(0), eps=float("nan")),
                    "eps must be a finite number >= 0, got nan"),
    "sbx eps text": (lambda: sbx(_HALF, _HALF, *_B3, 10, rng=np.random.default_rng(0), eps="x"),
                     "eps must be a finite number >= 0, got 'x'"),
    "pm X text": (lambda: polynomial_mutation([["a", "b", "c"]], *_B3, 20, 0.5, np.random.default_rng(0)),
                  "X must be numeric, got shape (1, 3) ['a', 'b', 'c'] of dtype <U1"),
    "pm X 1-D": (lambda: polynomial_mutation([0.5, 0.5, 0.5], *_B3, 20, 0.5, np.random.default_rng(0)),
                 "X must have shape (n, n_var), got shape (3,)"),
    "pm X outside": (lambda: polynomial_mutation(_OUTSIDE, *_B3, 20, 0.5, np.random.default_rng(0)),
                     "X must lie within [xl, xu]; row 0, variable 1 is 9.0 outside [0.0, 3.0]"),
    "pm prob_var": (lambda: polynomial_mutation(_HALF, *_B3, 20, 1.5, np.random.default_rng(0)),
                    "prob_var must be in [0, 1], got [1.5]"),
    "pm at_least_once": (lambda: polynomial_mutation(_HALF, *_B3, 20, 0.5, np.random.default_rng(0), at_least_once=1),
                         "at_least_once must be a bool, got 1"),
    "eta empty": (lambda: VectorSBX([]), "eta must be a scalar or a 1-D array (one value per variable), got an empty array"),
    "eta complex": (lambda: VectorSBX([1 + 2j, 3]),
                    "eta must be real numbers, got shape (2,) [1.+2.j, 3.+0.j] of dtype complex128"),
    "sbx parents nan": (lambda: sbx(np.array([[0.5, 0.5, 0.5], [0.5, 0.5, _NAN]]), _HALF, *_B3, 10,
                                    rng=np.random.default_rng(0)), "parents_a must be finite"),
    "sbx rng": (lambda: sbx(_HALF, _HALF, *_B3, 10, rng=0),
                "rng must be a numpy.random.Generator (e.g. numpy.random.default_rng(seed)), got int"),
})  # fmt: skip


def test_sbx_eps_zero_is_allowed():
    ca, cb = sbx(_HALF, _HALF, *_B3, 10, rng=np.random.default_rng(0), eps=0.0)
    assert ca.shape == cb.shape == (2, 3)


def test_at_least_once_mutates_every_individual_also_with_one_variable():
    X = np.full((20, 1), 0.5)
    out = polynomial_mutation(X, np.zeros(1), np.ones(1), 20, 0.0, np.random.default_rng(1), at_least_once=True)
    assert np.all(out != X)
    assert np.array_equal(polynomial_mutation(X, np.zeros(1), np.ones(1), 20, 0.0, np.random.default_rng(1)), X)


def test_pm_class_passes_at_least_once():
    X = _uniform(np.random.default_rng(2), 20)
    out = VectorPM(20, prob_var=0.0, at_least_once=True)._do(_Box(), X, random_state=np.random.default_rng(3))
    changed = (out != X).sum(axis=1)
    assert np.all(changed == 1)  # one forced variable per individual, nothing else (prob_var 0)


@pytest.mark.parametrize("case", sorted(INVALID))
def test_every_invalid_argument_is_refused_with_its_name_range_and_value(case):
    call, message = INVALID[case]
    with pytest.raises(ValueError) as err:
        call()
    assert str(err.value) == message


def test_equal_bounds_are_allowed_and_bounds_become_floats():
    lo, hi = check_bounds([1, 2, 3], [1, 2, 4], 3)
    assert lo.dtype == hi.dtype == float
    assert lo.tolist() == [1.0, 2.0, 3.0] and hi.tolist() == [1.0, 2.0, 4.0]


@pytest.mark.parametrize("n_offsprings", [2, 1])
def test_sbx_class_is_the_function_on_both_parents(n_offsprings):
    """``VectorSBX._do`` crosses parent 1 with parent 2 by :func:`sbx` on the problem's bounds;
    with one offspring per mating it keeps the second child where a uniform draw is below 1/2."""
    rng = np.random.default_rng(3)
    X = np.stack([_uniform(rng, 30), _uniform(rng, 30)])
    eta, pv, pe = np.array([1.0, 5.0, 10.0, 20.0, 2.0]), 0.7, 0.3
    op = VectorSBX(eta, prob_var=pv, prob_exch=pe, n_offsprings=n_offsprings)
    Q = op._do(_Box(), X, random_state=np.random.default_rng(11))
    ref_rng = np.random.default_rng(11)
    ca, cb = sbx(X[0], X[1], XL, XU, eta, pv, pe, ref_rng)
    if n_offsprings == 2:
        expected = np.stack([ca, cb])
    else:
        pick = ref_rng.random(size=30) < 0.5
        assert 0 < pick.sum() < 30
        expected = np.where(pick[:, None], cb, ca)[None]
    assert Q.shape == expected.shape
    assert np.array_equal(Q, expected)


def test_pm_class_is_the_function_and_keeps_its_settings():
    rng = np.random.default_rng(4)
    X = _uniform(rng, 30)
    op = VectorPM([5.0, 10.0, 20.0, 40.0, 80.0], prob=0.3, prob_var=0.6, at_least_once=True)
    assert op.prob.value == 0.3
    out = op._do(_Box(), X, random_state=np.random.default_rng(5))
    expected = polynomial_mutation(X, XL, XU, [5.0, 10.0, 20.0, 40.0, 80.0], 0.6, np.random.default_rng(5),
                                   at_least_once=True)  # fmt: skip
    assert np.array_equal(out, expected)


def test_operator_classes_pass_their_settings_to_pymoo():
    from pymoo.core.repair import NoRepair

    repair = NoRepair()
    sbx_op = VectorSBX(10, prob=0.3, n_offsprings=1, repair=repair)
    assert (sbx_op.n_parents, sbx_op.n_offsprings, sbx_op.prob.value) == (2, 1, 0.3)
    assert sbx_op.repair is repair
    pm_op = VectorPM(20, repair=repair)
    assert pm_op.repair is repair and pm_op.prob_var is None
