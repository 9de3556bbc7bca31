"""Loaded-pose campaign (SPEC §10, paper §4): plan, virtual bench, analyser."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from hexaload.campaign.analysis import analyse, moving_mean, read_log
from hexaload.campaign.bench import LOG_COLUMNS, BenchSettings, load_bench, simulate, write_measurement
from hexaload.campaign.plan import (
    CampaignMatrix,
    build_conditions,
    build_plan,
    commanded_pose,
    load_matrix,
    read_plan,
    write_plan,
)
from hexaload.io import write_csv
from hexaload.model import (
    Design,
    Rig,
    forward_kinematics,
    jacobian,
    leg_lengths,
    leg_stiffnesses,
    mechanism,
    rod_wrench,
    stiffness_matrix,
)
from hexaload.model.rotations import direction, rotation_from_axis_angle
from hexaload.paper import CAMPAIGN_RESULTS as PAPER_RESULTS

OPT = Design.from_name("paper-optimum")
#: The SPEC §1 starting values of the rig, pinned so that the tests do not follow the calibrated
#: defaults (the properties tested hold for any rig; the spot checks need fixed numbers).
RIG = Rig(base_radius=400.0, dead_length=150.0, loading_side="outboard", u_joint_max=45.0, leg_rigidity=1.4e8)


# ---------------------------------------------------------------------------------------------
# fixtures
# ---------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def plan_path(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("plan") / "plan.csv"
    cfg = {"design": "paper-optimum", "design_vector": OPT.to_array().tolist(), "rig": RIG}
    write_plan(build_plan(OPT, RIG), path, command="test", config=cfg)
    return path


@pytest.fixture(scope="module")
def plan_file(plan_path):
    return read_plan(plan_path)


def _simulate(plan_file, bench, seed=1):
    return simulate(mechanism(OPT, RIG), plan_file, bench, np.random.default_rng(seed))


# ---------------------------------------------------------------------------------------------
# test matrix and plan
# ---------------------------------------------------------------------------------------------


def test_plan_has_240_rows_in_spec_order():
    c = build_conditions()
    assert len(c) == 240 and c.per_pass == 120
    np.testing.assert_array_equal(c.condition, np.arange(1, 241))
    forces = [2000.0, 4000.0, 6000.0, 8000.0, 10000.0]
    expected = []
    for p in (1, 2):
        seg = 0
        for plane in (0.0, 90.0):
            for sign in (1, -1):
                seg += 1
                for psi in (0, 5, 10, 15, 20, 25):
                    for f in forces:
                        expected.append((p, seg, plane, sign * psi, f))
    got = list(zip(c.pass_, c.segment, c.phi_deg, c.psi_deg, c.force_N, strict=True))
    assert got == expected
    # spot checks of the order: 1 = (phi 0, psi 0, 2 kN); 30 = (phi 0, psi 25, 10 kN); 31 starts psi <= 0
    assert got[0] == (1, 1, 0.0, 0.0, 2000.0)
    assert got[29] == (1, 1, 0.0, 25.0, 10000.0)
    assert got[35] == (1, 2, 0.0, -5.0, 2000.0)
    assert got[60] == (1, 3, 90.0, 0.0, 2000.0)
    assert got[119] == (1, 4, 90.0, -25.0, 10000.0)


def test_conditions_k_and_k_plus_120_are_identical(plan_path):
    import csv

    rows = list(csv.DictReader(plan_path.open()))
    assert len(rows) == 240
    for k in range(120):
        a, b = dict(rows[k]), dict(rows[k + 120])
        assert int(a.pop("condition")) == k + 1 and int(b.pop("condition")) == k + 121
        assert a.pop("pass") == "1" and b.pop("pass") == "2"
        assert a == b
    pairs = build_conditions().repeat_pairs()
    np.testing.assert_array_equal(pairs, np.stack([np.arange(1, 121), np.arange(121, 241)], axis=1))


def test_setpoints_reproduce_commanded_pose_through_forward_kinematics(plan_file):
    mech = mechanism(OPT, RIG)
    n = len(plan_file.conditions)
    # start far away, at home, so that the check is not trivial
    fk = forward_kinematics(
        mech, plan_file.setpoints, np.broadcast_to(mech.home_position, (n, 3)), np.broadcast_to(np.eye(3), (n, 3, 3))
    )
    assert fk.converged.all()
    p, R = commanded_pose(mech, plan_file.conditions.phi_deg, plan_file.conditions.psi_deg)
    np.testing.assert_allclose(fk.position, plan_file.position, atol=1e-6)
    np.testing.assert_allclose(fk.position, p, atol=1e-6)
    np.testing.assert_allclose(fk.rotation, R, atol=1e-9)
    np.testing.assert_allclose(fk.rotation[:, :, 2], plan_file.direction, atol=1e-9)


def test_negative_psi_is_the_direction_at_phi_plus_180(plan_file):
    c = plan_file.conditions
    neg = c.psi_deg < 0
    expected = direction(np.deg2rad(-c.psi_deg[neg]), np.deg2rad(c.phi_deg[neg] + 180.0))
    np.testing.assert_allclose(plan_file.direction[neg], expected, atol=1e-15)
    # and the z component is the same as the positive sweep's
    assert np.all(plan_file.direction[:, 2] > 0)


def test_plan_leg_forces_and_flags():
    base = Design.from_name("baseline")
    plan = build_plan(base, RIG, matrix=load_matrix(rating_N=6000.0))
    mech = mechanism(base, RIG)
    # baseline: psi = 25 at phi = 0 needs legs 4, 5 beyond l_max (WSI ~ 24 deg)
    i = 29
    assert plan.conditions.psi_deg[i] == 25 and plan.conditions.phi_deg[i] == 0
    assert plan.out_of_stroke[i] and "stroke:l4+l5" in plan.flags[i]
    assert (plan.setpoints[plan.out_of_stroke] > float(mech.l_max)).any()
    assert not plan.out_of_stroke[plan.conditions.psi_deg == 0].any()
    assert plan.over_rating.sum() == int((np.abs(plan.leg_forces).max(axis=-1) > 6000).sum()) > 0
    ok = np.array([f == "ok" for f in plan.flags])
    np.testing.assert_array_equal(ok, ~(plan.out_of_stroke | plan.over_rating | plan.infeasible))
    # predicted leg forces balance W = F (n, 0)
    p, R = plan.position, plan.rotation
    W = np.einsum("nji,nj->ni", jacobian(mech, p, R), plan.leg_forces)
    np.testing.assert_allclose(W, rod_wrench(plan.direction, plan.conditions.force_N), atol=1e-6)


def test_other_matrices_from_options_and_toml(tmp_path):
    m = load_matrix(planes_deg=[30.0], psi_max_deg=10, psi_step_deg=2, forces_N=[1000.0, 5000.0], passes=3, negative_sweep=False)
    c = build_conditions(m)
    assert len(c) == 3 * 1 * 6 * 2 and c.per_pass == 12
    assert set(c.psi_deg) == {0, 2, 4, 6, 8, 10}
    cfg = tmp_path / "c.toml"
    cfg.write_text("[campaign]\nplanes_deg = [0.0, 45.0, 90.0]\npasses = 1\n[rig]\nbase_radius = 400.0\n")
    m = load_matrix(cfg)
    assert len(build_conditions(m)) == 3 * 2 * 6 * 5
    assert load_matrix(cfg, passes=2).passes == 2  # options override the file
    cfg.write_text("[campaign]\nplanes = [0.0]\n")
    with pytest.raises(ValueError, match=r"unknown key\(s\) planes"):
        load_matrix(cfg)
    with pytest.raises(ValueError, match="whole multiple of psi_step_deg"):
        load_matrix(psi_max_deg=25, psi_step_deg=4)
    with pytest.raises(ValueError, match=r"psi_max_deg must lie in \[0, 90\)"):
        load_matrix(psi_max_deg=95)
    with pytest.raises(ValueError, match="forces_N values must lie in"):
        load_matrix(forces_N=[0.0])
    with pytest.raises(ValueError, match="passes must lie in"):
        load_matrix(passes=0)
    assert CampaignMatrix().conditions_per_pass == 120


# ---------------------------------------------------------------------------------------------
# virtual bench
# ---------------------------------------------------------------------------------------------


def test_bench_with_all_errors_off_measures_exactly_the_command(plan_file, tmp_path):
    meas = _simulate(plan_file, BenchSettings.ideal())
    c = plan_file.conditions
    np.testing.assert_array_equal(meas.measured, c.force_N[:, None] * plan_file.direction)
    # through the files and the analyser: zero error
    path = tmp_path / "m.csv"
    write_measurement(meas, path, command="t", config={}, seed=1)
    an = analyse(read_log(path, c), c)
    assert an.magnitude["max"] < 1e-9 and an.direction["max"] < 1e-9


def test_bench_compliance_only_turns_the_rod_by_k_inverse_w(plan_file, tmp_path):
    bench = load_bench(ideal=True, compliance=True)
    meas = _simulate(plan_file, bench)
    path = tmp_path / "m.csv"
    write_measurement(meas, path, command="t", config={}, seed=1)
    c = plan_file.conditions
    an = analyse(read_log(path, c), c)
    # independent prediction
    mech = mechanism(OPT, RIG)
    p, R = commanded_pose(mech, c.phi_deg, c.psi_deg)
    n = R[:, :, 2]
    K = stiffness_matrix(jacobian(mech, p, R), leg_stiffnesses(mech, leg_lengths(mech, p, R)))
    dq = np.linalg.solve(K, rod_wrench(n, c.force_N)[..., None])[..., 0]
    turned = np.einsum("nij,nj->ni", rotation_from_axis_angle(dq[:, 3:]), n)
    expected = np.degrees(np.arctan2(np.linalg.norm(np.cross(turned, n), axis=-1), np.sum(turned * n, axis=-1)))
    assert expected.max() > 1e-4  # the effect is real (small: a few milli-degrees)
    np.testing.assert_allclose(an.direction_error_deg, expected, rtol=1e-9, atol=1e-12)
    # first order: the turn is the part of dtheta normal to n
    np.testing.assert_allclose(np.radians(expected), np.linalg.norm(np.cross(dq[:, 3:], n), axis=-1), rtol=1e-3, atol=1e-12)
    assert an.magnitude["max"] < 1e-8  # a rotation keeps the magnitude


def test_bench_is_reproducible_and_seed_zero_is_a_seed(plan_file):
    a = _simulate(plan_file, BenchSettings(), seed=0)
    b = _simulate(plan_file, BenchSettings(), seed=0)
    c = _simulate(plan_file, BenchSettings(), seed=1)
    np.testing.assert_array_equal(a.measured, b.measured)
    assert not np.allclose(a.measured, c.measured)
    with pytest.raises(TypeError):
        simulate(mechanism(OPT, RIG), plan_file, BenchSettings(), 0)


def test_bench_draw_order_is_fixed(plan_file):
    """Sensor noise alone is sigma times the 5th block of draws, whatever the other sigmas."""
    n = len(plan_file.conditions)
    meas = _simulate(plan_file, load_bench(ideal=True, sensor_noise_sigma_N=3.0), seed=7)
    rng = np.random.default_rng(7)
    rng.standard_normal(6), rng.standard_normal(3), rng.standard_normal((n, 6)), rng.standard_normal(n), rng.standard_normal(n)
    z = rng.standard_normal((n, 3))
    np.testing.assert_allclose(meas.measured - plan_file.conditions.force_N[:, None] * plan_file.direction, 3.0 * z, atol=1e-9)
    # force control alone: the magnitude is F (1 + r z_rel) + a z_abs
    meas = _simulate(plan_file, load_bench(ideal=True, force_control_sigma_N=4.0, force_control_rel_sigma=1e-3), seed=7)
    rng = np.random.default_rng(7)
    rng.standard_normal(6), rng.standard_normal(3), rng.standard_normal((n, 6))
    zr, za = rng.standard_normal(n), rng.standard_normal(n)
    F = plan_file.conditions.force_N
    np.testing.assert_allclose(np.linalg.norm(meas.measured, axis=-1), F * (1 + 1e-3 * zr) + 4.0 * za, rtol=1e-12)


def test_bench_leg_errors_move_the_pose_and_offsets_repeat_between_passes(plan_file):
    meas = _simulate(plan_file, load_bench(ideal=True, leg_offset_sigma_mm=0.1), seed=3)
    mech = mechanism(OPT, RIG)
    # the reached pose is consistent with the reached leg lengths
    np.testing.assert_allclose(leg_lengths(mech, meas.position, meas.rotation), meas.reached_lengths, atol=1e-8)
    np.testing.assert_allclose(meas.reached_lengths - plan_file.setpoints, np.broadcast_to(meas.leg_offsets_mm, (240, 6)), atol=1e-9)
    tilt = np.degrees(np.arccos(np.clip(np.sum(meas.axis * plan_file.direction, axis=-1), -1, 1)))
    assert 0 < tilt.max() < 0.5
    # offsets only: passes 1 and 2 measure the same
    np.testing.assert_allclose(meas.measured[:120], meas.measured[120:], atol=1e-9)


def test_bench_output_never_overwrites_the_plan(plan_file):
    meas = _simulate(plan_file, BenchSettings.ideal())
    before = plan_file.path.read_bytes()
    with pytest.raises(ValueError, match="would overwrite the plan"):
        write_measurement(meas, plan_file.path, command="t", config={}, seed=0)
    assert plan_file.path.read_bytes() == before


def test_bench_refuses_a_plan_of_another_design(plan_file):
    with pytest.raises(ValueError, match=r"the set-points of \d+ condition\(s\) differ from the design's inverse kinematics \(first at line 2"):
        simulate(mechanism(Design.from_name("baseline"), RIG), plan_file, BenchSettings(), np.random.default_rng(0))


def test_bench_settings_validation(tmp_path):
    with pytest.raises(ValueError, match="leg_noise_sigma_mm must be one number or six"):
        load_bench(leg_noise_sigma_mm=[0.1, 0.2])
    assert load_bench(leg_noise_sigma_mm=[0.1] * 6).leg_sigmas()[1].tolist() == [0.1] * 6
    with pytest.raises(ValueError, match="sensor_noise_sigma_N must lie in"):
        load_bench(sensor_noise_sigma_N=-1.0)
    cfg = tmp_path / "b.toml"
    cfg.write_text("[bench]\nsensor_noise = 1.0\n")
    with pytest.raises(ValueError, match=r"unknown key\(s\) sensor_noise"):
        load_bench(cfg)
    cfg.write_text("[bench]\nsensor_noise_sigma_N = 1.5\ncompliance = false\n")
    b = load_bench(cfg)
    assert b.sensor_noise_sigma_N == 1.5 and not b.compliance and b.leg_noise_sigma_mm == 0.01


# ---------------------------------------------------------------------------------------------
# analyser
# ---------------------------------------------------------------------------------------------


def _perpendicular(n):
    a = np.where(np.abs(n[:, [0]]) < 0.9, np.array([[1.0, 0, 0]]), np.array([[0, 1.0, 0]]))
    u = np.cross(n, a)
    return u / np.linalg.norm(u, axis=-1, keepdims=True)


def _hand_log(path, e, theta_deg, *, use_angles=False):
    c = build_conditions()
    n = c.directions()
    u = _perpendicular(n)
    R = rotation_from_axis_angle(np.radians(theta_deg)[:, None] * u)
    F = (c.force_N + e)[:, None] * np.einsum("nij,nj->ni", R, n)
    cols = {"condition": c.condition, "pass": c.pass_, "phi_deg": c.phi_deg, "psi_deg": c.psi_deg, "force_cmd_N": c.force_N}
    if not use_angles:
        cols.update({"nx_cmd": n[:, 0], "ny_cmd": n[:, 1], "nz_cmd": n[:, 2]})
    cols.update({"Fx_N": F[:, 0], "Fy_N": F[:, 1], "Fz_N": F[:, 2]})
    write_csv(path, cols)
    return c


@pytest.mark.parametrize("use_angles", [False, True])
def test_analyser_gives_the_known_statistics_of_a_hand_made_log(tmp_path, use_angles):
    k = np.arange(240)
    e = 10.0 * np.sin(0.37 * k) + 2.0  # signed magnitude errors, N
    theta = 0.2 + 0.1 * np.cos(0.11 * k)  # direction errors, deg
    e[57], theta[201] = -63.42, 1.15
    c = _hand_log(tmp_path / "log.csv", e, theta, use_angles=use_angles)
    an = analyse(read_log(tmp_path / "log.csv", c), c, window=7)
    np.testing.assert_allclose(an.magnitude_error_N, np.abs(e), atol=1e-9)
    np.testing.assert_allclose(an.direction_error_deg, theta, atol=1e-9)
    assert an.magnitude["rmse"] == pytest.approx(np.sqrt(np.mean(e**2)), rel=1e-12)
    assert an.magnitude["max"] == pytest.approx(63.42, rel=1e-12)
    assert an.direction["rmse"] == pytest.approx(np.sqrt(np.mean(theta**2)), rel=1e-9)
    assert an.direction["max"] == pytest.approx(1.15, rel=1e-9)
    s = an.summary()
    assert s["magnitude_error_N"]["max_at_condition"] == 58 and s["direction_error_deg"]["max_at_condition"] == 202
    np.testing.assert_allclose(an.magnitude_moving_mean_N[6], np.mean(np.abs(e[:7])), rtol=1e-12)
    np.testing.assert_allclose(an.magnitude_moving_mean_N[100], np.mean(np.abs(e[94:101])), rtol=1e-12)
    # repeatability: k against k + 120
    np.testing.assert_allclose(an.pair_magnitude_diff_N, e[120:] - e[:120], atol=1e-9)
    assert an.pairs.shape == (120, 2) and an.pairs_missing == 0
    rows = {r[0]: r for r in an.comparison_rows()}
    assert rows["magnitude error RMSE"][3] == PAPER_RESULTS["magnitude_rmse_N"] == 9.35
    assert rows["direction error max"][3] == 1.15


@given(st.lists(st.floats(-100, 100), min_size=1, max_size=40), st.integers(1, 12))
def test_moving_mean_definition(xs, w):
    x = np.array(xs)
    m = moving_mean(x, w)
    for i in range(x.size):
        assert m[i] == pytest.approx(np.mean(x[max(0, i - w + 1) : i + 1]), rel=1e-9, abs=1e-9)


BAD_CASES = [
    # (description, line edit, expected message)
    ("missing value", lambda cells: cells.__setitem__(8, ""), "column Fx_N: missing value"),
    ("non-number", lambda cells: cells.__setitem__(9, "abc"), "column Fy_N: not a number: 'abc'"),
    ("not finite", lambda cells: cells.__setitem__(10, "nan"), "column Fz_N: value must be finite"),
    ("unknown id", lambda cells: cells.__setitem__(0, "999"), "unknown condition id 999 (the test matrix has 1..240)"),
    ("fractional id", lambda cells: cells.__setitem__(0, "3.5"), "condition id must be a whole number"),
    ("zero force", lambda cells: cells.__setitem__(slice(8, 11), ["0", "0", "0"]), "measured force vector (Fx_N, Fy_N, Fz_N) is zero"),
    ("short row", lambda cells: cells.pop(), "10 fields, the header has 11"),
    ("wrong command", lambda cells: cells.__setitem__(4, "3000"), "commanded force 3000 N differs from condition"),
    ("zero direction", lambda cells: cells.__setitem__(slice(5, 8), ["0", "0", "0"]), "commanded direction (nx_cmd, ny_cmd, nz_cmd) is zero"),
]


def _ideal_log(plan_file, tmp_path):
    path = tmp_path / "ideal.csv"
    write_measurement(_simulate(plan_file, BenchSettings()), path, command="t", config={}, seed=1)
    return path


@pytest.mark.parametrize("desc,edit,message", BAD_CASES, ids=[b[0] for b in BAD_CASES])
def test_malformed_rows_are_reported_with_line_numbers(plan_file, tmp_path, desc, edit, message):
    good = _ideal_log(plan_file, tmp_path)
    lines = good.read_text().splitlines()
    assert lines[0].split(",") == list(LOG_COLUMNS)
    cells = lines[10].split(",")  # line 11 of the file, condition 10
    edit(cells)
    lines[10] = ",".join(cells)
    bad = tmp_path / "bad.csv"
    bad.write_text("\n".join(lines) + "\n")
    c = plan_file.conditions
    with pytest.raises(ValueError) as exc:
        read_log(bad, c)
    text = str(exc.value)
    assert "line 11: " in text and message in text and "1 bad row(s)" in text
    log = read_log(bad, c, skip_bad=True)
    assert len(log.bad) == 1 and log.bad[0].line == 11 and message in log.bad[0].reason
    assert log.condition.size == 239 and 10 not in log.condition
    an = analyse(log, c)
    assert an.summary()["bad_rows"] == 1 and an.pairs_missing == 1


def test_duplicate_and_missing_columns_and_empty(plan_file, tmp_path):
    good = _ideal_log(plan_file, tmp_path)
    lines = good.read_text().splitlines()
    dup = tmp_path / "dup.csv"
    dup.write_text("\n".join(lines + [lines[5]]) + "\n")
    with pytest.raises(ValueError, match=r"line 242: condition 5 repeated \(first given on line 6\)"):
        read_log(dup, plan_file.conditions)
    nocol = tmp_path / "nocol.csv"
    nocol.write_text("\n".join(",".join(l.split(",")[:-1]) for l in lines) + "\n")
    with pytest.raises(ValueError, match=r"line 1: missing column\(s\) Fz_N"):
        read_log(nocol, plan_file.conditions, skip_bad=True)  # a header problem is never skippable
    empty = tmp_path / "empty.csv"
    empty.write_text(lines[0] + "\n")
    with pytest.raises(ValueError, match="no data rows"):
        read_log(empty, plan_file.conditions)
    with pytest.raises(ValueError, match="cannot read"):
        read_log(tmp_path / "nope.csv", plan_file.conditions)
    bom = tmp_path / "bom.csv"
    bom.write_bytes(b"\xef\xbb\xbf" + good.read_bytes().replace(b"\n", b"\r\n"))
    assert read_log(bom, plan_file.conditions).condition.size == 240


def test_many_bad_rows_are_all_counted(plan_file, tmp_path):
    lines = _ideal_log(plan_file, tmp_path).read_text().splitlines()
    for i in range(1, 31):
        cells = lines[i].split(",")
        cells[8] = "x"
        lines[i] = ",".join(cells)
    bad = tmp_path / "bad.csv"
    bad.write_text("\n".join(lines) + "\n")
    with pytest.raises(ValueError, match=r"30 bad row\(s\)[\s\S]*and 10 more"):
        read_log(bad, plan_file.conditions)
    assert len(read_log(bad, plan_file.conditions, skip_bad=True).bad) == 30


# ---------------------------------------------------------------------------------------------
# CLI
# ---------------------------------------------------------------------------------------------


def _cli(*args, cwd):
    return subprocess.run([sys.executable, "-m", "hexaload.cli", *args], cwd=cwd, capture_output=True, text=True, timeout=120)


def test_cli_plan_simulate_analyze(tmp_path):
    r = _cli("campaign", "plan", "--design", "paper-optimum", "--out", "plan.csv", "--rating", "6000", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "240 conditions" in r.stdout
    meta = json.loads((tmp_path / "plan.csv.run.json").read_text())
    assert meta["command"] == "campaign plan" and meta["config"]["matrix"]["passes"] == 2
    r = _cli("campaign", "simulate", "--plan", "plan.csv", "--seed", "1", "--out", "measured.csv", "-q", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "measured.details.csv").exists()
    meta = json.loads((tmp_path / "measured.csv.run.json").read_text())
    assert meta["seed"] == 1 and meta["config"]["bench"]["sensor_noise_sigma_N"] == 2.0
    r = _cli("campaign", "analyze", "--measured", "measured.csv", "--out", "an", "--plan", "plan.csv", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    names = {p.name for p in (tmp_path / "an").iterdir()}
    assert {"errors.csv", "repeatability.csv", "skipped_rows.csv", "summary.csv", "summary.json", "summary.md", "figure13.png", "run.json"} <= names
    s = json.loads((tmp_path / "an" / "summary.json").read_text())
    assert s["valid_rows"] == 240 and 0 < s["magnitude_error_N"]["rmse"] < 50
    # the same seed gives the same log
    r = _cli("campaign", "simulate", "--plan", "plan.csv", "--seed", "1", "--out", "again.csv", "-q", cwd=tmp_path)
    assert (tmp_path / "again.csv").read_text() == (tmp_path / "measured.csv").read_text()


def test_cli_errors_write_nothing(tmp_path):
    r = _cli("campaign", "plan", "--design", "baseline", "--out", "p.csv", "--psi-step", "4", cwd=tmp_path)
    assert r.returncode == 2 and "whole multiple of psi_step_deg" in r.stderr
    r = _cli("campaign", "plan", "--design", "baseline", "--out", "p.csv", "--forces", "2000,abc", cwd=tmp_path)
    assert r.returncode == 2 and "--forces: not a number: 'abc'" in r.stderr
    assert list(tmp_path.iterdir()) == []
    (tmp_path / "log.csv").write_text("condition,force_cmd_N,phi_deg,psi_deg,Fx_N,Fy_N,Fz_N\n1,2000,0,0,0,0,2000\n999,2000,0,0,0,0,2000\n")
    r = _cli("campaign", "analyze", "--measured", "log.csv", "--out", "an", cwd=tmp_path)
    assert r.returncode == 2 and "line 3: unknown condition id 999" in r.stderr
    assert not (tmp_path / "an").exists()
    r = _cli("campaign", "analyze", "--measured", "log.csv", "--out", "an", "--skip-bad", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    skipped = (tmp_path / "an" / "skipped_rows.csv").read_text().splitlines()
    assert skipped[0] == "line,condition,reason" and skipped[1].startswith("3,999,unknown condition id 999")
    assert json.loads((tmp_path / "an" / "summary.json").read_text())["bad_rows"] == 1
    r = _cli("campaign", "simulate", "--plan", "missing.csv", "--seed", "0", "--out", "m.csv", cwd=tmp_path)
    assert r.returncode == 2 and "cannot read" in r.stderr and not (tmp_path / "m.csv").exists()
