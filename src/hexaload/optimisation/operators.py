"""Variation operators whose distribution index may differ per variable.

The paper (§3.2.2, Eq. 22) gives every design variable its own distribution index
``η_i = c·w_i``. pymoo's stock :class:`~pymoo.operators.crossover.sbx.SBX` and
:class:`~pymoo.operators.mutation.pm.PM` draw η once per mating (SBX) or per individual (PM), never
per variable, and a vector whose length happens to equal the batch size is silently taken as
per-mating values. This module provides operators that take η (and the per-variable
probabilities) as a scalar or as a vector of shape ``(n_var,)`` and reject anything else.

Following pymoo's split there are pure functions

* :func:`sbx` — bounded simulated binary crossover (Deb & Agrawal 1995; the bounded form of
  Deb's NSGA-II C code, as in ``pymoo.operators.crossover.sbx.cross_sbx``),
* :func:`polynomial_mutation` — bounded polynomial mutation (Deb & Goyal 1996; as in
  ``pymoo.operators.mutation.pm.mut_pm``),

and thin pymoo operator classes :class:`VectorSBX` and :class:`VectorPM` holding the settings.
The functions draw random numbers only from the :class:`numpy.random.Generator` they are given,
in the same order as pymoo's functions, so that with a scalar η they reproduce pymoo's results
bit for bit (tested).
"""

from __future__ import annotations

from numbers import Real as _RealNumber
from typing import Any

import numpy as np
from numpy.typing import ArrayLike
from pymoo.core.crossover import Crossover
from pymoo.core.mutation import Mutation

from hexaload.validation import check_int, check_real

__all__ = [
    "VectorPM",
    "VectorSBX",
    "check_bounds",
    "per_variable",
    "polynomial_mutation",
    "sbx",
]

#: Parents closer than this (absolute) in a variable are not crossed in it (as pymoo / Deb).
SBX_EPS = 1.0e-14


# ---------------------------------------------------------------------------------------------
# Validation
# ---------------------------------------------------------------------------------------------


def _describe(value: Any) -> str:
    arr = np.asarray(value)
    if arr.ndim == 0:
        return repr(value)
    text = np.array2string(arr.ravel()[:8], precision=6, separator=", ")
    return f"shape {arr.shape} {text}{' ...' if arr.size > 8 else ''}"


def _as_float_array(value: Any, name: str) -> np.ndarray:
    try:
        arr = np.asarray(value)
    except Exception as exc:  # pragma: no cover - exotic inputs
        raise ValueError(f"{name} must be numeric, got {value!r}: {exc}") from None
    if arr.dtype == object or not (np.issubdtype(arr.dtype, np.number) or arr.dtype == bool):
        raise ValueError(f"{name} must be numeric, got {_describe(value)} of dtype {arr.dtype}")
    if arr.dtype == bool or np.iscomplexobj(arr):
        raise ValueError(f"{name} must be real numbers, got {_describe(value)} of dtype {arr.dtype}")
    return arr.astype(float)


def _check_values(arr: np.ndarray, name: str, low: float, high: float | None) -> None:
    rng_text = f"in [{low:g}, {high:g}]" if high is not None else f"finite and >= {low:g}"
    bad = ~np.isfinite(arr) | (arr < low)
    if high is not None:
        bad |= arr > high
    if np.any(bad):
        idx = np.flatnonzero(np.atleast_1d(bad))
        vals = np.atleast_1d(arr)[idx]
        where = "" if arr.ndim == 0 else f" at variable index {idx.tolist()[:8]}"
        raise ValueError(f"{name} must be {rng_text}, got {vals.tolist()[:8]}{where}")


def _param(value: Any, name: str, low: float, high: float | None) -> np.ndarray:
    """Validate the values of a scalar-or-vector parameter (shape checked later)."""
    arr = _as_float_array(value, name)
    if arr.ndim > 1:
        raise ValueError(f"{name} must be a scalar or a 1-D array (one value per variable), got shape {arr.shape}")
    if arr.ndim == 1 and arr.size == 0:
        raise ValueError(f"{name} must be a scalar or a 1-D array (one value per variable), got an empty array")
    _check_values(arr, name, low, high)
    return arr


