"""NSGA-II with per-variable operators and the checkpointing runner (hexaload.runs.nsga2)."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np
import pytest
from pymoo.algorithms.moo.nsga2 import NSGA2
from pymoo.core.problem import Problem
from pymoo.indicators.hv import HV
from pymoo.operators.crossover.sbx import SBX
from pymoo.operators.mutation.pm import PM
from pymoo.optimize import minimize
from pymoo.problems import get_problem

from hexaload.optimisation.labels import ProblemLabels, problem_labels
from hexaload.optimisation.nsga2 import make_nsga2
from hexaload.optimisation.pareto import nondominated_feasible
from hexaload.runs.checkpoint import load_checkpoint
from hexaload.runs.fronts import read_history
from hexaload.runs.metadata import read_run_info
from hexaload.runs.nsga2 import run_nsga2

SMALL = {"pop_size": 16, "n_gen": 12, "show_progress": False}


class Interrupt(Exception):
    """Raised by test callbacks/problems to simulate an interrupted run."""


class FlakyZDT(Problem):
    """ZDT1-like problem (6 variables, one constraint) that can fail on its k-th evaluation call."""

    def __init__(self, fail_at: int | None = None):
        super().__init__(n_var=6, n_obj=2, n_ieq_constr=1, xl=0.0, xu=1.0)
        self.fail_at = fail_at
        self.calls = 0

    def _evaluate(self, x, out, *args, **kwargs):
        self.calls += 1
        if self.fail_at is not None and self.calls == self.fail_at:
            raise Interrupt(f"evaluation call {self.calls}")
        g = 1.0 + 9.0 * x[:, 1:].mean(axis=1)
        f1 = x[:, 0]
        out["F"] = np.column_stack([f1, g * (1.0 - np.sqrt(f1 / g))])
        out["G"] = (0.2 - x[:, 0])[:, None]  # x1 >= 0.2


def _csv_files(run_dir: Path) -> dict[str, bytes]:
    return {str(p.relative_to(run_dir)): p.read_bytes() for p in sorted(run_dir.rglob("*.csv"))}


def _assert_same_run(a, b, dir_a: Path, dir_b: Path):
    for name in ("X", "F", "G", "H", "CV", "front"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    assert a.n_eval == b.n_eval and a.generation == b.generation
    assert _csv_files(dir_a) == _csv_files(dir_b)
    ca, cb = load_checkpoint(dir_a), load_checkpoint(dir_b)
    assert ca.state["rng"] == cb.state["rng"]
    assert ca.arrays.keys() == cb.arrays.keys()
    for k in ca.arrays:
        np.testing.assert_array_equal(ca.arrays[k], cb.arrays[k], err_msg=k)


# --------------------------------------------------------------------------------------------
# Hypervolume against pymoo's stock NSGA-II
# --------------------------------------------------------------------------------------------

HV_CASES = {
    # name: (problem, reference point, pop_size, n_gen)
    "zdt1": (lambda: get_problem("zdt1"), np.full(2, 1.1), 60, 120),
    "dtlz2": (lambda: get_problem("dtlz2", n_var=12, n_obj=3), np.full(3, 1.1), 60, 80),
}
HV_SEEDS = range(8)


def _hv_runs(case: str, make_algorithm) -> np.ndarray:
    make_problem, ref, pop, gen = HV_CASES[case]
    problem, hv = make_problem(), HV(ref_point=ref)
    return np.array([hv(minimize(problem, make_algorithm(problem, pop), ("n_gen", gen), seed=s).F) for s in HV_SEEDS])


def _welch_t(a: np.ndarray, b: np.ndarray) -> float:
    return float((a.mean() - b.mean()) / math.sqrt(a.var(ddof=1) / len(a) + b.var(ddof=1) / len(b)))


def _stock(problem, pop):
    # pymoo's own SBX/PM with the same settings as ours (PM prob=1.0 as Deb's NSGA-II; ours default)
    return NSGA2(pop_size=pop, crossover=SBX(eta=20, prob=0.9), mutation=PM(eta=20, prob=1.0))


def _ours(problem, pop, eta=20.0):
    return make_nsga2(problem.n_var, pop_size=pop, eta_c=eta, eta_m=eta)


@pytest.mark.slow
@pytest.mark.parametrize("case", sorted(HV_CASES))
def test_hypervolume_matches_stock_nsga2(case):
    """Same algorithm, different random draws: the HV of 8 seeds must agree within noise.

    Criterion: Welch's t of the mean difference |t| < 3 (under equal distributions, with ~14
    degrees of freedom, |t| >= 3 has probability ~1 %; the seeds are fixed so the outcome is
    deterministic) and means within 2 % of each other. The second test shows that the same
    criterion flags a genuine difference (η = 5).
    """
    ours = _hv_runs(case, _ours)
    stock = _hv_runs(case, _stock)
    t = _welch_t(ours, stock)
    assert abs(t) < 3.0, (ours.mean(), stock.mean(), t)
    assert abs(ours.mean() / stock.mean() - 1.0) < 0.02


@pytest.mark.slow
def test_hypervolume_criterion_detects_a_different_eta():
    other = _hv_runs("dtlz2", lambda p, pop: _ours(p, pop, eta=5.0))
    stock = _hv_runs("dtlz2", _stock)
    assert abs(_welch_t(other, stock)) > 3.0


def test_runner_equals_plain_pymoo_minimize(tmp_path):
    """The runner adds files, not randomness: same population as pymoo's own loop."""
    problem = get_problem("zdt1", n_var=8)
    res = run_nsga2(problem, tmp_path / "run", seed=3, eta_c=[5, 10, 15, 20, 25, 30, 35, 40], eta_m=7.0, **SMALL)
    ref = minimize(
        problem,
        make_nsga2(8, pop_size=16, eta_c=[5, 10, 15, 20, 25, 30, 35, 40], eta_m=7.0),
        ("n_gen", 12),
        seed=3,
    )
    np.testing.assert_array_equal(res.X, ref.pop.get("X"))
    np.testing.assert_array_equal(res.F, ref.pop.get("F"))
    assert res.n_eval == ref.algorithm.evaluator.n_eval


