"""What the explorer shows for one set of field values: parsed inputs, indices, pose, figures.

No web framework here: :func:`parse_inputs` turns the text of the page's fields into a design, a
rig and a pose (every problem named: parameter, allowed range, value given), and
:func:`evaluate_view` runs the full model on them (:func:`hexaload.model.compute_indices`, the
boundary over the full circle, and the pose of :func:`hexaload.model.pose.pose_state`: leg
lengths, the leg forces with gravity per test-force sense, the bodies and their clearances,
each feasibility condition) and builds the figures (:mod:`hexaload.plotting.interactive` for
the boundary, :mod:`hexaload.explorer.mechanism_view` for the mechanism with its leg bodies).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from pydantic import ValidationError

from hexaload.io.config import format_validation_error
from hexaload.model.design import GENE_BOUNDS, Design, Rig
from hexaload.model.vocabulary import GENE_NAMES, GENE_UNITS, RIG_PARAMETER_UNITS, RIG_VECTOR_PARAMETERS
from hexaload.validation import Interval, ParameterError

__all__ = [
    "CHOICE_FIELDS",
    "DERIVED_DEFAULTS",
    "FIELD_NAMES",
    "GENE_FIELDS",
    "PHYSICAL_FIELDS",
    "POSE_FIELDS",
    "RIG_FIELDS",
    "ExplorerInputs",
    "ExplorerView",
    "default_values",
    "evaluate_view",
    "exact_text",
    "has_physical_values",
    "parse_inputs",
]

#: The five genes: (name, unit, low, high, slider step).
GENE_FIELDS: tuple[tuple[str, str, float, float, float], ...] = tuple(
    (g, u, float(lo), float(hi), step)
    for (g, u, (lo, hi)), step in zip(zip(GENE_NAMES, GENE_UNITS, GENE_BOUNDS.tolist(), strict=True),
                                      (1.0, 0.01, 0.01, 0.001, 1.0), strict=True)
)
#: The rig parameters of the paper's model shown (numbers; ``loading_side`` is a choice), with units.
RIG_FIELDS: tuple[tuple[str, str], ...] = (
    ("base_radius", "mm"),
    ("dead_length", "mm"),
    ("u_joint_max", "deg"),
    ("s_joint_max", "deg"),
    ("leg_rigidity", "N"),
    ("test_force", "N"),
)
#: The physical rig of SPEC §11 (leg bodies, clearance, masses, gravity), with units; the
#: 3-vectors ``gravity`` and ``moving_com`` as their components (``gravity_x`` ...), as
#: :meth:`hexaload.model.Rig.with_values` names them. ``test_force_sense`` is a choice.
PHYSICAL_FIELDS: tuple[tuple[str, str], ...] = tuple(
    (k, RIG_PARAMETER_UNITS[k])
    for k in (
        "barrel_length", "barrel_diameter", "bore_diameter", "rod_diameter", "loading_rod_diameter", "leg_clearance",
        "moving_mass", "moving_com_x", "moving_com_y", "moving_com_z",
        "barrel_mass", "barrel_com", "rod_mass", "rod_com",
        "gravity_x", "gravity_y", "gravity_z",
    )
)
#: Physical fields whose default follows from the design: an empty field means that default.
DERIVED_DEFAULTS: dict[str, str] = {
    "barrel_length": "0.9 l_min",
    "barrel_com": "barrel_length / 2",
    "rod_com": "stroke / 2",
}
#: The rig's choices and their options.
CHOICE_FIELDS: dict[str, tuple[str, ...]] = {
    "loading_side": ("inboard", "outboard"),
    "test_force_sense": ("push", "pull", "both"),
}
#: The pose: azimuth φ and polar angle ψ, deg.
POSE_FIELDS: tuple[tuple[str, str, float, float], ...] = (("phi_deg", "deg", 0.0, 360.0), ("psi_deg", "deg", 0.0, 60.0))
#: Every field of the page, in the order the app passes them.
FIELD_NAMES: tuple[str, ...] = (
    *GENE_NAMES, *(k for k, _ in RIG_FIELDS), *(k for k, _ in PHYSICAL_FIELDS), *CHOICE_FIELDS,
    "phi_deg", "psi_deg", "rating_N",
)
_PHI_STEP_DEG = 2.0
_COMPONENT_OF: dict[str, tuple[str, int]] = {c: (vec, i) for vec, comps in RIG_VECTOR_PARAMETERS.items() for i, c in enumerate(comps)}


def exact_text(x: float) -> str:
    """``x`` as short text that reads back as exactly ``x`` (``"600"``, ``"0.9"``, ``"1.8e+08"``)."""
    short = f"{x:g}"
    return short if float(short) == x else repr(float(x))


def _rig_value(rig: Rig, name: str) -> float | None:
    if name in _COMPONENT_OF:
        vec, i = _COMPONENT_OF[name]
        return float(getattr(rig, vec)[i])
    v = getattr(rig, name)
    return None if v is None else float(v)


def has_physical_values(rig: Rig) -> bool:
    """The rig sets a physical parameter of SPEC §11 away from its default (diameters, masses,
    clearance, gravity, sense), so the explorer opens its "physical rig" section."""
    default = Rig()
    return any(_rig_value(rig, k) != _rig_value(default, k) for k, _ in PHYSICAL_FIELDS) or (
        rig.test_force_sense != default.test_force_sense
    )


def default_values(design: Design | None = None, rig: Rig | None = None) -> dict[str, str]:
    """Field texts of a design (default the baseline) and a rig (default the built-in one).

    Numbers are written so that they read back exactly (:func:`exact_text`); a derived default
    (``barrel_length`` = 0.9 l_min, ...) is an empty field.
    """
    design = Design.from_name("baseline") if design is None else design
    rig = Rig() if rig is None else rig
    values = {g: f"{getattr(design, g):.6g}" for g in GENE_NAMES}
    values.update({k: exact_text(float(getattr(rig, k))) for k, _ in RIG_FIELDS})
    for k, _ in PHYSICAL_FIELDS:
        v = _rig_value(rig, k)
        values[k] = "" if v is None else exact_text(v)
    values.update({k: getattr(rig, k) for k in CHOICE_FIELDS})
    values.update({"phi_deg": "30", "psi_deg": "10", "rating_N": ""})
    return values


@dataclass(frozen=True)
class ExplorerInputs:
    """Parsed field values.

    Attributes
    ----------
    design : Design
    rig : Rig
        ``base_rig`` with the page's values of :data:`RIG_FIELDS`, :data:`PHYSICAL_FIELDS` and
        :data:`CHOICE_FIELDS` (parameters not on the page, e.g. measured joints, from ``base_rig``).
    phi_deg, psi_deg : float
        The pose shown.
    rating_N : float or None
        Actuator rating; legs above it (in any sense) are flagged.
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


