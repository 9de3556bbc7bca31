"""Latin-hypercube samples of the design box (SPEC §6).

The resumable evaluation of a sample with the full model (``hexaload sample``) is
:mod:`hexaload.runs.sampling`.
"""

from __future__ import annotations

import hashlib

import numpy as np

from hexaload.model.design import GENE_BOUNDS
from hexaload.model.vocabulary import GENE_NAMES
from hexaload.validation import check_int, check_seed

__all__ = ["designs_digest", "lhs_designs"]


def lhs_designs(n: int, seed: int) -> np.ndarray:
    """``n`` designs of a Latin hypercube over the design box, shape ``(n, 5)``.

    ``scipy.stats.qmc.LatinHypercube(d=5, seed=seed)`` (scrambled: a uniform point inside each
    cell) scaled to :data:`~hexaload.model.design.GENE_BOUNDS`; the same seed gives the same
    designs. Seed 0 is a seed like any other.
    """
    from scipy.stats import qmc

    n = check_int(n, "n", 1)
    seed = check_seed(seed)
    unit = qmc.LatinHypercube(d=len(GENE_NAMES), seed=seed).random(n)
    X = qmc.scale(unit, GENE_BOUNDS[:, 0], GENE_BOUNDS[:, 1])
    # qmc.scale is lo + u * (hi - lo) with u in [0, 1): already inside; clip guards rounding
    return np.clip(X, GENE_BOUNDS[:, 0], GENE_BOUNDS[:, 1])


def designs_digest(X: np.ndarray) -> str:
    """SHA-256 of the designs (float64, C order): identifies the LHS a seed gave."""
    return hashlib.sha256(np.ascontiguousarray(X, dtype="<f8").tobytes()).hexdigest()
