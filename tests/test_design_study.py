"""Design studies: the study file, the design space, the generic problem and `hexaload design`."""

from __future__ import annotations

import json

import numpy as np
import pytest

from hexaload.model import Rig, compute_indices
from hexaload.model.design_space import DesignSpace
from hexaload.optimisation.design_problem import (
    UNDEFINED_CONSTRAINT,
    Constraint,
    DesignFullModelProblem,
    Objective,
    evaluate_space,
)
from hexaload.studies.study_file import load_study, read_study, study_template
from tests.conftest import run_cli
from tests.folders import assert_same_folder

SMALL = """
[study]
name = "small"
seed = 3

[rig]
test_force = 12000.0

[design_space]
rod_length = [350.0, 700.0]
theta_platform = [20.0, 35.0]
theta_base = [20.0, 35.0]
radius_ratio = 0.9
stroke = 400.0
base_radius = [500.0, 650.0]

[objectives]
gsi_kn_per_um = "max"
peak_leg_force_n = "min"

[constraints]
wsi_deg = {{ min = {wsi_min} }}

[search]
samples = 60
pop = 12
gen = 4
refine_rounds = 1
folds = 3

[selection]
rule = "max:gsi_kn_per_um"
reference = "baseline"
"""


def _doc(text: str) -> dict:
    import tomllib

    return tomllib.loads(text)


# ---------------------------------------------------------------------------------------------
# The study file


def test_template_and_paper_study_validate():
    st = read_study(_doc(study_template()), source="template")
    assert st.space.free == ("rod_length", "theta_platform", "theta_base", "radius_ratio", "base_radius")
    assert st.space.genes == {"stroke": 350.0}
    assert [o.index for o in st.objectives] == ["gsi_kn_per_um", "min_lsi_kn_per_um", "peak_leg_force_n"]
    paper = load_study("paper")
    assert paper.is_paper and paper.space.is_paper and paper.rig == Rig()
    assert paper.eta_index() == "gsi_kn_per_um"


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda d: d.update(extra={}), "unknown table(s) extra"),
        (lambda d: d["search"].update(population=10), "unknown key(s) population"),
        (lambda d: d["search"].update(samples="100"), "samples"),
        (lambda d: d["search"].update(samples=5), "samples"),
        (lambda d: d["objectives"].update(stiffness="max"), "objective index must be one of"),
        (lambda d: d["objectives"].update(gli="maximise"), "sense of objective gli must be one of max, min"),
        (lambda d: d["constraints"].update(gli={}), "needs min, max or both"),
        (lambda d: d["constraints"].update(gli={"minimum": 2.0}), "unknown key(s) minimum"),
        (lambda d: d["design_space"].update(rod_length=[700.0, 400.0]), "rod_length range must have low < high"),
        (lambda d: d["design_space"].update(rod_length=[-5.0, 400.0]), "rod_length"),
        (lambda d: d["design_space"].update(leg_length=[1.0, 2.0]), "unknown variable(s) leg_length"),
        (lambda d: d["design_space"].pop("stroke"), "missing stroke"),
        (lambda d: d["rig"].update(base_radius=600.0), "base_radius appear(s) in both [rig] and [design_space]"),
        (lambda d: d["search"].update(eta={"rod_length": 3.0}), "one value per free variable"),
        (lambda d: d["search"].update(eta="sensitivity:gli"), "gli is not an objective or constrained index"),
        (lambda d: d["selection"].update(rule="max:stiffness"), "unknown index 'stiffness'"),
        (lambda d: d["selection"].update(rule="best"), "rule must be 'compromise'"),
        (lambda d: d["selection"].update(reference="optimum"), "reference: a built-in design"),
        (lambda d: d["rig"].update(test_force=-1.0), "test_force"),
    ],
)
def test_study_file_errors_name_the_key(edit, message):
    doc = _doc(SMALL.format(wsi_min=10.0))
    edit(doc)
    with pytest.raises(ValueError) as exc:
        read_study(doc, source="s.toml")
    assert message in str(exc.value)
    assert str(exc.value).startswith("s.toml")


