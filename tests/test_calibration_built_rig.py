"""A built rig (issue 20, SPEC §12): measured joints everywhere, set-points with leg offsets, the
pose tables, the virtual bench's built rig and calibration measurements, `rig plan-calibration`
and `rig identify`, and the end-to-end chain that calibrates a rig and runs its campaign."""

from __future__ import annotations

import json

import numpy as np
import pytest

from hexaload.campaign.analysis import analyse, read_log
from hexaload.campaign.bench import (
    BenchSettings,
    load_bench,
    nominal_rig,
    physical_rig,
    plant_rig_errors,
    simulate,
    simulate_calibration,
    write_calibration_measurement,
    write_measurement,
)
from hexaload.campaign.plan import build_plan, load_matrix, read_plan, write_plan
from hexaload.campaign.plan_poses import read_pose_table
from hexaload.model import Design, IndexSettings, Rig, compute_indices, leg_lengths, mechanism
from hexaload.model import identification as idf
from hexaload.studies.rig_calibration import (
    identify_rig,
    plan_calibration,
    write_calibration_plan,
    write_identification,
)
from hexaload.studies.tolerance import perturbed_mechanism
from tests.conftest import run_cli

OPT = Design.from_name("paper-optimum")
#: SPEC §1 starting rig: every condition of the default campaign within the stroke.
RIG = Rig(base_radius=400.0, dead_length=150.0, loading_side="outboard", u_joint_max=45.0, leg_rigidity=1.4e8)
NOISE = {"tracker_sigma_mm": 0.02, "tracker_sigma_deg": 0.005, "encoder_sigma_mm": 0.005}
RIG_TOML = '[rig]\nbase_radius = 400.0\ndead_length = 150.0\nloading_side = "outboard"\nu_joint_max = 45.0\nleg_rigidity = 1.4e8\n'


def _with(rig: Rig, **changes) -> Rig:
    data = {k: getattr(rig, k) for k in type(rig).model_fields}
    data.update(changes)
    return Rig.from_mapping(data)


def _explicit(rig: Rig, base, platform, offsets=None) -> Rig:
    extra = {"joints": {"base": np.asarray(base).tolist(), "platform": np.asarray(platform).tolist()}}
    if offsets is not None:
        extra["leg_offsets"] = list(offsets)
    return _with(rig, **extra)


@pytest.fixture(scope="module")
def poses(tmp_path_factory):
    """A 30-pose calibration plan of paper-optimum under RIG, written with its metadata."""
    path = tmp_path_factory.mktemp("poses") / "poses.csv"
    result = plan_calibration(OPT, RIG, n=30, seed=0)
    write_calibration_plan(result, path, command="test", config={"design": "paper-optimum"})
    return path


# ---------------------------------------------------------------------------------------------
# measured joints everywhere
# ---------------------------------------------------------------------------------------------


def test_explicit_joints_equal_to_the_layout_give_the_parametric_numbers():
    m = mechanism(OPT, RIG)
    ex = _explicit(RIG, m.base_joints, m.platform_joints)
    mx = mechanism(OPT, ex)
    assert m.symmetric and not mx.symmetric
    np.testing.assert_array_equal(mx.base_joints, m.base_joints)
    a = compute_indices(OPT.to_array(), RIG)
    b = compute_indices(OPT.to_array(), ex)
    full = compute_indices(OPT.to_array(), RIG, IndexSettings(use_symmetry=False))
    for k in ("wsi_deg", "gsi_kn_per_um", "gli", "peak_leg_force_n", "min_lsi_kn_per_um", "min_inverse_condition"):
        assert float(getattr(b, k)) == float(getattr(full, k)), k  # measured joints search the full circle
        assert float(getattr(b, k)) == pytest.approx(float(getattr(a, k)), rel=1e-12), k
    assert int(a.limit) == int(b.limit)
    pa, pb = build_plan(OPT, RIG), build_plan(OPT, ex)
    np.testing.assert_array_equal(pb.setpoints, pa.setpoints)
    np.testing.assert_array_equal(pb.leg_forces, pa.leg_forces)
    assert pb.flags == pa.flags


