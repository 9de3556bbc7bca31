"""Validated value objects: the rig parameters and the design vector (SPEC §1).

Units at this boundary are the SPEC's: lengths in mm, angles in degrees, forces in N.
Everything past this module works in radians on plain numpy arrays.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from hexaload import paper
from hexaload.io.config import StrictTypes, build_model, format_validation_error, read_toml_table
from hexaload.model.vocabulary import (
    GENE_NAMES,
    GENE_UNITS,
    RIG_PARAMETER_NAMES,
    RIG_PARAMETER_UNITS,
    RIG_VECTOR_PARAMETERS,
)
from hexaload.validation import Interval, plain

__all__ = [
    "BUILTIN_DESIGNS",
    "GENE_BOUNDS",
    "GENE_NAMES",
    "GENE_VALIDITY",
    "GENE_UNITS",
    "Design",
    "Joints",
    "RIG_PARAMETER_NAMES",
    "Rig",
    "check_design_array",
    "check_rig_arrays",
    "format_validation_error",
    "parse_design",
    "read_designs_csv",
]

#: The paper's design space, shape (5, 2) (rows follow :data:`GENE_NAMES`): the bounds of its
#: study (optimiser bounds, sampling box), not a validity rule of the model (SPEC §1); any
#: design within :data:`GENE_VALIDITY` may be evaluated.
GENE_BOUNDS: np.ndarray = np.array(
    [[300.0, 800.0], [15.0, 40.0], [15.0, 40.0], [0.5, 1.0], [300.0, 500.0]]
)
GENE_BOUNDS.setflags(write=False)

#: Physical validity of each gene (finite numbers in these ranges). In the joint layout of
#: SPEC §1 the base joints sit at 120k -/+ theta_2/2 and the platform joints at
#: 120k -/+ (60 - theta_1/2) (k = 0, 1, 2), so going round either circle the gaps between
#: neighbouring joints alternate between theta (within a pair: B1B2, A2A3, ...) and
#: 120 - theta (between pairs: B2B3, A1A2, ...). The six joints are distinct and keep their
#: order (no pair overlaps or swaps) exactly for 0 < theta < 120 deg; at 0 the joints of a pair
#: coincide, at 120 those of neighbouring pairs do.
GENE_VALIDITY: dict[str, Interval] = {
    "rod_length": Interval("number", 0.0, None, "neither", "mm"),
    "theta_platform": Interval("number", 0.0, 120.0, "neither", "deg"),
    "theta_base": Interval("number", 0.0, 120.0, "neither", "deg"),
    "radius_ratio": Interval("number", 0.0, None, "neither"),
    "stroke": Interval("number", 0.0, None, "neither", "mm"),
}
assert tuple(GENE_VALIDITY) == GENE_NAMES and all(GENE_VALIDITY[g].unit == u for g, u in zip(GENE_NAMES, GENE_UNITS))

#: The built-in designs: the paper's ``x_init`` (``baseline``) and ``x_opt`` (``paper-optimum``).
BUILTIN_DESIGNS: dict[str, tuple[float, ...]] = dict(paper.DESIGNS)


def _fmt(x: float) -> str:
    return f"{x:g}"


def _range_error(name: str, low: float, high: float, unit: str, value: Any, *, open_low=False) -> str:
    lo = "(" if open_low else "["
    u = f" {unit}" if unit else ""
    return f"{name} must lie in {lo}{_fmt(low)}, {_fmt(high)}]{u}, got {plain(value)}"


class _Frozen(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, validate_default=True)


# Physical ranges of the rig parameters: (low, high, unit, low-is-open). The components of a
# 3-vector parameter (gravity_x, ...) have the range of each component.
_RIG_RANGES: dict[str, tuple[float, float, str, bool]] = {
    "base_radius": (0.0, 10_000.0, "mm", True),
    "dead_length": (0.0, 10_000.0, "mm", False),
    "home_fraction": (0.0, 1.0, "", False),
    "u_joint_max": (0.0, 90.0, "deg", True),
    "s_joint_max": (0.0, 180.0, "deg", True),
    "leg_rigidity": (0.0, 1e13, "N", True),
    "test_force": (0.0, 1e9, "N", True),
    "min_inverse_condition": (0.0, 1.0, "", False),
    "psi_search_max": (0.0, 90.0, "deg", True),
    "barrel_length": (0.0, 10_000.0, "mm", True),
    "barrel_diameter": (0.0, 5_000.0, "mm", False),
    "bore_diameter": (0.0, 5_000.0, "mm", False),
    "rod_diameter": (0.0, 5_000.0, "mm", False),
    "loading_rod_diameter": (0.0, 5_000.0, "mm", False),
    "leg_clearance": (0.0, 1_000.0, "mm", False),
    "gravity_x": (-1_000.0, 1_000.0, "m/s²", False),
    "gravity_y": (-1_000.0, 1_000.0, "m/s²", False),
    "gravity_z": (-1_000.0, 1_000.0, "m/s²", False),
    "moving_mass": (0.0, 1e6, "kg", False),
    "moving_com_x": (-10_000.0, 10_000.0, "mm", False),
    "moving_com_y": (-10_000.0, 10_000.0, "mm", False),
    "moving_com_z": (-10_000.0, 10_000.0, "mm", False),
    "barrel_mass": (0.0, 1e5, "kg", False),
    "barrel_com": (0.0, 10_000.0, "mm", False),
    "rod_mass": (0.0, 1e5, "kg", False),
    "rod_com": (0.0, 10_000.0, "mm", False),
    "youngs_modulus": (0.0, 1e7, "N/mm²", True),
    "u_joint_stiffness": (0.0, 1e6, "kN/µm", False),
    "s_joint_stiffness": (0.0, 1e6, "kN/µm", False),
    "oil_bulk_modulus": (0.0, 1e6, "N/mm²", True),
    "dead_volume": (0.0, 1e12, "mm³", True),
    "load_cell_stiffness": (0.0, 1e6, "kN/µm", False),
}
assert tuple(_RIG_RANGES) == RIG_PARAMETER_NAMES
assert all(_RIG_RANGES[k][2] == RIG_PARAMETER_UNITS[k] for k in RIG_PARAMETER_NAMES)

#: Scalar fields of :class:`Rig` that are numeric rig parameters (the vector ones are split).
_SCALAR_FIELDS: tuple[str, ...] = tuple(
    k for k in RIG_PARAMETER_NAMES if not any(k in comps for comps in RIG_VECTOR_PARAMETERS.values())
)
#: Fields whose default is derived from the design (None in :class:`Rig`, NaN in arrays).
_DERIVED_DEFAULTS: dict[str, str] = {
    "barrel_length": "0.9 l_min",
    "barrel_com": "barrel_length / 2",
    "rod_com": "stroke / 2",
}
#: The physical-rig fields of SPEC §11-12: left out of the rig's record (``model_dump``) while
#: at their defaults, so that the run folders of the paper's model (legs are lines, nothing
#: weighs anything) record exactly what they recorded before these parameters existed.
_PHYSICAL_DEFAULTS: dict[str, Any] = {
    "barrel_length": None,
    "barrel_diameter": 0.0,
    "bore_diameter": 0.0,
    "rod_diameter": 0.0,
    "loading_rod_diameter": 0.0,
    "leg_clearance": 5.0,
    "gravity": (0.0, 0.0, -9.81),
    "moving_mass": 0.0,
    "moving_com": (0.0, 0.0, 0.0),
    "barrel_mass": 0.0,
    "barrel_com": None,
    "rod_mass": 0.0,
    "rod_com": None,
    "test_force_sense": "push",
    "leg_model": "rigidity",
    "youngs_modulus": 2.1e5,
    "u_joint_stiffness": 0.0,
    "s_joint_stiffness": 0.0,
    "oil_bulk_modulus": 1400.0,
    "dead_volume": 2e5,
    "load_cell_stiffness": 0.0,
    "joints": None,
    "leg_offsets": (0.0,) * 6,
}


def _physical(name: str):
    """A physical-rig field: its default, left out of ``model_dump`` while at it."""
    default = _PHYSICAL_DEFAULTS[name]

    def at_default(value: Any) -> bool:
        if isinstance(value, BaseModel) or isinstance(default, BaseModel):
            return value is default
        return value == default

    return Field(default, exclude_if=at_default)


def _check_number(name: str, value: Any, *, allow_none: bool = False) -> float | None:
    """``value`` as a float within ``_RIG_RANGES[name]``, or the one range message."""
    low, high, unit, open_low = _RIG_RANGES[name]
    if value is None and allow_none:
        return None
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ValueError(_range_error(name, low, high, unit, value, open_low=open_low)) from None
    if isinstance(value, bool) or not math.isfinite(x) or x > high or x < low or (open_low and x == low):
        raise ValueError(_range_error(name, low, high, unit, value, open_low=open_low))
    return x


def _check_points(name: str, value: Any, count: int) -> tuple[tuple[float, float, float], ...]:
    """``count`` points of three finite numbers each (mm)."""
    try:
        rows = [list(r) for r in value]
    except TypeError:
        rows = None
    if rows is None or len(rows) != count or any(len(r) != 3 for r in rows):
        raise ValueError(f"{name} must be {count} points of 3 numbers each ([x, y, z] in mm), got {value!r}")
    out = []
    for i, r in enumerate(rows):
        pt = []
        for v in r:
            try:
                x = float(v)
            except (TypeError, ValueError):
                x = math.nan
            if isinstance(v, bool | str) or not math.isfinite(x) or abs(x) > 1e5:
                raise ValueError(f"{name} point {i + 1} must be 3 numbers in [-100000, 100000] mm, got {plain(v)}")
            pt.append(x)
        out.append(tuple(pt))
    return tuple(out)  # type: ignore[return-value]


class Joints(_Frozen):
    """Measured joint centres of a built rig (SPEC §12), replacing the layout of SPEC §1.

    Attributes
    ----------
    base : tuple of 6 (x, y, z)
        B_1..B_6 in the base frame, mm.
    platform : tuple of 6 (x, y, z)
        A_1..A_6 in the platform frame (origin P), mm.
    """

    base: tuple[tuple[float, float, float], ...]
    platform: tuple[tuple[float, float, float], ...]

    @field_validator("base", "platform", mode="before")
    @classmethod
    def _check(cls, value: Any, info) -> tuple:
        return _check_points(f"joints.{info.field_name}", value, 6)

    def arrays(self) -> tuple[np.ndarray, np.ndarray]:
        """``(base, platform)`` as float arrays of shape (6, 3), mm."""
        return np.array(self.base, dtype=float), np.array(self.platform, dtype=float)


class Rig(StrictTypes, _Frozen):
    """Rig parameters, fixed during an optimisation (SPEC §1, §8, §11 and §12).

    Attributes
    ----------
    base_radius : float
        Radius R of the base joint circle, mm. The platform radius is ``radius_ratio * R``.
    dead_length : float
        Actuator length at full retraction minus stroke, mm:
        ``l_min = stroke + dead_length`` and ``l_max = l_min + stroke``.
    home_fraction : float
        Every leg is at ``l_min + home_fraction * stroke`` at the home pose.
    loading_side : {"outboard", "inboard"}
        Where the specimen joint Q lies relative to the platform at home.
    u_joint_max, s_joint_max : float
        Joint angle limits, deg (leg against the base normal / the platform normal).
    leg_rigidity : float
        Axial rigidity EA of a leg, N; leg stiffness ``k_i = EA / l_i``.
    test_force : float
        Magnitude f of the representative test force, N.
    min_inverse_condition : float
        Singularity threshold on ``sigma_min / sigma_max`` of the normalised Jacobian.
    psi_search_max : float
        Largest polar angle searched for the workspace, deg.
    barrel_length : float or None
        Barrel length c from the base joint centre along the leg, mm (SPEC §11); None: 0.9 l_min.
        A design with ``l_min <= c`` has no room for its rod.
    barrel_diameter, bore_diameter, rod_diameter, loading_rod_diameter : float
        Outer barrel diameter D_b, piston bore D, rod diameter d and the diameter of the
        loading rod P -> Q, mm; 0 = a line (SPEC §11). Nested: ``bore < barrel`` when a bore is
        set, ``rod < bore`` (or ``rod < barrel`` without a bore).
    leg_clearance : float
        Smallest clearance between two bodies for a feasible pose, mm, when any diameter is set
        (SPEC §11.1).
    gravity : (float, float, float)
        Gravity g in the base frame, m/s² (default a rig standing on the floor).
    moving_mass : float
        Mass of platform, loading rod, fixture and load cell, kg.
    moving_com : (float, float, float)
        Their centre of mass in the platform frame from P, mm.
    barrel_mass, rod_mass : float
        Mass of each leg's barrel and rod, kg.
    barrel_com : float or None
        Barrel centre of mass, mm from B_i along the leg; None: barrel_length / 2.
    rod_com : float or None
        Rod centre of mass, mm from A_i back along the leg; None: stroke / 2.
    test_force_sense : {"push", "pull", "both"}
        The test force pushes the specimen along n (SPEC §3), pulls it, or both (the worse of
        the two per index).
    leg_model : {"rigidity", "hydraulic"}
        Leg axial stiffness (SPEC §11.3): ``leg_rigidity / l_i`` (the paper's), or barrel, rod,
        the closed oil column of a double-acting cylinder at the piston's position and both
        joints in series (needs the barrel, bore and rod diameters).
    youngs_modulus : float
        E of barrels, rods and the loading rod, N/mm² (SPEC §11.3, §11.4).
    u_joint_stiffness, s_joint_stiffness : float
        Axial stiffness of the base and platform joints, kN/µm; 0 = rigid.
    oil_bulk_modulus : float
        β of the oil, N/mm².
    dead_volume : float
        Oil volume per chamber beyond the swept one (hoses, valve block), mm³; > 0.
    load_cell_stiffness : float
        Axial stiffness of the load cell in series with the loading rod, kN/µm; 0 = rigid.
    joints : Joints or None
        Measured joint centres (SPEC §12); None: the layout of SPEC §1.
    leg_offsets : tuple of 6 float
        Leg offsets o_i of a calibrated rig, mm: the controller reads ``|l_i| - o_i``.
    """

    # Defaults from the calibration study against the paper's Table 4 (SPEC §8, docs/calibration.md):
    # base_radius, dead_length, loading_side, u_joint_max and leg_rigidity were calibrated; the
    # others keep the SPEC's starting values, to which the calibration is insensitive.
    base_radius: float = 600.0
    dead_length: float = 100.0
    home_fraction: float = 0.5
    loading_side: Literal["outboard", "inboard"] = "inboard"
    u_joint_max: float = 48.0
    s_joint_max: float = 60.0
    leg_rigidity: float = 1.8e8
    test_force: float = 10_000.0
    min_inverse_condition: float = 0.01
    psi_search_max: float = 60.0
    # the physical rig (SPEC §11, §12); the defaults leave the paper's model unchanged
    barrel_length: float | None = _physical("barrel_length")
    barrel_diameter: float = _physical("barrel_diameter")
    bore_diameter: float = _physical("bore_diameter")
    rod_diameter: float = _physical("rod_diameter")
    loading_rod_diameter: float = _physical("loading_rod_diameter")
    leg_clearance: float = _physical("leg_clearance")
    gravity: tuple[float, float, float] = _physical("gravity")
    moving_mass: float = _physical("moving_mass")
    moving_com: tuple[float, float, float] = _physical("moving_com")
    barrel_mass: float = _physical("barrel_mass")
    barrel_com: float | None = _physical("barrel_com")
    rod_mass: float = _physical("rod_mass")
    rod_com: float | None = _physical("rod_com")
    test_force_sense: Literal["push", "pull", "both"] = _physical("test_force_sense")
    leg_model: Literal["rigidity", "hydraulic"] = _physical("leg_model")
    youngs_modulus: float = _physical("youngs_modulus")
    u_joint_stiffness: float = _physical("u_joint_stiffness")
    s_joint_stiffness: float = _physical("s_joint_stiffness")
    oil_bulk_modulus: float = _physical("oil_bulk_modulus")
    dead_volume: float = _physical("dead_volume")
    load_cell_stiffness: float = _physical("load_cell_stiffness")
    joints: Joints | None = _physical("joints")
    leg_offsets: tuple[float, float, float, float, float, float] = _physical("leg_offsets")

    @field_validator(*_SCALAR_FIELDS, mode="before")
    @classmethod
    def _check_range(cls, value: Any, info) -> float | None:
        return _check_number(info.field_name, value, allow_none=info.field_name in _DERIVED_DEFAULTS)

    @field_validator(*RIG_VECTOR_PARAMETERS, mode="before")
    @classmethod
    def _check_vector(cls, value: Any, info) -> tuple[float, float, float]:
        comps = RIG_VECTOR_PARAMETERS[info.field_name]
        unit = RIG_PARAMETER_UNITS[comps[0]]
        if isinstance(value, str | bytes) or not hasattr(value, "__len__") or len(value) != 3:
            raise ValueError(f"{info.field_name} must be 3 numbers [x, y, z] in {unit}, got {plain(value)}")
        return tuple(_check_number(c, v) for c, v in zip(comps, value, strict=True))  # type: ignore[return-value]

    @field_validator("leg_offsets", mode="before")
    @classmethod
    def _check_offsets(cls, value: Any) -> tuple[float, ...]:
        if isinstance(value, str | bytes) or not hasattr(value, "__len__") or len(value) != 6:
            raise ValueError(f"leg_offsets must be 6 numbers (mm, one per leg), got {plain(value)}")
        out = []
        for i, v in enumerate(value):
            try:
                x = float(v)
            except (TypeError, ValueError):
                x = math.nan
            if isinstance(v, bool) or not math.isfinite(x) or abs(x) > 1_000.0:
                raise ValueError(f"leg_offsets item {i + 1} must lie in [-1000, 1000] mm, got {plain(v)}")
            out.append(x)
        return tuple(out)

    @field_validator("loading_side", mode="before")
    @classmethod
    def _check_side(cls, value: Any) -> str:
        if value not in ("outboard", "inboard"):
            raise ValueError(f"loading_side must be 'outboard' or 'inboard', got {value!r}")
        return value

    @field_validator("leg_model", mode="before")
    @classmethod
    def _check_leg_model(cls, value: Any) -> str:
        if value not in ("rigidity", "hydraulic"):
            raise ValueError(f"leg_model must be 'rigidity' or 'hydraulic', got {value!r}")
        return value

    @field_validator("test_force_sense", mode="before")
    @classmethod
    def _check_sense(cls, value: Any) -> str:
        if value not in ("push", "pull", "both"):
            raise ValueError(f"test_force_sense must be 'push', 'pull' or 'both', got {value!r}")
        return value

    @model_validator(mode="after")
    def _check_nesting(self) -> Rig:
        problem = leg_size_problem(self.barrel_diameter, self.bore_diameter, self.rod_diameter)
        if problem:
            raise ValueError(problem)
        if self.leg_model == "hydraulic":
            missing = [k for k in ("barrel_diameter", "bore_diameter", "rod_diameter") if not getattr(self, k) > 0]
            if missing:
                raise ValueError(
                    f"leg_model 'hydraulic' needs {', '.join(missing)} > 0 mm (the barrel, bore and rod sections), "
                    f"got {', '.join(plain(getattr(self, k)) for k in missing)}"
                )
        return self

    # -- numeric parameters -----------------------------------------------------------------
    def numeric_values(self) -> dict[str, float]:
        """The numeric rig parameters by :data:`RIG_PARAMETER_NAMES` (vectors split into their
        components; a derived default, None here, is NaN)."""
        out: dict[str, float] = {}
        for name in RIG_PARAMETER_NAMES:
            for vec, comps in RIG_VECTOR_PARAMETERS.items():
                if name in comps:
                    out[name] = float(getattr(self, vec)[comps.index(name)])
                    break
            else:
                v = getattr(self, name)
                out[name] = math.nan if v is None else float(v)
        return out

    def with_values(self, values: Mapping[str, float], *, source: str = "rig") -> Rig:
        """A copy with numeric parameters replaced (names of :data:`RIG_PARAMETER_NAMES`, vector
        components included), validated as a new rig."""
        data = {k: getattr(self, k) for k in type(self).model_fields}
        for name, value in values.items():
            for vec, comps in RIG_VECTOR_PARAMETERS.items():
                if name in comps:
                    vals = list(data[vec])
                    vals[comps.index(name)] = value
                    data[vec] = tuple(vals)
                    break
            else:
                if name not in type(self).model_fields or name not in RIG_PARAMETER_NAMES:
                    raise ValueError(f"{source}: unknown rig parameter {name!r}; numeric ones: {', '.join(RIG_PARAMETER_NAMES)}")
                data[name] = value
        return build_model(type(self), data, source)

    # -- TOML ---------------------------------------------------------------------------------
    @classmethod
    def from_mapping(cls, data: Mapping[str, Any], *, source: str = "rig") -> Rig:
        """Build a rig from a mapping, overriding the defaults; unknown keys are an error."""
        return build_model(cls, dict(data), source)

    @classmethod
    def from_toml(cls, path: str | Path) -> Rig:
        """Read the ``[rig]`` table of a TOML file (other tables are left to their readers;
        measured joints are its sub-table ``[rig.joints]``)."""
        return cls.from_mapping(read_toml_table(path, "rig", required=True), source=f"{path} [rig]")

    def to_toml(self) -> str:
        """The rig as a TOML document with a single ``[rig]`` table: every parameter (a derived
        default, which TOML cannot write as a value, as a comment)."""
        lines = ["[rig]"]
        for name in type(self).model_fields:
            value = getattr(self, name)
            if name == "joints":
                continue
            if value is None:
                lines.append(f"# {name} = {_DERIVED_DEFAULTS[name]} (the default; give a number to set it)")
            else:
                lines.append(f"{name} = {_toml_value(value)}")
        if self.joints is not None:
            lines.append("")
            lines.append("[rig.joints]  # measured joint centres, mm (SPEC §12)")
            for part in ("base", "platform"):
                points = getattr(self.joints, part)
                lines.append(f"{part} = [")
                lines += [f"    {_toml_value(p)}," for p in points]
                lines.append("]")
        return "\n".join(lines) + "\n"


def _toml_value(value: Any) -> str:
    """A TOML literal of a number, string or flat sequence of numbers (one line)."""
    import tomli_w

    if isinstance(value, tuple | list):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    return tomli_w.dumps({"v": value}).partition("= ")[2].strip()


def leg_sizes_nest(barrel, bore, rod) -> np.ndarray:
    """Whether leg diameters nest, elementwise over arrays (the test of :func:`leg_size_problem`)."""
    Db, Dp, d = (np.asarray(v, dtype=float) for v in (barrel, bore, rod))
    bad = (Dp > 0) & ~(Dp < Db)
    bad |= (d > 0) & (Dp > 0) & ~(d < Dp)
    bad |= (d > 0) & (Dp == 0) & (Db > 0) & ~(d < Db)
    return ~bad


def leg_size_problem(barrel, bore, rod) -> str | None:
    """Why the diameters of a leg do not nest (bore inside the barrel, rod inside the bore, or
    inside the barrel without a bore), or None; arguments in mm (0 = not set)."""
    if bore > 0 and not bore < barrel:
        return f"bore_diameter must be smaller than barrel_diameter ({plain(barrel)} mm), got {plain(bore)}"
    if rod > 0 and bore > 0 and not rod < bore:
        return f"rod_diameter must be smaller than bore_diameter ({plain(bore)} mm), got {plain(rod)}"
    if rod > 0 and bore == 0 and barrel > 0 and not rod < barrel:
        return f"rod_diameter must be smaller than barrel_diameter ({plain(barrel)} mm), got {plain(rod)}"
    return None


def check_rig_arrays(rig_arrays: Mapping[str, Any] | None, batch_shape: tuple[int, ...]) -> dict[str, np.ndarray]:
    """Validate rig parameters given design by design (SPEC §5a).

    Parameters
    ----------
    rig_arrays : mapping of str to array_like, or None
        Keys among :data:`RIG_PARAMETER_NAMES` (``loading_side`` is one value per rig); each
        value broadcastable to ``batch_shape``, in the units of :class:`Rig` (mm, deg, N), every
        element within the range that :class:`Rig` accepts for that parameter.
    batch_shape : tuple of int
        Batch shape of the designs.

    Returns
    -------
    dict of str to ndarray
        Float arrays of shape ``batch_shape`` (copies), in the order of
        :data:`RIG_PARAMETER_NAMES`.

    Raises
    ------
    ValueError
        Unknown key, a value that does not broadcast, or an element out of range (the message
        names the parameter, the element, the allowed range and the value).
    """
    if rig_arrays is None:
        return {}
    if not isinstance(rig_arrays, Mapping):
        raise ValueError(f"rig_arrays must be a mapping of rig parameter names to arrays, got {type(rig_arrays).__name__}")
    unknown = [k for k in rig_arrays if k not in RIG_PARAMETER_NAMES]
    if unknown:
        raise ValueError(
            f"rig_arrays must have keys among {', '.join(RIG_PARAMETER_NAMES)} "
            f"(loading_side is one value per rig), got {', '.join(repr(k) for k in unknown)}"
        )
    out: dict[str, np.ndarray] = {}
    for key in RIG_PARAMETER_NAMES:
        if key not in rig_arrays:
            continue
        value = rig_arrays[key]
        try:
            arr = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            raise ValueError(f"rig_arrays[{key!r}] must be numbers, got {value!r}") from None
        given_ndim = arr.ndim
        try:
            arr = np.array(np.broadcast_to(arr, batch_shape), dtype=float)
        except ValueError:
            raise ValueError(
                f"rig_arrays[{key!r}] must broadcast to the designs' batch shape {batch_shape}, got shape {arr.shape}"
            ) from None
        low, high, unit, open_low = _RIG_RANGES[key]
        bad = ~(np.isfinite(arr) & (arr <= high) & ((arr > low) if open_low else (arr >= low)))
        if bad.any():
            i = int(np.flatnonzero(bad.ravel())[0])
            index = tuple(int(v) for v in np.unravel_index(i, arr.shape))
            where = "" if given_ndim == 0 else f" (design {index[0] if arr.ndim == 1 else index})"
            raise ValueError(
                f"rig_arrays[{key!r}]{where}: "
                + _range_error(key, low, high, unit, float(arr.ravel()[i]), open_low=open_low)
            )
        out[key] = arr
    return out


def _gene_error(gene: str, value: Any) -> str:
    """The one message form for an invalid gene: name, allowed range and the value."""
    return f"{gene} must be {GENE_VALIDITY[gene].describe()}, got {plain(value)}"


def _valid_genes(X: np.ndarray, j: int) -> np.ndarray:
    """Which entries of ``X[..., j]`` are valid values of gene ``j`` (finite, in range)."""
    iv = GENE_VALIDITY[GENE_NAMES[j]]
    col = X[..., j]
    with np.errstate(invalid="ignore"):
        ok = np.isfinite(col)
        if iv.low is not None:
            ok &= (col >= iv.low) if iv.closed in ("both", "left") else (col > iv.low)
        if iv.high is not None:
            ok &= (col <= iv.high) if iv.closed in ("both", "right") else (col < iv.high)
    return ok


def _check_gene_columns(X: np.ndarray, where) -> None:
    """Raise for the first invalid gene of rows ``X`` (n, 5); ``where(i)`` prefixes the row."""
    for j, gene in enumerate(GENE_NAMES):
        bad = ~_valid_genes(X, j)
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise ValueError(where(i) + _gene_error(gene, float(X[i, j])))


class Design(_Frozen):
    """One design vector ``x = [L_rod, theta_1, theta_2, r/R, stroke]`` (SPEC §1).

    Each gene must be physically valid (:data:`GENE_VALIDITY`): positive rod length, stroke and
    radius ratio, joint angles in (0, 120) deg. The paper's box :data:`GENE_BOUNDS` is the
    design space of its study, not a rule here.
    """

    rod_length: float
    theta_platform: float
    theta_base: float
    radius_ratio: float
    stroke: float

    @field_validator(*GENE_NAMES, mode="before")
    @classmethod
    def _check_gene(cls, value: Any, info) -> float:
        gene = info.field_name
        try:
            x = float(value)
        except (TypeError, ValueError):
            raise ValueError(_gene_error(gene, value)) from None
        if isinstance(value, bool) or not math.isfinite(x) or not GENE_VALIDITY[gene].contains(x):
            raise ValueError(_gene_error(gene, value if isinstance(value, bool) else x))
        return x

    @classmethod
    def from_array(cls, x: Any) -> Design:
        """Build from a sequence of five numbers in gene order."""
        arr = list(np.asarray(x, dtype=float).ravel())
        if len(arr) != len(GENE_NAMES):
            raise ValueError(
                f"a design needs {len(GENE_NAMES)} values ({', '.join(GENE_NAMES)}), got {len(arr)}"
            )
        try:
            return cls(**dict(zip(GENE_NAMES, arr, strict=True)))
        except ValidationError as exc:
            raise ValueError(format_validation_error(exc)) from None

    @classmethod
    def from_name(cls, name: str) -> Design:
        """One of the built-in designs: ``baseline`` (x_init) or ``paper-optimum`` (x_opt)."""
        if name not in BUILTIN_DESIGNS:
            raise ValueError(f"unknown design name {name!r}; built-in designs: {', '.join(BUILTIN_DESIGNS)}")
        return cls.from_array(BUILTIN_DESIGNS[name])

    def to_array(self) -> np.ndarray:
        """The genes as a float array of shape (5,)."""
        return np.array([getattr(self, g) for g in GENE_NAMES], dtype=float)


def parse_design(text: str) -> Design:
    """Parse a design given by name (``baseline``) or as five comma-separated numbers."""
    text = text.strip()
    if text in BUILTIN_DESIGNS:
        return Design.from_name(text)
    parts = [p.strip() for p in text.split(",")]
    if len(parts) != len(GENE_NAMES):
        raise ValueError(
            f"design {text!r}: give a built-in name ({', '.join(BUILTIN_DESIGNS)}) or "
            f"{len(GENE_NAMES)} comma-separated numbers ({', '.join(GENE_NAMES)})"
        )
    values = []
    for gene, p in zip(GENE_NAMES, parts, strict=True):
        try:
            values.append(float(p))
        except ValueError:
            raise ValueError(f"design {text!r}: {gene} must be a number, got {p!r}") from None
    return Design.from_array(values)


def check_design_array(x: Any, *, name: str = "designs") -> np.ndarray:
    """Validate a batch of design vectors, shape ``(..., 5)``; return it as a float array.

    Raises
    ------
    ValueError
        If the last axis is not of length 5 or a gene is not physically valid
        (:data:`GENE_VALIDITY`, NaN and infinities included); the message names the gene, the
        row, the allowed range and the value.
    """
    arr = np.asarray(x, dtype=float)
    if arr.ndim == 0 or arr.shape[-1] != len(GENE_NAMES):
        raise ValueError(
            f"{name} must have shape (..., {len(GENE_NAMES)}) with genes {', '.join(GENE_NAMES)}; "
            f"got shape {arr.shape}"
        )
    flat = arr.reshape(-1, len(GENE_NAMES))
    _check_gene_columns(flat, lambda i: f"{name} (row {i}): " if flat.shape[0] > 1 else f"{name}: ")
    return arr


def read_designs_csv(path) -> np.ndarray:
    """Read designs from a CSV file with one column per gene (:data:`GENE_NAMES`).

    Other columns are ignored. Every value is checked (:data:`GENE_VALIDITY`); an error names
    the file, the line (1 = header), the gene, the allowed range and the value.

    Returns
    -------
    designs : ndarray, shape (n, 5)
    """
    from hexaload.io.tables import read_numeric_csv

    cols = read_numeric_csv(path, GENE_NAMES, allow_nan=True)  # NaN and inf get the gene message below
    X = np.column_stack([cols[g] for g in GENE_NAMES]) if cols[GENE_NAMES[0]].size else np.zeros((0, 5))
    _check_gene_columns(X, lambda i: f"{path}, line {i + 2}: ")
    if X.shape[0] == 0:
        raise ValueError(f"{path}: no designs (the file has a header but no rows)")
    return X
