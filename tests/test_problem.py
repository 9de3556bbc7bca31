"""The mechanism problem, the weighting schemes and `hexaload optimize` (issue 4)."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
from scipy.stats import qmc

from hexaload.model import GENE_BOUNDS, GENE_NAMES, Rig, compute_indices
from hexaload.model.evaluate import evaluate_designs
from hexaload.model.vocabulary import OBJECTIVES
from hexaload.optimisation import nsga2 as runner
from hexaload.optimisation.labels import problem_labels
from hexaload.optimisation.problem import (
    CONSTRAINT_NAME,
    FullModelProblem,
    SurrogateProblem,
    make_problem,
)
from hexaload.optimisation.schemes import DEFAULT_ETA, SCHEMES, load_scheme
from hexaload.runs.fronts import read_history
from hexaload.runs.mechanism import run_scheme
from hexaload.runs.metadata import read_run_info
from hexaload.surrogate import MARS
from hexaload.surrogate.eta import write_eta_file
from hexaload.surrogate.surrogates import SurrogateSet
from tests.conftest import random_designs

#: Distinct sensitivities per objective, so every scheme has its own eta vector.
SENSITIVITY = {"gsi": [1.0, 2.0, 3.0, 8.0, 6.0], "wsi": [0.5, 0.5, 1.0, 3.0, 15.0], "gli": [1.0, 7.0, 6.0, 2.0, 0.5]}


def build_surrogates(folder, n=220, seed=0) -> SurrogateSet:
    """A small test surrogate: LHS designs, full model, MARS(degree=2) per objective."""
    X = qmc.scale(qmc.LatinHypercube(d=5, seed=seed).random(n), GENE_BOUNDS[:, 0], GENE_BOUNDS[:, 1])
    res = evaluate_designs(X, jobs=1)
    models = {o: MARS(degree=2).fit(X, np.nan_to_num(res[o], nan=0.0)) for o in OBJECTIVES}
    s = SurrogateSet(models, info={"test": True, "n": n, "seed": seed})
    s.save(folder)
    write_eta_file(folder / "eta.json", SENSITIVITY)
    return s


@pytest.fixture(scope="session")
def surrogate_dir(tmp_path_factory):
    folder = tmp_path_factory.mktemp("models")
    build_surrogates(folder)
    return folder


def run_cli(*args, cwd, check=True):
    proc = subprocess.run(
        [sys.executable, "-m", "hexaload.cli", *map(str, args)], cwd=cwd, capture_output=True, text=True, timeout=600
    )
    if check and proc.returncode != 0:
        raise AssertionError(f"exit {proc.returncode}\nstdout:\n{proc.stdout}\nstderr:\n{proc.stderr}")
    return proc


# --------------------------------------------------------------------------------------------
# Problem
# --------------------------------------------------------------------------------------------


def test_problem_declares_box_labels_and_senses(surrogate_dir):
    p = SurrogateProblem(SurrogateSet.load(surrogate_dir))
    np.testing.assert_array_equal(p.xl, GENE_BOUNDS[:, 0])
    np.testing.assert_array_equal(p.xu, GENE_BOUNDS[:, 1])
    lab = problem_labels(p)
    assert lab.variables == GENE_NAMES
    assert lab.objectives == OBJECTIVES
    assert lab.senses == ("max", "max", "max")
    assert lab.constraints == (CONSTRAINT_NAME,)
    assert p.n_ieq_constr == 1 and p.n_obj == 3


def test_surrogate_problem_objectives_and_constraint(surrogate_dir, rng):
    s = SurrogateSet.load(surrogate_dir)
    X = random_designs(rng, 30)
    out = SurrogateProblem(s, wsi_min=27.5).evaluate(X, return_as_dictionary=True)
    pred = s.predict(X)
    np.testing.assert_allclose(out["F"], -pred)
    np.testing.assert_allclose(out["G"][:, 0], 27.5 - pred[:, 0])  # the surrogate's WSI


@pytest.mark.parametrize("jobs", [1, 2])
def test_full_model_problem_matches_compute_indices(rng, jobs):
    X = random_designs(rng, 7)
    p = FullModelProblem(jobs=jobs)
    out = p.evaluate(X, return_as_dictionary=True)
    ref = compute_indices(X)
    np.testing.assert_allclose(-out["F"], np.column_stack([ref.wsi_deg, ref.gsi_kn_per_um, ref.gli]))
    np.testing.assert_allclose(out["G"][:, 0], 25.0 - ref.wsi_deg)
    assert p.run_config()["rig"] == Rig().model_dump(mode="json")


def test_full_model_nan_is_worst_and_infeasible():
    rig = Rig(base_radius=3000.0, dead_length=0.0, home_fraction=0.0)  # legs too short for a home pose
    X = np.array([[300.0, 25.0, 25.0, 0.5, 300.0], [300.0, 25.0, 25.0, 0.9, 350.0]])
    assert np.isnan(compute_indices(X, rig).gsi_kn_per_um).all()
    p = FullModelProblem(rig)
    out = p.evaluate(X, return_as_dictionary=True)
    assert np.isfinite(out["F"]).all() and np.isfinite(out["G"]).all()
    np.testing.assert_array_equal(out["F"], 0.0)
    np.testing.assert_array_equal(out["G"][:, 0], 25.0)
    assert p.n_nan == 2


def test_make_problem_and_bad_settings(surrogate_dir):
    s = SurrogateSet.load(surrogate_dir)
    assert isinstance(make_problem("surrogate", surrogates=s), SurrogateProblem)
    assert isinstance(make_problem("full", jobs=2), FullModelProblem)
    with pytest.raises(ValueError, match="surrogate set"):
        make_problem("surrogate")
    with pytest.raises(ValueError, match="model must be"):
        make_problem("mars")
    with pytest.raises(ValueError, match="wsi_min"):
        SurrogateProblem(s, wsi_min=-1)
    with pytest.raises(ValueError, match="jobs"):
        FullModelProblem(jobs=0)


def test_surrogate_fingerprint_in_run_config(surrogate_dir, tmp_path):
    a = SurrogateProblem(SurrogateSet.load(surrogate_dir)).run_config()
    other = build_surrogates(tmp_path / "other", n=120, seed=3)
    b = SurrogateProblem(other).run_config()
    assert a["source"] == "surrogate" and a["wsi_min_deg"] == 25.0
    assert a["surrogate_sha256"] != b["surrogate_sha256"]


# --------------------------------------------------------------------------------------------
# Constraint handling
# --------------------------------------------------------------------------------------------


def test_constraint_domination_leaves_no_infeasible_point_in_the_front(surrogate_dir, tmp_path):
    # the paper's 25 deg: about three quarters of random designs are infeasible
    problem = SurrogateProblem(SurrogateSet.load(surrogate_dir))
    res = run_scheme(problem, load_scheme("unweighted"), tmp_path / "run", seed=4, pop_size=40, n_gen=12,
                     show_progress=False)
    hist = read_history(tmp_path / "run")
    first = hist["generation"] == 1
    assert 0 < hist["feasible"][first].sum() < first.sum()  # a mixed initial population
    assert len(res.front) > 1
    assert np.all(res.CV[res.front] <= 0)
    assert np.all(res.front_objectives[:, 0] >= 25.0)
    last = hist["generation"] == hist["generation"].max()
    assert hist["feasible"][last].all()  # the feasible ones took over the population


# --------------------------------------------------------------------------------------------
# Schemes
# --------------------------------------------------------------------------------------------


def test_schemes_from_eta_file(surrogate_dir):
    eta = json.loads((surrogate_dir / "eta.json").read_text())["eta"]
    for name in SCHEMES:
        s = load_scheme(name, surrogate_dir / "eta.json")
        np.testing.assert_allclose(s.eta_c, eta[name])
        np.testing.assert_allclose(s.eta_m, eta[name])
    u = load_scheme("unweighted")
    np.testing.assert_array_equal(u.eta, np.full(5, DEFAULT_ETA))
    assert u.source == "default"
    with pytest.raises(ValueError, match="needs the sensitivity-weighted"):
        load_scheme("gsi")
    with pytest.raises(ValueError, match="scheme must be one of"):
        load_scheme("stiffness", surrogate_dir / "eta.json")


def test_scheme_eta_reaches_both_operators_per_variable(surrogate_dir, tmp_path, monkeypatch):
    built = []
    original = runner.make_nsga2

    def spy(*args, **kwargs):
        alg = original(*args, **kwargs)
        built.append(alg)
        return alg

    monkeypatch.setattr(runner, "make_nsga2", spy)
    scheme = load_scheme("gli", surrogate_dir / "eta.json")
    assert len(set(np.round(scheme.eta, 9))) == 5  # a genuinely per-variable vector
    problem = SurrogateProblem(SurrogateSet.load(surrogate_dir))
    run_scheme(problem, scheme, tmp_path / "run", seed=0, pop_size=12, n_gen=2, show_progress=False)
    (alg,) = built
    crossover, mutation = alg.mating.crossover, alg.mating.mutation
    np.testing.assert_array_equal(crossover.check(5)["eta"], scheme.eta)
    np.testing.assert_array_equal(mutation.check(5)["eta"], scheme.eta)
    cfg = read_run_info(tmp_path / "run")["config"]
    assert cfg["eta_c"] == cfg["eta_m"] == scheme.eta.tolist()
    assert cfg["extra"]["scheme"] == "gli" and cfg["extra"]["model"] == "surrogate"


# --------------------------------------------------------------------------------------------
# CLI
# --------------------------------------------------------------------------------------------


def _files(run_dir):
    return {str(p.relative_to(run_dir)): p.read_bytes() for p in sorted(run_dir.rglob("*.csv"))}


def test_cli_optimize_resume_equals_uninterrupted(surrogate_dir, tmp_path):
    common = ["optimize", "--scheme", "gsi", "--model", "surrogate", "--models", surrogate_dir, "--seed", "3",
              "--pop", "24", "-q"]
    run_cli(*common, "--gen", "8", "--out", "full", cwd=tmp_path)
    run_cli(*common, "--gen", "3", "--out", "part", cwd=tmp_path)
    refused = run_cli(*common, "--gen", "8", "--out", "part", cwd=tmp_path, check=False)
    assert refused.returncode == 2 and "resume" in refused.stderr
    proc = run_cli(*common, "--gen", "8", "--out", "part", "--resume", cwd=tmp_path)
    assert "front points" in proc.stdout
    assert _files(tmp_path / "full") == _files(tmp_path / "part")
    info = read_run_info(tmp_path / "part")
    assert info["resumed"][0]["at_generation"] == 3
    # eta came from MODELS/eta.json (the default)
    eta = json.loads((surrogate_dir / "eta.json").read_text())["eta"]["gsi"]
    assert info["config"]["eta_c"] == pytest.approx(eta)
    # a resume with another scheme is refused, naming the difference
    other = run_cli(*[c if c != "gsi" else "wsi" for c in common], "--gen", "9", "--out", "part", "--resume",
                    cwd=tmp_path, check=False)
    assert other.returncode == 2 and "eta" in other.stderr


def test_cli_optimize_full_model_and_errors(surrogate_dir, tmp_path):
    proc = run_cli("optimize", "--scheme", "unweighted", "--model", "full", "--seed", "0", "--pop", "8", "--gen", "2",
                   "--jobs", "2", "--out", "run", cwd=tmp_path)
    assert "generation 2/2" in proc.stderr  # one progress line per generation when not on a terminal
    cfg = read_run_info(tmp_path / "run")["config"]
    assert cfg["problem"]["config"]["source"] == "full"
    assert (tmp_path / "run" / "front.csv").is_file()
    bad = run_cli("optimize", "--scheme", "gsi", "--model", "full", "--seed", "0", "--out", "x", cwd=tmp_path, check=False)
    assert bad.returncode == 2 and "error:" in bad.stderr and "--eta" in bad.stderr
    bad = run_cli("optimize", "--scheme", "unweighted", "--seed", "0", "--out", "x", cwd=tmp_path, check=False)
    assert bad.returncode == 2 and "--models" in bad.stderr
    bad = run_cli("optimize", "--model", "mars", "--seed", "0", "--out", "x", cwd=tmp_path, check=False)
    assert bad.returncode == 2 and "--model must be" in bad.stderr
    bad = run_cli("optimize", "--scheme", "unweighted", "--models", surrogate_dir, "--seed", "0", "--out", "x",
                  "--wsi-min", "95", cwd=tmp_path, check=False)
    assert bad.returncode == 2 and "wsi_min" in bad.stderr