def _rig_data(values: Mapping[str, Any], base: Rig, errors: list[str]) -> dict[str, Any]:
    """The rig's fields: ``base``'s, with the page's texts where given (a missing key keeps
    ``base``'s value; an empty derived-default field is that default)."""
    data: dict[str, Any] = {k: getattr(base, k) for k in type(base).model_fields}
    vectors = {vec: list(data[vec]) for vec in RIG_VECTOR_PARAMETERS}
    for k, _ in (*RIG_FIELDS, *PHYSICAL_FIELDS):
        if k not in values:
            continue
        text = str(values[k] if values[k] is not None else "").strip()
        value: Any = None if (text == "" and k in DERIVED_DEFAULTS) else _value(text)
        if value is not None and not isinstance(value, float):
            # named here: the rig would name a vector's component "gravity item 1", and a text
            # is not "a TOML string to write without quotes" in a page; a number out of range
            # is the rig's message (with the range)
            errors.append(f"{k}: a number is expected, got the string {text!r}")
            continue
        if k in _COMPONENT_OF:
            vec, i = _COMPONENT_OF[k]
            vectors[vec][i] = value
        else:
            data[k] = value
    for vec, comps in vectors.items():
        data[vec] = tuple(comps)
    for k in CHOICE_FIELDS:
        if k in values and values[k] is not None:
            data[k] = values[k]
    return data


