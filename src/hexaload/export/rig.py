"""One design of a rig at one pose, resolved into what every export format draws (SPEC §1, §2, §11).

:func:`rig_pose` turns a design, a rig and a pose (``"home"`` or a loading direction
``phi, psi``) into a :class:`RigPose`: the platform pose ``(p, R)``, the joint centres ``B_i``,
``A_i`` and ``Q`` in the base frame, the leg lengths, the 13 bodies of
:data:`hexaload.model.bodies.BODY_NAMES` as segments with radii, and which conditions of SPEC §4
and §11.1 the pose violates. Lengths are mm, angles are given in degrees.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import ValidationError

from hexaload.io.config import format_validation_error
from hexaload.io.jsonio import read_json
from hexaload.model.bodies import BODY_NAMES, body_segments
from hexaload.model.design import Design, Rig
from hexaload.model.feasibility import CONSTRAINTS, check_poses
from hexaload.model.geometry import Mechanism, mechanism
from hexaload.model.kinematics import leg_lengths, loading_pose
from hexaload.validation import ParameterError, check_real

__all__ = ["POSE_HOME", "DrawingSizes", "RigPose", "drawing_sizes", "leg_frame", "parse_pose", "read_selected", "rig_pose"]

#: The pose keyword of the home pose (the loading pose psi = 0: R = I, P at the home height).
POSE_HOME = "home"

#: Largest polar angle of a pose, deg (a loading direction on the upper half sphere).
PSI_MAX_DEG = 90.0
#: Range of the azimuth of a pose, deg.
PHI_RANGE_DEG = 360.0


def parse_pose(text: str, *, name: str = "pose") -> tuple[float, float] | str:
    """``"home"`` or ``"PHI,PSI"`` (degrees) -> :data:`POSE_HOME` or ``(phi_deg, psi_deg)``.

    Raises
    ------
    ParameterError
        Not ``home`` and not two comma-separated numbers, or a number out of range
        (``phi`` in [-360, 360] deg, ``psi`` in [0, 90] deg).
    """
    raw = str(text).strip()
    if raw.lower() == POSE_HOME:
        return POSE_HOME
    parts = [s.strip() for s in raw.split(",")]
    form = f"{name} must be 'home' or PHI,PSI (two numbers in degrees, e.g. 30,15), got {text!r}"
    if len(parts) != 2:
        raise ParameterError(name, form)
    try:
        phi, psi = (float(s) for s in parts)
    except ValueError:
        raise ParameterError(name, form) from None
    try:
        phi = check_real(phi, f"{name} phi", -PHI_RANGE_DEG, PHI_RANGE_DEG, unit="deg")
        psi = check_real(psi, f"{name} psi", 0.0, PSI_MAX_DEG, unit="deg")
    except ParameterError as exc:
        raise ParameterError(name, str(exc)) from None
    return phi, psi


@dataclass(frozen=True, eq=False)
class RigPose:
    """A design of a rig at one pose, in the base frame (mm).

    Attributes
    ----------
    design : Design
    rig : Rig
    mech : Mechanism
        The design's mechanism (batch shape ``()``).
    pose : str
        ``"home"`` or ``"PHI,PSI"`` (deg) as given.
    phi_deg, psi_deg : float
        The loading direction ``n(psi, phi)`` of the pose (0, 0 at home).
    position : ndarray, shape (3,)
        Platform centre P, mm.
    rotation : ndarray, shape (3, 3)
        Platform orientation R (columns: the platform axes in the base frame; the third is n).
    base_joints, platform_joints : ndarray, shape (6, 3)
        B_i and A_i (world), mm.
    specimen_point : ndarray, shape (3,)
        Q, mm.
    lengths : ndarray, shape (6,)
        Leg lengths ``|A_i - B_i|``, mm.
    start, end : ndarray, shape (13, 3)
        The bodies of :data:`~hexaload.model.bodies.BODY_NAMES` as segments (mm):
        barrel ``B_i -> B_i + c s_i``, rod ``-> A_i``, loading rod ``P -> Q``.
    radius : ndarray, shape (13,)
        The rig's radii of those bodies, mm (0: not set).
    violations : tuple of str
        Conditions of SPEC §4 and §11.1 the pose violates (names of
        :data:`~hexaload.model.feasibility.CONSTRAINTS`); empty for a feasible pose.
    """

    design: Design
    rig: Rig
    mech: Mechanism
    pose: str
    phi_deg: float
    psi_deg: float
    position: np.ndarray
    rotation: np.ndarray
    base_joints: np.ndarray
    platform_joints: np.ndarray
    specimen_point: np.ndarray
    lengths: np.ndarray
    start: np.ndarray
    end: np.ndarray
    radius: np.ndarray
    violations: tuple[str, ...]

    @property
    def feasible(self) -> bool:
        """The pose meets every condition of SPEC §4 and §11.1."""
        return not self.violations

    @property
    def axes(self) -> np.ndarray:
        """Unit leg axes ``s_i`` (B_i -> A_i), shape (6, 3)."""
        v = self.platform_joints - self.base_joints
        return v / np.linalg.norm(v, axis=-1, keepdims=True)

    def body(self, name: str) -> tuple[np.ndarray, np.ndarray, float]:
        """Segment start, end (mm) and rig radius of body ``name`` of ``BODY_NAMES``."""
        k = BODY_NAMES.index(name)
        return self.start[k], self.end[k], float(self.radius[k])

    def describe(self) -> dict[str, Any]:
        """A JSON-ready summary: genes, pose, units, feasibility."""
        return {
            "design": self.design.model_dump(),
            "pose": self.pose,
            "phi_deg": self.phi_deg,
            "psi_deg": self.psi_deg,
            "feasible": self.feasible,
            "violations": list(self.violations),
        }


def rig_pose(design: Design, rig: Rig | None = None, *, pose: str | tuple[float, float] = POSE_HOME) -> RigPose:
    """Resolve a design of ``rig`` at ``pose`` (see :class:`RigPose`).

    Parameters
    ----------
    design : Design
    rig : Rig, optional
        The default rig if omitted.
    pose : str or (float, float)
        ``"home"``, ``"PHI,PSI"`` (deg) or a pair ``(phi_deg, psi_deg)``.

    Raises
    ------
    ParameterError
        A malformed pose; a design with no home pose; legs whose bodies do not fit the design
        (``barrel_length`` not below ``l_min``).
    """
    rig = Rig() if rig is None else rig
    if isinstance(pose, str):
        parsed = parse_pose(pose)
        text = POSE_HOME if parsed == POSE_HOME else ",".join(s.strip() for s in pose.split(","))
    else:
        parsed = parse_pose(",".join(repr(float(v)) for v in pose))
        text = f"{float(pose[0])!r},{float(pose[1])!r}"
    mech = mechanism(design, rig)
    if not bool(mech.has_home):
        raise ParameterError(
            "design", f"design has no home pose: the home leg length {float(mech.l_home):g} mm is shorter than the "
            "horizontal offset of its joints"
        )
    c, lmin = float(mech.barrel_length), float(mech.l_min)
    if not c < lmin:
        raise ParameterError(
            "barrel_length", f"barrel_length must be below l_min = {lmin!r} mm for this design, got {c!r}"
        )
    if parsed == POSE_HOME:
        phi_deg = psi_deg = 0.0
        p = np.array(mech.home_position, dtype=float)
        R = np.eye(3)
    else:
        phi_deg, psi_deg = parsed
        p, R = loading_pose(mech, math.radians(psi_deg), math.radians(phi_deg))
        p, R = np.array(p), np.array(R)
    start, end, radius = body_segments(mech, p, R)
    feas = check_poses(mech, p, R)
    bad = tuple(name for name, v in zip(CONSTRAINTS, feas.violations, strict=True) if bool(v))
    a = end[1:12:2]  # A_i: the rods' ends
    q = end[12]
    return RigPose(
        design=design,
        rig=rig,
        mech=mech,
        pose=text,
        phi_deg=float(phi_deg),
        psi_deg=float(psi_deg),
        position=p,
        rotation=R,
        base_joints=np.array(mech.base_joints, dtype=float),
        platform_joints=np.array(a),
        specimen_point=np.array(q),
        lengths=np.array(leg_lengths(mech, p, R)),
        start=np.array(start),
        end=np.array(end),
        radius=np.array(radius),
        violations=bad,
    )


def read_selected(path: str | Path) -> tuple[Design, Rig]:
    """The design and rig of a ``selected.json`` written by ``hexaload design`` (or ``select --study``).

    Raises
    ------
    ValueError
        No such file, malformed JSON, or no selected design in it.
    """
    path = Path(path)
    if not path.is_file():
        raise ParameterError("selected", f"selected {path}: no such file")
    doc = read_json(path, missing=f"selected {path}: no such file")
    if not isinstance(doc, dict) or doc.get("status") != "selected":
        status = doc.get("status") if isinstance(doc, dict) else None
        raise ParameterError("selected", f"selected {path}: no selected design in it (status {status!r})")
    if not isinstance(doc.get("genes"), dict) or not isinstance(doc.get("rig"), dict):
        raise ParameterError("selected", f"selected {path}: needs the objects 'genes' and 'rig'")
    try:
        design = Design(**doc["genes"])
    except ValidationError as exc:
        raise ParameterError("selected", f"selected {path} genes: {format_validation_error(exc)}") from None
    rig = Rig.from_mapping(doc["rig"], source=f"{path} rig")
    return design, rig


@dataclass(frozen=True)
class DrawingSizes:
    """Diameters and thicknesses a drawing of the rig uses, mm.

    A body whose diameter the rig leaves at 0 (a line in the model) is drawn with a nominal
    diameter; :attr:`nominal` names those bodies. The joints, the plates and the specimen joint
    have no size in the model: they are always drawn at the sizes here.

    Attributes
    ----------
    barrel, rod, loading_rod : float
        Drawn diameters: the rig's, or nominal ones: barrel ``R / 10`` (``R`` the largest base
        joint radius; twice the rod's when only the rod is set), rod half the barrel's, loading
        rod the rod's.
    joint : float
        Diameter of the joint spheres at B_i and A_i: 1.2 x the barrel's.
    specimen_joint : float
        Diameter of the sphere at Q: 2 x the loading rod's.
    plate : float
        Thickness of the base and platform plates: half the barrel's diameter.
    base_plate_radius, platform_plate_radius : float
        The joint circles' radii (largest joint radius) plus the joint spheres' radius.
    nominal : tuple of str
        Which of ``barrel``, ``rod``, ``loading_rod`` are nominal.
    """

    barrel: float
    rod: float
    loading_rod: float
    joint: float
    specimen_joint: float
    plate: float
    base_plate_radius: float
    platform_plate_radius: float
    nominal: tuple[str, ...]

    def describe(self) -> dict[str, Any]:
        """JSON-ready: every size (mm) and which diameters are nominal."""
        return {
            "barrel_diameter_mm": self.barrel,
            "rod_diameter_mm": self.rod,
            "loading_rod_diameter_mm": self.loading_rod,
            "joint_diameter_mm": self.joint,
            "specimen_joint_diameter_mm": self.specimen_joint,
            "plate_thickness_mm": self.plate,
            "base_plate_radius_mm": self.base_plate_radius,
            "platform_plate_radius_mm": self.platform_plate_radius,
            "nominal": list(self.nominal),
            "note": "diameters listed in 'nominal' are 0 in the rig (lines in the model) and drawn at these "
            "nominal sizes; joints, plates and the specimen joint have no size in the model",
        }


def drawing_sizes(rp: RigPose) -> DrawingSizes:
    """The :class:`DrawingSizes` of a rig at a pose."""
    rig = rp.rig
    base_r = float(np.max(np.linalg.norm(rp.base_joints[:, :2], axis=-1)))
    platform_r = float(np.max(np.linalg.norm(rp.mech.platform_joints[:, :2], axis=-1)))
    nominal = []
    if rig.barrel_diameter > 0:
        barrel = float(rig.barrel_diameter)
    else:
        barrel = 2.0 * rig.rod_diameter if rig.rod_diameter > 0 else 0.1 * base_r
        nominal.append("barrel")
    if rig.rod_diameter > 0:
        rod = float(rig.rod_diameter)
    else:
        rod = 0.5 * barrel
        nominal.append("rod")
    if rig.loading_rod_diameter > 0:
        loading = float(rig.loading_rod_diameter)
    else:
        loading = rod
        nominal.append("loading_rod")
    joint = 1.2 * barrel
    return DrawingSizes(
        barrel=barrel,
        rod=rod,
        loading_rod=loading,
        joint=joint,
        specimen_joint=2.0 * loading,
        plate=0.5 * barrel,
        base_plate_radius=base_r + 0.5 * joint,
        platform_plate_radius=platform_r + 0.5 * joint,
        nominal=tuple(nominal),
    )


def leg_frame(s: np.ndarray) -> np.ndarray:
    """Orthonormal frame of a leg (columns x, y, z) with z = ``s``.

    x is horizontal (``e_z x s`` normalised; ``e_x`` for a vertical leg), y = z x x.
    """
    s = np.asarray(s, dtype=float)
    s = s / np.linalg.norm(s)
    x = np.cross([0.0, 0.0, 1.0], s)
    nx = np.linalg.norm(x)
    x = np.array([1.0, 0.0, 0.0]) if nx < 1e-12 else x / nx
    x = x - s * (x @ s)
    x = x / np.linalg.norm(x)
    y = np.cross(s, x)
    return np.stack([x, y, s], axis=-1)
