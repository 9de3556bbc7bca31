"""The four weighting schemes of the multi-objective study (paper §3.3, SPEC §6–7).

A scheme is a per-variable distribution index vector ``η`` (one value per gene, in the order of
:data:`hexaload.model.GENE_NAMES`) that both SBX and polynomial mutation use ("The SBX and PM
operators were employed together with variable-wise weighted distribution indices"):

==============  =========================================================================
``unweighted``  ``η_i = 20`` for every gene (no file needed; with an ``eta.json`` its
                ``unweighted`` vector, which is ``c`` for every gene)
``gsi``         ``η = c·w`` from the MARS sensitivities of the GSI model (``eta.json``)
``wsi``         the same for WSI
``gli``         the same for GLI
==============  =========================================================================

The weighted vectors come from an ``eta.json`` written by ``hexaload sensitivity``
(:func:`hexaload.surrogate.eta.write_eta_file`; format in :mod:`hexaload.surrogate.eta`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from hexaload.model.vocabulary import GENE_NAMES
from hexaload.surrogate.eta import SCHEMES, read_eta_file
from hexaload.validation import ParameterError, check_option

__all__ = [
    "DEFAULT_ETA",
    "SCHEMES",
    "SCHEME_LABELS",
    "SCHEME_OBJECTIVE",
    "Scheme",
    "load_scheme",
]

#: η of every gene in the unweighted scheme (Deb's NSGA-II setting, paper c = 20).
DEFAULT_ETA = 20.0
#: Display names, as in the paper's Table 2.
SCHEME_LABELS: dict[str, str] = {
    "unweighted": "Unweighted",
    "gsi": "GSI-based",
    "wsi": "WSI-based",
    "gli": "GLI-based",
}
#: The objective column whose sensitivities weight each scheme (None: unweighted).
SCHEME_OBJECTIVE: dict[str, str | None] = {
    "unweighted": None,
    "gsi": "gsi_kn_per_um",
    "wsi": "wsi_deg",
    "gli": "gli",
}


@dataclass(frozen=True)
class Scheme:
    """A weighting scheme: its name and per-gene η (used for SBX and PM alike).

    Attributes
    ----------
    name : str
        One of :data:`SCHEMES`.
    eta : numpy.ndarray, shape (5,)
        Distribution index per gene (order of :data:`GENE_NAMES`).
    source : str
        Where η came from: the ``eta.json`` path, or ``"default"`` (unweighted, η = 20).
    """

    name: str
    eta: np.ndarray = field(repr=False)
    source: str = "default"

    @property
    def label(self) -> str:
        """Display name (``GSI-based`` …)."""
        return SCHEME_LABELS[self.name]

    @property
    def eta_c(self) -> np.ndarray:
        """SBX distribution indices, shape (5,)."""
        return np.array(self.eta, dtype=float)

    @property
    def eta_m(self) -> np.ndarray:
        """Polynomial-mutation distribution indices, shape (5,) (the same vector as SBX)."""
        return np.array(self.eta, dtype=float)

    def to_dict(self) -> dict:
        """JSON-ready form (recorded in ``run.json``)."""
        return {
            "name": self.name,
            "label": self.label,
            "eta": dict(zip(GENE_NAMES, np.asarray(self.eta, dtype=float).tolist(), strict=True)),
            "source": self.source,
        }


def load_scheme(name: str, eta_file: str | Path | None = None) -> Scheme:
    """The scheme ``name`` with its η vector.

    Parameters
    ----------
    name : str
        ``unweighted``, ``gsi``, ``wsi`` or ``gli``.
    eta_file : path, optional
        An ``eta.json``. Required for the weighted schemes; ``unweighted`` uses η = 20 for every
        gene without one (and the file's ``unweighted`` vector with one).

    Raises
    ------
    ValueError
        Unknown scheme, a weighted scheme without a file, or an invalid file.
    """
    check_option(name, "scheme", SCHEMES)
    if eta_file is None:
        if name != "unweighted":
            raise ParameterError(
                "eta_file",
                f"scheme {name!r} needs the sensitivity-weighted eta vectors: give eta_file=PATH "
                "(eta.json, written by `hexaload sensitivity`) or a models folder that holds one",
            )
        return Scheme(name, np.full(len(GENE_NAMES), DEFAULT_ETA), "default")
    etas = read_eta_file(eta_file)
    return Scheme(name, np.asarray(etas[name], dtype=float), str(eta_file))
