"""The domain vocabulary: names, symbols, units and labels of the genes and the indices.

Every table column, CSV header, JSON key, figure label and objective array of hexaload uses
these names, in these orders. Nothing here computes anything.
"""

from __future__ import annotations

__all__ = [
    "GENE_LABELS",
    "GENE_NAMES",
    "GENE_SYMBOLS",
    "GENE_UNITS",
    "INDEX_COLUMNS",
    "INDEX_KEYS",
    "INDEX_LABELS",
    "INDEX_NAMES",
    "INDEX_SENSES",
    "INDEX_SHORT_LABELS",
    "INDEX_UNITS",
    "OBJECTIVES",
    "OBJECTIVE_LABELS",
    "RIG_PARAMETER_NAMES",
    "RIG_PARAMETER_UNITS",
    "RIG_VECTOR_PARAMETERS",
    "STUDY_INDEX_NAMES",
]

#: Names of the five genes, in the order of the design vector (SPEC §1).
GENE_NAMES: tuple[str, ...] = ("rod_length", "theta_platform", "theta_base", "radius_ratio", "stroke")
#: Units of the genes at the interface (``""``: dimensionless).
GENE_UNITS: tuple[str, ...] = ("mm", "deg", "deg", "", "mm")
#: The paper's symbols of the genes (tables and figures).
GENE_SYMBOLS: dict[str, str] = {
    "rod_length": "L_rod",
    "theta_platform": "θ1",
    "theta_base": "θ2",
    "radius_ratio": "r/R",
    "stroke": "δl",
}
#: Axis labels of the genes: symbol and unit.
GENE_LABELS: dict[str, str] = {
    g: f"{GENE_SYMBOLS[g]} ({u})" if u else GENE_SYMBOLS[g] for g, u in zip(GENE_NAMES, GENE_UNITS, strict=True)
}

#: The full-model indices of SPEC §5, in the order of every objective array of the project.
INDEX_NAMES: tuple[str, ...] = ("wsi_deg", "gsi_kn_per_um", "gli")
#: The objectives of the paper's problem: the three indices, all maximised.
OBJECTIVES: tuple[str, ...] = INDEX_NAMES
#: Units of the indices.
INDEX_UNITS: dict[str, str] = {"wsi_deg": "deg", "gsi_kn_per_um": "kN/µm", "gli": ""}
#: Natural sense of each index (larger is better for all three).
INDEX_SENSES: dict[str, str] = {"wsi_deg": "max", "gsi_kn_per_um": "max", "gli": "max"}
#: Short keys of the indices (weighting schemes, ``eta.json``, single-objective tasks).
INDEX_KEYS: dict[str, str] = {"wsi_deg": "wsi", "gsi_kn_per_um": "gsi", "gli": "gli"}
#: Short labels (``WSI``) for text.
INDEX_SHORT_LABELS: dict[str, str] = {"wsi_deg": "WSI", "gsi_kn_per_um": "GSI", "gli": "GLI"}
#: Labels with units for tables and figure axes.
INDEX_LABELS: dict[str, str] = {"wsi_deg": "WSI (deg)", "gsi_kn_per_um": "GSI (kN/µm)", "gli": "GLI"}
#: Alias of :data:`INDEX_LABELS` for objective axes.
OBJECTIVE_LABELS: dict[str, str] = INDEX_LABELS

#: Columns that ``evaluate_designs`` returns: the indices and what limits the WSI.
INDEX_COLUMNS: tuple[str, ...] = (*INDEX_NAMES, "wsi_limit", "limit_azimuth_deg", "limit_leg")

#: The numeric rig parameters (SPEC §1), in this order; each may differ design by design in a
#: design study (SPEC §5a). ``loading_side`` is not numeric and stays one value per rig.
RIG_PARAMETER_NAMES: tuple[str, ...] = (
    "base_radius",
    "dead_length",
    "home_fraction",
    "u_joint_max",
    "s_joint_max",
    "leg_rigidity",
    "test_force",
    "min_inverse_condition",
    "psi_search_max",
    # the physical rig (SPEC §11): legs with a body, masses and gravity; a 3-vector parameter
    # (``gravity``, ``moving_com``) is three numeric parameters, one per component
    "barrel_length",
    "barrel_diameter",
    "bore_diameter",
    "rod_diameter",
    "loading_rod_diameter",
    "leg_clearance",
    "gravity_x",
    "gravity_y",
    "gravity_z",
    "moving_mass",
    "moving_com_x",
    "moving_com_y",
    "moving_com_z",
    "barrel_mass",
    "barrel_com",
    "rod_mass",
    "rod_com",
    # stiffness as the specimen sees it (SPEC §11.3): the hydraulic leg model, the loading rod
    # and the load cell in series
    "youngs_modulus",
    "u_joint_stiffness",
    "s_joint_stiffness",
    "oil_bulk_modulus",
    "dead_volume",
    "load_cell_stiffness",
)
#: The 3-vector rig parameters and their numeric components in :data:`RIG_PARAMETER_NAMES`.
RIG_VECTOR_PARAMETERS: dict[str, tuple[str, str, str]] = {
    "gravity": ("gravity_x", "gravity_y", "gravity_z"),
    "moving_com": ("moving_com_x", "moving_com_y", "moving_com_z"),
}
#: Units of the numeric rig parameters (``""``: dimensionless).
RIG_PARAMETER_UNITS: dict[str, str] = {
    "base_radius": "mm",
    "dead_length": "mm",
    "home_fraction": "",
    "u_joint_max": "deg",
    "s_joint_max": "deg",
    "leg_rigidity": "N",
    "test_force": "N",
    "min_inverse_condition": "",
    "psi_search_max": "deg",
    "barrel_length": "mm",
    "barrel_diameter": "mm",
    "bore_diameter": "mm",
    "rod_diameter": "mm",
    "loading_rod_diameter": "mm",
    "leg_clearance": "mm",
    "gravity_x": "m/s²",
    "gravity_y": "m/s²",
    "gravity_z": "m/s²",
    "moving_mass": "kg",
    "moving_com_x": "mm",
    "moving_com_y": "mm",
    "moving_com_z": "mm",
    "barrel_mass": "kg",
    "barrel_com": "mm",
    "rod_mass": "kg",
    "rod_com": "mm",
    "youngs_modulus": "N/mm²",
    "u_joint_stiffness": "kN/µm",
    "s_joint_stiffness": "kN/µm",
    "oil_bulk_modulus": "N/mm²",
    "dead_volume": "mm³",
    "load_cell_stiffness": "kN/µm",
}
assert tuple(RIG_PARAMETER_UNITS) == RIG_PARAMETER_NAMES

#: The further full-model indices for design studies (SPEC §5a), after :data:`INDEX_NAMES`;
#: their units, labels, senses and accuracy are declared in :mod:`hexaload.model.registry`.
STUDY_INDEX_NAMES: tuple[str, ...] = (
    "peak_leg_force_n",
    "min_lsi_kn_per_um",
    "min_inverse_condition",
    "home_height_mm",
    "min_leg_clearance_mm",
    "peak_push_force_n",
    "peak_pull_force_n",
    "min_axial_stiffness_kn_per_um",
    "min_buckling_margin",
)
