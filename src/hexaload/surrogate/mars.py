"""MARS regression (Friedman 1991) with the semantics of R's ``earth`` 5.3.2.

:class:`MARS` is a scikit-learn style estimator written on numpy and scipy only. It reproduces
earth's forward pass (hinge pairs, interactions up to ``degree``, automatic minspan/endspan,
Fast MARS, earth's stopping rules), earth's ``pmethod="backward"`` pruning to the subset of
lowest GCV, earth's GCV (effective parameters ``C = M + penalty (M - 1) / 2``) and earth's
``evimp`` variable importance. See ``docs/mars.md`` for why we do not use an existing Python
package and for the agreement with earth.

Examples
--------
>>> import numpy as np
>>> from hexaload.surrogate import MARS
>>> rng = np.random.default_rng(0)
>>> X = rng.random((200, 3))
>>> y = np.maximum(0, X[:, 0] - 0.5) + X[:, 1]
>>> model = MARS(degree=2).fit(X, y)
>>> model.predict(X[:2]).shape
(2,)
"""

from __future__ import annotations

import contextlib
import json
import math
from numbers import Integral, Real
from pathlib import Path
from typing import Any

import numpy as np
from scipy.linalg import solve_triangular
from threadpoolctl import threadpool_limits

from hexaload.io import atomic_write_text
from hexaload.surrogate._mars_basis import (
    BasisEvaluator,
    default_feature_names,
    earth_term_order,
    term_degree,
    term_factors,
    term_name,
)
from hexaload.surrogate._mars_forward import (
    TERMINATION_MESSAGES,
    ForwardResult,
    ForwardSettings,
    forward_pass,
)
from hexaload.surrogate._mars_gcv import effective_parameters
from hexaload.surrogate._mars_importance import CRITERIA, evimp_raw, scale_importance
from hexaload.surrogate._mars_prune import backward_prune
from hexaload.validation import plain

__all__ = ["MARS", "NotFittedError"]

JSON_FORMAT = "hexaload.surrogate.MARS"
JSON_FORMAT_VERSION = 1
MIN_SAMPLES = 2  # earth: "the x matrix must have at least two rows"

_PARAM_NAMES = (
    "degree",
    "penalty",
    "nk",
    "thresh",
    "minspan",
    "endspan",
    "fast_k",
    "fast_beta",
    "newvar_penalty",
    "adjust_endspan",
    "auto_linpreds",
    "feature_names",
    "blas_threads",
)


class NotFittedError(ValueError, AttributeError):
    """Raised when a fitted attribute or ``predict`` is used before ``fit``."""


def _is_int(value: Any) -> bool:
    return isinstance(value, Integral) and not isinstance(value, bool)


def _is_real(value: Any) -> bool:
    return isinstance(value, Real) and not isinstance(value, bool) and math.isfinite(float(value))


