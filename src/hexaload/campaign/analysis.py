"""Analysis of a loaded-pose campaign log, simulated or real (paper §4.3, Figure 13).

Per condition: the magnitude error ``| |F_meas| - F_cmd |`` (N) and the direction error
``angle(F_meas, n_cmd)`` (deg). Over the campaign: RMSE, maximum and mean of both, moving means
over the sample index, per-pass statistics, and the pass-to-pass repeatability (each condition
of pass 1 against the same condition in later passes: ``k`` against ``k + 120`` for SPEC §10).

Reading is strict: a row with a missing value, a non-number, an unknown or repeated condition
id, a zero or non-finite measured force vector, or commanded values that contradict the test
matrix is reported with its line number, and the whole file is refused — unless
``skip_bad=True``, in which case such rows are left out, counted and listed.
"""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from hexaload import paper
from hexaload.campaign.plan import Conditions
from hexaload.io.jsonio import dumps
from hexaload.model.rotations import direction

__all__ = [
    "Analysis",
    "BadRow",
    "CampaignLog",
    "analyse",
    "moving_mean",
    "read_log",
    "run_analysis",
]


REQUIRED = ("condition", "force_cmd_N", "Fx_N", "Fy_N", "Fz_N")
DIRECTION_N = ("nx_cmd", "ny_cmd", "nz_cmd")
DIRECTION_ANGLES = ("phi_deg", "psi_deg")
#: Tolerances when the log's commanded values are checked against the test matrix.
FORCE_RTOL = 1e-6
DIRECTION_TOL_DEG = 0.01
#: Bad rows listed in full in an error message.
MAX_LISTED = 20


@dataclass(frozen=True)
class BadRow:
    """A refused row: its line number in the file (1 = header), raw condition cell and reason."""

    line: int
    condition: str
    reason: str

    def __str__(self) -> str:
        return f"line {self.line}: {self.reason}"


@dataclass(frozen=True)
class CampaignLog:
    """The valid rows of a log, sorted by condition id (the sample index).

    ``condition`` (M,) ids, ``line`` (M,) line numbers, ``force_cmd`` (M,) N, ``n_cmd`` (M, 3)
    unit vectors, ``measured`` (M, 3) N, and ``bad`` the refused rows (with ``skip_bad``).
    """

    path: Path
    condition: np.ndarray
    line: np.ndarray
    force_cmd: np.ndarray
    n_cmd: np.ndarray
    measured: np.ndarray
    total_rows: int
    bad: list[BadRow] = field(default_factory=list)


def _angle_deg(a, b) -> np.ndarray:
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    return np.degrees(np.arctan2(np.linalg.norm(np.cross(a, b), axis=-1), np.sum(a * b, axis=-1)))


def _refuse(path: Path, bad: list[BadRow]) -> ValueError:
    listed = "\n".join(f"  {path}, {b}" for b in bad[:MAX_LISTED])
    more = f"\n  ... and {len(bad) - MAX_LISTED} more" if len(bad) > MAX_LISTED else ""
    return ValueError(
        f"{path}: {len(bad)} bad row(s); the file is refused (pass skip_bad=True to leave them out "
        f"and list them):\n{listed}{more}"
    )


