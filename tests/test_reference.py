"""Reference optimisers (NSGA-III, SPEA2, MOEA/D, MOPSO) and the Table 3 study."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from pymoo.core.problem import Problem
from pymoo.indicators.hv import HV
from pymoo.optimize import minimize
from pymoo.problems import get_problem

from hexaload.optimisation.labels import ProblemLabels
from hexaload.optimisation.mopso import (
    MOPSO,
    grid_cells,
    mopso_mutation_probability,
)
from hexaload.optimisation.operators import VectorPM, VectorSBX
from hexaload.optimisation.pareto import constraint_dominates, nondominated_feasible
from hexaload.optimisation.reference import (
    REFERENCE_OPTIMISERS,
    das_dennis_directions,
    make_reference_optimiser,
    run_reference,
)
from hexaload.studies.optimisers import (
    DONE_FILE,
    METHODS,
    objective_pairs,
    run_dir_for,
    run_optimiser_study,
)
from tests.conftest import run_cli

# ---------------------------------------------------------------------------------------------
# Test problems
# ---------------------------------------------------------------------------------------------


class ConstrainedDTLZ2(Problem):
    """DTLZ2 (7 variables, 3 objectives) with the constraint f1 <= 0.5 (G = f1 - 0.5)."""

    def __init__(self):
        super().__init__(n_var=7, n_obj=3, n_ieq_constr=1, xl=0.0, xu=1.0)
        self.base = get_problem("dtlz2", n_var=7, n_obj=3)

    def _evaluate(self, x, out, *args, **kwargs):
        F = self.base.evaluate(x)
        out["F"] = F
        out["G"] = (F[:, 0] - 0.5)[:, None]


class ConstrainedZDT1(Problem):
    """ZDT1 (10 variables) with x1 >= 0.3 (so f1 >= 0.3 on the feasible front)."""

    def __init__(self):
        super().__init__(n_var=10, n_obj=2, n_ieq_constr=1, xl=0.0, xu=1.0)
        self.base = get_problem("zdt1", n_var=10)

    def _evaluate(self, x, out, *args, **kwargs):
        out["F"] = self.base.evaluate(x)
        out["G"] = (0.3 - x[:, 0])[:, None]


class ToyMechanism(Problem):
    """A cheap 5-variable, 3-objective problem named like the mechanism (maximised, WSI >= 25)."""

    objective_names = ("wsi_deg", "gsi_kn_per_um", "gli")
    objective_senses = ("max", "max", "max")
    constraint_names = ("wsi_shortfall_deg",)

    def __init__(self):
        super().__init__(n_var=5, n_obj=3, n_ieq_constr=1, xl=0.0, xu=1.0)

    def _evaluate(self, x, out, *args, **kwargs):
        wsi = 20.0 + 20.0 * x[:, 0] * (1.0 - 0.5 * x[:, 1]) - 5.0 * x[:, 4]
        gsi = 1.0 + 0.5 * x[:, 1] * (1.0 - x[:, 0]) + 0.1 * x[:, 2]
        gli = 4.0 + 2.0 * (1.0 - x[:, 0]) * (1.0 - x[:, 1]) + x[:, 3]
        values = np.column_stack([wsi, gsi, gli])
        out["F"] = -values
        out["G"] = (25.0 - wsi)[:, None]


# ---------------------------------------------------------------------------------------------
# MOPSO helpers
# ---------------------------------------------------------------------------------------------


def test_constraint_domination_rules():
    F = np.array([[0.0, 0.0]])
    worse = np.array([[1.0, 1.0]])
    # feasible beats infeasible whatever the objectives
    assert constraint_dominates(worse, [0.0], F, [0.1])[0]
    assert not constraint_dominates(F, [0.1], worse, [0.0])[0]
    # two infeasible: smaller violation wins
    assert constraint_dominates(worse, [0.1], F, [0.2])[0]
    # two feasible: Pareto dominance (not when equal or incomparable)
    assert constraint_dominates(F, [0.0], worse, [0.0])[0]
    assert not constraint_dominates(F, [0.0], F, [0.0])[0]
    assert not constraint_dominates(np.array([[0.0, 1.0]]), [0.0], np.array([[1.0, 0.0]]), [0.0])[0]


def test_nondominated_by_constraint_domination():
    F = np.array([[0.0, 1.0], [1.0, 0.0], [1.0, 1.0], [-1.0, -1.0], [0.0, 1.0]])
    CV = np.array([0.0, 0.0, 0.0, 0.5, 0.0])
    # the infeasible (-1, -1) does not count; the duplicate (0, 1) is kept once
    assert nondominated_feasible(F, CV, unique=True).tolist() == [0, 1]
    assert nondominated_feasible(F, np.array([0.3, 0.2, 0.4, 0.5, 0.9]), unique=True).tolist() == [1]


def test_grid_cells_and_mutation_schedule():
    F = np.array([[0.0, 0.0], [1.0, 1.0], [0.0, 1.0], [0.01, 0.0]])
    cells = grid_cells(F, 3)  # width 0.5, start -0.25: 0 -> cell 0, 1 -> cell 2
    assert cells.tolist() == [0, 8, 2, 0]
    assert mopso_mutation_probability(0, 100, 0.5) == 1.0
    assert mopso_mutation_probability(25, 100, 0.5) == pytest.approx(0.5**1.5)
    assert mopso_mutation_probability(50, 100, 0.5) == 0.0
    assert mopso_mutation_probability(10, 100, 0.0) == 0.0


def test_mopso_truncation_prefers_sparse_hypercubes():
    alg = MOPSO(pop_size=4, archive_size=4, n_div=5)
    alg.random_state = np.random.default_rng(0)
    # a tight cluster of 5 near (0, 1) and 3 isolated points
    cluster = np.column_stack([np.linspace(0.0, 0.01, 5), np.linspace(1.0, 0.99, 5)])
    lone = np.array([[0.5, 0.5], [0.8, 0.2], [1.0, 0.0]])
    F = np.vstack([cluster, lone])
    kept = alg._truncate(F, 4)
    assert len(kept) == 4
    assert set(range(5, 8)) <= set(kept.tolist())  # all isolated points survive
    assert len(set(kept.tolist()) & set(range(5))) == 1


def test_mopso_grid_divisions_follow_the_number_of_objectives():
    from hexaload.optimisation.mopso import default_divisions

    assert default_divisions(2) == 30 and default_divisions(3) == 7
    alg = MOPSO(pop_size=10)
    alg.setup(ConstrainedDTLZ2(), termination=("n_gen", 3), seed=0)
    assert alg.n_div == 7
    assert make_reference_optimiser("mopso", 7, 3, pop_size=10)[1]["n_div"] == 7


def test_mopso_rejects_bad_settings():
    with pytest.raises(ValueError, match="mutation_rate"):
        MOPSO(mutation_rate=1.5)
    with pytest.raises(ValueError, match="pop_size"):
        MOPSO(pop_size=0)


# ---------------------------------------------------------------------------------------------
# MOPSO runs
# ---------------------------------------------------------------------------------------------


def test_mopso_reaches_the_zdt1_front():
    """HV of the repository >= 0.6 of the true front's (reference point 1.1) after 100 x 50.

    Justification: with the same 5000 evaluations pymoo's NSGA-II reaches ~0.985 of the true
    HV on this 10-variable ZDT1 and MOPSO 0.91-0.96 over seeds 0-4 (a random population ~0); a
    broken velocity, leader or archive rule drops it far below 0.6 (e.g. w = 0, or no leaders).
    MOPSO is slower on the 30-variable ZDT1 (about 0.3 at this budget), a known weakness of the
    original algorithm, so the smaller instance is used.
    """
    p = get_problem("zdt1", n_var=10)
    hv = HV(ref_point=np.array([1.1, 1.1]))
    true = hv(p.pareto_front())
    for seed in (0, 1):
        res = minimize(p, MOPSO(pop_size=100), ("n_gen", 50), seed=seed)
        assert res.algorithm.evaluator.n_eval == 100 * 50
        assert len(res.F) <= 100  # the repository capacity
        assert hv(res.F) / true >= 0.6


def test_mopso_respects_bounds_and_constraints():
    p = ConstrainedZDT1()
    seen = []

    def watch(algorithm):
        X = algorithm.pop.get("X")
        seen.append((X.min(), X.max()))
        assert np.all(X >= p.xl) and np.all(X <= p.xu)
        assert np.all(np.abs(algorithm.V) <= algorithm.vmax + 1e-12)

    res = minimize(p, MOPSO(pop_size=50), ("n_gen", 40), seed=3, callback=watch)
    assert len(seen) == 40
    assert np.all(res.CV <= 0)
    assert np.all(res.X[:, 0] >= 0.3) and np.all(res.F[:, 0] >= 0.3 - 1e-12)
    # the optimum of x2..x10 is the lower bound: particles reach it without leaving the box
    assert res.X[:, 1:].min() >= 0.0


def test_mopso_is_reproducible_per_seed():
    p = ConstrainedDTLZ2()
    a = minimize(p, MOPSO(pop_size=20), ("n_gen", 10), seed=5)
    b = minimize(p, MOPSO(pop_size=20), ("n_gen", 10), seed=5)
    c = minimize(p, MOPSO(pop_size=20), ("n_gen", 10), seed=6)
    np.testing.assert_array_equal(a.X, b.X)
    assert a.X.shape != c.X.shape or not np.array_equal(a.X, c.X)


def test_mopso_needs_an_iteration_count():
    from pymoo.termination.default import DefaultMultiObjectiveTermination

    with pytest.raises(ValueError, match="iterations"):
        MOPSO(pop_size=10).setup(ConstrainedDTLZ2(), termination=DefaultMultiObjectiveTermination(), seed=0)


# ---------------------------------------------------------------------------------------------
# Reference optimisers
# ---------------------------------------------------------------------------------------------


def test_das_dennis_directions_fit_the_population():
    assert das_dennis_directions(3, 200)[0].shape == (190, 3) and das_dennis_directions(3, 200)[1] == 18
    assert das_dennis_directions(3, 100)[0].shape == (91, 3)
    assert das_dennis_directions(2, 10)[0].shape == (10, 2)


def test_reference_optimisers_use_the_nsga2_operators():
    for name in ("nsga3", "spea2", "moead"):
        alg, settings = make_reference_optimiser(name, 5, 3, pop_size=100)
        cx, mut = alg.mating.crossover, alg.mating.mutation
        assert isinstance(cx, VectorSBX) and isinstance(mut, VectorPM)
        assert np.all(cx.check(5)["eta"] == 20.0)
        assert float(cx.prob.value if hasattr(cx.prob, "value") else cx.prob) == 0.9
        np.testing.assert_array_equal(mut.check(5)["prob_var"], np.full(5, 0.2))
        assert settings["eta_c"] == 20.0 and settings["prob_crossover"] == 0.9
    alg, settings = make_reference_optimiser("nsga3", 5, 3, pop_size=200)
    assert settings["n_ref_dirs"] == 190 and settings["pop_size"] == 200
    alg, settings = make_reference_optimiser("moead", 5, 3, pop_size=200)
    assert settings["pop_size"] == 190 and settings["n_neighbors"] == 20
    with pytest.raises(ValueError, match="optimiser must be one of"):
        make_reference_optimiser("nsga4", 5, 3)


@pytest.mark.parametrize("name", REFERENCE_OPTIMISERS)
def test_each_reference_optimiser_returns_feasible_points(name):
    p = ConstrainedDTLZ2()
    run = run_reference(p, name, seed=2, pop_size=24, n_gen=12)
    assert run.n_eval == 24 * 12  # the NSGA-II budget, MOEA/D included
    assert run.feasible and len(run.front_F) >= 3
    assert np.all(run.front_CV <= 0) and np.all(run.front_F[:, 0] <= 0.5 + 1e-12)
    assert np.all(run.front_X >= 0.0) and np.all(run.front_X <= 1.0)
    # the front is non-dominated
    F = run.front_F
    dom = np.all(F[None, :, :] <= F[:, None, :], axis=2) & np.any(F[None, :, :] < F[:, None, :], axis=2)
    assert not dom.any()
    assert run.history[-1]["n_eval"] == run.n_eval
    again = run_reference(p, name, seed=2, pop_size=24, n_gen=12)
    np.testing.assert_array_equal(run.front_F, again.front_F)


def test_constrained_moead_starts_infeasible_and_reaches_feasibility():
    class Narrow(ConstrainedDTLZ2):
        def _evaluate(self, x, out, *args, **kwargs):
            super()._evaluate(x, out)
            out["G"] = np.column_stack([out["G"][:, 0], np.abs(x[:, 3] - 0.5) - 0.02])

        def __init__(self):
            super().__init__()
            self.n_ieq_constr = 2

    p = Narrow()
    run = run_reference(p, "moead", seed=0, pop_size=30, n_gen=30)
    assert run.history[0]["n_feasible"] < 5
    assert run.feasible and np.all(np.abs(run.front_X[:, 3] - 0.5) <= 0.02 + 1e-12)


# ---------------------------------------------------------------------------------------------
# The Table 3 study
# ---------------------------------------------------------------------------------------------

ETA = {"unweighted": 20.0, "gsi": [1.0, 5.0, 6.0, 3.0, 4.0], "wsi": [4.0, 3.0, 3.0, 2.0, 7.0],
       "gli": [8.0, 2.0, 1.0, 3.0, 5.0]}


def test_objective_pairs_of_the_mechanism():
    lab = ProblemLabels(("a",) * 0 + tuple(f"x{i}" for i in range(5)), ("wsi_deg", "gsi_kn_per_um", "gli"),
                        ("max",) * 3)
    assert objective_pairs(lab) == [(2, 0), (2, 1), (0, 1)]


def test_study_writes_table3_and_figure_and_resumes(tmp_path):
    p = ToyMechanism()
    out = tmp_path / "study"
    made = []
    study = run_optimiser_study(p, out, eta=ETA, seeds=(0, 1), pop_size=16, n_gen=5, show_progress=False,
                                on_run=lambda m, s, r: made.append((m, s)))
    assert len(made) == len(METHODS) * 2 and study.skipped == []
    for name in ("table3.csv", "table3.md", "indicators.csv", "reference_front.csv", "study.json", "figure_a1.png"):
        assert (out / name).is_file(), name
    md = (out / "table3.md").read_text()
    assert "MOEA/D" in md and "0.7396" in md  # ours beside the paper's
    for row in study.table:
        assert row["n_runs"] == 2 and 0.0 < row["hv_mean"] <= 1.1**3
    # every reference point is on some run's front, so the best GD is 0 and HV ratios <= 1
    assert min(r["gd"] for r in study.runs) == 0.0
    assert max(r["hv_ratio"] for r in study.runs) <= 1.0 + 1e-12
    assert all(r["n_eval"] == 16 * 5 for r in study.runs)
    info = json.loads((out / "study.json").read_text())
    assert info["config"]["normalisation"]["ideal_natural"][0] >= 25.0  # a feasible WSI

    # second call: nothing is redone, the results are the same
    stamp = {m: (run_dir_for(out, m, 0) / DONE_FILE).stat().st_mtime_ns for m in METHODS}
    again = run_optimiser_study(p, out, eta=ETA, seeds=(0, 1), pop_size=16, n_gen=5, show_progress=False,
                                on_run=lambda m, s, r: pytest.fail(f"{m} seed {s} was redone"))
    assert again.ran == [] and len(again.skipped) == len(METHODS) * 2
    assert stamp == {m: (run_dir_for(out, m, 0) / DONE_FILE).stat().st_mtime_ns for m in METHODS}
    assert again.table == study.table

    # an unfinished run (no done.json) is made again, alone
    (run_dir_for(out, "mopso", 1) / DONE_FILE).unlink()
    third = run_optimiser_study(p, out, eta=ETA, seeds=(0, 1), pop_size=16, n_gen=5, show_progress=False)
    assert third.ran == [("mopso", 1)]
    strip = [{k: v for k, v in r.items() if k != "seconds_mean"} for r in study.table]
    assert [{k: v for k, v in r.items() if k != "seconds_mean"} for r in third.table] == strip  # same seed, same run

    # other settings in the same folder are refused
    with pytest.raises(ValueError, match="other settings"):
        run_optimiser_study(p, out, eta=ETA, seeds=(0,), pop_size=16, n_gen=6, show_progress=False)


def test_study_argument_errors(tmp_path):
    p = ToyMechanism()
    with pytest.raises(ValueError, match="methods must be among"):
        run_optimiser_study(p, tmp_path, eta=ETA, methods=("nsga2-gsi", "cmaes"), show_progress=False)
    with pytest.raises(ValueError, match="needs the η vector"):
        run_optimiser_study(p, tmp_path, eta={"unweighted": 20.0}, methods=("nsga2-gsi",), show_progress=False)
    with pytest.raises(ValueError, match="distinct"):
        run_optimiser_study(p, tmp_path, eta=ETA, seeds=(1, 1), show_progress=False)


# ---------------------------------------------------------------------------------------------
# CLI (subprocess) on a small surrogate
# ---------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def surrogate_dir(small_surrogate_dir) -> Path:
    """The shared small surrogate folder (tests/conftest.py)."""
    return small_surrogate_dir


def test_cli_compare_optimizers_tiny(tmp_path, surrogate_dir):
    out = tmp_path / "co"
    r = run_cli("compare-optimizers", "--models", str(surrogate_dir), "--seeds", "1", "--pop", "12", "--gen", "3",
             "--out", str(out), "-q", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "Table 3" in r.stdout and "GSI-based NSGA-II" in r.stdout
    for name in ("table3.csv", "table3.md", "figure_a1.png", "indicators.csv"):
        assert (out / name).is_file()
    assert len(list((out / "runs").glob(f"*/seed_0/{DONE_FILE}"))) == len(METHODS)
    # the NSGA-II folders are those of `hexaload optimize` (compare-schemes / select read them)
    from hexaload.studies.schemes import read_run_front

    front = read_run_front(run_dir_for(out, "nsga2-gsi", 0))
    assert front.scheme == "gsi" and front.model == "surrogate" and len(front.objectives) >= 1
    r2 = run_cli("compare-optimizers", "--models", str(surrogate_dir), "--seeds", "1", "--pop", "12", "--gen", "3",
              "--out", str(out), "-q", cwd=tmp_path)
    assert r2.returncode == 0 and "0 runs made, 8 found finished" in r2.stderr


def test_cli_compare_optimizers_errors(tmp_path, surrogate_dir):
    r = run_cli("compare-optimizers", "--eta", str(surrogate_dir / "eta.json"), "--out", str(tmp_path / "x"), "-q",
             cwd=tmp_path)
    assert r.returncode == 2 and "needs --models" in r.stderr
    r = run_cli("compare-optimizers", "--models", str(surrogate_dir), "--methods", "nsga3,foo", "--out",
             str(tmp_path / "y"), "-q", cwd=tmp_path)
    assert r.returncode == 2 and "error: methods must be among" in r.stderr
