"""Pose correction for the next pass: remove the systematic direction error of a measured pass.

Method (first order, model-free). For every valid row ``k`` of the measured log, with ``a_k``
the rod axis of the plan's commanded pose (``R e_z`` of ``alpha_deg, beta_deg, gamma_deg``) and
``m_k = F_meas / |F_meas|``, the error is the rotation vector of the smallest rotation taking
``a_k`` to ``m_k``::

    eps_k = atan2(|a_k x m_k|, a_k . m_k) (a_k x m_k) / |a_k x m_k|

The systematic part is its weighted mean over a *group* of rows, ``eps_g = sum w eps / sum w``
with ``w = F_cmd^2`` (the noise of a direction reading falls as 1 / F): by default the group is
a direction of the test matrix (all force levels and passes of one ``(phi, psi)``: the pose is
the same), or with ``group = "condition"`` one condition (its passes). The rig is modelled as
turning the commanded axis by that rotation, so the corrected commanded axis that should give
the target direction ``n`` is::

    a' = exp(-[eps_g]x) n

(for a fixed rotation the residual is second order in its angle: 0.5 deg leaves ~0.002 deg).
The corrected pose is the loading-sphere pose of ``a'`` (SPEC §2: the specimen joint Q stays
where it is, zero torsion); its leg set-points (inverse kinematics), predicted leg forces
(``W = F (a', 0)``) and feasibility (SPEC §4) are recomputed. Applying the correction again to a
corrected plan and its log composes (``a_k`` is then the corrected axis).

Flags (column ``correction``): ``ok``; ``no-data`` (no valid row in the group: the pose is
kept); ``too-large`` (the correction exceeds ``max_correction_deg``: kept, never clipped);
``infeasible`` (the corrected pose violates a SPEC §4 constraint or the stroke: written as
computed, with the plan's usual ``out_of_stroke``/``infeasible``/``flags`` columns, never clipped).

A sensor misalignment cannot be told apart from a true direction error in a log: correcting it
through the pose makes the *measured* direction agree while the *applied* force turns away by
the misalignment. Correct a pass only for errors known to be of the rig (pose, legs), or after
checking the sensor alignment.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from hexaload.campaign.analysis import read_log
from hexaload.campaign.plan import PlanFile, read_plan, setpoint_columns
from hexaload.campaign.plan_poses import read_plan_poses
from hexaload.model import CONSTRAINTS, check_poses, jacobian, leg_forces, loading_pose, rod_wrench
from hexaload.model.identification import leg_readings
from hexaload.model.rotations import direction_angles, rotation_from_axis_angle
from hexaload.validation import check_option, check_real

__all__ = ["GROUPS", "Correction", "correct_plan", "error_vectors", "is_corrected_plan", "write_corrected_plan"]

GROUPS = ("direction", "condition")


def error_vectors(axis, measured) -> np.ndarray:
    """Rotation vectors (rad) of the smallest rotations taking ``axis`` onto ``measured``, shape (M, 3)."""
    a = np.asarray(axis, dtype=float)
    m = np.asarray(measured, dtype=float)
    a = a / np.linalg.norm(a, axis=-1, keepdims=True)
    m = m / np.linalg.norm(m, axis=-1, keepdims=True)
    c = np.cross(a, m)
    s = np.linalg.norm(c, axis=-1)
    ang = np.arctan2(s, np.sum(a * m, axis=-1))
    with np.errstate(invalid="ignore", divide="ignore"):
        u = np.where(s[..., None] > 0, c / s[..., None], 0.0)
    return ang[..., None] * u


@dataclass(frozen=True)
class Correction:
    """A corrected plan (arrays of length N, plan order)."""

    plan: PlanFile
    measured: Path
    group: str
    max_correction_deg: float
    target: np.ndarray  # (N, 3) the test matrix's direction n
    axis_before: np.ndarray  # (N, 3) commanded axis of the input plan
    axis: np.ndarray  # (N, 3) corrected commanded axis
    position: np.ndarray  # (N, 3)
    rotation: np.ndarray  # (N, 3, 3)
    setpoints: np.ndarray  # (N, 6)
    leg_forces: np.ndarray  # (N, 6)
    error_deg: np.ndarray  # (N,) |eps_g| estimated for the group, deg (NaN: no data)
    rows: np.ndarray  # (N,) valid log rows in the group
    correction_deg: np.ndarray  # (N,) angle(a', n)
    status: list[str]
    out_of_stroke: np.ndarray
    infeasible: np.ndarray
    flags: list[str]
    l_min: float
    l_max: float

    def counts(self) -> dict[str, int]:
        out = {"conditions": len(self.status)}
        for s in ("ok", "no-data", "too-large", "infeasible"):
            out[s] = sum(1 for x in self.status if x == s)
        return out

    def columns(self) -> dict[str, Any]:
        psi, phi = direction_angles(self.axis)
        cols = setpoint_columns(self.plan.conditions, direction=self.target, position=self.position,
                                psi_deg=np.degrees(psi), phi_deg=np.degrees(phi), setpoints=self.setpoints,
                                leg_forces=self.leg_forces, out_of_stroke=self.out_of_stroke,
                                over_rating=np.zeros(len(self.status), dtype=bool), infeasible=self.infeasible,
                                flags=self.flags)
        cols["pose_nx"], cols["pose_ny"], cols["pose_nz"] = self.axis[:, 0], self.axis[:, 1], self.axis[:, 2]
        cols["measured_error_deg"] = self.error_deg
        cols["estimate_rows"] = self.rows
        cols["correction_deg"] = self.correction_deg
        cols["correction"] = list(self.status)
        return cols


def correct_plan(plan: PlanFile | str | Path, measured: str | Path, mech, *, group: str = "direction", max_correction_deg: float = 2.0, rating_N: float | None = None) -> Correction:
    """The plan of the next pass, corrected for the systematic direction error of ``measured``.

    Parameters
    ----------
    plan : PlanFile or path
        The plan the measured pass was run with (a ``campaign plan`` or a corrected plan).
    measured : path
        Its per-condition log (``campaign analyze``'s schema); missing conditions are allowed.
    mech : Mechanism
        The design and rig of the plan (its set-points are checked against them).
    group : {"direction", "condition"}
        Rows pooled into one correction (see the module docstring).
    max_correction_deg : float
        Larger corrections are flagged ``too-large`` and not applied, deg (> 0).
    rating_N : float, optional
        Actuator rating for the ``over_rating`` flag of the corrected plan.
    """
    from hexaload.campaign.bench import check_plan_matches

    group = check_option(group, "group", GROUPS)
    max_correction_deg = check_real(max_correction_deg, "max_correction_deg", 0.0, 90.0, closed="right", unit="deg")
    plan = plan if isinstance(plan, PlanFile) else read_plan(plan)
    p0, R0 = read_plan_poses(plan.path)
    check_plan_matches(mech, plan, commanded=(p0, R0))
    c = plan.conditions
    N = len(c)
    log = read_log(measured, c)
    idx = c.index_of()
    rows = np.array([idx[int(k)] for k in log.condition], dtype=int)
    a_before = R0[:, :, 2]
    eps = error_vectors(a_before[rows], log.measured)
    w = log.force_cmd**2
    if group == "direction":
        keys = np.stack([c.phi_deg, c.psi_deg], axis=-1)
    else:
        keys = np.stack([c.phi_deg, c.psi_deg, c.force_N], axis=-1)
    _, gid = np.unique(keys, axis=0, return_inverse=True)
    gid = gid.reshape(-1)
    G = int(gid.max()) + 1
    wsum = np.bincount(gid[rows], weights=w, minlength=G)
    esum = np.stack([np.bincount(gid[rows], weights=w * eps[:, j], minlength=G) for j in range(3)], axis=-1)
    count = np.bincount(gid[rows], minlength=G)
    with np.errstate(invalid="ignore", divide="ignore"):
        eps_g = esum / wsum[:, None]
    e = eps_g[gid]  # (N, 3)
    n_rows = count[gid]
    target = plan.direction / np.linalg.norm(plan.direction, axis=-1, keepdims=True)
    have = n_rows > 0
    axis = np.array(a_before)
    new = np.einsum("nij,nj->ni", rotation_from_axis_angle(-np.where(have[:, None], e, 0.0)), target)
    corr_deg = np.degrees(np.arctan2(np.linalg.norm(np.cross(new, target), axis=-1), np.sum(new * target, axis=-1)))
    too_large = have & (corr_deg > max_correction_deg)
    apply = have & ~too_large
    axis[apply] = new[apply]
    psi, phi = direction_angles(axis)
    p, R = loading_pose(mech, psi, phi)
    p, R = np.array(p), np.array(R)
    keep = ~apply  # poses kept as in the input plan
    p[keep], R[keep] = p0[keep], R0[keep]
    lengths = leg_readings(mech, p, R)  # set-points: |l_i| - o_i (SPEC §12)
    F = leg_forces(jacobian(mech, p, R), rod_wrench(R[:, :, 2], c.force_N))
    feas = check_poses(mech, p, R)
    out_of_stroke = (feas.leg_too_short | feas.leg_too_long).any(axis=-1)
    viol = feas.violations
    infeasible = viol.any(axis=-1)
    over = np.zeros(N, dtype=bool) if rating_N is None else (np.abs(F) > rating_N).any(axis=-1)
    status, flags = [], []
    for i in range(N):
        parts = []
        legs = [str(j + 1) for j in np.flatnonzero(feas.leg_too_short[i] | feas.leg_too_long[i])]
        if legs:
            parts.append("stroke:l" + "+l".join(legs))
        if over[i]:
            parts.append("rating:F" + "+F".join(str(j + 1) for j in np.flatnonzero(np.abs(F[i]) > rating_N)))
        other = [CONSTRAINTS[j] for j in range(2, len(CONSTRAINTS)) if viol[i, j]]
        if other:
            parts.append("infeasible:" + "+".join(other))
        if not have[i]:
            st = "no-data"
        elif too_large[i]:
            st = "too-large"
            parts.append(f"correction:too-large({corr_deg[i]:.3g} deg > {max_correction_deg:g} deg, not applied)")
        elif infeasible[i]:
            st = "infeasible"
        else:
            st = "ok"
        if st == "no-data":
            parts.append("correction:no-data")
        status.append(st)
        flags.append(";".join(parts) if parts else "ok")
    err_deg = np.where(have, np.degrees(np.linalg.norm(e, axis=-1)), np.nan)
    final_corr = np.degrees(np.arctan2(np.linalg.norm(np.cross(R[:, :, 2], target), axis=-1), np.sum(R[:, :, 2] * target, axis=-1)))
    return Correction(
        plan=plan,
        measured=Path(measured),
        group=group,
        max_correction_deg=max_correction_deg,
        target=target,
        axis_before=a_before,
        axis=R[:, :, 2],
        position=p,
        rotation=R,
        setpoints=lengths,
        leg_forces=F,
        error_deg=err_deg,
        rows=n_rows,
        correction_deg=final_corr,
        status=status,
        out_of_stroke=out_of_stroke,
        infeasible=infeasible,
        flags=flags,
        l_min=float(mech.l_min),
        l_max=float(mech.l_max),
    )


def write_corrected_plan(corr: Correction, path: str | Path, *, command: str, config: dict[str, Any]) -> Path:
    """Write the corrected plan CSV (plan schema plus correction columns) and ``<path>.run.json``."""
    from hexaload.io import write_csv
    from hexaload.runs.metadata import sidecar_path, write_sidecar_info

    path = Path(path)
    for src in (corr.plan.path, corr.measured):
        for t in (path, sidecar_path(path)):
            if t.absolute() == Path(src).absolute():
                raise ValueError(f"out {path}: would overwrite the input {src}")
    cols = corr.columns()
    meta = {**config, "counts": corr.counts(), "group": corr.group, "max_correction_deg": corr.max_correction_deg,
            "source_plan": str(corr.plan.path), "measured": str(corr.measured),
            "largest_correction_deg": float(np.nanmax(corr.correction_deg)) if len(corr.status) else 0.0}
    write_sidecar_info(path, command=command, config=meta, seed=None)
    write_csv(path, cols)
    return path


def is_corrected_plan(path: str | Path) -> bool:
    """Whether a plan CSV was written by :func:`write_corrected_plan` (has ``correction_deg``)."""
    try:
        with Path(path).open(encoding="utf-8-sig") as fh:
            header = fh.readline()
    except OSError:
        return False
    return "correction_deg" in [h.strip() for h in header.split(",")]
