"""The eta rule (paper Eq. 22) and the surrogate folder format."""

from __future__ import annotations

import json

import numpy as np
import pytest

from hexaload.model.vocabulary import OBJECTIVES
from hexaload.surrogate import MARS
from hexaload.surrogate.eta import eta_from_sensitivity, read_eta_file, write_eta_file
from hexaload.surrogate.surrogates import SurrogateSet
from tests.conftest import random_designs


def test_eta_rules_by_hand():
    m = np.array([60.0, 30.0, 10.0, 0.0, 100.0])
    w = m / 200.0
    np.testing.assert_allclose(eta_from_sensitivity(m), 20 * w)
    assert eta_from_sensitivity(m).sum() == pytest.approx(20.0)
    np.testing.assert_allclose(eta_from_sensitivity(m, normalisation="mean"), 20 * w * 5)
    np.testing.assert_allclose(eta_from_sensitivity(m, normalisation="max"), [12, 6, 2, 0, 20])
    np.testing.assert_allclose(eta_from_sensitivity(m, normalisation="max", floor=5), [12, 6, 5, 5, 20])


@pytest.mark.parametrize(
    ("kw", "word"),
    [
        ({"m": [1, -1, 0, 0, 0]}, ">= 0"),
        ({"m": [0, 0, 0, 0, 0]}, "all zero"),
        ({"m": [1, 1, 1, 1, 1], "normalisation": "median"}, "normalisation"),
        ({"m": [1, 1, 1, 1, 1], "c": 0}, "c must be"),
        ({"m": [1, 1, 1, 1, 1], "floor": -1}, "floor"),
    ],
)
def test_eta_rejects_bad_input(kw, word):
    m = kw.pop("m")
    with pytest.raises(ValueError, match=word):
        eta_from_sensitivity(m, **kw)


def test_eta_file_round_trip(tmp_path):
    sens = {"gsi": [10, 20, 30, 40, 0], "wsi": [1, 1, 1, 1, 96], "gli": [5, 50, 45, 0, 0]}
    write_eta_file(tmp_path / "eta.json", sens, normalisation="max", floor=1.0)
    eta = read_eta_file(tmp_path / "eta.json")
    np.testing.assert_allclose(eta["unweighted"], 20.0)
    np.testing.assert_allclose(eta["gsi"], [5, 10, 15, 20, 1])
    doc = json.loads((tmp_path / "eta.json").read_text())
    doc["eta"]["gli"] = [1, 2]
    (tmp_path / "bad.json").write_text(json.dumps(doc))
    with pytest.raises(ValueError, match="gli"):
        read_eta_file(tmp_path / "bad.json")


def test_surrogate_set_save_load_predicts_identically(tmp_path, rng):
    X = random_designs(rng, 120)
    models = {}
    for j, o in enumerate(OBJECTIVES):
        y = np.maximum(X[:, 4] - 400, 0) * (j + 1) + X[:, 3] * 10 + rng.normal(0, 0.1, 120)
        models[o] = MARS(degree=2).fit(X, y)
    s = SurrogateSet(models, info={"rows": 120})
    s.save(tmp_path / "m")
    back = SurrogateSet.load(tmp_path / "m")
    np.testing.assert_array_equal(back.predict(X), s.predict(X))
    assert back.info == {"rows": 120}
    with pytest.raises(ValueError, match="not a surrogate folder"):
        SurrogateSet.load(tmp_path)
