"""From a controller/DAQ time-series log to the per-condition log of ``campaign analyze``.

Two streaming passes over the file, each in chunks of ``chunk_size`` samples:

1. :func:`hexaload.campaign.holds.scan_holds` checks the time channel and finds each condition's
   hold (step channel, or force plateaus in the plan's order).
2. This module reads the holds' samples again, drops the first ``holds.settle_s`` of each hold,
   and computes per hold, over the finite samples left: the mean force vector, its covariance,
   the least-squares slope per axis (drift = slope x the averaged span), the NaN samples and,
   with leg channels, the mean leg lengths. Only one hold's samples are held at a time.

Sensor frame (``[frame]``): ``base`` readings are used as they are; ``platform`` readings are
rotated into the base frame, ``F_base = R F_sensor`` (and ``C_base = R C R^T``, ``drift_base =
R drift``), with ``R`` the plan's commanded pose (columns ``alpha_deg, beta_deg, gamma_deg``) or,
with ``pose = "measured"``, the pose that forward kinematics gives for the hold's mean measured
leg lengths (Newton from the commanded pose, 1e-9 mm). The pose is taken as constant during a
hold.

A condition is used only if its hold exists, is long enough (hold duration minus ``settle_s``
>= ``min_hold_s``), has no NaN sample in the averaged span, its mean magnitude is within
``force_tol_rel`` of the commanded force, and every axis has ``std <= max_std_rel F_cmd`` and
``|drift| <= max_drift_rel F_cmd``. Every other condition is reported with its id, its time span
and the reason; the log is refused unless ``skip_bad``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from hexaload.campaign.bench import LOG_COLUMNS
from hexaload.campaign.channel_map import ChannelMap
from hexaload.campaign.holds import Hold, Problem, Scan, scan_holds
from hexaload.campaign.plan import PlanFile
from hexaload.campaign.plan_poses import read_plan_poses
from hexaload.campaign.readers import open_timeseries
from hexaload.io import progress

__all__ = ["HOLD_COLUMNS", "Extraction", "extract", "holds_path", "write_extraction"]

#: Columns added to the per-condition log after :data:`hexaload.campaign.bench.LOG_COLUMNS`.
HOLD_COLUMNS = (
    "hold_start_s",
    "hold_end_s",
    "window_start_s",
    "n_samples",
    "std_Fx_N",
    "std_Fy_N",
    "std_Fz_N",
    "drift_Fx_N",
    "drift_Fy_N",
    "drift_Fz_N",
)
#: Problems listed in full in an error message.
MAX_LISTED = 20


@dataclass
class Extraction:
    """Per-condition results in plan order (arrays of length N = conditions of the plan).

    ``status`` is ``"ok"`` or the kind of the first problem; ``force`` (N, 3), ``std`` (N, 3)
    and ``drift`` (N, 3) are in the base frame, N (NaN where no hold); ``legs`` (N, 6) the mean
    measured leg lengths (None without leg channels); ``problems`` every reported problem.
    """

    plan: PlanFile
    cmap: ChannelMap
    scan: Scan
    path: Path
    format: str
    status: list[str]
    reason: list[str]
    hold_start: np.ndarray
    hold_end: np.ndarray
    window_start: np.ndarray
    n_samples: np.ndarray
    nan_samples: np.ndarray
    force: np.ndarray
    std: np.ndarray
    drift: np.ndarray
    legs: np.ndarray | None
    rotation: str
    problems: list[Problem] = field(default_factory=list)

    @property
    def ok(self) -> np.ndarray:
        return np.array([s == "ok" for s in self.status], dtype=bool)

    def counts(self) -> dict[str, int]:
        out: dict[str, int] = {"conditions": len(self.status), "ok": int(self.ok.sum())}
        for s in self.status:
            if s != "ok":
                out[s] = out.get(s, 0) + 1
        return out

    def log_columns(self) -> dict[str, Any]:
        """The per-condition log (rows of usable conditions only), schema of ``docs/campaign.md`` §3."""
        m = self.ok
        c = self.plan.conditions
        n = self.plan.direction
        cols: dict[str, Any] = {
            "condition": c.condition[m],
            "pass": c.pass_[m],
            "phi_deg": c.phi_deg[m],
            "psi_deg": c.psi_deg[m],
            "force_cmd_N": c.force_N[m],
            "nx_cmd": n[m, 0],
            "ny_cmd": n[m, 1],
            "nz_cmd": n[m, 2],
            "Fx_N": self.force[m, 0],
            "Fy_N": self.force[m, 1],
            "Fz_N": self.force[m, 2],
        }
        assert tuple(cols) == LOG_COLUMNS
        cols.update(self._hold_cols(m))
        return cols

    def _hold_cols(self, m) -> dict[str, Any]:
        return {
            "hold_start_s": self.hold_start[m],
            "hold_end_s": self.hold_end[m],
            "window_start_s": self.window_start[m],
            "n_samples": self.n_samples[m],
            "std_Fx_N": self.std[m, 0],
            "std_Fy_N": self.std[m, 1],
            "std_Fz_N": self.std[m, 2],
            "drift_Fx_N": self.drift[m, 0],
            "drift_Fy_N": self.drift[m, 1],
            "drift_Fz_N": self.drift[m, 2],
        }

    def report_columns(self) -> dict[str, Any]:
        """One row per condition of the plan: status, hold and statistics, reason."""
        m = np.ones(len(self.status), dtype=bool)
        cols: dict[str, Any] = {"condition": self.plan.conditions.condition, "status": list(self.status)}
        cols.update(self._hold_cols(m))
        cols["nan_samples"] = self.nan_samples
        cols["Fx_N"], cols["Fy_N"], cols["Fz_N"] = self.force[:, 0], self.force[:, 1], self.force[:, 2]
        cols["reason"] = list(self.reason)
        return cols

    def refusal(self) -> str:
        probs = self.problems
        listed = "\n".join(f"  {p}" for p in probs[:MAX_LISTED])
        more = f"\n  ... and {len(probs) - MAX_LISTED} more" if len(probs) > MAX_LISTED else ""
        return (
            f"{self.path}: {len(probs)} problem(s); nothing is extracted (skip_bad=True leaves these "
            f"conditions out and lists them):\n{listed}{more}"
        )


def _window_stats(t, F, legs, t_from: float, need_legs: bool):
    """Statistics of one hold's samples from ``t_from`` on (see the module docstring)."""
    keep = t >= t_from
    t, F = t[keep], F[keep]
    L = legs[keep] if legs is not None else None
    finite = np.isfinite(F).all(axis=-1)
    if need_legs and L is not None:
        finite &= np.isfinite(L).all(axis=-1)
    nan_t = t[~finite]
    t, F = t[finite], F[finite]
    n = t.size
    out = {
        "n": n,
        "nan": int(nan_t.size),
        "nan_t0": float(nan_t[0]) if nan_t.size else np.nan,
        "nan_t1": float(nan_t[-1]) if nan_t.size else np.nan,
        "window_start": float(t[0]) if n else np.nan,
        "mean": np.full(3, np.nan),
        "cov": np.full((3, 3), np.nan),
        "drift": np.full(3, np.nan),
        "legs": np.full(6, np.nan),
    }
    if n == 0:
        return out
    mean = F.mean(axis=0)
    d = F - mean
    out["mean"] = mean
    out["cov"] = d.T @ d / max(n - 1, 1)
    if n >= 2:
        tc = t - t.mean()
        sxx = float(tc @ tc)
        out["drift"] = (tc @ d) / sxx * float(t[-1] - t[0]) if sxx > 0 else np.zeros(3)
    else:
        out["drift"] = np.zeros(3)
    if L is not None:
        out["legs"] = L[finite].mean(axis=0)
    return out