def test_the_explorer_and_geometry_keep_a_rigs_measured_joints(tmp_path):
    from hexaload.explorer.state import default_values, parse_inputs

    m = mechanism(OPT, RIG)
    built = _explicit(RIG, m.base_joints + 0.4, m.platform_joints - 0.2, [0.1] * 6)
    inp = parse_inputs(default_values(OPT, built), base_rig=built)
    assert inp.rig.joints == built.joints and inp.rig.leg_offsets == built.leg_offsets
    (tmp_path / "built.toml").write_text(built.to_toml())
    r = run_cli("geometry", "--design", "paper-optimum", "--rig", "built.toml", "--json", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    info = json.loads(r.stdout)
    np.testing.assert_allclose(info["base_joints_mm"], m.base_joints + 0.4, atol=1e-6)
    assert info["joints"].startswith("measured") and info["leg_offsets_mm"] == [0.1] * 6


def test_measured_joints_change_indices_as_a_perturbed_mechanism_and_setpoints_as_the_formula():
    g = np.random.default_rng(4)
    db, da = 0.5 * g.standard_normal((6, 3)), 0.5 * g.standard_normal((6, 3))
    o = 0.3 * g.standard_normal(6)
    m = mechanism(OPT, RIG)
    built = _explicit(RIG, m.base_joints + db, m.platform_joints + da, o)
    # indices: the same as the tolerance study's perturbed mechanism (another route to the joints)
    via_rig = compute_indices(OPT.to_array(), built)
    via_mech = compute_indices(perturbed_mechanism(OPT, RIG, db[None], da[None])[0])
    nominal = compute_indices(OPT.to_array(), RIG)
    for k in ("wsi_deg", "gsi_kn_per_um", "gli"):
        assert float(getattr(via_rig, k)) == float(getattr(via_mech, k)), k
    assert float(via_rig.gsi_kn_per_um) != float(nominal.gsi_kn_per_um)
    # set-points: |R A_i + p - B_i| - o_i by hand at the plan's commanded poses
    plan = build_plan(OPT, built)
    R, p = plan.rotation, plan.position
    hand = np.linalg.norm(np.einsum("nab,ib->nia", R, m.platform_joints + da) + p[:, None, :] - (m.base_joints + db), axis=-1) - o
    np.testing.assert_allclose(plan.setpoints, hand, atol=1e-9)
    # the commanded poses are those of the nominal layout's home and Q (SPEC §12)
    np.testing.assert_array_equal(plan.position, build_plan(OPT, RIG).position)
    assert 0.1 < np.abs(plan.setpoints - build_plan(OPT, RIG).setpoints).max() < 3.0


def test_the_bench_reads_offset_setpoints_back_as_the_commanded_pose(tmp_path):
    """A plan of a rig with offsets, simulated on that rig with every error off: the legs reach
    set-point + offset, i.e. exactly the commanded pose."""
    built = _with(RIG, leg_offsets=(0.3, -0.2, 0.1, -0.4, 0.25, -0.15))
    plan = build_plan(OPT, built, load_matrix(planes_deg=[0.0], psi_max_deg=10, psi_step_deg=5, passes=1))
    path = tmp_path / "plan.csv"
    write_plan(plan, path, command="t", config={"design_vector": OPT.to_array().tolist(), "rig": built})
    pf = read_plan(path)
    np.testing.assert_allclose(pf.setpoints, leg_lengths(mechanism(OPT, built), plan.position, plan.rotation) - np.array(built.leg_offsets), atol=1e-9)
    meas = simulate(mechanism(OPT, built), pf, BenchSettings.ideal(), np.random.default_rng(0))
    np.testing.assert_allclose(meas.position, plan.position, atol=1e-7)
    np.testing.assert_allclose(meas.measured / pf.conditions.force_N[:, None], plan.direction, atol=1e-10)
    # the plan of the rig without its offsets does not match it
    with pytest.raises(ValueError, match="differ from the design's inverse kinematics"):
        simulate(mechanism(OPT, RIG), pf, BenchSettings.ideal(), np.random.default_rng(0))
    # the limit sheet gives the stroke in the controller's readings: set-points against l_min - o_i
    from hexaload.campaign.limits import limit_sheet

    mech = mechanism(OPT, built)
    rows = [r for r in limit_sheet(mech, pf, plan.position, plan.rotation).rows() if r["quantity"] == "stroke"]
    o = np.array(built.leg_offsets)
    np.testing.assert_allclose([r["used_min"] for r in rows], pf.setpoints.min(axis=0), atol=1e-12)
    np.testing.assert_allclose([r["limit_max"] for r in rows], float(mech.l_max) - o, atol=1e-12)
    lengths = leg_lengths(mech, plan.position, plan.rotation)
    margin = np.minimum(lengths.min(axis=0) - float(mech.l_min), float(mech.l_max) - lengths.max(axis=0))
    np.testing.assert_allclose([r["margin"] for r in rows], margin, atol=1e-9)


def test_corrected_plans_and_extraction_use_the_offsets(tmp_path):
    from hexaload.campaign.bench_log import TimeSeriesSettings, channel_map_text, write_timeseries
    from hexaload.campaign.channel_map import load_channel_map
    from hexaload.campaign.correction import correct_plan
    from hexaload.campaign.extraction import extract

    built = _with(RIG, leg_offsets=(0.3, -0.2, 0.1, -0.4, 0.25, -0.15))
    mech = mechanism(OPT, built)
    plan = build_plan(OPT, built, load_matrix(planes_deg=[0.0], psi_max_deg=10, psi_step_deg=10, forces_N=[2000.0, 6000.0], passes=1))
    path = tmp_path / "plan.csv"
    write_plan(plan, path, command="t", config={"design_vector": OPT.to_array().tolist(), "rig": built})
    pf = read_plan(path)
    bench = load_bench(ideal=True, leg_noise_sigma_mm=0.05, sensor_misalignment_deg=0.3, sensor_misalignment_axis=[1, 0, 0])
    meas = simulate(mech, pf, bench, np.random.default_rng(1))
    write_measurement(meas, tmp_path / "m.csv", command="t", config={}, seed=1)
    corr = correct_plan(pf, tmp_path / "m.csv", mech)
    np.testing.assert_allclose(corr.setpoints, leg_lengths(mech, corr.position, corr.rotation) - np.array(built.leg_offsets), atol=1e-9)
    # a platform sensor with the pose from the encoders: the encoders read length - offset
    st = TimeSeriesSettings(sample_noise_sigma_N=0.0, overshoot=0.0, sensor_frame="platform", sample_rate_hz=50.0)
    write_timeseries(tmp_path / "ts.csv", meas, st, np.random.default_rng(2))
    (tmp_path / "ts.toml").write_text(channel_map_text(st, pose="measured"))
    ex = extract(tmp_path / "ts.csv", load_channel_map(tmp_path / "ts.toml"), pf, mech=mech)
    assert ex.ok.all()
    np.testing.assert_allclose(ex.force, meas.measured, atol=1e-6)


# ---------------------------------------------------------------------------------------------
# pose tables
# ---------------------------------------------------------------------------------------------

HEADER = "pose,x_mm,y_mm,z_mm,qw,qx,qy,qz,l1_mm,l2_mm,l3_mm,l4_mm,l5_mm,l6_mm"


def _rows(n=8):
    g = np.random.default_rng(0)
    out = []
    for k in range(n):
        q = g.standard_normal(4)
        q /= np.linalg.norm(q)
        vals = [k + 1, *(g.uniform(-10, 10, 3)), *q, *(600 + g.uniform(-5, 5, 6))]
        out.append([repr(float(v)) if i else str(v) for i, v in enumerate(vals)])
    return out


def test_pose_tables_accept_a_units_row_a_bom_semicolons_and_tabs(tmp_path):
    rows = _rows()
    plain = HEADER + "\n" + "\n".join(",".join(r) for r in rows) + "\n"
    (tmp_path / "a.csv").write_text(plain)
    ref = read_pose_table(tmp_path / "a.csv")
    assert len(ref) == 8 and list(ref.lines) == list(range(2, 10))
    units = "-,[mm],mm,(mm),-,1,,-,mm,mm,mm,mm,mm,mm\n"
    (tmp_path / "b.csv").write_bytes(b"\xef\xbb\xbf" + (HEADER + "\n" + units + "\n".join(",".join(r) for r in rows) + "\n").encode())
    semi = HEADER.replace(",", ";") + "\n" + units.replace(",", ";") + "\n".join(";".join(c.replace(".", ",") for c in r) for r in rows) + "\n"
    (tmp_path / "c.csv").write_text(semi)
    (tmp_path / "d.tsv").write_text(HEADER.replace(",", "\t") + "\n\n" + "\n".join("\t".join(r) for r in rows) + "\n")
    for name in ("b.csv", "c.csv", "d.tsv"):
        t = read_pose_table(tmp_path / name)
        np.testing.assert_array_equal(t.position, ref.position)
        np.testing.assert_array_equal(t.readings, ref.readings)
        np.testing.assert_allclose(t.rotation, ref.rotation, atol=1e-15)
    assert read_pose_table(tmp_path / "b.csv").units_row and read_pose_table(tmp_path / "b.csv").lines[0] == 3
    assert read_pose_table(tmp_path / "c.csv").delimiter == ";"


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda rows: rows[3].__setitem__(2, "1.2.3"), r"line 5, column y_mm: not a number: '1.2.3'"),
        (lambda rows: rows[4].pop(), r"line 6: 13 fields, the header has 14"),
        (lambda rows: rows[0].__setitem__(9, ""), r"line 2, column l2_mm: missing value"),
        (lambda rows: rows[6].__setitem__(4, "0.5"), r"line 8: the quaternion .* must be a unit quaternion .*got norm"),
        (lambda rows: rows[2].__setitem__(12, "inf"), r"line 4, column l5_mm: value must be finite"),
        (lambda rows: rows.insert(0, ["-", "m", "mm", "mm", "-", "-", "-", "-", "mm", "mm", "mm", "mm", "mm", "mm"]),
         r"line 2, column x_mm: unit must be mm, got 'm'"),
    ],
)
def test_pose_tables_refuse_a_malformed_row_by_line_number(tmp_path, edit, message):
    rows = _rows()
    edit(rows)
    (tmp_path / "m.csv").write_text(HEADER + "\n" + "\n".join(",".join(r) for r in rows) + "\n")
    with pytest.raises(ValueError, match=message):
        read_pose_table(tmp_path / "m.csv")


