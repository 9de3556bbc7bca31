"""MARS basis functions: evaluation, names and the order earth prints them in.

A MARS model is described, as in R's ``earth``, by two matrices with one row per term and one
column per input:

- ``dirs`` (int): 0 the input is not in the term, 1 the factor is the hinge ``h(x - cut)``,
  -1 the factor is the hinge ``h(cut - x)``, 2 the input enters linearly (the factor is ``x``);
- ``cuts`` (float): the knot of each hinge factor (ignored where ``dirs`` is 0 or 2).

Row 0 is the intercept (all ``dirs`` zero). ``h(u) = max(0, u)``. A term is the product of its
factors. These functions are pure and shared by the forward pass, pruning and prediction.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "BasisEvaluator",
    "basis_matrix",
    "default_feature_names",
    "earth_term_order",
    "term_degree",
    "term_factors",
    "term_name",
]


class BasisEvaluator:
    """The basis functions of fixed terms ``dirs``/``cuts``, prepared once, evaluated on any ``X``.

    The factors of all terms are evaluated together (one array operation per step, not one per
    term and input), which makes a call on a single row about ten times faster than a loop over
    the terms. The values are bit-identical to that loop: each term's factors are multiplied
    into ``1.0`` in input order, exactly as before, and every hinge is ``dir * (x - cut)``
    clipped at zero with ``np.where(t > 0, t, 0)``.

    Parameters
    ----------
    dirs : ndarray of int, shape (n_terms, n_features)
        Factor directions (0, 1, -1 or 2), see the module docstring.
    cuts : ndarray, shape (n_terms, n_features)
        Knots (only read where ``dirs`` is 1 or -1).

    Attributes
    ----------
    dirs, cuts : ndarray, shape (n_terms, n_features)
        The arrays given (not copied; the prepared factors are computed from their values at
        construction, so changing them in place afterwards is not seen).
    n_terms, n_features : int

    Raises
    ------
    ValueError
        If ``dirs`` and ``cuts`` are not 2-D arrays of the same shape, or ``dirs`` holds a value
        other than 0, 1, -1 and 2.
    """

    #: Rows evaluated per block are chosen so a block's temporaries stay near this many floats
    #: (small arrays stay in cache and avoid a slow large-allocation path).
    BLOCK_ELEMENTS = 16384

    def __init__(self, dirs: np.ndarray, cuts: np.ndarray) -> None:
        d_arr, c_arr = np.asarray(dirs), np.asarray(cuts)
        if d_arr.ndim != 2 or c_arr.shape != d_arr.shape:
            raise ValueError(
                f"dirs and cuts must be 2-D arrays of the same shape (n_terms, n_features); "
                f"got dirs {d_arr.shape} and cuts {c_arr.shape}"
            )
        self.dirs, self.cuts = dirs, cuts
        self.n_terms, self.n_features = (int(v) for v in d_arr.shape)
        term, inp = np.nonzero(d_arr)  # row-major: by term, and within a term by input
        d = d_arr[term, inp]
        if not np.all((d == 1) | (d == -1) | (d == 2)):
            raise ValueError("dirs must hold only 0, 1, -1 and 2 (see hexaload.surrogate._mars_basis)")
        d = d.astype(int)
        linear = d == 2
        self._inputs = inp
        self._sign = np.where(linear, 1.0, d.astype(float))[:, None]
        self._knots = np.where(linear, 0.0, c_arr[term, inp].astype(float))[:, None]
        self._linear = np.flatnonzero(linear)
        # rank of each factor within its term: the r-th factors of all terms are multiplied in
        # together, r = 0, 1, ..., so each term gets its factors in input order
        if term.size:
            first = np.flatnonzero(np.r_[True, term[1:] != term[:-1]])
            rank = np.arange(term.size) - np.repeat(first, np.diff(np.r_[first, term.size]))
        else:
            rank = np.zeros(0, dtype=int)
        self._ranks = [(term[rank == r], np.flatnonzero(rank == r)) for r in range(int(rank.max(initial=-1)) + 1)]
        self._block_rows = max(64, self.BLOCK_ELEMENTS // max(1, term.size, self.n_terms))

    def _block(self, XT: np.ndarray) -> np.ndarray:
        """Basis of a block of rows, transposed: ``XT`` shape (n_features, m) → (n_terms, m)."""
        xf = XT[self._inputs]  # (n_factors, m): the input of each factor
        t = xf - self._knots
        t *= self._sign
        v = np.where(t > 0.0, t, 0.0)
        if self._linear.size:
            v[self._linear] = xf[self._linear]
        bx = np.ones((self.n_terms, XT.shape[1]))
        for terms, factors in self._ranks:
            bx[terms] *= v[factors]
        return bx

    def __call__(self, X: np.ndarray) -> np.ndarray:
        """Evaluate the basis functions on ``X``.

        Parameters
        ----------
        X : ndarray, shape (n_samples, n_features)
            Inputs.

        Returns
        -------
        bx : ndarray, shape (n_samples, n_terms)
            C-contiguous; ``bx[:, k]`` is term ``k`` evaluated at every row of ``X``.

        Raises
        ------
        ValueError
            If ``X`` is not 2-D with ``n_features`` columns.
        """
        X = np.asarray(X)
        if X.ndim != 2 or X.shape[1] != self.n_features:
            raise ValueError(f"X must be a 2-D array with {self.n_features} columns; got shape {X.shape}")
        n, step = X.shape[0], self._block_rows
        if n <= step:
            return np.ascontiguousarray(self._block(X.T).T)
        bx = np.empty((n, self.n_terms))
        for s in range(0, n, step):
            bx[s : s + step] = self._block(X[s : s + step].T).T
        return bx


def basis_matrix(X: np.ndarray, dirs: np.ndarray, cuts: np.ndarray) -> np.ndarray:
    """Evaluate the basis functions of the terms ``dirs``/``cuts`` on ``X``.

    Parameters
    ----------
    X : ndarray, shape (n_samples, n_features)
        Inputs.
    dirs : ndarray of int, shape (n_terms, n_features)
        Factor directions (0, 1, -1 or 2), see the module docstring.
    cuts : ndarray, shape (n_terms, n_features)
        Knots.

    Returns
    -------
    bx : ndarray, shape (n_samples, n_terms)
        ``bx[:, k]`` is term ``k`` evaluated at every row of ``X`` (C-contiguous).

    Raises
    ------
    ValueError
        As :class:`BasisEvaluator`, or if ``X`` does not have ``n_features`` columns.

    Notes
    -----
    ``BasisEvaluator(dirs, cuts)(X)``; to evaluate the same terms many times, keep the
    :class:`BasisEvaluator` (``MARS.basis`` does). A hinge is evaluated as ``dir * (x - cut)``
    clipped at zero, exactly as earth's ``get.bx``; in IEEE arithmetic ``-(x - cut) == cut - x``,
    so the values equal the columns the forward pass built. The factors of a term are multiplied
    in input order starting from 1.0, so the values are bit-identical to the term-by-term loop
    this function used before it was vectorised.
    """
    return BasisEvaluator(dirs, cuts)(X)


def term_degree(dirs_row: np.ndarray) -> int:
    """Number of factors (interaction degree) of one term; 0 for the intercept."""
    return int(np.count_nonzero(dirs_row))


def term_factors(dirs_row: np.ndarray, cuts_row: np.ndarray) -> tuple[tuple[int, int, float], ...]:
    """The factors of one term as ``(input index, direction, knot)`` in input order.

    Linear factors (direction 2) carry the knot ``nan`` (they have none).
    """
    out = []
    for j in np.flatnonzero(dirs_row):
        d = int(dirs_row[j])
        out.append((int(j), d, float("nan") if d == 2 else float(cuts_row[j])))
    return tuple(out)


def default_feature_names(n_features: int) -> list[str]:
    """Earth's names for unnamed inputs: ``x1 .. xp``."""
    return [f"x{j + 1}" for j in range(n_features)]