# --------------------------------------------------------------------------------------------
# Resume
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("stop_after", [1, 5, 11])
def test_resume_after_callback_interrupt_equals_uninterrupted(tmp_path, stop_after):
    ref = run_nsga2(FlakyZDT(), tmp_path / "ref", seed=0, **SMALL)

    def stop(report):
        if report.generation == stop_after:
            raise Interrupt

    with pytest.raises(Interrupt):
        run_nsga2(FlakyZDT(), tmp_path / "run", seed=0, callback=stop, **SMALL)
    assert load_checkpoint(tmp_path / "run").generation == stop_after
    res = run_nsga2(FlakyZDT(), tmp_path / "run", seed=0, resume=True, **SMALL)
    _assert_same_run(ref, res, tmp_path / "ref", tmp_path / "run")
    assert read_run_info(tmp_path / "run")["resumed"][0]["at_generation"] == stop_after


def test_resume_after_failures_inside_evaluation(tmp_path):
    """Interrupted mid-generation, several times: resumes from the last full checkpoint."""
    ref = run_nsga2(FlakyZDT(), tmp_path / "ref", seed=5, **SMALL)
    seen = []
    for fail_at in (3, 2, 4):  # evaluation calls counted per (re)start
        with pytest.raises(Interrupt):
            run_nsga2(FlakyZDT(fail_at), tmp_path / "run", seed=5, resume=True, **SMALL)
        seen.append(load_checkpoint(tmp_path / "run").generation)
    assert seen == [2, 3, 6]  # 2 + 1 + 3 completed generations
    res = run_nsga2(FlakyZDT(), tmp_path / "run", seed=5, resume=True, **SMALL)
    _assert_same_run(ref, res, tmp_path / "ref", tmp_path / "run")


def test_extending_n_gen_equals_longer_run(tmp_path):
    ref = run_nsga2(FlakyZDT(), tmp_path / "ref", seed=1, **SMALL)
    short = {**SMALL, "n_gen": 7}
    run_nsga2(FlakyZDT(), tmp_path / "run", seed=1, **short)
    res = run_nsga2(FlakyZDT(), tmp_path / "run", seed=1, resume=True, **SMALL)
    _assert_same_run(ref, res, tmp_path / "ref", tmp_path / "run")
    assert read_run_info(tmp_path / "run")["config"]["n_gen"] == 12


def test_resume_of_completed_run_evaluates_nothing(tmp_path):
    ref = run_nsga2(FlakyZDT(), tmp_path / "run", seed=2, **SMALL)
    before = _csv_files(tmp_path / "run")
    problem = FlakyZDT(fail_at=1)  # any evaluation would raise
    again = run_nsga2(problem, tmp_path / "run", seed=2, resume=True, **SMALL)
    assert problem.calls == 0
    np.testing.assert_array_equal(again.X, ref.X)
    assert _csv_files(tmp_path / "run") == before