def parse_inputs(values: Mapping[str, Any], base_rig: Rig | None = None) -> ExplorerInputs:
    """Parse the page's field texts.

    Parameters
    ----------
    values : mapping of str to str
        Keys: the gene names, the :data:`RIG_FIELDS`, :data:`PHYSICAL_FIELDS` and
        :data:`CHOICE_FIELDS` (a missing one keeps ``base_rig``'s value; an empty
        ``barrel_length``, ``barrel_com`` or ``rod_com`` is its derived default), ``phi_deg``,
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
    base = Rig() if base_rig is None else base_rig
    data = _rig_data(values, base, errors)  # a text that is no number: named, and the base's value kept
    try:
        rig = Rig(**data)
    except ValidationError as exc:
        errors.append(format_validation_error(exc))
    psi_max = rig.psi_search_max if rig is not None else base.psi_search_max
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
        ``wsi_deg``, ``gsi_kn_per_um``, ``gli``, ``min_leg_clearance_mm``,
        ``peak_push_force_n``, ``peak_pull_force_n`` (floats, NaN where undefined),
        ``wsi_limit`` (constraint name), ``limit_text`` (with the leg or the two bodies, as
        :meth:`hexaload.model.Indices.limit_descriptions`), ``limit_pair`` (the two bodies of a
        ``leg_interference`` limit, else None), ``limit_azimuth_deg``, ``limit_leg`` (0: not a
        leg constraint) — all from :func:`hexaload.model.compute_indices`.
    design_text : str
        The genes as ``hexaload evaluate --design`` takes them.
    pose : dict
        At the pose (φ, ψ), from :func:`hexaload.model.pose.pose_state`: ``feasible`` (bool),
        ``violations`` (names of the conditions that fail), ``senses`` (``["push"]``,
        ``["pull"]`` or both), ``leg_forces_N`` (sense -> (6,), with gravity, > 0 pushes the
        platform), ``leg_lengths_mm`` (6,), ``l_min_mm``, ``l_max_mm``, ``leg_flags`` (6
        strings, empty when fine), ``min_clearance_mm`` and ``min_clearance_pair`` (the
        smallest of the 72 pair clearances and its bodies), ``colliding_pairs`` (pairs below
        ``leg_clearance``; only on a rig with a body), ``colliding_bodies`` (their body
        indices, sorted), ``has_body``, ``leg_clearance_mm``, ``barrel_length_mm`` (the
        default resolved), ``weight_N`` (3,) (the weight's force on the platform).
    state : PoseState
        The pose itself (:class:`hexaload.model.pose.PoseState`).
    boundary_figure, mechanism_figure : plotly.graph_objects.Figure
    seconds : float
        Model evaluation time (without drawing).
    key : str
        What was evaluated, as JSON (design, every numeric rig parameter, the choices, the
        pose); the page shows it in ``#hx-evaluated``'s ``data-key`` and the mechanism figure's
        ``layout.meta.key``, so a test knows when the page shows a given input.
    notes : list of str
    """

    inputs: ExplorerInputs
    indices: dict[str, Any]
    design_text: str
    pose: dict[str, Any]
    state: Any
    boundary_figure: Any
    mechanism_figure: Any
    seconds: float
    key: str = ""
    notes: list[str] = field(default_factory=list)