def _collect(reader, holds: list[Hold], settle: float, need_legs: bool, chunk_size: int, show_progress: bool) -> dict[int, dict]:
    """Second pass: statistics of each hold (holds sorted by first sample)."""
    holds = sorted(holds, key=lambda h: h.i0)
    stats: dict[int, dict] = {}
    w = 0
    pieces: list[tuple[np.ndarray, np.ndarray, np.ndarray | None]] = []
    with progress("extract: averaging holds", reader.n_samples, enabled=show_progress) as bar:
        for chunk in reader.chunks(chunk_size):
            cs, ce = chunk.start, chunk.start + len(chunk)
            while w < len(holds) and holds[w].i0 < ce:
                h = holds[w]
                a, b = max(h.i0, cs) - cs, min(h.i1 + 1, ce) - cs
                if b > a:
                    pieces.append((chunk.time[a:b], chunk.force[a:b], None if chunk.legs is None else chunk.legs[a:b]))
                if h.i1 < ce:
                    t = np.concatenate([p[0] for p in pieces])
                    F = np.concatenate([p[1] for p in pieces])
                    L = None if chunk.legs is None else np.concatenate([p[2] for p in pieces])
                    stats[h.condition] = _window_stats(t, F, L, h.t0 + settle, need_legs)
                    pieces = []
                    w += 1
                else:
                    break
            bar.advance(len(chunk))
            if w >= len(holds):
                break
    return stats


