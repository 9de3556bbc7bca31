"""Time-series extraction (issue 14): readers, channel map, holds, frames, round trip with the bench."""

from __future__ import annotations

import json

import numpy as np
import pytest

from hexaload.campaign.analysis import analyse, read_log
from hexaload.campaign.bench import BenchSettings, load_bench, simulate, write_measurement
from hexaload.campaign.bench_log import (
    TimeSeriesSettings,
    build_timeline,
    channel_map_text,
    timeseries_samples,
    write_timeseries,
)
from hexaload.campaign.channel_map import load_channel_map
from hexaload.campaign.extraction import extract, write_extraction
from hexaload.campaign.plan import build_plan, load_matrix, read_plan, write_plan
from hexaload.campaign.plan_poses import read_plan_poses
from hexaload.model import Design, Rig, leg_lengths, mechanism
from hexaload.model.rotations import rotation_from_axis_angle
from tests.conftest import run_cli

OPT = Design.from_name("paper-optimum")
#: SPEC §1 starting rig: every condition of the default matrix within the stroke.
RIG = Rig(base_radius=400.0, dead_length=150.0, loading_side="outboard", u_joint_max=45.0, leg_rigidity=1.4e8)
MECH = mechanism(OPT, RIG)


@pytest.fixture(scope="module")
def small_plan(tmp_path_factory):
    """8 conditions: one pass, plane 0, psi 0, 10 and 0, -10, forces 2000 and 6000 N."""
    path = tmp_path_factory.mktemp("plan") / "plan.csv"
    m = load_matrix(planes_deg=[0.0], psi_max_deg=10, psi_step_deg=10, forces_N=[2000.0, 6000.0], passes=1)
    write_plan(build_plan(OPT, RIG, m), path, command="test", config={"design": "paper-optimum", "design_vector": OPT.to_array().tolist(), "rig": RIG})
    return read_plan(path)


@pytest.fixture(scope="module")
def full_plan(tmp_path_factory):
    path = tmp_path_factory.mktemp("fullplan") / "plan.csv"
    write_plan(build_plan(OPT, RIG), path, command="test", config={"design": "paper-optimum", "design_vector": OPT.to_array().tolist(), "rig": RIG})
    return read_plan(path)


# ---------------------------------------------------------------------------------------------
# hand-made logs with known hold values
# ---------------------------------------------------------------------------------------------

RATE = 200.0  # Hz


def _known(plan, rng):
    """Known base-frame hold values: commanded force along a direction tilted by up to 1 deg."""
    c = plan.conditions
    tilt = rotation_from_axis_angle(np.radians(1.0) * rng.uniform(-1, 1, (len(c), 3)))
    return c.force_N[:, None] * np.einsum("nij,nj->ni", tilt, plan.direction)


def _hand_log(plan, F_sensor, *, hold_s=2.0, gap_s=1.0, legs=None, noise=0.0, rng=None, hold_override=None):
    """Samples: 0 for gap_s, then per condition a linear ramp (gap_s) and a hold of the value.

    Returns columns (time s, F (n, 3) N, step, legs (n, 6) or None) and the hold spans.
    """
    N = F_sensor.shape[0]
    t, F, step, L, spans = [], [], [], [], []
    now = 0.0
    prev = np.zeros(3)
    dt = 1.0 / RATE
    for k in range(N):
        hs = hold_s if hold_override is None or k not in hold_override else hold_override[k]
        nr = int(round(gap_s * RATE))
        u = (np.arange(nr) + 1) / nr
        t.append(now + dt * np.arange(nr))
        F.append(prev + (F_sensor[k] - prev) * u[:, None])
        step.append(np.zeros(nr))
        now += nr * dt
        nh = int(round(hs * RATE))
        t.append(now + dt * np.arange(nh))
        F.append(np.broadcast_to(F_sensor[k], (nh, 3)).copy())
        step.append(np.full(nh, plan.conditions.condition[k], dtype=float))
        spans.append((now, now + (nh - 1) * dt))
        if legs is not None:
            L.append(np.broadcast_to(legs[k], (nr, 6)))
            L.append(np.broadcast_to(legs[k], (nh, 6)))
        now += nh * dt
        prev = F_sensor[k]
    t, F, step = np.concatenate(t), np.concatenate(F), np.concatenate(step)
    if noise:
        F = F + noise * rng.standard_normal(F.shape)
    return t, F, step, (np.concatenate(L) if legs is not None else None), spans


