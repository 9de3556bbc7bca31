"""The finite-element check (issue 19 item 3): the rig as a PyNite frame against hexaload's model.

With the model's physics (no weight, the legs loaded axially only) the frame's stiffness along n at
Q must equal :func:`hexaload.model.statics.axial_stiffness` and its actuator forces the model's
statics; with weight its leg forces must still be the model's (SPEC §11.2) and its leg bending
that of a simply supported beam worked by hand. Bad input: no extra, an unstable frame.
"""

from __future__ import annotations

import json
import math
import sys

import numpy as np
import pytest

from hexaload.model import Design, Rig, compute_indices, loading_pose, mechanism
from hexaload.model.design import Joints
from hexaload.model.kinematics import leg_vectors
from hexaload.model.legs import leg_sections
from hexaload.model.statics import axial_stiffness, static_leg_forces
from hexaload.studies.fe_check import (
    INSTALL_HINT,
    FeExtraMissing,
    UnstableFrame,
    build_frame,
    fe_available,
    fe_check,
    solve_frame,
)
from tests.conftest import random_designs
from tests.hostile import cli

pytestmark = pytest.mark.skipif(not fe_available(), reason="PyNiteFEA (the extra [fe]) is not installed")

#: The hydraulic rig of tests/test_stiffness.py: Ø100 bore, Ø70 rod in Ø160 barrels, 0.5 l dead
#: volume per chamber, 5 kN/µm joints, a Ø60 loading rod and a 2 kN/µm load cell.
HYDRAULIC = Rig(
    leg_model="hydraulic", barrel_diameter=160.0, bore_diameter=100.0, rod_diameter=70.0, loading_rod_diameter=60.0,
    dead_volume=5e5, u_joint_stiffness=5.0, s_joint_stiffness=5.0, load_cell_stiffness=2.0,
)
#: The rigidity model with a loading rod and a load cell in series, so both series terms are exercised.
RIGIDITY = Rig(loading_rod_diameter=40.0, load_cell_stiffness=1.5)
#: Masses, an off-axis centre of mass and a tilted gravity (a rig on a sloping floor).
HEAVY = HYDRAULIC.model_copy(update={
    "moving_mass": 150.0, "moving_com": (15.0, -25.0, 40.0), "barrel_mass": 30.0, "rod_mass": 12.0,
    "gravity": (0.8, -1.2, -9.7),
})


def _three_designs() -> list[np.ndarray]:
    extra = random_designs(np.random.default_rng(11), 1)[0]
    return [Design.from_name("baseline").to_array(), Design.from_name("paper-optimum").to_array(), extra]


def _random_cap_poses(mech, rng: np.random.Generator, n: int) -> list[tuple[float, float]]:
    """``n`` loading directions uniform in area over the design's cap ψ <= WSI (rad)."""
    wsi = math.radians(float(compute_indices(mech).wsi_deg))
    assert wsi > math.radians(5.0)
    u = rng.random(n)
    psi = np.arccos(1.0 - u * (1.0 - math.cos(wsi)))
    phi = rng.uniform(0.0, 2.0 * math.pi, n)
    return list(zip(psi.tolist(), phi.tolist(), strict=True))


@pytest.mark.parametrize("rig", [RIGIDITY, HYDRAULIC], ids=["rigidity", "hydraulic"])
def test_frame_stiffness_at_q_equals_the_model_at_random_poses(rig):
    """21 random poses of three designs per leg model: the frame's stiffness along n at Q is the
    model's to 1e-4 relative, and the actuator forces are J^-T f (n, 0)."""
    rng = np.random.default_rng(2024)
    checked = 0
    for x in _three_designs():
        mech = mechanism(x, rig)
        for psi, phi in _random_cap_poses(mech, rng, 7):
            p, R = loading_pose(mech, psi, phi)
            force = float(rig.test_force)
            res = solve_frame(build_frame(mech, p, R, force, self_weight=False))
            k_model = float(axial_stiffness(mech, p, R))
            assert res.axial_stiffness_kn_per_um == pytest.approx(k_model, rel=1e-4)
            F = static_leg_forces(mech, p, R, force)  # no mass in the rig: J^-T f (n, 0)
            np.testing.assert_allclose(res.leg_forces_n, F, rtol=0, atol=1e-6 * force)
            assert res.deflection_um == pytest.approx(force / (k_model * 1e6) * 1e3, rel=1e-4)
            checked += 1
    assert checked >= 20


