"""Virtual bench: what the rig of paper §4 would measure for a campaign plan, from the model.

Per condition (vectorised over all conditions):

1. **Actuator errors.** The legs reach ``l = l_set + o + e``: ``o`` is a zero-point
   (calibration) error per actuator, drawn once per campaign (it repeats in every pass), ``e``
   a positioning error drawn per condition and actuator. Legs are clamped to the stroke
   ``[l_min, l_max]`` (a real actuator stops at its end; such conditions are reported).
2. **Reached pose.** Forward kinematics (Newton, from the commanded pose) of the reached leg
   lengths gives the pose ``(p_a, R_a)`` and its rod axis ``n_a = R_a e_z``.
3. **Applied force.** The loading cylinder's force control gives the magnitude
   ``F = F_cmd (1 + r) + a`` (relative error ``r``, absolute error ``a``, per condition).
4. **Compliance.** The loaded platform deflects by ``dq = c K^-1 W`` with ``W = F (n_a, 0)``
   (SPEC §3 sign convention), ``K = J^T diag(EA / l) J`` at the reached pose and ``c`` the
   compliance factor (1: legs only, as the SPEC's stiffness model; > 1 for softer joints).
   The rod is rigid on the platform, so its axis turns with the rotation part:
   ``n_t = exp([dtheta]x) n_a`` (the translation ``dp`` moves the rod but does not turn it).
   One linear step: the change of ``W`` with the deflection is second order and neglected.
5. **Force sensor.** The tri-axial sensor reads ``S (F n_t) + w``: ``S`` a fixed mounting
   misalignment (rotation by ``sensor_misalignment_deg`` about a random axis, drawn once per
   campaign, or about ``sensor_misalignment_axis`` when given), ``w`` white noise per axis and
   condition.

Fixed per-leg offsets ``leg_offsets_mm`` (deterministic, the same for every seed) add to the
drawn zero-point errors ``o``: they model a known systematic error of the rig, the same in every
campaign, e.g. to test ``hexaload campaign correct``. A plan whose commanded poses are not the
loading-sphere poses of its directions (a corrected plan) is simulated from its own poses:
pass ``commanded=(p, R)``.

**The physical rig** (SPEC §12). The plan's set-points are the controller's readings
``|l_i| - o_i`` of the plan's rig; the bench's rig turns a reading back into a length with its
own offsets and runs the forward kinematics on its own joints. By default the bench's rig is the
plan's rig. Planted errors (``joint_sigma_mm``, ``offset_sigma_mm``, drawn from their own
generator ``numpy.random.default_rng(rig_seed)``: base joints (6, 3), platform joints (6, 3),
offsets (6), in this order) make a *built* rig: the nominal joints plus ``joint_sigma_mm`` times a
standard normal per coordinate, the nominal offsets plus ``offset_sigma_mm`` times one per leg
(:func:`plant_rig_errors`). The same ``rig_seed`` gives the same built rig in every simulation
(its calibration measurements and its campaigns), whatever ``seed`` draws the noise. The nominal
rig is the drawing: given explicitly, or the plan's rig with its measured joints replaced by the
layout of SPEC §1 and its offsets by zero (:func:`physical_rig`), so that a plan made with a
calibrated rig is simulated on the same built rig as the nominal plan.

**Calibration measurements** (:func:`simulate_calibration`): for a pose table of ``rig
plan-calibration`` the legs go to the set-points (positioning error ``leg_noise_sigma_mm``, the
campaign's zero-point error as above), the built rig reaches the pose of its forward
kinematics, and the bench records what a laser tracker and the encoders would: the pose with
``tracker_sigma_mm`` per axis of position and a rotation of ``tracker_sigma_deg`` per axis
(base frame), and the controller's readings with ``encoder_sigma_mm``. Its draws (from ``rng``,
all taken whatever the sigmas): zero-point errors (6), leg errors (N, 6), tracker position
(N, 3), tracker rotation (N, 3), encoder errors (N, 6).

Randomness comes only from the ``numpy.random.Generator`` passed in (built from the seed with
``numpy.random.default_rng(seed)`` by the callers). All standard-normal draws are taken
whatever the sigmas, in a fixed order — the 6 leg offsets, the misalignment axis (3), then per
condition in plan order the leg errors (N, 6), the relative force errors (N), the absolute
force errors (N) and the sensor noise (N, 3) — so switching one source off never changes the
draws of the others.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import BaseModel, ConfigDict, field_validator, model_validator

from hexaload.campaign.plan import PlanFile, build_model, commanded_pose, read_toml_table
from hexaload.model import (
    Mechanism,
    Rig,
    forward_kinematics,
    jacobian,
    leg_stiffnesses,
    mechanism,
    rod_wrench,
    stiffness_matrix,
)
from hexaload.model.identification import leg_readings
from hexaload.model.rotations import rotation_from_axis_angle

__all__ = [
    "LOG_COLUMNS",
    "BenchSettings",
    "CalibrationMeasurement",
    "Measurement",
    "check_plan_matches",
    "check_poses_match",
    "load_bench",
    "mechanism_for_file",
    "nominal_rig",
    "physical_rig",
    "plant_rig_errors",
    "simulate",
    "simulate_calibration",
    "write_calibration_measurement",
    "write_measurement",
]

#: Columns of a rig log (simulated or real), in order. See ``docs/campaign.md``.
LOG_COLUMNS = (
    "condition",
    "pass",
    "phi_deg",
    "psi_deg",
    "force_cmd_N",
    "nx_cmd",
    "ny_cmd",
    "nz_cmd",
    "Fx_N",
    "Fy_N",
    "Fz_N",
)


def _sigma6(value: Any, name: str) -> float | list[float]:
    if isinstance(value, list | tuple):
        if len(value) != 6:
            raise ValueError(f"{name} must be one number or six (one per actuator), got {len(value)} values")
        vals = [float(v) for v in value]
    else:
        vals = [float(value)]
    for v in vals:
        if not (math.isfinite(v) and 0.0 <= v <= 100.0):
            raise ValueError(f"{name} must lie in [0, 100] mm, got {v!r}")
    return vals if isinstance(value, list | tuple) else vals[0]


class BenchSettings(BaseModel):
    """Error model of the virtual bench (``[bench]`` TOML table). Defaults in brackets.

    Attributes
    ----------
    leg_offset_sigma_mm : float or six floats
        Zero-point error per actuator, drawn once per campaign [0.05 mm].
    leg_noise_sigma_mm : float or six floats
        Positioning error per actuator and condition [0.01 mm].
    compliance : bool
        Deflect the loaded platform by ``c K^-1 W`` and turn the rod with it [true].
    compliance_factor : float
        ``c``, multiplies the leg-only compliance ``K^-1`` [1.0].
    force_control_sigma_N : float
        Absolute force-control error of the loading cylinder, per condition [5 N].
    force_control_rel_sigma : float
        Relative force-control error (gain), per condition [5e-4, i.e. 0.05 %].
    sensor_noise_sigma_N : float
        Noise of each axis of the tri-axial force sensor, per condition [2 N].
    sensor_misalignment_deg : float
        Fixed mounting misalignment of the sensor (angle of a rotation about a random axis,
        drawn once per campaign) [0 deg].
    sensor_misalignment_axis : three floats or None
        Axis of the misalignment rotation (base frame, normalised) [None: drawn once per
        campaign from the seed]. Fixed, the misalignment is the same for every seed.
    leg_offsets_mm : float or six floats
        Fixed zero-point error per actuator, mm, added to the drawn ones (the same for every
        seed) [0 mm].
    clamp_to_stroke : bool
        Stop legs at the stroke ends [true]; false lets set-points outside the stroke through.
    joint_sigma_mm : float
        Planted error of every joint coordinate of the built rig, mm [0: none].
    offset_sigma_mm : float
        Planted error of every leg offset of the built rig, mm [0: none].
    rig_seed : int or None
        Seed of the planted errors (required when one of the two sigmas is set) [None].
    tracker_sigma_mm : float
        Calibration measurements: tracker position noise per axis, mm [0.02].
    tracker_sigma_deg : float
        Calibration measurements: tracker orientation noise per axis, deg [0.005].
    encoder_sigma_mm : float
        Calibration measurements: noise of the recorded leg readings, mm [0.005].
    """

    model_config = ConfigDict(extra="forbid", frozen=True)

    leg_offset_sigma_mm: float | list[float] = 0.05
    leg_noise_sigma_mm: float | list[float] = 0.01
    compliance: bool = True
    compliance_factor: float = 1.0
    force_control_sigma_N: float = 5.0
    force_control_rel_sigma: float = 5e-4
    sensor_noise_sigma_N: float = 2.0
    sensor_misalignment_deg: float = 0.0
    sensor_misalignment_axis: list[float] | None = None
    leg_offsets_mm: float | list[float] = 0.0
    clamp_to_stroke: bool = True
    joint_sigma_mm: float = 0.0
    offset_sigma_mm: float = 0.0
    rig_seed: int | None = None
    tracker_sigma_mm: float = 0.02
    tracker_sigma_deg: float = 0.005
    encoder_sigma_mm: float = 0.005

    @field_validator("leg_offset_sigma_mm", "leg_noise_sigma_mm", mode="before")
    @classmethod
    def _legs(cls, v: Any, info) -> Any:
        try:
            return _sigma6(v, info.field_name)
        except (TypeError, ValueError) as exc:
            if isinstance(exc, ValueError) and info.field_name in str(exc):
                raise
            raise ValueError(f"{info.field_name} must be a number or six numbers (mm), got {v!r}") from None

    @field_validator("sensor_misalignment_axis")
    @classmethod
    def _axis(cls, v: list[float] | None) -> list[float] | None:
        if v is None:
            return v
        if len(v) != 3 or not all(math.isfinite(x) for x in v) or not math.hypot(*v) > 0:
            raise ValueError(f"sensor_misalignment_axis must be three finite numbers, not all zero, got {v!r}")
        return [float(x) for x in v]

    @field_validator("leg_offsets_mm", mode="before")
    @classmethod
    def _fixed_offsets(cls, v: Any) -> Any:
        vals = list(v) if isinstance(v, list | tuple) else [v]
        if len(vals) not in (1, 6):
            raise ValueError(f"leg_offsets_mm must be one number or six (one per actuator), got {len(vals)} values")
        try:
            vals = [float(x) for x in vals]
        except (TypeError, ValueError):
            raise ValueError(f"leg_offsets_mm must be a number or six numbers (mm), got {v!r}") from None
        for x in vals:
            if not (math.isfinite(x) and -100.0 <= x <= 100.0):
                raise ValueError(f"leg_offsets_mm must lie in [-100, 100] mm, got {x!r}")
        return vals if isinstance(v, list | tuple) else vals[0]

    @field_validator("compliance_factor", "force_control_sigma_N", "sensor_noise_sigma_N", "force_control_rel_sigma", "sensor_misalignment_deg")
    @classmethod
    def _nonneg(cls, v: float, info) -> float:
        limits = {
            "compliance_factor": 1e6,
            "force_control_sigma_N": 1e9,
            "sensor_noise_sigma_N": 1e9,
            "force_control_rel_sigma": 1.0,
            "sensor_misalignment_deg": 90.0,
        }
        hi = limits[info.field_name]
        if not (math.isfinite(v) and 0.0 <= v <= hi):
            raise ValueError(f"{info.field_name} must lie in [0, {hi:g}], got {v!r}")
        return v

    @field_validator("joint_sigma_mm", "offset_sigma_mm", "tracker_sigma_mm", "encoder_sigma_mm", "tracker_sigma_deg")
    @classmethod
    def _calibration_sigmas(cls, v: float, info) -> float:
        hi = 10.0 if info.field_name == "tracker_sigma_deg" else 100.0
        unit = "deg" if info.field_name == "tracker_sigma_deg" else "mm"
        if not (math.isfinite(v) and 0.0 <= v <= hi):
            raise ValueError(f"{info.field_name} must lie in [0, {hi:g}] {unit}, got {v!r}")
        return v

    @field_validator("rig_seed")
    @classmethod
    def _rig_seed(cls, v: int | None) -> int | None:
        if v is not None and v < 0:
            raise ValueError(f"rig_seed must be an integer >= 0, got {v!r}")
        return v

    @model_validator(mode="after")
    def _seed_of_planted_errors(self) -> BenchSettings:
        if (self.joint_sigma_mm > 0 or self.offset_sigma_mm > 0) and self.rig_seed is None:
            raise ValueError(
                "planted errors (joint_sigma_mm, offset_sigma_mm) need their seed: give rig_seed=N (the planted errors "
                "are the built rig; the same seed gives the same rig in its calibration and its campaigns)"
            )
        return self

    @property
    def plants_errors(self) -> bool:
        """Whether the bench's rig is a built rig with planted errors (:func:`physical_rig`)."""
        return self.joint_sigma_mm > 0 or self.offset_sigma_mm > 0

    @classmethod
    def ideal(cls) -> BenchSettings:
        """Every error source off: the bench measures exactly the command."""
        return cls(
            leg_offset_sigma_mm=0.0,
            leg_noise_sigma_mm=0.0,
            compliance=False,
            force_control_sigma_N=0.0,
            force_control_rel_sigma=0.0,
            sensor_noise_sigma_N=0.0,
            sensor_misalignment_deg=0.0,
            leg_offsets_mm=0.0,
            tracker_sigma_mm=0.0,
            tracker_sigma_deg=0.0,
            encoder_sigma_mm=0.0,
        )

    def leg_sigmas(self) -> tuple[np.ndarray, np.ndarray]:
        """``(offset, noise)`` sigmas per actuator, mm, shape (6,) each."""
        return (
            np.broadcast_to(np.asarray(self.leg_offset_sigma_mm, dtype=float), (6,)).copy(),
            np.broadcast_to(np.asarray(self.leg_noise_sigma_mm, dtype=float), (6,)).copy(),
        )


