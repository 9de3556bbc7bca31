"""``hexaload export`` (issues 18 and 21): glTF and STL round trips against the model and
``hexaload pose``, the MJCF through the command, and bad input refused at the boundary with
nothing written."""

from __future__ import annotations

import json
import math
import sys

import numpy as np
import pytest

from hexaload.model import BUILTIN_DESIGNS, Design, Rig, loading_pose, mechanism
from hexaload.model.kinematics import world_platform_joints
from tests.conftest import run_cli
from tests.hostile import assert_refused, cli

trimesh = pytest.importorskip("trimesh")

#: float32 mesh vertices (glTF accessors) carry ~7 digits: an axis end read from a mesh is
#: good to a few float32 ulps of its length; node matrices are JSON doubles.
F32 = float(np.finfo(np.float32).eps)

SIZED = Rig(barrel_diameter=90.0, bore_diameter=60.0, rod_diameter=40.0, moving_mass=50.0)

PART_NAMES = (
    ["base", "platform"]
    + [f"leg{i}/{p}" for i in range(1, 7) for p in ("u_joint", "barrel", "rod", "s_joint")]
    + ["loading_rod", "specimen_joint"]
)


def model_joints(design: Design, rig: Rig, phi_deg: float, psi_deg: float) -> dict[str, np.ndarray]:
    """B_i, A_i, Q, P, the barrel ends and the leg axes from the model (not the export layer)."""
    mech = mechanism(design, rig)
    p, R = loading_pose(mech, math.radians(psi_deg), math.radians(phi_deg))
    a = world_platform_joints(mech, p, R) + p
    b = mech.base_joints
    s = (a - b) / np.linalg.norm(a - b, axis=-1, keepdims=True)
    q = p + mech.rod_sign * mech.rod_length * R[:, 2]
    np.testing.assert_allclose(q, mech.specimen_point, atol=1e-9)  # the loading pose keeps Q
    return {"B": b, "A": a, "Q": q, "P": p, "mid": b + mech.barrel_length * s, "s": s}


def write_rig_toml(path, rig: Rig):
    path.write_text(rig.to_toml())
    return path


def node_matrix(scene, name: str) -> np.ndarray:
    return np.asarray(scene.graph.get(name)[0], dtype=float)


def node_extras(scene, name: str) -> dict:
    parent = scene.graph.transforms.parents[name]
    return scene.graph.transforms.edge_data[(parent, name)]["metadata"]


def mesh_axis_ends(scene, name: str) -> tuple[np.ndarray, np.ndarray]:
    """A cylinder's axis ends from its mesh (local z extent) and its node matrix."""
    T, geom = scene.graph.get(name)
    z = np.asarray(scene.geometry[geom].vertices, dtype=float)[:, 2]
    ends = np.array([[0, 0, z.min(), 1], [0, 0, z.max(), 1]]) @ np.asarray(T, dtype=float).T
    return ends[0, :3], ends[1, :3]