def _inputs_key(inp: ExplorerInputs, design_text: str) -> str:
    import json

    rig = {k: (None if math.isnan(v) else v) for k, v in inp.rig.numeric_values().items()}
    rig.update({k: getattr(inp.rig, k) for k in CHOICE_FIELDS})
    return json.dumps({"design": design_text, "rig": rig, "phi_deg": inp.phi_deg, "psi_deg": inp.psi_deg,
                       "rating_N": inp.rating_N}, sort_keys=True)


def _leg_flags(state, pose_forces: Mapping[str, np.ndarray], rating: float | None, colliding: list[int]) -> list[str]:
    """Per leg: the conditions it breaks at the pose, interference and an exceeded rating."""
    from hexaload.model.bodies import BODY_NAMES, PAIRS

    flags = []
    for i in range(6):
        f = [name.replace("_", " ") for name in ("leg_too_short", "leg_too_long", "u_joint", "s_joint")
             if i + 1 in state.conditions[name]["legs"]]
        others = []
        for k in colliding:
            a, b = (int(v) for v in PAIRS[k])
            if a // 2 == i and a < 12:
                others.append(BODY_NAMES[b])
            elif b // 2 == i and b < 12:
                others.append(BODY_NAMES[a])
        if others:
            f.append("interferes with " + ", ".join(dict.fromkeys(others)))
        if rating is not None:
            worst = max((abs(float(v[i])) for v in pose_forces.values() if np.isfinite(v[i])), default=math.nan)
            if worst > rating:
                f.append(f"over rating ({worst:.0f} > {rating:g} N)")
        flags.append(", ".join(f))
    return flags