def test_pose_tables_refuse_missing_columns_and_empty_files(tmp_path):
    (tmp_path / "a.csv").write_text("x_mm,y_mm,z_mm,qw,qx,qy,qz,l1_mm\n")
    with pytest.raises(ValueError, match=r"line 1: missing column\(s\) l2_mm, l3_mm"):
        read_pose_table(tmp_path / "a.csv")
    (tmp_path / "b.csv").write_text(HEADER + "\n")
    with pytest.raises(ValueError, match="no poses"):
        read_pose_table(tmp_path / "b.csv")
    (tmp_path / "c.csv").write_text("")
    with pytest.raises(ValueError, match="empty"):
        read_pose_table(tmp_path / "c.csv")


def test_planned_pose_table_round_trips(poses):
    t = read_pose_table(poses)
    mech = mechanism(OPT, RIG)
    np.testing.assert_allclose(t.readings, leg_lengths(mech, t.position, t.rotation), atol=1e-9)
    meta = json.loads(poses.with_name(poses.name + ".run.json").read_text())
    assert meta["config"]["plan"]["observability"]["rank"] == 42
    assert meta["config"]["plan"]["observability"]["O3"] > 3 * meta["config"]["plan"]["random_selection_observability"]["O3"]


# ---------------------------------------------------------------------------------------------
# the bench's built rig and its calibration measurements
# ---------------------------------------------------------------------------------------------


