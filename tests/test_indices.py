"""Feasibility and the indices WSI, GSI, GLI."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from hexaload.model import (
    LIMIT_NAMES,
    Design,
    IndexSettings,
    Rig,
    check_poses,
    compute_indices,
    first_violation,
    jacobian,
    load_index,
    loading_pose,
    mechanism,
    stiffness_index,
    workspace_boundary,
)
from hexaload.model.feasibility import CONSTRAINTS, inverse_condition, normalised_jacobian
from hexaload.model.indices import evaluate_loading_poses
from hexaload.model.registry import INDICES
from hexaload.model.statics import leg_forces, rod_wrench
from tests.conftest import design_strategy, random_designs


def brute_force_boundary(design, rig, phi, step_deg=0.02, psi_max_deg=60.0):
    """psi_b(phi) by a plain scan with check_poses: the last feasible psi before the first failure."""
    mech = mechanism(design, rig)
    psi = np.deg2rad(np.arange(0.0, psi_max_deg + 1e-9, step_deg))
    P, F = np.meshgrid(psi, phi, indexing="ij")
    feas = check_poses(mech, *loading_pose(mech, P, F)).feasible  # (npsi, nphi)
    first_bad = np.where((~feas).any(axis=0), np.argmax(~feas, axis=0), psi.size)
    return np.where(first_bad >= psi.size, psi[-1], np.where(first_bad == 0, 0.0, psi[np.maximum(first_bad - 1, 0)]))


# ---------------------------------------------------------------------------------------------
# feasibility


@pytest.mark.parametrize("threshold", [0.01, 0.1])
def test_fast_feasibility_matches_check_poses(rng, threshold):
    """The search's fused evaluation (Frobenius bounds + SVD fallback) decides as check_poses."""
    # the SPEC's starting rig, where many poses of the random grid are near-singular
    rig = Rig(base_radius=400.0, dead_length=150.0, loading_side="outboard", min_inverse_condition=threshold)
    designs = random_designs(rng, 6)
    mech = mechanism(designs, rig)
    psi = rng.uniform(0, np.deg2rad(60), (6, 400))
    phi = rng.uniform(0, 2 * np.pi, (6, 400))
    code, leg, _ = evaluate_loading_poses(mech, psi, phi)
    rep = check_poses(mech, *loading_pose(mech, psi, phi))
    expected = first_violation(rep.violations)
    np.testing.assert_array_equal(code, expected)
    assert (code == -1).any() and (code >= 0).any()
    if threshold >= 0.1:
        assert (code == CONSTRAINTS.index("singular")).any(), "the high threshold should make some poses singular"
    # the leg reported is one that violates the reported constraint
    per_leg = np.stack([rep.leg_too_short, rep.leg_too_long, rep.u_joint, rep.s_joint], axis=-2)
    for c in range(4):
        m = code == c
        if m.any():
            chosen = np.take_along_axis(per_leg[m][:, c, :], (leg[m] - 1)[:, None], axis=-1)
            assert chosen.all()


def test_each_constraint_is_reported_separately():
    rig = Rig()
    mech = mechanism(Design.from_name("baseline"), rig)
    p, R = loading_pose(mech, np.deg2rad(40.0), 0.0)
    rep = check_poses(mech, p, R)
    assert rep.violations.shape == (len(CONSTRAINTS),)
    assert rep.leg_too_short.shape == (6,)
    assert not rep.feasible
    # home pose: feasible, nothing violated
    rep0 = check_poses(mech, *loading_pose(mech, 0.0, 0.0))
    assert rep0.feasible and not rep0.violations.any()
    assert rep0.inverse_condition > rig.min_inverse_condition


# ---------------------------------------------------------------------------------------------
# WSI


@given(design_strategy())
def test_symmetric_wsi_search_equals_full_circle(x):
    sym = compute_indices(x, settings=IndexSettings(use_symmetry=True))
    full = compute_indices(x, settings=IndexSettings(use_symmetry=False))
    assert sym.wsi_deg == pytest.approx(full.wsi_deg, abs=1e-9)
    assert sym.gsi_kn_per_um == pytest.approx(full.gsi_kn_per_um, rel=1e-9)
    assert sym.gli == pytest.approx(full.gli, rel=1e-9)
    assert sym.limit == full.limit
    for key in ("peak_leg_force_n", "min_lsi_kn_per_um", "min_inverse_condition"):
        assert getattr(sym, key) == pytest.approx(getattr(full, key), rel=1e-9, nan_ok=True), key


