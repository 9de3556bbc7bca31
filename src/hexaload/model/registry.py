"""The index registry: one declaration per full-model index (SPEC §5 and §5a).

Each :class:`IndexSpec` says what an index is called, its unit and labels, which way is better,
how it is read from a computed :class:`~hexaload.model.indices.Indices` batch and how accurately
the model computes it. Higher layers (CSV columns, optimiser objectives, selection, reports)
read this table instead of keeping their own lists. Adding an index means computing it in
:func:`~hexaload.model.indices.compute_indices`, adding one entry here and its accuracy test.

Example
-------
>>> from hexaload.model import compute_indices
>>> from hexaload.model.registry import INDICES, index_values
>>> values = index_values(compute_indices([[300, 25, 25, 0.9, 350]]))
>>> sorted(values) == sorted(INDICES)
True
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Literal

import numpy as np

from hexaload.model.indices import Indices
from hexaload.model.vocabulary import (
    INDEX_LABELS,
    INDEX_NAMES,
    INDEX_SENSES,
    INDEX_SHORT_LABELS,
    INDEX_UNITS,
    STUDY_INDEX_NAMES,
)

__all__ = ["INDICES", "IndexSpec", "index_values"]


@dataclass(frozen=True)
class IndexSpec:
    """Declaration of one index.

    Attributes
    ----------
    name : str
        Key of the index everywhere (CSV column, JSON key, objective name), e.g. ``"wsi_deg"``.
    unit : str
        Unit at the interface (``""``: dimensionless).
    label : str
        Label with unit for tables and figure axes, e.g. ``"WSI (deg)"``.
    short_label : str
        Label without unit, e.g. ``"WSI"``.
    sense : {"max", "min"}
        Natural sense: whether a designer wants the index large or small.
    description : str
        What the index measures and where it is defined (SPEC section).
    accuracy : str
        How accurately the model computes it, and against what it is tested.
    abs_accuracy, rel_accuracy : float or None
        The same as numbers: the largest absolute (in ``unit``) or relative error of the
        computed value against the index's definition, as the tests check it.
    read : callable
        ``read(indices) -> ndarray``: the index from an :class:`Indices` batch (batch shape).
    """

    name: str
    unit: str
    label: str
    short_label: str
    sense: Literal["max", "min"]
    description: str
    accuracy: str
    abs_accuracy: float | None
    rel_accuracy: float | None
    read: Callable[[Indices], np.ndarray]

    def __post_init__(self) -> None:
        if self.sense not in ("max", "min"):
            raise ValueError(f"sense must be 'max' or 'min', got {self.sense!r}")
        if (self.abs_accuracy is None) == (self.rel_accuracy is None):
            raise ValueError(f"index {self.name!r} needs exactly one of abs_accuracy and rel_accuracy")


def _field(name: str) -> Callable[[Indices], np.ndarray]:
    def read(indices: Indices) -> np.ndarray:
        return np.asarray(getattr(indices, name), dtype=float)

    read.__name__ = f"read_{name}"
    return read


def _paper(name: str, description: str, accuracy: str, abs_accuracy=None, rel_accuracy=None) -> IndexSpec:
    """An index of the paper's problem: unit, labels and sense from the vocabulary."""
    return IndexSpec(
        name=name,
        unit=INDEX_UNITS[name],
        label=INDEX_LABELS[name],
        short_label=INDEX_SHORT_LABELS[name],
        sense=INDEX_SENSES[name],  # type: ignore[arg-type]
        description=description,
        accuracy=accuracy,
        abs_accuracy=abs_accuracy,
        rel_accuracy=rel_accuracy,
        read=_field(name),
    )


_GLI_SET = "over the scan rings inside the cap (the pole included) and the boundary ring psi = WSI"