def test_planted_errors_are_the_nominal_joints_plus_seeded_draws_and_need_their_seed():
    bench = load_bench(ideal=True, joint_sigma_mm=0.5, offset_sigma_mm=0.3, rig_seed=9)
    calibrated = _explicit(RIG, np.zeros((6, 3)), np.zeros((6, 3)), [1.0] * 6)  # any measured rig
    a = physical_rig(OPT.to_array(), RIG, bench)
    b = physical_rig(OPT.to_array(), calibrated, bench)  # a calibrated plan's rig: the same built rig
    assert a == b
    g = np.random.default_rng(9)
    m = mechanism(OPT, RIG)
    Bt, At = m.base_joints + 0.5 * g.standard_normal((6, 3)), m.platform_joints + 0.5 * g.standard_normal((6, 3))
    np.testing.assert_array_equal(np.array(a.joints.base), Bt)
    np.testing.assert_array_equal(np.array(a.joints.platform), At)
    np.testing.assert_array_equal(np.array(a.leg_offsets), 0.3 * g.standard_normal(6))
    assert physical_rig(OPT.to_array(), RIG, load_bench(ideal=True, joint_sigma_mm=0.5, offset_sigma_mm=0.3, rig_seed=10)) != a
    assert nominal_rig(calibrated) == RIG
    assert physical_rig(OPT.to_array(), RIG, BenchSettings.ideal()) is RIG
    with pytest.raises(ValueError, match="give rig_seed=N"):
        load_bench(joint_sigma_mm=0.5)
    with pytest.raises(ValueError, match="nominal_rig is the base of planted errors"):
        physical_rig(OPT.to_array(), RIG, BenchSettings.ideal(), nominal=RIG)
    with pytest.raises(ValueError, match=r"joint_sigma_mm must be a number in \[0, 100\] mm, got -1.0"):
        plant_rig_errors(OPT, RIG, joint_sigma_mm=-1.0, offset_sigma_mm=0.0, rng=np.random.default_rng(0))