def test_cli_study_init_check_and_bad_file(tmp_path):
    r = run_cli("study", "init", "--out", "my_study.toml", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    r = run_cli("study", "check", "my_study.toml", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "free variables:" in r.stdout and "base_radius in [450.0, 700.0]" in r.stdout
    assert "fixed genes: stroke = 350.0" in r.stdout and "peak_push_force_n <= 15000.0" in r.stdout
    assert "min_leg_clearance_mm >= 10.0" in r.stdout and "barrel_diameter = 160.0" in r.stdout
    r = run_cli("study", "init", "--out", "my_study.toml", cwd=tmp_path)
    assert r.returncode == 2 and "--overwrite" in r.stderr
    bad = tmp_path / "bad.toml"
    bad.write_text(SMALL.format(wsi_min=10.0).replace('samples = 60', 'samples = "60"'), encoding="utf-8")
    r = run_cli("design", "--study", "bad.toml", "--out", "run", cwd=tmp_path)
    assert r.returncode == 2 and "[search]" in r.stderr and "samples" in r.stderr and "Traceback" not in r.stderr
    assert not (tmp_path / "run").exists()


# ---------------------------------------------------------------------------------------------
# The design space and the problem


def test_promoted_rig_gene_equals_the_same_value_in_the_rig():
    space = DesignSpace.from_mapping(
        {"rod_length": [300.0, 800.0], "theta_platform": 25.0, "theta_base": 25.0, "radius_ratio": 0.9,
         "stroke": 350.0, "base_radius": [450.0, 700.0]},
        Rig(test_force=15000.0),
    )
    X = space.lhs(6, 0)
    got = evaluate_space(space, X)
    for i, (rod, radius) in enumerate(X):
        rig = Rig(test_force=15000.0, base_radius=float(radius))
        one = compute_indices(np.array([rod, 25.0, 25.0, 0.9, 350.0]), rig)
        assert got["wsi_deg"][i] == float(one.wsi_deg)
        assert got["gsi_kn_per_um"][i] == float(one.gsi_kn_per_um)
        assert got["peak_leg_force_n"][i] == float(one.peak_leg_force_n)
    assert space.full_rig(X[2]).base_radius == X[2, 1]


def test_design_problem_signs_constraints_and_undefined_designs():
    space = DesignSpace.from_mapping(
        {"rod_length": [300.0, 800.0], "theta_platform": [15.0, 40.0], "theta_base": 25.0, "radius_ratio": 0.9,
         "stroke": 350.0}
    )
    problem = DesignFullModelProblem(
        space, [Objective("gsi_kn_per_um", "max"), Objective("peak_leg_force_n", "min")],
        [Constraint("wsi_deg", min=20.0), Constraint("peak_leg_force_n", max=6000.0)],
    )
    assert problem.constraint_names == ("wsi_deg_below_min", "peak_leg_force_n_above_max", UNDEFINED_CONSTRAINT)
    values = np.array([[1.2, 5000.0, 22.0], [1.1, 7000.0, 18.0], [np.nan, np.nan, 0.0]])  # needed: gsi, peak, wsi
    assert problem.needed == ("gsi_kn_per_um", "peak_leg_force_n", "wsi_deg")
    F, G = problem.columns(values)
    np.testing.assert_array_equal(F, [[-1.2, 5000.0], [-1.1, 7000.0], [0.0, 0.0]])
    np.testing.assert_array_equal(G, [[-2.0, -1000.0, 0.0], [2.0, 1000.0, 0.0], [0.0, 0.0, 1.0]])
    X = space.lhs(4, 1)
    out = problem.evaluate(X, return_as_dictionary=True)
    full = evaluate_space(space, X, names=problem.needed)
    np.testing.assert_array_equal(-out["F"][:, 0], full["gsi_kn_per_um"])
    np.testing.assert_array_equal(out["G"][:, 0], 20.0 - full["wsi_deg"])


# ---------------------------------------------------------------------------------------------
# `hexaload design`


@pytest.mark.slow
def test_design_pipeline_selects_a_verified_design_and_resumes(tmp_path):
    (tmp_path / "s.toml").write_text(SMALL.format(wsi_min=10.0), encoding="utf-8")
    r = run_cli("design", "--study", "s.toml", "--out", "run", "-q", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    sel = json.loads((tmp_path / "run" / "selected.json").read_text())
    assert sel["status"] == "selected"
    assert set(sel["genes"]) == {"rod_length", "theta_platform", "theta_base", "radius_ratio", "stroke"}
    assert sel["genes"]["stroke"] == 400.0 and sel["genes"]["radius_ratio"] == 0.9  # fixed genes never move
    assert sel["rig"]["test_force"] == 12000.0 and 500.0 <= sel["rig"]["base_radius"] <= 650.0
    assert sel["rig"]["base_radius"] == sel["variables"]["base_radius"]
    assert sel["constraints_met"] == {"wsi_deg >= 10": True}
    assert sel["indices"]["wsi_deg"] >= 10.0
    # the selected design's indices are the full model's, for its own rig
    check = compute_indices(np.array([sel["genes"][g] for g in ("rod_length", "theta_platform", "theta_base",
                                                                  "radius_ratio", "stroke")]), Rig(**sel["rig"]))
    assert sel["indices"]["gsi_kn_per_um"] == float(check.gsi_kn_per_um)
    assert sel["indices"]["peak_leg_force_n"] * sel["indices"]["gli"] == pytest.approx(12000.0, rel=1e-12)
    # the rule: the highest GSI among the verified front designs that meet every constraint
    import csv

    with open(tmp_path / "run" / "03_verification" / "front.csv", encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    feas = [float(row["gsi_kn_per_um"]) for row in rows if row["meets_all"] == "true"]
    assert sel["indices"]["gsi_kn_per_um"] == max(feas)
    assert all(float(row["stroke"]) == 400.0 for row in rows)
    assert (tmp_path / "run" / "05_campaign" / "plan.csv").is_file()
    assert "reference (baseline)" in (tmp_path / "run" / "report.md").read_text()
    # a warm pool of two workers gives the same files as the serial run
    r = run_cli("design", "--study", "s.toml", "--out", "pooled", "--scheduler", "local:2", "-q", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert_same_folder(tmp_path / "pooled", tmp_path / "run")
    r = run_cli("design", "--study", "s.toml", "--out", "run", cwd=tmp_path)
    assert r.returncode == 0 and r.stderr.count("[ skip]") == 5
    (tmp_path / "other.toml").write_text(SMALL.format(wsi_min=12.0), encoding="utf-8")
    r = run_cli("design", "--study", "other.toml", "--out", "run", cwd=tmp_path)
    assert r.returncode == 2 and "another design study" in r.stderr


@pytest.mark.slow
def test_design_infeasible_study_says_so_and_exits_4(tmp_path):
    (tmp_path / "s.toml").write_text(SMALL.format(wsi_min=80.0).replace("refine_rounds = 1", "refine_rounds = 0"),
                                     encoding="utf-8")
    r = run_cli("design", "--study", "s.toml", "--out", "run", "-q", cwd=tmp_path)
    assert r.returncode == 4, r.stderr
    assert "wsi_deg >= 80" in r.stderr
    sel = json.loads((tmp_path / "run" / "selected.json").read_text())
    assert sel["status"] == "no design meets every constraint" and sel["selected"] is None
    assert sel["most_violated_constraint"] == "wsi_deg >= 80"
    assert not (tmp_path / "run" / "05_campaign" / "plan.csv").exists()


@pytest.mark.slow
def test_every_stage_takes_the_study(tmp_path):
    (tmp_path / "s.toml").write_text(SMALL.format(wsi_min=10.0), encoding="utf-8")
    r = run_cli("sample", "--study", "s.toml", "--n", "60", "--seed", "3", "--out", "train.csv", "-q", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    import csv

    with open(tmp_path / "train.csv", encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 60 and {"base_radius", "stroke", "peak_leg_force_n", "min_lsi_kn_per_um"} <= set(rows[0])
    assert {float(row["stroke"]) for row in rows} == {400.0} and {float(row["radius_ratio"]) for row in rows} == {0.9}
    # the same designs and values as the pipeline's sample stage (same seed, same size)
    st = load_study(tmp_path / "s.toml")
    X = st.space.lhs(60, 3)
    np.testing.assert_array_equal([float(row["base_radius"]) for row in rows], X[:, st.space.free.index("base_radius")])
    r = run_cli("fit", "--study", "s.toml", "--train", "train.csv", "--out", "models", "-q", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "gsi_kn_per_um" in r.stdout and (tmp_path / "models" / "cv.csv").is_file()
    r = run_cli("sensitivity", "--study", "s.toml", "--models", "models", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    eta = json.loads((tmp_path / "models" / "eta.json").read_text())
    assert eta["variables"] == list(st.space.free) and eta["index"] == "gsi_kn_per_um"
    assert sum(eta["eta"]) == pytest.approx(20.0)
    r = run_cli("optimize", "--study", "s.toml", "--models", "models", "--seed", "1", "--pop", "12", "--gen", "3",
                "--out", "run", "-q", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    cfg = json.loads((tmp_path / "run" / "run.json").read_text())["config"]
    assert cfg["eta_c"] == eta["eta"] and cfg["labels"]["variables"] == list(st.space.free)
    assert cfg["labels"]["constraints"] == ["wsi_deg_below_min", "indices_undefined"]
    r = run_cli("select", "--study", "s.toml", "--run", "run", "--out", "sel", cwd=tmp_path)
    assert r.returncode in (0, 3), r.stderr
    sel = json.loads((tmp_path / "sel" / "selected.json").read_text())
    if r.returncode == 0:
        assert sel["status"] == "selected" and sel["constraints_met"] == {"wsi_deg >= 10": True}
        r = run_cli("campaign", "plan", "--selected", "sel/selected.json", "--out", "plan.csv", cwd=tmp_path)
        assert r.returncode == 0, r.stderr
        info = json.loads((tmp_path / "plan.csv.run.json").read_text())["config"]
        assert info["rig"]["base_radius"] == sel["rig"]["base_radius"]
    else:
        assert sel["status"] == "no design meets every constraint"
    r = run_cli("refine", "--study", "s.toml", "--train", "train.csv", "--rounds", "1", "--out", "ref", "-q", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "ref" / "round_0" / "front_full.csv").is_file()
    r = run_cli("optimize", "--study", "s.toml", "--models", "models", "--eta", "models/cv.csv", "--seed", "1",
                "--out", "run2", "-q", cwd=tmp_path)
    assert r.returncode == 2 and "Traceback" not in r.stderr
