"""Regression pins of the README's headline numbers, and hand checks that guard them.

The pins (marker ``pin``) hold the numbers the README reports: the default-rig indices of both
built-in designs with their binding WSI limits, and the calibration residual table of
``hexaload calibrate --score``. They are not correctness tests; they fail when a change moves a
published number. The hand checks beside them are correctness tests of the quantities those
numbers rest on, built so that a small error in a limit or a frame is caught: poses just inside
and just outside the leg-length and U-joint limits (computed by hand from the joint
coordinates), the forward-kinematics step counts, the sign of the calibration's relative
error, the moment block of ``local_stiffness_matrix`` and the default mutation probability of
``VectorPM``.
"""

from __future__ import annotations

import numpy as np
import pytest

from hexaload.model import Design, Rig, check_poses, loading_pose, mechanism
from hexaload.model.kinematics import forward_kinematics, leg_lengths


@pytest.fixture(scope="module")
def records():
    from hexaload.model.evaluate import index_records
    from hexaload.model.indices import IndexSettings

    names = ["baseline", "paper-optimum"]
    return {r["label"]: r for r in index_records(names, [Design.from_name(n) for n in names], Rig(), IndexSettings())}


# README, "Default rig": hexaload column, with the binding limit of the WSI
HEADLINE = {
    "baseline": (18.18, 1.164, 3.448, ("u_joint", 53.0, 3)),
    "paper-optimum": (23.88, 1.184, 3.034, ("leg_too_short", 26.0, 2)),
}


@pytest.mark.pin
@pytest.mark.parametrize("name", sorted(HEADLINE))
def test_default_rig_indices_and_binding_limits_are_pinned(records, name):
    wsi, gsi, gli, (constraint, azimuth, leg) = HEADLINE[name]
    r = records[name]
    assert (round(r["wsi_deg"], 2), round(r["gsi_kn_per_um"], 3), round(r["gli"], 3)) == (wsi, gsi, gli)
    lim = r["wsi_limit"]
    assert (lim["constraint"], lim["azimuth_deg"], lim["leg"]) == (constraint, azimuth, leg)


@pytest.mark.pin
def test_calibration_residual_table_is_pinned():
    """README: relative errors -8.2, +5.8, -16.9 / -17.1, -6.8, -42.4 %; RMS 20.5 %, largest 42.4 %;
    x_opt against x_init: WSI +31.4 %, GSI +1.6 %, GLI -12.0 %."""
    from hexaload.studies.calibration import score_markdown, score_rig

    s = score_rig(Rig(), refit_rigidity=False)
    rel = np.round(100 * np.asarray(s["rel_error"]), 1).tolist()
    assert rel == [[-8.2, 5.8, -16.9], [-17.1, -6.8, -42.4]]
    assert round(100 * s["rms"], 1) == 20.5 and round(100 * s["max_abs"], 1) == 42.4
    values = np.asarray(s["values"])
    gain = np.round(100 * (values[1] / values[0] - 1), 1).tolist()
    assert gain == [31.4, 1.6, -12.0]
    assert round(100 * s["min_improvement"], 1) == -12.0
    text = score_markdown(s)
    for cell in ("−8.2 %", "+5.8 %", "−42.4 %") if "−" in text else ("-8.2 %", "+5.8 %", "-42.4 %"):
        assert cell in text


def test_calibration_relative_error_is_ours_minus_paper_over_paper():
    """Sign and reference of the relative error: (hexaload - paper) / paper, by hand."""
    from hexaload import paper
    from hexaload.studies.calibration import score_rig

    s = score_rig(Rig(), refit_rigidity=False)
    values = np.asarray(s["values"])
    wsi_paper = paper.TABLE4["baseline"][0]
    assert wsi_paper == 19.8
    assert s["rel_error"][0][0] == pytest.approx((values[0, 0] - wsi_paper) / wsi_paper)
    assert s["rel_error"][0][0] < 0 < s["rel_error"][0][1]  # WSI below the paper's 19.8, GSI above 1.101


# ---------------------------------------------------------------------------------------------
# hand checks of the limits


def _hand_legs(mech, p, R):
    """Leg vectors b->a by hand: p + R a_i - b_i from the joint coordinates."""
    a = np.einsum("...jk,ik->...ij", R, mech.platform_joints)
    return p[..., None, :] + a - mech.base_joints


@pytest.fixture(scope="module")
def baseline():
    return mechanism(Design.from_name("baseline"), Rig())