def test_noise_free_bench_measurements_recover_the_planted_rig_to_1e_6_mm(poses, tmp_path):
    """Through the whole chain: forward kinematics of the built rig, the written measurement table,
    its reader, the fit. Joints 0.5 mm, offsets 0.3 mm; all 42 parameters identifiable."""
    bench = load_bench(ideal=True, joint_sigma_mm=0.5, offset_sigma_mm=0.3, rig_seed=3)
    truth = physical_rig(OPT.to_array(), RIG, bench)
    table = read_pose_table(poses)
    meas = simulate_calibration(mechanism(OPT, RIG), table, bench, np.random.default_rng(0), physical=mechanism(OPT, truth))
    write_calibration_measurement(meas, tmp_path / "m.csv", command="t", config={}, seed=0)
    res = identify_rig(tmp_path / "m.csv", OPT, RIG)
    assert res.fit.identifiable.all() and not res.warnings
    planted = idf.rig_parameters(mechanism(OPT, truth))
    got = idf.rig_parameters(mechanism(OPT, res.calibrated))
    assert np.abs(got - planted).max() < 1e-6
    assert np.abs(planted - res.fit.theta0).max() > 0.5  # the errors were there to find


def test_noisy_calibration_is_honest_and_calibrated_setpoints_cut_the_direction_error_fivefold(poses, tmp_path):
    """20 seeds (each a different built rig and measurement noise): tracker 0.02 mm / 0.005 deg,
    encoders 0.005 mm. Every identified parameter within 4 reported standard deviations of the
    planted one; then the 240-condition campaign on the built rig (ideal bench + positioning noise
    0.005 mm) with calibrated set-points has at most 1/5 of the direction-error RMS of nominal ones."""
    table = read_pose_table(poses)
    mech0 = mechanism(OPT, RIG)
    plan0 = build_plan(OPT, RIG)
    write_plan(plan0, tmp_path / "nominal.csv", command="t", config={"design_vector": OPT.to_array().tolist(), "rig": RIG})
    pf0 = read_plan(tmp_path / "nominal.csv")
    c = pf0.conditions
    ratios, zmax = [], []
    for seed in range(20):
        bench = load_bench(ideal=True, joint_sigma_mm=0.5, offset_sigma_mm=0.3, rig_seed=seed, leg_noise_sigma_mm=0.005, **NOISE)
        truth = mechanism(OPT, physical_rig(OPT.to_array(), RIG, bench))
        meas = simulate_calibration(mech0, table, bench, np.random.default_rng(100 + seed), physical=truth)
        write_calibration_measurement(meas, tmp_path / "m.csv", command="t", config={}, seed=seed)
        res = identify_rig(tmp_path / "m.csv", OPT, RIG, **NOISE)
        planted = idf.rig_parameters(truth)
        z = (res.fit.theta - planted) / res.fit.std
        zmax.append(float(np.abs(z).max()))
        rms = {}
        for name, rig in (("nominal", RIG), ("calibrated", res.calibrated)):
            if name == "calibrated":
                write_plan(build_plan(OPT, rig), tmp_path / "cal.csv", command="t", config={"design_vector": OPT.to_array().tolist(), "rig": rig})
            pf = pf0 if name == "nominal" else read_plan(tmp_path / "cal.csv")
            log = simulate(mechanism(OPT, rig), pf, bench, np.random.default_rng(200 + seed), physical=truth)
            write_measurement(log, tmp_path / f"{name}.log.csv", command="t", config={}, seed=seed)
            rms[name] = analyse(read_log(tmp_path / f"{name}.log.csv", c), c).direction["rmse"]
        ratios.append(rms["calibrated"] / rms["nominal"])
    assert max(zmax) < 4.0, zmax
    assert max(ratios) <= 0.2, ratios