def load_bench(config: str | Path | None = None, *, ideal: bool = False, **overrides: Any) -> BenchSettings:
    """Bench settings: defaults (or all sources off with ``ideal``), then the ``[bench]`` table of
    ``config``, then ``overrides`` (None values ignored)."""
    base = BenchSettings.ideal().model_dump() if ideal else {}
    data = read_toml_table(config, "bench")
    source = f"{config} [bench]" if config is not None else "bench"
    unknown = sorted(set(data) - set(BenchSettings.model_fields))
    if unknown:
        raise ValueError(f"{source}: unknown key(s) {', '.join(unknown)}; allowed: {', '.join(BenchSettings.model_fields)}")
    base.update(data)
    base.update({k: v for k, v in overrides.items() if v is not None})
    return build_model(BenchSettings, base, source)


def check_plan_matches(mech: Mechanism, plan: PlanFile, *, tol_mm: float = 1e-6, commanded=None) -> None:
    """Raise a ValueError unless the plan's directions and set-points are those of ``mech``.

    Guards against simulating a plan with another design or rig than it was made for.
    ``commanded`` = ``(p (N, 3), R (N, 3, 3))``: the plan's own commanded poses (a corrected
    plan); the set-points are then checked against their inverse kinematics.
    """
    c = plan.conditions
    p, R = commanded_pose(mech, c.phi_deg, c.psi_deg)
    dn = np.max(np.abs(R[..., :, 2] - plan.direction), axis=-1)
    i = int(np.argmax(dn))
    if dn[i] > 1e-9:
        raise ValueError(
            f"{plan.path}, line {i + 2}: commanded direction (nx, ny, nz) does not match phi_deg/psi_deg "
            f"(difference {dn[i]:.3g})"
        )
    if commanded is not None:
        p, R = _commanded_arrays(commanded, len(c))
    dl = np.max(np.abs(leg_readings(mech, p, R) - plan.setpoints), axis=-1)
    off = np.flatnonzero(dl > tol_mm)
    if off.size:
        i = int(off[0])
        raise ValueError(
            f"{plan.path}: the set-points of {off.size} condition(s) differ from the design's inverse "
            f"kinematics (first at line {i + 2}, by {dl[i]:.3g} mm; largest {dl.max():.3g} mm; tolerance "
            f"{tol_mm:g} mm): the plan was made for another design or rig (give design=DESIGN and rig=FILE as used "
            "for 'campaign plan')"
        )