# -- glTF ----------------------------------------------------------------------------------
@pytest.mark.parametrize("suffix", [".glb", ".gltf"])
def test_gltf_round_trip_matches_the_model(tmp_path, suffix):
    design = Design.from_name("paper-optimum")
    phi, psi = 35.0, 12.0
    rig_file = write_rig_toml(tmp_path / "rig.toml", SIZED)
    out = tmp_path / f"rig{suffix}"
    res = cli("export", "--design", "paper-optimum", "--rig", rig_file, "--pose", f"{phi},{psi}", "--format", "gltf",
              "--out", out)  # fmt: skip
    assert res.code == 0, res.err
    scene = trimesh.load(out)
    ref = model_joints(design, SIZED, phi, psi)
    assert sorted(scene.graph.nodes_geometry) == sorted(PART_NAMES)
    mech = mechanism(design, SIZED)
    for i in range(6):
        leg = f"leg{i + 1}"
        # joint centres: the nodes' translations (JSON doubles)
        np.testing.assert_allclose(node_matrix(scene, f"{leg}/u_joint")[:3, 3], ref["B"][i], rtol=0, atol=1e-6)
        np.testing.assert_allclose(node_matrix(scene, f"{leg}/s_joint")[:3, 3], ref["A"][i], rtol=0, atol=1e-6)
        # the leg's axis: barrel from B_i along s_i, rod from the barrel's end to A_i
        Tb, Tr = node_matrix(scene, f"{leg}/barrel"), node_matrix(scene, f"{leg}/rod")
        np.testing.assert_allclose(Tb[:3, 3], ref["B"][i], rtol=0, atol=1e-6)
        np.testing.assert_allclose(Tb[:3, 2], ref["s"][i], rtol=0, atol=1e-12)
        np.testing.assert_allclose(Tr[:3, 3], ref["mid"][i], rtol=0, atol=1e-6)
        np.testing.assert_allclose(Tr[:3, 2], ref["s"][i], rtol=0, atol=1e-12)
        np.testing.assert_allclose(node_extras(scene, f"{leg}/rod")["end_mm"], ref["A"][i], rtol=0, atol=1e-6)
        # ... and the meshes end there, to float32 precision
        b0, b1 = mesh_axis_ends(scene, f"{leg}/barrel")
        r0, r1 = mesh_axis_ends(scene, f"{leg}/rod")
        length = float(np.linalg.norm(ref["A"][i] - ref["B"][i]))
        tol = 8 * F32 * length
        np.testing.assert_allclose(b0, ref["B"][i], atol=tol)
        np.testing.assert_allclose(b1, ref["mid"][i], atol=tol)
        np.testing.assert_allclose(r0, ref["mid"][i], atol=tol)
        np.testing.assert_allclose(r1, ref["A"][i], atol=tol)
        assert node_extras(scene, f"{leg}/barrel")["diameter_mm"] == SIZED.barrel_diameter
        assert node_extras(scene, f"{leg}/barrel")["length_mm"] == pytest.approx(float(mech.barrel_length), abs=1e-9)
    np.testing.assert_allclose(node_matrix(scene, "specimen_joint")[:3, 3], ref["Q"], rtol=0, atol=1e-6)
    np.testing.assert_allclose(node_matrix(scene, "loading_rod")[:3, 3], ref["P"], rtol=0, atol=1e-6)
    # the joint centres are those `hexaload pose` prints for the same design, rig and pose
    proc = run_cli("pose", "--design", "paper-optimum", "--rig", rig_file, "--phi", phi, "--psi", psi, "--json",
                   cwd=tmp_path)  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    pose = json.loads(proc.stdout)
    for i in range(6):
        np.testing.assert_allclose(node_matrix(scene, f"leg{i + 1}/u_joint")[:3, 3], pose["base_joints_mm"][i], atol=1e-6)
        np.testing.assert_allclose(node_matrix(scene, f"leg{i + 1}/s_joint")[:3, 3], pose["platform_joints_mm"][i],
                                   atol=1e-6)  # fmt: skip
        np.testing.assert_allclose(node_extras(scene, f"leg{i + 1}/barrel")["end_mm"],
                                   pose["bodies"][f"leg{i + 1}/barrel"]["end_mm"], atol=1e-6)  # fmt: skip
    np.testing.assert_allclose(node_matrix(scene, "specimen_joint")[:3, 3], pose["specimen_point_mm"], atol=1e-6)
    np.testing.assert_allclose(node_matrix(scene, "platform")[:3, 3], pose["position_mm"], atol=1e-6)
    np.testing.assert_allclose(node_matrix(scene, "platform")[:3, :3], pose["rotation"], atol=1e-12)
    lo, hi = scene.bounds
    joints = np.vstack([ref["B"], ref["A"], ref["Q"][None]])
    assert np.all(joints >= lo) and np.all(joints <= hi)
    meta = scene.metadata
    assert meta["units"] == "mm" and meta["pose"] == f"{phi},{psi}"
    assert meta["design"] == design.model_dump()
    assert meta["sizes"]["nominal"] == ["loading_rod"]  # only the loading rod is 0 in SIZED


def test_gltf_says_which_diameters_are_nominal(tmp_path):
    out = tmp_path / "rig.glb"
    assert cli("export", "--design", "baseline", "--format", "gltf", "--out", out).code == 0
    scene = trimesh.load(out)
    sizes = scene.metadata["sizes"]
    assert sizes["nominal"] == ["barrel", "rod", "loading_rod"]
    # the default rig: barrel R/10 = 60 mm, rod and loading rod half of it
    assert (sizes["barrel_diameter_mm"], sizes["rod_diameter_mm"], sizes["loading_rod_diameter_mm"]) == (60, 30, 30)
    assert node_extras(scene, "leg1/barrel")["nominal_diameter"] is True
    assert node_extras(scene, "leg1/u_joint")["nominal_diameter"] is False
    # home: R = I and P at the home height
    mech = mechanism(Design.from_name("baseline"))
    np.testing.assert_allclose(node_matrix(scene, "platform")[:3, :3], np.eye(3), atol=1e-15)
    np.testing.assert_allclose(node_matrix(scene, "platform")[:3, 3], [0, 0, float(mech.home_height)], atol=1e-9)


