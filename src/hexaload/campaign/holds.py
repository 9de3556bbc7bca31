"""Hold detection in a time-series log (first pass over the file).

A *hold* is the span of samples during which one condition's load is held. Two ways to find
them:

* **Step channel** (``channels.step``): the controller writes the condition id during its hold
  and 0 between holds; a hold is a run of equal non-zero ids (sample-exact).
* **Plateaus** (no step channel): the samples are cut into blocks of ``holds.plateau_block_s``;
  a block is *steady* when the standard deviation of the force magnitude within it is at most
  ``holds.plateau_tol_N`` (default: 4 x the median over the loaded blocks, i.e. the noise), and
  *loaded* when its mean magnitude is at least ``holds.min_force_fraction`` x the smallest
  commanded force. Consecutive steady loaded blocks whose mean stays within 2 tolerances of the
  plateau's running mean form a plateau (blocks without a finite sample are bridged). Plateaus
  are matched **in the plan's order** to the conditions: plateau -> the first condition from
  the current one on (at most ``LOOKAHEAD`` ahead) whose commanded force it matches within
  ``holds.force_tol_rel`` (and, for a base-frame sensor, whose commanded direction it matches
  within ``DIRECTION_TOL_DEG``); conditions skipped over are missing; of several plateaus that
  match the same condition the longest is used (contiguous pieces, split by a settling
transient, are joined); a plateau that matches none is noted.

The scan keeps O(holds) state with a step channel and O(samples / block) state without one
(for 10^6 samples at 1 kHz and 50 ms blocks: 20 000 block summaries of 11 numbers); the samples
themselves are never held beyond one chunk.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from hexaload.campaign.channel_map import ChannelMap
from hexaload.campaign.plan import Conditions
from hexaload.campaign.readers import Chunk, TimeSeriesReader
from hexaload.io import progress

__all__ = ["DIRECTION_TOL_DEG", "LOOKAHEAD", "Hold", "Problem", "Scan", "scan_holds"]

#: Largest number of conditions a plateau may skip over when matched to the plan.
LOOKAHEAD = 12
#: Direction tolerance of the plateau matching with a base-frame sensor, deg.
DIRECTION_TOL_DEG = 5.0


@dataclass(frozen=True)
class Hold:
    """A hold: samples ``i0 .. i1`` (inclusive, 0-based), times ``t0 .. t1`` s."""

    condition: int
    i0: int
    i1: int
    t0: float
    t1: float


@dataclass(frozen=True)
class Problem:
    """A problem of one condition (or of the log, ``condition`` None) with its time span, s."""

    condition: int | None
    kind: str
    t_start: float
    t_end: float
    reason: str

    def __str__(self) -> str:
        who = f"condition {self.condition}" if self.condition is not None else "log"
        span = f"t = {self.t_start:.6g} s" if self.t_end == self.t_start else f"t = {self.t_start:.6g} .. {self.t_end:.6g} s"
        if not np.isfinite(self.t_start):
            span = "no hold found"
        return f"{who} ({span}): {self.reason}"


@dataclass
class Scan:
    """Result of the first pass: the holds matched to conditions, problems, file facts."""

    holds: dict[int, Hold]
    problems: list[Problem] = field(default_factory=list)
    notes: list[Problem] = field(default_factory=list)
    n_samples: int = 0
    t_first: float = float("nan")
    t_last: float = float("nan")
    median_dt: float = float("nan")
    method: str = ""


def _where(chunk: Chunk, i: int) -> str:
    if chunk.line is not None:
        return f"line {int(chunk.line[i])}"
    return f"sample {chunk.start + i}"


class _TimeCheck:
    def __init__(self, reader: TimeSeriesReader):
        self.reader = reader
        self.last = None
        self.dts: list[float] = []

    def __call__(self, chunk: Chunk) -> None:
        t = chunk.time
        bad = np.flatnonzero(~np.isfinite(t))
        if bad.size:
            i = int(bad[0])
            raise ValueError(f"{self.reader.path}, {_where(chunk, i)}: time channel {self.reader.cmap.channels.time!r} is not finite ({t[i]!r})")
        prev = np.concatenate([[self.last], t[:-1]]) if self.last is not None else np.concatenate([[-np.inf], t[:-1]])
        back = np.flatnonzero(t <= prev)
        if back.size:
            i = int(back[0])
            raise ValueError(
                f"{self.reader.path}, {_where(chunk, i)}: time must increase from sample to sample, got "
                f"{t[i]:.9g} s after {prev[i]:.9g} s"
            )
        if t.size > 1 and len(self.dts) < 50:
            self.dts.append(float(np.median(np.diff(t))))
        self.last = float(t[-1])


def _check_step(reader: TimeSeriesReader, chunk: Chunk) -> np.ndarray:
    s = chunk.step
    bad = np.flatnonzero(~np.isfinite(s) | (s < 0) | (s != np.round(s)))
    if bad.size:
        i = int(bad[0])
        raise ValueError(
            f"{reader.path}, {_where(chunk, i)} (t = {chunk.time[i]:.6g} s): step channel {reader.cmap.channels.step!r} must be "
            f"a whole number >= 0 (condition id, 0 between holds), got {s[i]!r}"
        )
    return s.astype(np.int64)


def scan_holds(reader: TimeSeriesReader, cmap: ChannelMap, conditions: Conditions, *, chunk_size: int = 200_000, show_progress: bool = False) -> Scan:
    """First pass over the log: check the time channel, find the holds, match them to ``conditions``.

    Returns
    -------
    Scan
        ``holds`` maps condition id -> :class:`Hold` for the conditions found; conditions
        without one, repeated ids, ids not in the plan and unusable logs are in ``problems``.

    Raises
    ------
    ValueError
        A non-finite or non-increasing time, a step value that is not a whole number >= 0, an
        empty log (file and line or sample named).
    """
    tcheck = _TimeCheck(reader)
    use_step = cmap.channels.step is not None
    runs: list[tuple[int, int, int, float, float]] = []  # (id, i0, i1, t0, t1)
    cur = None  # open run [id, i0, i1, t0, t1]
    blocks = _Blocks(cmap) if not use_step else None
    n = 0
    t_first = float("nan")
    with progress("extract: finding holds", reader.n_samples, enabled=show_progress) as bar:
        for chunk in reader.chunks(chunk_size):
            if len(chunk) == 0:
                continue
            tcheck(chunk)
            if n == 0:
                t_first = float(chunk.time[0])
            n += len(chunk)
            if use_step:
                s = _check_step(reader, chunk)
                edges = np.flatnonzero(s[1:] != s[:-1]) + 1
                starts = np.concatenate([[0], edges])
                ends = np.concatenate([edges, [s.size]]) - 1
                for a, b in zip(starts, ends, strict=True):
                    v = int(s[a])
                    i0, i1 = chunk.start + int(a), chunk.start + int(b)
                    t0, t1 = float(chunk.time[a]), float(chunk.time[b])
                    if cur is not None and cur[0] == v and cur[2] == i0 - 1:
                        cur[2], cur[4] = i1, t1
                        continue
                    if cur is not None and cur[0] > 0:
                        runs.append(tuple(cur))
                    cur = [v, i0, i1, t0, t1]
            else:
                blocks.add(chunk)
            bar.advance(len(chunk))
    if cur is not None and cur[0] > 0:
        runs.append(tuple(cur))
    if n == 0:
        raise ValueError(f"{reader.path}: the log has no samples")
    scan = Scan(holds={}, n_samples=n, t_first=t_first, t_last=float(tcheck.last), median_dt=float(np.median(tcheck.dts)) if tcheck.dts else float("nan"))
    if use_step:
        scan.method = f"step channel {cmap.channels.step!r}"
        _match_step_runs(scan, runs, conditions)
    else:
        scan.method = "force-magnitude plateaus in the plan's order"
        blocks.finish()
        _match_plateaus(scan, blocks, cmap, conditions)
    return scan


def _match_step_runs(scan: Scan, runs, conditions: Conditions) -> None:
    known = set(int(c) for c in conditions.condition)
    for cid, i0, i1, t0, t1 in runs:
        if cid not in known:
            lo, hi = int(conditions.condition.min()), int(conditions.condition.max())
            scan.problems.append(Problem(None, "unknown_id", t0, t1, f"step id {cid} is not a condition of the plan ({lo}..{hi})"))
            continue
        if cid in scan.holds:
            first = scan.holds[cid]
            scan.problems.append(
                Problem(cid, "repeated", t0, t1, f"held twice (first at t = {first.t0:.6g} .. {first.t1:.6g} s); neither hold is used")
            )
            continue
        scan.holds[cid] = Hold(cid, i0, i1, t0, t1)
    for p in scan.problems:
        if p.kind == "repeated":
            scan.holds.pop(p.condition, None)
    _report_missing(scan, conditions)


def _report_missing(scan: Scan, conditions: Conditions) -> None:
    """A problem for every condition without a hold, with the time span where it was due."""
    repeated = {p.condition for p in scan.problems if p.kind == "repeated"}
    found = sorted(scan.holds)
    ends = {c: scan.holds[c].t1 for c in found}
    starts = {c: scan.holds[c].t0 for c in found}
    ids = [int(c) for c in conditions.condition]
    for k, cid in enumerate(ids):
        if cid in scan.holds or cid in repeated:
            continue
        before = [ends[c] for c in ids[:k] if c in ends]
        after = [starts[c] for c in ids[k + 1 :] if c in starts]
        t0 = before[-1] if before else scan.t_first
        t1 = after[0] if after else scan.t_last
        scan.problems.append(Problem(cid, "missing", t0, t1, "no hold found (expected between the neighbouring holds in this span)"))


class _Blocks:
    """Streaming block summaries of the force magnitude (plateau search)."""

    def __init__(self, cmap: ChannelMap):
        self.cmap = cmap
        self.B = None
        self.carry: Chunk | None = None
        self.parts: list[np.ndarray] = []

    def add(self, chunk: Chunk) -> None:
        if self.carry is not None:
            c = self.carry
            chunk = Chunk(c.start, np.concatenate([c.time, chunk.time]), np.concatenate([c.force, chunk.force]), None, None, None)
        if self.B is None:
            if chunk.time.size < 2:
                self.carry = chunk
                return
            dt = float(np.median(np.diff(chunk.time[: min(chunk.time.size, 10_000)])))
            self.B = max(4, int(round(self.cmap.holds.plateau_block_s / dt)))
        B = self.B
        m = (chunk.time.size // B) * B
        if m:
            self._summarise(chunk.start, chunk.time[:m], chunk.force[:m])
        rest = chunk.time.size - m
        self.carry = Chunk(chunk.start + m, chunk.time[m:], chunk.force[m:], None, None, None) if rest else None

    def _summarise(self, start: int, t: np.ndarray, F: np.ndarray) -> None:
        B = self.B
        nb = t.size // B
        mag = np.linalg.norm(F, axis=-1).reshape(nb, B)
        Fb = F.reshape(nb, B, 3)
        ok = np.isfinite(mag)
        cnt = ok.sum(axis=1)
        with np.errstate(invalid="ignore", divide="ignore"):
            mean = np.where(cnt > 0, np.nansum(np.where(ok, mag, 0.0), axis=1) / np.maximum(cnt, 1), np.nan)
            var = np.nansum(np.where(ok, (mag - mean[:, None]) ** 2, 0.0), axis=1) / np.maximum(cnt - 1, 1)
            vec = np.nansum(np.where(ok[..., None], Fb, 0.0), axis=1) / np.maximum(cnt, 1)[:, None]
        tb = t.reshape(nb, B)
        i0 = start + np.arange(nb) * B
        self.parts.append(np.column_stack([i0, i0 + B - 1, tb[:, 0], tb[:, -1], mean, np.sqrt(var), vec, cnt]))

    def finish(self) -> None:
        if self.carry is not None and self.carry.time.size:
            c = self.carry
            if self.B is None:
                self.B = max(1, c.time.size)
            B_old, self.B = self.B, c.time.size
            self._summarise(c.start, c.time, c.force)
            self.B = B_old
            self.carry = None
        self.table = np.concatenate(self.parts) if self.parts else np.zeros((0, 10))


def _match_plateaus(scan: Scan, blocks: _Blocks, cmap: ChannelMap, conditions: Conditions) -> None:
    T = blocks.table
    h = cmap.holds
    i0, i1, t0, t1, mean, std, vec, cnt = T[:, 0], T[:, 1], T[:, 2], T[:, 3], T[:, 4], T[:, 5], T[:, 6:9], T[:, 9]
    fmin = float(np.min(conditions.force_N))
    have = cnt > 0
    loaded = have & (mean >= h.min_force_fraction * fmin)
    if not loaded.any():
        top = float(np.nanmax(mean)) if have.any() else float("nan")
        scan.problems.append(
            Problem(
                None,
                "no_load",
                scan.t_first,
                scan.t_last,
                f"no loaded plateau: the largest force magnitude is {top:.6g} N against a smallest commanded force of "
                f"{fmin:.6g} N (check units.force and units.force_scale)",
            )
        )
        _report_missing(scan, conditions)
        return
    tol = h.plateau_tol_N
    if tol is None:
        tol = max(4.0 * float(np.median(std[loaded])), 1e-6 * fmin)
    steady = loaded & (std <= tol)
    # group steady blocks into plateaus; blocks without data are bridged
    plateaus = []  # [b_first, b_last, sum_mean, count_blocks, vec_sum]
    cur = None
    for b in np.flatnonzero(steady | ~have):  # loops over blocks (O(samples / block)), not samples
        if not have[b]:
            if cur is not None and cur[1] == b - 1:
                cur[1] = b  # bridge a gap block
            continue
        if cur is not None and cur[1] == b - 1 and abs(mean[b] - cur[2] / cur[3]) <= 2.0 * tol:
            cur[1] = b
            cur[2] += mean[b]
            cur[3] += 1
            cur[4] = cur[4] + vec[b]
            continue
        if cur is not None:
            plateaus.append(cur)
        cur = [b, b, mean[b], 1, vec[b].copy()]
    if cur is not None:
        plateaus.append(cur)
    # trim trailing gap blocks
    clean = []
    for p in plateaus:
        last = p[1]
        while last > p[0] and not have[last]:
            last -= 1
        clean.append((p[0], last, p[2] / p[3], p[4] / p[3]))
    base_frame = cmap.frame.sensor == "base"
    n_cmd = conditions.directions()
    F = conditions.force_N
    ids = [int(c) for c in conditions.condition]

    def matches(level, v, k) -> bool:
        if abs(level - F[k]) > h.force_tol_rel * F[k]:
            return False
        if base_frame:
            nv = np.linalg.norm(v)
            cosang = float(np.dot(v, n_cmd[k]) / nv) if nv > 0 else -1.0
            return cosang >= np.cos(np.deg2rad(DIRECTION_TOL_DEG))
        return True

    assigned: dict[int, tuple[int, int]] = {}  # position k -> (b_first, b_last)
    j = 0  # next condition position
    last_k = None
    for b0, b1, level, v in clean:
        k_found = None
        if last_k is not None and matches(level, v, last_k):
            k_found = last_k
        else:
            for k in range(j, min(j + LOOKAHEAD, len(ids))):
                if matches(level, v, k):
                    k_found = k
                    break
        span = (float(t0[b0]), float(t1[b1]))
        if k_found is None:
            scan.notes.append(Problem(None, "unmatched_plateau", span[0], span[1], f"plateau at {level:.6g} N matches no condition due here; not used"))
            continue
        if k_found == last_k and b0 <= assigned[k_found][1] + 2:
            assigned[k_found] = (assigned[k_found][0], b1)  # contiguous pieces of one hold (a transient split it)
            continue
        if k_found == last_k:
            old = assigned[k_found]
            if (t1[b1] - t0[b0]) > (t1[old[1]] - t0[old[0]]):
                scan.notes.append(Problem(ids[k_found], "shorter_plateau", float(t0[old[0]]), float(t1[old[1]]), "a shorter plateau at the same level; the longer one is used"))
                assigned[k_found] = (b0, b1)
            else:
                scan.notes.append(Problem(ids[k_found], "shorter_plateau", span[0], span[1], "a shorter plateau at the same level; the longer one is used"))
            continue
        assigned[k_found] = (b0, b1)
        last_k = k_found
        j = k_found + 1
    for k, (b0, b1) in assigned.items():
        cid = ids[k]
        scan.holds[cid] = Hold(cid, int(i0[b0]), int(i1[b1]), float(t0[b0]), float(t1[b1]))
    _report_missing(scan, conditions)