@dataclass(frozen=True)
class Measurement:
    """Simulated log and the error budget behind it (arrays of length N, plan order).

    ``measured`` (N, 3) is the sensor reading in N, base frame. ``reached_lengths`` (N, 6) mm,
    ``position`` (N, 3) mm and ``rotation`` (N, 3, 3) the reached pose, ``axis`` (N, 3) its
    platform axis; ``deflection`` (N, 6) the
    compliance twist ``(dp mm, dtheta rad)``; ``rod_axis`` (N, 3) the loaded rod axis;
    ``applied_N`` (N,) the cylinder force; ``saturated`` (N,) legs clamped to the stroke;
    ``fk_iterations`` (N,); ``leg_offsets_mm`` (6,) what turns a reading into a length (the
    bench's rig's offsets plus the zero-point errors: length = reading + offset).
    """

    plan: PlanFile
    measured: np.ndarray
    reached_lengths: np.ndarray
    position: np.ndarray
    rotation: np.ndarray
    deflection: np.ndarray
    rod_axis: np.ndarray
    applied_N: np.ndarray
    saturated: np.ndarray
    fk_iterations: np.ndarray
    leg_offsets_mm: np.ndarray
    sensor_rotation: np.ndarray

    @property
    def axis(self) -> np.ndarray:
        """Platform (rod) axis of the reached pose before loading, shape (N, 3)."""
        return self.rotation[:, :, 2]

    def log_columns(self) -> dict[str, Any]:
        c = self.plan.conditions
        return {
            "condition": c.condition,
            "pass": c.pass_,
            "phi_deg": c.phi_deg,
            "psi_deg": c.psi_deg,
            "force_cmd_N": c.force_N,
            "nx_cmd": self.plan.direction[:, 0],
            "ny_cmd": self.plan.direction[:, 1],
            "nz_cmd": self.plan.direction[:, 2],
            "Fx_N": self.measured[:, 0],
            "Fy_N": self.measured[:, 1],
            "Fz_N": self.measured[:, 2],
        }

    def detail_columns(self) -> dict[str, Any]:
        n_cmd = self.plan.direction
        cols: dict[str, Any] = {"condition": self.plan.conditions.condition}
        for j in range(6):
            cols[f"l{j + 1}_reached_mm"] = self.reached_lengths[:, j]
        for j, a in enumerate("xyz"):
            cols[f"{a}_reached_mm"] = self.position[:, j]
        cols["pose_tilt_error_deg"] = angle_deg(self.axis, n_cmd)
        for j, a in enumerate(("dx_mm", "dy_mm", "dz_mm", "dthx_rad", "dthy_rad", "dthz_rad")):
            cols[a] = self.deflection[:, j]
        cols["compliance_turn_deg"] = angle_deg(self.rod_axis, self.axis)
        cols["rod_error_deg"] = angle_deg(self.rod_axis, n_cmd)
        cols["applied_N"] = self.applied_N
        cols["saturated"] = self.saturated.astype(int)
        cols["fk_iterations"] = self.fk_iterations
        return cols


