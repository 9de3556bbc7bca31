"""The stiffness study (issue 19 item 4, :mod:`hexaload.studies.stiffness`): rank correlation and
selection against hand computations, the realistic stiffness on a given cap against the kernel's
index, the ``stiffness`` stage of ``reproduce`` and the ``hexaload stiffness`` command."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np
import pytest

from hexaload.model import Design, Rig, compute_indices
from hexaload.runs.mechanism import RunFront
from hexaload.studies.stiffness import (
    REALISTIC_LEG,
    SENSITIVITY_VARIANTS,
    pick_highest,
    rank_correlation,
    realistic_rig,
    stiffness_on_cap,
    stiffness_study,
)
from tests.conftest import run_cli

AXIAL = "min_axial_stiffness_kn_per_um"


def strict_json(path: Path):
    """The file's JSON; NaN or Infinity (not JSON) fail."""

    def refuse(name):
        raise AssertionError(f"{path}: non-standard JSON constant {name}")

    return json.loads(path.read_text(encoding="utf-8"), parse_constant=refuse)


def hand_spearman(a, b) -> float:
    """1 - 6 sum d^2 / (n (n^2 - 1)) from the ranks (distinct values only)."""
    a, b = list(a), list(b)
    assert len(set(a)) == len(a) and len(set(b)) == len(b)
    rank = lambda v: {x: r for r, x in enumerate(sorted(v), start=1)}  # noqa: E731
    ra, rb = rank(a), rank(b)
    d2 = sum((ra[x] - rb[y]) ** 2 for x, y in zip(a, b, strict=True))
    n = len(a)
    return 1.0 - 6.0 * d2 / (n * (n * n - 1))


# ---------------------------------------------------------------------------------------------
# the pieces, by hand


def test_rank_correlation_by_hand():
    # ranks (2, 4, 1, 3) and (1, 3, 4, 2): d = (1, 1, -3, 1), sum d^2 = 12, rho = 1 - 72/60
    r = rank_correlation([1.0, 1.2, 0.9, 1.1], [0.10, 0.12, 0.15, 0.11])
    assert r["rho"] == pytest.approx(-0.2, abs=1e-15) and r["n"] == 4
    # a pair with a NaN is left out; the rest is the same four pairs
    r = rank_correlation([1.0, 1.2, np.nan, 0.9, 1.1, 2.0], [0.10, 0.12, 0.3, 0.15, 0.11, np.nan])
    assert r["rho"] == pytest.approx(-0.2, abs=1e-15) and r["n"] == 4
    # ties get average ranks (1, 2.5, 2.5, 4) against (1, 2, 3, 4): Pearson of the ranks = 4.5 / sqrt(4.5 * 5)
    assert rank_correlation([1, 2, 2, 3], [1, 2, 3, 4])["rho"] == pytest.approx(3 / math.sqrt(10), rel=1e-14)
    # too few pairs, or a constant side: undefined
    assert math.isnan(rank_correlation([1.0, 2.0], [2.0, 1.0])["rho"])
    assert math.isnan(rank_correlation([1.0, 1.0, 1.0], [1.0, 2.0, 3.0])["rho"])
    with pytest.raises(ValueError, match="same length"):
        rank_correlation([1.0, 2.0, 3.0], [1.0, 2.0])


def test_pick_highest_among_candidates():
    v = [0.3, np.nan, 0.5, 0.5, 0.9]
    assert pick_highest(v, [True, True, True, True, False]) == 2  # 0.9 is no candidate; the first of the 0.5
    assert pick_highest(v, [False, True, False, False, False]) is None  # only a NaN left
    assert pick_highest(v, [True] * 5) == 4


def test_realistic_rig_is_the_stated_leg_over_the_given_rig():
    base = Rig(base_radius=550.0)
    rig = realistic_rig(base)
    assert rig.base_radius == 550.0 and rig.leg_model == "hydraulic"
    assert {k: getattr(rig, k) for k in REALISTIC_LEG} == REALISTIC_LEG
    assert REALISTIC_LEG["dead_volume"] == 5e5  # 0.5 l per chamber, in mm³


