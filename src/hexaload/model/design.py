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
from pydantic import BaseModel, ConfigDict, ValidationError, field_validator

from hexaload import paper
from hexaload.io.config import StrictTypes, build_model, format_validation_error, read_toml_table
from hexaload.model.vocabulary import GENE_NAMES, GENE_UNITS, RIG_PARAMETER_NAMES, RIG_PARAMETER_UNITS
from hexaload.validation import Interval, plain

__all__ = [
    "BUILTIN_DESIGNS",
    "GENE_BOUNDS",
    "GENE_NAMES",
    "GENE_VALIDITY",
    "GENE_UNITS",
    "Design",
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


# Physical ranges of the rig parameters: (low, high, unit, low-is-open).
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
}
assert tuple(_RIG_RANGES) == RIG_PARAMETER_NAMES
assert all(_RIG_RANGES[k][2] == RIG_PARAMETER_UNITS[k] for k in RIG_PARAMETER_NAMES)


class Rig(StrictTypes, _Frozen):
    """Rig parameters, fixed during an optimisation (SPEC §1 and §8).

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

    @field_validator(*_RIG_RANGES, mode="before")
    @classmethod
    def _check_range(cls, value: Any, info) -> float:
        low, high, unit, open_low = _RIG_RANGES[info.field_name]
        try:
            x = float(value)
        except (TypeError, ValueError):
            raise ValueError(_range_error(info.field_name, low, high, unit, value, open_low=open_low)) from None
        if isinstance(value, bool) or not math.isfinite(x) or x > high or x < low or (open_low and x == low):
            raise ValueError(_range_error(info.field_name, low, high, unit, value, open_low=open_low))
        return x

    @field_validator("loading_side", mode="before")
    @classmethod
    def _check_side(cls, value: Any) -> str:
        if value not in ("outboard", "inboard"):
            raise ValueError(f"loading_side must be 'outboard' or 'inboard', got {value!r}")
        return value

    # -- TOML ---------------------------------------------------------------------------------
    @classmethod
    def from_mapping(cls, data: Mapping[str, Any], *, source: str = "rig") -> Rig:
        """Build a rig from a mapping, overriding the defaults; unknown keys are an error."""
        return build_model(cls, dict(data), source)

    @classmethod
    def from_toml(cls, path: str | Path) -> Rig:
        """Read the ``[rig]`` table of a TOML file (other tables are left to their readers)."""
        return cls.from_mapping(read_toml_table(path, "rig", required=True), source=f"{path} [rig]")

    def to_toml(self) -> str:
        """The rig as a TOML document with a single ``[rig]`` table."""
        import tomli_w

        return tomli_w.dumps({"rig": self.model_dump()})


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
