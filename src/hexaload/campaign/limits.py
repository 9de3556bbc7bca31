"""The controller's limit sheet of a plan: per actuator, what the plan uses against each limit.

For every actuator ``i`` over all conditions of the plan (at the plan's commanded poses, so a
corrected plan is sheeted as it will be run):

* ``stroke`` — set-point range ``[min l_i, max l_i]`` (mm) against ``[l_min, l_max]``; margin
  ``min(min l_i - l_min, l_max - max l_i)``, at the condition of the binding end (for a rig with
  leg offsets o_i, SPEC §12, the range and the ends are given in the controller's readings,
  length minus o_i; the margin is the same);
* ``leg_force`` — largest predicted ``|F_i|`` (N) for ``W = F_cmd (a, 0)`` (``a`` the commanded
  rod axis; tension > 0, the range ``[min F_i, max F_i]`` is given too) against the rating;
  margin ``rating - max |F_i|`` (none without a rating);
* ``u_joint`` — largest angle between leg ``i`` and the base normal ``e_z`` (deg) against
  ``u_joint_max``; margin ``u_joint_max - max``;
* ``s_joint`` — largest angle between leg ``i`` and the platform normal ``a`` (deg) against
  ``s_joint_max``; margin ``s_joint_max - max``.

The angle definitions are those of SPEC §4 (:func:`hexaload.model.check_poses`): a negative
margin is a violation that ``campaign plan`` flags too. Only the plan's conditions are sheeted,
not the path the controller takes between them.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from hexaload.campaign.plan import PlanFile
from hexaload.model import jacobian, leg_forces, leg_vectors, rod_wrench

__all__ = ["QUANTITIES", "LimitSheet", "limit_sheet", "write_limit_sheet"]

QUANTITIES = ("stroke", "leg_force", "u_joint", "s_joint")
UNITS = {"stroke": "mm", "leg_force": "N", "u_joint": "deg", "s_joint": "deg"}


@dataclass(frozen=True)
class LimitSheet:
    """Rows (actuator x quantity) of the limit sheet, as columns of equal length (24 rows)."""

    columns: dict[str, list]
    plan: PlanFile
    rating_N: float | None

    def rows(self) -> list[dict[str, Any]]:
        names = list(self.columns)
        return [dict(zip(names, vals, strict=True)) for vals in zip(*self.columns.values(), strict=True)]

    def binding(self) -> dict[str, Any]:
        """The row of smallest relative margin (``margin_pct``) over the rows with a limit."""
        rows = [r for r in self.rows() if np.isfinite(r["margin_pct"])]
        return min(rows, key=lambda r: r["margin_pct"])


def limit_sheet(mech, plan: PlanFile, p, R, *, rating_N: float | None = None) -> LimitSheet:
    """The limit sheet of ``plan`` at commanded poses ``p`` (N, 3), ``R`` (N, 3, 3) on ``mech``.

    Raises
    ------
    ValueError
        If the plan's set-points are not the inverse kinematics of its poses on ``mech``.
    """
    from hexaload.campaign.bench import check_plan_matches
    from hexaload.validation import check_real

    if rating_N is not None:
        rating_N = check_real(rating_N, "rating_N", 0.0, None, closed="neither", unit="N")
    check_plan_matches(mech, plan, commanded=(p, R))
    c = plan.conditions
    ids = c.condition
    v = leg_vectors(mech, p, R)  # (N, 6, 3)
    length = np.linalg.norm(v, axis=-1)
    a = R[:, :, 2]
    u_ang = np.degrees(np.arccos(np.clip(v[..., 2] / length, -1.0, 1.0)))
    s_ang = np.degrees(np.arccos(np.clip(np.sum(v * a[:, None, :], axis=-1) / length, -1.0, 1.0)))
    F = leg_forces(jacobian(mech, p, R), rod_wrench(a, c.force_N))
    lmin, lmax = float(mech.l_min), float(mech.l_max)
    umax, smax = float(mech.rig.u_joint_max), float(mech.rig.s_joint_max)
    cols: dict[str, list] = {k: [] for k in ("actuator", "quantity", "unit", "used_min", "used_max", "limit_min", "limit_max", "margin", "margin_pct", "at_condition", "status")}

    def add(i, q, used_min, used_max, lo, hi, margin, ref, at):
        cols["actuator"].append(i + 1)
        cols["quantity"].append(q)
        cols["unit"].append(UNITS[q])
        cols["used_min"].append(float(used_min))
        cols["used_max"].append(float(used_max))
        cols["limit_min"].append(lo)
        cols["limit_max"].append(hi)
        cols["margin"].append(margin)
        cols["margin_pct"].append(100.0 * margin / ref if np.isfinite(margin) else float("nan"))
        cols["at_condition"].append(int(ids[at]))
        cols["status"].append("no limit" if not np.isfinite(margin) else "EXCEEDED" if margin < 0 else "ok")

    stroke = lmax - lmin
    offsets = np.asarray(mech.rig.leg_offsets, dtype=float)
    for i in range(6):
        li = length[:, i]
        k_lo, k_hi = int(np.argmin(li)), int(np.argmax(li))
        m_lo, m_hi = li[k_lo] - lmin, lmax - li[k_hi]
        # in the controller's units (SPEC §12): set-points and stroke ends read the length minus o_i
        o = float(offsets[i])
        add(i, "stroke", li[k_lo] - o, li[k_hi] - o, lmin - o, lmax - o, float(min(m_lo, m_hi)), stroke, k_lo if m_lo <= m_hi else k_hi)
    for i in range(6):
        fi = F[:, i]
        k = int(np.argmax(np.abs(fi)))
        margin = rating_N - abs(fi[k]) if rating_N is not None else float("nan")
        add(i, "leg_force", fi.min(), fi.max(), -rating_N if rating_N else float("nan"), rating_N if rating_N else float("nan"), float(margin), rating_N or 1.0, k)
    for q, ang, lim in (("u_joint", u_ang, umax), ("s_joint", s_ang, smax)):
        for i in range(6):
            k = int(np.argmax(ang[:, i]))
            add(i, q, ang[:, i].min(), ang[k, i], 0.0, lim, float(lim - ang[k, i]), lim, k)
    return LimitSheet(columns=cols, plan=plan, rating_N=rating_N)


def _markdown(sheet: LimitSheet) -> str:
    from hexaload.io import table_to_markdown

    c = sheet.plan.conditions
    pos = c.index_of()

    def where(cid):
        i = pos[cid]
        return f"{cid} (φ {c.phi_deg[i]:g}°, ψ {c.psi_deg[i]:g}°, {c.force_N[i]:g} N)"

    rows = sheet.rows()
    lines = [
        "# Limit sheet",
        "",
        f"Plan `{sheet.plan.path}`: {len(c)} conditions. Margin = distance to the limit (negative: exceeded); "
        "% of the stroke, the rating or the joint limit.",
        "",
    ]
    b = sheet.binding()
    lines += [
        f"**Smallest margin:** actuator {b['actuator']}, {b['quantity']}: {b['margin']:.4g} {b['unit']} "
        f"({b['margin_pct']:.3g} %) at condition {where(b['at_condition'])}.",
        "",
    ]
    exceeded = [r for r in rows if r["status"] == "EXCEEDED"]
    if exceeded:
        lines += [f"**{len(exceeded)} limit(s) exceeded**: " + ", ".join(f"actuator {r['actuator']} {r['quantity']}" for r in exceeded) + ".", ""]
    titles = {
        "stroke": "Set-point range vs stroke (mm)",
        "leg_force": "Predicted leg force vs rating (N, tension > 0)" + ("" if sheet.rating_N else " — no rating given"),
        "u_joint": "U-joint angle (leg vs base normal, deg)",
        "s_joint": "S-joint angle (leg vs platform normal, deg)",
    }
    for q in QUANTITIES:
        lines += [f"## {titles[q]}", ""]
        lines.append(
            table_to_markdown(
                ["actuator", "used min", "used max", "limit min", "limit max", "margin", "margin %", "at condition", "status"],
                [[r["actuator"], r["used_min"], r["used_max"], r["limit_min"], r["limit_max"], r["margin"], r["margin_pct"], where(r["at_condition"]), r["status"]] for r in rows if r["quantity"] == q],
                digits=5,
            )
        )
    return "\n".join(lines)


def write_limit_sheet(sheet: LimitSheet, out_dir: str | Path, *, command: str, config: dict[str, Any]) -> list[Path]:
    """Write ``limits.csv``, ``limits.md`` and ``run.json`` into ``out_dir`` (staged: all or nothing)."""
    from hexaload.io import atomic_write_text, staged_dir, write_csv
    from hexaload.runs.metadata import write_run_info

    out_dir = Path(out_dir)
    md = _markdown(sheet)
    with staged_dir(out_dir) as tmp:
        write_csv(tmp / "limits.csv", sheet.columns)
        atomic_write_text(tmp / "limits.md", md)
        write_run_info(tmp, command=command, config={**config, "binding": sheet.binding()}, seed=None)
    return [out_dir / n for n in ("limits.csv", "limits.md", "run.json")]