def evaluate_view(values: Mapping[str, Any], base_rig: Rig | None = None) -> ExplorerView:
    """Parse the fields and evaluate the full model: indices, boundary, the pose; figures.

    Raises
    ------
    ValueError
        A bad field (see :func:`parse_inputs`), or a pose where the Jacobian is exactly
        singular (no leg forces exist there).
    """
    import time

    from hexaload.explorer.mechanism_view import mechanism_bodies_3d
    from hexaload.model.bodies import PAIRS, pair_name
    from hexaload.model.geometry import mechanism
    from hexaload.model.indices import LIMIT_NAMES, compute_indices, workspace_boundary
    from hexaload.model.pose import pose_state
    from hexaload.plotting.interactive import boundary_profiles

    inp = parse_inputs(values, base_rig)
    t0 = time.perf_counter()
    x = inp.design.to_array()
    res = compute_indices(x, inp.rig)
    phi = np.deg2rad(np.arange(0.0, 360.0 + 1e-9, _PHI_STEP_DEG))
    psi_b, limit = workspace_boundary(x, inp.rig, phi=phi)
    k_pair = int(res.limit_pair)
    indices = {
        "wsi_deg": float(res.wsi_deg),
        "gsi_kn_per_um": float(res.gsi_kn_per_um),
        "gli": float(res.gli),
        "min_leg_clearance_mm": float(res.min_leg_clearance_mm),
        "peak_push_force_n": float(res.peak_push_force_n),
        "peak_pull_force_n": float(res.peak_pull_force_n),
        "wsi_limit": LIMIT_NAMES[int(res.limit)],
        "limit_text": str(res.limit_descriptions()),
        "limit_pair": pair_name(k_pair) if k_pair >= 0 else None,
        "limit_azimuth_deg": float(res.limit_azimuth_deg),
        "limit_leg": int(res.limit_leg),
    }
    mech = mechanism(x, inp.rig)
    notes: list[str] = []
    try:
        with np.errstate(all="ignore"):
            st = pose_state(mech, np.deg2rad(inp.psi_deg), np.deg2rad(inp.phi_deg))
    except np.linalg.LinAlgError:
        raise ValueError(f"the Jacobian is singular at the pose phi_deg = {inp.phi_deg:g}, psi_deg = {inp.psi_deg:g}: "
                         "no leg forces exist there; choose another pose") from None
    has_body = bool(mech.has_body)
    below = set(st.conditions["leg_interference"]["pairs"])  # the model's reading of the condition (none without a body)
    colliding = [k for k in range(len(PAIRS)) if pair_name(k) in below]
    violations = [name for name, c in st.conditions.items() if not c["ok"]]
    flags = _leg_flags(st, st.leg_forces_n, inp.rating_N, colliding)
    if not bool(mech.has_home):
        notes.append("this design has no home pose under this rig (home leg length shorter than the joint offset)")
    if not bool(mech.fits):
        notes.append(f"the leg bodies do not fit this design: barrel_length {float(mech.barrel_length):g} mm "
                     f"is not shorter than l_min {float(mech.l_min):g} mm (no room for the rod)")
    seconds = time.perf_counter() - t0
    design_text = ",".join(f"{v:.6g}" for v in x)
    key = _inputs_key(inp, design_text)
    finite = np.isfinite(st.clearances_mm)
    if finite.any():
        min_clear, min_pair = st.min_clearance
        k_min = int(np.argmin(np.where(finite, st.clearances_mm, np.inf)))
    else:
        min_clear, min_pair, k_min = math.nan, None, -1
    pose = {
        "feasible": bool(st.feasible),
        "violations": violations,
        "senses": list(st.leg_forces_n),
        "leg_forces_N": {k: np.asarray(v, dtype=float) for k, v in st.leg_forces_n.items()},
        "leg_lengths_mm": np.asarray(st.leg_lengths_mm, dtype=float),
        "l_min_mm": float(mech.l_min),
        "l_max_mm": float(mech.l_max),
        "leg_flags": flags,
        "min_clearance_mm": float(min_clear),
        "min_clearance_pair": min_pair,
        "colliding_pairs": [pair_name(k) for k in colliding],
        "colliding_bodies": sorted({int(b) for k in colliding for b in PAIRS[k]}),
        "has_body": has_body,
        "leg_clearance_mm": float(mech.leg_clearance),
        "barrel_length_mm": float(mech.barrel_length),
        "weight_N": np.asarray(st.weight_wrench[:3], dtype=float),
    }
    label = "this design"
    bfig = boundary_profiles(np.rad2deg(phi), [np.rad2deg(psi_b)], [indices["wsi_deg"]], [label],
                             limits=[[LIMIT_NAMES[int(k)] for k in limit]], pose=(inp.phi_deg, inp.psi_deg))
    sense = pose["senses"][0]
    masses = float(inp.rig.moving_mass) + float(inp.rig.barrel_mass) + float(inp.rig.rod_mass)
    r = np.asarray(st.rotation)
    mfig = mechanism_bodies_3d(
        st.base_joints_mm, st.platform_joints_mm, st.position_mm, st.specimen_point_mm, r[:, 2],
        st.body_start_mm, st.body_end_mm, st.body_radius_mm, pose["leg_forces_N"][sense],
        colliding_pairs=[tuple(int(b) for b in PAIRS[k]) for k in colliding],
        min_pair=(tuple(int(b) for b in PAIRS[k_min]), float(min_clear)) if k_min >= 0 else None,
        leg_lengths_mm=st.leg_lengths_mm, leg_flags=flags, force_N=float(inp.rig.test_force), sense=sense,
        leg_clearance_mm=float(mech.leg_clearance) if has_body else None,
        gravity=(np.asarray(inp.rig.gravity, dtype=float), st.position_mm + r @ np.asarray(inp.rig.moving_com, dtype=float))
        if masses > 0 else None,
        title=f"φ = {inp.phi_deg:g}°, ψ = {inp.psi_deg:g}°: legs coloured by force ({sense} {inp.rig.test_force:g} N, gravity)",
        meta={"design": design_text, "phi_deg": inp.phi_deg, "psi_deg": inp.psi_deg, "key": key},
    )
    return ExplorerView(inputs=inp, indices=indices, design_text=design_text, pose=pose, state=st, boundary_figure=bfig,
                        mechanism_figure=mfig, seconds=seconds, key=key, notes=notes)