def test_boundary_is_120_periodic_and_mirror_symmetric():
    x = Design.from_name("paper-optimum")
    phi = np.deg2rad(np.arange(0.0, 360.0, 5.0))
    psi_b, _ = workspace_boundary(x, phi=phi)
    np.testing.assert_allclose(psi_b, np.roll(psi_b, 24), atol=1e-12)  # 120 deg = 24 steps
    mirrored, _ = workspace_boundary(x, phi=-phi)
    np.testing.assert_allclose(psi_b, mirrored, atol=1e-12)


def test_wsi_matches_brute_force_scan_within_spec_accuracy(rng):
    """Against a 0.02 deg scan with check_poses at the same azimuths: within 0.05 deg."""
    rig = Rig()
    st_ = IndexSettings()
    phi = st_.azimuths()
    for x in random_designs(rng, 4):
        psi_b, _ = workspace_boundary(x, rig, phi=phi)
        ref = brute_force_boundary(x, rig, phi)
        np.testing.assert_allclose(np.rad2deg(psi_b), np.rad2deg(ref), atol=0.05)
        assert compute_indices(x, rig).wsi_deg == pytest.approx(np.rad2deg(ref.min()), abs=0.05)


def test_wsi_matches_brute_force_when_singularity_binds(rng):
    rig = Rig(base_radius=400.0, loading_side="outboard", min_inverse_condition=0.1, u_joint_max=80.0, s_joint_max=90.0, dead_length=600.0)
    st_ = IndexSettings()
    phi = st_.azimuths()
    found = False
    for x in random_designs(rng, 6):
        res = compute_indices(x, rig)
        if LIMIT_NAMES[int(res.limit)] != "singular":
            continue
        found = True
        ref = brute_force_boundary(x, rig, phi)
        assert res.wsi_deg == pytest.approx(np.rad2deg(ref.min()), abs=0.05)
    assert found, "expected some designs limited by the singularity test under this rig"


def test_home_infeasible_gives_zero_wsi():
    """With a 20 deg U-joint limit, the short legs of a 300 mm stroke lean too far at home."""
    rig = Rig(base_radius=400.0, dead_length=150.0, loading_side="outboard", u_joint_max=20.0)
    short = Design(rod_length=300, theta_platform=25, theta_base=25, radius_ratio=0.9, stroke=300)
    long_ = Design(rod_length=300, theta_platform=25, theta_base=25, radius_ratio=0.9, stroke=500)
    # by hand: horizontal leg offset d and home length l_home
    d = np.sqrt(400**2 + 360**2 - 2 * 400 * 360 * np.cos(np.deg2rad(35.0)))
    assert np.rad2deg(np.arcsin(d / (300 + 150 + 150))) > 20.0
    assert np.rad2deg(np.arcsin(d / (500 + 150 + 250))) < 20.0
    res = compute_indices(np.stack([short.to_array(), long_.to_array()]), rig)
    assert res.wsi_deg[0] == 0.0
    assert LIMIT_NAMES[res.limit[0]] == "u_joint"
    assert res.wsi_deg[1] > 0.0
    # with a zero cap the indices are those of the home pose
    mech = mechanism(short, rig)
    p, R = loading_pose(mech, 0.0, 0.0)
    assert res.gsi_kn_per_um[0] == pytest.approx(stiffness_index(mech, p, R))
    assert res.gli[0] == pytest.approx(load_index(mech, p, R))


def test_no_home_pose_is_reported():
    rig = Rig(dead_length=0.0, home_fraction=0.0, base_radius=2000.0)  # legs of 300 mm, joints far apart
    x = Design(rod_length=300, theta_platform=15, theta_base=15, radius_ratio=1.0, stroke=300)
    res = compute_indices(x, rig)
    assert res.wsi_deg == 0.0
    assert LIMIT_NAMES[int(res.limit)] == "no_home_pose"
    assert np.isnan(res.gsi_kn_per_um) and np.isnan(res.gli)


def test_search_cap_is_reported():
    rig = Rig(psi_search_max=5.0)
    res = compute_indices(Design.from_name("baseline"), rig)
    assert res.wsi_deg == pytest.approx(5.0)
    assert LIMIT_NAMES[int(res.limit)] == "psi_search_max"


def test_limit_is_the_constraint_violated_just_outside_the_cap():
    x = Design.from_name("baseline")
    res = compute_indices(x)
    mech = mechanism(x)
    phi = np.deg2rad(res.limit_azimuth_deg)
    inside = check_poses(mech, *loading_pose(mech, np.deg2rad(res.wsi_deg - 0.02), phi))
    outside = check_poses(mech, *loading_pose(mech, np.deg2rad(res.wsi_deg + 0.02), phi))
    assert inside.feasible
    name = LIMIT_NAMES[int(res.limit)]
    assert getattr(outside, name)[res.limit_leg - 1]


