"""Kinematics, statics and stiffness checked against independent computations."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from hexaload.model import (
    Design,
    Rig,
    forward_kinematics,
    jacobian,
    leg_forces,
    leg_lengths,
    leg_stiffnesses,
    leg_vectors,
    load_index,
    loading_pose,
    local_stiffness_matrix,
    mechanism,
    pose_from_vector,
    pose_to_vector,
    rod_wrench,
    stiffness_index,
    stiffness_matrix,
    wrench_from_leg_forces,
)
from hexaload.model.geometry import base_joint_angles, platform_joint_angles
from hexaload.model.rotations import (
    direction,
    rotation_from_axis_angle,
    rotation_tilt_torsion,
    rotation_y,
    rotation_z,
    rotation_zxz,
    zxz_from_rotation,
    zxz_from_tilt_torsion,
)
from tests.conftest import design_strategy

angles = st.floats(-np.pi, np.pi)
tilt = st.floats(0.0, np.deg2rad(30.0))
unit3 = st.tuples(st.floats(-1, 1), st.floats(-1, 1), st.floats(-1, 1)).map(np.array)


def perturbed_pose(mech, psi, phi, dp, dth):
    """A loading-sphere pose moved off the sphere by dp (mm) and rotated by dth (rad vector)."""
    p, R = loading_pose(mech, psi, phi)
    return p + dp, rotation_from_axis_angle(dth) @ R


# ---------------------------------------------------------------------------------------------
# rotations


@given(angles, st.floats(0.01, np.pi - 0.01), angles)
def test_zxz_round_trip(a, b, g):
    R = rotation_zxz(a, b, g)
    np.testing.assert_allclose(rotation_zxz(*zxz_from_rotation(R)), R, atol=1e-12)
    np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-12)
    assert np.linalg.det(R) == pytest.approx(1.0)


def test_zxz_matches_paper_matrix_entries():
    a, b, g = 0.3, 0.5, -0.7
    ca, sa, cb, sb, cg, sg = np.cos(a), np.sin(a), np.cos(b), np.sin(b), np.cos(g), np.sin(g)
    R = rotation_zxz(a, b, g)
    # third row and column of paper Eq. 2
    np.testing.assert_allclose(R[2], [sb * sg, sb * cg, cb])
    np.testing.assert_allclose(R[:, 2], [sa * sb, -ca * sb, cb])


@given(tilt, angles)
def test_tilt_torsion_is_zxz_with_gamma_minus_alpha(psi, phi):
    R = rotation_tilt_torsion(psi, phi)
    np.testing.assert_allclose(R, rotation_zxz(*zxz_from_tilt_torsion(psi, phi)), atol=1e-12)
    np.testing.assert_allclose(R, rotation_z(phi) @ rotation_y(psi) @ rotation_z(-phi), atol=1e-12)
    np.testing.assert_allclose(R[:, 2], direction(psi, phi), atol=1e-12)


# ---------------------------------------------------------------------------------------------
# geometry and home pose


def test_joint_layout_follows_spec():
    th1, th2 = np.deg2rad(26.0), np.deg2rad(30.0)
    b = np.rad2deg(base_joint_angles(th2))
    a = np.rad2deg(platform_joint_angles(th1))
    np.testing.assert_allclose(b, [-15, 15, 105, 135, 225, 255])
    np.testing.assert_allclose(a, [-47, 47, 73, 167, 193, 287])
    # platform pairs (A2, A3) subtend theta_1 and sit 60 deg from the base pairs
    assert a[2] - a[1] == pytest.approx(26.0)
    assert 0.5 * (a[1] + a[2]) - 0.5 * (b[0] + b[1]) == pytest.approx(60.0)


@given(design_strategy())
def test_home_pose_legs_equal_home_length(x):
    mech = mechanism(x)
    p, R = loading_pose(mech, 0.0, 0.0)
    np.testing.assert_allclose(p, [0, 0, mech.home_height], atol=1e-9)
    np.testing.assert_allclose(leg_lengths(mech, p, R), np.full(6, mech.l_home), rtol=1e-12)


def test_home_vertical_force_is_shared_equally_by_hand():
    """Symmetric design at home: F_i = f / (6 s_z) for a vertical force f."""
    design = Design.from_name("baseline")
    rig = Rig()
    mech = mechanism(design, rig)
    # by hand: the horizontal offset of each leg and the home height
    R_, r_ = rig.base_radius, 0.9 * rig.base_radius
    gap = np.deg2rad(60.0 - 25.0)  # angular offset between B_i and A_i
    d = np.sqrt(R_**2 + r_**2 - 2 * R_ * r_ * np.cos(gap))
    l_home = 350 + rig.dead_length + 0.5 * 350
    H = np.sqrt(l_home**2 - d**2)
    assert mech.home_height == pytest.approx(H)
    s_z = H / l_home
    p, R = loading_pose(mech, 0.0, 0.0)
    F = leg_forces(jacobian(mech, p, R), rod_wrench(np.array([0, 0, 1.0]), rig.test_force))
    np.testing.assert_allclose(F, rig.test_force / (6 * s_z), rtol=1e-10)
    assert load_index(mech, p, R) == pytest.approx(6 * s_z)
    # LSI at home by hand: 6 k s_z^2
    k = rig.leg_rigidity / l_home
    assert stiffness_index(mech, p, R) == pytest.approx(6 * k * s_z**2 / 1e6)


def test_loading_sphere_keeps_rod_on_sphere(rng):
    mech = mechanism(Design.from_name("paper-optimum"), Rig(loading_side="outboard"))
    psi = rng.uniform(0, 0.5, 20)
    phi = rng.uniform(-np.pi, np.pi, 20)
    p, R = loading_pose(mech, psi, phi)
    np.testing.assert_allclose(np.linalg.norm(mech.specimen_point - p, axis=-1), mech.rod_length)
    np.testing.assert_allclose(mech.specimen_point - p, mech.rod_length * direction(psi, phi), atol=1e-9)
    inboard = mechanism(Design.from_name("paper-optimum"), Rig(loading_side="inboard"))
    p2, _ = loading_pose(inboard, psi, phi)
    np.testing.assert_allclose(p2 - inboard.specimen_point, inboard.rod_length * direction(psi, phi), atol=1e-9)


# ---------------------------------------------------------------------------------------------
# Jacobian, virtual work, forward kinematics


@given(design_strategy(), tilt, angles, unit3, unit3)
def test_jacobian_equals_finite_difference_of_leg_lengths(x, psi, phi, u, w):
    mech = mechanism(x)
    p, R = perturbed_pose(mech, psi, phi, 20 * u, 0.05 * w)
    J = jacobian(mech, p, R)
    dq = np.concatenate([u, w / 100.0])  # mm and rad
    eps = 1e-4
    lp = leg_lengths(mech, p + eps * dq[:3], rotation_from_axis_angle(eps * dq[3:]) @ R)
    lm = leg_lengths(mech, p - eps * dq[:3], rotation_from_axis_angle(-eps * dq[3:]) @ R)
    fd = (lp - lm) / (2 * eps)
    np.testing.assert_allclose(J @ dq, fd, rtol=1e-6, atol=1e-7)


@given(design_strategy(), tilt, angles, st.lists(st.floats(-1e4, 1e4), min_size=6, max_size=6), unit3, unit3)
def test_virtual_work_of_leg_forces_equals_that_of_the_wrench(x, psi, phi, forces, u, w):
    """F^T dl = W^T dq with dl from finite differences of the inverse kinematics."""
    mech = mechanism(x)
    p, R = loading_pose(mech, psi, phi)
    F = np.array(forces)
    J = jacobian(mech, p, R)
    W = wrench_from_leg_forces(J, F)
    # W independently: leg forces acting along s_i at the platform joints A_i
    v = leg_vectors(mech, p, R)
    s = v / np.linalg.norm(v, axis=-1, keepdims=True)
    arm = (mech.platform_joints @ R.T)
    W_direct = np.concatenate([(F[:, None] * s).sum(0), np.cross(arm, F[:, None] * s).sum(0)])
    np.testing.assert_allclose(W, W_direct, rtol=1e-10, atol=1e-6)
    dq = np.concatenate([u, w / 100.0])
    eps = 1e-5
    dl = (
        leg_lengths(mech, p + eps * dq[:3], rotation_from_axis_angle(eps * dq[3:]) @ R)
        - leg_lengths(mech, p - eps * dq[:3], rotation_from_axis_angle(-eps * dq[3:]) @ R)
    ) / 2
    assert F @ dl == pytest.approx(eps * W @ dq, rel=1e-5, abs=1e-6)
    # and the inverse statics recovers the leg forces
    np.testing.assert_allclose(leg_forces(J, W), F, rtol=1e-7, atol=1e-5)


@given(design_strategy(), tilt, angles, unit3, unit3)
def test_forward_of_inverse_kinematics_is_identity(x, psi, phi, u, w):
    mech = mechanism(x)
    p, R = perturbed_pose(mech, psi, phi, 10 * u, 0.03 * w)
    lengths = leg_lengths(mech, p, R)
    home_p, home_R = loading_pose(mech, 0.0, 0.0)
    res = forward_kinematics(mech, lengths, home_p, home_R)
    assert res.converged
    np.testing.assert_allclose(res.position, p, atol=1e-7)
    np.testing.assert_allclose(res.rotation, R, atol=1e-9)
    np.testing.assert_allclose(leg_lengths(mech, res.position, res.rotation), lengths, atol=1e-8)


def test_forward_kinematics_reports_non_convergence():
    mech = mechanism(Design.from_name("baseline"))
    home_p, home_R = loading_pose(mech, 0.0, 0.0)
    # leg lengths no pose can reach: one leg far longer than the others allow
    lengths = np.full(6, mech.l_home)
    lengths[0] = 5 * mech.l_max
    res = forward_kinematics(mech, lengths, home_p, home_R, max_iter=30)
    assert not res.converged
    assert res.residual > 1e-3


def _fk_case():
    """Home pose to the loaded pose psi = 15 deg, phi = 30 deg of the baseline design."""
    mech = mechanism(Design.from_name("baseline"))
    p, R = loading_pose(mech, np.deg2rad([15.0]), np.deg2rad(30.0))
    p0 = np.broadcast_to([0.0, 0.0, float(mech.home_height)], p.shape)
    return mech, p, R, p0, np.broadcast_to(np.eye(3), R.shape), leg_lengths(mech, p, R)


@pytest.mark.parametrize("max_step, steps", [(None, 4), (50.0, 5), (10.0, 17), (5.0, 31)])
def test_forward_kinematics_step_limit(max_step, steps):
    """A damped step is at most ``max_step`` long (translation, and rotation times r), so reaching
    a pose q away takes at least |q| / max_step steps; the counts are pinned."""
    mech, p, R, p0, R0, lengths = _fk_case()
    res = forward_kinematics(mech, lengths, p0, R0, max_step=max_step)
    assert res.converged.all()
    np.testing.assert_allclose(res.position, p, atol=1e-7)
    np.testing.assert_allclose(res.rotation, R, atol=1e-9)
    if max_step is not None:
        angle = np.arccos((np.trace(R[0]) - 1.0) / 2.0)
        distance = max(np.linalg.norm(p[0] - p0[0]), float(mech.platform_radius) * angle)
        assert res.iterations[0] >= np.ceil(distance / max_step)
    assert res.iterations.tolist() == [steps]


def test_forward_kinematics_takes_exactly_max_iter_steps():
    mech, _, _, p0, R0, lengths = _fk_case()
    four = forward_kinematics(mech, lengths, p0, R0, max_iter=4)
    three = forward_kinematics(mech, lengths, p0, R0, max_iter=3)
    assert four.converged.all() and four.iterations.tolist() == [4]
    assert not three.converged.any() and three.iterations.tolist() == [3]
    one = forward_kinematics(mech, lengths, p0, R0, max_iter=1)
    start = np.abs(lengths - leg_lengths(mech, p0, R0)).max()
    assert one.iterations.tolist() == [1] and not one.converged.any()
    assert three.residual[0] < one.residual[0] < start  # each Newton step gets closer


def test_forward_kinematics_stops_at_a_singular_start():
    """With the platform in the base plane every leg is horizontal: the Jacobian is singular, the
    pose is reported as not converged after one attempt and left where it was."""
    mech, _, _, p0, R0, lengths = _fk_case()
    start = np.zeros_like(p0)
    res = forward_kinematics(mech, lengths, start, R0)
    assert not res.converged.any()
    assert res.iterations.tolist() == [1]
    assert np.array_equal(res.position, start) and np.array_equal(res.rotation, R0)


@pytest.mark.parametrize("kwargs, message", [({"max_iter": 0}, "max_iter must be at least 1, got 0"),
                                             ({"tol": 0.0}, "tol must be positive, got 0.0"),
                                             ({"tol": -1e-9}, "tol must be positive, got -1e-09")])
def test_forward_kinematics_refuses_bad_settings(kwargs, message):
    mech, _, _, p0, R0, lengths = _fk_case()
    with pytest.raises(ValueError) as err:
        forward_kinematics(mech, lengths, p0, R0, **kwargs)
    assert str(err.value) == message


def test_forward_kinematics_batched_over_designs_and_poses(rng):
    designs = np.array([Design.from_name("baseline").to_array(), Design.from_name("paper-optimum").to_array()])
    mech = mechanism(designs)
    psi = rng.uniform(0, 0.35, (2, 7))
    phi = rng.uniform(-np.pi, np.pi, (2, 7))
    p, R = loading_pose(mech, psi, phi)
    assert p.shape == (2, 7, 3) and R.shape == (2, 7, 3, 3)
    lengths = leg_lengths(mech, p, R)
    assert lengths.shape == (2, 7, 6)
    hp, hR = loading_pose(mech, np.zeros((2, 7)), np.zeros((2, 7)))
    res = forward_kinematics(mech, lengths, hp, hR)
    assert res.converged.all()
    np.testing.assert_allclose(res.position, p, atol=1e-7)
    # the batch result equals design-by-design evaluation
    for i in range(2):
        np.testing.assert_allclose(leg_lengths(mechanism(designs[i]), p[i], R[i]), lengths[i])


@given(design_strategy(), tilt, angles)
def test_pose_vector_round_trip(x, psi, phi):
    mech = mechanism(x)
    p, R = loading_pose(mech, psi, phi)
    p2, R2 = pose_from_vector(pose_to_vector(p, R))
    np.testing.assert_allclose(p2, p)
    np.testing.assert_allclose(R2, R, atol=1e-12)


# ---------------------------------------------------------------------------------------------
# stiffness


@given(design_strategy(), tilt, angles)
def test_stiffness_symmetric_positive_definite_and_lsi_the_long_way(x, psi, phi):
    mech = mechanism(x)
    p, R = loading_pose(mech, psi, phi)
    J = jacobian(mech, p, R)
    k = leg_stiffnesses(mech, leg_lengths(mech, p, R))
    K = stiffness_matrix(J, k)
    scale = np.abs(K).max()
    np.testing.assert_allclose(K, K.T, rtol=0, atol=1e-13 * scale)
    if np.linalg.cond(J) < 1e8:
        assert np.linalg.eigvalsh(K).min() > 0
    K_local = local_stiffness_matrix(K, R)
    assert stiffness_index(mech, p, R) == pytest.approx(K_local[2, 2] / 1e6, rel=1e-10)
    # K_local = H^T K H is the stiffness seen in platform axes: same spectrum as K
    np.testing.assert_allclose(np.linalg.eigvalsh(K_local), np.linalg.eigvalsh(K), rtol=0, atol=1e-11 * scale)


def test_stiffness_is_the_derivative_of_the_leg_forces():
    """K dq = J^T diag(k) dl: the wrench the legs' elastic forces produce for a small twist."""
    mech = mechanism(Design.from_name("baseline"))
    p, R = loading_pose(mech, np.deg2rad(12.0), np.deg2rad(33.0))
    k = leg_stiffnesses(mech, leg_lengths(mech, p, R))
    J = jacobian(mech, p, R)
    dq = np.array([0.01, -0.02, 0.015, 2e-5, -1e-5, 3e-5])
    # central difference: the leg elongation for +dq, first order (the O(dq^2) term cancels)
    dl = 0.5 * (
        leg_lengths(mech, p + dq[:3], rotation_from_axis_angle(dq[3:]) @ R)
        - leg_lengths(mech, p - dq[:3], rotation_from_axis_angle(-dq[3:]) @ R)
    )
    np.testing.assert_allclose(stiffness_matrix(J, k) @ dq, J.T @ (k * dl), rtol=1e-4, atol=1e-2)