def read_log(path: str | Path, conditions: Conditions, *, skip_bad: bool = False) -> CampaignLog:
    """Read and check a campaign log against the test matrix ``conditions``.

    Required columns: ``condition, force_cmd_N, Fx_N, Fy_N, Fz_N`` and the commanded direction,
    either ``nx_cmd, ny_cmd, nz_cmd`` or ``phi_deg, psi_deg`` (signed psi; both may be given,
    the vector is then used and the angles must agree with it). Extra columns are ignored.

    Raises
    ------
    ValueError
        Missing file or columns, an empty log, or (without ``skip_bad``) any bad row; the
        message lists every bad row with its line number (the first 20 in full).
    """
    from hexaload.io.tables import check_unique_columns
    from hexaload.io.text import read_text

    path = Path(path)
    text = read_text(path, what="campaign log")  # a byte-order mark (spreadsheet exports) is accepted
    reader = csv.reader(io.StringIO(text))
    try:
        header = [h.strip() for h in next(reader)]
    except StopIteration:
        raise ValueError(f"{path}: the file is empty (expected a header with {', '.join(REQUIRED)})") from None
    except csv.Error as exc:
        raise ValueError(f"{path}, line 1: malformed CSV: {exc}") from None
    check_unique_columns(header, path)
    missing = [c for c in REQUIRED if c not in header]
    has_n = all(c in header for c in DIRECTION_N)
    has_angles = all(c in header for c in DIRECTION_ANGLES)
    if not (has_n or has_angles):
        missing.append("nx_cmd, ny_cmd, nz_cmd (or phi_deg, psi_deg)")
    if missing:
        raise ValueError(f"{path}, line 1: missing column(s) {', '.join(missing)}; the header has {', '.join(header)}")
    wanted = list(REQUIRED) + (list(DIRECTION_N) if has_n else []) + (list(DIRECTION_ANGLES) if has_angles else [])
    col = {c: header.index(c) for c in wanted}

    index = conditions.index_of()
    first_line: dict[int, int] = {}
    good: list[tuple[int, int, float, np.ndarray, np.ndarray]] = []
    bad: list[BadRow] = []
    total = 0
    lineno = 1
    while True:
        try:
            row = next(reader)
        except StopIteration:
            break
        except csv.Error as exc:
            lineno = reader.line_num
            total += 1
            bad.append(BadRow(lineno, "", f"malformed CSV: {exc}"))
            continue
        lineno = reader.line_num
        if not row or all(not cell.strip() for cell in row):
            continue
        total += 1
        raw_cond = row[col["condition"]].strip() if col["condition"] < len(row) else ""
        if len(row) != len(header):
            bad.append(BadRow(lineno, raw_cond, f"{len(row)} fields, the header has {len(header)} (missing or extra value)"))
            continue
        values: dict[str, float] = {}
        problem = None
        for c in wanted:
            cell = row[col[c]].strip()
            if cell == "":
                problem = f"column {c}: missing value"
                break
            try:
                v = float(cell)
            except ValueError:
                problem = f"column {c}: not a number: {cell!r}"
                break
            if not math.isfinite(v):
                problem = f"column {c}: value must be finite, got {cell!r}"
                break
            values[c] = v
        if problem is not None:
            bad.append(BadRow(lineno, raw_cond, problem))
            continue
        cid_f = values["condition"]
        if cid_f != round(cid_f):
            bad.append(BadRow(lineno, raw_cond, f"condition id must be a whole number, got {raw_cond!r}"))
            continue
        cid = int(round(cid_f))
        if cid not in index:
            lo, hi = int(conditions.condition.min()), int(conditions.condition.max())
            bad.append(BadRow(lineno, raw_cond, f"unknown condition id {cid} (the test matrix has {lo}..{hi})"))
            continue
        if cid in first_line:
            bad.append(BadRow(lineno, raw_cond, f"condition {cid} repeated (first given on line {first_line[cid]})"))
            continue
        i = index[cid]
        fcmd = values["force_cmd_N"]
        if not fcmd > 0:
            bad.append(BadRow(lineno, raw_cond, f"commanded force must be > 0 N, got {fcmd:g}"))
            continue
        if abs(fcmd - conditions.force_N[i]) > FORCE_RTOL * conditions.force_N[i]:
            bad.append(
                BadRow(lineno, raw_cond, f"commanded force {fcmd:g} N differs from condition {cid} of the test matrix ({conditions.force_N[i]:g} N)")
            )
            continue
        n_plan = direction(np.deg2rad(conditions.psi_deg[i]), np.deg2rad(conditions.phi_deg[i]))
        if has_n:
            n = np.array([values[c] for c in DIRECTION_N])
            norm = float(np.linalg.norm(n))
            if not norm > 0:
                bad.append(BadRow(lineno, raw_cond, "commanded direction (nx_cmd, ny_cmd, nz_cmd) is zero"))
                continue
            n = n / norm
            if has_angles:
                n_ang = direction(np.deg2rad(values["psi_deg"]), np.deg2rad(values["phi_deg"]))
                d = float(_angle_deg(n, n_ang))
                if d > DIRECTION_TOL_DEG:
                    bad.append(BadRow(lineno, raw_cond, f"commanded direction vector and phi_deg/psi_deg disagree by {d:.3g} deg"))
                    continue
        else:
            n = direction(np.deg2rad(values["psi_deg"]), np.deg2rad(values["phi_deg"]))
        d = float(_angle_deg(n, n_plan))
        if d > DIRECTION_TOL_DEG:
            bad.append(
                BadRow(
                    lineno,
                    raw_cond,
                    f"commanded direction differs by {d:.3g} deg from condition {cid} of the test matrix "
                    f"(phi {conditions.phi_deg[i]:g}, psi {conditions.psi_deg[i]:g} deg)",
                )
            )
            continue
        F = np.array([values["Fx_N"], values["Fy_N"], values["Fz_N"]])
        if not np.linalg.norm(F) > 0:
            bad.append(BadRow(lineno, raw_cond, "measured force vector (Fx_N, Fy_N, Fz_N) is zero"))
            continue
        first_line[cid] = lineno
        good.append((cid, lineno, fcmd, n, F))
    if total == 0:
        raise ValueError(f"{path}: the log has a header but no data rows")
    if bad and not skip_bad:
        raise _refuse(path, bad)
    if not good:
        raise ValueError(f"{path}: no valid rows ({len(bad)} bad row(s), e.g. {bad[0]})")
    good.sort(key=lambda t: t[0])
    return CampaignLog(
        path=path,
        condition=np.array([g[0] for g in good], dtype=int),
        line=np.array([g[1] for g in good], dtype=int),
        force_cmd=np.array([g[2] for g in good], dtype=float),
        n_cmd=np.array([g[3] for g in good], dtype=float).reshape(-1, 3),
        measured=np.array([g[4] for g in good], dtype=float).reshape(-1, 3),
        total_rows=total,
        bad=bad,
    )