# ---------------------------------------------------------------------------------------------
# GSI and GLI


def reference_gsi_gli(x, rig, wsi_deg, n_psi=400, n_phi=721):
    """Dense midpoint rule in (1 - cos psi, phi) over the full cap; GLI on a dense polar grid."""
    mech = mechanism(x, rig)
    umax = 1 - np.cos(np.deg2rad(wsi_deg))
    u = (np.arange(n_psi) + 0.5) / n_psi * umax
    phi = np.linspace(0, 2 * np.pi, n_phi, endpoint=False)
    P, F = np.meshgrid(np.arccos(1 - u), phi, indexing="ij")
    gsi = stiffness_index(mech, *loading_pose(mech, P, F)).mean()
    psi = np.deg2rad(np.linspace(0, wsi_deg, 101))
    P, F = np.meshgrid(psi, phi, indexing="ij")
    gli = load_index(mech, *loading_pose(mech, P, F)).min()
    return gsi, gli


@pytest.mark.parametrize("name", ["baseline", "paper-optimum"])
def test_gsi_gli_converge_to_dense_reference(name):
    x = Design.from_name(name)
    rig = Rig()
    res = compute_indices(x, rig)
    gsi, gli = reference_gsi_gli(x, rig, float(res.wsi_deg))
    assert res.gsi_kn_per_um == pytest.approx(gsi, rel=1e-5)
    assert res.gli == pytest.approx(gli, rel=1e-3)
    assert res.gli >= gli * (1 - 1e-12) or res.gli == pytest.approx(gli, rel=1e-3)


def test_batch_equals_one_by_one(rng):
    X = random_designs(rng, 11).reshape(11, 5)
    batch = compute_indices(X, settings=IndexSettings(chunk_size=4))
    fields = [f for f in batch.__dataclass_fields__]
    for i in [0, 3, 10]:
        one = compute_indices(X[i])
        # bit-identical: a design's indices do not depend on the batch it is evaluated in
        for f in fields:
            a, b = getattr(batch, f)[i], getattr(one, f)
            assert isinstance(b, np.ndarray) and b.shape == (), f  # one design: 0-d arrays
            assert a == b or (np.isnan(a) and np.isnan(b)), (i, f)
    two_d = compute_indices(X[:10].reshape(2, 5, 5))
    assert two_d.wsi_deg.shape == (2, 5)
    np.testing.assert_array_equal(two_d.wsi_deg.ravel(), batch.wsi_deg[:10])


@given(st.sampled_from(["outboard", "inboard"]), design_strategy())
def test_indices_are_finite_and_in_range(side, x):
    res = compute_indices(x, Rig(loading_side=side))
    assert 0.0 <= res.wsi_deg <= 60.0
    assert np.isfinite(res.gsi_kn_per_um) and res.gsi_kn_per_um > 0
    assert 0.0 < res.gli <= 6.0 + 1e-9  # at best every leg is vertical: LLI = 6


# ---------------------------------------------------------------------------------------------
# the design-study indices of SPEC §5a


def reference_cap_extremes(x, rig, wsi_deg, n_psi=101, n_phi=721):
    """Peak leg force, min LSI and min inverse condition over a dense polar grid of the cap
    (the batched numpy statics and check_poses' inverse condition, not the search kernel)."""
    mech = mechanism(x, rig)
    psi = np.deg2rad(np.linspace(0, wsi_deg, n_psi))
    phi = np.linspace(0, 2 * np.pi, n_phi, endpoint=False)
    P, F = np.meshgrid(psi, phi, indexing="ij")
    p, R = loading_pose(mech, P, F)
    J = jacobian(mech, p, R)
    forces = leg_forces(J, rod_wrench(R[..., :, 2], rig.test_force))
    return {
        "peak_leg_force_n": np.abs(forces).max(),
        "min_lsi_kn_per_um": stiffness_index(mech, p, R).min(),
        "min_inverse_condition": inverse_condition(normalised_jacobian(mech, J, 2)).min(),
    }


SINGULAR_RIG = Rig(
    base_radius=400.0, loading_side="outboard", min_inverse_condition=0.1, u_joint_max=80.0, s_joint_max=90.0,
    dead_length=150.0,
)


@pytest.mark.parametrize("rig", [Rig(), SINGULAR_RIG], ids=["default-rig", "singular-rig"])
@pytest.mark.parametrize("x", [(300, 25, 25, 0.9, 350), (300, 26.34, 27.22, 0.84, 378.15), (900, 25, 25, 0.9, 350)],
                         ids=["baseline", "paper-optimum", "outside-the-box"])
