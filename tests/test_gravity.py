"""Masses and gravity in the statics (SPEC §11.2): the weight wrench against the gradient of the
potential energy, a hand-computable symmetric case, the kernel's push/pull peaks against a dense
grid, and the defaults leaving the paper's forces unchanged."""

from __future__ import annotations

import numpy as np
import pytest

from hexaload.model import (
    Design,
    IndexSettings,
    Rig,
    compute_indices,
    jacobian,
    leg_forces,
    loading_pose,
    mechanism,
    rod_wrench,
)
from hexaload.model.kinematics import leg_vectors
from hexaload.model.registry import INDICES
from hexaload.model.rotations import rotation_from_axis_angle
from hexaload.model.statics import gravity_wrench, leg_weights, static_leg_forces
from tests.conftest import random_designs

#: Heavy legs and platform, off-axis centres of mass and a tilted gravity (a rig on a slope).
HEAVY = Rig(
    barrel_mass=40.0, rod_mass=15.0, barrel_com=180.0, rod_com=120.0, moving_mass=400.0,
    moving_com=(35.0, -20.0, 150.0), gravity=(1.2, -0.8, -9.7),
)


def potential(mech, p, R) -> np.ndarray:
    """Gravitational potential energy of platform and legs, N mm: ``-sum m g . x_com``."""
    g = mech.gravity
    com_platform = p + R @ mech.moving_com
    v = leg_vectors(mech, p, R)
    s = v / np.linalg.norm(v, axis=-1, keepdims=True)
    barrel = mech.base_joints + mech.barrel_com * s
    rod = mech.base_joints + v - mech.rod_com * s
    return -(
        mech.moving_mass * com_platform @ g
        + mech.barrel_mass * np.sum(barrel @ g)
        + mech.rod_mass * np.sum(rod @ g)
    )


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_weight_wrench_is_minus_the_gradient_of_the_potential(seed):
    """Virtual work, by central differences of the potential energy along each twist
    component (translation of P; rotation about P in world axes)."""
    rng = np.random.default_rng(seed)
    x = random_designs(rng, 1)[0]
    mech = mechanism(x, HEAVY)
    p, R = loading_pose(mech, rng.uniform(0, 0.3), rng.uniform(0, 2 * np.pi))
    p = p + rng.normal(0, 5.0, 3)  # any pose, not only loading poses
    W = gravity_wrench(mech, p, R)
    h = 1e-4
    grad = np.empty(6)
    for k in range(6):
        e = np.zeros(3)
        if k < 3:
            e[k] = h
            up, down = potential(mech, p + e, R), potential(mech, p - e, R)
        else:
            e[k - 3] = h
            up = potential(mech, p, rotation_from_axis_angle(e) @ R)
            down = potential(mech, p, rotation_from_axis_angle(-e) @ R)
        grad[k] = (up - down) / (2 * h)
    np.testing.assert_allclose(W, -grad, rtol=1e-6, atol=1e-6 * np.abs(W).max())


def test_symmetric_home_pose_by_hand():
    """Vertical gravity, centres on the axis, home pose: every leg carries one sixth of the
    vertical load, so ``6 F s_z = m g + 6 (m_r g + coef g (1 - s_z^2))`` with
    ``coef = (m_b c_b - m_r c_r) / l``; the horizontal parts cancel by symmetry."""
    g = 9.81
    rig = Rig(moving_mass=300.0, moving_com=(0.0, 0.0, 80.0), barrel_mass=30.0, rod_mass=12.0,
              barrel_com=200.0, rod_com=150.0, gravity=(0.0, 0.0, -g))
    mech = mechanism(Design.from_name("baseline"), rig)
    p, R = loading_pose(mech, 0.0, 0.0)
    v = leg_vectors(mech, p, R)
    l_ = np.linalg.norm(v, axis=-1)
    sz = v[:, 2] / l_
    np.testing.assert_allclose(l_, mech.l_home, rtol=1e-12)
    coef = (30.0 * 200.0 - 12.0 * 150.0) / l_[0]
    expected = (300.0 * g + 6 * (12.0 * g + coef * g * (1 - sz[0] ** 2))) / (6 * sz[0])
    F = static_leg_forces(mech, p, R, 0.0)
    np.testing.assert_allclose(F, expected, rtol=1e-12)
    # and the leg weight at A_i by hand: m_r g plus the coefficient times g's part across the leg
    G = leg_weights(mech, p, R)
    gv = np.array([0.0, 0.0, -g])
    s = v / l_[:, None]
    np.testing.assert_allclose(G, 12.0 * gv + coef * (gv - (s @ gv)[:, None] * s), rtol=1e-13)


def test_no_masses_leave_the_paper_forces(rng):
    X = random_designs(rng, 3)
    mech = mechanism(X, Rig(gravity=(3.0, 1.0, -9.0)))  # a gravity, but nothing weighs anything
    psi = rng.uniform(0, 0.4, (3, 50))
    phi = rng.uniform(0, 2 * np.pi, (3, 50))
    p, R = loading_pose(mech, psi, phi)
    assert not gravity_wrench(mech, p, R).any()
    np.testing.assert_array_equal(
        static_leg_forces(mech, p, R, 1e4), leg_forces(jacobian(mech, p, R), rod_wrench(R[..., :, 2], 1e4))
    )
    res = compute_indices(X, Rig())
    ok = res.wsi_deg > 0
    np.testing.assert_array_equal(res.peak_push_force_n[ok], res.peak_leg_force_n[ok])  # no leg pulls
    np.testing.assert_array_equal(res.peak_pull_force_n[ok], 0.0)


