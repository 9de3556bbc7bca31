"""What the explorer shows for one set of field values: parsed inputs, indices, pose, figures.

No web framework here: :func:`parse_inputs` turns the text of the page's fields into a design, a
rig and a pose (every problem named: parameter, allowed range, value given), and
:func:`evaluate_view` runs the full model on them (:func:`hexaload.model.compute_indices`, the
boundary over the full circle, the pose's leg lengths, forces and constraints) and builds the
figures with :mod:`hexaload.plotting.interactive`.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from pydantic import ValidationError

from hexaload.io.config import format_validation_error
from hexaload.model.design import GENE_BOUNDS, Design, Rig
from hexaload.model.vocabulary import GENE_NAMES, GENE_UNITS
from hexaload.validation import Interval, ParameterError

__all__ = [
    "GENE_FIELDS",
    "POSE_FIELDS",
    "RIG_FIELDS",
    "ExplorerInputs",
    "ExplorerView",
    "default_values",
    "evaluate_view",
    "parse_inputs",
]

#: The five genes: (name, unit, low, high, slider step).
GENE_FIELDS: tuple[tuple[str, str, float, float, float], ...] = tuple(
    (g, u, float(lo), float(hi), step)
    for (g, u, (lo, hi)), step in zip(zip(GENE_NAMES, GENE_UNITS, GENE_BOUNDS.tolist(), strict=True),
                                      (1.0, 0.01, 0.01, 0.001, 1.0), strict=True)
)
#: The rig parameters shown (numbers; ``loading_side`` is a choice), with units.
RIG_FIELDS: tuple[tuple[str, str], ...] = (
    ("base_radius", "mm"),
    ("dead_length", "mm"),
    ("u_joint_max", "deg"),
    ("s_joint_max", "deg"),
    ("leg_rigidity", "N"),
    ("test_force", "N"),
)
#: The pose: azimuth φ and polar angle ψ, deg.
POSE_FIELDS: tuple[tuple[str, str, float, float], ...] = (("phi_deg", "deg", 0.0, 360.0), ("psi_deg", "deg", 0.0, 60.0))
_PHI_STEP_DEG = 2.0


def default_values(design: Design | None = None, rig: Rig | None = None) -> dict[str, str]:
    """Field texts of a design (default the baseline) and a rig (default the built-in one)."""
    design = Design.from_name("baseline") if design is None else design
    rig = Rig() if rig is None else rig
    values = {g: f"{getattr(design, g):.6g}" for g in GENE_NAMES}
    values.update({k: f"{getattr(rig, k):.6g}" for k, _ in RIG_FIELDS})
    values.update({"loading_side": rig.loading_side, "phi_deg": "30", "psi_deg": "10", "rating_N": ""})
    return values


@dataclass(frozen=True)
class ExplorerInputs:
    """Parsed field values.

    Attributes
    ----------
    design : Design
    rig : Rig
        The built-in rig with the page's values of :data:`RIG_FIELDS` and ``loading_side``
        (other parameters from ``base_rig``).
    phi_deg, psi_deg : float
        The pose shown.
    rating_N : float or None
        Actuator rating; legs above it are flagged.
    """

    design: Design
    rig: Rig
    phi_deg: float
    psi_deg: float
    rating_N: float | None


def _number(text: Any, name: str, interval: Interval) -> float:
    """A field's text as a number in ``interval`` (ParameterError naming the field otherwise)."""
    try:
        x = float(str(text).strip())
    except ValueError:
        raise ParameterError(name, f"{name} must be {interval.describe()}, got {str(text)!r}") from None
    return float(interval.check(x, name))


def _value(text: Any) -> Any:
    """A field's text as a float when it reads as one (messages then show ``900.0``), else as given."""
    try:
        return float(str(text).strip())
    except ValueError:
        return text


def parse_inputs(values: Mapping[str, Any], base_rig: Rig | None = None) -> ExplorerInputs:
    """Parse the page's field texts.

    Parameters
    ----------
    values : mapping of str to str
        Keys: the gene names, the :data:`RIG_FIELDS`, ``loading_side``, ``phi_deg``,
        ``psi_deg`` and ``rating_N`` (empty: no rating).
    base_rig : Rig, optional
        Parameters not on the page (default ``Rig()``).

    Raises
    ------
    ValueError
        Every bad field, one ``;``-separated message each naming the parameter, its range and
        the value given (the library's wording: ``rod_length must be a finite number > 0 mm, got -900.0``).
    """
    errors: list[str] = []
    design = rig = None
    try:
        design = Design(**{g: _value(values.get(g, "")) for g in GENE_NAMES})
    except ValidationError as exc:
        errors.append(format_validation_error(exc))
    base = (Rig() if base_rig is None else base_rig).model_dump()
    base.update({k: _value(values.get(k, "")) for k, _ in RIG_FIELDS})
    base["loading_side"] = values.get("loading_side", base["loading_side"])
    try:
        rig = Rig(**base)
    except ValidationError as exc:
        errors.append(format_validation_error(exc))
    psi_max = rig.psi_search_max if rig is not None else 60.0
    pose = []
    for name, (lo, hi) in (("phi_deg", (0.0, 360.0)), ("psi_deg", (0.0, psi_max))):
        try:
            pose.append(_number(values.get(name, ""), name, Interval("number", lo, hi, unit="deg")))
        except ValueError as exc:
            errors.append(str(exc))
    rating = None
    text = str(values.get("rating_N", "") or "").strip()
    if text:
        try:
            rating = _number(text, "rating_N", Interval("number", 0.0, None, closed="neither", unit="N"))
        except ValueError as exc:
            errors.append(str(exc))
    if errors:
        raise ValueError("; ".join(errors))
    return ExplorerInputs(design=design, rig=rig, phi_deg=pose[0], psi_deg=pose[1], rating_N=rating)


