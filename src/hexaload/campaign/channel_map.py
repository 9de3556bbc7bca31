"""The channel map of a controller/DAQ time-series log (``--channels MAP.toml``).

It says which channels of the log hold the time, the three force components, the optional step
(condition id) and leg-length channels, their units, the frame of the force sensor, and how
holds are found. Unknown tables and keys are errors naming the key::

    [channels]
    time = "t"            # required
    fx = "Fx"             # required: the three force channels
    fy = "Fy"
    fz = "Fz"
    step = "step"         # optional: condition id during its hold, 0 between holds
    # l1 = "L1" ... l6 = "L6"   optional leg lengths (all six or none)

    [units]
    time = "s"            # s | ms
    force = "kN"          # N | kN
    length = "mm"         # mm | m (leg channels)
    force_scale = 1.0     # multiplies the forces after the unit conversion

    [frame]
    sensor = "platform"   # base | platform
    pose = "commanded"    # commanded | measured (needs l1..l6)

    [holds]
    settle_s = 0.5        # discarded at the start of each hold
    min_hold_s = 1.0      # shorter holds are reported, not used

Channel names of a TDMS file are ``"group/channel"`` (or ``"channel"`` when unique); of an HDF5
file the dataset path (``"daq/Fx"``).
"""

from __future__ import annotations

import math
import tomllib
from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, ValidationError, field_validator, model_validator

from hexaload.io.config import format_validation_error

__all__ = [
    "FORCE_UNITS",
    "LENGTH_UNITS",
    "TIME_UNITS",
    "ChannelMap",
    "Channels",
    "Frame",
    "Holds",
    "Units",
    "load_channel_map",
]

#: Factor to s, N, mm of each accepted unit.
TIME_UNITS = {"s": 1.0, "ms": 1e-3}
FORCE_UNITS = {"N": 1.0, "kN": 1e3}
LENGTH_UNITS = {"mm": 1.0, "m": 1e3}
LEG_KEYS = tuple(f"l{i}" for i in range(1, 7))


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class Channels(_Strict):
    """Names of the channels in the log (``[channels]``)."""

    time: str
    fx: str
    fy: str
    fz: str
    step: str | None = None
    l1: str | None = None
    l2: str | None = None
    l3: str | None = None
    l4: str | None = None
    l5: str | None = None
    l6: str | None = None

    @field_validator("*")
    @classmethod
    def _nonempty(cls, v: str | None, info) -> str | None:
        if v is not None and not v.strip():
            raise ValueError(f"channels.{info.field_name} must be a non-empty channel name, got {v!r}")
        return v

    @model_validator(mode="after")
    def _legs_and_duplicates(self) -> Channels:
        legs = [getattr(self, k) for k in LEG_KEYS]
        given = [k for k, v in zip(LEG_KEYS, legs, strict=True) if v is not None]
        if given and len(given) != 6:
            missing = [k for k in LEG_KEYS if k not in given]
            raise ValueError(f"channels: give all six leg channels l1..l6 or none; missing {', '.join(missing)}")
        names = [(k, getattr(self, k)) for k in type(self).model_fields if getattr(self, k) is not None]
        seen: dict[str, str] = {}
        for k, v in names:
            if v in seen:
                raise ValueError(f"channels.{k} and channels.{seen[v]} name the same channel {v!r}")
            seen[v] = k
        return self

    @property
    def legs(self) -> tuple[str, ...] | None:
        """The six leg channels, or None."""
        return None if self.l1 is None else tuple(getattr(self, k) for k in LEG_KEYS)

    def used(self) -> dict[str, str]:
        """Key -> channel name of every channel given, in the order time, fx, fy, fz, step, l1..l6."""
        return {k: getattr(self, k) for k in type(self).model_fields if getattr(self, k) is not None}


class Units(_Strict):
    """Units of the channels (``[units]``)."""

    time: Literal["s", "ms"] = "s"
    force: Literal["N", "kN"] = "N"
    length: Literal["mm", "m"] = "mm"
    force_scale: float = 1.0

    @field_validator("force_scale")
    @classmethod
    def _scale(cls, v: float) -> float:
        if not (math.isfinite(v) and 0.0 < v <= 1e9):
            raise ValueError(f"units.force_scale must be a number in (0, 1e9], got {v!r}")
        return v

    def factors(self) -> dict[str, float]:
        """Multipliers to s, N and mm: ``{"time", "force", "length"}``."""
        return {
            "time": TIME_UNITS[self.time],
            "force": FORCE_UNITS[self.force] * self.force_scale,
            "length": LENGTH_UNITS[self.length],
        }