# ---------------------------------------------------------------------------------------------
# the realistic stiffness on a given cap


#: Designs whose Ø160 barrels do not collide inside the cap (theta_base well above 15 deg).
CLEAR = np.array([
    [300.0, 25.0, 25.0, 0.9, 350.0],
    [300.0, 26.34, 27.22, 0.84, 378.15],
    [705.9, 32.6, 29.5, 0.81, 493.7],
    [450.0, 30.0, 35.0, 0.7, 450.0],
])  # fmt: skip


def test_stiffness_on_its_own_cap_is_the_kernels_index():
    for rig in (Rig(), realistic_rig()):
        ref = compute_indices(CLEAR, rig)
        got = stiffness_on_cap(CLEAR, rig, ref.wsi_deg)
        np.testing.assert_allclose(got["gsi_kn_per_um"], ref.gsi_kn_per_um, rtol=1e-12)
        np.testing.assert_allclose(got[AXIAL], ref.min_axial_stiffness_kn_per_um, rtol=1e-12)


def test_stiffness_on_cap_for_several_rigs_at_once_and_without_a_cap():
    rigs = [realistic_rig(), realistic_rig().with_values({"dead_volume": 2e6}), Rig()]
    wsi = np.array([20.0, 0.0, np.nan, 24.0])
    together = stiffness_on_cap(CLEAR, rigs, wsi)
    for rig, got in zip(rigs, together, strict=True):
        alone = stiffness_on_cap(CLEAR, rig, wsi)
        np.testing.assert_array_equal(got[AXIAL], alone[AXIAL])
        assert np.isnan(got[AXIAL][1:3]).all() and np.isfinite(got[AXIAL][[0, 3]]).all()
    # more dead oil, a softer column: less stiff everywhere
    assert (together[1][AXIAL][[0, 3]] < together[0][AXIAL][[0, 3]]).all()
    with pytest.raises(ValueError, match="base_radius"):
        stiffness_on_cap(CLEAR, [Rig(), Rig(base_radius=500.0)], wsi)
    with pytest.raises(ValueError, match="one value per design"):
        stiffness_on_cap(CLEAR, Rig(), [20.0])


# ---------------------------------------------------------------------------------------------
# the study on a small synthetic front


#: Five designs; the last one's base joints of a pair are 15 deg apart (a 157 mm chord at R = 600),
#: so two Ø160 barrels collide at home on the realistic rig.
SYNTHETIC = np.vstack([CLEAR, [[616.4, 40.0, 15.0, 0.74, 470.0]]])
#: The run's (surrogate) GSI of the synthetic front: the paper's rule picks the design of 1.30.
RUN_GSI = np.array([1.10, 1.30, 1.00, 1.20, 1.25])


def synthetic_front() -> RunFront:
    objectives = np.column_stack([np.full(5, 30.0), RUN_GSI, np.full(5, 3.0)])
    return RunFront(run_dir=Path("synthetic"), scheme="gsi", label="GSI-based", model="surrogate", seed=None,
                    X=SYNTHETIC, objectives=objectives, individual=np.arange(10, 15), info={})  # fmt: skip


@pytest.fixture(scope="module")
def synthetic_study():
    return stiffness_study(synthetic_front(), wsi_min=15.0)


def test_synthetic_front_indices_are_the_models(synthetic_study):
    res = synthetic_study
    paper, real = compute_indices(SYNTHETIC, Rig()), compute_indices(SYNTHETIC, realistic_rig())
    for key in ("wsi_deg", "gsi_kn_per_um", AXIAL):
        np.testing.assert_array_equal(res.paper[key], getattr(paper, key))
        np.testing.assert_array_equal(res.real[key], getattr(real, key))
    # the fifth design has no collision-free home pose on the realistic rig, the others are clear
    assert res.real["wsi_deg"][4] == 0 and res.real["wsi_limit"][4] == "leg_interference"
    assert res.paper["wsi_deg"][4] > 15
    np.testing.assert_array_equal(res.real["wsi_deg"][:4], res.paper["wsi_deg"][:4])
    # on the paper's workspace the fifth design still has a realistic stiffness; the others equal the index
    assert np.isfinite(res.cap[AXIAL][4])
    np.testing.assert_allclose(res.cap[AXIAL][:4], res.real[AXIAL][:4], rtol=1e-12)