def term_name(dirs_row: np.ndarray, cuts_row: np.ndarray, names: list[str]) -> str:
    """Name of a term as earth prints it, e.g. ``h(x3-0.412)*h(0.7-x5)`` or ``(Intercept)``.

    Factors are joined by ``*`` in input order; knots use C's ``%g`` (earth's default with
    ``options(digits=7)``). Earth's special case that prints ``h(x-0)`` as ``x`` for small
    non-negative integer inputs is not reproduced (it needs the training data).
    """
    parts = []
    for j in np.flatnonzero(dirs_row):
        d = int(dirs_row[j])
        if d == 2:
            parts.append(names[j])
        elif d == -1:
            parts.append("h(%g-%s)" % (cuts_row[j], names[j]))
        else:
            parts.append("h(%s-%g)" % (names[j], cuts_row[j]))
    return "*".join(parts) if parts else "(Intercept)"


def earth_term_order(dirs: np.ndarray, cuts: np.ndarray) -> np.ndarray:
    """Display order of terms used by earth's ``summary`` (``decomp="anova"``).

    Sorts by degree, then linear factors first, then the inputs used (first, second, third),
    then the knot of the first factor, then ``h(cut-x)`` before ``h(x-cut)``; ties keep their
    order (R's ``order`` is stable).

    Parameters
    ----------
    dirs, cuts : ndarray, shape (n_terms, n_features)

    Returns
    -------
    order : ndarray of int, shape (n_terms,)
    """
    keys = []
    for k in range(dirs.shape[0]):
        used = np.flatnonzero(dirs[k])
        if used.size == 0:
            keys.append((0, 0.0, 0.0, 0.0, 0.0, k))
            continue
        key_x = 1e6 * (used[0] + 1)
        if used.size > 1:
            key_x += 1000 * (used[1] + 1)
            if used.size > 2:
                key_x += used[2] + 1
        keys.append(
            (
                used.size,
                -float(np.sum(dirs[k] == 2)),
                key_x,
                float(cuts[k, used[0]]),
                float(dirs[k, used[0]] == 1),
                k,
            )
        )
    return np.array([key[-1] for key in sorted(keys)], dtype=int)
