"""Limit sheet of a plan (issue 14): hand-checkable home pose, consistency with SPEC §4 checks."""

from __future__ import annotations

import csv

import numpy as np
import pytest

from hexaload.campaign.limits import limit_sheet
from hexaload.campaign.plan import build_plan, load_matrix, read_plan, write_plan
from hexaload.campaign.plan_poses import read_plan_poses
from hexaload.model import Design, Rig, check_poses, mechanism
from tests.conftest import run_cli

OPT = Design.from_name("paper-optimum")
RIG = Rig(base_radius=400.0, dead_length=150.0, loading_side="outboard", u_joint_max=45.0, leg_rigidity=1.4e8)


def _plan(tmp_path, design=OPT, rig=RIG, **matrix):
    path = tmp_path / "plan.csv"
    write_plan(build_plan(design, rig, load_matrix(**matrix)), path, command="t", config={"design_vector": design.to_array().tolist(), "rig": rig})
    return read_plan(path)


def test_home_pose_sheet_is_the_hand_computed_geometry(tmp_path):
    """psi = 0 only: every leg at l_home; angles from the joint circles and the home height."""
    plan = _plan(tmp_path, planes_deg=[0.0], psi_max_deg=0.0, forces_N=[6000.0], passes=1, negative_sweep=False)
    mech = mechanism(OPT, RIG)
    p, R = read_plan_poses(plan.path)
    sheet = limit_sheet(mech, plan, p, R, rating_N=5000.0)
    rows = {(r["actuator"], r["quantity"]): r for r in sheet.rows()}
    lmin, lmax, lhome, H = float(mech.l_min), float(mech.l_max), float(mech.l_home), float(mech.home_height)
    # horizontal offset of a leg at home: |A_i - B_i| in the plane
    d = float(np.hypot(*(mech.platform_joints[0, :2] - mech.base_joints[0, :2])))
    u_home = np.degrees(np.arctan2(d, H))  # leg against e_z; the platform normal is e_z too at home
    for i in range(1, 7):
        st = rows[(i, "stroke")]
        assert st["used_min"] == pytest.approx(lhome) and st["used_max"] == pytest.approx(lhome)
        assert st["margin"] == pytest.approx(min(lhome - lmin, lmax - lhome))
        assert rows[(i, "u_joint")]["used_max"] == pytest.approx(u_home, abs=1e-9)
        assert rows[(i, "s_joint")]["used_max"] == pytest.approx(u_home, abs=1e-9)
        assert rows[(i, "u_joint")]["margin"] == pytest.approx(45.0 - u_home, abs=1e-9)
    # at home, by symmetry, the six legs share the axial load: sum F_i (s_i . e_z) = F
    F = np.array([rows[(i, "leg_force")]["used_max"] for i in range(1, 7)])
    np.testing.assert_allclose(F, F[0], rtol=1e-9)
    assert 6 * F[0] * H / lhome == pytest.approx(6000.0, rel=1e-9)
    assert rows[(1, "leg_force")]["margin"] == pytest.approx(5000.0 - abs(F[0]))


def test_negative_margins_are_exactly_the_plan_violations(tmp_path):
    base = Design.from_name("baseline")
    plan = _plan(tmp_path, design=base)
    mech = mechanism(base, RIG)
    p, R = read_plan_poses(plan.path)
    sheet = limit_sheet(mech, plan, p, R)
    feas = check_poses(mech, p, R)
    for r in sheet.rows():
        i = r["actuator"] - 1
        if r["quantity"] == "stroke":
            viol = (feas.leg_too_short[:, i] | feas.leg_too_long[:, i]).any()
        elif r["quantity"] == "u_joint":
            viol = feas.u_joint[:, i].any()
        elif r["quantity"] == "s_joint":
            viol = feas.s_joint[:, i].any()
        else:
            assert r["status"] == "no limit"
            continue
        assert (r["margin"] < 0) == bool(viol), r
    # baseline at psi = 25, phi = 0 needs legs 4 and 5 beyond l_max (test_campaign)
    assert {r["actuator"] for r in sheet.rows() if r["quantity"] == "stroke" and r["status"] == "EXCEEDED"} >= {4, 5}
    # the leg forces are the plan's
    cols = list(csv.DictReader(plan.path.open()))
    F4 = np.array([float(c["F4_N"]) for c in cols])
    r4 = next(r for r in sheet.rows() if r["actuator"] == 4 and r["quantity"] == "leg_force")
    assert r4["used_max"] == pytest.approx(F4.max(), rel=1e-12) and r4["used_min"] == pytest.approx(F4.min(), rel=1e-12)


def test_cli_limits_writes_csv_and_markdown_and_refuses_bad_input(tmp_path):
    r = run_cli("campaign", "plan", "--design", "paper-optimum", "--out", "plan.csv", "--rating", "6000", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    r = run_cli("campaign", "limits", "--plan", "plan.csv", "--out", "lim", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "smallest margin" in r.stdout
    rows = list(csv.DictReader((tmp_path / "lim" / "limits.csv").open()))
    assert len(rows) == 24 and {x["quantity"] for x in rows} == {"stroke", "leg_force", "u_joint", "s_joint"}
    assert all(float(x["limit_max"]) == 6000.0 for x in rows if x["quantity"] == "leg_force")
    md = (tmp_path / "lim" / "limits.md").read_text()
    assert "## Set-point range vs stroke" in md and "Smallest margin" in md
    assert (tmp_path / "lim" / "run.json").exists()
    r = run_cli("campaign", "limits", "--plan", "plan.csv", "--out", "lim2", "--rating", "-5", cwd=tmp_path)
    assert r.returncode == 2 and "rating_N must be a finite number > 0 N, got -5.0" in r.stderr and "Traceback" not in r.stderr
    assert not (tmp_path / "lim2").exists()
    r = run_cli("campaign", "limits", "--plan", "plan.csv", "--out", "lim3", "--design", "baseline", cwd=tmp_path)
    assert r.returncode == 2 and "differ from the design's inverse kinematics" in r.stderr and not (tmp_path / "lim3").exists()
