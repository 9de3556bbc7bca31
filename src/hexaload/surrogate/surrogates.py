"""A set of three MARS surrogates, one per objective, saved as a folder of JSON files.

Folder layout (what ``hexaload fit`` writes and ``hexaload optimize --models`` reads)::

    DIR/surrogates.json      manifest: genes, objectives, file of each model, training data info
    DIR/wsi_deg.json         MARS model of WSI (deg)
    DIR/gsi_kn_per_um.json   MARS model of GSI (kN/um)
    DIR/gli.json             MARS model of GLI
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from hexaload.io.atomic import atomic_write_text
from hexaload.io.jsonio import dumps, read_json
from hexaload.model.design import check_design_array
from hexaload.model.vocabulary import GENE_NAMES, OBJECTIVES
from hexaload.surrogate.mars import MARS

__all__ = ["MANIFEST", "MANIFEST_FORMAT", "SurrogateSet", "model_files"]

#: Manifest file of a surrogate folder.
MANIFEST = "surrogates.json"

#: Format tag of the manifest.
MANIFEST_FORMAT = "hexaload-surrogates-1"


def model_files(folder: str | Path) -> list[Path]:
    """The files of a surrogate folder that a reader of it uses: the manifest and the three models."""
    folder = Path(folder)
    return [folder / MANIFEST, *(folder / f"{o}.json" for o in OBJECTIVES)]


@dataclass
class SurrogateSet:
    """Three fitted MARS models keyed by :data:`OBJECTIVES`.

    Attributes
    ----------
    models : dict of str to MARS
    info : dict
        Free-form provenance (training file, rows, seed, MARS settings) kept in the manifest.
    """

    models: dict[str, MARS]
    info: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        missing = [o for o in OBJECTIVES if o not in self.models]
        if missing:
            raise ValueError(f"a surrogate set needs a model for each of {', '.join(OBJECTIVES)}; missing {', '.join(missing)}")

    def predict(self, X) -> np.ndarray:
        """Predicted objectives, shape ``(n, 3)`` in the order of :data:`OBJECTIVES`.

        ``X`` has shape ``(n, 5)`` (genes in SPEC units, within the paper's bounds).
        """
        X = check_design_array(X).reshape(-1, len(GENE_NAMES))
        return np.column_stack([self.models[o].predict(X) for o in OBJECTIVES])

    def save(self, folder: str | Path) -> Path:
        """Write the three models and the manifest (each file atomically)."""
        folder = Path(folder)
        folder.mkdir(parents=True, exist_ok=True)
        files = {}
        for o in OBJECTIVES:
            self.models[o].save(folder / f"{o}.json")
            files[o] = f"{o}.json"
        manifest = {"format": MANIFEST_FORMAT, "genes": list(GENE_NAMES), "objectives": files, "info": self.info}
        atomic_write_text(folder / MANIFEST, dumps(manifest, indent=2) + "\n")
        return folder

    @classmethod
    def load(cls, folder: str | Path) -> SurrogateSet:
        """Read a folder written by :meth:`save` (ValueError naming the file on any problem)."""
        folder = Path(folder)
        path = folder / MANIFEST
        if folder.exists() and not folder.is_dir():
            raise ValueError(f"{folder}: is a file; a surrogate folder (written by `hexaload fit`) is expected")
        manifest = read_json(path, missing=f"{folder}: not a surrogate folder (no {MANIFEST}; run `hexaload fit` first)")
        if not isinstance(manifest, dict) or manifest.get("format") != MANIFEST_FORMAT:
            got = manifest.get("format") if isinstance(manifest, dict) else type(manifest).__name__
            raise ValueError(f"{path}: not a hexaload surrogate manifest (format {got!r}, expected {MANIFEST_FORMAT!r})")
        if manifest.get("genes") != list(GENE_NAMES):
            raise ValueError(f"{path}: models were fitted on genes {manifest.get('genes')}, expected {list(GENE_NAMES)}")
        files = manifest.get("objectives", {})
        if not isinstance(files, dict):
            raise ValueError(f"{path}: 'objectives' must map each objective to its model file")
        info = manifest.get("info", {})
        models = {}
        for o in OBJECTIVES:
            if o not in files:
                raise ValueError(f"{path}: no model listed for objective {o}")
            name = files[o]
            if not isinstance(name, str) or Path(name).name != name:
                raise ValueError(f"{path}: the model file of {o} must be a file name in {folder}, got {name!r}")
            models[o] = MARS.load(folder / name)
            if models[o].n_features_in_ != len(GENE_NAMES):
                raise ValueError(f"{folder / name}: a model of {models[o].n_features_in_} inputs, expected the {len(GENE_NAMES)} genes")
        return cls(models=models, info=info if isinstance(info, dict) else {})
