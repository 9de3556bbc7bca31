"""Time-series log of the virtual bench: what the controller/DAQ would record.

From a :class:`hexaload.campaign.bench.Measurement` (the per-condition steady values of the
virtual bench) this module builds the samples of a whole campaign, in plan order:

* at the start and between poses the load is 0 for ``move_s`` while the legs travel (leg
  channels interpolate linearly between the two poses' readings);
* a new pose is loaded by a ramp from 0, the next force level of the same pose by a ramp from
  the previous hold, each ``ramp_s`` long (linear in the force vector);
* each hold lasts ``hold_s``: the bench's reading of the condition (base frame, with every error
  source of the bench) plus a settling transient ``overshoot * dF * exp(-tau / settle_tau_s)``
  (``dF`` the step of the ramp, ``tau`` the time since the hold started) plus white noise of
  ``sample_noise_sigma_N`` per axis and sample;
* the step channel holds the condition id during its hold, 0 elsewhere;
* leg channels read what the actuators' encoders report: the reached length minus the
  actuator's zero-point error (an encoder cannot see its own zero-point error), plus
  ``encoder_noise_sigma_mm``;
* a platform-frame sensor reports ``R^T F`` with ``R`` the loaded platform rotation
  ``exp([dtheta]x) R_reached`` of the condition approached or held (noise added in the sensor
  frame), so a base-frame extraction with the true pose gives the bench's reading back.

The mean of a hold after its settling time is the bench's per-condition reading plus the mean
of the sample noise (standard deviation ``sample_noise_sigma_N / sqrt(n)``) plus what is left of
the transient (``overshoot * dF * exp(-settle_s / settle_tau_s)`` at most).

Samples are generated and written in chunks (bounded memory). Randomness only from the
``numpy.random.Generator`` passed in: per chunk of 100 000 samples the sample noise (n, 3),
then the encoder noise (n, 6), then the auxiliary channels (n, extra_channels), whatever the
sigmas.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, field_validator

from hexaload.campaign.bench import Measurement
from hexaload.campaign.plan import build_model, read_toml_table
from hexaload.model.rotations import rotation_from_axis_angle
from hexaload.validation import MAX_TIMESERIES, check_size

__all__ = [
    "TimeSeriesSettings",
    "Timeline",
    "build_timeline",
    "channel_map_text",
    "channel_map_path",
    "load_timeseries_settings",
    "timeseries_samples",
    "write_timeseries",
]

CHUNK = 100_000


class TimeSeriesSettings(BaseModel):
    """Settings of the bench's time-series log (``[timeseries]`` TOML table). Defaults in brackets.

    Attributes
    ----------
    sample_rate_hz : float
        Samples per second [500].
    ramp_s, hold_s, move_s : float
        Length of a force ramp [1 s], of a hold [3 s], of an unloaded move between poses [2 s].
    sample_noise_sigma_N : float
        White noise per axis and sample of the force channels [2 N].
    overshoot : float
        Settling transient at the start of a hold, as a fraction of the ramp's force step [0.02].
    settle_tau_s : float
        Time constant of the transient [0.05 s].
    sensor_frame : {"base", "platform"}
        Frame of the force channels ["base"].
    step_channel, leg_channels : bool
        Write the step channel [true] and the leg-length channels L1..L6 [true].
    encoder_noise_sigma_mm : float
        Noise of the leg-length channels per sample [0 mm].
    force_unit : {"N", "kN"}; time_unit : {"s", "ms"}
        Units of the written channels ["N", "s"].
    extra_channels : int
        Additional channels aux1.. of unit-variance noise (other DAQ channels, ignored by the
        extraction) [0].
    units_row : bool
        Text files: write a second line with the units [true].
    """

    model_config = ConfigDict(extra="forbid", frozen=True)

    sample_rate_hz: float = 500.0
    ramp_s: float = 1.0
    hold_s: float = 3.0
    move_s: float = 2.0
    sample_noise_sigma_N: float = 2.0
    overshoot: float = 0.02
    settle_tau_s: float = 0.05
    sensor_frame: Literal["base", "platform"] = "base"
    step_channel: bool = True
    leg_channels: bool = True
    encoder_noise_sigma_mm: float = 0.0
    force_unit: Literal["N", "kN"] = "N"
    time_unit: Literal["s", "ms"] = "s"
    extra_channels: int = 0
    units_row: bool = True

    @field_validator("sample_rate_hz")
    @classmethod
    def _rate(cls, v: float) -> float:
        if not (math.isfinite(v) and 1.0 <= v <= 1e6):
            raise ValueError(f"sample_rate_hz must be a number in [1, 1e6] Hz, got {v!r}")
        return v

    @field_validator("ramp_s", "hold_s", "move_s", "settle_tau_s")
    @classmethod
    def _dur(cls, v: float, info) -> float:
        if not (math.isfinite(v) and 0.0 < v <= 1e5):
            raise ValueError(f"{info.field_name} must be a number in (0, 1e5] s, got {v!r}")
        return v

    @field_validator("sample_noise_sigma_N", "encoder_noise_sigma_mm", "overshoot")
    @classmethod
    def _nonneg(cls, v: float, info) -> float:
        if not (math.isfinite(v) and 0.0 <= v <= 1e9):
            raise ValueError(f"{info.field_name} must be a number in [0, 1e9], got {v!r}")
        return v

    @field_validator("extra_channels")
    @classmethod
    def _extra(cls, v: int) -> int:
        if not 0 <= v <= 100:
            raise ValueError(f"extra_channels must be an integer in [0, 100], got {v!r}")
        return v


def load_timeseries_settings(config: str | Path | None = None, **overrides: Any) -> TimeSeriesSettings:
    """Defaults, then the ``[timeseries]`` table of ``config``, then ``overrides`` (None ignored)."""
    data = read_toml_table(config, "timeseries")
    source = f"{config} [timeseries]" if config is not None else "timeseries"
    data.update({k: v for k, v in overrides.items() if v is not None})
    return build_model(TimeSeriesSettings, data, source)


@dataclass(frozen=True)
class Timeline:
    """Piecewise schedule of the campaign (K segments).

    ``start`` (K,) s, ``duration`` (K,) s, ``kind`` (K,) 0 move / 1 ramp / 2 hold, ``f0``, ``f1``
    (K, 3) force at the segment's start and end (base frame, N), ``df`` (K, 3) the force step of
    the ramp before a hold, ``pose`` (K,) index of the condition whose pose is approached or
    held, ``legs0``, ``legs1`` (K, 6) encoder readings at start and end, ``condition`` (K,) id of
    the held condition (0 elsewhere); ``hold_start``, ``hold_end`` (N,) per condition.
    """

    start: np.ndarray
    duration: np.ndarray
    kind: np.ndarray
    f0: np.ndarray
    f1: np.ndarray
    df: np.ndarray
    pose: np.ndarray
    legs0: np.ndarray
    legs1: np.ndarray
    condition: np.ndarray
    hold_start: np.ndarray
    hold_end: np.ndarray
    end: float


def build_timeline(meas: Measurement, settings: TimeSeriesSettings, *, hold_s=None, omit=()) -> Timeline:
    """The schedule of ``meas``'s campaign.

    Parameters
    ----------
    hold_s : array_like, shape (N,), optional
        Per-condition hold lengths, s (default ``settings.hold_s`` for all).
    omit : iterable of int
        Condition ids that are skipped (no ramp, no hold): a missing condition.
    """
    c = meas.plan.conditions
    N = len(c)
    holds = np.full(N, settings.hold_s) if hold_s is None else np.asarray(hold_s, dtype=float).reshape(N)
    # samples of the whole series (ramps and holds of every condition), 8 channels of 8 bytes and the time
    total_s = float(np.sum(holds)) + N * 2 * settings.ramp_s
    check_size(settings.sample_rate_hz, "sample_rate_hz", MAX_TIMESERIES, 80, count=total_s * settings.sample_rate_hz,
               items="time-series samples")  # fmt: skip
    enc = meas.reached_lengths - meas.leg_offsets_mm
    F = meas.measured
    omit = {int(k) for k in omit}
    rows: list[tuple] = []
    t = 0.0
    hs, he = np.full(N, np.nan), np.full(N, np.nan)
    zero = np.zeros(3)

    def add(kind, dur, f0, f1, df, pose, l0, l1, cid):
        nonlocal t
        rows.append((t, dur, kind, f0, f1, df, pose, l0, l1, cid))
        t += dur

    done = [k for k in range(N) if int(c.condition[k]) not in omit]
    if not done:
        raise ValueError("omit leaves no condition to simulate")
    add(0, settings.move_s, zero, zero, zero, done[0], enc[done[0]], enc[done[0]], 0)
    prev = None
    for k in done:
        new_pose = prev is None or np.max(np.abs(meas.plan.setpoints[k] - meas.plan.setpoints[prev])) > 1e-9
        if new_pose:
            if prev is not None:
                add(1, settings.ramp_s, F[prev], zero, zero, prev, enc[prev], enc[prev], 0)
                add(0, settings.move_s, zero, zero, zero, k, enc[prev], enc[k], 0)
            add(1, settings.ramp_s, zero, F[k], zero, k, enc[k], enc[k], 0)
            step = F[k]
        else:
            add(1, settings.ramp_s, F[prev], F[k], zero, k, enc[k], enc[k], 0)
            step = F[k] - F[prev]
        hs[k] = t
        add(2, holds[k], F[k], F[k], step, k, enc[k], enc[k], int(c.condition[k]))
        he[k] = t
        prev = k
    add(1, settings.ramp_s, F[prev], zero, zero, prev, enc[prev], enc[prev], 0)
    add(0, settings.move_s, zero, zero, zero, prev, enc[prev], enc[prev], 0)
    col = list(zip(*rows, strict=True))
    return Timeline(
        start=np.array(col[0]),
        duration=np.array(col[1]),
        kind=np.array(col[2], dtype=int),
        f0=np.array(col[3]),
        f1=np.array(col[4]),
        df=np.array(col[5]),
        pose=np.array(col[6], dtype=int),
        legs0=np.array(col[7]),
        legs1=np.array(col[8]),
        condition=np.array(col[9], dtype=int),
        hold_start=hs,
        hold_end=he,
        end=t,
    )


def loaded_rotations(meas: Measurement) -> np.ndarray:
    """Loaded platform rotations ``exp([dtheta]x) R_reached``, shape (N, 3, 3)."""
    return rotation_from_axis_angle(meas.deflection[:, 3:]) @ meas.rotation


def channel_names(settings: TimeSeriesSettings) -> list[str]:
    names = ["t", "Fx", "Fy", "Fz"]
    if settings.step_channel:
        names.append("step")
    if settings.leg_channels:
        names += [f"L{i}" for i in range(1, 7)]
    names += [f"aux{i}" for i in range(1, settings.extra_channels + 1)]
    return names


def channel_units(settings: TimeSeriesSettings) -> list[str]:
    u = [settings.time_unit, settings.force_unit, settings.force_unit, settings.force_unit]
    if settings.step_channel:
        u.append("-")
    if settings.leg_channels:
        u += ["mm"] * 6
    u += ["-"] * settings.extra_channels
    return u


def timeseries_samples(meas: Measurement, settings: TimeSeriesSettings, rng: np.random.Generator, timeline: Timeline | None = None) -> Iterator[dict[str, np.ndarray]]:
    """The samples in chunks: dicts channel name -> array (written units)."""
    if not isinstance(rng, np.random.Generator):
        raise TypeError("rng must be a numpy.random.Generator (numpy.random.default_rng(seed))")
    tl = build_timeline(meas, settings) if timeline is None else timeline
    n_total = int(math.floor(tl.end * settings.sample_rate_hz)) + 1
    Rl = loaded_rotations(meas)
    ft = 1e3 if settings.time_unit == "ms" else 1.0
    ff = 1e-3 if settings.force_unit == "kN" else 1.0
    for s in range(0, n_total, CHUNK):
        i = np.arange(s, min(n_total, s + CHUNK))
        t = i / settings.sample_rate_hz
        seg = np.clip(np.searchsorted(tl.start, t, side="right") - 1, 0, tl.start.size - 1)
        tau = t - tl.start[seg]
        u = np.clip(tau / tl.duration[seg], 0.0, 1.0)[:, None]
        F = tl.f0[seg] + (tl.f1[seg] - tl.f0[seg]) * u
        hold = tl.kind[seg] == 2
        F[hold] += settings.overshoot * tl.df[seg[hold]] * np.exp(-tau[hold] / settings.settle_tau_s)[:, None]
        z_force = rng.standard_normal((i.size, 3))
        z_enc = rng.standard_normal((i.size, 6))
        z_aux = rng.standard_normal((i.size, settings.extra_channels))
        if settings.sensor_frame == "platform":
            F = np.einsum("nji,nj->ni", Rl[tl.pose[seg]], F)
        F = F + settings.sample_noise_sigma_N * z_force
        out = {"t": t * ft, "Fx": F[:, 0] * ff, "Fy": F[:, 1] * ff, "Fz": F[:, 2] * ff}
        if settings.step_channel:
            out["step"] = np.where(hold, tl.condition[seg], 0)
        if settings.leg_channels:
            L = tl.legs0[seg] + (tl.legs1[seg] - tl.legs0[seg]) * u + settings.encoder_noise_sigma_mm * z_enc
            for j in range(6):
                out[f"L{j + 1}"] = L[:, j]
        for j in range(settings.extra_channels):
            out[f"aux{j + 1}"] = z_aux[:, j]
        yield out


def channel_map_path(path: str | Path) -> Path:
    """``log.csv`` -> ``log.channels.toml``."""
    path = Path(path)
    return path.with_name(path.stem + ".channels.toml")


def channel_map_text(settings: TimeSeriesSettings, *, pose: str = "commanded") -> str:
    """The channel map TOML that reads a log written with ``settings``."""
    lines = ["# channel map of a virtual-bench time series (hexaload campaign simulate --timeseries)", "[channels]"]
    lines += ['time = "t"', 'fx = "Fx"', 'fy = "Fy"', 'fz = "Fz"']
    if settings.step_channel:
        lines.append('step = "step"')
    if settings.leg_channels:
        lines += [f'l{i} = "L{i}"' for i in range(1, 7)]
    lines += ["", "[units]", f'time = "{settings.time_unit}"', f'force = "{settings.force_unit}"', 'length = "mm"']
    lines += ["", "[frame]", f'sensor = "{settings.sensor_frame}"']
    if settings.sensor_frame == "platform":
        lines.append(f'pose = "{pose if settings.leg_channels else "commanded"}"')
    lines += ["", "[holds]", "settle_s = 0.5", "min_hold_s = 1.0", ""]
    return "\n".join(lines)


def write_timeseries(path: str | Path, meas: Measurement, settings: TimeSeriesSettings, rng: np.random.Generator, *, timeline: Timeline | None = None) -> Path:
    """Write the time series to ``path`` (format by suffix: .csv, .tsv, .tdms, .h5) atomically, in chunks."""
    from hexaload.campaign.readers import HDF5_SUFFIXES, TDMS_SUFFIXES, TEXT_SUFFIXES, _import_optional
    from hexaload.io import atomic_path

    path = Path(path)
    suffix = path.suffix.lower()
    names = channel_names(settings)
    units = channel_units(settings)
    chunks = timeseries_samples(meas, settings, rng, timeline)
    if suffix in TEXT_SUFFIXES:
        delim = "\t" if suffix in (".tsv", ".tab") else ","
        fmt = ["%d" if n == "step" else "%.17g" for n in names]
        with atomic_path(path) as tmp, open(tmp, "w", encoding="utf-8", newline="") as fh:
            fh.write(delim.join(names) + "\n")
            if settings.units_row:
                fh.write(delim.join(units) + "\n")
            for ch in chunks:
                np.savetxt(fh, np.column_stack([ch[n] for n in names]), fmt=fmt, delimiter=delim)
    elif suffix in TDMS_SUFFIXES:
        nptdms = _import_optional("nptdms", "TDMS")
        with atomic_path(path) as tmp:
            with nptdms.TdmsWriter(str(tmp)) as w:
                for ch in chunks:
                    objs = []
                    for n, u in zip(names, units, strict=True):
                        data = ch[n].astype(np.int32) if n == "step" else ch[n].astype(np.float64)
                        objs.append(nptdms.ChannelObject("daq", n, data, properties={"unit_string": u}))
                    w.write_segment(objs)
    elif suffix in HDF5_SUFFIXES:
        h5py = _import_optional("h5py", "HDF5")
        with atomic_path(path) as tmp:
            with h5py.File(str(tmp), "w") as f:
                g = f.create_group("daq")
                ds = {}
                for n, u in zip(names, units, strict=True):
                    ds[n] = g.create_dataset(n, shape=(0,), maxshape=(None,), dtype="i4" if n == "step" else "f8", chunks=(CHUNK,))
                    ds[n].attrs["units"] = u
                for ch in chunks:
                    for n in names:
                        d = ds[n]
                        k = d.shape[0]
                        d.resize((k + ch[n].size,))
                        d[k:] = ch[n]
    else:
        raise ValueError(f"{path}: unknown time-series format {suffix!r}; allowed: .csv, .tsv, .tdms, .h5")
    return path
