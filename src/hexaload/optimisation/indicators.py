"""Quality indicators of non-dominated sets (paper Table 3, SPEC §7): HV, IGD, GD and Spacing.

Everything here is a pure function over arrays **in minimisation space** (pymoo's sign: a
maximised objective enters as its negative; :func:`to_minimisation` converts natural-sign values
given the senses). The study normalises every set by the ideal and nadir points of the
*reference front* (the non-dominated union of every run, :func:`reference_front`)::

    f̃_k = (f_k − ideal_k) / (nadir_k − ideal_k)          (Normalisation.apply)

so the reference front spans [0, 1] in each objective, 0 being the best value found by any run
and 1 the worst value on the reference front. An objective whose reference span is 0 is left
unscaled (span taken as 1). Points of a run that are worse than the nadir lie beyond 1.

Indicators (on normalised values):

* **HV** — hypervolume dominated by the set and bounded by the reference point
  ``r = (1.1, …, 1.1)`` (moocore via :class:`pymoo.indicators.hv.HV`); points not strictly
  better than ``r`` in every objective contribute nothing. The largest possible value is
  ``1.1^m`` (1.331 for three objectives); :func:`quality_indicators` also reports
  ``hv_ratio = HV(set) / HV(reference front)``.
* **GD** — pymoo's generational distance: the mean, over the points of the set, of the
  Euclidean distance to the nearest reference point (pymoo's ``GD``, power ``p = 1``).
* **IGD** — pymoo's inverted generational distance: the mean, over the reference points, of the
  distance to the nearest point of the set.
* **Spacing** — Schott (1995): with ``d_i = min_{j≠i} Σ_k |f̃_ik − f̃_jk|`` (Manhattan
  distance to the nearest other point) and ``d̄`` their mean,
  ``S = sqrt(Σ_i (d̄ − d_i)² / (n − 1))``; 0 for evenly spaced points, NaN for ``n < 2``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from hexaload.optimisation.pareto import nondominated

__all__ = [
    "HV_REFERENCE",
    "INDICATORS",
    "Normalisation",
    "generational_distance",
    "hypervolume",
    "inverted_generational_distance",
    "quality_indicators",
    "reference_front",
    "spacing",
    "to_minimisation",
]

#: Coordinate of the HV reference point in every normalised objective.
HV_REFERENCE = 1.1
#: Indicator names, in the column order of Table 3.
INDICATORS: tuple[str, ...] = ("hv", "igd", "gd", "spacing")


def _matrix(F: ArrayLike, name: str, n_obj: int | None = None) -> np.ndarray:
    arr = np.asarray(F, dtype=float)
    if arr.ndim == 1 and n_obj is not None and arr.size == n_obj:
        arr = arr[None, :]
    if arr.ndim != 2:
        raise ValueError(f"{name} must have shape (n, n_obj), got shape {arr.shape}")
    if n_obj is not None and arr.shape[1] != n_obj:
        raise ValueError(f"{name} must have {n_obj} objective columns, got {arr.shape[1]}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite")
    return arr


def to_minimisation(values: ArrayLike, senses: Sequence[str]) -> np.ndarray:
    """Natural-sign objectives → minimisation space (``"max"`` columns negated).

    Parameters
    ----------
    values : array_like, shape (n, n_obj)
    senses : sequence of {"min", "max"}, length n_obj

    Returns
    -------
    numpy.ndarray, shape (n, n_obj)
    """
    senses = tuple(senses)
    if any(s not in ("min", "max") for s in senses):
        raise ValueError(f"senses must be 'min' or 'max', got {list(senses)}")
    arr = _matrix(values, "values", len(senses))
    signs = np.array([1.0 if s == "min" else -1.0 for s in senses])
    return arr * signs


def reference_front(fronts: Sequence[ArrayLike]) -> np.ndarray:
    """The non-dominated union of several sets (minimisation), duplicates removed.

    Parameters
    ----------
    fronts : sequence of array_like, each shape (n_i, n_obj)
        Empty sets are allowed (skipped).

    Returns
    -------
    numpy.ndarray, shape (n_ref, n_obj), rows in lexicographic order
    """
    parts = [np.asarray(f, dtype=float) for f in fronts]
    parts = [p.reshape(-1, p.shape[-1]) if p.size else p for p in parts]
    parts = [p for p in parts if p.size]
    if not parts:
        raise ValueError("reference_front needs at least one non-empty set")
    n_obj = {p.shape[1] for p in parts}
    if len(n_obj) > 1:
        raise ValueError(f"the sets have different numbers of objectives: {sorted(n_obj)}")
    union = _matrix(np.vstack(parts), "fronts")
    ref = union[nondominated(union, unique=True)]
    order = np.lexsort(ref.T[::-1])
    return ref[order]


@dataclass(frozen=True)
class Normalisation:
    """Affine map ``(F − ideal) / span`` with ``span = nadir − ideal`` (1 where that is 0).

    Attributes
    ----------
    ideal, nadir : numpy.ndarray, shape (n_obj,)
        Minimisation space.
    """

    ideal: np.ndarray
    nadir: np.ndarray

    @classmethod
    def from_front(cls, reference: ArrayLike) -> Normalisation:
        """Ideal and nadir (component-wise min and max) of a reference front."""
        ref = _matrix(reference, "reference")
        if len(ref) == 0:
            raise ValueError("the reference front is empty")
        return cls(ref.min(axis=0), ref.max(axis=0))

    @property
    def span(self) -> np.ndarray:
        """Shape (n_obj,): ``nadir − ideal``, with 1 for a degenerate objective."""
        s = np.asarray(self.nadir, dtype=float) - np.asarray(self.ideal, dtype=float)
        return np.where(s > 0, s, 1.0)

    def apply(self, F: ArrayLike) -> np.ndarray:
        """Normalised copy of ``F`` (shape (n, n_obj))."""
        F = _matrix(F, "F", len(self.ideal))
        return (F - self.ideal) / self.span

    def to_dict(self) -> dict[str, list[float]]:
        """JSON-ready form."""
        return {"ideal": np.asarray(self.ideal).tolist(), "nadir": np.asarray(self.nadir).tolist()}


def hypervolume(F: ArrayLike, ref_point: ArrayLike) -> float:
    """Hypervolume of ``F`` (minimisation) bounded by ``ref_point`` (pymoo/moocore).

    An empty set has HV 0; points not strictly better than ``ref_point`` contribute nothing.
    """
    from pymoo.indicators.hv import HV

    r = np.asarray(ref_point, dtype=float).reshape(-1)
    F = np.asarray(F, dtype=float)
    if F.size == 0:
        return 0.0
    F = _matrix(F, "F", len(r))
    inside = np.all(F < r, axis=1)
    if not inside.any():
        return 0.0
    return float(HV(ref_point=r)(F[inside]))


def generational_distance(F: ArrayLike, reference: ArrayLike) -> float:
    """pymoo's GD: mean distance from each point of ``F`` to its nearest reference point."""
    from pymoo.indicators.gd import GD

    ref = _matrix(reference, "reference")
    F = _matrix(F, "F", ref.shape[1])
    if len(F) == 0:
        return float("nan")
    return float(GD(ref)(F))


