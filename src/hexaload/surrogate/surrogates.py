"""A set of MARS surrogates, one per index, saved as a folder of JSON files.

The paper's set models its three objectives (WSI, GSI, GLI) on the five genes; a design study's
set models its objectives and constrained indices on the free variables of its design space.
Folder layout (what ``hexaload fit`` writes and ``hexaload optimize`` reads)::

    DIR/surrogates.json      manifest: inputs ("genes"), outputs and the file of each model
                             ("objectives"), training data info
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
    """Fitted MARS models keyed by the index they predict.

    Attributes
    ----------
    models : dict of str to MARS
        One model per output, in output order (the paper's set: :data:`OBJECTIVES`).
    info : dict
        Free-form provenance (training file, rows, seed, MARS settings) kept in the manifest.
    inputs : tuple of str
        Names of the input columns (the paper's: the five genes; a design study's: its free
        variables).
    """

    models: dict[str, MARS]
    info: dict[str, Any] = field(default_factory=dict)
    inputs: tuple[str, ...] = GENE_NAMES

    def __post_init__(self) -> None:
        if not self.models:
            raise ValueError("a surrogate set needs at least one model, got none")
        self.inputs = tuple(self.inputs)

    @property
    def outputs(self) -> tuple[str, ...]:
        """The modelled indices, in order."""
        return tuple(self.models)

    @property
    def is_paper(self) -> bool:
        """The paper's set: WSI, GSI and GLI of the five genes."""
        return self.inputs == GENE_NAMES and all(o in self.models for o in OBJECTIVES)

    def predict(self, X, *, outputs=None) -> np.ndarray:
        """Predicted indices, shape ``(n, len(outputs))``.

        Parameters
        ----------
        X : array_like, shape (n, len(inputs))
            Inputs in SPEC units (the five genes for the paper's set).
        outputs : sequence of str, optional
            Which models, in which order; default :data:`OBJECTIVES` for the paper's set, every
            output otherwise.
        """
        if outputs is None:
            outputs = OBJECTIVES if self.is_paper else self.outputs
        if self.inputs == GENE_NAMES:
            X = check_design_array(X).reshape(-1, len(GENE_NAMES))
        else:
            X = np.asarray(X, dtype=float)
            if X.ndim != 2 or X.shape[1] != len(self.inputs) or not np.all(np.isfinite(X)):
                raise ValueError(f"X must be finite with shape (n, {len(self.inputs)}) ({', '.join(self.inputs)}), got {X.shape}")
        missing = [o for o in outputs if o not in self.models]
        if missing:
            raise ValueError(f"no surrogate model of {', '.join(missing)} (the set models {', '.join(self.outputs)})")
        return np.column_stack([self.models[o].predict(X) for o in outputs])

    def save(self, folder: str | Path) -> Path:
        """Write the three models and the manifest (each file atomically)."""
        folder = Path(folder)
        folder.mkdir(parents=True, exist_ok=True)
        files = {}
        for o in self.outputs:
            self.models[o].save(folder / f"{o}.json")
            files[o] = f"{o}.json"
        manifest = {"format": MANIFEST_FORMAT, "genes": list(self.inputs), "objectives": files, "info": self.info}
        atomic_write_text(folder / MANIFEST, dumps(manifest, indent=2) + "\n")
        return folder

    @classmethod
    def load(cls, folder: str | Path, *, inputs=GENE_NAMES, outputs=OBJECTIVES) -> SurrogateSet:
        """Read a folder written by :meth:`save` (ValueError naming the file on any problem).

        Parameters
        ----------
        folder : path
        inputs : sequence of str or None
            The input names the models must have been fitted on (default: the five genes);
            None accepts any.
        outputs : sequence of str or None
            Indices that must be modelled (default: the paper's three objectives); None loads
            every model listed.
        """
        folder = Path(folder)
        path = folder / MANIFEST
        if folder.exists() and not folder.is_dir():
            raise ValueError(f"{folder}: is a file; a surrogate folder (written by `hexaload fit`) is expected")
        manifest = read_json(path, missing=f"{folder}: not a surrogate folder (no {MANIFEST}; run `hexaload fit` first)")
        if not isinstance(manifest, dict) or manifest.get("format") != MANIFEST_FORMAT:
            got = manifest.get("format") if isinstance(manifest, dict) else type(manifest).__name__
            raise ValueError(f"{path}: not a hexaload surrogate manifest (format {got!r}, expected {MANIFEST_FORMAT!r})")
        genes = manifest.get("genes")
        if inputs is not None and genes != list(inputs):
            raise ValueError(f"{path}: models were fitted on genes {genes}, expected {list(inputs)}")
        if not isinstance(genes, list) or not genes or not all(isinstance(g, str) for g in genes):
            raise ValueError(f"{path}: 'genes' must be a list of input names, got {genes!r}")
        files = manifest.get("objectives", {})
        if not isinstance(files, dict):
            raise ValueError(f"{path}: 'objectives' must map each objective to its model file")
        info = manifest.get("info", {})
        wanted = list(files) if outputs is None else list(outputs)
        models = {}
        for o in wanted:
            if o not in files:
                raise ValueError(f"{path}: no model listed for objective {o}")
            name = files[o]
            if not isinstance(name, str) or Path(name).name != name:
                raise ValueError(f"{path}: the model file of {o} must be a file name in {folder}, got {name!r}")
            models[o] = MARS.load(folder / name)
            if models[o].n_features_in_ != len(genes):
                raise ValueError(f"{folder / name}: a model of {models[o].n_features_in_} inputs, expected {len(genes)} ({', '.join(genes)})")
        return cls(models=models, info=info if isinstance(info, dict) else {}, inputs=tuple(genes))
