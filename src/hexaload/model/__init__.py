"""The 6-UPS mechanism model (SPEC §1-5, §11): pure functions over batched numpy arrays.

Conventions: SPEC units at the boundary (mm, deg, N; stiffness kN/um), radians inside.
A :class:`Mechanism` has a batch shape ``D`` (designs); pose arrays have shape ``D + P``.
"""

from hexaload.model.bodies import BODY_NAMES, PAIRS, body_segments, clearances, pair_name
from hexaload.model.design import (
    BUILTIN_DESIGNS,
    GENE_BOUNDS,
    GENE_NAMES,
    GENE_UNITS,
    GENE_VALIDITY,
    RIG_PARAMETER_NAMES,
    Design,
    Rig,
    check_design_array,
    check_rig_arrays,
    parse_design,
)
from hexaload.model.feasibility import CONSTRAINTS, Feasibility, check_poses, first_violation, inverse_condition
from hexaload.model.geometry import Mechanism, mechanism
from hexaload.model.indices import LIMIT_NAMES, IndexSettings, Indices, compute_indices, workspace_boundary
from hexaload.model.kinematics import (
    ForwardResult,
    forward_kinematics,
    jacobian,
    leg_lengths,
    leg_vectors,
    loading_pose,
    pose_from_vector,
    pose_to_vector,
)
from hexaload.model.legs import critical_load, critical_loads, oil_stiffness
from hexaload.model.pose import PoseState, pose_state
from hexaload.model.registry import INDICES, IndexSpec, index_values
from hexaload.model.rotations import direction, rotation_tilt_torsion, rotation_zxz, zxz_from_rotation
from hexaload.model.statics import (
    axial_stiffness,
    buckling_margins,
    gravity_wrench,
    leg_forces,
    leg_stiffnesses,
    load_index,
    local_stiffness_matrix,
    rod_wrench,
    static_leg_forces,
    stiffness_index,
    stiffness_matrix,
    wrench_from_leg_forces,
)

__all__ = [
    "BODY_NAMES",
    "BUILTIN_DESIGNS",
    "CONSTRAINTS",
    "GENE_BOUNDS",
    "GENE_NAMES",
    "GENE_UNITS",
    "GENE_VALIDITY",
    "INDICES",
    "LIMIT_NAMES",
    "PAIRS",
    "PoseState",
    "RIG_PARAMETER_NAMES",
    "Design",
    "Feasibility",
    "ForwardResult",
    "IndexSettings",
    "IndexSpec",
    "Indices",
    "Mechanism",
    "Rig",
    "axial_stiffness",
    "body_segments",
    "buckling_margins",
    "check_design_array",
    "check_poses",
    "check_rig_arrays",
    "clearances",
    "compute_indices",
    "critical_load",
    "critical_loads",
    "direction",
    "first_violation",
    "forward_kinematics",
    "gravity_wrench",
    "index_values",
    "inverse_condition",
    "jacobian",
    "leg_forces",
    "leg_lengths",
    "leg_stiffnesses",
    "leg_vectors",
    "load_index",
    "loading_pose",
    "local_stiffness_matrix",
    "mechanism",
    "oil_stiffness",
    "pair_name",
    "parse_design",
    "pose_from_vector",
    "pose_state",
    "pose_to_vector",
    "rod_wrench",
    "rotation_tilt_torsion",
    "rotation_zxz",
    "static_leg_forces",
    "stiffness_index",
    "stiffness_matrix",
    "workspace_boundary",
    "wrench_from_leg_forces",
    "zxz_from_rotation",
]