def moving_mean(x, window: int) -> np.ndarray:
    """Trailing moving mean: ``m[i] = mean(x[max(0, i - window + 1) : i + 1])``.

    The first ``window - 1`` values average over the samples available so far.
    """
    x = np.asarray(x, dtype=float)
    if not (isinstance(window, int | np.integer) and window >= 1):
        raise ValueError(f"moving-mean window must be a whole number >= 1, got {window!r}")
    c = np.concatenate([[0.0], np.cumsum(x)])
    i = np.arange(x.size)
    lo = np.maximum(0, i - window + 1)
    return (c[i + 1] - c[lo]) / (i + 1 - lo)


def _stats(x) -> dict[str, float]:
    x = np.asarray(x, dtype=float)
    if x.size == 0:
        return {"rmse": math.nan, "max": math.nan, "mean": math.nan, "n": 0}
    return {"rmse": float(np.sqrt(np.mean(x * x))), "max": float(np.max(x)), "mean": float(np.mean(x)), "n": int(x.size)}


@dataclass(frozen=True)
class Analysis:
    """Errors of a campaign log (arrays over the valid rows, sorted by condition id)."""

    log: CampaignLog
    conditions: Conditions
    window: int
    magnitude_signed_N: np.ndarray
    magnitude_error_N: np.ndarray
    direction_error_deg: np.ndarray
    magnitude_moving_mean_N: np.ndarray
    direction_moving_mean_deg: np.ndarray
    pairs: np.ndarray  # (M, 2) condition ids of the repeat pairs present in the log
    pair_magnitude_diff_N: np.ndarray  # signed error of k' minus signed error of k
    pair_vector_diff_N: np.ndarray  # |F_k' - F_k|
    pair_angle_deg: np.ndarray  # angle(F_k, F_k')
    pairs_missing: int

    @property
    def magnitude(self) -> dict[str, float]:
        return _stats(self.magnitude_error_N)

    @property
    def direction(self) -> dict[str, float]:
        return _stats(self.direction_error_deg)

    def per_pass(self) -> list[dict[str, Any]]:
        idx = self.conditions.index_of()
        passes = np.array([self.conditions.pass_[idx[int(k)]] for k in self.log.condition])
        out = []
        for p in np.unique(self.conditions.pass_):
            m = passes == p
            out.append({"pass": int(p), "magnitude_N": _stats(self.magnitude_error_N[m]), "direction_deg": _stats(self.direction_error_deg[m])})
        return out

    def summary(self) -> dict[str, Any]:
        mag, dirn = self.magnitude, self.direction
        imax_m = int(np.argmax(self.magnitude_error_N))
        imax_d = int(np.argmax(self.direction_error_deg))
        rel = float(np.max(self.magnitude_error_N) / np.max(self.conditions.force_N))
        return {
            "log": str(self.log.path),
            "rows": self.log.total_rows,
            "valid_rows": int(self.log.condition.size),
            "bad_rows": len(self.log.bad),
            "conditions_in_matrix": len(self.conditions),
            "conditions_missing": int(len(self.conditions) - self.log.condition.size),
            "moving_mean_window": self.window,
            "magnitude_error_N": {**mag, "max_at_condition": int(self.log.condition[imax_m])},
            "magnitude_max_relative_to_largest_command": rel,
            "direction_error_deg": {**dirn, "max_at_condition": int(self.log.condition[imax_d])},
            "per_pass": self.per_pass(),
            "repeatability": {
                "pairs": int(self.pairs.shape[0]),
                "pairs_missing": self.pairs_missing,
                "magnitude_difference_N": _stats(np.abs(self.pair_magnitude_diff_N)),
                "vector_difference_N": _stats(self.pair_vector_diff_N),
                "angle_between_deg": _stats(self.pair_angle_deg),
            },
            "paper": dict(paper.CAMPAIGN_RESULTS),
        }

    def figure(self):
        """Figure 13 of the analysis (:func:`hexaload.plotting.campaign.figure13`)."""
        from hexaload.plotting.campaign import figure13

    
        return figure13(
            self.log.condition, self.magnitude_error_N, self.magnitude_moving_mean_N, self.direction_error_deg,
            self.direction_moving_mean_deg, window=self.window, per_pass=self.conditions.per_pass,
            n_conditions=int(self.conditions.condition.max()), reference=paper.CAMPAIGN_RESULTS, n_bad=len(self.log.bad),
        )

    def comparison_rows(self) -> list[list[Any]]:
        """``[metric, unit, ours, paper]`` rows (the paper's prototype, §4.3)."""
        mag, dirn = self.magnitude, self.direction
        rel = 100.0 * float(np.max(self.magnitude_error_N) / np.max(self.conditions.force_N))
        return [
            ["magnitude error RMSE", "N", mag["rmse"], paper.CAMPAIGN_RESULTS["magnitude_rmse_N"]],
            ["magnitude error max", "N", mag["max"], paper.CAMPAIGN_RESULTS["magnitude_max_N"]],
            ["magnitude error max / largest command", "%", rel, 100.0 * paper.CAMPAIGN_RESULTS["magnitude_max_N"] / 10_000.0],
            ["direction error RMSE", "deg", dirn["rmse"], paper.CAMPAIGN_RESULTS["direction_rmse_deg"]],
            ["direction error max", "deg", dirn["max"], paper.CAMPAIGN_RESULTS["direction_max_deg"]],
        ]


