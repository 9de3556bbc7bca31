"""Pareto dominance: the one home of non-dominated sorting and constraint-domination.

Everything here works in minimisation space (pymoo's sign); a maximised objective enters as
its negative (``to_minimisation`` of :mod:`hexaload.optimisation.indicators`, or ``-F`` when
every objective is maximised). Non-dominated sorting is pymoo's
:class:`~pymoo.util.nds.non_dominated_sorting.NonDominatedSorting`.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

__all__ = ["constraint_dominates", "nondominated", "nondominated_feasible"]


def _objectives(F: ArrayLike, name: str = "F") -> np.ndarray:
    arr = np.asarray(F, dtype=float)
    if arr.ndim != 2:
        raise ValueError(f"{name} must have shape (n, n_obj), got shape {arr.shape}")
    return arr


def nondominated(F: ArrayLike, *, unique: bool = False) -> np.ndarray:
    """Sorted indices of the non-dominated rows of ``F`` (minimisation).

    Parameters
    ----------
    F : array_like, shape (n, n_obj)
    unique : bool
        Of several identical rows keep only the first (else every copy is non-dominated).

    Returns
    -------
    numpy.ndarray of int, shape (n_nd,)
    """
    F = _objectives(F)
    if len(F) == 0:
        return np.zeros(0, dtype=int)
    from pymoo.util.nds.non_dominated_sorting import NonDominatedSorting

    if unique:
        _, first = np.unique(F, axis=0, return_index=True)
        cand = np.sort(first)
    else:
        cand = np.arange(len(F))
    front = NonDominatedSorting().do(F[cand], only_non_dominated_front=True)
    return np.sort(cand[np.asarray(front, dtype=int)])


def nondominated_feasible(F: ArrayLike, CV: ArrayLike, *, unique: bool = False) -> np.ndarray:
    """Indices of the solutions no other solution constraint-dominates.

    Parameters
    ----------
    F : array_like, shape (n, n_obj)
        Objectives (minimisation).
    CV : array_like, shape (n,)
        Total constraint violation (0 = feasible).
    unique : bool
        Identical feasible objective vectors kept once (the first).

    Returns
    -------
    numpy.ndarray of int
        Sorted indices of the non-dominated feasible solutions; when nothing is feasible, the
        single least-violating one (pymoo's convention).
    """
    F = _objectives(F)
    CV = np.asarray(CV, dtype=float).reshape(-1)
    if CV.shape != (F.shape[0],):
        raise ValueError(f"F must have shape (n, n_obj) and CV shape (n,), got {F.shape} and {CV.shape}")
    if len(F) == 0:
        return np.zeros(0, dtype=int)
    feas = np.flatnonzero(CV <= 0.0)
    if len(feas) == 0:
        return np.array([int(np.argmin(CV))])
    return feas[nondominated(F[feas], unique=unique)]


def constraint_dominates(Fa: ArrayLike, CVa: ArrayLike, Fb: ArrayLike, CVb: ArrayLike) -> np.ndarray:
    """Row-wise constraint-domination ``a ≺ b`` (Deb; minimisation).

    Feasible beats infeasible, of two infeasible the smaller violation wins, of two feasible
    Pareto dominance decides.

    Parameters
    ----------
    Fa, Fb : array_like, shape (n, n_obj)
    CVa, CVb : array_like, shape (n,)

    Returns
    -------
    numpy.ndarray of bool, shape (n,)
    """
    Fa, Fb = np.atleast_2d(Fa), np.atleast_2d(Fb)
    CVa, CVb = np.asarray(CVa, dtype=float).reshape(-1), np.asarray(CVb, dtype=float).reshape(-1)
    fa, fb = CVa <= 0, CVb <= 0
    pareto = np.all(Fa <= Fb, axis=1) & np.any(Fa < Fb, axis=1)
    return (fa & ~fb) | (~fa & ~fb & (CVa < CVb)) | (fa & fb & pareto)
