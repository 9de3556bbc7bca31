"""Mechanism slicing, perturbed mechanisms and the tolerance study; the geometry command."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from hexaload.model import Design, IndexSettings, Rig, compute_indices, leg_lengths, loading_pose, mechanism
from hexaload.studies.tolerance import perturbed_mechanism, tolerance_study
from tests.conftest import random_designs


def test_mechanism_slicing_keeps_every_array(rng):
    X = random_designs(rng, 6)
    mech = mechanism(X)
    sub = mech[2:4]
    assert sub.batch_shape == (2,)
    np.testing.assert_array_equal(sub.base_joints, mech.base_joints[2:4])
    np.testing.assert_array_equal(sub.l_max, mech.l_max[2:4])
    assert mech.reshape(2, 3).batch_shape == (2, 3)
    one = mechanism(X[0]).reshape(1)
    assert one.batch_shape == (1,) and one.base_joints.shape == (1, 6, 3)


def test_zero_errors_reproduce_the_nominal_indices():
    d = Design.from_name("paper-optimum")
    res = tolerance_study(d, sigma_joint_mm=0.0, n_samples=3, seed=0)
    nom = compute_indices(d)
    np.testing.assert_allclose(res.wsi_deg, nom.wsi_deg, atol=1e-12)
    np.testing.assert_allclose(res.gsi_kn_per_um, nom.gsi_kn_per_um, rtol=1e-12)
    np.testing.assert_allclose(res.gli, nom.gli, rtol=1e-12)


def test_perturbed_mechanism_moves_the_joints_and_breaks_symmetry(rng):
    d = Design.from_name("baseline")
    eb = rng.normal(0, 2.0, (2, 6, 3))
    ep = np.zeros((2, 6, 3))
    m = perturbed_mechanism(d, Rig(), eb, ep)
    assert not m.symmetric
    nominal = mechanism(d)
    np.testing.assert_allclose(m.base_joints - nominal.base_joints, eb)
    # at the home pose the legs are no longer equal
    p, R = loading_pose(m, np.zeros(2), np.zeros(2))
    assert np.ptp(leg_lengths(m, p, R), axis=-1).min() > 1e-3
    # the index search covers the full circle for such a rig (same answer as forcing it)
    a = compute_indices(m)
    b = compute_indices(m, settings=IndexSettings(use_symmetry=False))
    np.testing.assert_array_equal(a.wsi_deg, b.wsi_deg)


def test_tolerance_study_is_seeded_and_spreads_with_sigma():
    d = Design.from_name("baseline")
    a = tolerance_study(d, sigma_joint_mm=1.0, n_samples=8, seed=3)
    b = tolerance_study(d, sigma_joint_mm=1.0, n_samples=8, seed=3, jobs=2)
    np.testing.assert_array_equal(a.wsi_deg, b.wsi_deg)
    small = tolerance_study(d, sigma_joint_mm=0.1, n_samples=8, seed=3)
    assert np.std(a.gsi_kn_per_um) > np.std(small.gsi_kn_per_um) > 0
    with pytest.raises(ValueError, match="sigma_joint_mm"):
        tolerance_study(d, sigma_joint_mm=-1.0)


def test_geometry_and_tolerance_commands(tmp_path):
    cmd = [sys.executable, "-m", "hexaload.cli"]
    out = subprocess.run([*cmd, "geometry", "-d", "baseline", "--json"], capture_output=True, text=True, cwd=tmp_path, check=True)
    info = json.loads(out.stdout)
    m = mechanism(Design.from_name("baseline"))
    np.testing.assert_allclose(info["base_joints_mm"], m.base_joints, atol=1e-6)
    assert info["leg_length_min_mm"] == pytest.approx(float(m.l_min))
    subprocess.run(
        [*cmd, "tolerance", "-d", "baseline", "--n", "4", "--sigma", "0.5", "-o", "tol", "-q"],
        capture_output=True, text=True, cwd=tmp_path, check=True,
    )
    for name in ("samples.csv", "summary.json", "summary.md", "tolerance.png", "run.json"):
        assert (tmp_path / "tol" / name).stat().st_size > 0
