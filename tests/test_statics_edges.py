"""Batches and edges of the statics (SPEC §3, §11), found by mutation testing (docs/testing.md):
each function on a batch equals the function pose by pose (design by design), and the buckling
margins leg by leg."""

from __future__ import annotations

import numpy as np
import pytest

from hexaload.model import Design, Rig, loading_pose, mechanism
from hexaload.model.kinematics import leg_vectors
from hexaload.model.legs import critical_loads
from hexaload.model.statics import (
    buckling_margins,
    leg_stiffnesses,
    load_index,
    local_stiffness_matrix,
    static_leg_forces,
)
from tests.conftest import random_designs

X = Design.from_name("baseline").to_array()
SIZED = Rig(barrel_diameter=80.0, bore_diameter=60.0, rod_diameter=40.0)


def _poses(mech, n=5):
    psi = np.deg2rad(np.linspace(0.0, 20.0, n))
    phi = np.linspace(0.3, 2.5, n)
    return loading_pose(mech, psi, phi)


def test_load_index_of_a_batch_of_poses_is_that_of_each_pose():
    mech = mechanism(X)
    p, R = _poses(mech)
    batch = load_index(mech, p, R)
    assert batch.shape == (5,)
    one = [float(load_index(mech, p[k], R[k])) for k in range(5)]
    np.testing.assert_allclose(batch, one, rtol=1e-15)
    assert len(set(np.round(one, 9))) == 5  # the poses differ


def test_leg_stiffnesses_of_a_batch_of_designs_use_each_designs_rigidity(rng):
    designs = random_designs(rng, 3)
    ea = np.array([1e8, 2e8, 5e8])
    mech = mechanism(designs, rig_arrays={"leg_rigidity": ea})
    lengths = np.linalg.norm(leg_vectors(mech, *_home(mech)), axis=-1)
    assert lengths.shape == (3, 6)
    np.testing.assert_allclose(leg_stiffnesses(mech, lengths), ea[:, None] / lengths, rtol=1e-15)
    # poses behind the designs: (3, 4, 6) legs
    grid = np.broadcast_to(lengths[:, None, :], (3, 4, 6))
    np.testing.assert_allclose(leg_stiffnesses(mech, grid), ea[:, None, None] / grid, rtol=1e-15)
    with pytest.raises(ValueError) as err:
        leg_stiffnesses(mech, lengths[0])
    assert str(err.value) == "leg arrays must have shape (D + P + (6,)) with D = (3,), got shape (6,)"


def _home(mech):
    h = np.asarray(mech.home_height)
    p = np.stack([np.zeros_like(h), np.zeros_like(h), h], axis=-1)
    return p, np.broadcast_to(np.eye(3), h.shape + (3, 3))


def test_local_stiffness_matrix_broadcasts_a_single_matrix_or_rotation(rng):
    """``diag(R^T, R^T) K diag(R, R)`` for a batch of rotations and one K, a batch of K and one
    rotation, and both batched, each equal to the product matrix by matrix."""
    mech = mechanism(X)
    _, R = _poses(mech, 4)
    A = rng.normal(size=(4, 6, 6))
    K = A @ np.swapaxes(A, -1, -2)

    def one(k, r):
        H = np.zeros((6, 6))
        H[:3, :3] = r
        H[3:, 3:] = r
        return H.T @ k @ H

    for Kb, Rb in ((K[0], R), (K, R[1]), (K, R)):
        got = local_stiffness_matrix(Kb, Rb)
        assert got.shape == (4, 6, 6)
        want = [one(np.broadcast_to(Kb, (4, 6, 6))[i], np.broadcast_to(Rb, (4, 3, 3))[i]) for i in range(4)]
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("force", [1e4, 1.0])
def test_buckling_margins_leg_by_leg(force):
    """``P_cr(l_i) / F_i`` of each compressed leg at its own length (also for leg forces below
    1 N), inf for a leg in tension, NaN for unsized legs whatever the sign of the force."""
    mech = mechanism(X, SIZED)
    p, R = loading_pose(mech, np.deg2rad(15.0), 0.4)
    lengths = np.linalg.norm(leg_vectors(mech, p, R), axis=-1)
    assert np.ptp(lengths) > 1.0
    for f in (force, -force):
        F = static_leg_forces(mech, p, R, f)
        pcr = critical_loads(mech, lengths)
        want = np.where(F > 0, pcr / np.where(F > 0, F, 1.0), np.inf)
        np.testing.assert_allclose(buckling_margins(mech, p, R, f), want, rtol=1e-14)
        if force == 1.0 and f > 0:
            assert (np.abs(F) < 1.0).all() and (F > 0).any()
    unsized = mechanism(X)
    for f in (force, -force):
        assert np.isnan(buckling_margins(unsized, p, R, f)).all()


def test_leg_forces_broadcast_one_jacobian_or_one_wrench(rng):
    """``F = J^-T W`` for a batch of wrenches and one J, a batch of J and one wrench, both batched."""
    from hexaload.model.kinematics import jacobian
    from hexaload.model.statics import leg_forces

    mech = mechanism(X)
    J = jacobian(mech, *_poses(mech, 4))
    W = rng.normal(size=(4, 6))
    for Jb, Wb in ((J[0], W), (J, W[2]), (J, W)):
        got = leg_forces(Jb, Wb)
        assert got.shape == (4, 6)
        Jf, Wf = np.broadcast_to(Jb, (4, 6, 6)), np.broadcast_to(Wb, (4, 6))
        np.testing.assert_allclose(np.einsum("kji,kj->ki", Jf, got), Wf, rtol=1e-9, atol=1e-9)