def _write(path, t, F, step, legs=None, *, fmt, units=("s", "N", "mm"), scale_t=1.0, scale_F=1.0, with_step=True):
    names = ["time", "Fx", "Fy", "Fz"] + (["step"] if with_step else []) + ([f"leg{i}" for i in range(1, 7)] if legs is not None else [])
    cols = [t * scale_t, F[:, 0] * scale_F, F[:, 1] * scale_F, F[:, 2] * scale_F] + ([step] if with_step else [])
    if legs is not None:
        cols += [legs[:, j] for j in range(6)]
    u = [units[0], units[1], units[1], units[1]] + (["-"] if with_step else []) + [units[2]] * (6 if legs is not None else 0)
    if fmt in ("csv", "tsv"):
        d = "," if fmt == "csv" else "\t"
        with open(path, "w") as fh:
            fh.write(d.join(names) + "\n")
            if fmt == "tsv":
                fh.write(d.join(u) + "\n")
            np.savetxt(fh, np.column_stack(cols), delimiter=d, fmt="%.17g")
    elif fmt == "tdms":
        import nptdms

        with nptdms.TdmsWriter(str(path)) as w:
            w.write_segment([nptdms.ChannelObject("daq", n, np.asarray(c, float), properties={"unit_string": uu}) for n, c, uu in zip(names, cols, u)])
    else:
        import h5py

        with h5py.File(str(path), "w") as f:
            g = f.create_group("rig")
            for n, c, uu in zip(names, cols, u):
                ds = g.create_dataset(n, data=np.asarray(c, float))
                ds.attrs["units"] = uu
    return path


def _cmap(*, sensor="base", pose="commanded", step=True, legs=False, force="N", time="s", holds=None):
    ch = {"time": "time", "fx": "Fx", "fy": "Fy", "fz": "Fz"}
    if step:
        ch["step"] = "step"
    if legs:
        ch.update({f"l{i}": f"leg{i}" for i in range(1, 7)})
    return load_channel_map({"channels": ch, "units": {"time": time, "force": force}, "frame": {"sensor": sensor, "pose": pose}, "holds": holds or {}})


FORMATS = ["csv", "tsv", "tdms", "h5"]


@pytest.mark.parametrize("fmt", FORMATS)
@pytest.mark.parametrize("frame", ["base", "platform-commanded", "platform-measured"])
def test_extracted_values_equal_the_known_hold_values(small_plan, tmp_path, fmt, frame):
    rng = np.random.default_rng(0)
    F_base = _known(small_plan, rng)
    p_cmd, R_cmd = read_plan_poses(small_plan.path)
    legs = None
    if frame == "base":
        F_sensor, cmap = F_base, _cmap()
    elif frame == "platform-commanded":
        F_sensor, cmap = np.einsum("nji,nj->ni", R_cmd, F_base), _cmap(sensor="platform")
    else:
        # a reached pose 0.3 deg / 0.5 mm away from the commanded one; the legs read its lengths
        d = rng.uniform(-1, 1, (len(small_plan.conditions), 6))
        R_true = rotation_from_axis_angle(np.radians(0.3) * d[:, 3:]) @ R_cmd
        p_true = p_cmd + 0.5 * d[:, :3]
        legs = leg_lengths(MECH, p_true, R_true)
        F_sensor, cmap = np.einsum("nji,nj->ni", R_true, F_base), _cmap(sensor="platform", pose="measured", legs=True)
    t, F, step, L, spans = _hand_log(small_plan, F_sensor, legs=legs)
    path = _write(tmp_path / f"log.{fmt}", t, F, step, L, fmt=fmt)
    ex = extract(path, cmap, small_plan, mech=MECH if legs is not None else None, chunk_size=1000)
    assert ex.problems == [] and ex.ok.all()
    np.testing.assert_allclose(ex.force, F_base, rtol=0, atol=1e-8)
    np.testing.assert_allclose(ex.hold_start, [s[0] for s in spans], atol=1e-12)
    np.testing.assert_allclose(ex.hold_end, [s[1] for s in spans], atol=1e-12)
    # samples after the 0.5 s settling: 2 s hold at 200 Hz = 400 samples, 300 kept
    assert (ex.n_samples == 300).all()
    np.testing.assert_allclose(ex.window_start, np.array([s[0] for s in spans]) + 0.5, atol=1e-9)
    np.testing.assert_allclose(ex.std, 0.0, atol=1e-8)