def test_resume_refuses_changed_settings(tmp_path):
    run_nsga2(FlakyZDT(), tmp_path / "run", seed=0, **{**SMALL, "n_gen": 3})
    for change, key in (
        ({"seed": 1}, "seed"),
        ({"eta_c": 5.0}, "eta_c"),
        ({"eta_m": [20.0] * 5 + [21.0]}, "eta_m"),
        ({"pop_size": 18}, "pop_size"),
        ({"extra_config": {"scheme": "GSI"}}, "extra"),
    ):
        kw = {"seed": 0, **SMALL, **change}
        with pytest.raises(ValueError, match=rf"settings differ from the checkpoint: .*{key}"):
            run_nsga2(FlakyZDT(), tmp_path / "run", resume=True, **kw)
    with pytest.raises(ValueError, match=r"settings differ.*problem\.class"):
        run_nsga2(get_problem("zdt1", n_var=6), tmp_path / "run", seed=0, resume=True, **SMALL)
    with pytest.raises(ValueError, match=r"already holds a run checkpointed at generation 3; pass resume=True"):
        run_nsga2(FlakyZDT(), tmp_path / "run", seed=0, **SMALL)
    with pytest.raises(ValueError, match=r"n_gen must be >= the checkpointed generation 3, got 2"):
        run_nsga2(FlakyZDT(), tmp_path / "run", seed=0, resume=True, **{**SMALL, "n_gen": 2})


def test_resume_without_checkpoint_starts_a_new_run(tmp_path):
    a = run_nsga2(FlakyZDT(), tmp_path / "a", seed=4, resume=True, **SMALL)
    b = run_nsga2(FlakyZDT(), tmp_path / "b", seed=4, **SMALL)
    np.testing.assert_array_equal(a.X, b.X)


def test_corrupt_checkpoint_is_reported(tmp_path):
    run_nsga2(FlakyZDT(), tmp_path / "run", seed=0, **{**SMALL, "n_gen": 3})
    npz = next((tmp_path / "run" / "checkpoint").glob("population_*.npz"))
    npz.write_bytes(npz.read_bytes()[:-10])
    with pytest.raises(ValueError, match=r"does not match the checksum"):
        run_nsga2(FlakyZDT(), tmp_path / "run", seed=0, resume=True, **SMALL)


# --------------------------------------------------------------------------------------------
# Reproducibility, constraints, signs
# --------------------------------------------------------------------------------------------


def test_seed_reproduces_and_seed_zero_is_a_seed(tmp_path):
    r0 = run_nsga2(FlakyZDT(), tmp_path / "a", seed=0, **SMALL)
    r0b = run_nsga2(FlakyZDT(), tmp_path / "b", seed=0, **SMALL)
    r1 = run_nsga2(FlakyZDT(), tmp_path / "c", seed=1, **SMALL)
    np.testing.assert_array_equal(r0.X, r0b.X)
    assert not np.array_equal(r0.X, r1.X)
    assert read_run_info(tmp_path / "a")["seed"] == 0


def test_constraint_domination_final_front_feasible(tmp_path):
    """OSY: the random initial population is entirely infeasible; the final front is feasible."""
    problem = get_problem("osy")
    res = run_nsga2(problem, tmp_path / "run", seed=0, pop_size=40, n_gen=40, show_progress=False)
    hist = read_history(tmp_path / "run")
    first = hist["generation"] == 1
    assert np.all(hist["feasible"][first] == 0.0)
    assert np.all(res.CV[res.front] <= 0.0) and len(res.front) > 5
    with open(tmp_path / "run" / "front.csv", encoding="utf-8") as fh:
        assert {row["feasible"] for row in csv.DictReader(fh)} == {"true"}


def test_front_never_contains_infeasible_points_when_feasible_exist():
    # the infeasible point 0 dominates every feasible point
    F = np.array([[0.0, 0.0], [1.0, 2.0], [2.0, 1.0], [2.0, 2.0], [0.5, 0.5]])
    CV = np.array([0.3, 0.0, 0.0, 0.0, 0.1])
    np.testing.assert_array_equal(nondominated_feasible(F, CV), [1, 2])
    np.testing.assert_array_equal(nondominated_feasible(F, np.ones(5) * [3, 2, 1, 5, 4]), [2])


class AlwaysInfeasible(Problem):
    def __init__(self):
        super().__init__(n_var=3, n_obj=2, n_ieq_constr=1, xl=0.0, xu=1.0)

    def _evaluate(self, x, out, *args, **kwargs):
        out["F"] = np.column_stack([x[:, 0], 1.0 - x[:, 0]])
        out["G"] = (1.0 + x[:, 1])[:, None]