# ---------------------------------------------------------------------------------------------
# degenerate pose sets
# ---------------------------------------------------------------------------------------------


def _home_table(tmp_path, n):
    m = mechanism(OPT, RIG)
    p = np.broadcast_to(m.home_position, (n, 3))
    R = np.broadcast_to(np.eye(3), (n, 3, 3))
    from hexaload.campaign.plan_poses import pose_table_columns
    from hexaload.io import write_csv

    path = tmp_path / f"home{n}.csv"
    write_csv(path, pose_table_columns(p, R, leg_lengths(m, p, R) + 0.1))
    return path


def test_identify_warns_when_all_poses_are_at_home_and_refuses_fewer_than_seven(tmp_path):
    res = identify_rig(_home_table(tmp_path, 12), OPT, RIG)
    assert res.fit.observability.rank == 6
    assert any("36 of 42 parameter directions unobservable" in w for w in res.warnings)
    assert not res.fit.identifiable.any()
    # along the one observable direction per leg the 0.1 mm is explained; the rest stays nominal
    assert res.fit.rms_mm < 1e-9
    write_identification(res, tmp_path / "cal.toml", command="t", config={})
    rep = json.loads((tmp_path / "cal.report.json").read_text())
    assert rep["summary"]["condition"] is None and all(r["std_mm"] is None for r in rep["parameters"])
    assert "unobservable" in (tmp_path / "cal.report.md").read_text()
    with pytest.raises(ValueError, match=r"6 poses, at least 7 are needed \(each leg has 7 parameters"):
        identify_rig(_home_table(tmp_path, 6), OPT, RIG)


# ---------------------------------------------------------------------------------------------
# the commands
# ---------------------------------------------------------------------------------------------