def test_noise_gives_the_expected_std_and_a_mean_within_its_error(small_plan, tmp_path):
    rng = np.random.default_rng(1)
    F_base = _known(small_plan, rng)
    t, F, step, _, _ = _hand_log(small_plan, F_base, noise=3.0, rng=rng, hold_s=4.0)
    path = _write(tmp_path / "log.csv", t, F, step, fmt="csv")
    ex = extract(path, _cmap(), small_plan)
    n = ex.n_samples[0]
    assert n == 700
    # mean of 700 N(0, 9) samples: standard error 3 / sqrt(700) = 0.113 N; 5 sigma
    assert np.abs(ex.force - F_base).max() < 5 * 3.0 / np.sqrt(n)
    # sample std of 700 samples: relative standard error 1 / sqrt(2 * 699) = 2.7 %
    assert np.abs(ex.std / 3.0 - 1).max() < 5 / np.sqrt(2 * (n - 1))
    # drift of white noise over the hold: slope error sigma * sqrt(12 / n) / T per axis, times T
    assert np.abs(ex.drift).max() < 5 * 3.0 * np.sqrt(12.0 / n)


def test_plateau_search_without_a_step_channel_finds_the_same_holds(small_plan, tmp_path):
    rng = np.random.default_rng(2)
    F_base = _known(small_plan, rng)
    t, F, step, _, spans = _hand_log(small_plan, F_base, noise=1.0, rng=rng)
    path = _write(tmp_path / "log.csv", t, F, step, fmt="csv", with_step=False)
    ex = extract(path, _cmap(step=False), small_plan)
    assert ex.problems == [] and ex.ok.all()
    # plateau edges within one 50 ms block of the true hold edges
    assert np.abs(ex.hold_start - [s[0] for s in spans]).max() <= 0.05 + 1e-9
    assert np.abs(ex.hold_end - [s[1] for s in spans]).max() <= 0.05 + 1e-9
    assert np.abs(ex.force - F_base).max() < 5 * 1.0 / np.sqrt(ex.n_samples.min())


def test_time_in_ms_and_force_in_kN_are_converted(small_plan, tmp_path):
    F_base = _known(small_plan, np.random.default_rng(3))
    t, F, step, _, _ = _hand_log(small_plan, F_base)
    path = _write(tmp_path / "log.tsv", t, F, step, fmt="tsv", units=("ms", "kN", "mm"), scale_t=1e3, scale_F=1e-3)
    ex = extract(path, _cmap(time="ms", force="kN"), small_plan)
    assert ex.ok.all()
    np.testing.assert_allclose(ex.force, F_base, rtol=1e-12, atol=1e-9)
    assert (ex.n_samples == 300).all()


# ---------------------------------------------------------------------------------------------
# problems reported by condition and time
# ---------------------------------------------------------------------------------------------


def test_a_hold_too_short_is_reported_by_condition_and_time(small_plan, tmp_path):
    F_base = _known(small_plan, np.random.default_rng(4))
    t, F, step, _, spans = _hand_log(small_plan, F_base, hold_override={4: 1.2})
    for with_step in (True, False):
        path = _write(tmp_path / f"log{with_step}.csv", t, F, step, fmt="csv", with_step=with_step)
        ex = extract(path, _cmap(step=with_step), small_plan)
        assert ex.status[4] == "too_short" and sum(s != "ok" for s in ex.status) == 1
        (p,) = ex.problems
        assert p.condition == 5 and abs(p.t_start - spans[4][0]) <= 0.05 + 1e-9
        assert "min_hold_s is 1 s" in p.reason and f"t = {p.t_start:.6g}" in str(p)
        out = tmp_path / f"out{with_step}.csv"
        with pytest.raises(ValueError, match=r"1 problem\(s\)[\s\S]*condition 5 \(t = "):
            write_extraction(ex, out, command="t", config={})
        assert not out.exists()
        write_extraction(ex, out, command="t", config={}, skip_bad=True)
        log = read_log(out, small_plan.conditions)
        assert 5 not in log.condition and log.condition.size == len(small_plan.conditions) - 1


