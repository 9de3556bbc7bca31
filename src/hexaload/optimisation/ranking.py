"""Ranking the points of a front: distance to the ideal point, or NSGA-II's crowding order.

All objectives here are maximised (natural sign of the mechanism's indices). Normalisation by
the ideal and nadir points of a reference front (the non-dominated union of the compared
fronts) makes fronts of different runs comparable on one yardstick.

``ideal-distance``
    the Euclidean distance to the ideal point in the objective space normalised by the ideal
    and nadir points: ``z_j = (ideal_j - f_j) / (ideal_j - nadir_j)``, ``d = ||z||``.
``crowding``
    NSGA-II's own order within the front: crowding distance (pymoo's), largest first, the
    boundary points (infinite distance) first, ties by the ideal distance.
"""

from __future__ import annotations

import numpy as np

from hexaload.optimisation.pareto import nondominated

__all__ = ["RANKINGS", "ideal_distance", "ideal_nadir", "rank_front"]

#: Rankings of a front.
RANKINGS = ("ideal-distance", "crowding")


def ideal_nadir(fronts: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Ideal (largest) and nadir (smallest) objective values of the non-dominated union.

    Where the non-dominated union is flat in an objective (ideal = nadir, e.g. one point
    dominates all others), the nadir of that objective is the smallest value of all points.

    Parameters
    ----------
    fronts : list of numpy.ndarray, each of shape (n_k, 3), natural sign (all maximised)

    Returns
    -------
    ideal, nadir : numpy.ndarray, shape (3,)
    """
    union = np.concatenate([np.asarray(f, dtype=float) for f in fronts], axis=0)
    if len(union) == 0:
        raise ValueError("no points to normalise")
    ref = union[nondominated(-union)]
    ideal, nadir = ref.max(axis=0), ref.min(axis=0)
    # a degenerate reference front (e.g. one point dominating all): the worst value of all points
    flat = nadir >= ideal
    nadir[flat] = union.min(axis=0)[flat]
    return ideal, nadir


def ideal_distance(F: np.ndarray, ideal: np.ndarray, nadir: np.ndarray) -> np.ndarray:
    """Euclidean distance to the ideal point of maximised objectives normalised by ideal/nadir.

    An objective whose ideal equals its nadir (a degenerate reference front) is left out.
    """
    F = np.asarray(F, dtype=float)
    span = np.asarray(ideal, dtype=float) - np.asarray(nadir, dtype=float)
    use = span > 0
    z = np.zeros_like(F)
    z[:, use] = (ideal[use] - F[:, use]) / span[use]
    return np.sqrt(np.sum(z**2, axis=1))


def rank_front(
    F: np.ndarray,
    ranking: str = "ideal-distance",
    *,
    ideal: np.ndarray | None = None,
    nadir: np.ndarray | None = None,
) -> np.ndarray:
    """Order of the points of a front, best first, by ``ranking`` (see the module docstring).

    Parameters
    ----------
    F : numpy.ndarray, shape (n, 3)
        Natural-sign (maximised) objectives of the front.
    ranking : {"ideal-distance", "crowding"}
    ideal, nadir : numpy.ndarray, shape (3,), optional
        Normalisation (default: those of ``F`` itself).

    Returns
    -------
    numpy.ndarray of int, shape (n,)
        A permutation of ``range(n)``; ties are broken by the index (stable).
    """
    if ranking not in RANKINGS:
        raise ValueError(f"ranking must be one of {', '.join(RANKINGS)}, got {ranking!r}")
    F = np.asarray(F, dtype=float)
    if len(F) == 0:
        return np.zeros(0, dtype=int)
    if ideal is None or nadir is None:
        ideal, nadir = ideal_nadir([F])
    dist = ideal_distance(F, ideal, nadir)
    if ranking == "ideal-distance":
        return np.lexsort((np.arange(len(F)), dist))
    from pymoo.operators.survival.rank_and_crowding.metrics import calc_crowding_distance

    cd = calc_crowding_distance(-F) if len(F) > 2 else np.full(len(F), np.inf)
    cd = np.where(np.isfinite(cd), cd, np.inf)
    return np.lexsort((np.arange(len(F)), dist, -cd))
