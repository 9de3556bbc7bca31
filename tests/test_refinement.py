"""Surrogate refinement rounds: data grow by each front, surrogate error on the front shrinks."""

from __future__ import annotations

import csv
import json
import subprocess
import sys

import numpy as np
import pytest

from hexaload.model.evaluate import evaluate_designs
from hexaload.model.vocabulary import OBJECTIVES
from hexaload.optimisation.schemes import load_scheme
from hexaload.studies.refinement import refine_surrogates
from hexaload.surrogate.surrogates import SurrogateSet
from tests.conftest import random_designs


@pytest.fixture(scope="module")
def data():
    X = random_designs(np.random.default_rng(3), 150)
    res = evaluate_designs(X)
    return X, np.column_stack([res[o] for o in OBJECTIVES])


def test_rounds_add_the_fronts_and_resume(tmp_path, data):
    X, Y = data
    scheme = load_scheme("unweighted")
    res = refine_surrogates(X, Y, scheme, tmp_path / "ref", rounds=2, pop_size=20, n_gen=5, show_progress=False)
    r1, r2 = res.rounds
    assert r1["rows_fitted"] == 150
    assert r2["rows_fitted"] == 150 + r1["front"]
    assert res.X.shape[0] == 150 + r1["front"] + r2["front"]
    # the appended rows carry the full model's values
    np.testing.assert_allclose(
        res.Y[150:160], np.column_stack([evaluate_designs(res.X[150:160])[o] for o in OBJECTIVES])
    )
    with open(tmp_path / "ref" / "rounds.csv") as fh:
        assert len(list(csv.DictReader(fh))) == 2
    SurrogateSet.load(tmp_path / "ref" / "round_2" / "models")  # a usable surrogate folder
    # a rerun finds both rounds done and returns the same data
    again = refine_surrogates(X, Y, scheme, tmp_path / "ref", rounds=2, pop_size=20, n_gen=5, show_progress=False)
    np.testing.assert_array_equal(again.X, res.X)
    with pytest.raises(ValueError, match="other settings"):
        refine_surrogates(X, Y, scheme, tmp_path / "ref", rounds=2, pop_size=20, n_gen=6, show_progress=False)


def test_refinement_reduces_the_surrogate_error_on_its_front(tmp_path, data):
    X, Y = data
    res = refine_surrogates(X, Y, load_scheme("unweighted"), tmp_path / "ref", rounds=3, pop_size=40, n_gen=10, show_progress=False)
    first, last = res.rounds[0], res.rounds[-1]
    assert abs(last["bias_wsi_deg"]) < abs(first["bias_wsi_deg"])
    assert last["feasible_full"] >= first["feasible_full"]


def test_bad_input(tmp_path, data):
    X, Y = data
    with pytest.raises(ValueError, match="rounds"):
        refine_surrogates(X, Y, load_scheme("unweighted"), tmp_path, rounds=0)
    Yn = Y.copy()
    Yn[0, 1] = np.nan
    with pytest.raises(ValueError, match="finite"):
        refine_surrogates(X, Yn, load_scheme("unweighted"), tmp_path, rounds=1)


def test_refine_command(tmp_path, data):
    X, Y = data
    from hexaload.io import write_csv
    from hexaload.model.design import GENE_NAMES

    cols = {g: X[:, j] for j, g in enumerate(GENE_NAMES)}
    cols.update({o: Y[:, j] for j, o in enumerate(OBJECTIVES)})
    write_csv(tmp_path / "train.csv", cols)
    proc = subprocess.run(
        [sys.executable, "-m", "hexaload.cli", "refine", "--train", "train.csv", "--out", "ref", "--scheme", "unweighted",
         "--rounds", "1", "--pop", "12", "--gen", "3", "-q"],
        cwd=tmp_path, capture_output=True, text=True,
    )
    assert proc.returncode == 0, proc.stderr
    assert json.loads((tmp_path / "ref" / "round_1" / "done.json").read_text())["summary"]["round"] == 1
