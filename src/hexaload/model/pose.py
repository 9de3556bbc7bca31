"""Everything about one loaded pose of one design (``hexaload pose``): kinematics, the leg forces
with gravity, the bodies' clearances and each feasibility condition of SPEC §4 and §11.1.

A rig engineer checks a pose here before trusting an index: the numbers are those the indices
are made of (the batched numpy model, not the search kernel), in SPEC units.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from hexaload.model.bodies import BODY_NAMES, body_segments, pair_name
from hexaload.model.feasibility import check_poses
from hexaload.model.geometry import Mechanism
from hexaload.model.kinematics import loading_pose, world_platform_joints
from hexaload.model.legs import critical_loads, oil_stiffness
from hexaload.model.statics import (
    axial_stiffness,
    gravity_wrench,
    leg_stiffnesses,
    load_index,
    static_leg_forces,
    stiffness_index,
)

__all__ = ["PoseState", "pose_state"]

#: Test force sign of each sense of ``test_force_sense``.
_SENSE_SIGNS: dict[str, tuple[tuple[str, float], ...]] = {
    "push": (("push", 1.0),),
    "pull": (("pull", -1.0),),
    "both": (("push", 1.0), ("pull", -1.0)),
}


@dataclass(frozen=True)
class PoseState:
    """One loaded pose of one design (SPEC units: mm, deg, N).

    Attributes
    ----------
    psi_deg, phi_deg : float
        Polar angle and azimuth of the loading direction n.
    position_mm : ndarray, shape (3,)
        Platform centre P.
    rotation : ndarray, shape (3, 3)
        Platform orientation R (columns: the platform axes in the base frame; the third is n).
    leg_lengths_mm : ndarray, shape (6,)
    leg_forces_n : dict of str to ndarray, shape (6,)
        Leg forces holding the pose against the test force and gravity, per sense of the
        rig's ``test_force_sense`` (``"push"`` and/or ``"pull"``); positive pushes the
        platform (the actuator in compression).
    weight_wrench : ndarray, shape (6,)
        Weight of the moving mass and the legs on the platform, (N, N mm about P).
    load_index : float
        LLI = f / max_i |F_i| without gravity (SPEC §5).
    base_joints_mm, platform_joints_mm : ndarray, shape (6, 3)
        B_i and A_i in the base frame.
    specimen_point_mm : ndarray, shape (3,)
        Q, the far end of the loading rod.
    body_start_mm, body_end_mm : ndarray, shape (13, 3)
        The capsule segments of the bodies (:data:`~hexaload.model.bodies.BODY_NAMES`).
    body_radius_mm : ndarray, shape (13,)
    clearances_mm : ndarray, shape (72,)
        Clearance of every body pair (:data:`~hexaload.model.bodies.PAIRS`).
    u_joint_deg, s_joint_deg : ndarray, shape (6,)
        Angle of each leg to the base normal and to the platform normal.
    inverse_condition : float
        sigma_min / sigma_max of the normalised Jacobian.
    leg_stiffness_kn_per_um : ndarray, shape (6,)
        k_i of the rig's leg model (SPEC §11.3).
    oil_stiffness_kn_per_um : ndarray, shape (6,) or None
        k_oil,i of the closed oil columns (``leg_model = "hydraulic"``), else None.
    lsi_kn_per_um, axial_stiffness_kn_per_um : float
        LSI (the platform's rotations held) and the stiffness along n at Q (free to turn, the
        loading rod and load cell in series).
    critical_load_n : ndarray, shape (6,)
        P_cr,i of each leg as a stepped column (NaN without barrel and rod diameters).
    buckling_margin : dict of str to ndarray, shape (6,)
        P_cr,i / F_i per sense (inf for a leg in tension).
    conditions : dict
        Each condition of SPEC §4 and §11.1 (and whether the bodies fit the design): ``ok``,
        the limit and the offending legs or pairs.
    feasible : bool
        Every condition holds.
    """

    psi_deg: float
    phi_deg: float
    position_mm: np.ndarray
    rotation: np.ndarray
    leg_lengths_mm: np.ndarray
    leg_forces_n: dict[str, np.ndarray]
    weight_wrench: np.ndarray
    load_index: float
    base_joints_mm: np.ndarray
    platform_joints_mm: np.ndarray
    specimen_point_mm: np.ndarray
    body_start_mm: np.ndarray
    body_end_mm: np.ndarray
    body_radius_mm: np.ndarray
    clearances_mm: np.ndarray
    u_joint_deg: np.ndarray
    s_joint_deg: np.ndarray
    inverse_condition: float
    leg_stiffness_kn_per_um: np.ndarray
    oil_stiffness_kn_per_um: np.ndarray | None
    lsi_kn_per_um: float
    axial_stiffness_kn_per_um: float
    critical_load_n: np.ndarray
    buckling_margin: dict[str, np.ndarray]
    conditions: dict[str, dict[str, Any]]
    feasible: bool

    @property
    def min_clearance(self) -> tuple[float, str]:
        """The smallest pair clearance (mm) and the pair's two bodies."""
        k = int(np.argmin(self.clearances_mm))
        return float(self.clearances_mm[k]), pair_name(k)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (lists of plain floats; the pairs by name)."""
        clear, pair = self.min_clearance
        return {
            "psi_deg": self.psi_deg,
            "phi_deg": self.phi_deg,
            "position_mm": self.position_mm.tolist(),
            "rotation": self.rotation.tolist(),
            "direction": self.rotation[:, 2].tolist(),
            "leg_lengths_mm": self.leg_lengths_mm.tolist(),
            "leg_forces_n": {k: v.tolist() for k, v in self.leg_forces_n.items()},
            "weight_wrench": {"force_n": self.weight_wrench[:3].tolist(), "moment_n_mm": self.weight_wrench[3:].tolist()},
            "load_index": self.load_index,
            "base_joints_mm": self.base_joints_mm.tolist(),
            "platform_joints_mm": self.platform_joints_mm.tolist(),
            "specimen_point_mm": self.specimen_point_mm.tolist(),
            "bodies": {
                name: {"start_mm": s.tolist(), "end_mm": e.tolist(), "radius_mm": float(r)}
                for name, s, e, r in zip(BODY_NAMES, self.body_start_mm, self.body_end_mm, self.body_radius_mm, strict=True)
            },
            "clearances_mm": {pair_name(k): float(c) for k, c in enumerate(self.clearances_mm)},
            "min_clearance_mm": clear,
            "min_clearance_pair": pair,
            "u_joint_deg": self.u_joint_deg.tolist(),
            "s_joint_deg": self.s_joint_deg.tolist(),
            "inverse_condition": self.inverse_condition,
            "leg_stiffness_kn_per_um": self.leg_stiffness_kn_per_um.tolist(),
            "oil_stiffness_kn_per_um": None if self.oil_stiffness_kn_per_um is None else self.oil_stiffness_kn_per_um.tolist(),
            "lsi_kn_per_um": self.lsi_kn_per_um,
            "axial_stiffness_kn_per_um": self.axial_stiffness_kn_per_um,
            "critical_load_n": self.critical_load_n.tolist(),
            "buckling_margin": {k: v.tolist() for k, v in self.buckling_margin.items()},
            "conditions": self.conditions,
            "feasible": self.feasible,
        }


def _legs(mask) -> list[int]:
    return [int(i) + 1 for i in np.flatnonzero(mask)]


def pose_state(mech: Mechanism, psi, phi) -> PoseState:
    """The loaded pose ``n(psi, phi)`` of one design (SPEC §2), with every quantity of
    :class:`PoseState`.

    Parameters
    ----------
    mech : Mechanism
        Batch shape ``()`` (one design).
    psi, phi : float
        Polar angle and azimuth of the loading direction, rad.

    Returns
    -------
    PoseState
    """
    if mech.batch_shape != ():
        raise ValueError(f"mech must be one design (batch shape ()), got batch shape {mech.batch_shape}")
    p, R = loading_pose(mech, float(psi), float(phi))
    feas = check_poses(mech, p, R)
    a_world = p + world_platform_joints(mech, p, R)
    v = a_world - mech.base_joints
    length = np.linalg.norm(v, axis=-1)
    s = v / length[:, None]
    f = float(mech.test_force)
    forces = {name: static_leg_forces(mech, p, R, sign * f) for name, sign in _SENSE_SIGNS[mech.force_sense]}
    start, end, radius = body_segments(mech, p, R)
    u_deg = np.rad2deg(np.arccos(np.clip(s[:, 2], -1.0, 1.0)))
    s_deg = np.rad2deg(np.arccos(np.clip(s @ R[:, 2], -1.0, 1.0)))
    clear = feas.clearance
    body = bool(mech.has_body)
    conditions: dict[str, dict[str, Any]] = {
        "leg_too_short": {"ok": not feas.leg_too_short.any(), "limit_mm": float(mech.l_min), "legs": _legs(feas.leg_too_short)},
        "leg_too_long": {"ok": not feas.leg_too_long.any(), "limit_mm": float(mech.l_max), "legs": _legs(feas.leg_too_long)},
        "u_joint": {"ok": not feas.u_joint.any(), "limit_deg": float(mech.rig_value("u_joint_max")), "legs": _legs(feas.u_joint)},
        "s_joint": {"ok": not feas.s_joint.any(), "limit_deg": float(mech.rig_value("s_joint_max")), "legs": _legs(feas.s_joint)},
        "leg_interference": {
            "ok": not feas.leg_interference.any(),
            "condition": body,
            "limit_mm": float(mech.leg_clearance),
            "pairs": [pair_name(int(k)) for k in np.flatnonzero(feas.leg_interference)],
        },
        "singular": {
            "ok": not bool(feas.singular),
            "limit": float(mech.min_inverse_condition),
            "value": float(feas.inverse_condition),
        },
        "bodies_fit": {
            "ok": bool(mech.fits),
            "barrel_length_mm": float(mech.barrel_length),
            "l_min_mm": float(mech.l_min),
        },
    }
    feasible = bool(feas.feasible) and bool(mech.fits)
    pcr = critical_loads(mech, length)
    with np.errstate(divide="ignore", invalid="ignore"):
        margins = {k: np.where(F > 0, pcr / F, np.where(np.isnan(pcr), np.nan, np.inf)) for k, F in forces.items()}
    return PoseState(
        psi_deg=float(np.rad2deg(psi)),
        phi_deg=float(np.rad2deg(phi)),
        position_mm=np.asarray(p, dtype=float),
        rotation=np.asarray(R, dtype=float),
        leg_lengths_mm=length,
        leg_forces_n=forces,
        weight_wrench=gravity_wrench(mech, p, R),
        load_index=float(load_index(mech, p, R)),
        base_joints_mm=np.array(mech.base_joints, dtype=float),
        platform_joints_mm=a_world,
        specimen_point_mm=end[12],
        body_start_mm=start,
        body_end_mm=end,
        body_radius_mm=radius,
        clearances_mm=clear,
        u_joint_deg=u_deg,
        s_joint_deg=s_deg,
        inverse_condition=float(feas.inverse_condition),
        leg_stiffness_kn_per_um=leg_stiffnesses(mech, length) / 1e6,
        oil_stiffness_kn_per_um=oil_stiffness(mech, length) / 1e6 if mech.leg_model == "hydraulic" else None,
        lsi_kn_per_um=float(stiffness_index(mech, p, R)),
        axial_stiffness_kn_per_um=float(axial_stiffness(mech, p, R)),
        critical_load_n=pcr,
        buckling_margin=margins,
        conditions=conditions,
        feasible=feasible,
    )
