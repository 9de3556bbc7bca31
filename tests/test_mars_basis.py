"""The vectorised MARS basis is bit-identical to the term-by-term loop it replaced (issue 13, item 3)."""

from __future__ import annotations

import numpy as np
import pytest

from hexaload.surrogate._mars_basis import BasisEvaluator, basis_matrix
from hexaload.surrogate.mars import MARS


def reference_basis_matrix(X: np.ndarray, dirs: np.ndarray, cuts: np.ndarray) -> np.ndarray:
    """``basis_matrix`` as it was before vectorisation (hexaload before issue 13), verbatim."""
    n = X.shape[0]
    bx = np.ones((n, dirs.shape[0]))
    for k in range(dirs.shape[0]):
        for j in np.flatnonzero(dirs[k]):
            d = int(dirs[k, j])
            if d == 2:
                bx[:, k] *= X[:, j]
            else:
                t = d * (X[:, j] - cuts[k, j])
                bx[:, k] *= np.where(t > 0.0, t, 0.0)
    return bx


def assert_bits_equal(a: np.ndarray, b: np.ndarray) -> None:
    assert a.shape == b.shape and a.dtype == b.dtype == np.float64
    assert np.array_equal(a.view(np.uint64), b.view(np.uint64)), "values differ in some bit"


def random_terms(rng: np.random.Generator, n_terms: int, p: int, degree: int) -> tuple[np.ndarray, np.ndarray]:
    """Random terms: intercept first, then up to ``degree`` factors each (hinges both ways, linear)."""
    dirs = np.zeros((n_terms, p), dtype=int)
    cuts = np.zeros((n_terms, p))
    for k in range(1, n_terms):
        used = rng.choice(p, size=int(rng.integers(1, min(degree, p) + 1)), replace=False)
        dirs[k, used] = rng.choice([1, -1, 2], size=used.size, p=[0.4, 0.4, 0.2])
        cuts[k, used] = np.where(dirs[k, used] == 2, 0.0, rng.normal(size=used.size))
    return dirs, cuts


def random_inputs(rng: np.random.Generator, n: int, cuts: np.ndarray) -> np.ndarray:
    """Inputs with some values exactly at knots (hinge argument 0) and some negative zeros."""
    X = rng.normal(size=(n, cuts.shape[1]))
    if n:
        at_knot = rng.random(X.shape) < 0.1
        X[at_knot] = cuts[rng.integers(0, cuts.shape[0], size=at_knot.sum()), np.nonzero(at_knot)[1]]
        X[rng.random(X.shape) < 0.03] = -0.0
    return X


@pytest.mark.parametrize("n", [0, 1, 2, 7, 300, 5001])
def test_random_terms_and_inputs_bit_identical(n):
    rng = np.random.default_rng(1000 + n)
    for _ in range(25):
        p = int(rng.integers(1, 9))
        dirs, cuts = random_terms(rng, int(rng.integers(1, 30)), p, int(rng.integers(1, 4)))
        X = random_inputs(rng, n, cuts)
        expected = reference_basis_matrix(X, dirs, cuts)
        got = basis_matrix(X, dirs, cuts)
        assert_bits_equal(got, expected)
        assert got.flags.c_contiguous
        assert_bits_equal(BasisEvaluator(dirs, cuts)(X), expected)


def test_input_layouts_bit_identical():
    rng = np.random.default_rng(5)
    dirs, cuts = random_terms(rng, 20, 5, 2)
    X = random_inputs(rng, 4000, cuts)
    expected = reference_basis_matrix(X, dirs, cuts)
    ev = BasisEvaluator(dirs, cuts)
    assert_bits_equal(ev(np.asfortranarray(X)), expected)
    assert_bits_equal(ev(X[::2]), expected[::2].copy())
    assert_bits_equal(ev(X[:, :]), expected)
    assert_bits_equal(ev(X[17:18]), expected[17:18].copy())