def test_synthetic_front_rank_correlation_and_selection_by_hand(synthetic_study):
    res = synthetic_study
    gsi, cap = res.paper["gsi_kn_per_um"], res.cap[AXIAL]
    first = res.correlations[0]
    assert (first["a"], first["b"]) == ("paper_gsi", "cap_axial")
    assert first["all"]["n"] == 5
    assert first["all"]["rho"] == pytest.approx(hand_spearman(gsi, cap), abs=1e-12)
    feas = res.paper["wsi_deg"] >= 15.0
    assert first["feasible"]["n"] == int(feas.sum())
    assert first["feasible"]["rho"] == pytest.approx(hand_spearman(gsi[feas], cap[feas]), abs=1e-12)
    last = res.correlations[-1]  # against the realistic rig's index: the interfering design drops out
    assert last["b"] == "real_axial" and last["all"]["n"] == 4
    assert last["all"]["rho"] == pytest.approx(hand_spearman(gsi[:4], res.real[AXIAL][:4]), abs=1e-12)

    sel = res.selection
    assert sel["paper_rule"]["index"] == 1 and sel["paper_rule"]["individual"] == 11  # run GSI 1.30
    best = max((i for i in range(5) if feas[i]), key=lambda i: cap[i])
    assert sel["realistic_rule"]["index"] == best
    real_feas = res.real["wsi_deg"] >= 15.0
    best_real = max((i for i in range(5) if real_feas[i]), key=lambda i: res.real[AXIAL][i])
    assert sel["realistic_rule_real_rig"]["index"] == best_real
    assert sel["realistic_rule_changes_from_paper_rule"] == (best != 1)
    assert sel["realistic_rule_gain_over_paper_rule_pct"] == pytest.approx(100 * (cap[best] / cap[1] - 1), rel=1e-12)
    assert sel["paper_rule"]["cap_axial_rank"] == 1 + int(np.sum(cap > cap[1]))


def test_synthetic_front_x_init_and_x_opt_against_their_gsi(synthetic_study):
    d = synthetic_study.designs
    for label, name in (("x_init", "baseline"), ("x_opt", "paper-optimum")):
        x = Design.from_name(name)
        paper, real = compute_indices(x, Rig()), compute_indices(x, realistic_rig())
        rec = d[label]
        assert rec["paper_gsi"] == float(paper.gsi_kn_per_um)
        assert rec["cap_axial"] == pytest.approx(float(real.min_axial_stiffness_kn_per_um), rel=1e-12)
        assert rec["cap_axial_vs_paper_gsi_pct"] == pytest.approx(
            100 * (float(real.min_axial_stiffness_kn_per_um) / float(paper.gsi_kn_per_um) - 1), rel=1e-10)
    imp = d["x_opt_over_x_init_pct"]
    assert imp["paper_gsi"] == pytest.approx(100 * (d["x_opt"]["paper_gsi"] / d["x_init"]["paper_gsi"] - 1), rel=1e-12)


def test_synthetic_front_variants(synthetic_study):
    rows = {v["name"]: v for v in synthetic_study.variants}
    assert list(rows) == [name for name, _, _ in SENSITIVITY_VARIANTS]
    stated = rows["stated"]
    assert stated["rho_all"] == synthetic_study.correlations[0]["all"]
    cap = synthetic_study.cap[AXIAL]
    # rigid joints are stiffer, more dead oil softer: the median ratio to GSI moves accordingly
    assert rows["rigid_joints"]["median_axial_over_gsi"] > stated["median_axial_over_gsi"]
    assert rows["large_dead_volume"]["median_axial_over_gsi"] < stated["median_axial_over_gsi"]
    assert stated["pick_axial_kn_per_um"] == cap[synthetic_study.selection["realistic_rule"]["index"]]