def _commanded_arrays(commanded, n: int) -> tuple[np.ndarray, np.ndarray]:
    p, R = (np.asarray(a, dtype=float) for a in commanded)
    if p.shape != (n, 3) or R.shape != (n, 3, 3):
        raise ValueError(f"commanded must be (p, R) of shapes ({n}, 3), ({n}, 3, 3), got {p.shape}, {R.shape}")
    return p, R


def angle_deg(a, b) -> np.ndarray:
    """Angle between vectors (..., 3), deg, by atan2(|a x b|, a . b) (accurate near 0)."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    return np.degrees(np.arctan2(np.linalg.norm(np.cross(a, b), axis=-1), np.sum(a * b, axis=-1)))


def simulate(
    mech: Mechanism,
    plan: PlanFile,
    bench: BenchSettings,
    rng: np.random.Generator,
    *,
    show_progress: bool = False,
    commanded=None,
    physical: Mechanism | None = None,
) -> Measurement:
    """Simulate the campaign of ``plan`` on ``mech`` (see the module docstring).

    ``commanded`` = ``(p (N, 3), R (N, 3, 3))`` gives the plan's own commanded poses (a
    corrected plan, :mod:`hexaload.campaign.correction`); default: the loading-sphere poses of
    the plan's directions. ``physical`` is the bench's rig (a built rig, :func:`physical_rig`):
    the legs reach its lengths for the set-points and the pose of its forward kinematics;
    default ``mech``, the rig the plan was made for.

    Raises
    ------
    ValueError
        If the plan does not belong to ``mech`` or forward kinematics fails for a condition.
    """
    from hexaload.io import progress

    if not isinstance(rng, np.random.Generator):
        raise TypeError("rng must be a numpy.random.Generator (numpy.random.default_rng(seed))")
    check_plan_matches(mech, plan, commanded=commanded)
    c = plan.conditions
    N = len(c)
    # --- random draws, fixed order (see module docstring) ---
    z_offset = rng.standard_normal(6)
    z_axis = rng.standard_normal(3)
    z_legs = rng.standard_normal((N, 6))
    z_rel = rng.standard_normal(N)
    z_abs = rng.standard_normal(N)
    z_sensor = rng.standard_normal((N, 3))

    phys = mech if physical is None else physical
    s_off, s_noise = bench.leg_sigmas()
    # reading -> length: the physical rig's offsets plus the campaign's zero-point errors
    offsets = (np.asarray(phys.rig.leg_offsets, dtype=float) + s_off * z_offset
               + np.broadcast_to(np.asarray(bench.leg_offsets_mm, dtype=float), (6,)))
    lengths = plan.setpoints + offsets + s_noise * z_legs
    lmin, lmax = float(phys.l_min), float(phys.l_max)
    saturated = np.zeros(N, dtype=bool)
    if bench.clamp_to_stroke:
        clamped = np.clip(lengths, lmin, lmax)
        saturated = (clamped != lengths).any(axis=-1)
        lengths = clamped

    if commanded is None:
        p_cmd, R_cmd = commanded_pose(mech, c.phi_deg, c.psi_deg)
    else:
        p_cmd, R_cmd = _commanded_arrays(commanded, N)
    position = np.empty((N, 3))
    rotation = np.empty((N, 3, 3))
    iters = np.zeros(N, dtype=int)
    # chunks of one segment each, so long campaigns show progress
    bounds = np.flatnonzero(np.diff(c.segment + 1000 * c.pass_)) + 1
    chunks = np.split(np.arange(N), bounds)
    with progress("virtual bench", len(chunks), enabled=show_progress) as bar:
        for idx in chunks:
            fk = forward_kinematics(phys, lengths[idx], p_cmd[idx], R_cmd[idx], tol=1e-9, max_iter=50)
            if not fk.converged.all():
                bad = idx[~fk.converged]
                ids = ", ".join(str(int(c.condition[i])) for i in bad[:10])
                raise ValueError(
                    f"forward kinematics did not converge for condition(s) {ids}"
                    + (f" and {bad.size - 10} more" if bad.size > 10 else "")
                    + " (reached leg lengths near a singularity?)"
                )
            position[idx] = fk.position
            rotation[idx] = fk.rotation
            iters[idx] = fk.iterations
            bar.advance()
    axis = rotation[:, :, 2]

    applied = c.force_N * (1.0 + bench.force_control_rel_sigma * z_rel) + bench.force_control_sigma_N * z_abs
    deflection = np.zeros((N, 6))
    rod_axis = axis
    if bench.compliance and bench.compliance_factor > 0:
        J = jacobian(phys, position, rotation)
        K = stiffness_matrix(J, leg_stiffnesses(phys, lengths))
        W = rod_wrench(axis, applied)
        deflection = bench.compliance_factor * np.linalg.solve(K, W[..., None])[..., 0]
        rod_axis = np.einsum("nij,nj->ni", rotation_from_axis_angle(deflection[:, 3:]), axis)

    if bench.sensor_misalignment_deg > 0:
        ax = z_axis if bench.sensor_misalignment_axis is None else np.asarray(bench.sensor_misalignment_axis, dtype=float)
        norm = np.linalg.norm(ax)
        u = ax / norm if norm > 0 else np.array([1.0, 0.0, 0.0])
        S = rotation_from_axis_angle(np.deg2rad(bench.sensor_misalignment_deg) * u)
    else:
        S = np.eye(3)
    force = applied[:, None] * rod_axis
    if bench.sensor_misalignment_deg > 0:
        force = force @ S.T
    measured = force + bench.sensor_noise_sigma_N * z_sensor if bench.sensor_noise_sigma_N > 0 else force
    return Measurement(
        plan=plan,
        measured=measured,
        reached_lengths=lengths,
        position=position,
        rotation=rotation,
        deflection=deflection,
        rod_axis=rod_axis,
        applied_N=applied,
        saturated=saturated,
        fk_iterations=iters,
        leg_offsets_mm=offsets,
        sensor_rotation=S,
    )


def details_path(path: str | Path) -> Path:
    """``measured.csv`` -> ``measured.details.csv``."""
    path = Path(path)
    return path.with_name(path.stem + ".details.csv")


def write_measurement(meas: Measurement, path: str | Path, *, command: str, config: dict[str, Any], seed: int) -> list[Path]:
    """Write the log ``path``, the error budget ``<stem>.details.csv`` and ``<path>.run.json``.

    Everything is computed before the first write; the log itself is written last.
    """
    from hexaload.io import write_csv
    from hexaload.runs.metadata import sidecar_path, write_sidecar_info

    path = Path(path)
    for target in (path, details_path(path), sidecar_path(path)):
        if target.absolute() == meas.plan.path.absolute():
            raise ValueError(f"{path}: would overwrite the plan {meas.plan.path}")
    log = meas.log_columns()
    details = meas.detail_columns()
    extra = {
        "leg_offsets_mm": meas.leg_offsets_mm.tolist(),
        "sensor_rotation": meas.sensor_rotation.tolist(),
        "saturated_conditions": [int(k) for k in meas.plan.conditions.condition[meas.saturated]],
    }
    write_csv(details_path(path), details)
    write_sidecar_info(path, command=command, config={**config, "drawn": extra}, seed=seed)
    write_csv(path, log)
    return [path, details_path(path), sidecar_path(path)]


def mechanism_for_plan(plan: PlanFile, design=None, rig=None):
    """The mechanism a plan was made for: ``design``/``rig`` if given, else its side-car metadata.

    Returns ``(mechanism, design vector, rig, source)``; ValueError when neither is available.
    """
    return mechanism_for_file(plan.path, plan.metadata, design, rig, made_by="campaign plan")


def mechanism_for_file(path: Path, metadata, design=None, rig=None, *, made_by: str = "campaign plan"):
    """The mechanism a file (a plan, a pose table) was made for: ``design``/``rig`` if given, else
    the design and rig recorded in its side-car metadata ``metadata`` (a dict or None).

    Returns ``(mechanism, design vector, rig, source)``; ValueError when neither is available.
    """
    from hexaload.model import Design
    from hexaload.runs.metadata import sidecar_path

    cfg = (metadata or {}).get("config", {}) if isinstance(metadata, dict) else {}
    source = "given"
    if design is None:
        vec = cfg.get("design_vector")
        if vec is None:
            raise ValueError(
                f"{path}: no design given and no metadata {sidecar_path(path)} with one; "
                f"give design=DESIGN (and rig=FILE) as used for '{made_by}'"
            )
        design = Design.from_array(vec)
        source = f"metadata {sidecar_path(path)}"
    if rig is None:
        rig_data = cfg.get("rig")
        rig = Rig.from_mapping(rig_data, source=str(sidecar_path(path))) if isinstance(rig_data, dict) else Rig()
    d = design if isinstance(design, Design) else Design.from_array(design)
    return mechanism(d, rig), d.to_array(), rig, source


# ---------------------------------------------------------------------------------------------
# the built rig: planted joint and offset errors (SPEC §12)
# ---------------------------------------------------------------------------------------------


def plant_rig_errors(design, nominal: Rig, *, joint_sigma_mm: float, offset_sigma_mm: float,
                     rng: np.random.Generator) -> Rig:
    """A built rig: ``nominal``'s joints (measured ones, or the layout of ``design``) and offsets
    plus planted errors, written as ``[rig.joints]`` and ``leg_offsets``.

    Draws from ``rng`` (always all of them, in this order): base joints (6, 3), platform joints
    (6, 3), offsets (6), standard normal, times ``joint_sigma_mm`` / ``offset_sigma_mm``.
    """
    from hexaload.validation import check_real

    if not isinstance(rng, np.random.Generator):
        raise TypeError("rng must be a numpy.random.Generator (numpy.random.default_rng(rig_seed))")
    js = check_real(joint_sigma_mm, "joint_sigma_mm", 0.0, 100.0, unit="mm")
    os_ = check_real(offset_sigma_mm, "offset_sigma_mm", 0.0, 100.0, unit="mm")
    z_b = rng.standard_normal((6, 3))
    z_a = rng.standard_normal((6, 3))
    z_o = rng.standard_normal(6)
    mech = mechanism(design, nominal)
    base = mech.base_joints + js * z_b
    platform = mech.platform_joints + js * z_a
    offsets = np.asarray(nominal.leg_offsets, dtype=float) + os_ * z_o
    data = {k: getattr(nominal, k) for k in type(nominal).model_fields}
    data["joints"] = {"base": base.tolist(), "platform": platform.tolist()}
    data["leg_offsets"] = offsets.tolist()
    return Rig.from_mapping(data, source="planted rig")


def nominal_rig(rig: Rig) -> Rig:
    """The drawing of a rig: ``rig`` with its measured joints replaced by the layout of SPEC §1
    and its leg offsets by zero."""
    data = {k: getattr(rig, k) for k in type(rig).model_fields}
    data["joints"] = None
    data["leg_offsets"] = (0.0,) * 6
    return Rig.from_mapping(data, source="nominal rig")


def physical_rig(design, rig: Rig, bench: BenchSettings, *, nominal: Rig | None = None) -> Rig:
    """The bench's rig for a file made with ``design`` and ``rig``: ``rig`` itself without planted
    errors; with them (``bench.plants_errors``) the built rig of :func:`plant_rig_errors` on
    ``nominal`` (default :func:`nominal_rig` of ``rig``), drawn from ``bench.rig_seed``.

    Raises
    ------
    ValueError
        ``nominal`` given without planted errors (it is the base of the planted errors only).
    """
    if not bench.plants_errors:
        if nominal is not None:
            from hexaload.validation import ParameterError

            raise ParameterError("nominal_rig", "nominal_rig is the base of planted errors: give joint_sigma_mm=S or "
                                 "offset_sigma_mm=S (S > 0, mm) with it")
        return rig
    base = nominal_rig(rig) if nominal is None else nominal
    return plant_rig_errors(design, base, joint_sigma_mm=bench.joint_sigma_mm, offset_sigma_mm=bench.offset_sigma_mm,
                            rng=np.random.default_rng(bench.rig_seed))


# ---------------------------------------------------------------------------------------------
# calibration measurements: a tracker and the encoders
# ---------------------------------------------------------------------------------------------


def check_poses_match(mech: Mechanism, table, *, tol_mm: float = 1e-6) -> None:
    """Raise a ValueError unless the set-points of a pose table are ``mech``'s readings at its poses."""
    dl = np.max(np.abs(leg_readings(mech, table.position, table.rotation) - table.readings), axis=-1)
    off = np.flatnonzero(dl > tol_mm)
    if off.size:
        i = int(off[0])
        raise ValueError(
            f"{table.path}: the set-points of {off.size} pose(s) differ from the rig's inverse kinematics (first at line "
            f"{int(table.lines[i])}, by {dl[i]:.3g} mm; tolerance {tol_mm:g} mm): the poses were planned for another "
            "design or rig (give design=DESIGN and rig=FILE as used for 'rig plan-calibration')"
        )


