"""The compiled search kernel against the independent numpy model and brute-force searches."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from hexaload.model import (
    IndexSettings,
    Rig,
    check_poses,
    compute_indices,
    first_violation,
    jacobian,
    load_index,
    loading_pose,
    mechanism,
    workspace_boundary,
)
from hexaload.model._kernel import inverse_condition_batch
from hexaload.model.feasibility import inverse_condition, normalised_jacobian
from hexaload.model.indices import evaluate_loading_poses
from tests.conftest import design_strategy, random_designs

SPEC_RIG = Rig(base_radius=400.0, dead_length=150.0, loading_side="outboard", u_joint_max=45.0)


def perturbed(mech, rng, sigma_mm):
    """The mechanism with 3-D joint errors (as a tolerance study makes them)."""
    import dataclasses

    n = mech.batch_shape[0]
    return dataclasses.replace(
        mech,
        base_joints=mech.base_joints + rng.normal(0.0, sigma_mm, (n, 6, 3)),
        platform_joints=mech.platform_joints + rng.normal(0.0, sigma_mm, (n, 6, 3)),
        symmetric=False,
    )


def test_jacobi_ratio_matches_lapack_svd(rng):
    """The kernel's one-sided Jacobi sigma_min/sigma_max against numpy's SVD, for matrices of
    condition numbers 1 to 1e4 (numpy's sigma_min is accurate to eps * sigma_max only)."""
    k = 400
    log_kappa = rng.uniform(0.0, 4.0, k)
    sv = 10.0 ** (-log_kappa[:, None] * rng.random((k, 6)))
    sv[:, 0], sv[:, 1] = 1.0, 10.0 ** -log_kappa  # the extremes are exact
    U = np.linalg.qr(rng.normal(size=(k, 6, 6)))[0]
    V = np.linalg.qr(rng.normal(size=(k, 6, 6)))[0]
    A = np.ascontiguousarray(U @ (sv[:, :, None] * np.swapaxes(V, -1, -2)))
    np.testing.assert_allclose(inverse_condition_batch(A), 10.0**-log_kappa, rtol=1e-11)
    s = np.linalg.svd(A, compute_uv=False)
    np.testing.assert_allclose(inverse_condition_batch(A), s[:, -1] / s[:, 0], rtol=2e-16 * 10**4 * 20)


def test_jacobi_ratio_at_loading_poses_matches_check_poses(rng):
    X = random_designs(rng, 5)
    mech = mechanism(X, SPEC_RIG)
    psi = rng.uniform(0.0, np.deg2rad(50.0), (5, 200))
    phi = rng.uniform(0.0, 2 * np.pi, (5, 200))
    p, R = loading_pose(mech, psi, phi)
    Jn = normalised_jacobian(mech, jacobian(mech, p, R), 1)
    ours = inverse_condition_batch(np.ascontiguousarray(Jn.reshape(-1, 6, 6)))
    np.testing.assert_allclose(ours, inverse_condition(Jn).ravel(), rtol=1e-12)


@pytest.mark.parametrize("threshold", [0.01, 0.1])
def test_decisions_with_perturbed_joints_match_check_poses(rng, threshold):
    """Joint errors in all three coordinates (a tolerance study) are seen by the kernel."""
    rig = SPEC_RIG.model_copy(update={"min_inverse_condition": threshold})
    mech = perturbed(mechanism(random_designs(rng, 6), rig), rng, 3.0)
    psi = rng.uniform(0, np.deg2rad(60), (6, 400))
    phi = rng.uniform(0, 2 * np.pi, (6, 400))
    code, _, lli = evaluate_loading_poses(mech, psi, phi)
    p, R = loading_pose(mech, psi, phi)
    np.testing.assert_array_equal(code, first_violation(check_poses(mech, p, R).violations))
    assert (code == -1).any() and (code >= 0).any()
    ok = code == -1
    np.testing.assert_allclose(lli[ok], load_index(mech, p, R)[ok], rtol=1e-12)


@given(design_strategy(), st.sampled_from(["default", "spec"]))
def test_wsi_is_the_minimum_of_the_per_ray_boundaries(x, rig_name):
    """The ring-wise scan, which refines only the rays failing at the first infeasible ring and
    drops rays whose bracket lies above another's, finds bit for bit the minimum and its first
    azimuth and limit of the plain per-ray search of ``workspace_boundary``."""
    rig = Rig() if rig_name == "default" else SPEC_RIG
    st_ = IndexSettings()
    phi = st_.azimuths()
    res = compute_indices(x, rig, st_)
    psi_b, limit = workspace_boundary(x, rig, phi=phi, settings=st_)
    j = int(np.argmin(psi_b))
    assert res.wsi_deg == np.rad2deg(psi_b[j])
    assert res.limit_azimuth_deg == np.rad2deg(phi[j])
    assert res.limit == limit[j]


def test_wsi_of_perturbed_joints_is_the_minimum_of_the_full_circle(rng):
    mech = perturbed(mechanism(random_designs(rng, 3), Rig()), rng, 2.0)
    res = compute_indices(mech)
    phi = IndexSettings(use_symmetry=False).azimuths()
    for i in range(3):
        psi_b, _ = workspace_boundary(mech[i], phi=phi)
        assert res.wsi_deg[i] == np.rad2deg(psi_b.min())


def test_first_call_compiles_or_loads_the_cached_kernel():
    """The kernel is compiled with numba (cache on disk); evaluating twice gives bit-identical
    results in one process."""
    from hexaload.model import _kernel

    assert _kernel.indices_batch.signatures, "the kernel has run in this session"
    x = np.array([300.0, 25.0, 25.0, 0.9, 350.0])
    a, b = compute_indices(x), compute_indices(x)
    assert a.wsi_deg == b.wsi_deg and a.gli == b.gli and a.min_inverse_condition == b.min_inverse_condition


def test_kernel_limit_codes_are_those_of_limit_names():
    from hexaload.model import _kernel
    from hexaload.model.feasibility import CONSTRAINTS
    from hexaload.model.indices import LIMIT_NAMES

    assert LIMIT_NAMES[_kernel._CAP] == "psi_search_max"
    assert LIMIT_NAMES[_kernel._NOHOME] == "no_home_pose"
    assert CONSTRAINTS[_kernel._SINGULAR] == "singular"


def test_the_kernel_is_imported_at_the_first_evaluation_only():
    """Commands that never evaluate (and the parent of a worker pool) do not import numba."""
    import subprocess
    import sys

    code = (
        "import sys, hexaload.cli.main, hexaload.model; print('numba' in sys.modules); "
        "import numpy as np; hexaload.model.compute_indices(np.array([300.0, 25.0, 25.0, 0.9, 350.0])); "
        "print('numba' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=True)
    assert out.stdout.split() == ["False", "True"]


@pytest.mark.parametrize("rig_name", ["default", "physical"])
def test_a_jacobian_that_is_not_finite_is_singular_or_left_out(rig_name):
    """A platform radius of 0 makes every pose's normalised Jacobian infinite (its moments are
    divided by r): with a threshold the home pose is singular (WSI 0); with threshold 0 such
    poses are left out of the scan, and the GLI pose set, which holds them, has no finite force
    (GLI 0, infinite peak forces) and no buckling margin."""
    from hexaload.model import _kernel
    from hexaload.model.indices import _search_arrays

    rig = Rig() if rig_name == "default" else Rig(
        barrel_diameter=160.0, bore_diameter=100.0, rod_diameter=70.0, loading_rod_diameter=60.0,
        leg_clearance=10.0, barrel_mass=28.0, rod_mass=12.0, moving_mass=400.0,
        moving_com=(20.0, -10.0, -120.0), gravity=(0.5, -0.3, -9.79), test_force_sense="both",
        leg_model="hydraulic",
    )
    A, B, P = _kernel.pack_mechanism(mechanism(np.array([[300.0, 25.0, 25.0, 0.9, 350.0]]), rig))
    P[:, _kernel._R] = 0.0
    phi, wphi, gx, gw, step, n_iter, frac = _search_arrays(IndexSettings(use_symmetry=False))
    outf = np.empty((1, _kernel.N_FLOAT_OUT))
    outi = np.empty((1, _kernel.N_INT_OUT), dtype=np.int64)
    _kernel.indices_batch(A, B, P, phi, wphi, gx, gw, frac, step, n_iter, outf, outi)
    assert outf[0, 0] == 0.0 and outi[0, 0] == _kernel._SINGULAR
    P[:, _kernel._THR] = 0.0
    _kernel.indices_batch(A, B, P, phi, wphi, gx, gw, frac, step, n_iter, outf, outi)
    assert outf[0, 0] > 0.0  # the scan goes on past poses it leaves out
    assert outf[0, 2] == 0.0 and outf[0, 3] == np.inf and outf[0, 5] == 0.0  # GLI, peak force, rho
    if rig_name == "physical":
        assert outf[0, 7] == np.inf and outf[0, 8] == np.inf  # peak push and pull
        assert outf[0, _kernel._OUT_MARGIN] == 0.0  # a singular pose of the set: no margin