def test_a_missing_condition_is_reported_with_the_span_where_it_was_due(small_plan, tmp_path):
    F_base = _known(small_plan, np.random.default_rng(5))
    t, F, step, _, spans = _hand_log(small_plan, F_base)
    keep = (step != 5) & ~((t > spans[4][0] - 1.0) & (t < spans[4][0]))  # no hold and no ramp of condition 5
    for with_step in (True, False):
        path = _write(tmp_path / f"log{with_step}.csv", t[keep], F[keep], step[keep], fmt="csv", with_step=with_step)
        ex = extract(path, _cmap(step=with_step), small_plan)
        assert [s for s in ex.status if s != "ok"] == ["missing"] and ex.status[4] == "missing"
        (p,) = ex.problems
        assert p.condition == 5 and p.t_start == pytest.approx(ex.hold_end[3]) and p.t_end == pytest.approx(ex.hold_start[5])


def test_a_nan_run_in_a_hold_is_reported_by_condition_and_time(small_plan, tmp_path):
    F_base = _known(small_plan, np.random.default_rng(6))
    t, F, step, _, spans = _hand_log(small_plan, F_base)
    run = (t >= spans[2][0] + 1.0) & (t < spans[2][0] + 1.1)
    F[run, 1] = np.nan
    for fmt in ("csv", "h5"):
        path = _write(tmp_path / f"log.{fmt}", t, F, step, fmt=fmt)
        ex = extract(path, _cmap(), small_plan)
        assert ex.status[2] == "nan" and sum(s != "ok" for s in ex.status) == 1
        (p,) = ex.problems
        t0, t1 = t[run][0], t[run][-1]
        assert p.condition == 3 and f"{run.sum()} NaN sample(s) in the hold, t = {t0:.6g} .. {t1:.6g} s" in p.reason


def test_an_unsteady_hold_and_a_wrong_magnitude_are_reported(small_plan, tmp_path):
    F_base = _known(small_plan, np.random.default_rng(7))
    t, F, step, _, spans = _hand_log(small_plan, F_base)
    h = (t >= spans[1][0]) & (t <= spans[1][1])
    F[h] += np.outer((t[h] - t[h][0]) / 2.0, [60.0, 0.0, 0.0])  # 60 N per 2 s: 45 N over the averaged 1.5 s (limit 0.005 * 6000 N)
    F[step == 6] *= 1.2  # condition 6 20 % too large
    path = _write(tmp_path / "log.csv", t, F, step, fmt="csv")
    ex = extract(path, _cmap(), small_plan)
    assert ex.status[1] == "unsteady" and ex.status[5] == "magnitude"
    assert "drift" in ex.reason[1] and "ratio 1.2" in ex.reason[5]
    assert sum(s != "ok" for s in ex.status) == 2


def test_a_unit_mismatch_is_refused_naming_the_column_and_line(small_plan, tmp_path):
    F_base = _known(small_plan, np.random.default_rng(8))
    t, F, step, _, _ = _hand_log(small_plan, F_base)
    path = _write(tmp_path / "log.tsv", t, F, step, fmt="tsv")  # units row says N
    with pytest.raises(ValueError, match=r"log\.tsv, line 2, column Fx: unit mismatch: the file declares 'N', the channel map's units\.force is 'kN'"):
        extract(path, _cmap(force="kN"), small_plan)
    h5 = _write(tmp_path / "log.h5", t, F, step, fmt="h5")
    with pytest.raises(ValueError, match=r"dataset time: unit mismatch: the file declares 's', the channel map's units\.time is 'ms'"):
        extract(h5, _cmap(time="ms"), small_plan)
    # without a units row the wrong unit shows in the magnitudes, reported by condition
    csv = _write(tmp_path / "log.csv", t, F, step, fmt="csv")
    ex = extract(csv, _cmap(force="kN"), small_plan)
    assert set(ex.status) == {"magnitude"} and "ratio 1000) (check units.force" in ex.reason[0]