@dataclass(frozen=True)
class CalibrationMeasurement:
    """What the bench records at the poses of a pose table (N poses), and the truth behind it.

    ``position`` (N, 3) / ``rotation`` (N, 3, 3): the tracker's pose; ``readings`` (N, 6): the
    recorded leg readings; ``true_position``, ``true_rotation``, ``true_readings``: the pose the
    built rig reached and its readings without encoder noise; ``lengths`` (N, 6) the reached leg
    lengths; ``physical``: the bench's rig; ``saturated`` (N,) legs clamped to the stroke.
    """

    table: Any
    position: np.ndarray
    rotation: np.ndarray
    readings: np.ndarray
    true_position: np.ndarray
    true_rotation: np.ndarray
    true_readings: np.ndarray
    lengths: np.ndarray
    physical: Rig
    saturated: np.ndarray
    fk_iterations: np.ndarray

    def columns(self) -> dict[str, Any]:
        from hexaload.campaign.plan_poses import pose_table_columns

        return pose_table_columns(self.position, self.rotation, self.readings,
                                  first={"pose": np.arange(1, self.position.shape[0] + 1)})


def simulate_calibration(mech: Mechanism, table, bench: BenchSettings, rng: np.random.Generator, *,
                         physical: Mechanism | None = None) -> CalibrationMeasurement:
    """Calibration measurements at the poses of ``table`` (:class:`~hexaload.campaign.plan_poses.PoseTable`).

    ``mech`` is the rig the poses were planned for (its readings must be the table's
    set-points); ``physical`` the bench's rig (default ``mech``). See the module docstring for
    the error model and the draws.

    Raises
    ------
    ValueError
        Set-points that are not ``mech``'s, or forward kinematics that fails.
    """
    if not isinstance(rng, np.random.Generator):
        raise TypeError("rng must be a numpy.random.Generator (numpy.random.default_rng(seed))")
    check_poses_match(mech, table)
    phys = mech if physical is None else physical
    N = len(table)
    z_offset = rng.standard_normal(6)
    z_legs = rng.standard_normal((N, 6))
    z_pos = rng.standard_normal((N, 3))
    z_rot = rng.standard_normal((N, 3))
    z_enc = rng.standard_normal((N, 6))
    s_off, s_noise = bench.leg_sigmas()
    reading = table.readings + s_noise * z_legs  # where the servo put each leg, in its own units
    zero = s_off * z_offset + np.broadcast_to(np.asarray(bench.leg_offsets_mm, dtype=float), (6,))
    lengths = reading + np.asarray(phys.rig.leg_offsets, dtype=float) + zero
    saturated = np.zeros(N, dtype=bool)
    if bench.clamp_to_stroke:
        clamped = np.clip(lengths, float(phys.l_min), float(phys.l_max))
        saturated = (clamped != lengths).any(axis=-1)
        reading = reading + (clamped - lengths)
        lengths = clamped
    fk = forward_kinematics(phys, lengths, table.position, table.rotation, tol=1e-10, max_iter=50)
    if not fk.converged.all():
        bad = np.flatnonzero(~fk.converged)
        lines = ", ".join(str(int(table.lines[i])) for i in bad[:10])
        raise ValueError(f"{table.path}: forward kinematics of the built rig did not converge for the pose(s) on line(s) {lines}")
    p_meas = fk.position + bench.tracker_sigma_mm * z_pos
    R_meas = rotation_from_axis_angle(np.deg2rad(bench.tracker_sigma_deg) * z_rot) @ fk.rotation
    return CalibrationMeasurement(
        table=table,
        position=p_meas,
        rotation=R_meas,
        readings=reading + bench.encoder_sigma_mm * z_enc,
        true_position=fk.position,
        true_rotation=fk.rotation,
        true_readings=reading,
        lengths=lengths,
        physical=phys.rig,
        saturated=saturated,
        fk_iterations=fk.iterations,
    )


def write_calibration_measurement(meas: CalibrationMeasurement, path: str | Path, *, command: str,
                                  config: dict[str, Any], seed: int) -> list[Path]:
    """Write the measurement table ``path`` (input of ``rig identify``) and ``<path>.run.json``
    (with the bench's rig: the planted truth)."""
    from hexaload.io import write_csv
    from hexaload.runs.metadata import sidecar_path, write_sidecar_info

    path = Path(path)
    for target in (path, sidecar_path(path)):
        if target.absolute() == Path(meas.table.path).absolute():
            raise ValueError(f"{path}: would overwrite the pose table {meas.table.path}")
    cols = meas.columns()
    extra = {"physical_rig": meas.physical, "saturated_poses": [int(k) + 1 for k in np.flatnonzero(meas.saturated)]}
    write_sidecar_info(path, command=command, config={**config, "drawn": extra}, seed=seed)
    write_csv(path, cols)
    return [path, sidecar_path(path)]