def test_leg_forces_with_weight_are_the_model_statics():
    """Masses, an off-axis centre of mass, a tilted gravity, push and pull: the actuator forces of
    the frame (test force and weight) equal SPEC §11.2's ``J^T F = f (n, 0) - W_g``."""
    rng = np.random.default_rng(5)
    mech = mechanism(Design.from_name("paper-optimum"), HEAVY)
    for (psi, phi), force in zip(_random_cap_poses(mech, rng, 3), (1e4, -1e4, 3e3), strict=True):
        p, R = loading_pose(mech, psi, phi)
        res = solve_frame(build_frame(mech, p, R, force))
        np.testing.assert_allclose(res.leg_forces_n, static_leg_forces(mech, p, R, force), rtol=0, atol=1e-6 * 1e4)
        # the weight changes the forces, so the comparison above is not the test force's alone
        assert np.max(np.abs(res.leg_forces_n - res.leg_forces_test_n)) > 50.0
        assert res.axial_stiffness_kn_per_um == pytest.approx(float(axial_stiffness(mech, p, R)), rel=1e-4)


def _simply_supported_moment(x, length, c, stroke, w_barrel, w_rod):
    """Bending moment of a pinned-pinned beam [0, length] under w_barrel on [0, c] and w_rod on
    [length - stroke, length] (N/mm), at x (mm from B)."""
    a = length - stroke
    W_b, W_r = w_barrel * c, w_rod * stroke
    R_B = (W_b * (length - c / 2) + W_r * (stroke / 2)) / length
    x = np.asarray(x, dtype=float)
    barrel = np.where(x < c, w_barrel * x**2 / 2, W_b * (x - c / 2))
    rod = np.where(x > a, w_rod * (x - a) ** 2 / 2, 0.0)
    return R_B * x - barrel - rod


def test_leg_bending_under_weight_is_a_simply_supported_beam_by_hand():
    """Home pose, default centres of mass (barrel c/2 from B, rod stroke/2 from A): each leg is a
    pinned-pinned beam under its barrel's weight on [0, c] and its rod's on [l - stroke, l]."""
    rig = HYDRAULIC.model_copy(update={"barrel_mass": 30.0, "rod_mass": 12.0})
    mech = mechanism(Design.from_name("baseline"), rig)  # stroke 350
    p, R = loading_pose(mech, 0.0, 0.0)
    res = solve_frame(build_frame(mech, p, R, 1e4))
    v = leg_vectors(mech, p, R)
    length = np.linalg.norm(v, axis=-1)
    s = v / length[:, None]
    g = np.array([0.0, 0.0, -9.81])
    c = float(mech.barrel_length)
    sec = leg_sections(mech)
    E = 2.1e5
    fibre_barrel = 80.0 / (float(sec["EI_b"]) / E)
    fibre_rod = 35.0 / (float(sec["EI_r"]) / E)
    for i in range(6):
        g_across = float(np.linalg.norm(g - (g @ s[i]) * s[i]))
        args = (length[i], c, 350.0, 30.0 * g_across / c, 12.0 * g_across / 350.0)
        # the frame's values where it found them are the hand's, and they are the maxima
        at, at_stress = float(res.moment_at_mm[i]), float(res.stress_at_mm[i])
        assert res.max_bending_moment_n_mm[i] == pytest.approx(float(_simply_supported_moment(at, *args)), rel=1e-6)
        fibre = fibre_barrel if at_stress < c else fibre_rod
        assert res.max_bending_stress_mpa[i] == pytest.approx(float(_simply_supported_moment(at_stress, *args)) * fibre,
                                                              rel=1e-6)
        grid = np.linspace(0.0, length[i], 20001)
        moment = _simply_supported_moment(grid, *args)
        stress = moment * np.where(grid < c, fibre_barrel, fibre_rod)
        assert res.max_bending_moment_n_mm[i] == pytest.approx(float(moment.max()), rel=1e-3)
        assert res.max_bending_stress_mpa[i] == pytest.approx(float(stress.max()), rel=1e-3)
        assert res.max_bending_stress_mpa[i] > 0.1  # MPa: a real load, not a vanishing one
    assert res.weight_deflection_um != 0.0