def test_malformed_text_and_time_are_refused_with_the_line(small_plan, tmp_path):
    F_base = _known(small_plan, np.random.default_rng(9))
    t, F, step, _, _ = _hand_log(small_plan, F_base)
    good = _write(tmp_path / "log.csv", t, F, step, fmt="csv").read_text().splitlines()
    cases = [
        (lambda L: L.__setitem__(40, "0.1975,abc,0,0,0"), r"line 41, column Fx: not a number: 'abc'"),
        (lambda L: L.__setitem__(40, "0.1,,0,0,0"), r"line 41, column Fx: missing value"),
        (lambda L: L.__setitem__(40, "0.1,0,0,0"), r"line 41: 4 fields, the header has 5"),
        (lambda L: L.__setitem__(40, "0.0,0,0,0,0"), r"line 41: time must increase from sample to sample, got 0 s after 0.19"),
        (lambda L: L.__setitem__(40, "0.1975,0,0,0,2.5"), r"line 41 \(t = 0.1975 s\): step channel 'step' must be a whole number >= 0"),
    ]
    for edit, msg in cases:
        lines = list(good)
        edit(lines)
        bad = tmp_path / "bad.csv"
        bad.write_text("\n".join(lines) + "\n")
        with pytest.raises(ValueError, match=msg):
            extract(bad, _cmap(), small_plan, chunk_size=1000)
    (tmp_path / "nofz.csv").write_text("time,Fx,Fy,step\n0,0,0,0\n")
    with pytest.raises(ValueError, match=r"line 1: no column 'Fz' \(channels.fz\)"):
        extract(tmp_path / "nofz.csv", _cmap(), small_plan)


def test_channel_map_validation(tmp_path):
    path = tmp_path / "map.toml"
    path.write_text('[channels]\ntime = "t"\nfx = "a"\nfy = "b"\nfz = "c"\nspeed = "v"\n')
    with pytest.raises(ValueError, match=r"map\.toml: unknown parameter 'channels\.speed'"):
        load_channel_map(path)
    path.write_text('[channels]\ntime = "t"\nfx = "a"\nfy = "b"\n')
    with pytest.raises(ValueError, match=r"channels\.fz: Field required"):
        load_channel_map(path)
    path.write_text('[channels]\ntime = "t"\nfx = "a"\nfy = "b"\nfz = "c"\n[unit]\nforce = "kN"\n')
    with pytest.raises(ValueError, match=r"unknown table\(s\) 'unit'"):
        load_channel_map(path)
    path.write_text('[channels]\ntime = "t"\nfx = "a"\nfy = "b"\nfz = "c"\n[units]\nforce = "lbf"\n')
    with pytest.raises(ValueError, match=r"units\.force: Input should be 'N' or 'kN'"):
        load_channel_map(path)
    path.write_text('[channels]\ntime = "t"\nfx = "a"\nfy = "b"\nfz = "c"\n[holds]\nsettle_s = -1\n')
    with pytest.raises(ValueError, match=r"holds\.settle_s must be a number in \[0, 1e6\] s, got -1"):
        load_channel_map(path)
    path.write_text('[channels]\ntime = "t"\nfx = "a"\nfy = "b"\nfz = "c"\n[frame]\nsensor = "platform"\npose = "measured"\n')
    with pytest.raises(ValueError, match=r"pose = 'measured' needs the leg channels"):
        load_channel_map(path)
    path.write_text('[channels]\ntime = "t"\nfx = "a"\nfy = "a"\nfz = "c"\n')
    with pytest.raises(ValueError, match=r"channels\.fy and channels\.fx name the same channel 'a'"):
        load_channel_map(path)
    path.write_text('[channels]\ntime = "t"\nfx = "a"\nfy = "b"\nfz = "c"\nl1 = "x"\n')
    with pytest.raises(ValueError, match=r"all six leg channels l1\.\.l6 or none; missing l2"):
        load_channel_map(path)


def test_missing_optional_package_names_the_extra(small_plan, tmp_path, monkeypatch):
    import builtins

    real = builtins.__import__

    def fake(name, *a, **k):
        if name in ("nptdms", "h5py"):
            raise ImportError(name)
        return real(name, *a, **k)

    monkeypatch.setattr(builtins, "__import__", fake)
    import importlib

    monkeypatch.setattr(importlib, "import_module", lambda n, *a: fake(n))
    for suffix in (".tdms", ".h5"):
        (tmp_path / f"x{suffix}").write_bytes(b"\0" * 16)
        with pytest.raises(ValueError, match=r'needs the optional package .* pip install "hexaload\[daq\]"'):
            extract(tmp_path / f"x{suffix}", _cmap(), small_plan)


# ---------------------------------------------------------------------------------------------
# round trip with the virtual bench
# ---------------------------------------------------------------------------------------------