class Frame(_Strict):
    """Frame of the force sensor (``[frame]``).

    ``sensor = "base"``: the readings are in the base frame. ``"platform"``: in the platform
    (rod) frame, rotated into the base frame with the plan's commanded pose (``pose =
    "commanded"``) or with the pose from the measured leg lengths by forward kinematics
    (``pose = "measured"``, needs the leg channels).
    """

    sensor: Literal["base", "platform"] = "base"
    pose: Literal["commanded", "measured"] = "commanded"


class Holds(_Strict):
    """How holds are found and judged (``[holds]``).

    Attributes
    ----------
    settle_s : float
        Discarded at the start of each hold, s (>= 0) [0.5].
    min_hold_s : float
        Holds shorter than this after settling are reported, not used, s (> 0) [1.0].
    force_tol_rel : float
        A hold whose mean magnitude differs from the commanded force by more than this fraction
        is reported (a wrong unit or scale, a wrong condition) [0.1]. Also the tolerance of the
        plateau search.
    max_std_rel : float
        Largest standard deviation of a force axis within a hold, as a fraction of the
        commanded force [0.01].
    max_drift_rel : float
        Largest drift of a force axis over a hold (least-squares slope times the hold's
        duration), as a fraction of the commanded force [0.005].
    plateau_block_s : float
        Block length of the plateau search (no step channel), s [0.05].
    plateau_tol_N : float or None
        A block is steady when the standard deviation of its force magnitude is at most this,
        N [None: 4 x the median block standard deviation of the loaded blocks, the noise level].
    min_force_fraction : float
        Plateaus below this fraction of the smallest commanded force are unloaded (moves
        between poses) and not matched to conditions [0.25].
    """

    settle_s: float = 0.5
    min_hold_s: float = 1.0
    force_tol_rel: float = 0.1
    max_std_rel: float = 0.01
    max_drift_rel: float = 0.005
    plateau_block_s: float = 0.05
    plateau_tol_N: float | None = None
    min_force_fraction: float = 0.25

    @field_validator("settle_s")
    @classmethod
    def _settle(cls, v: float) -> float:
        if not (math.isfinite(v) and 0.0 <= v <= 1e6):
            raise ValueError(f"holds.settle_s must be a number in [0, 1e6] s, got {v!r}")
        return v

    @field_validator("min_hold_s", "plateau_block_s")
    @classmethod
    def _positive_s(cls, v: float, info) -> float:
        if not (math.isfinite(v) and 0.0 < v <= 1e6):
            raise ValueError(f"holds.{info.field_name} must be a number in (0, 1e6] s, got {v!r}")
        return v

    @field_validator("force_tol_rel", "max_std_rel", "max_drift_rel", "min_force_fraction")
    @classmethod
    def _fraction(cls, v: float, info) -> float:
        if not (math.isfinite(v) and 0.0 < v <= 1.0):
            raise ValueError(f"holds.{info.field_name} must be a number in (0, 1], got {v!r}")
        return v

    @field_validator("plateau_tol_N")
    @classmethod
    def _tol(cls, v: float | None) -> float | None:
        if v is not None and not (math.isfinite(v) and v > 0):
            raise ValueError(f"holds.plateau_tol_N must be a number > 0 N, got {v!r}")
        return v


class ChannelMap(_Strict):
    """The whole channel map: ``channels`` (required), ``units``, ``frame``, ``holds``."""

    channels: Channels
    units: Units = Units()
    frame: Frame = Frame()
    holds: Holds = Holds()

    @model_validator(mode="after")
    def _pose_needs_legs(self) -> ChannelMap:
        if self.frame.sensor == "platform" and self.frame.pose == "measured" and self.channels.legs is None:
            raise ValueError("frame.pose = 'measured' needs the leg channels channels.l1 .. channels.l6")
        return self


def load_channel_map(source: str | Path | dict[str, Any]) -> ChannelMap:
    """Read and validate a channel map (a TOML file, or its content as a dict).

    Raises
    ------
    ValueError
        Unreadable or malformed file, unknown table or key (named), a missing required key, a
        value out of range; the message starts with the file name.
    """
    if isinstance(source, dict):
        data, name = source, "channel map"
    else:
        path = Path(source)
        name = str(path)
        from hexaload.io.text import read_text

        text = read_text(path, what="channel map")
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise ValueError(f"{path}: malformed TOML: {exc}") from None
    unknown = sorted(set(data) - set(ChannelMap.model_fields))
    if unknown:
        raise ValueError(
            f"{name}: unknown table(s) {', '.join(repr(u) for u in unknown)}; allowed: {', '.join(ChannelMap.model_fields)}"
        )
    if "channels" not in data:
        raise ValueError(f"{name}: the [channels] table is required (time, fx, fy, fz)")
    try:
        return ChannelMap(**data)
    except ValidationError as exc:
        raise ValueError(f"{name}: {format_validation_error(exc)}") from None
