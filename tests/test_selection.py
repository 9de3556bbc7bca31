"""Scheme comparison (Table 2, Figure 8), design selection and verification (Figure 9, Table 4)."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from hexaload.io import read_numeric_csv, write_csv
from hexaload.model import GENE_NAMES, Design, compute_indices
from hexaload.model.vocabulary import OBJECTIVES
from hexaload.optimisation.problem import FullModelProblem, SurrogateProblem
from hexaload.optimisation.ranking import ideal_distance, ideal_nadir, rank_front
from hexaload.optimisation.schemes import load_scheme
from hexaload.optimisation.selection import improvements, select_index, validation_stats
from hexaload.paper import IMPROVEMENTS_PCT as PAPER_IMPROVEMENTS
from hexaload.paper import TABLE2 as PAPER_TABLE2
from hexaload.paper import TABLE4 as PAPER_TABLE4
from hexaload.runs.mechanism import RUN_KIND, read_run_front, run_scheme
from hexaload.runs.metadata import write_run_info
from hexaload.studies.schemes import compare_schemes, load_and_compare, table2_rows
from hexaload.studies.selection import select_design, table4_rows
from hexaload.surrogate.surrogates import SurrogateSet
from tests.test_problem import run_cli, surrogate_dir  # noqa: F401  (fixture)

BASELINE = compute_indices(Design.from_name("baseline"))
BASELINE_F = np.array([float(BASELINE.wsi_deg), float(BASELINE.gsi_kn_per_um), float(BASELINE.gli)])


# --------------------------------------------------------------------------------------------
# Pure functions on hand-made cases
# --------------------------------------------------------------------------------------------


def test_select_index_rules_by_hand():
    F = np.array(
        [
            [30.0, 1.10, 5.0],
            [26.0, 1.25, 3.0],  # highest GSI
            [36.0, 1.00, 4.0],  # highest WSI
            [27.0, 1.20, 6.0],  # highest GLI, also better than the reference in all three
            [29.0, 1.18, 5.5],  # nearest the ideal (36, 1.25, 6)
        ]
    )
    assert select_index(F, "max-gsi") == 1
    assert select_index(F, "max-wsi") == 2
    assert select_index(F, "max-gli") == 3
    assert select_index(F, "compromise") == 4
    assert select_index(F, "max-gsi-improving", reference=[26.5, 1.15, 4.5]) == 3
    with pytest.raises(ValueError, match="no front point is better than the baseline"):
        select_index(F, "max-gsi-improving", reference=[40, 2, 9])
    with pytest.raises(ValueError, match="reference"):
        select_index(F, "max-gsi-improving")
    with pytest.raises(ValueError, match="rule must be one of"):
        select_index(F, "knee-point")
    # ties on GSI: the one nearer the ideal wins
    T = np.array([[25.0, 1.2, 3.0], [30.0, 1.2, 5.0], [35.0, 1.0, 6.0]])
    assert select_index(T, "max-gsi") == 1


def test_improvements_and_table4_by_hand():
    base = np.array([20.0, 1.0, 4.0])
    sel = np.array([29.0, 1.15, 5.1])
    np.testing.assert_allclose(improvements(base, sel), [45.0, 15.0, 27.5])
    rows = table4_rows(base, sel, selected_run=[30.0, 1.2, 5.0])
    assert rows["index"] == list(OBJECTIVES)
    np.testing.assert_allclose(rows["improvement_pct"], [45.0, 15.0, 27.5])
    assert rows["paper_baseline"] == list(PAPER_TABLE4["baseline"])
    assert rows["paper_optimised"] == list(PAPER_TABLE4["paper-optimum"])
    assert rows["paper_improvement_pct"] == [45.4, 15.4, 27.1]
    # the paper's own numbers reproduce its stated improvements to its rounding
    paper = improvements(PAPER_TABLE4["baseline"], PAPER_TABLE4["paper-optimum"])
    np.testing.assert_allclose(paper, [PAPER_IMPROVEMENTS[o] for o in OBJECTIVES], atol=0.15)
    # a decrease is negative
    assert improvements([4.0, 1.0, 2.0], [3.0, 1.0, 2.0])[0] == pytest.approx(-25.0)


def test_validation_stats_by_hand():
    full = np.array([[10.0, 1.0, 2.0], [20.0, 2.0, 4.0], [30.0, 3.0, 6.0]])
    pred = full + np.array([[1.0, 0.0, 0.2], [-1.0, 0.0, 0.2], [0.0, 0.0, 0.2]])
    s = validation_stats(pred, full)
    w = s["wsi_deg"]
    assert w["bias"] == pytest.approx(0.0)
    assert w["rmse"] == pytest.approx(np.sqrt(2.0 / 3.0))
    assert w["r2"] == pytest.approx(1.0 - 2.0 / 200.0)
    assert w["mean_rel_error_pct"] == pytest.approx(100.0 * (0.1 + 0.05 + 0.0) / 3.0)
    assert s["gsi_kn_per_um"]["r2"] == pytest.approx(1.0) and s["gsi_kn_per_um"]["rmse"] == 0.0
    g = s["gli"]
    assert g["bias"] == pytest.approx(0.2)
    assert g["mean_rel_error_pct"] == pytest.approx(100.0 * (0.1 + 0.05 + 0.2 / 6.0) / 3.0)


def test_ranking_by_hand():
    F = np.array([[30.0, 1.0, 5.0], [35.0, 1.2, 6.0], [25.0, 0.8, 4.0], [32.0, 1.1, 4.5]])
    ideal, nadir = ideal_nadir([F])
    np.testing.assert_allclose(ideal, [35.0, 1.2, 6.0])  # point 1 dominates all: the union's ND set is {1}
    assert rank_front(F)[0] == 1
    ideal, nadir = np.array([35.0, 1.2, 6.0]), np.array([25.0, 0.8, 4.0])
    d = ideal_distance(F, ideal, nadir)
    np.testing.assert_allclose(d[1], 0.0)
    np.testing.assert_allclose(d[2], np.sqrt(3.0))
    np.testing.assert_array_equal(rank_front(F, ideal=ideal, nadir=nadir), np.argsort(d))
    order = rank_front(F, "crowding", ideal=ideal, nadir=nadir)
    assert sorted(order.tolist()) == [0, 1, 2, 3]
    with pytest.raises(ValueError, match="ranking must be one of"):
        rank_front(F, "hypervolume")


# --------------------------------------------------------------------------------------------
# Run folders
# --------------------------------------------------------------------------------------------


def fake_run(folder, X, F, cv, scheme="gsi"):
    """A hand-made run folder: run.json labels/extra and front.csv."""
    folder.mkdir(parents=True)
    labels = {"variables": list(GENE_NAMES), "objectives": list(OBJECTIVES), "senses": ["max"] * 3,
              "constraints": ["wsi_shortfall_deg"], "equalities": []}
    extra = {"kind": RUN_KIND, "scheme": scheme, "model": "surrogate", "wsi_min_deg": 25.0}
    write_run_info(folder, command="test", config={"labels": labels, "extra": extra}, seed=7)
    cols = {"individual": np.arange(len(X))}
    for j, g in enumerate(GENE_NAMES):
        cols[g] = X[:, j]
    for j, o in enumerate(OBJECTIVES):
        cols[o] = F[:, j]
    cols["wsi_shortfall_deg"] = 25.0 - F[:, 0]
    cols["cv"] = cv
    cols["feasible"] = [bool(c <= 0) for c in cv]
    write_csv(folder / "front.csv", cols)
    return folder


def test_selection_picks_the_max_gsi_feasible_point(tmp_path):
    X = np.array([[300, 25, 25, 0.9, 350], [796.66, 39.27, 36.31, 0.9996, 499.69], [763.71, 39.2, 15.37, 0.93, 496.24],
                  [790.91, 36.09, 25.6, 0.99, 494.8]], dtype=float)  # the last three: WSI > 25 deg (full model)
    F = np.array([[24.0, 1.40, 4.0], [28.0, 1.20, 5.0], [30.0, 1.25, 4.5], [26.0, 1.10, 6.0]])
    cv = np.array([1.0, 0.0, 0.0, 0.0])  # the highest GSI is infeasible
    run = fake_run(tmp_path / "run", X, F, cv)
    sel = select_design(run)
    assert sel.index == 1  # second feasible row: GSI 1.25
    np.testing.assert_array_equal(sel.design, X[2])
    ref = compute_indices(X[1:])
    np.testing.assert_allclose(sel.front_full[:, 1], ref.gsi_kn_per_um)
    np.testing.assert_allclose(sel.baseline_full, BASELINE_F)
    np.testing.assert_allclose(sel.improvement_pct, 100 * (sel.full_objectives - BASELINE_F) / BASELINE_F)
    assert select_design(run, rule="max-gli").index == 2
    # on full-model values, among the points feasible under the full model
    full = select_design(run, values="full")
    feas = np.flatnonzero(full.feasible_full)
    assert len(feas) == 3
    assert full.index == feas[np.argmax(full.front_full[feas, 1])]


def test_read_run_front_errors(tmp_path):
    with pytest.raises(ValueError, match="no run metadata"):
        read_run_front(tmp_path)
    X = np.array([[300, 25, 25, 0.9, 350]], dtype=float)
    run = fake_run(tmp_path / "infeasible", X, np.array([[20.0, 1.0, 3.0]]), np.array([5.0]))
    with pytest.raises(ValueError, match="no feasible point"):
        read_run_front(run)
    (run / "front.csv").unlink()
    with pytest.raises(ValueError, match="not finished"):
        read_run_front(run)


@pytest.fixture(scope="module")
def two_runs(surrogate_dir, tmp_path_factory):  # noqa: F811
    root = tmp_path_factory.mktemp("schemes")
    s = SurrogateSet.load(surrogate_dir)
    for name in ("unweighted", "gsi"):
        run_scheme(SurrogateProblem(s), load_scheme(name, surrogate_dir / "eta.json"), root / name, seed=2,
                   pop_size=30, n_gen=8, show_progress=False)
    return root


def test_compare_schemes_cli_table2_and_figure8(two_runs, tmp_path):
    proc = run_cli("compare-schemes", "--run", two_runs / "gsi", "--run", two_runs / "unweighted", "--top", "10",
                   "--out", "cmp", cwd=tmp_path)
    assert "ideal point" in proc.stdout
    out = tmp_path / "cmp"
    for name in ("table2.csv", "table2.md", "top_points.csv", "figure8.png", "comparison.json", "run.json"):
        assert (out / name).is_file(), name
    with open(out / "table2.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert [r["scheme"] for r in rows] == ["unweighted", "gsi"]  # paper order
    # recompute the top-10 means by hand
    fronts = [read_run_front(two_runs / n) for n in ("unweighted", "gsi")]
    union = np.concatenate([f.objectives for f in fronts])
    ideal, nadir = ideal_nadir([union])
    for r, f in zip(rows, fronts, strict=True):
        d = ideal_distance(f.objectives, ideal, nadir)
        top = np.argsort(d, kind="stable")[:10]
        np.testing.assert_allclose(
            [float(r["wsi_top_mean"]), float(r["gsi_top_mean"]), float(r["gli_top_mean"])], f.objectives[top].mean(axis=0)
        )
        assert float(r["paper_gsi_top50"]) == PAPER_TABLE2[f.scheme][1]
        assert int(r["n_top"]) == 10
    md = (out / "table2.md").read_text()
    assert "nearest to the ideal point" in md and "35.396" in md
    top = read_numeric_csv(out / "top_points.csv", ["rank", *GENE_NAMES, *OBJECTIVES])
    assert len(top["rank"]) == 20


def test_compare_schemes_small_fronts_and_crowding(two_runs):
    comp = load_and_compare([two_runs / "unweighted", two_runs / "gsi"], ranking="crowding")
    rows = table2_rows(comp)
    assert rows["n_top"] == rows["n_front"]  # fewer than 50 points: all of them
    np.testing.assert_allclose(comp.means[0], comp.fronts[0].objectives.mean(axis=0))
    assert "crowding" in comp.caption
    with pytest.raises(ValueError, match="at least one"):
        compare_schemes([])


def test_select_cli_writes_table4_figure9_and_front_check(two_runs, tmp_path):
    run = two_runs / "gsi"
    proc = run_cli("select", "--run", run, "--out", "sel", "--jobs", "2", cwd=tmp_path)
    assert "selected (max-gsi" in proc.stdout
    out = tmp_path / "sel"
    for name in ("selected.json", "table4.csv", "table4.md", "validation.csv", "validation_stats.csv",
                 "front_full.csv", "figure9.png", "summary.md", "run.json"):
        assert (out / name).is_file(), name
    doc = json.loads((out / "selected.json").read_text())
    front = read_run_front(run)
    i = int(np.argmax(front.objectives[:, 1]))
    assert doc["selected"]["front_index"] == i
    assert doc["selected"]["design"] == dict(zip(GENE_NAMES, front.X[i].tolist(), strict=True))
    ref = compute_indices(front.X[i])
    assert doc["selected"]["full_model"]["gsi_kn_per_um"] == pytest.approx(float(ref.gsi_kn_per_um))
    t4 = read_numeric_csv(out / "table4.csv", ["baseline", "selected", "improvement_pct"])
    np.testing.assert_allclose(t4["baseline"], BASELINE_F)
    np.testing.assert_allclose(t4["improvement_pct"], 100 * (t4["selected"] - t4["baseline"]) / t4["baseline"])
    v = doc["front_verification"]
    assert v["n_front"] == len(front.objectives)
    assert 0 <= v["n_feasible_and_nondominated_full_model"] <= v["n_feasible_full_model"] <= v["n_front"]
    ff = read_numeric_csv(out / "front_full.csv", ["wsi_deg_run", "wsi_deg_full"])
    np.testing.assert_allclose(ff["wsi_deg_run"], front.objectives[:, 0])
    val = read_numeric_csv(out / "validation.csv", ["rank", "gsi_kn_per_um_run", "gsi_kn_per_um_full"])
    assert len(val["rank"]) == min(50, len(front.objectives))
    stats = validation_stats(
        np.column_stack([read_numeric_csv(out / "validation.csv", [f"{o}_run"])[f"{o}_run"] for o in OBJECTIVES]),
        np.column_stack([read_numeric_csv(out / "validation.csv", [f"{o}_full"])[f"{o}_full"] for o in OBJECTIVES]),
    )
    assert doc["validation"]["stats"]["gli"]["rmse"] == pytest.approx(stats["gli"]["rmse"])
    bad = run_cli("select", "--run", run, "--out", "x", "--rule", "knee-point", cwd=tmp_path, check=False)
    assert bad.returncode == 2 and "rule must be one of" in bad.stderr


# --------------------------------------------------------------------------------------------
# Under the default rig: a short optimisation improves on the baseline
# --------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def full_model_run(tmp_path_factory):
    """A short direct NSGA-II on the full model (default rig): 100 x 30, seed 1, 2 workers."""
    root = tmp_path_factory.mktemp("full")
    run_scheme(FullModelProblem(jobs=2), load_scheme("unweighted"), root / "run", seed=1, pop_size=100, n_gen=30,
               show_progress=False)
    return root / "run"


@pytest.mark.slow
def test_short_full_model_run_beats_baseline_on_all_three(full_model_run):
    # The paper's max-GSI point does not beat the baseline under the calibrated rig (next test), so the
    # rule here is the highest GSI among the points better than the baseline, on full-model values.
    sel = select_design(full_model_run, rule="max-gsi-improving", values="full")
    x = compute_indices(sel.design)
    full = np.array([float(x.wsi_deg), float(x.gsi_kn_per_um), float(x.gli)])
    np.testing.assert_allclose(sel.full_objectives, full)
    assert full[0] >= 25.0
    assert np.all(full > BASELINE_F), (full, BASELINE_F)
    assert sel.beats_baseline


@pytest.mark.slow
def test_paper_max_gsi_rule_trades_gli_for_gsi(full_model_run):
    """The paper's rule does not beat the baseline under the calibrated default rig.

    The front's highest-GSI point (WSI ~25 deg, GSI ~1.23-1.27) has a GLI of ~2.3-2.6, below
    the baseline's 3.45: GSI and GLI conflict at the WSI >= 25 deg boundary (README, "What the
    study finds"). This pins the documented finding; the improving rule is tested above.
    """
    sel = select_design(full_model_run, rule="max-gsi", values="full")
    assert sel.full_objectives[1] > BASELINE_F[1]  # more stiffness than the baseline ...
    assert sel.full_objectives[2] < BASELINE_F[2]  # ... paid for in load capacity
    assert not sel.beats_baseline, (sel.full_objectives, BASELINE_F)