def test_round_trip_bench_extract_analyse_reproduces_the_bench(full_plan, tmp_path):
    """Default bench, base-frame sensor, no sample noise: the extracted log is the bench's log."""
    meas = simulate(MECH, full_plan, BenchSettings(), np.random.default_rng(0))
    write_measurement(meas, tmp_path / "bench.csv", command="t", config={}, seed=0)
    st = TimeSeriesSettings(sample_noise_sigma_N=0.0, sample_rate_hz=100.0, leg_channels=False)
    write_timeseries(tmp_path / "ts.h5", meas, st, np.random.default_rng(1))
    (tmp_path / "ts.toml").write_text(channel_map_text(st))
    ex = extract(tmp_path / "ts.h5", load_channel_map(tmp_path / "ts.toml"), full_plan)
    assert ex.ok.all()
    # what is left of the 2 % overshoot after 0.5 s with tau 0.05 s: exp(-10) of the step
    left = 0.02 * 10_000 * np.exp(-10)
    assert np.abs(ex.force - meas.measured).max() <= left
    write_extraction(ex, tmp_path / "ex.csv", command="t", config={})
    c = full_plan.conditions
    a_bench = analyse(read_log(tmp_path / "bench.csv", c), c)
    a_ex = analyse(read_log(tmp_path / "ex.csv", c), c)
    np.testing.assert_allclose(a_ex.magnitude_signed_N, a_bench.magnitude_signed_N, atol=left)
    np.testing.assert_allclose(a_ex.direction_error_deg, a_bench.direction_error_deg, atol=1e-5)
    assert a_ex.direction["rmse"] == pytest.approx(a_bench.direction["rmse"], rel=1e-3)


def test_round_trip_platform_sensor_measured_pose(full_plan, tmp_path):
    """Platform sensor, pose from the encoders: exact when the encoders see the whole pose error
    (positioning noise, no zero-point error, no compliance); with zero-point errors the extraction
    sees what the rig sees, which is not the truth (documented)."""
    bench = load_bench(ideal=True, leg_noise_sigma_mm=0.05, sensor_noise_sigma_N=2.0)
    meas = simulate(MECH, full_plan, bench, np.random.default_rng(3))
    st = TimeSeriesSettings(sample_noise_sigma_N=0.0, overshoot=0.0, sensor_frame="platform", sample_rate_hz=50.0)
    write_timeseries(tmp_path / "ts.tdms", meas, st, np.random.default_rng(4))
    (tmp_path / "ts.toml").write_text(channel_map_text(st, pose="measured"))
    cmap = load_channel_map(tmp_path / "ts.toml")
    ex = extract(tmp_path / "ts.tdms", cmap, full_plan, mech=MECH)
    assert ex.ok.all()
    np.testing.assert_allclose(ex.force, meas.measured, atol=1e-6)
    # the commanded pose hides the pose error: the extracted direction is the commanded one (+ sensor noise)
    cm2 = load_channel_map({**json.loads(cmap.model_dump_json()), "frame": {"sensor": "platform", "pose": "commanded"}})
    ex2 = extract(tmp_path / "ts.tdms", cm2, full_plan)
    n_ex2 = ex2.force / np.linalg.norm(ex2.force, axis=-1, keepdims=True)
    tilt = np.degrees(np.arccos(np.clip(np.sum(meas.axis * full_plan.direction, -1), -1, 1)))
    assert tilt.max() > 0.01
    err2 = np.degrees(np.arccos(np.clip(np.sum(n_ex2 * full_plan.direction, -1), -1, 1)))
    assert err2.max() < 5 * 2.0 / 2000.0 * 180 / np.pi  # sensor noise only


def test_bench_timeline_hold_spans_and_step_channel(full_plan):
    meas = simulate(MECH, full_plan, BenchSettings.ideal(), np.random.default_rng(0))
    st = TimeSeriesSettings(sample_rate_hz=20.0, sample_noise_sigma_N=0.0, overshoot=0.0)
    tl = build_timeline(meas, st)
    np.testing.assert_allclose(tl.hold_end - tl.hold_start, st.hold_s)
    # 48 directions: a move and two ramps each, plus a ramp per further force level
    assert tl.end == pytest.approx(2 * st.move_s + 47 * st.move_s + 48 * 2 * st.ramp_s + 192 * st.ramp_s + 240 * st.hold_s)
    chunks = list(timeseries_samples(meas, st, np.random.default_rng(0), tl))
    t = np.concatenate([c["t"] for c in chunks])
    s = np.concatenate([c["step"] for c in chunks])
    F = np.stack([np.concatenate([c[a] for c in chunks]) for a in ("Fx", "Fy", "Fz")], -1)
    for k in (0, 57, 239):
        m = s == k + 1
        assert t[m][0] >= tl.hold_start[k] - 1e-12 and t[m][-1] <= tl.hold_end[k] + 1e-12
        np.testing.assert_allclose(F[m], np.broadcast_to(meas.measured[k], (m.sum(), 3)), atol=1e-9)
    assert np.abs(F[s == 0]).max() <= 10_000 + 1e-9