def per_variable(value: ArrayLike, n_var: int, name: str, *, low: float = 0.0, high: float | None = None) -> np.ndarray:
    """Broadcast a scalar-or-per-variable parameter to shape ``(n_var,)``, validating it.

    Parameters
    ----------
    value : float or array_like, shape () or (n_var,)
        A scalar (the same for every variable) or one value per variable. A vector of any other
        length is rejected (it is never broadcast).
    n_var : int
        Number of decision variables.
    name : str
        Parameter name used in error messages.
    low, high : float
        Allowed closed range (``high=None``: no upper limit, values must be finite).

    Returns
    -------
    numpy.ndarray, shape (n_var,)

    Raises
    ------
    ValueError
        Wrong shape, non-numeric, non-finite or out-of-range values; the message names ``name``,
        the allowed shape/range and what was given.
    """
    arr = _param(value, name, low, high)
    if arr.ndim == 1 and arr.shape != (n_var,):
        raise ValueError(
            f"{name} must be a scalar or an array of shape ({n_var},) (one value per variable), "
            f"got shape {arr.shape}: {len(arr)} values for {n_var} variables"
        )
    return np.broadcast_to(arr, (n_var,)).astype(float, copy=True)


def check_bounds(xl: ArrayLike, xu: ArrayLike, n_var: int) -> tuple[np.ndarray, np.ndarray]:
    """Variable bounds as float arrays of shape (n_var,): finite, ``xl <= xu``."""
    if xl is None or xu is None:
        raise ValueError("xl and xu (variable bounds) are required by bounded SBX/PM, got None")
    lo = _as_float_array(xl, "xl")
    hi = _as_float_array(xu, "xu")
    for arr, nm in ((lo, "xl"), (hi, "xu")):
        if arr.shape != (n_var,):
            raise ValueError(f"{nm} must have shape ({n_var},) (one bound per variable), got shape {arr.shape}")
        if not np.all(np.isfinite(arr)):
            raise ValueError(f"{nm} must be finite, got {_describe(arr)}")
    if np.any(lo > hi):
        idx = np.flatnonzero(lo > hi).tolist()
        raise ValueError(f"xl must be <= xu for every variable, violated at variable index {idx}")
    return lo, hi


def _population(X: ArrayLike, name: str, lo: np.ndarray | None = None, hi: np.ndarray | None = None) -> np.ndarray:
    arr = _as_float_array(X, name)
    if arr.ndim != 2:
        raise ValueError(f"{name} must have shape (n, n_var), got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite")
    if lo is not None and hi is not None:
        out = (arr < lo) | (arr > hi)
        if np.any(out):
            i, j = np.argwhere(out)[0]
            raise ValueError(
                f"{name} must lie within [xl, xu]; row {i}, variable {j} is {float(arr[i, j])!r} "
                f"outside [{float(lo[j])!r}, {float(hi[j])!r}]"
            )
    return arr


def _check_rng(rng: Any) -> np.random.Generator:
    if not isinstance(rng, np.random.Generator):
        raise ValueError(
            f"rng must be a numpy.random.Generator (e.g. numpy.random.default_rng(seed)), got {type(rng).__name__}"
        )
    return rng


# ---------------------------------------------------------------------------------------------
# Functions
# ---------------------------------------------------------------------------------------------


