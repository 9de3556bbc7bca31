"""The physical rig at the command line (SPEC §11): ``hexaload pose``, ``evaluate`` with leg
bodies, and bad rig input refused with the parameter, the allowed range and the value."""

from __future__ import annotations

import json

import numpy as np
import pytest

from hexaload.model import Design, Rig, loading_pose, mechanism
from hexaload.model.bodies import clearances
from hexaload.model.statics import static_leg_forces
from tests.conftest import run_cli

RIG_TOML = """[rig]
barrel_diameter = 160.0
bore_diameter = 100.0
rod_diameter = 70.0
loading_rod_diameter = 60.0
moving_mass = 400.0
moving_com = [30.0, -15.0, 120.0]
barrel_mass = 25.0
rod_mass = 15.0
gravity = [0.5, 0.0, -9.8]
test_force_sense = "both"
"""


def test_pose_json_equals_the_model(tmp_path):
    (tmp_path / "rig.toml").write_text(RIG_TOML, encoding="utf-8")
    r = run_cli("pose", "--design", "paper-optimum", "--rig", "rig.toml", "--phi", "40", "--psi", "12", "--json", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    doc = json.loads(r.stdout)
    rig = Rig.from_toml(tmp_path / "rig.toml")
    mech = mechanism(Design.from_name("paper-optimum"), rig)
    p, R = loading_pose(mech, np.deg2rad(12.0), np.deg2rad(40.0))
    np.testing.assert_allclose(doc["position_mm"], p, rtol=1e-15, atol=1e-12)
    np.testing.assert_allclose(doc["rotation"], R, atol=1e-15)
    np.testing.assert_allclose(doc["leg_forces_n"]["push"], static_leg_forces(mech, p, R, rig.test_force), rtol=1e-13)
    np.testing.assert_allclose(doc["leg_forces_n"]["pull"], static_leg_forces(mech, p, R, -rig.test_force), rtol=1e-13)
    np.testing.assert_allclose(list(doc["clearances_mm"].values()), clearances(mech, p, R), rtol=1e-13)
    assert len(doc["clearances_mm"]) == 72 and doc["min_clearance_pair"] in doc["clearances_mm"]
    np.testing.assert_allclose(np.linalg.norm(np.subtract(doc["platform_joints_mm"], doc["base_joints_mm"]), axis=1),
                               doc["leg_lengths_mm"], rtol=1e-14)
    assert set(doc["conditions"]) == {"leg_too_short", "leg_too_long", "u_joint", "s_joint", "leg_interference",
                                      "singular", "bodies_fit"}
    assert doc["feasible"] is all(c["ok"] for c in doc["conditions"].values())
    from hexaload.model.statics import axial_stiffness

    assert doc["axial_stiffness_kn_per_um"] == pytest.approx(float(axial_stiffness(mech, p, R)), rel=1e-13)
    assert doc["axial_stiffness_kn_per_um"] <= doc["lsi_kn_per_um"]
    assert len(doc["critical_load_n"]) == 6 and set(doc["buckling_margin"]) == {"push", "pull"}


def test_pose_names_the_failing_conditions(tmp_path):
    (tmp_path / "rig.toml").write_text("[rig]\nbarrel_diameter = 400.0\n", encoding="utf-8")
    r = run_cli("pose", "--rig", "rig.toml", "--json", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    doc = json.loads(r.stdout)
    assert not doc["feasible"] and not doc["conditions"]["leg_interference"]["ok"]
    assert "leg1/barrel - leg2/barrel" in doc["conditions"]["leg_interference"]["pairs"]
    text = run_cli("pose", "--rig", "rig.toml", cwd=tmp_path)
    assert text.returncode == 0 and "INFEASIBLE" in text.stdout and "leg_interference" in text.stdout


def test_evaluate_shows_the_new_indices_and_names_the_pair(tmp_path):
    (tmp_path / "rig.toml").write_text("[rig]\nbarrel_diameter = 400.0\n", encoding="utf-8")
    r = run_cli("evaluate", "--design", "baseline", "--rig", "rig.toml", "--json", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    doc = json.loads(r.stdout)
    assert doc["wsi_deg"] == 0.0 and doc["wsi_limit"]["constraint"] == "leg_interference"
    assert doc["wsi_limit"]["pair"].count("barrel") == 2
    for key in ("min_leg_clearance_mm", "peak_push_force_n", "peak_pull_force_n"):
        assert key in doc and doc[key] is None  # no cap: undefined (strict JSON null)
    table = run_cli("evaluate", cwd=tmp_path)
    assert table.returncode == 0 and "push / pull (N)" in table.stdout and "min clearance (mm)" in table.stdout


@pytest.mark.parametrize(
    "lines, message",
    [
        ("moving_mass = -1.0", "moving_mass must lie in [0, 1e+06] kg, got -1"),
        ("barrel_mass = nan", "barrel_mass must lie in [0, 100000] kg, got nan"),
        ("rod_diameter = -5.0", "rod_diameter must lie in [0, 5000] mm, got -5"),
        ("barrel_length = 0.0", "barrel_length must lie in (0, 10000] mm, got 0"),
        ("barrel_diameter = 100.0\nbore_diameter = 100.0", "bore_diameter must be smaller than barrel_diameter (100.0 mm), got 100.0"),
        ("barrel_diameter = 160.0\nbore_diameter = 100.0\nrod_diameter = 100.0",
         "rod_diameter must be smaller than bore_diameter (100.0 mm), got 100.0"),
        ("gravity = [0.0, -9.81]", "gravity must be 3 numbers [x, y, z] in m/s², got [0.0, -9.81]"),
        ('gravity = "down"', "gravity must be 3 numbers [x, y, z] in m/s², got 'down'"),
        ('test_force_sense = "pushpull"', "test_force_sense must be 'push', 'pull' or 'both', got 'pushpull'"),
        ("moving_com = [0.0, 0.0, 1e9]", "moving_com_z must lie in [-10000, 10000] mm, got 1000000000.0"),
        # the hydraulic leg (SPEC §11.3)
        ('leg_model = "hydrolic"', "leg_model must be 'rigidity' or 'hydraulic', got 'hydrolic'"),
        ('leg_model = "hydraulic"', "leg_model 'hydraulic' needs barrel_diameter, bore_diameter, rod_diameter > 0 mm"),
        ("youngs_modulus = 0.0", "youngs_modulus must lie in (0, 1e+07] N/mm², got 0"),
        ("dead_volume = -1.0", "dead_volume must lie in (0, 1e+12] mm³, got -1"),
        ("oil_bulk_modulus = -1400.0", "oil_bulk_modulus must lie in (0, 1e+06] N/mm², got -1400"),
        ("u_joint_stiffness = -2.0", "u_joint_stiffness must lie in [0, 1e+06] kN/µm, got -2"),
    ],
)
def test_bad_physical_rig_input_exits_2_naming_the_parameter(tmp_path, lines, message):
    (tmp_path / "rig.toml").write_text(f"[rig]\n{lines}\n", encoding="utf-8")
    (tmp_path / "designs.csv").write_text("rod_length,theta_platform,theta_base,radius_ratio,stroke\n300,25,25,0.9,350\n", encoding="utf-8")
    r = run_cli("evaluate", "--rig", "rig.toml", "--designs", "designs.csv", "--out", "out.csv", cwd=tmp_path)
    assert r.returncode == 2
    assert message in r.stderr, r.stderr
    assert "Traceback" not in r.stderr
    assert not (tmp_path / "out.csv").exists()


def test_a_barrel_longer_than_the_shortest_leg_is_refused_with_the_reason(tmp_path):
    (tmp_path / "rig.toml").write_text("[rig]\nbarrel_length = 460.0\n", encoding="utf-8")
    r = run_cli("evaluate", "--design", "baseline", "--rig", "rig.toml", cwd=tmp_path)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert "barrel_length must be shorter than the shortest leg l_min = 450.0 mm" in r.stderr
    assert "got 460.0" in r.stderr


def test_pose_bad_angles_exit_2(tmp_path):
    r = run_cli("pose", "--psi", "95", cwd=tmp_path)
    assert r.returncode == 2 and "psi must be a number in [0, 90) deg, got 95.0" in r.stderr