# ---------------------------------------------------------------------------------------------
# CLI
# ---------------------------------------------------------------------------------------------


def test_cli_simulate_timeseries_extract_analyze(tmp_path):
    r = run_cli("campaign", "plan", "--design", "paper-optimum", "--out", "plan.csv", "--passes", "1", "--planes", "0", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    r = run_cli("campaign", "simulate", "--plan", "plan.csv", "--seed", 0, "--out", "m.csv", "--timeseries", "ts.tsv", "--sample-rate", 100, "-q", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "ts.channels.toml").exists() and (tmp_path / "ts.tsv.run.json").exists()
    r = run_cli("campaign", "extract", "--timeseries", "ts.tsv", "--channels", "ts.channels.toml", "--plan", "plan.csv", "--out", "ex.csv", "-q", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "60 of 60 conditions extracted" in r.stdout
    meta = json.loads((tmp_path / "ex.csv.run.json").read_text())
    assert meta["config"]["frame"]["sensor"] == "base" and meta["config"]["counts"]["ok"] == 60 and "versions" in meta
    assert (tmp_path / "ex.holds.csv").read_text().splitlines()[0].startswith("condition,status,hold_start_s")
    r = run_cli("campaign", "analyze", "--measured", "ex.csv", "--plan", "plan.csv", "--out", "an", cwd=tmp_path)
    assert r.returncode == 0, r.stderr


def test_cli_extract_bad_input_exit_2_one_line_nothing_written(tmp_path):
    r = run_cli("campaign", "plan", "--design", "paper-optimum", "--out", "plan.csv", "--passes", "1", "--planes", "0", cwd=tmp_path)
    assert r.returncode == 0
    (tmp_path / "map.toml").write_text('[channels]\ntime = "t"\nfx = "Fx"\nfy = "Fy"\nfz = "Fz"\nbogus = 1\n')
    (tmp_path / "ts.csv").write_text("t,Fx,Fy,Fz\n0,0,0,0\n")
    before = set(tmp_path.iterdir())
    r = run_cli("campaign", "extract", "--timeseries", "ts.csv", "--channels", "map.toml", "--plan", "plan.csv", "--out", "ex.csv", cwd=tmp_path)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert r.stderr.strip().count("\n") == 0 and "map.toml: unknown parameter 'channels.bogus'" in r.stderr
    (tmp_path / "map.toml").write_text('[channels]\ntime = "t"\nfx = "Fx"\nfy = "Fy"\nfz = "Fz"\n')
    (tmp_path / "ts.csv").write_text("t,Fx,Fy,Fz\n0,0,0,0\n0.1,x,0,0\n")
    r = run_cli("campaign", "extract", "--timeseries", "ts.csv", "--channels", "map.toml", "--plan", "plan.csv", "--out", "ex.csv", cwd=tmp_path)
    assert r.returncode == 2 and "Traceback" not in r.stderr and "ts.csv, line 3, column Fx: not a number: 'x'" in r.stderr
    (tmp_path / "ts.csv").write_text("t,Fx,Fy,Fz\n0,0,0,0\n0.1,0,0,0\n")
    r = run_cli("campaign", "extract", "--timeseries", "ts.csv", "--channels", "map.toml", "--plan", "plan.csv", "--out", "ex.csv", cwd=tmp_path)
    assert r.returncode == 2 and "Traceback" not in r.stderr and "no loaded plateau" in r.stderr
    assert "condition 1 (t = 0 .. 0.1 s): no hold found" in r.stderr
    assert set(tmp_path.iterdir()) == before | {tmp_path / "ts.csv", tmp_path / "map.toml"}
    assert not (tmp_path / "ex.csv").exists()
