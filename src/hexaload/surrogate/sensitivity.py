"""Sensitivity of the objectives to the genes: MARS importance (paper Figure 6), η (Eq. 22), Sobol'.

* **MARS importance** is earth's ``evimp`` of each fitted surrogate
  (:meth:`hexaload.surrogate.MARS.importance`, ``sqrt=True`` as earth's default): ``gcv``,
  ``rss`` and ``nsubsets``. The sensitivity vector ``m`` of an objective is its ``gcv``
  importance with **negative values clipped at 0** (a gene whose terms raise the GCV on balance
  gets no weight; eta needs ``m >= 0``); which genes were clipped is recorded.
* **η** (paper Eq. 22): ``w = m / Σm``, ``η = c·w`` (``sum``, the paper's rule, so ``Σ η = c``
  and every η lies far below the customary 20), or ``mean`` / ``max`` normalisations and an
  optional floor (:func:`hexaload.surrogate.eta.eta_from_sensitivity`). Written as ``eta.json``
  with :func:`hexaload.surrogate.eta.write_eta_file` (GSI-, WSI- and GLI-based vectors).
* **Sobol'** (a cross-check the paper lacks): first-order ``S1`` and total ``ST`` indices of
  each surrogate over the uniform design box, from SALib's Sobol' (Saltelli) sampling with
  ``N`` base samples (``N (d + 2)`` model runs, ``calc_second_order=False``) and SALib's
  bootstrap confidence intervals (``num_resamples``, ``conf_level``); all seeded (the bootstrap
  with a non-zero seed derived from ours, because SALib leaves a seed of 0 unused).
"""

from __future__ import annotations

import numpy as np

from hexaload.model.design import GENE_BOUNDS
from hexaload.model.vocabulary import GENE_NAMES, INDEX_KEYS, OBJECTIVE_LABELS, OBJECTIVES
from hexaload.surrogate.eta import NORMALISATIONS
from hexaload.surrogate.surrogates import SurrogateSet
from hexaload.validation import (
    MAX_SOBOL_N,
    ParameterError,
    check_int,
    check_option,
    check_real,
    check_seed,
    check_size,
    plain,
)

__all__ = [
    "ETA_KEYS",
    "check_eta_args",
    "check_sobol_args",
    "mars_importance",
    "positive_share",
    "rank_genes",
    "sensitivity_vectors",
    "sobol_indices",
]

#: Key of each objective in ``eta.json`` (``gsi``-, ``wsi``-, ``gli``-based schemes).
ETA_KEYS: dict[str, str] = INDEX_KEYS
_CRITERIA = ("gcv", "rss", "nsubsets")


def mars_importance(models: SurrogateSet) -> dict[str, dict[str, np.ndarray]]:
    """``evimp`` of each surrogate: ``out[objective][criterion]`` over :data:`GENE_NAMES`."""
    return {o: {c: np.asarray(models.models[o].importance(c), dtype=float) for c in _CRITERIA} for o in OBJECTIVES}


def sensitivity_vectors(importance: dict[str, dict[str, np.ndarray]], criterion: str = "gcv"):
    """The sensitivity ``m`` per objective (``criterion`` importance, negatives clipped at 0).

    Returns
    -------
    m : dict
        objective → ndarray (>= 0)
    clipped : dict
        objective → boolean ndarray, True where a negative importance was set to 0
    """
    if criterion not in _CRITERIA:
        raise ValueError(f"criterion must be one of {', '.join(_CRITERIA)}, got {criterion!r}")
    m, clipped = {}, {}
    for o in OBJECTIVES:
        v = importance[o][criterion]
        clipped[o] = v < 0
        m[o] = np.maximum(v, 0.0)
        if not m[o].sum() > 0:
            raise ValueError(
                f"the {OBJECTIVE_LABELS[o]} surrogate has no positive {criterion} importance (an intercept-only "
                "model?); its eta vector cannot be formed"
            )
    return m, clipped


def sobol_indices(
    models: SurrogateSet, *, n_base: int = 4096, seed: int = 0, num_resamples: int = 200, conf_level: float = 0.95
) -> dict[str, dict[str, np.ndarray]]:
    """First-order and total Sobol' indices of each surrogate over the design box.

    Parameters
    ----------
    n_base : int
        SALib's ``N``, a power of two >= 16; ``N * (5 + 2)`` designs are evaluated.
    seed : int
        Seed of the sampling and of the bootstrap (>= 0).
    num_resamples, conf_level
        SALib's bootstrap of the confidence intervals.

    Returns
    -------
    dict
        ``out[objective]`` → ``S1``, ``S1_conf``, ``ST``, ``ST_conf`` over :data:`GENE_NAMES`.
    """
    from SALib.analyze import sobol as sobol_analyze
    from SALib.sample import sobol as sobol_sample

    check_sobol_args(n_base, seed, num_resamples, conf_level)
    problem = {"num_vars": len(GENE_NAMES), "names": list(GENE_NAMES), "bounds": GENE_BOUNDS.tolist()}
    X = sobol_sample.sample(problem, n_base, calc_second_order=False, scramble=True, seed=seed)
    X = np.clip(X, GENE_BOUNDS[:, 0], GENE_BOUNDS[:, 1])
    Y = models.predict(X)
    # SALib's analyze seeds its bootstrap only ``if seed:`` -- seed 0 would leave it unseeded
    # (global numpy state). Derive a non-zero bootstrap seed from ours instead.
    boot_seed = int(np.random.default_rng(seed).integers(1, 2**62))
    out = {}
    for j, o in enumerate(OBJECTIVES):
        res = sobol_analyze.analyze(problem, Y[:, j], calc_second_order=False, num_resamples=num_resamples,
                                    conf_level=conf_level, print_to_console=False, seed=boot_seed)  # fmt: skip
        out[o] = {k: np.asarray(res[k], dtype=float) for k in ("S1", "S1_conf", "ST", "ST_conf")}
    return out


def check_sobol_args(
    n_base: int, seed: int, num_resamples: int = 200, conf_level: float = 0.95, *, name: str = "n_base"
) -> None:
    """ValueError naming the argument (``name`` for ``n_base``) when a Sobol' setting is out of range."""
    if isinstance(n_base, bool) or not isinstance(n_base, int) or n_base < 16 or n_base & (n_base - 1):
        raise ParameterError(name, f"{name} must be a power of two >= 16 (Sobol' sequence), got {plain(n_base)}")
    # N (d + 2) model runs of d = 5 genes, 3 objectives, and SALib's copies: about 1 KiB per base sample
    check_size(n_base, name, MAX_SOBOL_N, 1024, minimum=16, items="base samples")
    check_seed(seed)
    check_int(num_resamples, "num_resamples", 10)
    check_real(conf_level, "conf_level", 0.0, 1.0, closed="neither")


def rank_genes(values) -> list[str]:
    """Gene names from the most to the least important (stable for ties)."""
    v = np.asarray(values, dtype=float)
    return [GENE_NAMES[k] for k in np.argsort(-v, kind="stable")]


def check_eta_args(c: float, normalisation: str, floor: float | None) -> None:
    """ValueError naming the option when an η setting is out of range (before any work)."""
    check_option(normalisation, "normalisation", NORMALISATIONS)
    check_real(c, "c", 0.0, closed="neither")
    if floor is not None:
        check_real(floor, "floor", 0.0)


def positive_share(v: np.ndarray) -> np.ndarray:
    """``max(v, 0)`` as shares of its sum (all zero when nothing is positive)."""
    v = np.maximum(np.asarray(v, dtype=float), 0.0)
    s = v.sum()
    return v / s if s > 0 else v