# ---------------------------------------------------------------------------------------------
# symmetry and frame invariance


@given(design_strategy(), tilt, angles, st.integers(1, 2))
def test_120_degree_symmetry(x, psi, phi, k):
    """Turning the direction by 120k deg permutes the legs and leaves every index unchanged."""
    mech = mechanism(x)
    p, R = loading_pose(mech, psi, phi)
    p2, R2 = loading_pose(mech, psi, phi + k * 2 * np.pi / 3)
    l1, l2 = leg_lengths(mech, p, R), leg_lengths(mech, p2, R2)
    np.testing.assert_allclose(l2, np.roll(l1, 2 * k), rtol=1e-12)
    assert stiffness_index(mech, p2, R2) == pytest.approx(stiffness_index(mech, p, R), rel=1e-12)
    assert load_index(mech, p2, R2) == pytest.approx(load_index(mech, p, R), rel=1e-9)


@given(design_strategy(), tilt, angles)
def test_mirror_symmetry(x, psi, phi):
    """The mirror y -> -y maps phi to -phi and swaps legs 1<->2, 3<->6, 4<->5."""
    mech = mechanism(x)
    l1 = leg_lengths(mech, *loading_pose(mech, psi, phi))
    l2 = leg_lengths(mech, *loading_pose(mech, psi, -phi))
    np.testing.assert_allclose(l2, l1[[1, 0, 5, 4, 3, 2]], rtol=1e-12)


