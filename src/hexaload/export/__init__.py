"""Export a design at a pose: a MuJoCo model (MJCF) and CAD files (glTF, STL, STEP).

=========================================  =================================================
:func:`rig_pose`, :class:`RigPose`         a design of a rig at one pose, base frame, mm
:func:`parse_pose`                         ``"home"`` or ``"PHI,PSI"`` (deg)
:func:`read_selected`                      the design and rig of a ``selected.json``
:func:`drawing_sizes`                      the diameters a drawing uses (nominal where 0)
:func:`mjcf_model`, :func:`write_mjcf`     the closed-chain MuJoCo model (SI units)
:func:`cad_parts`, :func:`gltf_scene`,     the rig's parts: glTF (also as bytes) and STL
:func:`gltf_bytes`, :func:`write_cad`,     through trimesh, STEP through build123d (the
:func:`step_compound`                      ``[cad]`` extra)
:func:`write_export`, :data:`FORMATS`      any format, written atomically
=========================================  =================================================

This layer depends on :mod:`hexaload.model`, :mod:`hexaload.io` and :mod:`hexaload.validation`
only; see ``docs/export.md``.
"""

from hexaload.export.cad import (
    CAD_EXTRA_HINT,
    CAD_FORMATS,
    CadExtraMissing,
    Part,
    cad_metadata,
    cad_parts,
    gltf_bytes,
    gltf_scene,
    step_available,
    step_compound,
    write_cad,
)
from hexaload.export.files import FORMATS, check_format, write_export
from hexaload.export.mjcf import MIN_INERTIA, MIN_MASS, MM_PER_M, mjcf_model, write_mjcf
from hexaload.export.rig import (
    POSE_HOME,
    DrawingSizes,
    RigPose,
    drawing_sizes,
    leg_frame,
    parse_pose,
    read_selected,
    rig_pose,
)

__all__ = [
    "CAD_EXTRA_HINT",
    "CAD_FORMATS",
    "FORMATS",
    "MIN_INERTIA",
    "MIN_MASS",
    "MM_PER_M",
    "POSE_HOME",
    "CadExtraMissing",
    "DrawingSizes",
    "Part",
    "RigPose",
    "cad_metadata",
    "cad_parts",
    "check_format",
    "drawing_sizes",
    "gltf_bytes",
    "gltf_scene",
    "leg_frame",
    "mjcf_model",
    "parse_pose",
    "read_selected",
    "rig_pose",
    "step_available",
    "step_compound",
    "write_cad",
    "write_export",
    "write_mjcf",
]