def reference_peaks(x, rig, wsi_deg, n_psi=61, n_phi=361):
    """Peak |F|, push and pull over a dense polar grid of the cap (numpy statics)."""
    mech = mechanism(x, rig)
    P, Fi = np.meshgrid(np.deg2rad(np.linspace(0, wsi_deg, n_psi)), np.linspace(0, 2 * np.pi, n_phi, endpoint=False), indexing="ij")
    p, R = loading_pose(mech, P, Fi)
    senses = {"push": [1.0], "pull": [-1.0], "both": [1.0, -1.0]}[rig.test_force_sense]
    F = np.stack([static_leg_forces(mech, p, R, s * rig.test_force) for s in senses])
    return {
        "peak_leg_force_n": np.abs(F).max(),
        "peak_push_force_n": max(F.max(), 0.0),
        "peak_pull_force_n": max((-F).max(), 0.0),
    }


@pytest.mark.parametrize("sense", ["push", "pull", "both"])
def test_peak_forces_with_gravity_converge_to_dense_reference(sense):
    """A 2 kN test force against 1.1 t of moving mass: legs both push and pull; each peak
    within the accuracy its registry entry declares. The tilted gravity and off-axis centre
    break the symmetry, so the search covers the full circle."""
    rig = HEAVY.model_copy(update={"test_force": 2000.0, "test_force_sense": sense, "moving_mass": 1100.0})
    rng = np.random.default_rng(5)
    X = random_designs(rng, 3)
    res = compute_indices(X, rig)
    assert not mechanism(X, rig).symmetric_designs().any()
    pulls = 0
    for i, x in enumerate(X):
        if res.wsi_deg[i] == 0:
            continue
        ref = reference_peaks(x, rig, float(res.wsi_deg[i]))
        for key, value in ref.items():
            assert getattr(res, key)[i] == pytest.approx(value, rel=INDICES[key].rel_accuracy, abs=1e-9), (i, key)
        pulls += res.peak_pull_force_n[i] > 0
    assert pulls >= 1 or sense == "push"


def test_both_senses_take_the_worse_of_push_and_pull():
    x = Design.from_name("paper-optimum").to_array()
    rig = HEAVY.model_copy(update={"test_force": 3000.0})
    res = {s: compute_indices(x, rig.model_copy(update={"test_force_sense": s})) for s in ("push", "pull", "both")}
    for key in ("peak_leg_force_n", "peak_push_force_n", "peak_pull_force_n"):
        assert getattr(res["both"], key) == max(getattr(res["push"], key), getattr(res["pull"], key)), key
    lines = compute_indices(x)
    for key in ("wsi_deg", "gsi_kn_per_um", "gli"):  # the sense and the masses leave these alone
        assert getattr(res["push"], key) == getattr(res["pull"], key) == getattr(lines, key)


def test_pull_without_masses_mirrors_push(rng):
    """Statics are linear: pulling gives the push forces with the opposite sign."""
    X = random_designs(rng, 4)
    push = compute_indices(X, Rig())
    pull = compute_indices(X, Rig(test_force_sense="pull"))
    ok = push.wsi_deg > 0
    np.testing.assert_array_equal(pull.peak_leg_force_n, push.peak_leg_force_n)
    np.testing.assert_array_equal(pull.peak_pull_force_n[ok], push.peak_push_force_n[ok])
    np.testing.assert_array_equal(pull.peak_push_force_n[ok], push.peak_pull_force_n[ok])


def test_loads_that_break_the_symmetry_equal_the_full_circle():
    """An off-axis centre of mass or a tilted gravity breaks the layout's symmetry: the sector's
    poses then carry the six images of the load under the symmetry (SPEC §1's 120-degree
    rotations and the mirror), which must give the full circle's peaks."""
    x = Design.from_name("baseline").to_array()
    for rig, symmetric in [
        (Rig(moving_mass=200.0, moving_com=(0.0, 0.0, 50.0)), True),
        (Rig(moving_mass=900.0, moving_com=(60.0, 25.0, 50.0), test_force=2000.0, test_force_sense="both"), False),
        (Rig(moving_mass=500.0, rod_mass=20.0, gravity=(0.0, 9.81, 0.0), test_force=3000.0), False),
        (Rig(barrel_mass=30.0, gravity=(4.0, -3.0, -8.0), test_force_sense="pull"), False),
        (Rig(gravity=(0.0, 9.81, 0.0)), True),  # a wall-mounted rig with nothing weighing anything
    ]:
        assert bool(mechanism(x, rig).symmetric_designs()) is symmetric
        res = compute_indices(x, rig)
        full = compute_indices(x, rig, IndexSettings(use_symmetry=False))
        assert res.wsi_deg == pytest.approx(full.wsi_deg, abs=1e-9)
        for key in ("peak_leg_force_n", "peak_push_force_n", "peak_pull_force_n", "gli", "min_leg_clearance_mm"):
            assert getattr(res, key) == pytest.approx(getattr(full, key), rel=1e-9, abs=1e-9), (rig, key)