def test_leg_length_limits_by_hand(baseline):
    """l_min = stroke + dead length, l_max = l_min + stroke; poses 0.1 % inside and outside."""
    rig, d = Rig(), Design.from_name("baseline")
    assert float(baseline.l_min) == d.stroke + rig.dead_length
    assert float(baseline.l_max) == 2 * d.stroke + rig.dead_length
    R = np.eye(3)
    for bound, field in ((float(baseline.l_max), "leg_too_long"), (float(baseline.l_min), "leg_too_short")):
        for factor, violated in ((1 - 1e-3, field == "leg_too_short"), (1 + 1e-3, field == "leg_too_long")):
            target = bound * factor  # the longest (shortest) leg at this length, by vertical translation
            lo, hi = 1.0, 3000.0
            for _ in range(200):
                z = 0.5 * (lo + hi)
                legs = np.linalg.norm(_hand_legs(baseline, np.array([0.0, 0.0, z]), R), axis=-1)
                ext = legs.max() if field == "leg_too_long" else legs.min()
                lo, hi = (z, hi) if ext < target else (lo, z)
            f = check_poses(baseline, np.array([0.0, 0.0, z]), R)
            assert bool(np.asarray(getattr(f, field)).any()) is violated, (field, factor)


def test_u_joint_limit_by_hand(baseline):
    """The U-joint angle (leg against the base normal) at 47.8 deg passes, at 48.2 deg fails."""
    assert Rig().u_joint_max == 48.0
    z = float(baseline.home_height)
    for angle, violated in ((47.8, False), (48.2, True)):
        lo, hi = 0.0, 2000.0
        for _ in range(200):
            x = 0.5 * (lo + hi)
            v = _hand_legs(baseline, np.array([x, 0.0, z]), np.eye(3))
            u = np.degrees(np.arccos(v[..., 2] / np.linalg.norm(v, axis=-1))).max()
            lo, hi = (x, hi) if u < angle else (lo, x)
        f = check_poses(baseline, np.array([x, 0.0, z]), np.eye(3))
        assert bool(np.asarray(f.u_joint).any()) is violated, angle


def test_forward_kinematics_takes_few_newton_steps(baseline):
    """From the home pose to loaded poses in 3-4 steps (an update in the wrong frame takes 15-28)."""
    psi, phi = np.deg2rad([0.0, 5.0, 10.0, 15.0]), np.deg2rad(30.0)
    p, R = loading_pose(baseline, psi, phi)
    p0 = np.broadcast_to([0.0, 0.0, float(baseline.home_height)], p.shape)
    fk = forward_kinematics(baseline, leg_lengths(baseline, p, R), p0, np.broadcast_to(np.eye(3), R.shape))
    assert fk.converged.all()
    assert fk.iterations.tolist() == [0, 3, 4, 4]
    assert np.abs(fk.position - p).max() < 1e-6 and np.abs(fk.rotation - R).max() < 1e-9


def test_local_stiffness_moment_block_by_hand():
    """K_local = diag(R^T, R^T) K diag(R, R): the moment block is R^T K_mm R, the coupling R^T K_fm R."""
    from hexaload.model.statics import local_stiffness_matrix

    rng = np.random.default_rng(3)
    A = rng.normal(size=(6, 6))
    K = A @ A.T
    c, s = np.cos(0.4), np.sin(0.4)
    R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]) @ np.array([[1.0, 0, 0], [0, c, -s], [0, s, c]])
    L = local_stiffness_matrix(K, R)
    assert np.allclose(L[3:, 3:], R.T @ K[3:, 3:] @ R, atol=1e-12)
    assert np.allclose(L[:3, 3:], R.T @ K[:3, 3:] @ R, atol=1e-12)
    assert np.allclose(L[:3, :3], R.T @ K[:3, :3] @ R, atol=1e-12)


def test_vector_pm_default_mutation_probability():
    """Deb's NSGA-II: every individual is considered (prob 1.0), each gene with p_m = 1/n_var."""
    from hexaload.optimisation.operators import VectorPM

    pm = VectorPM(20.0)
    assert float(pm.prob.value if hasattr(pm.prob, "value") else pm.prob) == 1.0
    assert pm.check(5)["prob_var"].tolist() == [0.2] * 5
    assert VectorPM(20.0, prob_var=0.5).check(4)["prob_var"].tolist() == [0.5] * 4


# ---------------------------------------------------------------------------------------------
# operator defaults (mutants of optimisation/operators.py that survived the suite; docs/testing.md)


def test_operator_defaults_are_the_documented_ones():
    from hexaload.optimisation.operators import VectorPM, polynomial_mutation, sbx

    assert float(VectorPM(20.0, prob=0.5).prob.value if hasattr(VectorPM(20.0, prob=0.5).prob, "value")
                 else VectorPM(20.0, prob=0.5).prob) == 0.5  # fmt: skip
    X = np.full((50, 5), 0.5)
    lo, hi = np.zeros(5), np.ones(5)
    # default at_least_once=False: with p_m = 0 nothing moves
    assert np.array_equal(polynomial_mutation(X, lo, hi, 20.0, 0.0, np.random.default_rng(0)), X)
    # default prob_var = prob_exch = 0.5: about half the genes of children differ from their parents
    a = np.zeros((400, 5)) + 0.2
    b = np.zeros((400, 5)) + 0.8
    c1, c2 = sbx(a, b, lo, hi, 20.0, rng=np.random.default_rng(1))
    changed = np.mean(~np.isclose(c1, a) & ~np.isclose(c1, b))
    assert 0.35 < changed < 0.65