#: Every index, the paper's three objectives first (in the order of
#: :data:`~hexaload.model.vocabulary.INDEX_NAMES`), then the design-study indices of SPEC §5a.
INDICES: dict[str, IndexSpec] = {
    s.name: s
    for s in (
        _paper(
            "wsi_deg",
            "Workspace index: polar angle of the largest cap around e_z inside the reachable set (SPEC §5).",
            "within 0.05 deg of the boundary found by a 0.02 deg scan at the same azimuths (1 deg apart); "
            "final bracket <= 0.0156 deg",
            abs_accuracy=0.05,
        ),
        _paper(
            "gsi_kn_per_um",
            "Global stiffness index: area-weighted mean LSI over the cap psi <= WSI (SPEC §5, paper Eq. 19).",
            "relative error < 1e-5 against a 400 x 720 midpoint rule over the cap",
            rel_accuracy=1e-5,
        ),
        _paper(
            "gli",
            f"Global load-carrying index: min LLI = f / max_i |F_i| {_GLI_SET} (SPEC §5).",
            "relative error < 1e-3 against the minimum over a 101 x 721 polar grid of the cap",
            rel_accuracy=1e-3,
        ),
        IndexSpec(
            name="peak_leg_force_n",
            unit="N",
            label="peak leg force (N)",
            short_label="peak |F|",
            sense="min",
            description=(
                f"Largest max_i |F_i| {_GLI_SET}, at the rig's test force along n, with gravity when masses are "
                "set (SPEC §5a, §11.2): the actuator rating the regular workspace needs; without masses (and for "
                "either sense) it equals test_force / GLI. NaN where WSI = 0."
            ),
            accuracy=(
                "relative error < 1e-3 against the maximum over a 101 x 721 polar grid of the cap (as GLI; "
                "measured <= 6e-5); equals test_force / GLI to rounding"
            ),
            abs_accuracy=None,
            rel_accuracy=1e-3,
            read=_field("peak_leg_force_n"),
        ),
        IndexSpec(
            name="min_lsi_kn_per_um",
            unit="kN/µm",
            label="min LSI (kN/µm)",
            short_label="min LSI",
            sense="max",
            description=f"Smallest LSI {_GLI_SET}: the worst-direction stiffness (SPEC §5a). NaN where WSI = 0.",
            accuracy="relative error < 1e-5 against the minimum over a 101 x 721 polar grid of the cap",
            abs_accuracy=None,
            rel_accuracy=1e-5,
            read=_field("min_lsi_kn_per_um"),
        ),
        IndexSpec(
            name="min_inverse_condition",
            unit="",
            label="min σ_min/σ_max",
            short_label="min 1/κ",
            sense="max",
            description=(
                f"Smallest sigma_min / sigma_max of the normalised Jacobian J diag(1, 1, 1, 1/r, 1/r, 1/r) "
                f"{_GLI_SET}: the margin to singularity (SPEC §5a). NaN where WSI = 0."
            ),
            accuracy=(
                "relative error < 1e-5 against the minimum over a 101 x 721 polar grid of the cap; each "
                "pose's ratio to ~1e-14 relative (one-sided Jacobi SVD)"
            ),
            abs_accuracy=None,
            rel_accuracy=1e-5,
            read=_field("min_inverse_condition"),
        ),
        IndexSpec(
            name="home_height_mm",
            unit="mm",
            label="home height (mm)",
            short_label="H",
            sense="min",
            description=(
                "Height H of the platform centre above the base at the home pose (SPEC §1, §5a); lower is a "
                "more compact rig. NaN without a home pose; defined whatever the WSI."
            ),
            accuracy="closed form, to rounding (relative error < 1e-12)",
            abs_accuracy=None,
            rel_accuracy=1e-12,
            read=_field("home_height_mm"),
        ),
        IndexSpec(
            name="min_leg_clearance_mm",
            unit="mm",
            label="min leg clearance (mm)",
            short_label="min clearance",
            sense="max",
            description=(
                f"Smallest clearance of the 72 body pairs (barrels, rods, loading rod as capsules) {_GLI_SET} "
                "(SPEC §11.1); with every diameter 0 the smallest distance of two axes. NaN where WSI = 0."
            ),
            accuracy=(
                "within 0.01 mm of the minimum over a 61 x 361 polar grid of the cap (measured <= 1e-3); each "
                "pose's capsule distances within 1e-6 mm of coal's and of an exact rational referee"
            ),
            abs_accuracy=0.01,
            rel_accuracy=None,
            read=_field("min_leg_clearance_mm"),
        ),
        IndexSpec(
            name="peak_push_force_n",
            unit="N",
            label="peak push force (N)",
            short_label="peak push",
            sense="min",
            description=(
                f"Largest max(0, max_i F_i) {_GLI_SET} at the rig's test force and test_force_sense, with gravity "
                "(SPEC §11.2): the rating an actuator needs in compression. NaN where WSI = 0."
            ),
            accuracy="relative error < 1e-3 against the maximum over a 101 x 721 polar grid of the cap (as GLI)",
            abs_accuracy=None,
            rel_accuracy=1e-3,
            read=_field("peak_push_force_n"),
        ),
        IndexSpec(
            name="peak_pull_force_n",
            unit="N",
            label="peak pull force (N)",
            short_label="peak pull",
            sense="min",
            description=(
                f"Largest max(0, max_i -F_i) {_GLI_SET} at the rig's test force and test_force_sense, with gravity "
                "(SPEC §11.2): the rating an actuator needs in tension (a hydraulic actuator pulls with its annulus "
                "only). 0 when no leg pulls; NaN where WSI = 0."
            ),
            accuracy="relative error < 1e-3 against the maximum over a 101 x 721 polar grid of the cap (as GLI)",
            abs_accuracy=None,
            rel_accuracy=1e-3,
            read=_field("peak_pull_force_n"),
        ),
        IndexSpec(
            name="min_axial_stiffness_kn_per_um",
            unit="kN/µm",
            label="min axial stiffness (kN/µm)",
            short_label="min k_n",
            sense="max",
            description=(
                f"Smallest stiffness along n at the specimen joint Q {_GLI_SET}: 1 / ((n, 0)^T K^-1 (n, 0)) with "
                "K = J^T diag(k) J of the rig's leg model (the platform free to turn), the loading rod and the "
                "load cell in series (SPEC §11.3). Never above LSI. NaN where WSI = 0."
            ),
            accuracy=(
                "relative error < 1e-5 against the minimum over a 61 x 361 polar grid of the cap, the grid's "
                "values from K solved directly"
            ),
            abs_accuracy=None,
            rel_accuracy=1e-5,
            read=_field("min_axial_stiffness_kn_per_um"),
        ),
        IndexSpec(
            name="min_buckling_margin",
            unit="",
            label="min buckling margin",
            short_label="min P_cr/F",
            sense="max",
            description=(
                f"Smallest P_cr,i / F_i of the compressed legs (F_i > 0, with gravity, at the rig's test force "
                f"and test_force_sense) {_GLI_SET}; each leg a pinned-pinned stepped column, barrel then rod "
                "(SPEC §11.4). NaN where WSI = 0, where no leg is compressed, or without barrel and rod diameters."
            ),
            accuracy=(
                "relative error < 1e-3 against the minimum over a 61 x 361 polar grid of the cap (as GLI); "
                "P_cr within 0.5 % of a beam finite-element eigenvalue solution and pi^2 EI / l^2 for a uniform "
                "column"
            ),
            abs_accuracy=None,
            rel_accuracy=1e-3,
            read=_field("min_buckling_margin"),
        ),
    )
}
assert tuple(INDICES) == INDEX_NAMES + STUDY_INDEX_NAMES


def index_values(indices: Indices, names: Iterable[str] | None = None) -> dict[str, np.ndarray]:
    """The indices of a computed batch by name, in registry order.

    Parameters
    ----------
    indices : Indices
        From :func:`~hexaload.model.indices.compute_indices`.
    names : iterable of str, optional
        Which indices (keys of :data:`INDICES`); all by default.

    Returns
    -------
    dict of str to ndarray
        Float arrays of the batch shape.
    """
    if names is None:
        keys = list(INDICES)
    else:
        keys = list(names)
        unknown = [k for k in keys if k not in INDICES]
        if unknown:
            raise ValueError(f"names must be among {', '.join(INDICES)}, got {', '.join(repr(k) for k in unknown)}")
    return {k: INDICES[k].read(indices) for k in keys}