def sbx(
    parents_a: ArrayLike,
    parents_b: ArrayLike,
    xl: ArrayLike,
    xu: ArrayLike,
    eta: ArrayLike,
    prob_var: ArrayLike = 0.5,
    prob_exch: ArrayLike = 0.5,
    rng: np.random.Generator | None = None,
    *,
    eps: float = SBX_EPS,
) -> tuple[np.ndarray, np.ndarray]:
    """Bounded simulated binary crossover with per-variable distribution index.

    For every mating ``k`` and variable ``i`` (independently, with probability ``prob_var[i]``,
    and only if the parents differ by more than ``eps`` and ``xl[i] < xu[i]``), with
    ``y1 = min(a, b)``, ``y2 = max(a, b)``, one uniform ``u`` and ``η = eta[i]``::

        β  = 1 + 2·(y1 − xl)/(y2 − y1)        (for the lower child; xu − y2 for the upper)
        α  = 2 − β^−(η+1)
        βq = (u·α)^(1/(η+1))                  if u ≤ 1/α
             (1/(2 − u·α))^(1/(η+1))          otherwise
        c1 = ½·((y1 + y2) − βq·(y2 − y1)),   c2 = ½·((y1 + y2) + βq·(y2 − y1))

    (Deb's NSGA-II C code ``realcross``; pymoo ``cross_sbx``). Child ``a`` takes the child on
    parent ``a``'s side and child ``b`` the other, and the two are exchanged with probability
    ``prob_exch[i]``; at the default 0.5 this is the random assignment of Deb's code. Children
    are clipped to the bounds. A large η keeps children near the parents, a small η spreads them.

    Parameters
    ----------
    parents_a, parents_b : array_like, shape (n, n_var)
        The first and second parent of each of ``n`` matings, within ``[xl, xu]``.
    xl, xu : array_like, shape (n_var,)
        Lower and upper bounds, ``xl <= xu``.
    eta : float or array_like, shape () or (n_var,)
        Distribution index, finite and ``>= 0``, scalar or one per variable.
    prob_var : float or array_like, shape () or (n_var,)
        Probability of crossing each variable, in [0, 1] (default 0.5, as Deb and pymoo).
    prob_exch : float or array_like, shape () or (n_var,)
        Probability of exchanging the two children in a crossed variable, in [0, 1].
    rng : numpy.random.Generator
        The only source of randomness (required).
    eps : float
        Parents closer than this in a variable are copied unchanged in it.

    Returns
    -------
    children_a, children_b : numpy.ndarray, shape (n, n_var)

    Raises
    ------
    ValueError
        Bad shapes, values outside the allowed ranges, parents outside the bounds, or no
        generator.

    Notes
    -----
    Random numbers are drawn in pymoo's order: ``rng.random((n, n_var))`` for the crossover
    mask, then one uniform per crossed entry for βq, then one per crossed entry for the
    exchange. With a scalar η and ``parents_a <= parents_b`` the result equals pymoo 0.6.2's
    ``cross_sbx`` bit for bit; in general the two are equal in distribution.
    """
    rng = _check_rng(rng)
    a = _as_float_array(parents_a, "parents_a")
    if a.ndim != 2:
        raise ValueError(f"parents_a must have shape (n, n_var), got shape {a.shape}")
    n, n_var = a.shape
    lo, hi = check_bounds(xl, xu, n_var)
    a = _population(a, "parents_a", lo, hi)
    b = _population(parents_b, "parents_b", lo, hi)
    if b.shape != a.shape:
        raise ValueError(f"parents_b must have the shape of parents_a {a.shape}, got shape {b.shape}")
    eta_v = per_variable(eta, n_var, "eta")
    pv = per_variable(prob_var, n_var, "prob_var", high=1.0)
    pe = per_variable(prob_exch, n_var, "prob_exch", high=1.0)
    if not (isinstance(eps, _RealNumber) and np.isfinite(eps) and eps >= 0):
        raise ValueError(f"eps must be a finite number >= 0, got {eps!r}")

    out_a, out_b, _ = _sbx_kernel(a, b, lo, hi, np.broadcast_to(eta_v, (n, n_var)), pv, pe, rng, eps)
    return out_a, out_b