def extract(
    path: str | Path,
    cmap: ChannelMap,
    plan: PlanFile,
    *,
    mech=None,
    chunk_size: int = 200_000,
    show_progress: bool = False,
) -> Extraction:
    """Extract the per-condition steady values of a time-series log (see the module docstring).

    Parameters
    ----------
    path : str or Path
        The log (CSV/TSV, TDMS, HDF5; :func:`hexaload.campaign.readers.open_timeseries`).
    cmap : ChannelMap
    plan : PlanFile
        The plan the log was recorded with (conditions, order, commanded poses).
    mech : Mechanism, optional
        Needed for ``frame.pose = "measured"`` (forward kinematics).
    chunk_size : int
        Samples per chunk (memory bound), >= 1000.

    Returns
    -------
    Extraction
        Problems are reported in it, not raised; :func:`write_extraction` refuses them unless
        ``skip_bad``.
    """
    from hexaload.model import forward_kinematics
    from hexaload.validation import check_int

    chunk_size = check_int(chunk_size, "chunk_size", 1000)
    path = Path(path)
    pose_measured = cmap.frame.sensor == "platform" and cmap.frame.pose == "measured"
    if pose_measured and mech is None:
        raise ValueError("mech is required for frame.pose = 'measured' (forward kinematics of the leg lengths)")
    c = plan.conditions
    N = len(c)
    p_cmd, R_cmd = read_plan_poses(plan.path)
    if p_cmd.shape[0] != N:  # pragma: no cover - same file
        raise ValueError(f"{plan.path}: pose columns do not match the conditions")
    reader = open_timeseries(path, cmap)
    scan = scan_holds(reader, cmap, c, chunk_size=chunk_size, show_progress=show_progress)
    reader = open_timeseries(path, cmap)  # a fresh pass
    h = cmap.holds
    stats = _collect(reader, list(scan.holds.values()), h.settle_s, pose_measured, chunk_size, show_progress) if scan.holds else {}

    nan3 = np.full((N, 3), np.nan)
    hold_start, hold_end, wstart = np.full(N, np.nan), np.full(N, np.nan), np.full(N, np.nan)
    n_samp, n_nan = np.zeros(N, dtype=int), np.zeros(N, dtype=int)
    mean_s, drift_s = nan3.copy(), nan3.copy()
    cov_s = np.full((N, 3, 3), np.nan)
    legs = np.full((N, 6), np.nan) if cmap.channels.legs is not None else None
    pos = c.index_of()
    for cid, hold in scan.holds.items():
        i = pos[cid]
        st = stats[cid]
        hold_start[i], hold_end[i], wstart[i] = hold.t0, hold.t1, st["window_start"]
        n_samp[i], n_nan[i] = st["n"], st["nan"]
        mean_s[i], cov_s[i], drift_s[i] = st["mean"], st["cov"], st["drift"]
        if legs is not None:
            legs[i] = st["legs"]

    problems = list(scan.problems)
    status = ["ok"] * N
    reason = [""] * N
    for p in scan.problems:
        if p.condition is not None and p.condition in pos:
            i = pos[p.condition]
            if status[i] == "ok":
                status[i], reason[i] = p.kind, p.reason

    # rotation into the base frame
    if cmap.frame.sensor == "base":
        R = np.broadcast_to(np.eye(3), (N, 3, 3))
        rotation = "none (sensor in the base frame)"
    elif not pose_measured:
        R = R_cmd
        rotation = "commanded pose of the plan (alpha_deg, beta_deg, gamma_deg)"
    else:
        R = np.array(R_cmd)
        rotation = "forward kinematics of the hold-mean measured leg lengths"
        have = np.isfinite(legs).all(axis=-1)
        if have.any():
            idx = np.flatnonzero(have)
            # the encoders give the controller's readings: length = reading + leg offset (SPEC §12)
            lengths = legs[idx] + np.asarray(mech.rig.leg_offsets, dtype=float)
            fk = forward_kinematics(mech, lengths, p_cmd[idx], R_cmd[idx], tol=1e-9, max_iter=50)
            R[idx[fk.converged]] = fk.rotation[fk.converged]
            for i in idx[~fk.converged]:
                problems.append(
                    Problem(int(c.condition[i]), "pose", hold_start[i], hold_end[i], "forward kinematics of the measured leg lengths did not converge")
                )
                if status[i] == "ok":
                    status[i], reason[i] = "pose", problems[-1].reason
    force = np.einsum("nij,nj->ni", R, mean_s)
    drift = np.einsum("nij,nj->ni", R, drift_s)
    cov = R @ cov_s @ np.swapaxes(R, -1, -2)
    std = np.sqrt(np.maximum(np.diagonal(cov, axis1=-2, axis2=-1), 0.0))

    dt = scan.median_dt if np.isfinite(scan.median_dt) else 0.0
    F_cmd = c.force_N
    for cid, hold in sorted(scan.holds.items(), key=lambda kv: kv[1].t0):
        i = pos[cid]
        if status[i] != "ok":
            continue
        reasons = []
        kind = None
        duration = (hold.i1 - hold.i0 + 1) * dt
        if duration - h.settle_s < h.min_hold_s - 1e-9:
            kind = kind or "too_short"
            reasons.append(f"hold lasts {duration:.4g} s, {duration - h.settle_s:.4g} s after settling; holds.min_hold_s is {h.min_hold_s:g} s")
        if n_nan[i]:
            kind = kind or "nan"
            reasons.append(f"{n_nan[i]} NaN sample(s) in the hold, t = {stats[cid]['nan_t0']:.6g} .. {stats[cid]['nan_t1']:.6g} s")
        if n_samp[i] == 0:
            kind = kind or "too_short"
            reasons.append("no finite sample after settling")
        else:
            mag = float(np.linalg.norm(force[i]))
            if abs(mag - F_cmd[i]) > h.force_tol_rel * F_cmd[i]:
                kind = kind or "magnitude"
                ratio = mag / F_cmd[i]
                hint = " (check units.force and units.force_scale)" if ratio < 0.01 or ratio > 100 else ""
                reasons.append(
                    f"mean magnitude {mag:.6g} N differs from the commanded {F_cmd[i]:.6g} N by more than holds.force_tol_rel "
                    f"= {h.force_tol_rel:g} (ratio {ratio:.4g}){hint}"
                )
            smax, dmax = float(np.max(std[i])), float(np.max(np.abs(drift[i])))
            if smax > h.max_std_rel * F_cmd[i] or dmax > h.max_drift_rel * F_cmd[i]:
                kind = kind or "unsteady"
                reasons.append(
                    f"unsteady: largest axis std {smax:.4g} N (limit {h.max_std_rel * F_cmd[i]:.4g} N), drift {dmax:.4g} N "
                    f"(limit {h.max_drift_rel * F_cmd[i]:.4g} N)"
                )
        if kind is not None:
            status[i], reason[i] = kind, "; ".join(reasons)
            problems.append(Problem(cid, kind, hold.t0, hold.t1, reason[i]))
    problems.sort(key=lambda p: (p.t_start if np.isfinite(p.t_start) else np.inf, p.condition or 0))
    return Extraction(
        plan=plan,
        cmap=cmap,
        scan=scan,
        path=path,
        format=reader.format,
        status=status,
        reason=reason,
        hold_start=hold_start,
        hold_end=hold_end,
        window_start=wstart,
        n_samples=n_samp,
        nan_samples=n_nan,
        force=force,
        std=std,
        drift=drift,
        legs=legs,
        rotation=rotation,
        problems=problems,
    )


