"""Single-objective study (Figure 7): SA-SBX and Dynamic-PM rules, the GA, the study and its CLI."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from pymoo.core.problem import Problem

import hexaload.optimisation.ga as so
from hexaload.optimisation.ga import (
    SA_SBX_ALPHA,
    VARIANTS,
    SingleObjectiveProblem,
    dynamic_pm_eta,
    objective_index,
    run_ga,
    sa_sbx_update,
    sbx_per_entry,
)
from hexaload.optimisation.labels import problem_labels
from hexaload.optimisation.operators import sbx
from hexaload.studies.single_objective import run_single_objective_study
from tests.conftest import run_cli

# ---------------------------------------------------------------------------------------------
# SA-SBX update rule
# ---------------------------------------------------------------------------------------------


def _u_expanding(beta, eta):
    return 1.0 - 0.5 * beta ** (-(eta + 1.0))


def _u_contracting(beta, eta):
    return 0.5 * beta ** (eta + 1.0)


def test_sa_sbx_expanding_child_better_lowers_eta_by_the_formula():
    eta, beta, a = 20.0, 1.2, SA_SBX_ALPHA
    new = sa_sbx_update([[eta]], [[beta]], [True], [False])[0, 0]
    expected = -1.0 + (eta + 1.0) * math.log(beta) / math.log(1.0 + a * (beta - 1.0))
    assert new == pytest.approx(expected) and new == pytest.approx(13.5932705448, rel=1e-9)
    # the same uniform number u would give the extended spread 1 + a(beta - 1) with the new eta
    assert _u_expanding(1.0 + a * (beta - 1.0), new) == pytest.approx(_u_expanding(beta, eta), rel=1e-12)


def test_sa_sbx_expanding_child_worse_raises_eta():
    eta, beta, a = 20.0, 1.2, SA_SBX_ALPHA
    new = sa_sbx_update([[eta]], [[beta]], [False], [True])[0, 0]
    assert new > eta
    assert _u_expanding(1.0 + (beta - 1.0) / a, new) == pytest.approx(_u_expanding(beta, eta), rel=1e-12)


def test_sa_sbx_contracting_rules():
    eta, beta, a = 10.0, 0.8, SA_SBX_ALPHA
    better = sa_sbx_update([[eta]], [[beta]], [True], [False])[0, 0]
    worse = sa_sbx_update([[eta]], [[beta]], [False], [True])[0, 0]
    assert better == pytest.approx((eta + 1.0) / a - 1.0)
    assert worse == pytest.approx(a * (eta + 1.0) - 1.0)
    # u preserved: beta^a with the lowered index, beta^(1/a) with the raised one
    assert _u_contracting(beta**a, better) == pytest.approx(_u_contracting(beta, eta), rel=1e-12)
    assert _u_contracting(beta ** (1 / a), worse) == pytest.approx(_u_contracting(beta, eta), rel=1e-12)


def test_sa_sbx_leaves_eta_alone_otherwise_and_clips():
    eta = np.array([[20.0, 20.0, 20.0, 20.0]])
    beta = np.array([[np.nan, 1.0, 1.3, 0.7]])
    # neither better nor worse than both parents: unchanged
    np.testing.assert_array_equal(sa_sbx_update(eta, beta, [False], [False]), eta)
    out = sa_sbx_update(eta, beta, [True], [False])
    assert out[0, 0] == 20.0 and out[0, 1] == 20.0  # not crossed, no spread
    assert out[0, 2] < 20.0 and out[0, 3] < 20.0
    # repeated worse children raise eta geometrically up to the bound; better ones to 0
    e = np.array([[20.0]])
    for _ in range(20):
        e = sa_sbx_update(e, [[0.7]], [False], [True])
    assert e[0, 0] == so.SA_SBX_ETA_BOUNDS[1]
    for _ in range(20):
        e = sa_sbx_update(e, [[0.7]], [True], [False])
    assert e[0, 0] == so.SA_SBX_ETA_BOUNDS[0]
    with pytest.raises(ValueError, match="alpha"):
        sa_sbx_update(eta, beta, [True], [False], alpha=1.0)


def test_sbx_per_entry_equals_sbx_for_equal_rows_and_reports_spread():
    rng = np.random.default_rng(1)
    xl, xu = np.zeros(5), np.array([1.0, 2.0, 3.0, 4.0, 5.0])
    a = xl + rng.random((30, 5)) * (xu - xl)
    b = xl + rng.random((30, 5)) * (xu - xl)
    eta_vec = np.array([1.0, 5.0, 20.0, 2.0, 0.5])
    ca, cb = sbx(a, b, xl, xu, eta_vec, rng=np.random.default_rng(7))
    da, db, ba, bb = sbx_per_entry(a, b, xl, xu, np.tile(eta_vec, (30, 1)), np.random.default_rng(7))
    np.testing.assert_array_equal(ca, da)
    np.testing.assert_array_equal(cb, db)
    crossed = np.isfinite(ba)
    assert crossed.any() and np.array_equal(crossed, np.isfinite(bb))
    # where a child is not clipped, beta = |2c - (a + b)| / |a - b|
    i, j = np.argwhere(crossed)[0]
    assert ba[i, j] == pytest.approx(abs(2 * da[i, j] - a[i, j] - b[i, j]) / abs(a[i, j] - b[i, j]))
    # uncrossed variables are copied
    np.testing.assert_array_equal(da[~crossed], a[~crossed])


# ---------------------------------------------------------------------------------------------
# Dynamic-PM
# ---------------------------------------------------------------------------------------------


def test_dynamic_pm_eta_rule():
    assert dynamic_pm_eta(1) == 101.0 and dynamic_pm_eta(50) == 150.0
    assert dynamic_pm_eta(3, eta0=20.0) == 23.0


class Sphere(Problem):
    """Maximise 10 - |x - 0.3|^2 on [0, 1]^4 (declared as "max")."""

    objective_senses = ("max",)

    def __init__(self):
        super().__init__(n_var=4, n_obj=1, xl=0.0, xu=1.0)

    def _evaluate(self, x, out, *args, **kwargs):
        out["F"] = -(10.0 - ((x - 0.3) ** 2).sum(axis=1))[:, None]


def test_run_ga_uses_the_dynamic_pm_eta_of_each_generation(monkeypatch):
    seen = []
    real = so.polynomial_mutation

    def spy(X, xl, xu, eta, prob_var, rng, **kw):
        seen.append(float(np.asarray(eta).reshape(-1)[0]))
        return real(X, xl, xu, eta, prob_var, rng, **kw)

    monkeypatch.setattr(so, "polynomial_mutation", spy)
    run_ga(Sphere(), seed=0, pop_size=8, n_gen=6, variant="dynamic-pm")
    assert seen == [101.0, 102.0, 103.0, 104.0, 105.0]
    seen.clear()
    run_ga(Sphere(), seed=0, pop_size=8, n_gen=3, variant="standard")
    assert seen == [20.0, 20.0]


# ---------------------------------------------------------------------------------------------
# The GA
# ---------------------------------------------------------------------------------------------


def test_run_ga_converges_and_is_seeded():
    for v in VARIANTS:
        r = run_ga(Sphere(), seed=4, pop_size=20, n_gen=40, variant=v, eta=np.array([5.0, 10.0, 20.0, 2.0]))
        assert r.best.shape == (40,) and r.n_eval[-1] == 20 * 40
        assert np.all(np.diff(r.best) >= 0)  # best-so-far of a maximisation never decreases
        assert r.best[-1] > 10.0 - 1e-2
        np.testing.assert_allclose(r.best_x, 0.3, atol=0.1)
    # the same seed gives the same initial population for every variant (same first value)
    firsts = {v: run_ga(Sphere(), seed=9, pop_size=10, n_gen=2, variant=v).best[0] for v in VARIANTS}
    assert len(set(firsts.values())) == 1
    a = run_ga(Sphere(), seed=9, pop_size=10, n_gen=5, variant="sa-sbx")
    b = run_ga(Sphere(), seed=9, pop_size=10, n_gen=5, variant="sa-sbx")
    np.testing.assert_array_equal(a.best, b.best)
    np.testing.assert_array_equal(a.mean_eta, b.mean_eta)
    assert a.mean_eta.shape == (5, 4) and not np.all(a.mean_eta == 20.0)  # η has adapted


class Workspace(Problem):
    """Toy WSI-like objective with the constraint WSI >= 25 (maximised)."""

    objective_names = ("wsi_deg", "gli")
    objective_senses = ("max", "max")

    def __init__(self):
        super().__init__(n_var=3, n_obj=2, n_ieq_constr=1, xl=0.0, xu=1.0)

    def _evaluate(self, x, out, *args, **kwargs):
        wsi = 35.0 * x[:, 0] * (1.0 - 0.3 * (x[:, 1] - 0.5) ** 2) - 3.0 * x[:, 2]
        gli = 5.0 - 2.0 * x[:, 0] + x[:, 1]
        out["F"] = -np.column_stack([wsi, gli])
        out["G"] = (25.0 - wsi)[:, None]


def test_the_wsi_constraint_cannot_change_the_wsi_task():
    """Under the feasibility rule G = 25 - WSI orders designs as WSI does: same runs either way."""
    base = Workspace()
    j = objective_index(problem_labels(base), "wsi")
    for v in VARIANTS:
        with_c = run_ga(SingleObjectiveProblem(base, j, constrained=True), seed=2, pop_size=12, n_gen=15, variant=v)
        without = run_ga(SingleObjectiveProblem(base, j, constrained=False), seed=2, pop_size=12, n_gen=15, variant=v)
        np.testing.assert_array_equal(with_c.best_x, without.best_x)
        feasible = np.isfinite(with_c.best)
        np.testing.assert_array_equal(with_c.best[feasible], without.best[feasible])


def test_single_objective_problem_and_task_lookup():
    base = Workspace()
    lab = problem_labels(base)
    assert objective_index(lab, "wsi") == 0 and objective_index(lab, "gli") == 1
    with pytest.raises(ValueError, match="matches none"):
        objective_index(lab, "gsi")
    sp = SingleObjectiveProblem(base, 1, constrained=True)
    out = sp.evaluate(np.array([[1.0, 0.5, 0.0]]), return_as_dictionary=True)
    assert out["F"].shape == (1, 1) and out["F"][0, 0] == pytest.approx(-3.5) and out["G"][0, 0] == pytest.approx(-10.0)
    assert problem_labels(sp).senses == ("max",)
    assert SingleObjectiveProblem(base, 0, constrained=False).n_ieq_constr == 0


# ---------------------------------------------------------------------------------------------
# Study and CLI
# ---------------------------------------------------------------------------------------------


class ToyMechanism(Problem):
    objective_names = ("wsi_deg", "gsi_kn_per_um", "gli")
    objective_senses = ("max", "max", "max")

    def __init__(self):
        super().__init__(n_var=5, n_obj=3, n_ieq_constr=1, xl=0.0, xu=1.0)

    def _evaluate(self, x, out, *args, **kwargs):
        wsi = 20.0 + 20.0 * x[:, 0] * (1.0 - 0.5 * x[:, 1]) - 5.0 * x[:, 4]
        gsi = 1.0 + 0.5 * x[:, 1] * (1.0 - x[:, 0]) + 0.1 * x[:, 2]
        gli = 4.0 + 2.0 * (1.0 - x[:, 0]) * (1.0 - x[:, 1]) + x[:, 3]
        out["F"] = -np.column_stack([wsi, gsi, gli])
        out["G"] = (25.0 - wsi)[:, None]


ETA = {"gsi": [1.0, 5.0, 6.0, 3.0, 4.0], "wsi": [4.0, 3.0, 3.0, 2.0, 7.0], "gli": [8.0, 2.0, 1.0, 3.0, 5.0]}
SMALL = {"gli": (8, 5), "gsi": (8, 6), "wsi": (8, 4)}


def test_study_writes_histories_summary_figure_and_resumes(tmp_path):
    out = tmp_path / "so"
    st = run_single_objective_study(ToyMechanism(), out, eta=ETA, seeds=(0, 1, 2), settings=SMALL, show_progress=False)
    assert len(st.ran) == 3 * 4 * 3 and st.skipped == []
    for name in ("histories.csv", "summary.csv", "summary.md", "figure_7.png", "study.json"):
        assert (out / name).is_file(), name
    assert st.histories["gsi"]["weighted"].shape == (3, 6)
    assert st.histories["wsi"]["standard"].shape == (3, 4)
    # same seeds -> same initial populations: generation 1 identical across variants of a task
    for t in ("gli", "gsi", "wsi"):
        g1 = {v: tuple(st.histories[t][v][:, 0]) for v in VARIANTS}
        assert len(set(g1.values())) == 1
    rows = {(r["task"], r["variant"]): r for r in st.summary}
    r = rows[("gli", "weighted")]
    assert r["final_min"] <= r["final_mean"] <= r["final_max"] and r["pop_size"] == 8 and r["n_gen"] == 5
    assert "Dynamic-PM" in (out / "summary.md").read_text()

    again = run_single_objective_study(ToyMechanism(), out, eta=ETA, seeds=(0, 1, 2), settings=SMALL,
                                       show_progress=False)
    assert again.ran == [] and len(again.skipped) == 36
    np.testing.assert_array_equal(again.histories["gsi"]["sa-sbx"], st.histories["gsi"]["sa-sbx"])
    # a missing run file is redone alone
    (out / "runs" / "gli" / "dynamic-pm" / "seed_1.json").unlink()
    third = run_single_objective_study(ToyMechanism(), out, eta=ETA, seeds=(0, 1, 2), settings=SMALL,
                                       show_progress=False)
    assert third.ran == [("gli", "dynamic-pm", 1)]
    np.testing.assert_array_equal(third.histories["gli"]["dynamic-pm"], st.histories["gli"]["dynamic-pm"])
    with pytest.raises(ValueError, match="other settings"):
        run_single_objective_study(ToyMechanism(), out, eta=ETA, seeds=(0,), settings={"gli": (8, 7)},
                                   show_progress=False)


def test_study_argument_errors(tmp_path):
    with pytest.raises(ValueError, match="tasks"):
        run_single_objective_study(ToyMechanism(), tmp_path, eta=ETA, tasks=("gli", "xyz"), show_progress=False)
    with pytest.raises(ValueError, match="weighted variant needs"):
        run_single_objective_study(ToyMechanism(), tmp_path, eta={"gli": ETA["gli"]}, tasks=("gli", "gsi"),
                                   show_progress=False)
    with pytest.raises(ValueError, match="population of task gsi"):
        run_single_objective_study(ToyMechanism(), tmp_path, eta=ETA, settings={"gsi": (1, 5)}, show_progress=False)


@pytest.fixture(scope="module")
def surrogate_dir(small_surrogate_dir) -> Path:
    """The shared small surrogate folder (tests/conftest.py)."""
    return small_surrogate_dir


def test_cli_single_objective_tiny(tmp_path, surrogate_dir):
    out = tmp_path / "so"
    args = ["single-objective", "--models", str(surrogate_dir), "--seeds", "2", "--out", str(out), "-q",
            "--pop-gli", "8", "--gen-gli", "4", "--pop-gsi", "8", "--gen-gsi", "5", "--pop-wsi", "8", "--gen-wsi", "3"]
    r = run_cli(*args, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "Single-objective study" in r.stdout and "SA-SBX" in r.stdout
    for name in ("histories.csv", "summary.csv", "summary.md", "figure_7.png"):
        assert (out / name).is_file()
    assert len(list((out / "runs").rglob("seed_*.json"))) == 3 * 4 * 2
    r2 = run_cli(*args, cwd=tmp_path)
    assert r2.returncode == 0 and "0 runs made, 24 found finished" in r2.stderr
    bad = run_cli("single-objective", "--models", str(surrogate_dir), "--variants", "standard,foo", "--out",
               str(tmp_path / "bad"), "-q", cwd=tmp_path)
    assert bad.returncode == 2 and "error: variants must be" in bad.stderr