def _sbx_kernel(a, b, lo, hi, eta, pv, pe, rng, eps):
    """Bounded SBX on validated arrays; ``eta`` has shape (n, n_var) (one per mating and gene).

    Draws, in this order: the crossover mask ``rng.random((n, n_var))``, one uniform per crossed
    entry for beta_q, one per crossed entry for the exchange. Returns the two children arrays
    (clipped to the bounds) and the boolean mask of the crossed entries.
    """
    n, n_var = a.shape
    cross = rng.random((n, n_var)) < pv[None, :]
    cross &= ~(np.abs(a - b) <= eps)
    cross[:, lo == hi] = False

    p1, p2 = a[cross], b[cross]
    a_low = p1 < p2
    y1 = np.where(a_low, p1, p2)
    y2 = np.where(a_low, p2, p1)
    cols = np.nonzero(cross)[1]
    _xl, _xu, _eta = lo[cols], hi[cols], eta[cross]

    u = rng.random(len(cols))
    delta = y2 - y1
    inv = 1.0 / (_eta + 1.0)

    def beta_q(beta: np.ndarray) -> np.ndarray:
        alpha = 2.0 - np.power(beta, -(_eta + 1.0))
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            inner = np.power(u * alpha, inv)
            outer = np.power(1.0 / (2.0 - u * alpha), inv)
        return np.where(u <= 1.0 / alpha, inner, outer)

    c_low = 0.5 * ((y1 + y2) - beta_q(1.0 + 2.0 * (y1 - _xl) / delta) * delta)
    c_high = 0.5 * ((y1 + y2) + beta_q(1.0 + 2.0 * (_xu - y2) / delta) * delta)

    # the child on each parent's side, then exchange with probability prob_exch
    near_a = np.where(a_low, c_low, c_high)
    near_b = np.where(a_low, c_high, c_low)
    swap = rng.random(len(cols)) < pe[cols]
    child_a = np.where(swap, near_b, near_a)
    child_b = np.where(swap, near_a, near_b)

    out_a, out_b = a.copy(), b.copy()
    out_a[cross] = child_a
    out_b[cross] = child_b
    np.clip(out_a, lo, hi, out=out_a)
    np.clip(out_b, lo, hi, out=out_b)
    return out_a, out_b, cross


def polynomial_mutation(
    X: ArrayLike,
    xl: ArrayLike,
    xu: ArrayLike,
    eta: ArrayLike,
    prob_var: ArrayLike,
    rng: np.random.Generator | None = None,
    *,
    at_least_once: bool = False,
) -> np.ndarray:
    """Bounded polynomial mutation with per-variable distribution index.

    Each variable ``i`` of each row is mutated with probability ``prob_var[i]``; with
    ``δ1 = (x − xl)/(xu − xl)``, ``δ2 = (xu − x)/(xu − xl)``, a uniform ``u`` and ``η = eta[i]``::

        δq = (2u + (1 − 2u)(1 − δ1)^(η+1))^(1/(η+1)) − 1                 if u ≤ 0.5
             1 − (2(1 − u) + 2(u − 0.5)(1 − δ2)^(η+1))^(1/(η+1))         otherwise
        x' = clip(x + δq·(xu − xl), xl, xu)

    (Deb & Goyal 1996; Deb's NSGA-II C code ``real_mutate_ind``; pymoo ``mut_pm``.)

    Parameters
    ----------
    X : array_like, shape (n, n_var)
        Individuals, within ``[xl, xu]``.
    xl, xu : array_like, shape (n_var,)
        Bounds, ``xl <= xu``; variables with ``xl == xu`` are never mutated.
    eta : float or array_like, shape () or (n_var,)
        Distribution index, finite and ``>= 0``.
    prob_var : float or array_like, shape () or (n_var,)
        Per-variable mutation probability in [0, 1] (NSGA-II: ``1/n_var``).
    rng : numpy.random.Generator
        The only source of randomness (required).
    at_least_once : bool
        Mutate one random variable of every row that would otherwise stay unchanged.

    Returns
    -------
    numpy.ndarray, shape (n, n_var)
        A new array; ``X`` is not modified.

    Raises
    ------
    ValueError
        Bad shapes or values, rows outside the bounds, or no generator.

    Notes
    -----
    Draws ``rng.random((n, n_var))`` for the mask (then ``rng.integers(n_var)`` per empty row
    when ``at_least_once``), then one uniform per mutated entry, as pymoo 0.6.2's ``mut_pm``;
    with a scalar η the results are identical to it.
    """
    rng = _check_rng(rng)
    arr = _as_float_array(X, "X")
    if arr.ndim != 2:
        raise ValueError(f"X must have shape (n, n_var), got shape {arr.shape}")
    n, n_var = arr.shape
    lo, hi = check_bounds(xl, xu, n_var)
    arr = _population(arr, "X", lo, hi)
    eta_v = per_variable(eta, n_var, "eta")
    pv = per_variable(prob_var, n_var, "prob_var", high=1.0)
    if not isinstance(at_least_once, bool | np.bool_):
        raise ValueError(f"at_least_once must be a bool, got {at_least_once!r}")

    mut = rng.random((n, n_var)) < pv[None, :]
    if at_least_once and n_var > 0:
        for k in np.flatnonzero(~np.any(mut, axis=1)):
            mut[k, rng.integers(n_var)] = True
    mut[:, lo == hi] = False

    cols = np.nonzero(mut)[1]
    x = arr[mut]
    _xl, _xu, _eta = lo[cols], hi[cols], eta_v[cols]
    span = _xu - _xl
    delta1 = (x - _xl) / span
    delta2 = (_xu - x) / span
    mut_pow = 1.0 / (_eta + 1.0)

    u = rng.random(x.shape)
    with np.errstate(invalid="ignore"):
        val_lo = 2.0 * u + (1.0 - 2.0 * u) * np.power(1.0 - delta1, _eta + 1.0)
        d_lo = np.power(val_lo, mut_pow) - 1.0
        val_hi = 2.0 * (1.0 - u) + 2.0 * (u - 0.5) * np.power(1.0 - delta2, _eta + 1.0)
        d_hi = 1.0 - np.power(val_hi, mut_pow)
    deltaq = np.where(u <= 0.5, d_lo, d_hi)

    y = np.clip(x + deltaq * span, _xl, _xu)
    out = arr.copy()
    out[mut] = y
    return out


