"""Kinematic calibration, the model layer (issue 20, SPEC §12): quaternions, the measurement
equation and its Jacobian, observability, the fit, the pose planner."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from hexaload.model import Design, Rig, check_poses, leg_lengths, mechanism
from hexaload.model import identification as idf
from hexaload.model.rotations import rotation_from_axis_angle
from hexaload.validation import ParameterError

OPT = Design.from_name("paper-optimum")
#: SPEC §1 starting rig: every condition of the default campaign within the stroke.
RIG = Rig(base_radius=400.0, dead_length=150.0, loading_side="outboard", u_joint_max=45.0, leg_rigidity=1.4e8)
MECH = mechanism(OPT, RIG)
THETA0 = idf.rig_parameters(MECH)


@pytest.fixture(scope="module")
def plan30():
    return idf.plan_poses(MECH, 30, np.random.default_rng(11))


def _planted(seed, joints=0.5, offsets=0.3):
    g = np.random.default_rng(seed)
    return THETA0 + np.concatenate([joints * g.standard_normal(36), offsets * g.standard_normal(6)])


def _random_poses(rng, n, mech=MECH, t=60.0, a=0.2):
    p = mech.home_position + rng.uniform(-t, t, (n, 3))
    R = rotation_from_axis_angle(rng.uniform(-a, a, (n, 3)))
    return p, R


# ---------------------------------------------------------------------------------------------
# quaternions and parameter vectors
# ---------------------------------------------------------------------------------------------


def test_quaternions_round_trip_and_agree_with_scipy(rng):
    R = Rotation.random(500, random_state=1).as_matrix()
    R = np.concatenate([R, np.eye(3)[None], np.diag([1.0, -1.0, -1.0])[None], np.diag([-1.0, -1.0, 1.0])[None]])
    q = idf.quaternion_from_rotation(R)
    assert np.all(q[:, 0] >= 0)
    np.testing.assert_allclose(np.linalg.norm(q, axis=-1), 1.0, atol=1e-15)
    np.testing.assert_allclose(idf.rotation_from_quaternion(q), R, atol=1e-14)
    ref = Rotation.from_matrix(R).as_quat()  # (x, y, z, w)
    ref = np.concatenate([ref[:, 3:], ref[:, :3]], axis=-1)
    ref = np.where(ref[:, :1] < 0, -ref, ref)
    # at qw = 0 (rotations by 180 deg) q and -q are both valid with qw >= 0
    same = np.minimum(np.abs(q - ref).max(axis=-1), np.abs(q + ref).max(axis=-1))
    assert same.max() < 1e-12
    np.testing.assert_allclose(idf.quaternion_from_rotation(np.eye(3)), [1, 0, 0, 0], atol=0)
    # a quaternion is normalised before use
    np.testing.assert_allclose(idf.rotation_from_quaternion(2.0 * q[:5]), R[:5], atol=1e-14)


def test_parameters_pack_unpack_and_names():
    B, A, o = idf.unpack_parameters(THETA0)
    np.testing.assert_array_equal(B, MECH.base_joints)
    np.testing.assert_array_equal(A, MECH.platform_joints)
    np.testing.assert_array_equal(o, np.zeros(6))
    np.testing.assert_array_equal(idf.pack_parameters(B, A, o), THETA0)
    assert len(idf.PARAMETER_NAMES) == 42 and len(set(idf.PARAMETER_NAMES)) == 42
    assert idf.PARAMETER_NAMES[idf.LEG_PARAMETERS[2, 0]] == "B3_x"
    assert idf.PARAMETER_NAMES[idf.LEG_PARAMETERS[2, 5]] == "A3_z"
    assert idf.PARAMETER_NAMES[idf.LEG_PARAMETERS[2, 6]] == "o3"


def test_readings_are_leg_lengths_minus_offsets(rng):
    p, R = _random_poses(rng, 20)
    rig = Rig(**{**RIG.model_dump(), "leg_offsets": (0.1, -0.2, 0.3, -0.4, 0.5, -0.6)})
    m = mechanism(OPT, rig)
    np.testing.assert_allclose(idf.leg_readings(m, p, R), leg_lengths(m, p, R) - np.array(rig.leg_offsets), atol=0)
    theta = idf.rig_parameters(m)
    np.testing.assert_allclose(idf.model_readings(theta, p, R), idf.leg_readings(m, p, R), atol=1e-10)


# ---------------------------------------------------------------------------------------------
# Jacobian, noise model, observability
# ---------------------------------------------------------------------------------------------


def test_leg_rows_are_the_derivatives_of_the_readings(rng):
    p, R = _random_poses(rng, 9)
    theta = _planted(1)
    J = idf.identification_jacobian(theta, p, R)  # (54, 42)
    h = 1e-5
    for k in range(42):
        e = np.zeros(42)
        e[k] = h
        fd = (idf.model_readings(theta + e, p, R) - idf.model_readings(theta - e, p, R)).ravel() / (2 * h)
        np.testing.assert_allclose(J[:, k], fd, atol=1e-8)
    rows = idf.leg_rows(theta, p, R)
    for i in range(6):  # block diagonal: leg i's rows touch only its seven parameters
        others = np.setdiff1d(np.arange(42), idf.LEG_PARAMETERS[i])
        assert np.all(J[i::6][:, others] == 0)
        np.testing.assert_array_equal(J[i::6][:, idf.LEG_PARAMETERS[i]], rows[:, i, :])


def test_observability_is_the_dense_jacobian_svd_and_the_indices_follow_sun_hollerbach(rng):
    p, R = _random_poses(rng, 15)
    scale = idf.parameter_scale_vector((0.5, 0.3))
    w = rng.uniform(0.5, 2.0, (15, 6))
    obs = idf.observability(idf.leg_rows(THETA0, p, R), scale=scale, weights=w)
    J = idf.identification_jacobian(THETA0, p, R) * w.reshape(-1, 1) * scale
    s = np.linalg.svd(J, compute_uv=False)
    np.testing.assert_allclose(obs.singular_values, s, rtol=1e-10)
    L, m = 42, J.shape[0]
    ind = obs.indices()
    assert ind["O1"] == pytest.approx(np.prod(s ** (1 / L)) / math.sqrt(m), rel=1e-10)
    assert ind["O2"] == pytest.approx(s[-1] / s[0], rel=1e-10)
    assert ind["O3"] == pytest.approx(s[-1], rel=1e-10)
    assert ind["O4"] == pytest.approx(s[-1] ** 2 / s[0], rel=1e-10)
    assert ind["O5"] == pytest.approx(1 / np.sum(1 / s), rel=1e-10)
    assert obs.rank == 42 and obs.condition == pytest.approx(s[0] / s[-1], rel=1e-10)
    assert obs.identifiable().all() and obs.null_directions() == []


def test_measurement_sigma_matches_a_monte_carlo_of_the_tracker_and_encoder_noise():
    p, R = MECH.home_position + np.array([[30.0, -20.0, 40.0]]), rotation_from_axis_angle(np.array([[0.1, -0.05, 0.2]]))
    theta = _planted(2)
    kw = {"tracker_sigma_mm": 0.02, "tracker_sigma_deg": 0.005, "encoder_sigma_mm": 0.005}
    sig = idf.measurement_sigma(theta, p, R, **kw)[0]
    g = np.random.default_rng(5)
    n = 40_000
    pm = p + 0.02 * g.standard_normal((n, 3))
    Rm = rotation_from_axis_angle(np.radians(0.005) * g.standard_normal((n, 3))) @ R
    res = idf.model_readings(theta, pm, Rm) - idf.model_readings(theta, p, R) - 0.005 * g.standard_normal((n, 6))
    # the standard error of a standard deviation from n draws is sigma / sqrt(2 n) = 0.35 %
    np.testing.assert_allclose(res.std(axis=0), sig, rtol=0.015)


# ---------------------------------------------------------------------------------------------
# the fit
# ---------------------------------------------------------------------------------------------


def test_noise_free_measurements_recover_planted_errors_to_1e_6_mm(plan30):
    for seed in range(3):
        true = _planted(seed)
        r = idf.model_readings(true, plan30.position, plan30.rotation)
        fit = idf.identify(plan30.position, plan30.rotation, r, THETA0)
        # all 42 are identifiable from external pose measurements in the base frame (no gauge freedom left)
        assert fit.identifiable.all() and fit.observability.rank == 42
        assert np.abs(fit.theta - true).max() < 1e-6
        assert fit.rms_mm < 1e-8 and fit.rms0_mm > 0.1
        np.testing.assert_allclose(fit.deviation, true - THETA0, atol=1e-6)


def test_a_different_tracker_frame_moves_the_base_joints_rigidly_the_gauge_the_fit_cannot_see(plan30):
    """Poses measured in a frame T (rotated and shifted from the base frame) fit exactly too: the
    identified B_i are the true ones carried into T; A_i and o_i are unchanged."""
    true = _planted(4)
    r = idf.model_readings(true, plan30.position, plan30.rotation)
    Rt = rotation_from_axis_angle(np.array([0.002, -0.001, 0.003]))
    t = np.array([0.4, -0.3, 0.2])
    fit = idf.identify(plan30.position @ Rt.T + t, Rt @ plan30.rotation, r, THETA0)
    B, A, o = idf.unpack_parameters(true)
    Bi, Ai, oi = fit.parts()
    np.testing.assert_allclose(Bi, B @ Rt.T + t, atol=1e-6)
    np.testing.assert_allclose(Ai, A, atol=1e-6)
    np.testing.assert_allclose(oi, o, atol=1e-6)
    assert fit.rms_mm < 1e-8


def test_fewer_than_seven_poses_are_refused_with_the_reason(plan30):
    r = idf.model_readings(THETA0, plan30.position[:6], plan30.rotation[:6])
    with pytest.raises(ParameterError, match=r"at least 7 poses .*each leg has 7 parameters.*got 6"):
        idf.identify(plan30.position[:6], plan30.rotation[:6], r, THETA0)


def test_all_poses_at_home_leave_36_directions_unobservable_kept_at_nominal():
    N = 20
    p = np.broadcast_to(MECH.home_position, (N, 3))
    R = np.broadcast_to(np.eye(3), (N, 3, 3))
    true = _planted(3)
    r = idf.model_readings(true, p, R)
    fit = idf.identify(p, R, r, THETA0)
    obs = fit.observability
    assert obs.rank == 6 and len(obs.null_directions()) == 36 and obs.condition == math.inf
    assert not fit.identifiable.any() and np.isnan(fit.std).all()
    # the one observable direction per leg is fitted: the home readings are reproduced
    assert fit.rms_mm < 1e-9
    # the correction is minimum-norm: no component along the unobservable directions
    for v in obs.null_directions():
        assert abs(v @ fit.deviation) < 1e-9


def test_pure_translations_leave_a_and_b_shifted_together_unobservable(rng):
    p = MECH.home_position + rng.uniform(-50, 50, (25, 3))
    R = np.broadcast_to(np.eye(3), (25, 3, 3))
    fit = idf.identify(p, R, idf.model_readings(_planted(5), p, R), THETA0)
    null = fit.observability.null_directions()
    assert len(null) == 18  # three per leg: B_i and A_i moved by the same vector
    for v in null:
        for i in range(6):
            b, a = v[idf.LEG_PARAMETERS[i, :3]], v[idf.LEG_PARAMETERS[i, 3:6]]
            np.testing.assert_allclose(b, a, atol=1e-9)
    ident = dict(zip(idf.PARAMETER_NAMES, fit.identifiable, strict=True))
    assert all(ident[f"o{i}"] for i in range(1, 7)) and not any(ident[f"B{i}_x"] for i in range(1, 7))


def test_noisy_fits_report_honest_standard_deviations_over_20_seeds(plan30):
    """Tracker 0.02 mm / 0.005 deg and encoders 0.005 mm, weighted by that noise model: every
    parameter within 4 reported standard deviations of the planted value, every seed."""
    true = _planted(6)
    p0, R0 = plan30.position, plan30.rotation
    r0 = idf.model_readings(true, p0, R0)
    z_all, s0 = [], []
    for seed in range(20):
        g = np.random.default_rng(1000 + seed)
        pm = p0 + 0.02 * g.standard_normal(p0.shape)
        Rm = rotation_from_axis_angle(np.radians(0.005) * g.standard_normal(p0.shape)) @ R0
        rm = r0 + 0.005 * g.standard_normal(r0.shape)
        sig = idf.measurement_sigma(THETA0, pm, Rm, tracker_sigma_mm=0.02, tracker_sigma_deg=0.005, encoder_sigma_mm=0.005)
        fit = idf.identify(pm, Rm, rm, THETA0, sigma=sig)
        assert fit.identifiable.all() and np.isfinite(fit.std).all()
        z_all.append((fit.theta - true) / fit.std)
        s0.append(fit.sigma0)
    z = np.array(z_all)
    assert np.abs(z).max() < 4.0
    # and the standard deviations are not inflated either: the z-scores spread like N(0, 1)
    assert 0.85 < z.std() < 1.15
    assert 0.9 < np.mean(s0) < 1.1


# ---------------------------------------------------------------------------------------------
# planning
# ---------------------------------------------------------------------------------------------


def test_planned_poses_are_feasible_distinct_reproducible_and_better_than_random(plan30):
    P = plan30
    assert P.position.shape == (30, 3) and P.rotation.shape == (30, 3, 3)
    f = check_poses(MECH, P.position, P.rotation)
    assert f.feasible.all()
    L = leg_lengths(MECH, P.position, P.rotation)
    assert L.min() >= float(MECH.l_min) + 2.0 and L.max() <= float(MECH.l_max) - 2.0
    np.testing.assert_allclose(P.readings, L, atol=0)  # no offsets in this rig
    assert len({tuple(np.round(x, 9)) for x in P.position}) == 30
    again = idf.plan_poses(MECH, 30, np.random.default_rng(11))
    np.testing.assert_array_equal(again.position, P.position)
    assert P.observability.rank == 42
    assert P.observability.sigma_min > 3 * P.random_observability.sigma_min
    # general 6-DOF poses: tilt and torsion (rotation about the platform axis) both present
    q = idf.quaternion_from_rotation(P.rotation)
    assert np.abs(q[:, 3]).max() > 0.02 and np.abs(q[:, 1:3]).max() > 0.05


def test_exchange_improves_on_the_greedy_start_and_on_random_subsets():
    rng = np.random.default_rng(3)
    p, R, _ = idf.candidate_poses(MECH, 300, rng)
    G = idf.leg_rows(THETA0, p, R)
    chosen, swaps = idf.select_poses(G, 10, np.random.default_rng(0), max_sweeps=50)
    greedy, _ = idf.select_poses(G, 10, np.random.default_rng(0), max_sweeps=0)
    assert len(set(chosen.tolist())) == 10 and swaps > 0

    def o3(idx):
        return idf.observability(G[idx]).sigma_min

    assert o3(chosen) > o3(greedy)
    best_random = max(o3(rng.choice(300, 10, replace=False)) for _ in range(200))
    assert o3(chosen) > best_random


def test_planned_poses_respect_interference_when_the_rig_has_bodies():
    rig = Rig(**{**RIG.model_dump(), "barrel_diameter": 90.0, "rod_diameter": 50.0, "leg_clearance": 20.0})
    m = mechanism(OPT, rig)
    P = idf.plan_poses(m, 10, np.random.default_rng(2), candidates=300)
    f = check_poses(m, P.position, P.rotation)
    assert f.feasible.all() and f.clearance.min() >= 20.0


def test_plan_arguments_are_checked():
    with pytest.raises(ParameterError, match=r"n must be an integer >= 7, got 6"):
        idf.plan_poses(MECH, 6, np.random.default_rng(0))
    with pytest.raises(ParameterError, match=r"candidates must be an integer >= n \(30\), got 20"):
        idf.plan_poses(MECH, 30, np.random.default_rng(0), candidates=20)
    with pytest.raises(TypeError, match="numpy.random.Generator"):
        idf.candidate_poses(MECH, 10, 0)
    with pytest.raises(ValueError, match="only .* feasible calibration poses"):
        # legs within 0.01 mm of the home length: random draws (almost) never hit that
        half = 0.5 * float(MECH.l_max - MECH.l_min)
        idf.candidate_poses(MECH, 10, np.random.default_rng(0), margin_mm=half - 0.01, batch=1000, max_draws=3000)