def analyse(log: CampaignLog, conditions: Conditions, *, window: int = 10) -> Analysis:
    """Per-condition errors, statistics, moving means and repeatability of a log."""
    F = log.measured
    mag = np.linalg.norm(F, axis=-1)
    signed = mag - log.force_cmd
    dirn = _angle_deg(F, log.n_cmd)
    pos = {int(k): i for i, k in enumerate(log.condition)}
    all_pairs = conditions.repeat_pairs()
    present = np.array([(a in pos) and (b in pos) for a, b in all_pairs], dtype=bool) if all_pairs.size else np.zeros(0, bool)
    pairs = all_pairs[present] if all_pairs.size else all_pairs
    ia = np.array([pos[int(a)] for a in pairs[:, 0]], dtype=int)
    ib = np.array([pos[int(b)] for b in pairs[:, 1]], dtype=int)
    return Analysis(
        log=log,
        conditions=conditions,
        window=window,
        magnitude_signed_N=signed,
        magnitude_error_N=np.abs(signed),
        direction_error_deg=dirn,
        magnitude_moving_mean_N=moving_mean(np.abs(signed), window),
        direction_moving_mean_deg=moving_mean(dirn, window),
        pairs=pairs,
        pair_magnitude_diff_N=signed[ib] - signed[ia],
        pair_vector_diff_N=np.linalg.norm(F[ib] - F[ia], axis=-1),
        pair_angle_deg=_angle_deg(F[ia], F[ib]),
        pairs_missing=int(all_pairs.shape[0] - pairs.shape[0]),
    )