@dataclass(frozen=True)
class ExplorerView:
    """The model's answer for one input, and the figures.

    Attributes
    ----------
    inputs : ExplorerInputs
    indices : dict
        ``wsi_deg``, ``gsi_kn_per_um``, ``gli`` (floats), ``wsi_limit`` (constraint name),
        ``limit_azimuth_deg``, ``limit_leg`` (0: not a leg constraint) — all that
        :func:`hexaload.model.compute_indices` returns.
    design_text : str
        The genes as ``hexaload evaluate --design`` takes them.
    pose : dict
        ``feasible`` (bool), ``violations`` (names), ``leg_forces_N`` (6,), ``leg_lengths_mm``
        (6,), ``l_min_mm``, ``l_max_mm``, ``leg_flags`` (6 strings, empty when fine).
    boundary_figure, mechanism_figure : plotly.graph_objects.Figure
    seconds : float
        Model evaluation time (without drawing).
    notes : list of str
    """

    inputs: ExplorerInputs
    indices: dict[str, Any]
    design_text: str
    pose: dict[str, Any]
    boundary_figure: Any
    mechanism_figure: Any
    seconds: float
    notes: list[str] = field(default_factory=list)


def evaluate_view(values: Mapping[str, Any], base_rig: Rig | None = None) -> ExplorerView:
    """Parse the fields and evaluate the full model: indices, boundary, the pose; figures.

    Raises
    ------
    ValueError
        A bad field (see :func:`parse_inputs`).
    """
    import time

    from hexaload.model.feasibility import CONSTRAINTS, check_poses
    from hexaload.model.geometry import mechanism
    from hexaload.model.indices import LIMIT_NAMES, compute_indices, workspace_boundary
    from hexaload.model.kinematics import jacobian, leg_lengths, loading_pose, world_platform_joints
    from hexaload.model.statics import leg_forces, rod_wrench
    from hexaload.plotting.interactive import boundary_profiles, mechanism_3d

    inp = parse_inputs(values, base_rig)
    t0 = time.perf_counter()
    x = inp.design.to_array()
    res = compute_indices(x, inp.rig)
    phi = np.deg2rad(np.arange(0.0, 360.0 + 1e-9, _PHI_STEP_DEG))
    psi_b, limit = workspace_boundary(x, inp.rig, phi=phi)
    indices = {
        "wsi_deg": float(res.wsi_deg),
        "gsi_kn_per_um": float(res.gsi_kn_per_um),
        "gli": float(res.gli),
        "wsi_limit": LIMIT_NAMES[int(res.limit)],
        "limit_azimuth_deg": float(res.limit_azimuth_deg),
        "limit_leg": int(res.limit_leg),
    }
    mech = mechanism(x, inp.rig)
    notes: list[str] = []
    p, R = loading_pose(mech, np.deg2rad(inp.psi_deg), np.deg2rad(inp.phi_deg))
    lengths = leg_lengths(mech, p, R)
    n = R[:, 2]
    with np.errstate(all="ignore"):
        try:
            forces = leg_forces(jacobian(mech, p, R), rod_wrench(n, inp.rig.test_force))
        except np.linalg.LinAlgError:
            forces = np.full(6, np.nan)
            notes.append("the Jacobian is singular at this pose: no leg forces")
    feas = check_poses(mech, p, R)
    flags = []
    for i in range(6):
        f = [name.replace("_", " ") for name, arr in (("leg_too_short", feas.leg_too_short), ("leg_too_long", feas.leg_too_long),
                                                     ("u_joint", feas.u_joint), ("s_joint", feas.s_joint)) if bool(arr[i])]
        if inp.rating_N is not None and np.isfinite(forces[i]) and abs(forces[i]) > inp.rating_N:
            f.append(f"over rating ({abs(forces[i]):.0f} > {inp.rating_N:g} N)")
        flags.append(", ".join(f))
    violations = [c for c, v in zip(CONSTRAINTS, feas.violations, strict=True) if bool(v)]
    if not bool(mech.has_home):
        notes.append("this design has no home pose under this rig (home leg length shorter than the joint offset)")
    seconds = time.perf_counter() - t0
    design_text = ",".join(f"{v:.6g}" for v in x)
    pose = {
        "feasible": not violations,
        "violations": violations,
        "leg_forces_N": forces,
        "leg_lengths_mm": lengths,
        "l_min_mm": float(mech.l_min),
        "l_max_mm": float(mech.l_max),
        "leg_flags": flags,
    }
    label = "this design"
    bfig = boundary_profiles(np.rad2deg(phi), [np.rad2deg(psi_b)], [indices["wsi_deg"]], [label],
                             limits=[[LIMIT_NAMES[int(k)] for k in limit]], pose=(inp.phi_deg, inp.psi_deg))
    mfig = mechanism_3d(
        mech.base_joints, world_platform_joints(mech, p, R) + p[None, :], p, mech.specimen_point, n, forces,
        leg_lengths_mm=lengths, leg_flags=flags, force_N=inp.rig.test_force,
        title=f"Pose φ = {inp.phi_deg:g}°, ψ = {inp.psi_deg:g}°: legs coloured by their force (tension +) at {inp.rig.test_force:g} N",
        meta={"design": design_text, "phi_deg": inp.phi_deg, "psi_deg": inp.psi_deg},
    )
    return ExplorerView(inputs=inp, indices=indices, design_text=design_text, pose=pose, boundary_figure=bfig,
                        mechanism_figure=mfig, seconds=seconds, notes=notes)
