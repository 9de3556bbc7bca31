"""Loaded-pose test campaign (paper §4, SPEC §10): the test matrix and the rig's plan.

The test matrix is a list of *conditions* in acquisition order. With the defaults (SPEC §10):
two passes; each pass is four segments — plane phi = 0 deg with psi = 0, 5, ..., 25 deg, the
same plane with psi = 0, -5, ..., -25 deg, then the same two at phi = 90 deg — and every
direction is loaded at 2, 4, 6, 8, 10 kN in increasing order. That is 2 x 4 x 6 x 5 = 240
conditions. A negative psi means the direction at phi + 180 deg:
``n(-psi, phi) = n(psi, phi + 180)``.

Condition ids are **1-based** (``1..240``, the paper's sample index); condition ``k`` of pass 1
and condition ``k + 120`` of pass 2 are the same condition.

The *plan* adds, for one design and rig, the commanded pose of every condition (the zero-torsion
loading-sphere pose of SPEC §2), the six actuator set-points, the predicted leg forces for
``W = F (n, 0)`` and flags (set-point outside the stroke, a leg force above the actuator rating,
pose infeasible under SPEC §4). Everything uses the rig's joints (measured ones when the rig
gives ``[rig.joints]``, SPEC §12); a set-point is what the controller reads at the pose, the leg
length minus the rig's leg offset: ``|l_i| - o_i`` (the stroke is checked on the lengths).

Units at this interface: mm, deg, N.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import BaseModel, ConfigDict, field_validator

from hexaload.io.config import build_model, read_toml_table
from hexaload.model import (
    CONSTRAINTS,
    Design,
    Mechanism,
    Rig,
    check_poses,
    jacobian,
    leg_forces,
    loading_pose,
    mechanism,
    rod_wrench,
)
from hexaload.model.identification import leg_readings
from hexaload.validation import MAX_CONDITIONS, check_size

__all__ = [
    "CONDITION_COLUMNS",
    "CampaignMatrix",
    "Conditions",
    "Plan",
    "build_conditions",
    "build_plan",
    "commanded_pose",
    "conditions_from_plan_file",
    "load_matrix",
    "read_plan",
    "read_toml_table",
    "write_plan",
]

#: Columns of the plan that define the conditions (the rest is design-specific).
CONDITION_COLUMNS = ("condition", "pass", "segment", "phi_deg", "psi_deg", "force_N")
LEG_COLUMNS = tuple(f"l{i}_mm" for i in range(1, 7))
FORCE_COLUMNS = tuple(f"F{i}_N" for i in range(1, 7))
POSE_COLUMNS = ("x_mm", "y_mm", "z_mm", "alpha_deg", "beta_deg", "gamma_deg")
DIRECTION_COLUMNS = ("nx", "ny", "nz")


# ---------------------------------------------------------------------------------------------
# Test matrix
# ---------------------------------------------------------------------------------------------


class CampaignMatrix(BaseModel):
    """The test matrix (``[campaign]`` TOML table); defaults are SPEC §10's 240 conditions.

    Attributes
    ----------
    planes_deg : list of float
        Loading planes (azimuth phi, deg, in [0, 360)), scanned in this order.
    psi_max_deg : float
        Largest polar angle of a sweep, deg, in [0, 90); a whole multiple of ``psi_step_deg``.
    psi_step_deg : float
        Polar-angle step, deg (> 0).
    forces_N : list of float
        Force levels applied at every direction, in this order, N (> 0).
    passes : int
        Number of repetitions of the whole sequence (1..100).
    negative_sweep : bool
        After the sweep psi = 0..max, also sweep psi = 0, -step, ..., -max in the same plane.
    rating_N : float or None
        Actuator rating; a predicted leg force above it is flagged (None: no check).
    """

    model_config = ConfigDict(extra="forbid", frozen=True)

    planes_deg: list[float] = [0.0, 90.0]
    psi_max_deg: float = 25.0
    psi_step_deg: float = 5.0
    forces_N: list[float] = [2000.0, 4000.0, 6000.0, 8000.0, 10000.0]
    passes: int = 2
    negative_sweep: bool = True
    rating_N: float | None = None

    @field_validator("planes_deg")
    @classmethod
    def _planes(cls, v: list[float]) -> list[float]:
        if not v:
            raise ValueError("planes_deg must list at least one azimuth")
        for x in v:
            if not (math.isfinite(x) and 0.0 <= x < 360.0):
                raise ValueError(f"planes_deg values must lie in [0, 360) deg, got {x!r}")
        if len(set(v)) != len(v):
            raise ValueError(f"planes_deg must not repeat a plane, got {v}")
        return v

    @field_validator("psi_max_deg")
    @classmethod
    def _psi_max(cls, v: float) -> float:
        if not (math.isfinite(v) and 0.0 <= v < 90.0):
            raise ValueError(f"psi_max_deg must lie in [0, 90) deg, got {v!r}")
        return v

    @field_validator("psi_step_deg")
    @classmethod
    def _psi_step(cls, v: float) -> float:
        if not (math.isfinite(v) and 0.0 < v < 90.0):
            raise ValueError(f"psi_step_deg must lie in (0, 90) deg, got {v!r}")
        return v

    @field_validator("forces_N")
    @classmethod
    def _forces(cls, v: list[float]) -> list[float]:
        if not v:
            raise ValueError("forces_N must list at least one force level")
        for x in v:
            if not (math.isfinite(x) and 0.0 < x <= 1e9):
                raise ValueError(f"forces_N values must lie in (0, 1e9] N, got {x!r}")
        return v

    @field_validator("passes")
    @classmethod
    def _passes(cls, v: int) -> int:
        if not 1 <= v <= 100:
            raise ValueError(f"passes must lie in [1, 100], got {v!r}")
        return v

    @field_validator("rating_N")
    @classmethod
    def _rating(cls, v: float | None) -> float | None:
        if v is not None and not (math.isfinite(v) and v > 0):
            raise ValueError(f"rating_N must be a positive number of N, got {v!r}")
        return v

    def psi_magnitudes(self) -> np.ndarray:
        """``0, step, ..., psi_max`` (deg)."""
        k = self.psi_max_deg / self.psi_step_deg
        check_size(self.psi_step_deg, "psi_step_deg", MAX_CONDITIONS, 1000, count=k + 1, items="polar angles per sweep")
        n = round(k)
        if abs(k - n) > 1e-9 * max(1.0, k):
            raise ValueError(
                f"psi_max_deg ({self.psi_max_deg:g}) must be a whole multiple of psi_step_deg "
                f"({self.psi_step_deg:g})"
            )
        return self.psi_step_deg * np.arange(n + 1)

    @property
    def conditions_per_pass(self) -> int:
        return len(self.planes_deg) * (2 if self.negative_sweep else 1) * self.psi_magnitudes().size * len(self.forces_N)


def load_matrix(config: str | Path | None = None, **overrides: Any) -> CampaignMatrix:
    """The test matrix: defaults, then the ``[campaign]`` table of ``config``, then ``overrides``
    (keyword arguments whose value is None are ignored)."""
    data = read_toml_table(config, "campaign")
    source = f"{config} [campaign]" if config is not None else "campaign"
    data.update({k: v for k, v in overrides.items() if v is not None})
    matrix = build_model(CampaignMatrix, data, source)
    try:
        matrix.psi_magnitudes()
    except ValueError as exc:
        raise ValueError(f"{source}: {exc}") from None
    return matrix


# ---------------------------------------------------------------------------------------------
# Conditions
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Conditions:
    """The ordered conditions of a test matrix (arrays of length N, N = number of conditions).

    Attributes
    ----------
    condition : ndarray of int
        1-based ids in acquisition order.
    pass_ : ndarray of int
        1-based pass.
    segment : ndarray of int
        1-based segment within the pass.
    phi_deg : ndarray
        Loading plane (azimuth), deg.
    psi_deg : ndarray
        Signed polar angle, deg (negative: the direction at phi + 180).
    force_N : ndarray
        Commanded force magnitude, N.
    per_pass : int
        Conditions per pass: condition ``k`` and ``k + per_pass`` are the same condition.
    """

    condition: np.ndarray
    pass_: np.ndarray
    segment: np.ndarray
    phi_deg: np.ndarray
    psi_deg: np.ndarray
    force_N: np.ndarray
    per_pass: int

    def __len__(self) -> int:
        return int(self.condition.size)

    def direction_angles_deg(self) -> tuple[np.ndarray, np.ndarray]:
        """``(psi, phi)`` of the direction with ``psi >= 0`` (phi + 180 for negative psi), deg."""
        neg = self.psi_deg < 0
        psi = np.abs(self.psi_deg)
        phi = np.where(neg, np.mod(self.phi_deg + 180.0, 360.0), self.phi_deg)
        return psi, phi

    def directions(self) -> np.ndarray:
        """Unit commanded directions ``n``, shape (N, 3) (third column of the commanded pose)."""
        psi, phi = self.direction_angles_deg()
        return _tilt_columns(np.deg2rad(psi), np.deg2rad(phi))

    def index_of(self) -> dict[int, int]:
        """Map condition id -> position."""
        return {int(c): i for i, c in enumerate(self.condition)}

    def repeat_pairs(self) -> np.ndarray:
        """Pairs ``(k, k')`` (ids) of the same condition in pass 1 and a later pass, shape (M, 2)."""
        key = {}
        for c, p, s, ph, ps, f in zip(self.condition, self.pass_, self.segment, self.phi_deg, self.psi_deg, self.force_N, strict=True):
            key.setdefault((int(s), float(ph), float(ps), float(f)), []).append((int(p), int(c)))
        pairs = []
        for occ in key.values():
            occ.sort()
            first_pass, first = occ[0]
            pairs += [(first, c) for p, c in occ[1:] if p != first_pass]
        pairs.sort(key=lambda t: (t[1] - t[0], t[0]))
        return np.array(pairs, dtype=int).reshape(-1, 2)


def _tilt_columns(psi, phi) -> np.ndarray:
    """Third column of Rz(phi) Ry(psi) Rz(-phi) — bitwise the ``n`` of :func:`loading_pose`."""
    from hexaload.model.rotations import rotation_tilt_torsion

    return rotation_tilt_torsion(psi, phi)[..., :, 2]


def build_conditions(matrix: CampaignMatrix | None = None) -> Conditions:
    """The conditions of ``matrix`` (default: SPEC §10) in acquisition order.

    Order: pass, then plane (in ``planes_deg`` order) with its positive sweep and then its
    negative sweep (each a segment), then psi (from 0 outward), then force (in ``forces_N``
    order).
    """
    matrix = CampaignMatrix() if matrix is None else matrix
    mags = matrix.psi_magnitudes()
    signs = (1.0, -1.0) if matrix.negative_sweep else (1.0,)
    rows = []
    for p in range(1, matrix.passes + 1):
        seg = 0
        for plane in matrix.planes_deg:
            for sign in signs:
                seg += 1
                for m in mags:
                    psi = sign * m if m != 0 else 0.0
                    for f in matrix.forces_N:
                        rows.append((p, seg, plane, psi, f))
    arr = np.array(rows, dtype=float).reshape(-1, 5)
    return Conditions(
        condition=np.arange(1, arr.shape[0] + 1),
        pass_=arr[:, 0].astype(int),
        segment=arr[:, 1].astype(int),
        phi_deg=arr[:, 2],
        psi_deg=arr[:, 3],
        force_N=arr[:, 4],
        per_pass=matrix.conditions_per_pass,
    )


def commanded_pose(mech: Mechanism, phi_deg, psi_deg) -> tuple[np.ndarray, np.ndarray]:
    """Zero-torsion loading-sphere pose of plane ``phi_deg`` and signed ``psi_deg`` (deg).

    A negative psi is turned into ``(|psi|, phi + 180)`` first, so the pose is exactly
    :func:`hexaload.model.loading_pose` of the direction's non-negative polar angle.
    """
    phi_deg = np.asarray(phi_deg, dtype=float)
    psi_deg = np.asarray(psi_deg, dtype=float)
    psi = np.abs(psi_deg)
    phi = np.where(psi_deg < 0, np.mod(phi_deg + 180.0, 360.0), phi_deg)
    return loading_pose(mech, np.deg2rad(psi), np.deg2rad(phi))


# ---------------------------------------------------------------------------------------------
# Plan
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Plan:
    """A campaign plan for one design: the conditions plus, per condition (N rows),

    ``position`` (N, 3) mm and ``rotation`` (N, 3, 3) of the commanded pose, ``direction``
    (N, 3), ``setpoints`` (N, 6) mm (the controller's leg readings ``|l_i| - o_i``), ``leg_forces`` (N, 6) N for
    ``W = F (n, 0)``, and the flags ``out_of_stroke``, ``over_rating``, ``infeasible`` (N,)
    with ``flags`` (N,) text.
    """

    conditions: Conditions
    position: np.ndarray
    rotation: np.ndarray
    direction: np.ndarray
    setpoints: np.ndarray
    leg_forces: np.ndarray
    out_of_stroke: np.ndarray
    over_rating: np.ndarray
    infeasible: np.ndarray
    flags: list[str]
    l_min: float
    l_max: float
    rating_N: float | None

    def counts(self) -> dict[str, int]:
        return {
            "conditions": len(self.conditions),
            "out_of_stroke": int(self.out_of_stroke.sum()),
            "over_rating": int(self.over_rating.sum()),
            "infeasible": int(self.infeasible.sum()),
        }


def build_plan(design: Design | Any, rig: Rig | None = None, matrix: CampaignMatrix | None = None) -> Plan:
    """Commanded poses, actuator set-points, predicted leg forces and flags of every condition."""
    rig = Rig() if rig is None else rig
    matrix = CampaignMatrix() if matrix is None else matrix
    mech = mechanism(design, rig)
    if mech.batch_shape != ():
        raise ValueError("build_plan takes a single design")
    if not bool(mech.has_home):
        raise ValueError("the design has no home pose under this rig (home leg length too short)")
    cond = build_conditions(matrix)
    p, R = commanded_pose(mech, cond.phi_deg, cond.psi_deg)
    n = R[..., :, 2]
    setpoints = leg_readings(mech, p, R)
    F = leg_forces(jacobian(mech, p, R), rod_wrench(n, cond.force_N))
    feas = check_poses(mech, p, R)
    lmin, lmax = float(mech.l_min), float(mech.l_max)
    short = feas.leg_too_short
    long_ = feas.leg_too_long
    out_of_stroke = (short | long_).any(axis=-1)
    over = np.zeros(len(cond), dtype=bool) if matrix.rating_N is None else (np.abs(F) > matrix.rating_N).any(axis=-1)
    viol = feas.violations
    infeasible = viol.any(axis=-1)
    flags = []
    for i in range(len(cond)):
        parts = []
        legs_s = [str(j + 1) for j in np.flatnonzero(short[i] | long_[i])]
        if legs_s:
            parts.append("stroke:l" + "+l".join(legs_s))
        if over[i]:
            parts.append("rating:F" + "+F".join(str(j + 1) for j in np.flatnonzero(np.abs(F[i]) > matrix.rating_N)))
        other = [CONSTRAINTS[j] for j in range(2, len(CONSTRAINTS)) if viol[i, j]]
        if other:
            parts.append("infeasible:" + "+".join(other))
        flags.append(";".join(parts) if parts else "ok")
    return Plan(
        conditions=cond,
        position=p,
        rotation=R,
        direction=n,
        setpoints=setpoints,
        leg_forces=F,
        out_of_stroke=out_of_stroke,
        over_rating=over,
        infeasible=infeasible,
        flags=flags,
        l_min=lmin,
        l_max=lmax,
        rating_N=matrix.rating_N,
    )


def setpoint_columns(conditions: Any, *, direction: np.ndarray, position: np.ndarray, psi_deg: np.ndarray,
                     phi_deg: np.ndarray, setpoints: np.ndarray, leg_forces: np.ndarray, out_of_stroke: np.ndarray,
                     over_rating: np.ndarray, infeasible: np.ndarray, flags: list[str]) -> dict[str, Any]:
    """The columns every plan CSV shares (see ``docs/campaign.md``): the test matrix's condition,
    its direction ``n`` (N, 3), the commanded position (N, 3), the Euler angles of the commanded
    axis from its ``(psi, phi)`` in deg, the actuator set-points and leg forces (N, 6) and the flags."""
    alpha = np.mod(phi_deg + 90.0, 360.0)
    cols: dict[str, Any] = {
        "condition": conditions.condition,
        "pass": conditions.pass_,
        "segment": conditions.segment,
        "phi_deg": conditions.phi_deg,
        "psi_deg": conditions.psi_deg,
        "force_N": conditions.force_N,
        "nx": direction[:, 0],
        "ny": direction[:, 1],
        "nz": direction[:, 2],
        "x_mm": position[:, 0],
        "y_mm": position[:, 1],
        "z_mm": position[:, 2],
        "alpha_deg": alpha,
        "beta_deg": psi_deg,
        "gamma_deg": -alpha,
    }
    for j, name in enumerate(LEG_COLUMNS):
        cols[name] = setpoints[:, j]
    for j, name in enumerate(FORCE_COLUMNS):
        cols[name] = leg_forces[:, j]
    cols["max_abs_leg_force_N"] = np.abs(leg_forces).max(axis=-1)
    cols["out_of_stroke"] = np.asarray(out_of_stroke).astype(int)
    cols["over_rating"] = np.asarray(over_rating).astype(int)
    cols["infeasible"] = np.asarray(infeasible).astype(int)
    cols["flags"] = list(flags)
    return cols


def plan_columns(plan: Plan) -> dict[str, Any]:
    """The plan as CSV columns (see ``docs/campaign.md`` for the schema)."""
    psi_dir, phi_dir = plan.conditions.direction_angles_deg()
    return setpoint_columns(plan.conditions, direction=plan.direction, position=plan.position, psi_deg=psi_dir,
                            phi_deg=phi_dir, setpoints=plan.setpoints, leg_forces=plan.leg_forces,
                            out_of_stroke=plan.out_of_stroke, over_rating=plan.over_rating,
                            infeasible=plan.infeasible, flags=plan.flags)


def write_plan(plan: Plan, path: str | Path, *, command: str, config: dict[str, Any]) -> Path:
    """Write the plan CSV and its metadata side-car ``<path>.run.json`` (both atomically)."""
    from hexaload.io import write_csv
    from hexaload.runs.metadata import write_sidecar_info

    path = Path(path)
    cols = plan_columns(plan)  # build everything before writing anything
    write_sidecar_info(path, command=command, config={**config, "counts": plan.counts()}, seed=None)
    write_csv(path, cols)
    return path


# ---------------------------------------------------------------------------------------------
# Reading a plan back
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class PlanFile:
    """A plan read from CSV: its conditions, commanded directions and set-points."""

    conditions: Conditions
    direction: np.ndarray  # (N, 3)
    setpoints: np.ndarray  # (N, 6)
    position: np.ndarray  # (N, 3)
    path: Path
    metadata: dict[str, Any] | None


def _check_conditions(cols: dict[str, np.ndarray], path: Path) -> Conditions:
    cid = cols["condition"]
    n = cid.size
    if n == 0:
        raise ValueError(f"{path}: the plan has no conditions")
    for name in ("condition", "pass", "segment"):
        v = cols[name]
        bad = np.flatnonzero((v != np.round(v)) | (v < 1))
        if bad.size:
            i = int(bad[0])
            raise ValueError(f"{path}, line {i + 2}, column {name}: must be a whole number >= 1, got {v[i]!r}")
    if not np.array_equal(cid, np.arange(1, n + 1)):
        i = int(np.flatnonzero(cid != np.arange(1, n + 1))[0])
        raise ValueError(f"{path}, line {i + 2}: condition ids must run 1, 2, ..., {n} in order; got {int(cid[i])}")
    bad = np.flatnonzero(~(cols["force_N"] > 0))
    if bad.size:
        i = int(bad[0])
        raise ValueError(f"{path}, line {i + 2}, column force_N: must be > 0, got {cols['force_N'][i]!r}")
    passes = cols["pass"].astype(int)
    counts = np.bincount(passes)[1:]
    per_pass = int(counts[0]) if counts.size else n
    return Conditions(
        condition=cid.astype(int),
        pass_=passes,
        segment=cols["segment"].astype(int),
        phi_deg=cols["phi_deg"],
        psi_deg=cols["psi_deg"],
        force_N=cols["force_N"],
        per_pass=per_pass,
    )


def conditions_from_plan_file(path: str | Path) -> Conditions:
    """Only the conditions of a plan CSV (columns :data:`CONDITION_COLUMNS`)."""
    from hexaload.io import read_numeric_csv

    path = Path(path)
    return _check_conditions(read_numeric_csv(path, CONDITION_COLUMNS), path)


def read_plan(path: str | Path) -> PlanFile:
    """Read a plan CSV written by :func:`write_plan` (and its side-car metadata, if present)."""
    from hexaload.io import read_json, read_numeric_csv
    from hexaload.runs.metadata import sidecar_path

    path = Path(path)
    cols = read_numeric_csv(path, CONDITION_COLUMNS + DIRECTION_COLUMNS + POSE_COLUMNS[:3] + LEG_COLUMNS)
    cond = _check_conditions(cols, path)
    meta = None
    side = sidecar_path(path)
    if side.exists():
        meta = read_json(side, missing=f"{side}: no such file")
        if not isinstance(meta, dict):
            raise ValueError(f"{side}: not hexaload run metadata (a JSON object is expected)")
    return PlanFile(
        conditions=cond,
        direction=np.stack([cols[c] for c in DIRECTION_COLUMNS], axis=-1),
        setpoints=np.stack([cols[c] for c in LEG_COLUMNS], axis=-1),
        position=np.stack([cols[c] for c in POSE_COLUMNS[:3]], axis=-1),
        path=path,
        metadata=meta,
    )