# ---------------------------------------------------------------------------------------------
# the check of a design, the command, bad input


def test_fe_check_poses_and_the_dense_search():
    res = fe_check(Design.from_name("baseline"), HEAVY, label="baseline")
    keys = [r["key"] for r in res.poses]
    assert keys == ["home", "wsi_limit", "least_axial_stiffness", "least_buckling_margin"]
    dense = res.search["dense_search"]
    # both pose sets hold the boundary ring, where this design's least stiffness and margin lie
    assert dense["least_axial_stiffness"]["psi_deg"] == pytest.approx(res.search["wsi_deg"], rel=1e-12)
    assert dense["least_axial_stiffness"]["value"] == pytest.approx(res.search["kernel_min_axial_stiffness_kn_per_um"],
                                                                     rel=1e-9)
    assert dense["least_buckling_margin"]["value"] == pytest.approx(res.search["kernel_min_buckling_margin"], rel=1e-9)
    least = next(r for r in res.poses if r["key"] == "least_axial_stiffness")
    assert least["frame"]["axial_stiffness_kn_per_um"] == min(r["frame"]["axial_stiffness_kn_per_um"] for r in res.poses)
    for r in res.poses:
        assert abs(r["difference"]["axial_stiffness_relative"]) < 1e-4
        assert r["difference"]["leg_force_max_abs_n"] < 1e-2
        assert all(v is not None and v > 0 for v in r["frame"]["max_bending_stress_mpa"])
    doc = res.to_dict()
    json.dumps(doc, allow_nan=False)  # strict JSON
    md = res.markdown()
    assert "| least buckling margin |" in md and "What the frame adds" in md


def test_verify_fe_command_writes_the_check_and_its_report(tmp_path):
    (tmp_path / "rig.toml").write_text(HEAVY.to_toml(), encoding="utf-8")
    out = tmp_path / "fe"
    r = cli("verify", "--fe", "--design", "paper-optimum", "--rig", tmp_path / "rig.toml", "--out", out)
    assert r.code == 0, r.err
    assert "largest relative difference" in r.out
    doc = json.loads((out / "fe.json").read_text(encoding="utf-8"))
    assert doc["format"] == "hexaload.fe-check" and doc["leg_model"] == "hydraulic"
    assert doc["design"] == Design.from_name("paper-optimum").model_dump()
    assert len(doc["poses"]) == 4
    page = (out / "report.html").read_text(encoding="utf-8")
    assert 'data-hx-section="fe-check"' in page and "The finite-element check" in page
    assert (out / "fe.md").read_text(encoding="utf-8").startswith("# The finite-element check")
    # the same design and rig from a selected.json
    sel = {"status": "selected", "genes": Design.from_name("paper-optimum").model_dump(),
           "rig": HEAVY.model_dump(mode="json")}
    (tmp_path / "selected.json").write_text(json.dumps(sel), encoding="utf-8")
    r = cli("verify", "--fe", "--selected", tmp_path / "selected.json", "--out", tmp_path / "fe2")
    assert r.code == 0, r.err
    doc2 = json.loads((tmp_path / "fe2" / "fe.json").read_text(encoding="utf-8"))
    assert doc2["poses"] == doc["poses"]


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--design", "baseline"], "choose a check: --fe"),
        (["--fe"], "give either --design"),
        (["--fe", "--design", "baseline", "--selected", "s.json"], "give either --design"),
        (["--fe", "--design", "300,25,25,0.9"], "design"),
    ],
)
def test_verify_bad_input_exits_2(tmp_path, args, message):
    r = cli("verify", *args, "--out", tmp_path / "out")
    assert r.code == 2, (r.code, r.err)
    assert message in r.err and "Traceback" not in r.err


def test_verify_without_the_extra_says_how_to_install_it(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "Pynite", None)  # import Pynite now fails, as without the extra
    assert not fe_available()
    with pytest.raises(FeExtraMissing, match="hexaload\\[fe\\]"):
        fe_check(Design.from_name("baseline"))
    r = cli("verify", "--fe", "--design", "baseline", "--out", tmp_path / "out")
    assert r.code == 2 and INSTALL_HINT in r.err and "Traceback" not in r.err
    assert not (tmp_path / "out").exists()