def test_selected_json_gives_its_design_and_rig(tmp_path):
    design = Design.from_array([420.0, 30.0, 20.0, 0.6, 430.0])
    rig = Rig(base_radius=550.0, barrel_diameter=80.0, rod_diameter=35.0, loading_side="outboard")
    doc = {"status": "selected", "genes": design.model_dump(), "rig": rig.model_dump(mode="json"), "indices": {}}
    sel = tmp_path / "selected.json"
    sel.write_text(json.dumps(doc))
    out = tmp_path / "sel.glb"
    res = cli("export", "--selected", sel, "--pose", "10,8", "--format", "gltf", "--out", out)
    assert res.code == 0, res.err
    scene = trimesh.load(out)
    ref = model_joints(design, rig, 10.0, 8.0)
    for i in range(6):
        np.testing.assert_allclose(node_matrix(scene, f"leg{i + 1}/u_joint")[:3, 3], ref["B"][i], atol=1e-6)
        np.testing.assert_allclose(node_matrix(scene, f"leg{i + 1}/s_joint")[:3, 3], ref["A"][i], atol=1e-6)
    np.testing.assert_allclose(node_matrix(scene, "specimen_joint")[:3, 3], ref["Q"], atol=1e-6)
    # outboard: the loading rod points from P along +n to Q
    np.testing.assert_allclose(node_extras(scene, "loading_rod")["end_mm"], ref["Q"], atol=1e-6)
    assert scene.metadata["rig"]["loading_side"] == "outboard"


# -- STL -----------------------------------------------------------------------------------
def test_stl_one_named_solid_per_part_in_mm(tmp_path):
    rig_file = write_rig_toml(tmp_path / "rig.toml", SIZED)
    out = tmp_path / "rig.stl"
    assert cli("export", "--design", "baseline", "--rig", rig_file, "--pose", "120,10", "--format", "stl",
               "--out", out).code == 0  # fmt: skip
    loaded = trimesh.load(out)
    names = list(loaded.geometry)
    expected = [n if n != "loading_rod" else "loading_rod (nominal diameter 40 mm)" for n in PART_NAMES]
    assert sorted(names) == sorted(expected)
    ref = model_joints(Design.from_name("baseline"), SIZED, 120.0, 10.0)
    for i in range(6):
        sphere = loaded.geometry[f"leg{i + 1}/u_joint"]
        np.testing.assert_allclose(sphere.bounds.mean(axis=0), ref["B"][i], atol=1e-6)
        # every barrel vertex lies on the cylinder of radius D_b / 2 around B_i -> barrel end
        v = np.asarray(loaded.geometry[f"leg{i + 1}/barrel"].vertices)
        s = ref["s"][i]
        t = (v - ref["B"][i]) @ s
        radial = np.linalg.norm((v - ref["B"][i]) - t[:, None] * s, axis=1)
        c = float(np.linalg.norm(ref["mid"][i] - ref["B"][i]))
        assert t.min() == pytest.approx(0.0, abs=1e-6) and t.max() == pytest.approx(c, abs=1e-6)
        assert radial.max() == pytest.approx(SIZED.barrel_diameter / 2, abs=1e-6)


# -- MJCF through the command ----------------------------------------------------------------
def test_mjcf_through_the_command_compiles(tmp_path):
    mujoco = pytest.importorskip("mujoco")
    out = tmp_path / "rig.xml"
    res = cli("export", "--design", "baseline", "--pose", "0,10", "--format", "mjcf", "--out", out)
    assert res.code == 0, res.err
    assert "mjcf" in res.out and str(out) in res.out
    m = mujoco.MjModel.from_xml_path(str(out))
    assert (m.nbody, m.nv, m.nu, m.neq) == (14, 24, 6, 6)
    names = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j) for j in range(m.njnt)]
    assert names[:3] == ["leg1/u1", "leg1/u2", "leg1/slide"] and names[-1] == "platform/free"


