"""STEP round trip (issue 21), when the ``[cad]`` extra (build123d) is installed, as in CI:
the file reads back through OpenCASCADE, has one solid per named part, exact barrel and joint
geometry, and says in its header what it is."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

from hexaload.model import Design, Rig, loading_pose, mechanism
from hexaload.model.kinematics import world_platform_joints
from tests.hostile import cli
from tests.test_export import PART_NAMES

bd = pytest.importorskip("build123d")

RIG = Rig(barrel_diameter=110.0, bore_diameter=80.0, rod_diameter=50.0, loading_rod_diameter=45.0)
PHI, PSI = 200.0, 14.0


@pytest.fixture(scope="module")
def step_file(tmp_path_factory):
    folder = tmp_path_factory.mktemp("step")
    (folder / "rig.toml").write_text(RIG.to_toml())
    out = folder / "rig.step"
    res = cli("export", "--design", "paper-optimum", "--rig", folder / "rig.toml", "--pose", f"{PHI},{PSI}",
              "--format", "step", "--out", out)  # fmt: skip
    assert res.code == 0, res.err
    return out


def imported(name: str) -> str:
    """A part's label as build123d's ``import_step`` reads it back: from build123d 0.14 on a
    "/" (which separates the levels of a label path there) becomes "_"; the file itself keeps
    the part's name (:func:`test_step_products_are_the_named_parts`)."""
    return name.replace("/", "_")


def parts_of(shape) -> dict:
    return {imported(child.label): child for child in shape.children}


def test_step_products_are_the_named_parts(step_file):
    text = step_file.read_text(encoding="ascii")
    products = re.findall(r"PRODUCT\('([^']*)'", text)
    assert sorted(products) == sorted([*PART_NAMES, "hexaload-rig"])


def test_step_reads_back_with_one_solid_per_named_part(step_file):
    shape = bd.import_step(str(step_file))
    labels = [imported(child.label) for child in shape.children]
    assert sorted(labels) == sorted(imported(n) for n in PART_NAMES)
    assert len(set(labels)) == len(PART_NAMES)
    assert all(len(child.solids()) == 1 for child in shape.children)
    assert len(shape.solids()) == len(PART_NAMES)


def test_step_barrels_and_joints_are_exact(step_file):
    shape = bd.import_step(str(step_file))
    parts = parts_of(shape)
    design = Design.from_name("paper-optimum")
    mech = mechanism(design, RIG)
    p, R = loading_pose(mech, math.radians(PSI), math.radians(PHI))
    a = world_platform_joints(mech, p, R) + p
    c = float(mech.barrel_length)
    barrel_volume = math.pi / 4 * RIG.barrel_diameter**2 * c
    for i in range(6):
        leg = f"leg{i + 1}"
        assert parts[imported(f"{leg}/barrel")].volume == pytest.approx(barrel_volume, rel=1e-3)
        np.testing.assert_allclose(tuple(parts[imported(f"{leg}/u_joint")].center()), mech.base_joints[i], atol=1e-6)
        np.testing.assert_allclose(tuple(parts[imported(f"{leg}/s_joint")].center()), a[i], atol=1e-6)
        # the rod runs from the barrel's end to A_i
        s = (a[i] - mech.base_joints[i]) / np.linalg.norm(a[i] - mech.base_joints[i])
        mid = mech.base_joints[i] + c * s
        np.testing.assert_allclose(tuple(parts[imported(f"{leg}/rod")].center()), 0.5 * (mid + a[i]), atol=1e-6)
        rod_volume = math.pi / 4 * RIG.rod_diameter**2 * float(np.linalg.norm(a[i] - mid))
        assert parts[imported(f"{leg}/rod")].volume == pytest.approx(rod_volume, rel=1e-3)
    np.testing.assert_allclose(tuple(parts[imported("specimen_joint")].center()), mech.specimen_point, atol=1e-6)


def test_step_header_says_units_design_and_sizes(step_file):
    header = step_file.read_text(encoding="ascii").split("ENDSEC;")[0]
    description = re.search(r"FILE_DESCRIPTION\(\((.*?)\),'2;1'\);", header, re.S).group(1)
    assert "units mm" in description and "base frame" in description
    assert f"pose: {PHI},{PSI}" in description
    assert "barrel 110" in description and "rod 50" in description
    assert "nominal diameters (0 in the rig, drawn at the sizes above): none" in description