def _vertical_legs_rig(**extra) -> Rig:
    """Measured joints with every A_i above its B_i: at home the six legs are vertical (singular)."""
    angles = np.deg2rad([-20.0, 20.0, 100.0, 140.0, 220.0, 260.0])
    points = [(round(500.0 * math.cos(a), 3), round(500.0 * math.sin(a), 3), 0.0) for a in angles]
    return Rig(joints=Joints(base=points, platform=points), **extra)


def test_an_unstable_frame_is_a_clear_error_naming_the_design(tmp_path):
    """A wall-mounted rig (horizontal gravity) whose legs are vertical at home: nothing holds the
    platform sideways, PyNite reports the frame unstable, the command exits 2 naming the design."""
    rig = _vertical_legs_rig(moving_mass=100.0, gravity=(9.81, 0.0, 0.0))
    with pytest.raises(UnstableFrame, match="design baseline, pose home.*PyNite reports the frame unstable"):
        fe_check(Design.from_name("baseline"), rig, label="design baseline")
    (tmp_path / "rig.toml").write_text(rig.to_toml(), encoding="utf-8")
    r = cli("verify", "--fe", "--design", "baseline", "--rig", tmp_path / "rig.toml", "--out", tmp_path / "out")
    assert r.code == 2, (r.code, r.err)
    assert "design baseline" in r.err and "unstable" in r.err and "Traceback" not in r.err
    # vertical gravity: PyNite solves the frame (the load does not excite the sideways mode), the
    # model's Jacobian is singular: still a clear error, not a traceback
    with pytest.raises(UnstableFrame, match="design baseline, pose home.*singular"):
        fe_check(Design.from_name("baseline"), _vertical_legs_rig(), label="design baseline")


TINY_STUDY = """
[study]
name = "tiny-fe"
seed = 2

[rig]
leg_model = "hydraulic"
barrel_diameter = 160.0
bore_diameter = 100.0
rod_diameter = 70.0
dead_volume = 5e5
barrel_mass = 30.0
rod_mass = 12.0

[design_space]
rod_length = [300.0, 600.0]
theta_platform = [20.0, 35.0]
theta_base = 25.0
radius_ratio = 0.9
stroke = 350.0

[objectives]
gsi_kn_per_um = "max"

[constraints]
wsi_deg = { min = 8.0 }

[search]
model = "full"
samples = 20
pop = 4
gen = 1

[selection]
rule = "max:gsi_kn_per_um"
"""


@pytest.mark.slow
def test_design_runs_the_fe_check_as_a_stage_when_the_extra_is_installed(tmp_path, monkeypatch):
    """Without the extra the stage is left out with a note (and not recorded); run again with it,
    the check of the selected design is written and shown in report.html."""
    import tomllib

    from hexaload.studies.design import run_design_study
    from hexaload.studies.report import html_report
    from hexaload.studies.study_file import read_study

    study = read_study(tomllib.loads(TINY_STUDY), source="tiny")
    out = tmp_path / "run"
    with monkeypatch.context() as m:
        m.setitem(sys.modules, "Pynite", None)
        res = run_design_study(study, out, show_progress=False)
    assert res.feasible
    assert len(res.notes) == 1 and "fe_check" in res.notes[0] and INSTALL_HINT in res.notes[0]
    assert "fe_check" not in json.loads((out / "stages.json").read_text())["stages"]
    assert INSTALL_HINT in (out / "report.md").read_text()
    assert not (out / "06_fe_check").exists()
    seen = []
    res = run_design_study(study, out, show_progress=False, on_stage=lambda name, what: seen.append((name, what)))
    assert res.notes == () and ("fe_check", "done") in seen and ("campaign", "skip") in seen
    fe = res.stages["stages"]["fe_check"]["result"]
    assert fe["run"] and fe["poses"] >= 3 and fe["largest_relative_difference"] < 1e-4 and fe["max_bending_stress_mpa"] > 0
    doc = json.loads((out / "06_fe_check" / "fe.json").read_text())
    sel = json.loads((out / "selected.json").read_text())
    assert doc["design"] == sel["genes"] and doc["rig"] == sel["rig"]
    assert "## The finite-element check" in (out / "report.md").read_text()
    report = html_report(out)
    assert [s.key for s in report.sections][-1] == "fe-check"
    assert "06_fe_check" in report.html()
