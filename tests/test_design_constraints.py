"""The constraints of a design study: :meth:`Constraint.met` and :func:`constraints_met` for
``min``, ``max`` and both, the selection among the designs that meet them, and a ``design`` run
whose selection is decided by a ``max`` constraint."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from hexaload.model.registry import INDICES
from hexaload.optimisation.design_problem import Constraint
from hexaload.studies.design import constraints_met, select_verified, selection_document, verify_designs
from hexaload.studies.study_file import read_study
from tests.conftest import run_cli
from tests.test_design_study import SMALL, _doc

VALUES = np.array([9.0, 10.0, 10.5, 12.0, 12.5, np.nan, np.inf, -np.inf])


@pytest.mark.parametrize(
    ("bounds", "expected"),
    [
        ({"min": 10.0}, [False, True, True, True, True, False, False, False]),
        ({"max": 12.0}, [True, True, True, True, False, False, False, False]),
        ({"min": 10.0, "max": 12.0}, [False, True, True, True, False, False, False, False]),
        ({"min": 10.5, "max": 10.5}, [False, False, True, False, False, False, False, False]),
    ],
)
def test_met_for_min_max_and_both_bounds_included_undefined_never(bounds, expected):
    met = Constraint("wsi_deg", **bounds).met(VALUES)
    assert met.dtype == bool and met.tolist() == expected


def _study(constraints: str, rule: str = "max:gsi_kn_per_um"):
    text = SMALL.format(wsi_min=10.0).replace("wsi_deg = { min = 10.0 }", constraints)
    return read_study(_doc(text.replace('rule = "max:gsi_kn_per_um"', f'rule = "{rule}"')), source="test")


def test_constraints_met_labels_and_values_per_constraint():
    study = _study("wsi_deg = { min = 10.0 }\npeak_leg_force_n = { max = 3000.0 }\n"
                   "home_height_mm = { min = 600.0, max = 650.0 }")
    values = {
        "wsi_deg": np.array([9.0, 10.0, 20.0, np.nan]),
        "peak_leg_force_n": np.array([3000.0, 3000.5, 2500.0, 2000.0]),
        "home_height_mm": np.array([650.0, 599.0, 620.0, 651.0]),
    }
    met = constraints_met(study, values)
    assert list(met) == ["wsi_deg >= 10", "peak_leg_force_n <= 3000", "home_height_mm >= 600 and home_height_mm <= 650"]
    assert met["wsi_deg >= 10"].tolist() == [False, True, True, False]
    assert met["peak_leg_force_n <= 3000"].tolist() == [True, False, True, True]
    assert met["home_height_mm >= 600 and home_height_mm <= 650"].tolist() == [True, False, True, False]


def test_the_selection_skips_the_best_design_above_a_max():
    """Highest GSI wins among the designs that meet every constraint; the stiffest is too tall."""
    study = _study("wsi_deg = { min = 10.0 }\nhome_height_mm = { max = 640.0 }")
    n = 4
    values = {name: np.full(n, 1.0) for name in study.surrogate_outputs()}
    values.update({
        "gsi_kn_per_um": np.array([1.5, 1.2, 1.4, 1.3]),
        "home_height_mm": np.array([660.0, 600.0, 640.0, 641.0]),  # 640 meets the max, 641 does not
        "wsi_deg": np.array([15.0, 15.0, 15.0, 15.0]),
        "peak_leg_force_n": np.array([3000.0, 3000.0, 3000.0, 3000.0]),
    })
    ver = verify_designs(study, values)
    assert ver.feasible.tolist() == [False, True, True, False]
    assert ver.violations == {"wsi_deg >= 10": 0, "home_height_mm <= 640": 2}
    assert select_verified(study, values, ver.feasible) == 2


@pytest.mark.slow
def test_design_selects_the_stiffest_design_under_a_height_limit(tmp_path):
    """``home_height_mm <= 627`` (the median home height of the study's 60 samples) decides the
    selection: without it the study selects a 664 mm design; with it the stiffest design that
    meets every constraint under the full model, checked here from the raw index values."""
    limit = 627.0
    (tmp_path / "s.toml").write_text(
        SMALL.format(wsi_min=10.0).replace("wsi_deg = { min = 10.0 }",
                                           f"wsi_deg = {{ min = 10.0 }}\nhome_height_mm = {{ max = {limit} }}"),
        encoding="utf-8",
    )
    r = run_cli("design", "--study", "s.toml", "--out", "run", "-q", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    sel = json.loads((tmp_path / "run" / "selected.json").read_text(encoding="utf-8"))
    label = f"home_height_mm <= {limit:g}"
    assert sel["status"] == "selected"
    assert sel["constraints_met"] == {"wsi_deg >= 10": True, label: True}
    assert sel["indices"]["home_height_mm"] <= limit
    with open(tmp_path / "run" / "03_verification" / "front.csv", encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    assert rows
    for row in rows:  # the verification's columns are the raw comparisons
        height, wsi = float(row["home_height_mm"]), float(row["wsi_deg"])
        assert row[f"meets: {label}"] == ("true" if height <= limit else "false")
        assert row["meets_all"] == ("true" if height <= limit and wsi >= 10.0 else "false")
    feasible = [float(row["gsi_kn_per_um"]) for row in rows
                if float(row["home_height_mm"]) <= limit and float(row["wsi_deg"]) >= 10.0]
    assert sel["indices"]["gsi_kn_per_um"] == max(feasible)
    # the limit binds: the samples hold stiffer designs that meet the WSI constraint but are taller
    with open(tmp_path / "run" / "01_samples" / "samples.csv", encoding="utf-8") as fh:
        samples = list(csv.DictReader(fh))
    taller = [s for s in samples if float(s["gsi_kn_per_um"]) > sel["indices"]["gsi_kn_per_um"]
              and float(s["wsi_deg"]) >= 10.0]
    assert taller and all(float(s["home_height_mm"]) > limit for s in taller)


def test_selection_document_reports_the_constraints_of_the_selected_design():
    study = _study("wsi_deg = { min = 10.0 }\nhome_height_mm = { max = 640.0 }")
    X = study.space.lhs(2, 0)
    values = {name: np.array([1.0, 1.0]) for name in INDICES}
    values.update({"gsi_kn_per_um": np.array([1.5, 1.2]), "home_height_mm": np.array([660.0, 630.0]),
                   "wsi_deg": np.array([15.0, 15.0])})
    doc = selection_document(study, X, values)
    assert doc["status"] == "selected" and doc["front_index"] == 1
    assert doc["constraints_met"] == {"wsi_deg >= 10": True, "home_height_mm <= 640": True}