# -- bad input: exit 2, one line, nothing written --------------------------------------------
@pytest.mark.parametrize(
    "args,needles",
    [
        (["--format", "obj"], ["--format", "mjcf, gltf, stl, step", "'obj'"]),
        (["--format", "gltf", "--pose", "30"], ["--pose", "'30'"]),
        (["--format", "gltf", "--pose", "a,b"], ["--pose", "'a,b'"]),
        (["--format", "gltf", "--pose", "30,100"], ["--pose psi", "[0, 90] deg", "100.0"]),
        (["--format", "gltf", "--pose", "400,5"], ["--pose phi", "[-360, 360] deg", "400.0"]),
        (["--format", "gltf", "--pose", "nan,5"], ["--pose phi", "nan"]),
        (["--format", "mjcf", "--rig", "missing.toml"], ["missing.toml"]),
    ],
)
def test_bad_input_is_refused_and_nothing_written(tmp_path, monkeypatch, args, needles):
    monkeypatch.chdir(tmp_path)
    res = cli("export", "--design", "baseline", *args, "--out", tmp_path / "out.file")
    assert_refused(res, *needles)
    assert list(tmp_path.iterdir()) == []


def test_selected_problems_are_refused(tmp_path):
    out = tmp_path / "x.glb"
    assert_refused(cli("export", "--selected", tmp_path / "nope.json", "--format", "gltf", "--out", out),
                   "--selected", "nope.json", "no such file")  # fmt: skip
    (tmp_path / "none.json").write_text(json.dumps({"status": "no_feasible_design", "selected": None}))
    assert_refused(cli("export", "--selected", tmp_path / "none.json", "--format", "gltf", "--out", out),
                   "no selected design", "no_feasible_design")  # fmt: skip
    (tmp_path / "bad.json").write_text("{not json")
    assert_refused(cli("export", "--selected", tmp_path / "bad.json", "--format", "gltf", "--out", out), "malformed")
    assert_refused(cli("export", "--format", "gltf", "--out", out), "--design", "--selected")
    assert_refused(cli("export", "--selected", tmp_path / "none.json", "--rig", tmp_path / "r.toml", "--format",
                       "gltf", "--out", out), "--rig")  # fmt: skip
    assert not out.exists()


def test_a_barrel_too_long_for_the_design_is_refused(tmp_path):
    rig_file = write_rig_toml(tmp_path / "rig.toml", Rig(barrel_length=600.0))  # baseline l_min = 450 mm
    out = tmp_path / "x.xml"
    assert_refused(cli("export", "--design", "baseline", "--rig", rig_file, "--format", "mjcf", "--out", out),
                   "barrel_length", "450.0", "600.0")  # fmt: skip
    assert not out.exists()


def test_existing_out_is_replaced_only_with_overwrite(tmp_path):
    out = tmp_path / "rig.xml"
    out.write_text("keep me")
    args = ["export", "--design", "baseline", "--format", "mjcf", "--out", out]
    assert_refused(cli(*args), "--out", "--overwrite")
    assert out.read_text() == "keep me"
    res = cli(*args, "--overwrite")
    assert res.code == 0, res.err
    assert out.read_text().startswith("<mujoco")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["rig.xml"]  # no temporary or lock file left


def test_an_infeasible_pose_is_written_with_a_warning(tmp_path):
    out = tmp_path / "far.glb"
    res = cli("export", "--design", "baseline", "--pose", "0,60", "--format", "gltf", "--out", out)
    assert res.code == 0 and out.exists()
    assert "warning: the pose violates" in res.err and "leg_too" in res.err
    assert trimesh.load(out).metadata["feasible"] is False


def test_step_without_the_cad_extra_says_how_to_install_it(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "build123d", None)  # `import build123d` now fails
    out = tmp_path / "rig.step"
    res = cli("export", "--design", "baseline", "--format", "step", "--out", out)
    assert_refused(res, "--format step", 'pip install "hexaload[cad]"')
    assert list(tmp_path.iterdir()) == []


def test_builtin_designs_export_at_home_in_every_mesh_format(tmp_path):
    for name in BUILTIN_DESIGNS:
        for fmt, suffix in (("gltf", ".glb"), ("stl", ".stl"), ("mjcf", ".xml")):
            out = tmp_path / f"{name}{suffix}"
            res = cli("export", "--design", name, "--format", fmt, "--out", out)
            assert res.code == 0, res.err
            assert out.stat().st_size > 0


def test_package_face_is_documented_and_its_all_importable():
    import hexaload.export as face

    assert face.__doc__ and len(face.__doc__.strip().splitlines()) >= 3
    namespace: dict = {}
    exec("from hexaload.export import *", namespace)  # noqa: S102 - the star import users would write
    assert set(face.__all__) <= set(namespace)