def test_no_feasible_point_gives_least_infeasible_marked(tmp_path):
    res = run_nsga2(AlwaysInfeasible(), tmp_path / "run", seed=0, **SMALL)
    assert len(res.front) == 1 and res.CV[res.front[0]] == res.CV.min() > 0
    with open(tmp_path / "run" / "front.csv", encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    assert [r["feasible"] for r in rows] == ["false"]
    with open(tmp_path / "run" / "generations.csv", encoding="utf-8") as fh:
        last = list(csv.DictReader(fh))[-1]
    assert last["n_feasible"] == "0" and last["best_f1"] == "nan"


class MaxProblem(Problem):
    """Maximise 'reach' = x1 and 'stiff' = 1 - x1², minimise 'cost' = x2; declared labels."""

    variable_names = ("a", "b")
    objective_names = ("reach", "stiff", "cost")
    objective_senses = ("max", "max", "min")
    constraint_names = ("budget",)

    def __init__(self):
        super().__init__(n_var=2, n_obj=3, n_ieq_constr=1, xl=[0.0, 1.0], xu=[1.0, 2.0])

    def _evaluate(self, x, out, *args, **kwargs):
        out["F"] = np.column_stack([-x[:, 0], -(1.0 - x[:, 0] ** 2), x[:, 1]])
        out["G"] = (x[:, 0] + x[:, 1] - 2.5)[:, None]


def test_maximised_objectives_reported_with_natural_sign(tmp_path):
    res = run_nsga2(MaxProblem(), tmp_path / "run", seed=0, **SMALL)
    assert res.labels.objectives == ("reach", "stiff", "cost")
    np.testing.assert_array_equal(res.objectives, res.F * [-1, -1, 1])
    with open(tmp_path / "run" / "front.csv", encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    assert list(rows[0]) == ["individual", "a", "b", "reach", "stiff", "cost", "budget", "cv", "feasible"]
    reach = np.array([float(r["reach"]) for r in rows])
    np.testing.assert_array_equal(reach, -res.F[res.front, 0])
    assert np.all(reach >= 0.0)
    hist = read_history(tmp_path / "run")
    with open(tmp_path / "run" / "generations.csv", encoding="utf-8") as fh:
        summary = list(csv.DictReader(fh))
    for row in summary:
        g = hist["generation"] == int(row["generation"])
        feas = hist["feasible"][g] == 1.0
        assert float(row["best_reach"]) == hist["reach"][g][feas].max()
        assert float(row["best_cost"]) == hist["cost"][g][feas].min()


def test_labels_validation():
    p = MaxProblem()
    lab = problem_labels(p, objectives=("r", "s", "c"))
    assert lab.objectives == ("r", "s", "c") and lab.senses == ("max", "max", "min")
    default = problem_labels(get_problem("zdt1", n_var=3))
    assert default == ProblemLabels(("x1", "x2", "x3"), ("f1", "f2"), ("min", "min"))
    with pytest.raises(ValueError, match=r"objective senses must be 3 of 'min'/'max'"):
        problem_labels(p, senses=("max", "up", "min"))
    with pytest.raises(ValueError, match=r"repeated: \['a'\]"):
        problem_labels(p, objectives=("a", "s", "c"))
    with pytest.raises(ValueError, match=r"reserved"):
        problem_labels(p, variables=("cv", "b"))
    with pytest.raises(ValueError, match=r"variable names must be 2 non-empty strings"):
        problem_labels(p, variables=("a",))


# --------------------------------------------------------------------------------------------
# Run folder and input checks
# --------------------------------------------------------------------------------------------


def test_run_folder_contents_and_no_pickle(tmp_path):
    reports = []
    res = run_nsga2(
        MaxProblem(), tmp_path / "run", seed=0, eta_c=[1.0, 2.0], extra_config={"scheme": "test"},
        callback=reports.append, **SMALL,
    )
    run = tmp_path / "run"
    info = read_run_info(run)
    assert info["seed"] == 0 and info["config"]["eta_c"] == [1.0, 2.0]
    assert info["config"]["extra"] == {"scheme": "test"} and "pymoo" in info["versions"]
    assert sorted(p.name for p in (run / "history").iterdir()) == [f"generation_{g:04d}.csv" for g in range(1, 13)]
    assert [r.generation for r in reports] == list(range(1, 13))
    assert all(b.n_eval > a.n_eval for a, b in zip(reports, reports[1:], strict=False))
    np.testing.assert_array_equal(reports[-1].X, res.X)
    state = json.loads((run / "checkpoint" / "state.json").read_text())
    assert state["generation"] == 12 and state["completed"] is True
    assert sorted(p.name for p in (run / "checkpoint").iterdir()) == ["population_0012.npz", "state.json"]
    with np.load(run / "checkpoint" / "population_0012.npz", allow_pickle=False) as z:
        assert {"X", "F", "G", "H", "data.rank", "data.crowding"} <= set(z.files)
        assert all(z[k].dtype != object for k in z.files)
    hist = read_history(run)
    assert len(hist["generation"]) == 12 * 16 and set(hist) >= {"a", "b", "reach", "budget", "rank"}
    assert not list(run.rglob("*.tmp"))


def test_progress_bar_enabled_does_not_break(tmp_path):
    res = run_nsga2(FlakyZDT(), tmp_path / "run", seed=0, pop_size=8, n_gen=3, show_progress=True)
    assert res.generation == 3


def test_invalid_inputs_rejected_before_any_file_is_written(tmp_path):
    out = tmp_path / "run"
    for kw, pattern in (
        ({"eta_c": [20.0] * 3}, r"eta \(SBX\) must be a scalar or an array of shape \(6,\).*3 values for 6 variables"),
        ({"eta_m": -1.0}, r"eta must be finite and >= 0"),
        ({"prob_mutation": [0.1] * 7}, r"prob_var \(PM\).*shape \(6,\)"),
        ({"seed": -1}, r"seed must be an integer >= 0"),
        ({"seed": True}, r"seed must be an integer >= 0"),
        ({"seed": 1.5}, r"seed must be an integer >= 0"),
        ({"pop_size": 1}, r"pop_size must be an integer >= 2"),
        ({"n_gen": 0}, r"n_gen must be an integer >= 1"),
        ({"prob_crossover": 1.1}, r"prob must be a number in \[0, 1\]"),
    ):
        args = {"seed": 0, **SMALL, **kw}
        with pytest.raises(ValueError, match=pattern):
            run_nsga2(FlakyZDT(), out, **args)
        assert not out.exists()
    with pytest.raises(ValueError, match=r"problem must be a pymoo Problem"):
        run_nsga2(object(), out, seed=0, **SMALL)
    unbounded = get_problem("zdt1", n_var=6)
    unbounded.xu = np.array([1.0, 1.0, np.inf, 1.0, 1.0, 1.0])
    with pytest.raises(ValueError, match=r"xu must be finite"):
        run_nsga2(unbounded, out, seed=0, **SMALL)
    assert not out.exists()


def test_fresh_start_clears_orphans_of_a_start_without_checkpoint(tmp_path):
    def stop(report):
        raise Interrupt

    run = tmp_path / "run"
    with pytest.raises(Interrupt):
        run_nsga2(FlakyZDT(), run, seed=9, callback=stop, **SMALL)
    (run / "checkpoint" / "state.json").unlink()  # as if killed before the first checkpoint
    (run / "history" / "generation_0007.csv").write_text("stale\n")
    ref = run_nsga2(FlakyZDT(), tmp_path / "ref", seed=1, **SMALL)
    res = run_nsga2(FlakyZDT(), run, seed=1, **SMALL)
    _assert_same_run(ref, res, tmp_path / "ref", run)


def test_resume_in_another_process_equals_uninterrupted(tmp_path):
    """The interrupted part runs in a separate interpreter (other hash seed); resume here."""
    import os
    import subprocess
    import sys

    script = (
        "import sys\n"
        "from pymoo.problems import get_problem\n"
        "from hexaload.runs.nsga2 import run_nsga2\n"
        "def stop(r):\n"
        "    if r.generation == 4:\n"
        "        raise SystemExit(3)\n"
        "run_nsga2(get_problem('zdt2', n_var=7), sys.argv[1], seed=11, pop_size=16, n_gen=12,\n"
        "          eta_c=[1, 2, 3, 4, 5, 6, 7], show_progress=False, callback=stop)\n"
    )
    env = {**os.environ, "PYTHONHASHSEED": "123"}
    proc = subprocess.run([sys.executable, "-c", script, str(tmp_path / "run")], env=env, capture_output=True)
    assert proc.returncode == 3, proc.stderr.decode()
    kw = {"seed": 11, "eta_c": [1, 2, 3, 4, 5, 6, 7], **SMALL}
    ref = run_nsga2(get_problem("zdt2", n_var=7), tmp_path / "ref", **kw)
    res = run_nsga2(get_problem("zdt2", n_var=7), tmp_path / "run", resume=True, **kw)
    _assert_same_run(ref, res, tmp_path / "ref", tmp_path / "run")