def _check_matrix(X: Any, name: str) -> np.ndarray:
    """``X`` as a finite float array of shape (n, p), or a ValueError naming ``name``."""
    try:
        arr = np.asarray(X, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a numeric 2-D array of shape (n_samples, n_features); got {type(X).__name__} ({exc})") from None
    if arr.ndim != 2:
        raise ValueError(f"{name} must be a 2-D array of shape (n_samples, n_features); got an array with shape {arr.shape}")
    if arr.shape[1] == 0:
        raise ValueError(f"{name} must have at least one column (input); got shape {arr.shape}")
    bad = ~np.isfinite(arr)
    if bad.any():
        i, j = (int(v) for v in np.argwhere(bad)[0])
        kind = "NaN" if np.isnan(arr[i, j]) else "an infinite value"
        raise ValueError(
            f"{name} must contain only finite numbers; got {kind} at row {i}, column {j} "
            f"({int(bad.sum())} non-finite entries in all)"
        )
    return np.ascontiguousarray(arr)


def _check_vector(y: Any, n: int, name: str) -> np.ndarray:
    try:
        arr = np.asarray(y, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a numeric 1-D array of shape (n_samples,); got {type(y).__name__} ({exc})") from None
    if arr.ndim == 2 and arr.shape[1] == 1:
        arr = arr[:, 0]
    if arr.ndim != 1:
        raise ValueError(
            f"{name} must be a 1-D array of shape (n_samples,) (one response; multi-response "
            f"MARS is not supported); got an array with shape {arr.shape}"
        )
    if arr.shape[0] != n:
        raise ValueError(f"{name} must have one value per row of X ({n} rows); got {arr.shape[0]} values")
    bad = ~np.isfinite(arr)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        kind = "NaN" if np.isnan(arr[i]) else "an infinite value"
        raise ValueError(f"{name} must contain only finite numbers; got {kind} at index {i} ({int(bad.sum())} non-finite values in all)")
    return np.ascontiguousarray(arr)


def _check_names(names: Any, p: int, name: str) -> list[str]:
    if isinstance(names, str) or not hasattr(names, "__len__"):
        raise ValueError(f"{name} must be a sequence of {p} strings (one per input column); got {names!r}")
    names = list(names)
    if len(names) != p or not all(isinstance(s, str) and s for s in names):
        raise ValueError(f"{name} must be a sequence of {p} non-empty strings (one per input column); got {names!r}")
    if len(set(names)) != p:
        raise ValueError(f"{name} must not contain duplicates; got {names!r}")
    return names


def _differs(a: Any, b: Any) -> bool:
    try:
        return bool(a != b)
    except (TypeError, ValueError):  # e.g. arrays of names
        return True


def _plain(value: Any) -> Any:
    """A parameter value as plain JSON types (numpy scalars and sequences converted)."""
    if value is None or isinstance(value, (bool, np.bool_)):
        return None if value is None else bool(value)
    if isinstance(value, Integral):
        return int(value)
    if isinstance(value, Real):
        return float(value)
    if isinstance(value, str):
        return str(value)
    if hasattr(value, "__iter__"):
        return [_plain(v) for v in value]
    return value


def _encode_float(x: float) -> float | str:
    """Floats for JSON: finite values as numbers (repr precision), others as strings."""
    x = float(x)
    if math.isfinite(x):
        return x
    return "NaN" if math.isnan(x) else ("Infinity" if x > 0 else "-Infinity")


def _decode_float(x: Any) -> float:
    if isinstance(x, str):
        return {"NaN": math.nan, "Infinity": math.inf, "-Infinity": -math.inf}[x]
    return float(x)


class MARS:
    """Multivariate adaptive regression splines with earth's semantics.

    ``__init__`` only stores the parameters; they are checked by :meth:`fit`. Parameter names
    and defaults are earth's (``fast.k`` → ``fast_k`` etc.).

    Parameters
    ----------
    degree : int, default 1
        Maximum interaction degree (earth's default is 1; the hexaload study uses 2).
    penalty : float or None, default None
        GCV penalty per knot; None → 2 if ``degree == 1`` else 3. -1 means terms and knots are
        free (``C = 0``).
    nk : int or None, default None
        Maximum number of forward-pass terms including the intercept; None →
        ``min(200, max(20, 2 * n_features)) + 1``.
    thresh : float, default 0.001
        Forward stepping threshold: stop when a term pair raises RSq by less (the pair is
        discarded) or when RSq reaches ``1 - thresh``. 0 disables these rules.
    minspan : int or None, default None
        Minimum number of cases between knots. None or 0: automatic, Friedman's eq. 43 with
        alpha = 0.05 counted over the cases where the parent term is positive; negative: that
        many evenly spaced knots per input.
    endspan : int or None, default None
        Minimum number of cases below the first and above the last knot. None or 0:
        automatic, Friedman's eq. 45 (``int(3 - log2(0.05 / n_features))``), increased by
        ``round(adjust_endspan * endspan)`` for interaction terms.
    fast_k : int, default 20
        Fast MARS: parent terms searched per step (<= 0: all).
    fast_beta : float, default 1.0
        Fast MARS ageing coefficient (0: no ageing).
    newvar_penalty : float, default 0.0
        Penalty for adding an input not yet in the model (earth's ``newvar.penalty``).
    adjust_endspan : float, default 2.0
        earth's ``Adjust.endspan``.
    auto_linpreds : bool, default True
        earth's ``Auto.linpreds``: if no knot beats the input entering linearly, add the
        linear term ``parent * x``.
    feature_names : sequence of str or None, default None
        Input names used in term names; ``fit(..., feature_names=...)`` overrides them.
        None → ``x1, x2, ...``.
    blas_threads : int or None, default 1
        BLAS threads during ``fit`` (``threadpoolctl``); small fits are faster with one.
        None leaves the BLAS setting alone.

    Attributes
    ----------
    n_features_in_ : int
        Number of inputs.
    feature_names_ : list of str
        Input names.
    n_samples_ : int
        Number of training rows (the ``n`` of the GCV).
    coef_ : ndarray, shape (n_terms_,)
        Coefficients of the selected terms (``coef_[0]`` is the intercept).
    dirs_, cuts_ : ndarray, shape (n_terms_, n_features_in_)
        Directions and knots of the selected terms (see :mod:`._mars_basis`).
    terms_ : tuple of tuple
        Selected terms, each a tuple of factors ``(input index, direction, knot)``; direction
        1 is ``h(x - knot)``, -1 ``h(knot - x)``, 2 linear (knot nan); ``()`` is the intercept.
    term_names_ : list of str
        earth-style names, e.g. ``h(x3-0.412)*h(0.7-x5)``.
    n_terms_ : int
        Number of selected terms including the intercept.
    rss_, gcv_, rsq_, grsq_ : float
        RSS, GCV, R² and GCV-R² (``1 - GCV / GCV_null``) of the selected model on the training
        data, as earth's ``rss``, ``gcv``, ``rsq``, ``grsq``.
    effective_parameters_ : float
        ``C`` of the selected model.
    forward_dirs_, forward_cuts_ : ndarray, shape (n_forward_terms_, n_features_in_)
        All terms of the forward pass (after removing linearly dependent ones).
    n_forward_terms_ : int
    selected_terms_ : ndarray of int
        Rows of ``forward_dirs_`` selected by pruning.
    prune_terms_ : list of ndarray of int
        Pruning sequence: the forward-term indices of the best subset of each size.
    rss_per_subset_, gcv_per_subset_ : ndarray, shape (n_forward_terms_,)
        RSS and GCV of each subset size.
    termination_ : int
        earth's forward-pass termination code; ``termination_message_`` is its text.
    """

    def __init__(
        self,
        degree: int = 1,
        penalty: float | None = None,
        nk: int | None = None,
        thresh: float = 0.001,
        minspan: int | None = None,
        endspan: int | None = None,
        fast_k: int = 20,
        fast_beta: float = 1.0,
        newvar_penalty: float = 0.0,
        adjust_endspan: float = 2.0,
        auto_linpreds: bool = True,
        feature_names: list[str] | None = None,
        blas_threads: int | None = 1,
    ) -> None:
        self.degree = degree
        self.penalty = penalty
        self.nk = nk
        self.thresh = thresh
        self.minspan = minspan
        self.endspan = endspan
        self.fast_k = fast_k
        self.fast_beta = fast_beta
        self.newvar_penalty = newvar_penalty
        self.adjust_endspan = adjust_endspan
        self.auto_linpreds = auto_linpreds
        self.feature_names = feature_names
        self.blas_threads = blas_threads

    # ------------------------------------------------------------------ parameters
    def get_params(self, deep: bool = True) -> dict[str, Any]:
        """Constructor parameters (scikit-learn protocol)."""
        return {name: getattr(self, name) for name in _PARAM_NAMES}

    def set_params(self, **params: Any) -> MARS:
        """Set constructor parameters (scikit-learn protocol); returns self."""
        for key, value in params.items():
            if key not in _PARAM_NAMES:
                raise ValueError(f"set_params: unknown parameter {key!r}; allowed: {', '.join(_PARAM_NAMES)}")
            setattr(self, key, value)
        return self

    def __repr__(self) -> str:
        defaults = MARS().get_params()
        changed = [f"{k}={v!r}" for k, v in self.get_params().items() if _differs(v, defaults[k])]
        return f"MARS({', '.join(changed)})"

    def _settings(self, n: int, p: int) -> ForwardSettings:
        """Check the parameters against earth's limits and resolve the automatic ones."""
        def fail(name: str, allowed: str, value: Any) -> None:
            raise ValueError(f"MARS parameter {name} must be {allowed}; got {value!r}")

        if not _is_int(self.degree) or not 1 <= self.degree <= 10:
            fail("degree", "an integer from 1 to 10", self.degree)
        penalty = self.penalty
        if penalty is None:
            penalty = 3.0 if self.degree > 1 else 2.0
        elif not _is_real(penalty) or not (penalty == -1 or 0 <= penalty <= 1000):
            fail("penalty", "None, -1 or a number from 0 to 1000", penalty)
        nk = self.nk
        if nk is None:
            nk = min(200, max(20, 2 * p)) + 1
        elif not _is_int(nk) or not 1 <= nk <= 1000:
            fail("nk", "None or an integer from 1 to 1000", nk)
        if not _is_real(self.thresh) or not 0 <= self.thresh < 1:
            fail("thresh", "a number with 0 <= thresh < 1", self.thresh)
        minspan = 0 if self.minspan is None else self.minspan
        if not _is_int(minspan) or minspan > n:
            fail("minspan", f"None, 0 (automatic), a negative number of knots or an integer up to the number of rows ({n})", self.minspan)
        endspan = 0 if self.endspan is None else self.endspan
        if not _is_int(endspan) or not 0 <= endspan <= n:
            fail("endspan", f"None, 0 (automatic) or an integer from 1 to the number of rows ({n})", self.endspan)
        if not _is_int(self.fast_k):
            fail("fast_k", "an integer (<= 0 searches all parents)", self.fast_k)
        if not _is_real(self.fast_beta) or not 0 <= self.fast_beta <= 1000:
            fail("fast_beta", "a number from 0 to 1000", self.fast_beta)
        if not _is_real(self.newvar_penalty) or not 0 <= self.newvar_penalty <= 100:
            fail("newvar_penalty", "a number from 0 to 100", self.newvar_penalty)
        if not _is_real(self.adjust_endspan) or not 0 <= self.adjust_endspan <= 10:
            fail("adjust_endspan", "a number from 0 to 10", self.adjust_endspan)
        if not isinstance(self.auto_linpreds, (bool, np.bool_)):
            fail("auto_linpreds", "True or False", self.auto_linpreds)
        if self.blas_threads is not None and (not _is_int(self.blas_threads) or self.blas_threads < 1):
            fail("blas_threads", "None or a positive integer", self.blas_threads)
        return ForwardSettings(
            degree=int(self.degree),
            penalty=float(penalty),
            nk=int(nk),
            thresh=float(self.thresh),
            minspan=int(minspan),
            endspan=int(endspan),
            fast_k=int(self.fast_k),
            fast_beta=float(self.fast_beta),
            newvar_penalty=float(self.newvar_penalty),
            adjust_endspan=float(self.adjust_endspan),
            auto_linpreds=bool(self.auto_linpreds),
        )

    # ------------------------------------------------------------------ fitting
    def fit(self, X: Any, y: Any, feature_names: list[str] | None = None) -> MARS:
        """Fit the forward pass and the backward pruning.

        Parameters
        ----------
        X : array_like, shape (n_samples, n_features)
            Finite inputs, at least 2 rows.
        y : array_like, shape (n_samples,)
            Finite response.
        feature_names : sequence of str, optional
            Input names (overrides the ``feature_names`` parameter; without either, the string
            column names of a DataFrame ``X`` are used, else ``x1, x2, ...``).

        Returns
        -------
        self
        """
        columns = getattr(X, "columns", None)  # a DataFrame's column names, if any
        X = _check_matrix(X, "X")
        n, p = X.shape
        if n < MIN_SAMPLES:
            raise ValueError(f"X must have at least {MIN_SAMPLES} rows (samples) to fit MARS; got {n}")
        y = _check_vector(y, n, "y")
        settings = self._settings(n, p)
        names = feature_names if feature_names is not None else self.feature_names
        if names is None and columns is not None and all(isinstance(c, str) for c in columns):
            names = list(columns)
        names = default_feature_names(p) if names is None else _check_names(names, p, "feature_names")

        limiter = threadpool_limits(limits=self.blas_threads) if self.blas_threads is not None else contextlib.nullcontext()
        with limiter:
            if np.ptp(y) == 0:
                fwd = ForwardResult(np.zeros((1, p), dtype=int), np.zeros((1, p)), np.ones((n, 1)), termination=8)
            else:
                fwd = forward_pass(X, y, settings)
            pruning = backward_prune(fwd.bx, y, settings.penalty)
            coef = _least_squares(fwd.bx[:, pruning.selected], y)

        rss_per_subset = pruning.rss_per_subset.copy()
        gcv_per_subset = pruning.gcv_per_subset.copy()
        rss_per_subset[rss_per_subset < 1e-10] = 0.0  # as earth.fit
        gcv_per_subset[gcv_per_subset < 1e-10] = 0.0
        self._set_fitted(
            n_samples=n,
            feature_names=names,
            penalty=settings.penalty,
            forward_dirs=fwd.dirs,
            forward_cuts=fwd.cuts,
            selected=pruning.selected,
            coef=coef,
            prune_terms=pruning.prune_terms,
            rss_per_subset=rss_per_subset,
            gcv_per_subset=gcv_per_subset,
            termination=fwd.termination,
            nk=settings.nk,
            thresh=settings.thresh,
        )
        return self

    def _set_fitted(self, *, n_samples, feature_names, penalty, forward_dirs, forward_cuts, selected, coef,
                    prune_terms, rss_per_subset, gcv_per_subset, termination, nk, thresh) -> None:  # fmt: skip
        """Set every fitted attribute from the stored quantities (used by fit and from_json)."""
        self.n_samples_ = int(n_samples)
        self.n_features_in_ = int(forward_dirs.shape[1])
        self.feature_names_ = list(feature_names)
        self.penalty_ = float(penalty)
        self.nk_ = int(nk)
        self.thresh_ = float(thresh)
        self.forward_dirs_ = np.asarray(forward_dirs, dtype=int)
        self.forward_cuts_ = np.asarray(forward_cuts, dtype=float)
        self.n_forward_terms_ = int(self.forward_dirs_.shape[0])
        self.selected_terms_ = np.asarray(selected, dtype=int)
        self.coef_ = np.asarray(coef, dtype=float)
        self.prune_terms_ = [np.asarray(t, dtype=int) for t in prune_terms]
        self.rss_per_subset_ = np.asarray(rss_per_subset, dtype=float)
        self.gcv_per_subset_ = np.asarray(gcv_per_subset, dtype=float)
        self.termination_ = int(termination)
        self.dirs_ = self.forward_dirs_[self.selected_terms_]
        self.cuts_ = self.forward_cuts_[self.selected_terms_]
        self.n_terms_ = int(self.selected_terms_.size)
        self.terms_ = tuple(term_factors(d, c) for d, c in zip(self.dirs_, self.cuts_))
        self.term_names_ = [term_name(d, c, self.feature_names_) for d, c in zip(self.dirs_, self.cuts_)]
        k = self.n_terms_ - 1
        self.rss_ = float(self.rss_per_subset_[k])
        self.gcv_ = float(self.gcv_per_subset_[k])
        tss, gcv_null = float(self.rss_per_subset_[0]), float(self.gcv_per_subset_[0])
        self.rsq_ = 1.0 - self.rss_ / tss if tss > 0 else 1.0
        self.grsq_ = 1.0 - self.gcv_ / gcv_null if gcv_null > 0 else 1.0
        self.effective_parameters_ = float(effective_parameters(self.n_terms_, self.penalty_))
        self.termination_message_ = TERMINATION_MESSAGES[self.termination_].format(
            nk=self.nk_, nterms=self.n_forward_terms_, thresh=self.thresh_, max_rsq=1 - self.thresh_
        )

    def _check_fitted(self, what: str) -> None:
        if not hasattr(self, "coef_"):
            raise NotFittedError(f"{what} needs a fitted MARS model; call fit(X, y) first (or load a saved model)")

    # ------------------------------------------------------------------ prediction
    def basis(self, X: Any) -> np.ndarray:
        """Selected basis functions evaluated at ``X``.

        Parameters
        ----------
        X : array_like, shape (n_samples, n_features_in_)

        Returns
        -------
        ndarray, shape (n_samples, n_terms_)
        """
        self._check_fitted("basis")
        X = _check_matrix(X, "X")
        if X.shape[1] != self.n_features_in_:
            raise ValueError(
                f"X must have {self.n_features_in_} columns (the inputs this MARS was fitted on: "
                f"{', '.join(self.feature_names_)}); got {X.shape[1]}"
            )
        # the selected terms prepared once (BasisEvaluator, bit-identical to basis_matrix) and kept
        # while dirs_/cuts_ are the same arrays: predict is called row by row by MOEA/D
        evaluator = self.__dict__.get("_basis_evaluator")
        if evaluator is None or evaluator.dirs is not self.dirs_ or evaluator.cuts is not self.cuts_:
            evaluator = self._basis_evaluator = BasisEvaluator(self.dirs_, self.cuts_)
        return evaluator(X)

    def predict(self, X: Any) -> np.ndarray:
        """Predicted response.

        Parameters
        ----------
        X : array_like, shape (n_samples, n_features_in_)

        Returns
        -------
        ndarray, shape (n_samples,)
        """
        self._check_fitted("predict")
        return self.basis(X) @ self.coef_

    def score(self, X: Any, y: Any) -> float:
        """Coefficient of determination R² of the predictions on ``(X, y)``."""
        pred = self.predict(X)
        y = _check_vector(y, pred.shape[0], "y")
        ss_tot = float(np.sum((y - y.mean()) ** 2))
        ss_res = float(np.sum((y - pred) ** 2))
        return 1.0 - ss_res / ss_tot if ss_tot > 0 else float(ss_res == 0)

    # ------------------------------------------------------------------ importance
    def importance(self, criterion: str = "gcv", sqrt: bool = True) -> np.ndarray:
        """Variable importance per input, computed as earth's ``evimp``.

        Parameters
        ----------
        criterion : {"gcv", "rss", "nsubsets"}, default "gcv"
            ``nsubsets``: number of pruning subsets (up to the selected size) containing the
            input; ``gcv``/``rss``: summed GCV/RSS decreases of those subsets, scaled so the
            largest magnitude is 100 (negative totals stay negative).
        sqrt : bool, default True
            earth's ``sqrt.``: scale ``100 * sqrt(v / max)`` instead of ``100 * v / max``.

        Returns
        -------
        ndarray, shape (n_features_in_,)
            One value per input, in input order; 0 for inputs in no subset.
        """
        self._check_fitted("importance")
        if criterion not in CRITERIA:
            raise ValueError(f"importance criterion must be one of {', '.join(map(repr, CRITERIA))}; got {criterion!r}")
        raw = evimp_raw(self.forward_dirs_, self.prune_terms_, self.rss_per_subset_, self.gcv_per_subset_, self.n_terms_)
        if criterion == "nsubsets":
            return raw["nsubsets"]
        return scale_importance(raw[criterion], sqrt=bool(sqrt))

    def evimp(self, trim: bool = True, sqrt: bool = True) -> list[dict[str, Any]]:
        """earth's ``evimp`` table: one row per input, most important first.

        Rows are ordered by ``nsubsets`` then raw ``gcv`` (decreasing, stable). Each row has
        ``name``, ``index``, ``used`` (in the selected model), ``nsubsets``, ``gcv``, ``rss``.
        With ``trim`` the inputs in no subset are left out.
        """
        self._check_fitted("evimp")
        raw = evimp_raw(self.forward_dirs_, self.prune_terms_, self.rss_per_subset_, self.gcv_per_subset_, self.n_terms_)
        gcv_s, rss_s = scale_importance(raw["gcv"], sqrt), scale_importance(raw["rss"], sqrt)
        used = np.any(self.dirs_ != 0, axis=0)
        order = sorted(range(self.n_features_in_), key=lambda j: (-raw["nsubsets"][j], -raw["gcv"][j]))
        rows = [
            {"name": self.feature_names_[j], "index": j, "used": bool(used[j]), "nsubsets": int(raw["nsubsets"][j]),
             "gcv": float(gcv_s[j]), "rss": float(rss_s[j])}
            for j in order
        ]  # fmt: skip
        return [r for r in rows if r["nsubsets"] > 0] if trim else rows

    # ------------------------------------------------------------------ reporting
    def summary(self) -> str:
        """Model summary in the layout of earth's ``summary.earth``.

        Returns
        -------
        str
            Coefficients of the selected terms (earth's display order), the number of terms
            and inputs selected, the termination condition, the importance order, the terms per
            degree, and GCV, RSS, GRSq, RSq. Print it to show it.
        """
        self._check_fitted("summary")
        order = earth_term_order(self.dirs_, self.cuts_)
        names = [self.term_names_[k].replace("*", " * ") for k in order]  # earth's spaceout
        width = max(len(s) for s in names)
        lines = [" " * width + "  coefficients"]
        lines += [f"{s:<{width}}  {self.coef_[k]:>12.7g}" for s, k in zip(names, order)]
        n_used = int(np.count_nonzero(np.any(self.dirs_ != 0, axis=0)))
        lines.append("")
        lines.append(
            f"Selected {self.n_terms_} of {self.n_forward_terms_} terms, and {n_used} of {self.n_features_in_} predictors"
        )
        lines.append(f"Termination condition: {self.termination_message_}")
        rows = self.evimp(trim=False)
        imp = ", ".join(r["name"] if r["nsubsets"] > 0 else r["name"] + "-unused" for r in rows)
        lines.append(f"Importance: {imp}")
        degrees = [term_degree(d) for d in self.dirs_]
        per_degree = [degrees.count(k) for k in range(max(degrees) + 1)]
        tail = {1: " (intercept only model)", 2: " (additive model)"}.get(len(per_degree), "")
        lines.append("Number of terms at each degree of interaction: " + " ".join(map(str, per_degree)) + tail)
        lines.append(f"GCV {self.gcv_:.7g}    RSS {self.rss_:.7g}    GRSq {self.grsq_:.7g}    RSq {self.rsq_:.7g}")
        return "\n".join(lines)

    # ------------------------------------------------------------------ persistence
    def to_dict(self) -> dict[str, Any]:
        """JSON-ready description of the fitted model (see :meth:`to_json`)."""
        self._check_fitted("to_dict")
        params = {k: _plain(v) for k, v in self.get_params().items()}
        return {
            "format": JSON_FORMAT,
            "format_version": JSON_FORMAT_VERSION,
            "params": params,
            "n_samples": self.n_samples_,
            "n_features_in": self.n_features_in_,
            "feature_names": self.feature_names_,
            "penalty": self.penalty_,
            "nk": self.nk_,
            "thresh": self.thresh_,
            "termination": self.termination_,
            "forward_dirs": self.forward_dirs_.tolist(),
            "forward_cuts": [[_encode_float(v) for v in row] for row in self.forward_cuts_],
            "selected_terms": self.selected_terms_.tolist(),
            "coef": [_encode_float(v) for v in self.coef_],
            "prune_terms": [t.tolist() for t in self.prune_terms_],
            "rss_per_subset": [_encode_float(v) for v in self.rss_per_subset_],
            "gcv_per_subset": [_encode_float(v) for v in self.gcv_per_subset_],
            "term_names": self.term_names_,
            "summary": {"rss": self.rss_, "gcv": _encode_float(self.gcv_), "rsq": self.rsq_, "grsq": _encode_float(self.grsq_)},
        }

    def to_json(self, indent: int | None = 1) -> str:
        """The fitted model as JSON text.

        Floats are written with ``repr`` precision (shortest round-trip form), non-finite ones
        as the strings ``"Infinity"``, ``"-Infinity"``, ``"NaN"``, so :meth:`from_json` rebuilds
        a model whose predictions equal this one's bit for bit.
        """
        return json.dumps(self.to_dict(), indent=indent, allow_nan=False)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> MARS:
        """Rebuild a fitted model from :meth:`to_dict` output."""
        if not isinstance(data, dict) or data.get("format") != JSON_FORMAT:
            got = data.get("format") if isinstance(data, dict) else type(data).__name__
            raise ValueError(f"MARS JSON must be an object with format {JSON_FORMAT!r}; got format {got!r}")
        if data.get("format_version") != JSON_FORMAT_VERSION:
            raise ValueError(
                f"MARS JSON format_version must be {JSON_FORMAT_VERSION}; got {data.get('format_version')!r}"
            )
        try:
            model = cls(**data["params"])
            p = int(data["n_features_in"])
            dirs = np.asarray(data["forward_dirs"], dtype=int).reshape(-1, p)
            cuts = np.asarray([[_decode_float(v) for v in row] for row in data["forward_cuts"]], dtype=float).reshape(-1, p)
            model._set_fitted(
                n_samples=data["n_samples"],
                feature_names=data["feature_names"],
                penalty=data["penalty"],
                forward_dirs=dirs,
                forward_cuts=cuts,
                selected=data["selected_terms"],
                coef=[_decode_float(v) for v in data["coef"]],
                prune_terms=data["prune_terms"],
                rss_per_subset=[_decode_float(v) for v in data["rss_per_subset"]],
                gcv_per_subset=[_decode_float(v) for v in data["gcv_per_subset"]],
                termination=data["termination"],
                nk=data["nk"],
                thresh=data["thresh"],
            )
        except (KeyError, TypeError, ValueError, IndexError, OverflowError) as exc:
            raise ValueError(f"MARS JSON is incomplete or malformed: {type(exc).__name__}: {exc}") from None
        _check_loaded(model)
        return model

    @classmethod
    def from_json(cls, text: str) -> MARS:
        """Rebuild a fitted model from :meth:`to_json` text."""
        try:
            data = json.loads(text)
        except json.JSONDecodeError as exc:
            raise ValueError(f"MARS JSON text is not valid JSON: {exc}") from None
        except RecursionError:
            raise ValueError("MARS JSON text is not valid JSON: nested too deeply") from None
        return cls.from_dict(data)

    def save(self, path: str | Path) -> Path:
        """Write :meth:`to_json` to ``path`` atomically (``hexaload.io.atomic_write_text``)."""
        return atomic_write_text(path, self.to_json() + "\n")

    @classmethod
    def load(cls, path: str | Path) -> MARS:
        """Read a model written by :meth:`save`; every problem is a ValueError naming the file."""
        from hexaload.io.text import read_text

        text = read_text(path, what="MARS model")
        try:
            return cls.from_json(text)
        except ValueError as exc:
            raise ValueError(f"{path}: {exc}") from None


def _check_loaded(model: MARS) -> None:
    """Refuse a rebuilt model whose numbers cannot be a fitted MARS (ValueError)."""
    p = model.n_features_in_
    dirs, cuts = model.forward_dirs_, model.forward_cuts_
    if model.coef_.shape != (model.n_terms_,):
        raise ValueError(f"MARS JSON has {model.coef_.size} coefficients for {model.n_terms_} selected terms")
    if not np.all(np.isfinite(model.coef_)):
        bad = int(np.flatnonzero(~np.isfinite(model.coef_))[0])
        raise ValueError(f"MARS JSON: coefficient {bad} is {plain(model.coef_[bad])}; coefficients must be finite numbers")
    if not np.isin(dirs, (-1, 0, 1, 2)).all():
        bad = sorted(set(np.unique(dirs).tolist()) - {-1, 0, 1, 2})
        raise ValueError(f"MARS JSON: hinge directions must be -1, 0, 1 or 2 (linear); got {', '.join(map(str, bad))}")
    if dirs.shape[0] == 0 or np.any(dirs[0] != 0):
        raise ValueError("MARS JSON: the first forward term must be the intercept (all directions 0)")
    used = dirs != 0
    if not np.all(np.isfinite(cuts[used & (dirs != 2)])):
        raise ValueError("MARS JSON: every knot of a hinge must be a finite number")
    sel = model.selected_terms_
    if sel.size == 0 or sel.min() < 0 or sel.max() >= dirs.shape[0] or np.unique(sel).size != sel.size:
        raise ValueError(f"MARS JSON: selected_terms must be distinct indices of the {dirs.shape[0]} forward terms")
    if len(model.feature_names_) != p:
        raise ValueError(f"MARS JSON: {len(model.feature_names_)} feature names for {p} inputs")


def _least_squares(bx: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Least-squares coefficients of ``y`` on the full-rank columns of ``bx`` (QR, as ``lm.fit``)."""
    q, r = np.linalg.qr(bx)
    return solve_triangular(r, q.T @ y)