def _markdown(an: Analysis) -> str:
    from hexaload.io import table_to_markdown

    s = an.summary()
    rep = s["repeatability"]
    lines = [
        "# Campaign analysis",
        "",
        f"Log `{an.log.path}`: {s['rows']} rows, {s['valid_rows']} valid, {s['bad_rows']} bad (skipped); "
        f"{s['conditions_missing']} of the {s['conditions_in_matrix']} conditions of the test matrix have no valid row.",
        "",
        "Magnitude error = | |F_meas| - F_cmd |; direction error = angle(F_meas, n_cmd).",
        "",
        table_to_markdown(["metric", "unit", "ours", "paper prototype"], an.comparison_rows(), digits=5),
        f"Largest magnitude error at condition {s['magnitude_error_N']['max_at_condition']}, "
        f"largest direction error at condition {s['direction_error_deg']['max_at_condition']}.",
        "",
        "## Per pass",
        "",
        table_to_markdown(
            ["pass", "n", "magnitude RMSE (N)", "magnitude max (N)", "direction RMSE (deg)", "direction max (deg)"],
            [
                [p["pass"], p["magnitude_N"]["n"], p["magnitude_N"]["rmse"], p["magnitude_N"]["max"], p["direction_deg"]["rmse"], p["direction_deg"]["max"]]
                for p in s["per_pass"]
            ],
            digits=5,
        ),
        "## Pass-to-pass repeatability",
        "",
        f"{rep['pairs']} pairs of the same condition in pass 1 and a later pass "
        f"({rep['pairs_missing']} pairs incomplete in the log).",
        "",
    ]
    if rep["pairs"]:
        lines.append(
            table_to_markdown(
                ["quantity", "unit", "RMS", "max"],
                [
                    ["abs. difference of signed magnitude errors", "N", rep["magnitude_difference_N"]["rmse"], rep["magnitude_difference_N"]["max"]],
                    ["norm of F_k' - F_k", "N", rep["vector_difference_N"]["rmse"], rep["vector_difference_N"]["max"]],
                    ["angle(F_k, F_k')", "deg", rep["angle_between_deg"]["rmse"], rep["angle_between_deg"]["max"]],
                ],
                digits=5,
            )
        )
    if an.log.bad:
        lines += ["## Skipped rows", ""]
        lines.append(table_to_markdown(["line", "condition", "reason"], [[b.line, b.condition, b.reason] for b in an.log.bad]))
    return "\n".join(lines)


def run_analysis(an: Analysis, out_dir: str | Path, *, command: str, config: dict[str, Any]) -> list[Path]:
    """Write ``errors.csv``, ``repeatability.csv``, ``skipped_rows.csv``, ``summary.{csv,json,md}``,
    ``figure13.png`` and ``run.json`` into ``out_dir`` (staged: all or nothing)."""
    from hexaload.io import atomic_write_text, save_figure, staged_dir, write_csv
    from hexaload.runs.metadata import write_run_info

    out_dir = Path(out_dir)
    idx = an.conditions.index_of()
    rows = [idx[int(k)] for k in an.log.condition]
    names = ["errors.csv", "repeatability.csv", "skipped_rows.csv", "summary.csv", "summary.json", "summary.md", "figure13.png", "run.json"]
    with staged_dir(out_dir) as tmp:
        write_csv(
            tmp / "errors.csv",
            {
                "condition": an.log.condition,
                "line": an.log.line,
                "pass": an.conditions.pass_[rows],
                "phi_deg": an.conditions.phi_deg[rows],
                "psi_deg": an.conditions.psi_deg[rows],
                "force_cmd_N": an.log.force_cmd,
                "force_meas_N": np.linalg.norm(an.log.measured, axis=-1),
                "magnitude_error_signed_N": an.magnitude_signed_N,
                "magnitude_error_N": an.magnitude_error_N,
                "direction_error_deg": an.direction_error_deg,
                "magnitude_moving_mean_N": an.magnitude_moving_mean_N,
                "direction_moving_mean_deg": an.direction_moving_mean_deg,
            },
        )
        write_csv(
            tmp / "repeatability.csv",
            {
                "condition_a": an.pairs[:, 0],
                "condition_b": an.pairs[:, 1],
                "magnitude_error_difference_N": an.pair_magnitude_diff_N,
                "vector_difference_N": an.pair_vector_diff_N,
                "angle_between_deg": an.pair_angle_deg,
            },
        )
        write_csv(
            tmp / "skipped_rows.csv",
            {
                "line": [b.line for b in an.log.bad],
                "condition": [b.condition for b in an.log.bad],
                "reason": [b.reason for b in an.log.bad],
            },
        )
        comp = an.comparison_rows()
        write_csv(
            tmp / "summary.csv",
            {"metric": [r[0] for r in comp], "unit": [r[1] for r in comp], "ours": [r[2] for r in comp], "paper": [r[3] for r in comp]},
        )
        atomic_write_text(tmp / "summary.json", dumps(an.summary(), indent=2) + "\n")
        atomic_write_text(tmp / "summary.md", _markdown(an))
        save_figure(an.figure(), tmp / "figure13.png")
        write_run_info(tmp, command=command, config=config, seed=None)
    return [out_dir / n for n in names]
