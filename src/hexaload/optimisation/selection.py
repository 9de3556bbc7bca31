"""Selection rules: which point of a front (all objectives maximised) a designer takes, and how
well a cheap model's values agree with the full model's.

``max-gsi`` (the paper's rule)
    highest GSI;
``max-wsi`` / ``max-gli``
    highest WSI / GLI;
``compromise``
    nearest to the ideal point of the candidates, objectives normalised by their ideal and
    nadir (the first point of the ``ideal-distance`` ranking of :mod:`hexaload.optimisation.ranking`);
``max-gsi-improving``
    highest GSI among the candidates better than a reference design on all three indices; an
    error when there is none.

Ties are broken by the ideal distance, then by the order of the candidates.
"""

from __future__ import annotations

import numpy as np

from hexaload.model.vocabulary import OBJECTIVE_LABELS, OBJECTIVES
from hexaload.optimisation.ranking import ideal_distance, ideal_nadir
from hexaload.validation import check_option

__all__ = ["SELECTION_RULES", "VALUE_SOURCES", "improvements", "select_index", "validation_stats"]

#: Selection rules (see the module docstring).
SELECTION_RULES = ("max-gsi", "max-wsi", "max-gli", "compromise", "max-gsi-improving")
#: Whose values the rule reads.
VALUE_SOURCES = ("run", "full")

_MAX_COLUMN = {"max-gsi": 1, "max-wsi": 0, "max-gli": 2, "max-gsi-improving": 1}


def select_index(F, rule: str = "max-gsi", *, reference=None) -> int:
    """Index of the point of ``F`` chosen by ``rule``.

    Parameters
    ----------
    F : array_like, shape (n, 3)
        Candidates' WSI, GSI, GLI (natural sign), all feasible.
    rule : str
        One of :data:`SELECTION_RULES`.
    reference : array_like, shape (3,), optional
        The baseline's indices, required by ``max-gsi-improving`` (a candidate qualifies when
        it is strictly better in all three).

    Raises
    ------
    ValueError
        Unknown rule, no candidates, or no candidate improving on the reference.
    """
    check_option(rule, "rule", SELECTION_RULES)
    F = np.asarray(F, dtype=float)
    if F.ndim != 2 or F.shape[1] != len(OBJECTIVES):
        raise ValueError(f"F must have shape (n, {len(OBJECTIVES)}), got {F.shape}")
    if len(F) == 0:
        raise ValueError("no feasible candidate to select from")
    ideal, nadir = ideal_nadir([F])
    dist = ideal_distance(F, ideal, nadir)
    order = np.arange(len(F))
    if rule == "compromise":
        return int(np.lexsort((order, dist))[0])
    mask = np.ones(len(F), dtype=bool)
    if rule == "max-gsi-improving":
        if reference is None:
            raise ValueError("rule max-gsi-improving needs the reference (baseline) indices")
        ref = np.asarray(reference, dtype=float).reshape(len(OBJECTIVES))
        mask = np.all(F > ref, axis=1)
        if not mask.any():
            best = ", ".join(f"{OBJECTIVE_LABELS[o]} {F[:, j].max():.4g} (baseline {ref[j]:.4g})" for j, o in enumerate(OBJECTIVES))
            raise ValueError(
                "no front point is better than the baseline in all three indices "
                f"(best on the front: {best}); choose another rule"
            )
    col = _MAX_COLUMN[rule]
    key = np.where(mask, -F[:, col], np.inf)
    return int(np.lexsort((order, dist, key))[0])


def improvements(baseline, selected) -> np.ndarray:
    """``100 · (selected − baseline) / baseline`` per index, shape (3,) (NaN where baseline is 0)."""
    b = np.asarray(baseline, dtype=float)
    s = np.asarray(selected, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(b != 0, 100.0 * (s - b) / np.abs(b), np.nan)


def validation_stats(pred, full) -> dict[str, dict[str, float]]:
    """Agreement of predicted and full-model indices, per objective.

    Parameters
    ----------
    pred, full : array_like, shape (n, 3)

    Returns
    -------
    dict
        ``{objective: {"n", "r2", "bias", "rmse", "mean_rel_error_pct", "max_abs_error"}}``;
        ``r2 = 1 − SS_res/SS_tot`` about the full-model mean (NaN when the full values are all
        equal), ``bias = mean(pred − full)``.
    """
    P = np.asarray(pred, dtype=float)
    T = np.asarray(full, dtype=float)
    if P.shape != T.shape or P.ndim != 2 or P.shape[1] != len(OBJECTIVES):
        raise ValueError(f"pred and full must both have shape (n, {len(OBJECTIVES)}), got {P.shape} and {T.shape}")
    out = {}
    for j, o in enumerate(OBJECTIVES):
        p, t = P[:, j], T[:, j]
        err = p - t
        ss_tot = float(np.sum((t - t.mean()) ** 2)) if len(t) else 0.0
        with np.errstate(divide="ignore", invalid="ignore"):
            rel = np.abs(err) / np.abs(t)
        rel = rel[np.isfinite(rel)]
        out[o] = {
            "n": int(len(t)),
            "r2": float(1.0 - np.sum(err**2) / ss_tot) if ss_tot > 0 else float("nan"),
            "bias": float(err.mean()) if len(t) else float("nan"),
            "rmse": float(np.sqrt(np.mean(err**2))) if len(t) else float("nan"),
            "mean_rel_error_pct": float(100.0 * rel.mean()) if len(rel) else float("nan"),
            "max_abs_error": float(np.abs(err).max()) if len(t) else float("nan"),
        }
    return out