# ---------------------------------------------------------------------------------------------
# pymoo operator classes
# ---------------------------------------------------------------------------------------------


def _problem_bounds(problem) -> tuple[np.ndarray, np.ndarray]:
    if problem.xl is None or problem.xu is None:
        raise ValueError(f"{type(problem).__name__} has no bounds (xl/xu); bounded SBX/PM need both")
    return np.asarray(problem.xl, dtype=float), np.asarray(problem.xu, dtype=float)


def _probability(value: Any, name: str) -> float:
    return check_real(value, name, 0.0, 1.0)


class VectorSBX(Crossover):
    """pymoo crossover running :func:`sbx` with scalar or per-variable settings.

    Parameters
    ----------
    eta : float or array_like, shape () or (n_var,)
        Distribution index, finite and ``>= 0``.
    prob : float
        Probability that a mating is crossed at all (NSGA-II ``p_c``, default 0.9); uncrossed
        matings copy the parents (pymoo's :class:`~pymoo.core.crossover.Crossover`).
    prob_var : float or array_like, shape () or (n_var,)
        Per-variable crossover probability (default 0.5).
    prob_exch : float or array_like, shape () or (n_var,)
        Per-variable probability of exchanging the children (default 0.5).
    n_offsprings : {2, 1}
        Children per mating; with 1 one of the two is kept at random (as pymoo).
    **kwargs
        Passed to :class:`pymoo.core.crossover.Crossover` (e.g. ``repair``).

    Notes
    -----
    The values are validated here; their length against ``n_var`` when the operator is used
    (or earlier with :meth:`check`). Randomness comes only from the ``random_state`` pymoo passes
    to :meth:`do` (the algorithm's seeded generator).
    """

    def __init__(
        self,
        eta: ArrayLike,
        *,
        prob: float = 0.9,
        prob_var: ArrayLike = 0.5,
        prob_exch: ArrayLike = 0.5,
        n_offsprings: int = 2,
        **kwargs,
    ) -> None:
        if n_offsprings not in (1, 2) or isinstance(n_offsprings, bool):
            raise ValueError(f"n_offsprings must be 1 or 2, got {n_offsprings!r}")
        super().__init__(2, n_offsprings, prob=_probability(prob, "prob"), **kwargs)
        self.eta = _param(eta, "eta", 0.0, None)
        self.prob_var = _param(prob_var, "prob_var", 0.0, 1.0)
        self.prob_exch = _param(prob_exch, "prob_exch", 0.0, 1.0)

    def check(self, n_var: int) -> dict[str, np.ndarray]:
        """Validate the settings for ``n_var`` variables; return them broadcast to ``(n_var,)``."""
        return {
            "eta": per_variable(self.eta, n_var, "eta (SBX)"),
            "prob_var": per_variable(self.prob_var, n_var, "prob_var (SBX)", high=1.0),
            "prob_exch": per_variable(self.prob_exch, n_var, "prob_exch (SBX)", high=1.0),
        }

    def _do(self, problem, X, *args, random_state=None, **kwargs):
        """Cross ``X`` of shape (2, n_matings, n_var); returns shape (n_offsprings, n_matings, n_var)."""
        if random_state is None:
            raise ValueError("VectorSBX needs the random_state (numpy Generator) passed by pymoo")
        _, n_matings, n_var = X.shape
        s = self.check(n_var)
        xl, xu = _problem_bounds(problem)
        ca, cb = sbx(X[0], X[1], xl, xu, s["eta"], s["prob_var"], s["prob_exch"], random_state)
        Q = np.stack([ca, cb])
        if self.n_offsprings == 1:
            pick = random_state.random(size=n_matings) < 0.5
            Q[0, pick] = Q[1, pick]
            Q = Q[[0]]
        return Q


