"""Distribution indices eta from sensitivities (paper Eq. 22, SPEC §6), and their file.

``w = m / sum(m)``, ``eta = c * w`` with ``c = 20`` (normalisation ``sum``, the paper's rule,
which makes ``sum(eta) = c`` so every eta lies far below the usual 20). ``mean`` gives
``eta = c * w * n_var`` (mean eta = c) and ``max`` gives ``eta = c * w / max(w)`` (largest
eta = c). An optional ``floor`` is applied last: ``eta = max(eta, floor)``.

File format (``eta.json``, written by ``hexaload sensitivity``, read by ``hexaload optimize
--eta``)::

    {"format": "hexaload-eta-1", "genes": [...5 names...], "c": 20, "normalisation": "sum",
     "floor": null, "criterion": "gcv",
     "sensitivity": {"gsi": [...], "wsi": [...], "gli": [...]},
     "eta": {"unweighted": [20, 20, 20, 20, 20], "gsi": [...], "wsi": [...], "gli": [...]}}
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from hexaload.io.atomic import atomic_write_text
from hexaload.io.jsonio import dumps, read_json
from hexaload.model.vocabulary import GENE_NAMES

#: Format tag of ``eta.json``.
ETA_FORMAT = "hexaload-eta-1"

__all__ = ["NORMALISATIONS", "SCHEMES", "eta_document", "eta_from_sensitivity", "read_eta_file", "write_eta_file"]

#: Normalisations of the weights.
NORMALISATIONS: tuple[str, ...] = ("sum", "mean", "max")
#: Weighting schemes of the optimisation; ``unweighted`` has eta = c for every gene.
SCHEMES: tuple[str, ...] = ("unweighted", "gsi", "wsi", "gli")


def eta_from_sensitivity(m, *, c: float = 20.0, normalisation: str = "sum", floor: float | None = None) -> np.ndarray:
    """Per-gene distribution indices from a sensitivity vector ``m`` (shape (n_var,)).

    Raises
    ------
    ValueError
        Negative or non-finite sensitivities, all zero, ``c <= 0``, an unknown
        normalisation or a negative floor.
    """
    m = np.asarray(m, dtype=float)
    if m.ndim != 1 or m.size == 0:
        raise ValueError(f"sensitivity must be a non-empty 1-D vector, got shape {m.shape}")
    if not np.all(np.isfinite(m)) or np.any(m < 0):
        raise ValueError(f"sensitivities must be finite and >= 0, got {m.tolist()}")
    if m.sum() <= 0:
        raise ValueError("sensitivities are all zero: no gene influences this objective; cannot weight eta")
    if not c > 0:
        raise ValueError(f"c must be > 0, got {c}")
    if normalisation not in NORMALISATIONS:
        raise ValueError(f"normalisation must be one of {', '.join(NORMALISATIONS)}, got {normalisation!r}")
    if floor is not None and not floor >= 0:
        raise ValueError(f"floor must be >= 0, got {floor}")
    w = m / m.sum()
    if normalisation == "sum":
        eta = c * w
    elif normalisation == "mean":
        eta = c * w * m.size
    else:
        eta = c * w / w.max()
    if floor is not None:
        eta = np.maximum(eta, floor)
    return eta


def eta_document(
    sensitivity: dict[str, Any],
    *,
    c: float = 20.0,
    normalisation: str = "sum",
    floor: float | None = None,
    criterion: str = "gcv",
) -> dict[str, Any]:
    """The content of ``eta.json``: the eta vectors of the ``gsi``, ``wsi``, ``gli`` sensitivities."""
    missing = [k for k in ("gsi", "wsi", "gli") if k not in sensitivity]
    if missing:
        raise ValueError(f"sensitivity needs vectors for gsi, wsi and gli; missing {', '.join(missing)}")
    eta = {"unweighted": [float(c)] * len(GENE_NAMES)}
    for k in ("gsi", "wsi", "gli"):
        eta[k] = eta_from_sensitivity(sensitivity[k], c=c, normalisation=normalisation, floor=floor).tolist()
    doc = {
        "format": ETA_FORMAT,
        "genes": list(GENE_NAMES),
        "c": float(c),
        "normalisation": normalisation,
        "floor": floor,
        "criterion": criterion,
        "sensitivity": {k: np.asarray(sensitivity[k], dtype=float).tolist() for k in ("gsi", "wsi", "gli")},
        "eta": eta,
    }
    return doc


def write_eta_file(
    path: str | Path,
    sensitivity: dict[str, Any],
    *,
    c: float = 20.0,
    normalisation: str = "sum",
    floor: float | None = None,
    criterion: str = "gcv",
) -> dict[str, Any]:
    """Compute the eta vectors (:func:`eta_document`) and write them to ``path`` (atomically)."""
    doc = eta_document(sensitivity, c=c, normalisation=normalisation, floor=floor, criterion=criterion)
    atomic_write_text(path, dumps(doc, indent=2) + "\n")
    return doc


def read_eta_file(path: str | Path) -> dict[str, np.ndarray]:
    """The eta vector of every scheme of :data:`SCHEMES` from an ``eta.json`` file."""
    path = Path(path)
    doc = read_json(path, missing=f"eta file {path} not found (run `hexaload sensitivity` first)")
    if not isinstance(doc, dict) or doc.get("format") != ETA_FORMAT:
        got = doc.get("format") if isinstance(doc, dict) else type(doc).__name__
        raise ValueError(f"{path}: not a hexaload eta file (format {got!r}, expected {ETA_FORMAT!r})")
    if not isinstance(doc.get("eta"), dict):
        raise ValueError(f"{path}: no 'eta' table of the schemes' vectors")
    if doc.get("genes") != list(GENE_NAMES):
        raise ValueError(f"{path}: eta vectors are for genes {doc.get('genes')}, expected {list(GENE_NAMES)}")
    out = {}
    for s in SCHEMES:
        try:
            v = np.asarray(doc["eta"].get(s, []), dtype=float)
        except (TypeError, ValueError):
            raise ValueError(f"{path}: eta of scheme {s!r} must be {len(GENE_NAMES)} numbers, got {doc['eta'].get(s)!r}") from None
        if v.shape != (len(GENE_NAMES),) or not np.all(np.isfinite(v)) or np.any(v < 0):
            raise ValueError(f"{path}: eta of scheme {s!r} must be {len(GENE_NAMES)} finite values >= 0, got {v.tolist()}")
        out[s] = v
    return out