@given(design_strategy(), tilt, angles, unit3, st.floats(-np.pi, np.pi), unit3)
def test_frame_invariance(x, psi, phi, axis, angle, shift):
    """Moving the whole rig rigidly (base and pose) changes no length and no leg force."""
    mech = mechanism(x)
    p, R = loading_pose(mech, psi, phi)
    axis = axis / max(np.linalg.norm(axis), 1e-9)
    G = rotation_from_axis_angle(angle * axis)
    t = 100 * shift
    moved = dataclasses.replace(mech, base_joints=mech.base_joints @ G.T + t)
    p2, R2 = G @ p + t, G @ R
    np.testing.assert_allclose(leg_lengths(moved, p2, R2), leg_lengths(mech, p, R), rtol=1e-10)
    J, J2 = jacobian(mech, p, R), jacobian(moved, p2, R2)
    # twists transform with G: J' = J diag(G^T, G^T)
    H = np.zeros((6, 6))
    H[:3, :3] = H[3:, 3:] = G
    np.testing.assert_allclose(J2, J @ H.T, atol=1e-9)
    W = rod_wrench(R[:, 2], 1e4)
    W2 = rod_wrench(R2[:, 2], 1e4)
    np.testing.assert_allclose(leg_forces(J2, W2), leg_forces(J, W), rtol=1e-7, atol=1e-6)