def test_summary_is_strict_json(synthetic_study, tmp_path):
    from hexaload.studies.stiffness import write_stiffness

    md = write_stiffness(synthetic_study, tmp_path / "out", config={"test": True})
    doc = strict_json(tmp_path / "out" / "summary.json")
    assert doc["n_front"] == 5 and doc["n_no_home_pose_real"] == 1
    assert doc["designs"]["realistic_rule_real_rig"]["design"] == SYNTHETIC[synthetic_study.selection["realistic_rule_real_rig"]["index"]].tolist()
    assert "Spearman" in md and (tmp_path / "out" / "summary.md").read_text(encoding="utf-8") == md
    with open(tmp_path / "out" / "front.csv", encoding="utf-8", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert [int(r["individual"]) for r in rows] == list(range(10, 15))
    assert rows[4]["real_min_axial_stiffness_kn_per_um"] == "nan" and rows[4]["real_wsi_limit"] == "leg_interference"


# ---------------------------------------------------------------------------------------------
# the stage of reproduce and the command


@pytest.mark.slow
def test_reproduce_stage_writes_strict_json_and_joins_the_report(quick_study):
    d = quick_study / "14_stiffness"
    for name in ("front.csv", "summary.json", "summary.md", "run.json"):
        assert (d / name).stat().st_size > 0, name
    doc = strict_json(d / "summary.json")
    info = strict_json(d / "run.json")
    assert info["command"] == "reproduce stiffness"
    with open(quick_study / "06_optimisation" / "gsi" / "front.csv", encoding="utf-8", newline="") as fh:
        feasible = [r for r in csv.DictReader(fh) if r["feasible"] == "true"]
    assert doc["n_front"] == len(feasible)
    status = strict_json(quick_study / "stages.json")
    assert status["stages"]["stiffness"]["done"]
    assert "How much the stiffness model matters" in (quick_study / "report.md").read_text(encoding="utf-8")
    assert "How much the stiffness model matters" in (quick_study / "report.html").read_text(encoding="utf-8")


def test_cli_stiffness_on_a_small_run(tmp_path):
    run = tmp_path / "run"
    proc = run_cli("optimize", "--scheme", "unweighted", "--model", "full", "--pop", 8, "--gen", 2, "--seed", 1,
                   "--out", run, "-q", cwd=tmp_path)  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    out = tmp_path / "stiff"
    proc = run_cli("stiffness", "--run", run, "--out", out, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert "Spearman" in proc.stdout and "Traceback" not in proc.stderr
    doc = strict_json(out / "summary.json")
    with open(run / "front.csv", encoding="utf-8", newline="") as fh:
        assert doc["n_front"] == sum(r["feasible"] == "true" for r in csv.DictReader(fh))
    assert strict_json(out / "run.json")["command"] == "stiffness"
    # a realistic rig of the user's: its leg is used as given
    rig = tmp_path / "rig.toml"
    rig.write_text('[rig]\nleg_model = "hydraulic"\nbarrel_diameter = 140.0\nbore_diameter = 90.0\nrod_diameter = 60.0\n',
                   encoding="utf-8")  # fmt: skip
    proc = run_cli("stiffness", "--run", run, "--out", tmp_path / "own", "--rig", rig, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert strict_json(tmp_path / "own" / "summary.json")["realistic_leg"]["bore_diameter"] == 90.0


def test_cli_stiffness_bad_input_exits_2(tmp_path):
    empty = tmp_path / "empty"
    empty.mkdir()
    proc = run_cli("stiffness", "--run", empty, "--out", tmp_path / "out", cwd=tmp_path)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert "run.json" in proc.stderr
    rig = tmp_path / "rig.toml"
    rig.write_text('[rig]\nleg_model = "hydraulic"\nbarrel_diameter = 100.0\nbore_diameter = 100.0\nrod_diameter = 70.0\n',
                   encoding="utf-8")  # fmt: skip
    proc = run_cli("stiffness", "--run", empty, "--out", tmp_path / "out2", "--rig", rig, cwd=tmp_path)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert "bore" in proc.stderr and "100" in proc.stderr
