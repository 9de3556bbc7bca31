"""Pose correction of the next pass (issue 14): method checks and the bench criterion."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from hexaload.campaign.analysis import analyse, read_log
from hexaload.campaign.bench import load_bench, simulate, write_measurement
from hexaload.campaign.correction import correct_plan, error_vectors, is_corrected_plan, write_corrected_plan
from hexaload.campaign.plan import build_plan, read_plan, write_plan
from hexaload.campaign.plan_poses import read_plan_poses
from hexaload.model import Design, Rig, leg_lengths, mechanism
from hexaload.model.rotations import rotation_from_axis_angle
from tests.conftest import run_cli

OPT = Design.from_name("paper-optimum")
RIG = Rig(base_radius=400.0, dead_length=150.0, loading_side="outboard", u_joint_max=45.0, leg_rigidity=1.4e8)
MECH = mechanism(OPT, RIG)
AXIS = [1.0, 0.3, 0.2]


@pytest.fixture(scope="module")
def plan(tmp_path_factory):
    path = tmp_path_factory.mktemp("plan") / "plan.csv"
    write_plan(build_plan(OPT, RIG), path, command="t", config={"design_vector": OPT.to_array().tolist(), "rig": RIG})
    return read_plan(path)


def _pass(plan, bench, seed, path):
    commanded = read_plan_poses(plan.path) if is_corrected_plan(plan.path) else None
    meas = simulate(MECH, plan, bench, np.random.default_rng(seed), commanded=commanded)
    write_measurement(meas, path, command="t", config={}, seed=seed)
    c = plan.conditions
    true = meas.detail_columns()["rod_error_deg"]
    return analyse(read_log(path, c), c).direction["rmse"], float(np.sqrt(np.mean(true**2)))


def test_error_vectors_are_the_rotation_between_the_directions():
    rng = np.random.default_rng(0)
    a = rng.standard_normal((50, 3))
    a /= np.linalg.norm(a, axis=-1, keepdims=True)
    v = np.cross(a, rng.standard_normal((50, 3)))
    v *= (np.radians(rng.uniform(0.01, 3.0, 50)) / np.linalg.norm(v, axis=-1))[:, None]
    m = np.einsum("nij,nj->ni", rotation_from_axis_angle(v), a)
    np.testing.assert_allclose(error_vectors(a, 7.0 * m), v, atol=1e-12)


def test_a_fixed_rotation_is_removed_to_second_order(plan, tmp_path):
    """Ideal bench but a 0.5 deg sensor rotation: after one correction the measured direction error
    is at most (0.5 deg)^2 in rad (the first-order method's residual)."""
    bench = load_bench(ideal=True, sensor_misalignment_deg=0.5, sensor_misalignment_axis=AXIS)
    rm1, _ = _pass(plan, bench, 0, tmp_path / "m1.csv")
    assert rm1 == pytest.approx(0.5, rel=0.3)
    corr = correct_plan(plan, tmp_path / "m1.csv", MECH)
    assert corr.counts()["ok"] == 240
    write_corrected_plan(corr, tmp_path / "p2.csv", command="t", config={})
    p2 = read_plan(tmp_path / "p2.csv")
    # the corrected plan's set-points are the inverse kinematics of its poses, its targets unchanged
    p, R = read_plan_poses(p2.path)
    np.testing.assert_allclose(leg_lengths(MECH, p, R), p2.setpoints, atol=1e-9)
    np.testing.assert_allclose(p2.direction, plan.direction, atol=1e-15)
    np.testing.assert_allclose(np.linalg.norm(p - MECH.specimen_point, axis=-1), float(MECH.rod_length), rtol=1e-12)
    rm2, _ = _pass(p2, bench, 0, tmp_path / "m2.csv")
    assert rm2 <= np.degrees(np.radians(0.5) ** 2)
    # a second correction composes (the commanded axes of p2 are used)
    corr3 = correct_plan(p2, tmp_path / "m2.csv", MECH)
    write_corrected_plan(corr3, tmp_path / "p3.csv", command="t", config={})
    rm3, _ = _pass(read_plan(tmp_path / "p3.csv"), bench, 0, tmp_path / "m3.csv")
    assert rm3 < rm2 / 10


def test_misalignment_criterion_default_bench(plan, tmp_path):
    """Default bench + 0.5 deg misalignment: corrected pass (seed 2) <= 1/3 of uncorrected (seed 1)."""
    bench = load_bench(sensor_misalignment_deg=0.5, sensor_misalignment_axis=AXIS)
    r1, _ = _pass(plan, bench, 1, tmp_path / "m1.csv")
    write_corrected_plan(correct_plan(plan, tmp_path / "m1.csv", MECH), tmp_path / "p2.csv", command="t", config={})
    r2, true2 = _pass(read_plan(tmp_path / "p2.csv"), bench, 2, tmp_path / "m2.csv")
    assert r2 <= r1 / 3
    # the price: a misaligned sensor is "corrected" by turning the applied force away from the target
    assert true2 == pytest.approx(0.5, rel=0.1)


def test_leg_offset_criterion(plan, tmp_path):
    """Fixed leg offsets of 0.3 mm (alternating sign) with 0.5 N sensor noise: a true pose error,
    removed in the measured and in the true direction."""
    bench = load_bench(ideal=True, leg_offsets_mm=[0.3, -0.3, 0.3, -0.3, 0.3, -0.3], leg_noise_sigma_mm=0.01, sensor_noise_sigma_N=0.5)
    r1, true1 = _pass(plan, bench, 1, tmp_path / "m1.csv")
    write_corrected_plan(correct_plan(plan, tmp_path / "m1.csv", MECH), tmp_path / "p2.csv", command="t", config={})
    r2, true2 = _pass(read_plan(tmp_path / "p2.csv"), bench, 2, tmp_path / "m2.csv")
    assert r2 <= r1 / 3 and true2 <= true1 / 3


def test_flags_no_data_and_too_large_are_never_silently_applied(plan, tmp_path):
    bench = load_bench(ideal=True, sensor_misalignment_deg=0.5, sensor_misalignment_axis=AXIS)
    _pass(plan, bench, 0, tmp_path / "m1.csv")
    lines = (tmp_path / "m1.csv").read_text().splitlines()
    c = plan.conditions
    drop = set(np.flatnonzero((c.phi_deg == 90) & (c.psi_deg == 15)) + 1)  # every row of one direction
    (tmp_path / "part.csv").write_text("\n".join([lines[0]] + [l for i, l in enumerate(lines[1:], 1) if i not in drop]) + "\n")
    corr = correct_plan(plan, tmp_path / "part.csv", MECH, max_correction_deg=0.3)
    st = np.array(corr.status)
    assert set(st[list(np.array(sorted(drop)) - 1)]) == {"no-data"}
    assert (st == "too-large").sum() == 240 - len(drop)
    p0, R0 = read_plan_poses(plan.path)
    np.testing.assert_array_equal(corr.rotation, R0)  # nothing applied
    assert all("correction:too-large(" in f for f, s in zip(corr.flags, st) if s == "too-large")


def test_cli_correct_and_simulate_the_corrected_plan(tmp_path):
    r = run_cli("campaign", "plan", "--design", "paper-optimum", "--out", "plan.csv", "--passes", "1", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    args = ["--sensor-misalignment", "0.5", "--misalignment-axis", "1,0.3,0.2", "-q"]
    r = run_cli("campaign", "simulate", "--plan", "plan.csv", "--seed", 1, "--out", "m1.csv", *args, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    r = run_cli("campaign", "correct", "--plan", "plan.csv", "--measured", "m1.csv", "--out", "plan2.csv", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    meta = json.loads((tmp_path / "plan2.csv.run.json").read_text())
    assert meta["command"] == "campaign correct" and meta["config"]["group"] == "direction"
    row = next(csv.DictReader((tmp_path / "plan2.csv").open()))
    assert {"correction", "correction_deg", "pose_nx", "measured_error_deg"} <= set(row)
    r = run_cli("campaign", "simulate", "--plan", "plan2.csv", "--seed", 2, "--out", "m2.csv", *args, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    for name in ("m1", "m2"):
        r = run_cli("campaign", "analyze", "--measured", f"{name}.csv", "--plan", "plan.csv", "--out", f"an_{name}", cwd=tmp_path)
        assert r.returncode == 0, r.stderr
    s1 = json.loads((tmp_path / "an_m1" / "summary.json").read_text())["direction_error_deg"]["rmse"]
    s2 = json.loads((tmp_path / "an_m2" / "summary.json").read_text())["direction_error_deg"]["rmse"]
    assert s2 <= s1 / 3
    # bad input: exit 2, one line naming the parameter, nothing written
    r = run_cli("campaign", "correct", "--plan", "plan.csv", "--measured", "m1.csv", "--out", "p3.csv", "--group", "pose", cwd=tmp_path)
    assert r.returncode == 2 and r.stderr.strip() == "error: group must be one of direction, condition, got 'pose'"
    r = run_cli("campaign", "correct", "--plan", "plan.csv", "--measured", "nope.csv", "--out", "p3.csv", cwd=tmp_path)
    assert r.returncode == 2 and "cannot read nope.csv" in r.stderr and "Traceback" not in r.stderr
    assert not (tmp_path / "p3.csv").exists()