def inverted_generational_distance(F: ArrayLike, reference: ArrayLike) -> float:
    """pymoo's IGD: mean distance from each reference point to its nearest point of ``F``."""
    from pymoo.indicators.igd import IGD

    ref = _matrix(reference, "reference")
    F = _matrix(F, "F", ref.shape[1])
    if len(F) == 0:
        return float("nan")
    return float(IGD(ref)(F))


def spacing(F: ArrayLike) -> float:
    """Schott's spacing ``sqrt(Σ (d̄ − d_i)² / (n − 1))`` with Manhattan nearest-neighbour
    distances ``d_i``; NaN for fewer than two points."""
    F = _matrix(F, "F")
    n = len(F)
    if n < 2:
        return float("nan")
    D = np.abs(F[:, None, :] - F[None, :, :]).sum(axis=2)
    np.fill_diagonal(D, np.inf)
    d = D.min(axis=1)
    return float(np.sqrt(np.sum((d.mean() - d) ** 2) / (n - 1)))


def quality_indicators(
    F: ArrayLike,
    reference: ArrayLike,
    *,
    normalisation: Normalisation | None = None,
    hv_reference: float = HV_REFERENCE,
) -> dict[str, float]:
    """HV, IGD, GD and Spacing of a set against a reference front, on normalised objectives.

    Parameters
    ----------
    F : array_like, shape (n, n_obj)
        The set (minimisation space), normally a run's final non-dominated feasible set. An
        empty set gives HV 0 and NaN for the distances.
    reference : array_like, shape (n_ref, n_obj)
        The reference front (minimisation space).
    normalisation : Normalisation, optional
        Default: :meth:`Normalisation.from_front` of ``reference``.
    hv_reference : float
        HV reference point coordinate in normalised space (default 1.1).

    Returns
    -------
    dict
        ``hv``, ``hv_ratio`` (HV over the reference front's HV), ``igd``, ``gd``, ``spacing``
        and ``n`` (points in the set).
    """
    ref = _matrix(reference, "reference")
    if len(ref) == 0:
        raise ValueError("the reference front is empty")
    norm = Normalisation.from_front(ref) if normalisation is None else normalisation
    F = np.asarray(F, dtype=float).reshape(-1, ref.shape[1])
    Rn = norm.apply(ref)
    r = np.full(ref.shape[1], float(hv_reference))
    hv_ref = hypervolume(Rn, r)
    if len(F) == 0:
        return {"hv": 0.0, "hv_ratio": 0.0, "igd": float("nan"), "gd": float("nan"), "spacing": float("nan"), "n": 0}
    Fn = norm.apply(F)
    hv = hypervolume(Fn, r)
    return {
        "hv": hv,
        "hv_ratio": hv / hv_ref if hv_ref > 0 else float("nan"),
        "igd": inverted_generational_distance(Fn, Rn),
        "gd": generational_distance(Fn, Rn),
        "spacing": spacing(Fn),
        "n": int(len(F)),
    }
