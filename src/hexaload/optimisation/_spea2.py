"""SPEA2 environmental selection with an exact, fast archive truncation.

pymoo 0.6.2's :class:`~pymoo.algorithms.moo.spea2.SPEA2Survival` truncates an archive of too
many non-dominated solutions by removing one solution at a time: each time it sorts the full
distance matrix of the remaining solutions row by row and ``lexsort``-s the sorted rows (smallest
nearest-neighbour distance first, then the second nearest, ...; on a complete tie the solution
that comes first in the archive). That costs ``O(n² log n)`` per removal and dominates a SPEA2
run on the MARS surrogate (about 70 % of it at 200 × 100).

:class:`FastSPEA2Survival` computes everything else exactly as pymoo (it is a subclass and
:meth:`FastSPEA2Survival._do` is pymoo's code line for line) and replaces the truncation loop by
:func:`spea2_truncation`, which removes the same solutions in the same order:

* the lexicographic order of the sorted distance rows is decided by the nearest-neighbour
  distance first, so only the rows whose nearest distance equals the smallest one can be the
  next to go; their sorted rows are compared column by column (exact float comparisons, ties
  to the earliest archive position, as the stable ``lexsort``);
* after a removal the removed solution's column is set to ``+inf`` (every remaining row then
  carries the same number of trailing ``+inf``, which does not change their order), and only
  the rows whose nearest neighbour was the removed one have their nearest distance recomputed.

A removal then costs ``O(n)`` plus a sort of the few tied rows. Distance matrices holding NaN
(objectives that are NaN, or a normalisation that divides zero by zero) fall back to pymoo's
own loop, whose NaN ordering is kept that way.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from pymoo.algorithms.moo.nsga3 import HyperplaneNormalization
from pymoo.algorithms.moo.spea2 import SPEA2Survival
from pymoo.util.dominator import Dominator
from pymoo.util.misc import vectorized_cdist

__all__ = ["FastSPEA2Survival", "spea2_truncation", "spea2_truncation_reference"]


def spea2_truncation_reference(dists: np.ndarray, survivors: Sequence[int], n_survive: int) -> list[int]:
    """pymoo 0.6.2's archive truncation loop, verbatim (the reference of :func:`spea2_truncation`).

    Parameters
    ----------
    dists : ndarray, shape (n, n)
        Distances between the solutions (pymoo fills the diagonal with ``+inf``).
    survivors : sequence of int, length m
        Indices into ``dists`` of the archive, in archive order.
    n_survive : int
        Archive size to truncate to.

    Returns
    -------
    list of int, length ``min(m, n_survive)``
        The kept entries of ``survivors``, in archive order.
    """
    survivors = list(survivors)
    while len(survivors) > n_survive:
        D = dists[np.ix_(survivors, survivors)]
        i = np.lexsort(np.sort(D, axis=1).T[::-1])[0]
        survivors = [survivors[j] for j in range(len(survivors)) if j != i]
    return survivors


def _lexicographic_first(rows: np.ndarray) -> int:
    """Index of the lexicographically smallest row; the first such row on a complete tie.

    Parameters
    ----------
    rows : ndarray, shape (m, L)
        No NaN.

    Returns
    -------
    int
        The row ``np.lexsort(rows.T[::-1])[0]`` would give.
    """
    idx = np.arange(rows.shape[0])
    t = 0
    while idx.size > 1 and t < rows.shape[1]:
        differ = np.any(rows[:, t:] != rows[0, t:], axis=0)
        if not differ.any():
            break  # all remaining rows equal: the stable order keeps the first
        t += int(np.argmax(differ))
        col = rows[:, t]
        keep = col == col.min()
        idx, rows = idx[keep], rows[keep]
        t += 1
    return int(idx[0])


def spea2_truncation(dists: np.ndarray, survivors: Sequence[int], n_survive: int) -> list[int]:
    """SPEA2 archive truncation, identical to pymoo's loop but ``O(n)`` per removal.

    Parameters
    ----------
    dists : ndarray, shape (n, n)
        Distances between the solutions (row ``i`` is used for solution ``i``, as pymoo does;
        pymoo fills the diagonal with ``+inf``).
    survivors : sequence of int, length m
        Indices into ``dists`` of the archive, in archive order.
    n_survive : int
        Archive size to truncate to (>= 0).

    Returns
    -------
    list of int, length ``min(m, n_survive)``
        The kept entries of ``survivors``, in archive order: the same list as
        :func:`spea2_truncation_reference`.

    Raises
    ------
    ValueError
        If ``dists`` is not square, or ``n_survive`` is negative.
    """
    dists = np.asarray(dists)
    if dists.ndim != 2 or dists.shape[0] != dists.shape[1]:
        raise ValueError(f"dists must be a square matrix of shape (n, n), got shape {dists.shape}")
    if int(n_survive) < 0:
        raise ValueError(f"n_survive must be >= 0, got {n_survive!r}")
    survivors = list(survivors)
    m = len(survivors)
    if m <= n_survive:
        return survivors
    surv = np.asarray(survivors, dtype=np.intp)
    D = np.array(dists[np.ix_(surv, surv)], dtype=float)  # own copy: removed columns become +inf
    if np.isnan(D).any():
        return spea2_truncation_reference(dists, survivors, n_survive)
    nn = D.min(axis=1)  # each row's smallest distance to the archive (its first sorted entry)
    alive = np.ones(m, dtype=bool)
    for _ in range(m - int(n_survive)):
        pos = np.flatnonzero(alive)
        nn_alive = nn[pos]
        cand = pos[nn_alive == nn_alive.min()]
        if cand.size == 1:
            c = int(cand[0])
        else:
            c = int(cand[_lexicographic_first(np.sort(D[cand], axis=1))])
        alive[c] = False
        col = D[:, c].copy()
        D[:, c] = np.inf
        pos = pos[pos != c]
        hit = pos[col[pos] == nn[pos]]  # rows whose smallest distance may have been the removed one
        if hit.size:
            nn[hit] = D[hit].min(axis=1)
    return [survivors[j] for j in np.flatnonzero(alive)]


class FastSPEA2Survival(SPEA2Survival):
    """pymoo's SPEA2 survival with :func:`spea2_truncation` as the archive truncation.

    Same parameters, attributes (``normalize``, ``norm``) and results as
    :class:`pymoo.algorithms.moo.spea2.SPEA2Survival`: the same survivors in the same order, the
    same ``SPEA_F``/``SPEA_R``/``SPEA_D`` values, the same normalisation state, and (through
    pymoo's :meth:`~pymoo.core.survival.Survival.do`) the same feasibility-first handling of
    constrained problems.

    Parameters
    ----------
    normalize : bool
        Distances in objectives normalised by pymoo's hyperplane normalisation (ideal and
        nadir points tracked across calls) instead of raw objectives.
    filter_infeasible : bool
        Feasible solutions first, infeasible ones after by constraint violation.
    """

    def _do(self, problem, pop, *args, n_survive=None, **kwargs):
        # pymoo 0.6.2 SPEA2Survival._do, unchanged up to the truncation
        F = pop.get("F").astype(float, copy=False)
        M = Dominator().calc_domination_matrix(F)
        S = (M == 1).sum(axis=1)
        R = ((M == -1) * S).sum(axis=1)
        k = int(np.sqrt(len(pop)))
        if k >= len(pop):
            k = len(pop) - 1
        if self.normalize:
            if self.norm is None:
                self.norm = HyperplaneNormalization(F.shape[1])
            self.norm.update(F)
            ideal, nadir = self.norm.ideal_point, self.norm.nadir_point
            _F = (F - ideal) / (nadir - ideal)
            dists = vectorized_cdist(_F, _F, fill_diag_with_inf=True)
        else:
            dists = vectorized_cdist(F, F, fill_diag_with_inf=True)
        sdists = np.sort(dists, axis=1)
        D = 1 / (sdists[:, k] + 2)
        SPEA_F = R + D
        pop.set(SPEA_F=SPEA_F, SPEA_R=R, SPEA_D=D)
        survivors = list(np.where(np.all(M >= 0, axis=1))[0])
        if self.normalize:
            I = vectorized_cdist(self.norm.extreme_points, F[survivors]).argmin(axis=1)  # noqa: E741
            pop[survivors][I].set("SPEA_F", -1.0)
        H = set(survivors)
        rem = np.array([k for k in range(len(pop)) if k not in H])
        if len(survivors) < n_survive:
            rem_by_F = rem[SPEA_F[rem].argsort()]
            survivors.extend(rem_by_F[: n_survive - len(survivors)])
        elif len(survivors) > n_survive:
            # the only change: one call instead of pymoo's while loop around _truncation_candidate
            survivors = spea2_truncation(dists, survivors, n_survive)
        return pop[survivors]
