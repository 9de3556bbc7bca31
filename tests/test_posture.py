"""Fixed-posture comparison (SPEC §9, paper Figure 3)."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from hexaload.model import Design, Rig, jacobian, mechanism, wrench_from_leg_forces
from hexaload.model.rotations import direction
from hexaload.studies.posture import (
    adjusting_leg_forces,
    compare_posture,
    fixed_posture_leg_forces,
    fixed_posture_wrench,
    grid_values,
)

DESIGNS = ["baseline", "paper-optimum"]
#: The SPEC §1 starting values of the rig, pinned so that the tests do not follow the calibrated
#: defaults (the properties tested hold for any rig; the spot checks need fixed numbers).
RIG = Rig(base_radius=400.0, dead_length=150.0, loading_side="outboard", u_joint_max=45.0, leg_rigidity=1.4e8)


@pytest.mark.parametrize("name", DESIGNS)
@pytest.mark.parametrize("side", ["outboard", "inboard"])
def test_zero_tilt_gives_zero_difference(name, side):
    """At psi = 0 the loading pose is the home pose and Q - P_home is parallel to n."""
    comp = compare_posture(Design.from_name(name), Rig(loading_side=side), psi_max_deg=5, psi_step_deg=5)
    assert comp.psi_deg[0] == 0.0
    np.testing.assert_allclose(comp.reduction_N[0], 0.0, atol=1e-8 * comp.force_N)
    # the force is then shared equally: f / (6 cos(leg angle)) on every leg
    assert np.ptp(comp.fixed_max_N[0]) < 1e-9 * comp.force_N


@pytest.mark.parametrize("side", ["outboard", "inboard"])
def test_moment_arm_by_hand(side):
    """W = (f n, (Q - P_home) x f n) with Q - P_home = +/- L_rod e_z: |M| = f L sin(psi)."""
    rig = Rig(loading_side=side)
    mech = mechanism(Design.from_name("baseline"), rig)
    L = 300.0
    sign = 1.0 if side == "outboard" else -1.0
    np.testing.assert_allclose(mech.specimen_point - mech.home_position, [0, 0, sign * L], atol=1e-9)
    psi, phi, f = np.deg2rad(20.0), np.deg2rad(30.0), 5000.0
    n = direction(psi, phi)
    W = fixed_posture_wrench(mech, n, f)
    np.testing.assert_allclose(W[:3], f * n, rtol=1e-14)
    # hand cross product: (0, 0, sL) x (nx, ny, nz) f = sL f (-ny, nx, 0)
    expected_m = sign * L * f * np.array([-n[1], n[0], 0.0])
    np.testing.assert_allclose(W[3:], expected_m, rtol=1e-12, atol=1e-9)
    assert np.linalg.norm(W[3:]) == pytest.approx(f * L * np.sin(psi), rel=1e-12)
    # and the leg forces of the home platform balance exactly this wrench
    F = fixed_posture_leg_forces(mech, psi, phi, f)
    J = jacobian(mech, mech.home_position, np.eye(3))
    np.testing.assert_allclose(wrench_from_leg_forces(J, F), W, rtol=1e-10, atol=1e-6)


def test_adjusting_forces_balance_a_pure_rod_force():
    mech = mechanism(Design.from_name("paper-optimum"), RIG)
    psi, phi = np.deg2rad([10.0, 25.0]), np.deg2rad([45.0, 200.0])
    F, ok = adjusting_leg_forces(mech, psi, phi, 1000.0)
    assert ok.all()
    from hexaload.model import loading_pose

    p, R = loading_pose(mech, psi, phi)
    W = wrench_from_leg_forces(jacobian(mech, p, R), F)
    np.testing.assert_allclose(W[:, :3], 1000.0 * R[:, :, 2], atol=1e-8)
    np.testing.assert_allclose(W[:, 3:], 0.0, atol=1e-6)


@given(st.floats(0.0, 25.0), st.floats(0.0, 360.0))
def test_grid_cell_equals_direct_evaluation(psi_deg, phi_deg):
    mech = mechanism(Design.from_name("baseline"))
    comp = compare_posture(
        Design.from_name("baseline"), psi_min_deg=psi_deg, psi_max_deg=psi_deg, phi_min_deg=phi_deg, phi_max_deg=phi_deg
    )
    assert comp.fixed_max_N.shape == (1, 1)
    fixed = np.abs(fixed_posture_leg_forces(mech, np.deg2rad(psi_deg), np.deg2rad(phi_deg), 10_000.0)).max()
    adj = np.abs(adjusting_leg_forces(mech, np.deg2rad(psi_deg), np.deg2rad(phi_deg), 10_000.0)[0]).max()
    assert comp.fixed_max_N[0, 0] == pytest.approx(fixed, rel=1e-12)
    assert comp.adjusting_max_N[0, 0] == pytest.approx(adj, rel=1e-12)


def test_forces_scale_linearly():
    a = compare_posture(Design.from_name("baseline"), psi_step_deg=5, phi_step_deg=30, force_N=2000.0)
    b = compare_posture(Design.from_name("baseline"), psi_step_deg=5, phi_step_deg=30, force_N=10_000.0)
    np.testing.assert_allclose(5 * a.reduction_N, b.reduction_N, rtol=1e-9, atol=1e-6)


def test_threefold_symmetry_of_the_map():
    comp = compare_posture(Design.from_name("paper-optimum"), psi_step_deg=5, phi_step_deg=10)
    i120 = int(np.flatnonzero(comp.phi_deg == 120.0)[0])
    np.testing.assert_allclose(comp.reduction_N[:, : i120 + 1], comp.reduction_N[:, i120 : 2 * i120 + 1], atol=1e-6)


def test_grid_values_and_errors():
    np.testing.assert_allclose(grid_values(0, 25, 5, "psi"), [0, 5, 10, 15, 20, 25])
    np.testing.assert_allclose(grid_values(0, 7, 3, "psi"), [0, 3, 6, 7])
    with pytest.raises(ValueError, match="psi step must be > 0"):
        grid_values(0, 25, 0, "psi")
    with pytest.raises(ValueError, match="max >= min"):
        grid_values(10, 5, 1, "phi")
    with pytest.raises(ValueError, match=r"psi must lie in \[0, 90\)"):
        compare_posture(Design.from_name("baseline"), psi_max_deg=95)
    with pytest.raises(ValueError, match="force must be a positive"):
        compare_posture(Design.from_name("baseline"), force_N=-1)
    with pytest.raises(ValueError, match="'wsi'"):
        compare_posture(Design.from_name("baseline"), psi_max_deg="lots")


def test_summary_uses_feasible_cells_only():
    comp = compare_posture(Design.from_name("baseline"), RIG, psi_max_deg=30, psi_step_deg=1, phi_step_deg=10)
    s = comp.summary()
    assert s["feasible_cells"] < s["cells"]  # baseline WSI ~ 24 deg: the 30 deg ring is partly infeasible
    red = np.where(comp.valid, comp.reduction_N, -np.inf)
    assert s["feasible"]["largest_reduction_N"] == pytest.approx(red.max())
    at = s["feasible"]["largest_increase_at"]
    assert at["alpha_deg"] == at["phi_deg"] + 90 and at["beta_deg"] == at["psi_deg"]


def _cli(*args, cwd):
    return subprocess.run(
        [sys.executable, "-m", "hexaload.cli", *args], cwd=cwd, capture_output=True, text=True, timeout=120
    )


def test_cli_writes_all_outputs(tmp_path):
    out = tmp_path / "post"
    r = _cli("compare-posture", "--design", "baseline", "--out", str(out), "--psi-step", "5", "--phi-step", "30", "-q", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "largest reduction" in r.stdout
    names = {p.name for p in out.iterdir()}
    assert {"posture_grid.csv", "posture_surfaces.png", "posture_reduction.png", "summary.json", "summary.md", "run.json"} <= names
    summary = json.loads((out / "summary.json").read_text())
    assert summary["cells"] == 6 * 13
    info = json.loads((out / "run.json").read_text())
    assert info["command"] == "compare-posture" and info["config"]["design"] == "baseline"
    lines = (out / "posture_grid.csv").read_text().splitlines()
    assert lines[0].startswith("phi_deg,psi_deg,alpha_deg,beta_deg,fixed_max_N,adjusting_max_N,reduction_N")
    assert len(lines) == 1 + 6 * 13


def test_cli_bad_input_writes_nothing(tmp_path):
    out = tmp_path / "post"
    r = _cli("compare-posture", "--design", "baseline", "--out", str(out), "--phi-step", "-5", cwd=tmp_path)
    assert r.returncode == 2
    assert "error: phi step must be > 0" in r.stderr
    assert not out.exists()
    assert list(tmp_path.iterdir()) == []


def test_extreme_cell_is_the_first_of_near_equal_ones():
    """Cells equal by the 120-degree symmetry differ in the last bits, differently on each
    platform; the summary reports the first of them, so every platform reports the same cell."""
    from hexaload.studies.posture import _near_extreme

    v = np.array([[1.0, 5.0, 2.0], [5.0 * (1 + 1e-14), np.nan, 5.0 * (1 - 1e-14)]])
    assert _near_extreme(v) == (0, 1)
    assert _near_extreme(-v) == (0, 0)
    w = np.array([1.0, 5.0, 5.0 * (1 + 1e-6)])
    assert _near_extreme(w) == (2,)  # a real difference is no tie
