"""Physical validity of designs (issue 9 item 1): the paper's box is a design space, not a rule."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

from hexaload.model import (
    GENE_BOUNDS,
    GENE_NAMES,
    LIMIT_NAMES,
    Design,
    Rig,
    check_design_array,
    compute_indices,
    leg_lengths,
    loading_pose,
    mechanism,
    parse_design,
)
from hexaload.model.design import GENE_VALIDITY, read_designs_csv
from hexaload.model.geometry import base_joint_angles, platform_joint_angles
from tests.conftest import run_cli

BASE = {"rod_length": 300.0, "theta_platform": 25.0, "theta_base": 25.0, "radius_ratio": 0.9, "stroke": 350.0}

#: (gene, invalid value, allowed range as the message writes it, value as the message writes it)
INVALID = [
    ("rod_length", 0.0, "a finite number > 0 mm", "0.0"),
    ("rod_length", -300.0, "a finite number > 0 mm", "-300.0"),
    ("theta_platform", 0.0, "a number in (0, 120) deg", "0.0"),
    ("theta_platform", 120.0, "a number in (0, 120) deg", "120.0"),
    ("theta_base", -5.0, "a number in (0, 120) deg", "-5.0"),
    ("theta_base", 150.0, "a number in (0, 120) deg", "150.0"),
    ("radius_ratio", 0.0, "a finite number > 0", "0.0"),
    ("stroke", -1.0, "a finite number > 0 mm", "-1.0"),
    ("stroke", np.inf, "a finite number > 0 mm", "inf"),
    ("rod_length", np.nan, "a finite number > 0 mm", "nan"),
]


def message(gene, allowed, shown):
    return re.escape(f"{gene} must be {allowed}, got {shown}")


def genes(**change):
    return [change.get(g, BASE[g]) for g in GENE_NAMES]


@pytest.mark.parametrize(("gene", "value", "allowed", "shown"), INVALID)
def test_invalid_genes_are_refused_everywhere_with_one_message(tmp_path, gene, value, allowed, shown):
    x = genes(**{gene: value})
    with pytest.raises(ValueError, match=message(gene, allowed, shown)):
        Design.from_array(x)
    with pytest.raises(ValueError, match=message(gene, allowed, shown)):
        parse_design(",".join(str(v) for v in x))
    with pytest.raises(ValueError, match=r"designs \(row 1\): " + message(gene, allowed, shown)):
        check_design_array(np.array([genes(), x]))
    with pytest.raises(ValueError, match=r"designs: " + message(gene, allowed, shown)):
        mechanism(np.array(x))
    path = tmp_path / "designs.csv"
    path.write_text(",".join(GENE_NAMES) + "\n" + ",".join(map(str, genes())) + "\n" + ",".join(map(str, x)) + "\n")
    with pytest.raises(ValueError, match=re.escape(f"{path}, line 3: ") + message(gene, allowed, shown)):
        read_designs_csv(path)


def test_messages_show_plain_numbers():
    with pytest.raises(ValueError) as err:
        check_design_array(np.array([np.float64(300.0), 25.0, 25.0, 0.9, np.float64(-2.5)]))
    assert "got -2.5" in str(err.value) and "np.float64" not in str(err.value)
    with pytest.raises(ValueError, match=message("rod_length", "a finite number > 0 mm", "True")):
        Design(**{**BASE, "rod_length": True})


@pytest.mark.parametrize(
    ("gene", "value"),
    [
        ("theta_platform", 1e-6),
        ("theta_platform", 120.0 - 1e-6),
        ("theta_base", 1e-6),
        ("theta_base", 119.5),
        ("rod_length", 1e-3),
        ("radius_ratio", 1e-3),
        ("radius_ratio", 3.0),
        ("stroke", 1e-3),
    ],
)
def test_edges_of_the_physical_ranges_are_valid_designs(gene, value):
    """Just inside each open range: accepted and evaluated (a home pose may not exist; the
    result is then the documented one)."""
    x = genes(**{gene: value})
    d = Design.from_array(x)
    assert getattr(d, gene) == value
    res = compute_indices(np.array(x))
    assert 0.0 <= res.wsi_deg <= 60.0
    if LIMIT_NAMES[int(res.limit)] == "no_home_pose":
        assert res.wsi_deg == 0 and np.isnan(res.gli) and np.isnan(res.home_height_mm)
    else:
        assert np.isfinite(res.gli) and np.isfinite(res.home_height_mm)


def cyclic_gaps(angles_deg):
    """Gaps between neighbouring joints going round the circle, starting at joint 1."""
    a = np.asarray(angles_deg) % 360.0
    order = np.argsort(a)
    a = a[order]
    return np.diff(a, append=a[0] + 360.0), order


@pytest.mark.parametrize("theta", [1e-3, 25.0, 60.0, 120.0 - 1e-3])
def test_joint_layout_is_ordered_inside_the_range(theta):
    """Within (0, 120) deg the six joints of each circle are distinct and keep the SPEC's
    order, the gaps alternating theta and 120 - theta; at the ends of the range joints coincide
    (that is why the range is open)."""
    for angles in (np.rad2deg(base_joint_angles(np.deg2rad(theta))), np.rad2deg(platform_joint_angles(np.deg2rad(theta)))):
        gaps, order = cyclic_gaps(angles)
        assert gaps.min() > 0
        # alternating gaps theta and 120 - theta (in one of the two phases)
        alternating = np.array([theta, 120 - theta] * 3)
        assert np.allclose(gaps, alternating, atol=1e-9) or np.allclose(gaps, np.roll(alternating, 1), atol=1e-9)
        # the joints keep their cyclic order 1..6
        assert ((np.roll(order, -int(np.argmin(order))) - np.arange(6)) == 0).all()
    for edge in (0.0, 120.0):
        for angles in (base_joint_angles(np.deg2rad(edge)), platform_joint_angles(np.deg2rad(edge))):
            assert np.unique(np.round(np.rad2deg(angles) % 360.0, 9)).size == 3


def test_designs_outside_the_paper_box_are_evaluated():
    """The paper's box stays exported as the study's design space; designs outside it are valid."""
    np.testing.assert_array_equal(GENE_BOUNDS, [[300, 800], [15, 40], [15, 40], [0.5, 1.0], [300, 500]])
    outside = np.array([[900.0, 25.0, 25.0, 0.9, 350.0], [300.0, 60.0, 10.0, 1.3, 250.0]])
    assert ((outside < GENE_BOUNDS[:, 0]) | (outside > GENE_BOUNDS[:, 1])).any(axis=1).all()
    res = compute_indices(outside)
    assert (res.wsi_deg > 0).all() and np.isfinite(res.gsi_kn_per_um).all()
    # the home pose is the one SPEC §1 defines: every leg at l_home
    mech = mechanism(outside)
    p, R = loading_pose(mech, np.zeros(2), np.zeros(2))
    np.testing.assert_allclose(leg_lengths(mech, p, R), np.repeat(mech.l_home[:, None], 6, axis=1), rtol=1e-12)


def test_validity_table_matches_the_gene_names():
    assert tuple(GENE_VALIDITY) == GENE_NAMES
    for lo, hi in GENE_BOUNDS:
        assert lo < hi
    for g, (lo, hi) in zip(GENE_NAMES, GENE_BOUNDS, strict=True):
        assert GENE_VALIDITY[g].contains(lo) and GENE_VALIDITY[g].contains(hi), g


def test_cli_evaluates_a_design_outside_the_box(tmp_path):
    proc = run_cli("evaluate", "--design", "900,25,25,0.9,350", "--json", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    ref = compute_indices(np.array([900.0, 25.0, 25.0, 0.9, 350.0]), Rig())
    assert out["wsi_deg"] == float(ref.wsi_deg) and out["design"]["rod_length"] == 900.0
    bad = run_cli("evaluate", "--design", "300,25,130,0.9,350", cwd=tmp_path)
    assert bad.returncode == 2 and "theta_base must be a number in (0, 120) deg, got 130.0" in bad.stderr