def test_study_indices_converge_to_dense_reference(x, rig):
    """Each index within the accuracy its registry entry declares."""
    res = compute_indices(np.array(x, dtype=float), rig)
    assert res.wsi_deg > 0
    ref = reference_cap_extremes(np.array(x, dtype=float), rig, float(res.wsi_deg))
    for key, value in ref.items():
        assert getattr(res, key) == pytest.approx(value, rel=INDICES[key].rel_accuracy), key


def test_study_indices_of_random_designs_against_dense_reference(rng):
    X = random_designs(rng, 4)
    res = compute_indices(X, SINGULAR_RIG)
    for i, x in enumerate(X):
        if res.wsi_deg[i] == 0:
            continue
        ref = reference_cap_extremes(x, SINGULAR_RIG, float(res.wsi_deg[i]))
        for key, value in ref.items():
            assert getattr(res, key)[i] == pytest.approx(value, rel=INDICES[key].rel_accuracy), (i, key)


def test_peak_leg_force_is_test_force_over_gli(rng):
    """SPEC §5a: peak = f / GLI, to rounding, whatever each design's test force."""
    X = random_designs(rng, 20)
    forces = rng.uniform(1e3, 5e4, 20)
    res = compute_indices(X, Rig(), rig_arrays={"test_force": forces})
    ok = res.wsi_deg > 0
    assert ok.sum() >= 15
    np.testing.assert_allclose(res.peak_leg_force_n[ok], forces[ok] / res.gli[ok], rtol=1e-14)
    # and the cap holds the pose of the peak: LLI there is GLI (the peak is no larger than any
    # pose of a dense grid allows, and the dense grid's peak is no larger than f / GLI)
    i = int(np.flatnonzero(ok)[0])
    ref = reference_cap_extremes(X[i], Rig(test_force=float(forces[i])), float(res.wsi_deg[i]))
    assert ref["peak_leg_force_n"] == pytest.approx(res.peak_leg_force_n[i], rel=INDICES["peak_leg_force_n"].rel_accuracy)


def test_min_inverse_condition_meets_the_threshold_where_singularity_binds(rng):
    """Every pose of the cap is feasible, so the margin is at least the rig's threshold (the
    boundary ring lies at most half a refinement bracket outside the sampled boundary); where
    the singularity test ends the WSI, the cap touches the threshold."""
    X = random_designs(rng, 30)
    res = compute_indices(X, SINGULAR_RIG)
    thr = SINGULAR_RIG.min_inverse_condition
    singular = res.limit == LIMIT_NAMES.index("singular")
    assert singular.sum() >= 2 and (~singular).sum() >= 2
    assert (res.min_inverse_condition >= thr * (1 - 1e-3)).all()
    np.testing.assert_allclose(res.min_inverse_condition[singular], thr, rtol=1e-3)
    assert (res.min_inverse_condition[~singular] > thr).all()


def test_home_height_by_hand():
    rig = Rig()
    res = compute_indices(Design.from_name("baseline"), rig)
    R_, r_ = rig.base_radius, 0.9 * rig.base_radius
    d = np.sqrt(R_**2 + r_**2 - 2 * R_ * r_ * np.cos(np.deg2rad(60.0 - 25.0)))
    l_home = 350 + rig.dead_length + rig.home_fraction * 350
    assert res.home_height_mm == pytest.approx(np.sqrt(l_home**2 - d**2), rel=INDICES["home_height_mm"].rel_accuracy)


def test_study_indices_are_nan_without_a_cap():
    """WSI = 0 (home infeasible): the SPEC §5a indices are NaN, the home height is not; no
    home pose: everything but WSI (0) is NaN."""
    rig = Rig(base_radius=400.0, dead_length=150.0, loading_side="outboard", u_joint_max=20.0)
    res = compute_indices(Design(rod_length=300, theta_platform=25, theta_base=25, radius_ratio=0.9, stroke=300), rig)
    assert res.wsi_deg == 0 and LIMIT_NAMES[int(res.limit)] == "u_joint"
    for key in ("peak_leg_force_n", "min_lsi_kn_per_um", "min_inverse_condition"):
        assert np.isnan(getattr(res, key)), key
    assert np.isfinite(res.home_height_mm) and np.isfinite(res.gli)
    nohome = compute_indices(
        Design(rod_length=300, theta_platform=15, theta_base=15, radius_ratio=1.0, stroke=300),
        Rig(dead_length=0.0, home_fraction=0.0, base_radius=2000.0),
    )
    assert LIMIT_NAMES[int(nohome.limit)] == "no_home_pose" and nohome.wsi_deg == 0
    for key in ("gsi_kn_per_um", "gli", "peak_leg_force_n", "min_lsi_kn_per_um", "min_inverse_condition", "home_height_mm"):
        assert np.isnan(getattr(nohome, key)), key