def holds_path(path: str | Path) -> Path:
    """``measured.csv`` -> ``measured.holds.csv``."""
    path = Path(path)
    return path.with_name(path.stem + ".holds.csv")


def write_extraction(ex: Extraction, out: str | Path, *, command: str, config: dict[str, Any], skip_bad: bool = False) -> list[Path]:
    """Write the per-condition log ``out``, the hold report ``<stem>.holds.csv`` and ``<out>.run.json``.

    Raises
    ------
    ValueError
        Problems and not ``skip_bad`` (the message lists them by condition and time), no usable
        condition, or ``out`` would overwrite the plan or the time series. Nothing is written then.
    """
    from hexaload.io import write_csv
    from hexaload.runs.metadata import sidecar_path, write_sidecar_info

    out = Path(out)
    targets = (out, holds_path(out), sidecar_path(out))
    for src in (ex.plan.path, ex.path):
        for t in targets:
            if t.absolute() == Path(src).absolute():
                raise ValueError(f"out {out}: would overwrite the input {src}")
    if ex.problems and not skip_bad:
        raise ValueError(ex.refusal())
    if not ex.ok.any():
        raise ValueError(f"{ex.path}: no condition has a usable hold ({len(ex.problems)} problem(s), e.g. {ex.problems[0]})")
    log = ex.log_columns()
    report = ex.report_columns()
    meta = {
        **config,
        "timeseries": {
            "path": str(ex.path),
            "format": ex.format,
            "samples": ex.scan.n_samples,
            "t_first_s": ex.scan.t_first,
            "t_last_s": ex.scan.t_last,
            "median_sample_interval_s": ex.scan.median_dt,
        },
        "channel_map": ex.cmap,
        "frame": {"sensor": ex.cmap.frame.sensor, "pose": ex.cmap.frame.pose if ex.cmap.frame.sensor == "platform" else None, "rotation": ex.rotation},
        "hold_detection": ex.scan.method,
        "counts": ex.counts(),
        "problems": [str(p) for p in ex.problems],
        "notes": [str(p) for p in ex.scan.notes],
        "skip_bad": skip_bad,
    }
    write_csv(holds_path(out), report)
    write_sidecar_info(out, command=command, config=meta, seed=None)
    write_csv(out, log)
    return list(targets)
