"""The edges of the feasibility limits (SPEC §4), found by mutation testing (docs/testing.md).

The limits are closed: a leg at ``l_min`` or ``l_max`` (and within the relative tolerance
:data:`~hexaload.model.feasibility.LENGTH_RTOL` of them), or at exactly the U-joint or S-joint
limit, is feasible. The home pose of ``home_fraction = 0`` (``= 1``) has every leg at ``l_min``
(``l_max``) up to rounding and must not be rejected, by ``check_poses`` or by the kernel.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from hexaload.model import Design, Rig, check_poses, mechanism
from hexaload.model.feasibility import LENGTH_RTOL
from hexaload.model.indices import evaluate_loading_poses
from hexaload.model.kinematics import leg_vectors


def _home(mech):
    return np.array([0.0, 0.0, float(mech.home_height)]), np.eye(3)


def _off_home(mech):
    """A pose off home whose six legs differ in length and angles (mm apart, not rounding)."""
    c, s = np.cos(0.05), np.sin(0.05)
    return np.array([20.0, -10.0, float(mech.home_height) + 5.0]), np.array([[1.0, 0, 0], [0, c, -s], [0, s, c]])


@pytest.mark.parametrize("fraction, field", [(0.0, "leg_too_short"), (1.0, "leg_too_long")])
def test_home_pose_at_a_length_limit_is_feasible(fraction, field):
    """Home at ``l_min`` (fraction 0) or ``l_max`` (fraction 1): every leg at the limit by
    construction (to rounding), feasible for ``check_poses`` and for the search kernel."""
    rig = Rig(home_fraction=fraction, u_joint_max=80.0, s_joint_max=80.0, min_inverse_condition=0.0)
    mech = mechanism(Design.from_name("baseline"), rig)
    limit = float(mech.l_min if fraction == 0.0 else mech.l_max)
    p, R = _home(mech)
    legs = np.linalg.norm(leg_vectors(mech, p, R), axis=-1)
    np.testing.assert_allclose(legs, limit, rtol=1e-14)
    f = check_poses(mech, p, R)
    assert not np.asarray(getattr(f, field)).any()
    assert bool(f.feasible)
    code, _, _ = evaluate_loading_poses(mechanism(Design.from_name("baseline").to_array()[None], rig), [[0.0]], [[0.0]])
    assert code.tolist() == [[-1]]


def _with(mech, **fields):
    return dataclasses.replace(mech, **{k: np.asarray(v, dtype=float) for k, v in fields.items()})


def _limit_whose_band_edge_is(length, sign):
    """A float ``l`` with ``l * (1 + sign * LENGTH_RTOL) == length`` exactly (the band's edge)."""
    l0 = length / (1 + sign * LENGTH_RTOL)
    for k in range(-8, 9):
        cand = l0
        for _ in range(abs(k)):
            cand = np.nextafter(cand, np.inf if k > 0 else -np.inf)
        if cand * (1 + sign * LENGTH_RTOL) == length:
            return float(cand)
    raise AssertionError("no float limit found")  # pragma: no cover


def test_length_limits_are_closed_at_the_tolerance_band():
    """A leg exactly at ``l_min (1 - rtol)`` or ``l_max (1 + rtol)`` passes; one rounding step
    (a few rtol) beyond fails; a leg exactly at ``l_min`` / ``l_max`` passes."""
    mech = mechanism(Design.from_name("baseline"))
    p, R = _off_home(mech)
    L = np.linalg.norm(leg_vectors(mech, p, R), axis=-1)
    shortest, longest = float(L.min()), float(L.max())
    assert np.sort(L)[1] - shortest > 1.0 and longest - np.sort(L)[-2] > 1.0

    # exactly at the limits
    f = check_poses(_with(mech, l_min=shortest, l_max=longest), p, R)
    assert not f.leg_too_short.any() and not f.leg_too_long.any()
    # exactly at the edges of the tolerance band
    f = check_poses(_with(mech, l_min=_limit_whose_band_edge_is(shortest, -1)), p, R)
    assert not f.leg_too_short.any()
    f = check_poses(_with(mech, l_max=_limit_whose_band_edge_is(longest, +1)), p, R)
    assert not f.leg_too_long.any()
    # three tolerances beyond the limits: violated, by the legs at the extreme
    f = check_poses(_with(mech, l_min=shortest * (1 + 3 * LENGTH_RTOL)), p, R)
    assert f.leg_too_short.tolist() == (L == shortest).tolist()
    f = check_poses(_with(mech, l_max=longest * (1 - 3 * LENGTH_RTOL)), p, R)
    assert f.leg_too_long.tolist() == (L == longest).tolist()


def test_joint_limits_are_closed():
    """A leg whose angle cosine equals the limit's cosine passes; the next float above fails."""
    mech = mechanism(Design.from_name("baseline"))
    p, R = _off_home(mech)
    v = leg_vectors(mech, p, R)
    length = np.linalg.norm(v, axis=-1)
    cos_u = v[..., 2] / length
    cos_s = v @ R[:, 2] / length
    cu, cs = float(cos_u.min()), float(cos_s.min())
    assert not check_poses(_with(mech, cos_u_max=cu), p, R).u_joint.any()
    assert not check_poses(_with(mech, cos_s_max=cs), p, R).s_joint.any()
    assert check_poses(_with(mech, cos_u_max=np.nextafter(cu, 2.0)), p, R).u_joint.tolist() == (cos_u == cu).tolist()
    assert check_poses(_with(mech, cos_s_max=np.nextafter(cs, 2.0)), p, R).s_joint.tolist() == (cos_s == cs).tolist()


def test_singularity_and_clearance_limits_are_closed():
    """A pose whose inverse condition equals ``min_inverse_condition`` is not singular, and a
    clearance equal to ``leg_clearance`` is not an interference; the next float above is."""
    rig = Rig(barrel_diameter=80.0, bore_diameter=60.0, rod_diameter=40.0, leg_clearance=0.0)
    mech = mechanism(Design.from_name("baseline"), rig)
    p, R = _off_home(mech)
    f = check_poses(mech, p, R)
    ratio, clear = float(f.inverse_condition), float(np.nanmin(f.clearance))
    assert 0 < ratio < 1 and clear > 0 and not f.singular and not f.leg_interference.any()
    assert not check_poses(_with(mech, min_inverse_condition=ratio), p, R).singular
    assert check_poses(_with(mech, min_inverse_condition=np.nextafter(ratio, 2.0)), p, R).singular
    assert not check_poses(_with(mech, leg_clearance=clear), p, R).leg_interference.any()
    touching = check_poses(_with(mech, leg_clearance=np.nextafter(clear, np.inf)), p, R).leg_interference
    assert touching.tolist() == (f.clearance == clear).tolist()


def test_clearances_without_bodies_are_72_nans_and_no_interference():
    mech = mechanism(Design.from_name("baseline"))
    f = check_poses(mech, *_off_home(mech))
    assert f.clearance.shape == (72,) and np.isnan(f.clearance).all()
    assert f.leg_interference.shape == (72,) and not f.leg_interference.any()
    f = check_poses(mech, *_off_home(mech), clearances_always=True)
    assert f.clearance.shape == (72,) and (f.clearance > 0).all()


def test_inverse_condition_by_hand():
    """sigma_min / sigma_max of diagonal matrices (also below 1: scale-free); 0 for a zero or
    non-finite matrix, each matrix of a batch on its own, and without a RuntimeWarning."""
    import warnings

    from hexaload.model.feasibility import inverse_condition

    Jn = np.stack([0.5 * np.eye(6), np.diag([0.5, 0.4, 0.3, 0.25, 0.5, 0.5]), np.zeros((6, 6)), np.eye(6), np.eye(6)])
    Jn[3, 2, 4] = np.nan
    Jn[4, 0, 0] = np.inf
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        got = inverse_condition(Jn)
    np.testing.assert_allclose(got, [1.0, 0.5, 0.0, 0.0, 0.0], rtol=1e-15, atol=0)
    # one bad matrix does not spoil the others
    np.testing.assert_allclose(inverse_condition(Jn[[3, 1]]), [0.0, 0.5], rtol=1e-15)


def test_normalised_jacobian_of_an_integer_jacobian():
    """The moment columns are divided by the platform radius also when J holds integers."""
    from hexaload.model.feasibility import normalised_jacobian

    mech = mechanism(Design.from_name("baseline"))
    Jn = normalised_jacobian(mech, np.ones((6, 6), dtype=int), 0)
    r = float(mech.platform_radius)
    np.testing.assert_array_equal(Jn[:, :3], 1.0)
    np.testing.assert_allclose(Jn[:, 3:], 1.0 / r, rtol=1e-15)


def test_first_violation_treats_any_nonzero_as_violated():
    from hexaload.model.feasibility import first_violation

    v = np.array([[0, 0, 0, 0, 0, 0], [0, 1, 3, 0, 0, 1], [2, 5, 0, 0, 0, 0]])
    assert first_violation(v).tolist() == [-1, 1, 0]


def test_kernel_lli_only_where_the_cheap_tests_pass(rng):
    """The kernel's LLI at loading poses (``evaluate_loading_poses``) is NaN wherever a leg
    length, joint angle or interference test fails, and is the numpy ``load_index`` at the
    feasible (and any merely singular) poses."""
    from hexaload.model import CONSTRAINTS, loading_pose
    from hexaload.model.statics import load_index
    from tests.conftest import random_designs

    # home near l_min, so that tilting shortens legs below it
    rig = Rig(base_radius=400.0, dead_length=150.0, loading_side="outboard", min_inverse_condition=0.1, home_fraction=0.1)
    mech = mechanism(random_designs(rng, 6), rig)
    psi = rng.uniform(0, np.deg2rad(60), (6, 400))
    phi = rng.uniform(0, 2 * np.pi, (6, 400))
    code, _, lli = evaluate_loading_poses(mech, psi, phi)
    singular = CONSTRAINTS.index("singular")
    cheap_fail = (code >= 0) & (code != singular)
    assert cheap_fail.any() and (code == -1).any()
    assert (code[cheap_fail] == 0).any()  # leg_too_short among them
    assert np.isnan(lli[cheap_fail]).all()
    ok = ~cheap_fail
    p, R = loading_pose(mech, psi, phi)
    np.testing.assert_allclose(lli[ok], load_index(mech, p, R)[ok], rtol=1e-9)


def test_leg_clearance_is_no_condition_without_bodies(rng):
    """Without any diameter set, a large ``leg_clearance`` changes nothing: the axes' distances
    are no condition (SPEC §11.1), for ``check_poses`` and for the kernel."""
    from hexaload.model import CONSTRAINTS, first_violation, loading_pose

    mech = mechanism(Design.from_name("baseline").to_array()[None], Rig(leg_clearance=1000.0))
    assert not mech.has_body.any()
    psi = rng.uniform(0, np.deg2rad(40), (1, 200))
    phi = rng.uniform(0, 2 * np.pi, (1, 200))
    code, _, _ = evaluate_loading_poses(mech, psi, phi)
    f = check_poses(mech, *loading_pose(mech, psi, phi))
    assert not f.leg_interference.any()
    assert (code == -1).any() and not (code == CONSTRAINTS.index("leg_interference")).any()
    np.testing.assert_array_equal(code, first_violation(f.violations))