def test_intercept_only_and_no_terms():
    X = np.random.default_rng(0).random((4, 3))
    assert_bits_equal(basis_matrix(X, np.zeros((1, 3), int), np.zeros((1, 3))), np.ones((4, 1)))
    assert basis_matrix(X, np.zeros((0, 3), int), np.zeros((0, 3))).shape == (4, 0)


def test_argument_errors():
    dirs, cuts = np.zeros((2, 3), int), np.zeros((2, 3))
    with pytest.raises(ValueError, match="dirs and cuts"):
        BasisEvaluator(dirs, np.zeros((2, 4)))
    with pytest.raises(ValueError, match="dirs and cuts"):
        BasisEvaluator(np.zeros(3, int), np.zeros(3))
    with pytest.raises(ValueError, match="dirs must hold only"):
        BasisEvaluator(np.array([[0, 3, 0]]), np.zeros((1, 3)))
    with pytest.raises(ValueError, match="X must be a 2-D array with 3 columns"):
        BasisEvaluator(dirs, cuts)(np.zeros((5, 2)))
    with pytest.raises(ValueError, match="X must be a 2-D array"):
        basis_matrix(np.zeros(3), dirs, cuts)


def _fitted(rng: np.random.Generator, degree: int) -> tuple[MARS, np.ndarray]:
    X = rng.random((150, 4))
    y = np.maximum(0, X[:, 0] - 0.4) * X[:, 1] + np.maximum(0, 0.6 - X[:, 2]) + 0.3 * X[:, 3]
    y += 0.01 * rng.normal(size=150)
    return MARS(degree=degree).fit(X, y), X


@pytest.mark.parametrize("degree", [1, 2, 3])
def test_fitted_model_predictions_bit_identical(degree):
    rng = np.random.default_rng(degree)
    model, X = _fitted(rng, degree)
    assert model.n_terms_ > 3
    reloaded = MARS.from_json(model.to_json())
    T = rng.random((500, 4)) * 1.4 - 0.2
    for m in (model, reloaded):
        ref_bx = reference_basis_matrix(T, m.dirs_, m.cuts_)
        assert_bits_equal(m.basis(T), ref_bx)
        assert_bits_equal(m.predict(T), ref_bx @ m.coef_)
        for i in range(0, 500, 37):  # one row at a time, as MOEA/D evaluates its offspring
            row = T[i : i + 1]
            assert_bits_equal(m.predict(row), reference_basis_matrix(row, m.dirs_, m.cuts_) @ m.coef_)
        assert_bits_equal(m.predict(X), reference_basis_matrix(X, m.dirs_, m.cuts_) @ m.coef_)


def test_refit_uses_the_new_terms():
    rng = np.random.default_rng(9)
    model, X = _fitted(rng, 2)
    T = rng.random((50, 4))
    first = model.predict(T)
    model.fit(X, X[:, 1] ** 2)  # new dirs_/cuts_/coef_: the kept evaluator must not be reused
    assert not np.array_equal(model.predict(T), first)
    assert_bits_equal(model.predict(T), reference_basis_matrix(T, model.dirs_, model.cuts_) @ model.coef_)


def test_surrogate_set_predictions_bit_identical(small_surrogate_dir):
    from hexaload.surrogate.surrogates import OBJECTIVES, SurrogateSet
    from tests.conftest import random_designs

    surrogates = SurrogateSet.load(small_surrogate_dir)
    models = [surrogates.models[o] for o in OBJECTIVES]

    def expected(X):
        return np.column_stack([reference_basis_matrix(X, m.dirs_, m.cuts_) @ m.coef_ for m in models])

    X = random_designs(np.random.default_rng(2), 200)
    assert_bits_equal(surrogates.predict(X), expected(X))
    # one design at a time, as MOEA/D evaluates its offspring (a one-row product sums in another
    # order than a many-row one, so each row is compared with the reference on that one row)
    for i in range(len(X)):
        assert_bits_equal(surrogates.predict(X[i]), expected(X[i : i + 1]))
