"""Surrogate models of the mechanism's indices: library code, no study and no run folder.

MARS (:mod:`~hexaload.surrogate.mars`)
    :class:`MARS` — Friedman's multivariate adaptive regression splines with the semantics of R's
    ``earth`` (forward pass, pruning by GCV, ``evimp`` importances), scikit-learn style.
Surrogate sets (:mod:`~hexaload.surrogate.surrogates`)
    :class:`SurrogateSet` — one MARS per objective, saved as a folder of JSON files.
Sampling (:mod:`~hexaload.surrogate.sampling`)
    :func:`lhs_designs` — Latin hypercubes of the design box (the resumable, evaluated sample
    of ``hexaload sample`` is :mod:`hexaload.runs.sampling`).
Fitting (:mod:`~hexaload.surrogate.fitting`)
    :func:`read_samples`, :func:`fit_surrogates`, :func:`cross_validate`, :func:`fold_indices`,
    :func:`holdout_metrics`.
Sensitivity and η (:mod:`~hexaload.surrogate.sensitivity`, :mod:`~hexaload.surrogate.eta`)
    :func:`mars_importance`, :func:`sensitivity_vectors`, :func:`sobol_indices`;
    :func:`eta_from_sensitivity`, :func:`read_eta_file`, :func:`write_eta_file` (paper Eq. 22).

Table 1, Figure 5 and Figure 6 are :mod:`hexaload.studies.fit` and
:mod:`hexaload.studies.sensitivity`; see ``docs/surrogate.md`` and ``docs/mars.md``.
"""

from hexaload._lazy import lazy_attributes
from hexaload.surrogate.sampling import designs_digest, lhs_designs

# MARS and what builds on it import scipy.linalg; they are loaded on first use, so that a
# sampling run (``import hexaload.surrogate.sampling`` runs this file first) does not import them.
_LAZY = {
    **dict.fromkeys(("eta_document", "eta_from_sensitivity", "read_eta_file", "write_eta_file"), "hexaload.surrogate.eta"),
    **dict.fromkeys(
        ("CVResult", "SampleSet", "cross_validate", "fit_surrogates", "fold_indices", "holdout_metrics", "read_samples"),
        "hexaload.surrogate.fitting",
    ),
    **dict.fromkeys(("MARS", "NotFittedError"), "hexaload.surrogate.mars"),
    **dict.fromkeys(("mars_importance", "rank_genes", "sensitivity_vectors", "sobol_indices"), "hexaload.surrogate.sensitivity"),
    "SurrogateSet": "hexaload.surrogate.surrogates",
}

__all__ = [
    "MARS",
    "CVResult",
    "NotFittedError",
    "SampleSet",
    "SurrogateSet",
    "cross_validate",
    "designs_digest",
    "eta_document",
    "eta_from_sensitivity",
    "fit_surrogates",
    "fold_indices",
    "holdout_metrics",
    "lhs_designs",
    "mars_importance",
    "rank_genes",
    "read_eta_file",
    "read_samples",
    "sensitivity_vectors",
    "sobol_indices",
    "write_eta_file",
]

__getattr__, __dir__ = lazy_attributes(__name__, _LAZY, __all__)