class VectorPM(Mutation):
    """pymoo mutation running :func:`polynomial_mutation` with per-variable settings.

    Parameters
    ----------
    eta : float or array_like, shape () or (n_var,)
        Distribution index, finite and ``>= 0``.
    prob : float
        Probability that an individual is considered for mutation at all (default 1.0, as in
        Deb's NSGA-II; pymoo's PM uses 0.9).
    prob_var : float, array_like of shape (n_var,), or None
        Per-variable mutation probability; None gives ``1/n_var`` (NSGA-II ``p_m``).
    at_least_once : bool
        Force one mutated variable per individual.
    **kwargs
        Passed to :class:`pymoo.core.mutation.Mutation`.
    """

    def __init__(
        self,
        eta: ArrayLike,
        *,
        prob: float = 1.0,
        prob_var: ArrayLike | None = None,
        at_least_once: bool = False,
        **kwargs,
    ) -> None:
        super().__init__(prob=_probability(prob, "prob"), prob_var=None, **kwargs)
        if not isinstance(at_least_once, bool):
            raise ValueError(f"at_least_once must be a bool, got {at_least_once!r}")
        self.eta = _param(eta, "eta", 0.0, None)
        self.prob_var = None if prob_var is None else _param(prob_var, "prob_var", 0.0, 1.0)
        self.at_least_once = at_least_once

    def check(self, n_var: int) -> dict[str, np.ndarray]:
        """Validate the settings for ``n_var`` variables; return them broadcast to ``(n_var,)``."""
        check_int(n_var, "n_var", 1)
        pv = 1.0 / n_var if self.prob_var is None else self.prob_var
        return {
            "eta": per_variable(self.eta, n_var, "eta (PM)"),
            "prob_var": per_variable(pv, n_var, "prob_var (PM)", high=1.0),
        }

    def _do(self, problem, X, *args, random_state=None, **kwargs):
        """Mutate ``X`` of shape (n, n_var); returns a new array of the same shape."""
        if random_state is None:
            raise ValueError("VectorPM needs the random_state (numpy Generator) passed by pymoo")
        X = np.asarray(X, dtype=float)
        s = self.check(X.shape[1])
        xl, xu = _problem_bounds(problem)
        return polynomial_mutation(
            X, xl, xu, s["eta"], s["prob_var"], random_state, at_least_once=self.at_least_once
        )