def test_cli_calibrate_a_built_rig_and_run_its_campaign(tmp_path):
    (tmp_path / "spec1.toml").write_text(RIG_TOML)
    built = ["--joint-sigma", "0.5", "--offset-sigma", "0.3", "--rig-seed", "7"]
    noise = ["--tracker-sigma-mm", "0.02", "--tracker-sigma-deg", "0.005", "--encoder-sigma", "0.005"]
    bench = ["--ideal", *built, "--leg-noise-sigma", "0.005", "-q"]
    steps = [
        ["rig", "plan-calibration", "--design", "paper-optimum", "--rig", "spec1.toml", "--n", "30", "--out", "poses.csv"],
        ["campaign", "simulate", "--poses", "poses.csv", *bench, *noise, "--seed", "1", "--out", "meas.csv"],
        ["rig", "identify", "--measurements", "meas.csv", "--design", "paper-optimum", "--rig", "spec1.toml", *noise, "--out", "calibrated.toml"],
        ["campaign", "plan", "--design", "paper-optimum", "--rig", "spec1.toml", "--out", "nominal.csv"],
        ["campaign", "plan", "--design", "paper-optimum", "--rig", "calibrated.toml", "--out", "calibrated.csv"],
        ["campaign", "simulate", "--plan", "nominal.csv", *bench, "--seed", "2", "--out", "log_nominal.csv"],
        ["campaign", "simulate", "--plan", "calibrated.csv", *bench, "--seed", "2", "--out", "log_calibrated.csv"],
        ["campaign", "analyze", "--measured", "log_nominal.csv", "--plan", "nominal.csv", "--out", "an_nominal"],
        ["campaign", "analyze", "--measured", "log_calibrated.csv", "--plan", "calibrated.csv", "--out", "an_calibrated"],
    ]
    for args in steps:
        r = run_cli(*args, cwd=tmp_path)
        assert r.returncode == 0, (args, r.stderr)
        assert "warning" not in r.stderr, r.stderr
    cal = Rig.from_toml(tmp_path / "calibrated.toml")
    assert cal.joints is not None and cal.base_radius == 400.0 and any(o != 0 for o in cal.leg_offsets)
    rep = json.loads((tmp_path / "calibrated.report.json").read_text())
    assert rep["summary"]["observability"]["rank"] == 42 and len(rep["parameters"]) == 42
    assert rep["summary"]["residual_rms_mm"] < 0.1 < rep["summary"]["residual_rms_nominal_mm"]
    md = (tmp_path / "calibrated.report.md").read_text()
    assert "condition number" in md and "| B1_x |" in md
    truth = json.loads((tmp_path / "meas.csv.run.json").read_text())["config"]["drawn"]["physical_rig"]
    planted = idf.rig_parameters(mechanism(OPT, Rig.from_mapping(truth)))
    got = idf.rig_parameters(mechanism(OPT, cal))
    std = np.array([r["std_mm"] for r in rep["parameters"]])
    assert np.abs((got - planted) / std).max() < 4.0
    # the calibrated plan's simulation uses the same built rig (from the planted errors), not the calibrated one
    log_meta = json.loads((tmp_path / "log_calibrated.csv.run.json").read_text())["config"]
    assert Rig.from_mapping(log_meta["physical_rig"]) == Rig.from_mapping(truth)
    rmse = {k: json.loads((tmp_path / f"an_{k}" / "summary.json").read_text()) for k in ("nominal", "calibrated")}
    d = {k: v["direction_error_deg"]["rmse"] for k, v in rmse.items()}
    assert d["calibrated"] <= 0.2 * d["nominal"]


def test_cli_rig_commands_refuse_bad_input_with_exit_2_and_write_nothing(tmp_path):
    _home_table(tmp_path, 6)
    r = run_cli("rig", "identify", "--measurements", "home6.csv", "--design", "paper-optimum", "--out", "c.toml", cwd=tmp_path)
    assert r.returncode == 2 and "at least 7 are needed" in r.stderr and "Traceback" not in r.stderr
    assert not (tmp_path / "c.toml").exists() and not (tmp_path / "c.report.md").exists()
    (tmp_path / "bad.csv").write_text(HEADER + "\n" + "1,0,0,700,1,0,0,0,700,700,x,700,700,700\n")
    r = run_cli("rig", "identify", "--measurements", "bad.csv", "--design", "paper-optimum", "--out", "c.toml", cwd=tmp_path)
    assert r.returncode == 2 and "line 2, column l3_mm: not a number: 'x'" in r.stderr
    r = run_cli("rig", "plan-calibration", "--design", "paper-optimum", "--n", "6", "--out", "p.csv", cwd=tmp_path)
    assert r.returncode == 2 and "--n must be an integer >= 7, got 6" in r.stderr and not (tmp_path / "p.csv").exists()
    r = run_cli("campaign", "simulate", "--poses", "home6.csv", "--design", "paper-optimum", "--joint-sigma", "0.5", "--seed", "1",
                "--out", "m.csv", cwd=tmp_path)
    assert r.returncode == 2 and "--rig-seed N" in r.stderr and not (tmp_path / "m.csv").exists()
    _home_table(tmp_path, 12)
    r = run_cli("rig", "identify", "--measurements", "home12.csv", "--design", "paper-optimum", "--out", "h.toml", cwd=tmp_path)
    assert r.returncode == 0 and "warning:" in r.stderr and "unobservable" in r.stderr
