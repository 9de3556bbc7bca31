"""Rig parameters that differ design by design (SPEC §5a): every model function uses each
design's own value, exactly as if it were set in a :class:`Rig`."""

from __future__ import annotations

import numpy as np
import pytest

from hexaload.model import (
    Rig,
    check_poses,
    compute_indices,
    forward_kinematics,
    leg_lengths,
    leg_stiffnesses,
    load_index,
    loading_pose,
    mechanism,
    stiffness_index,
)
from hexaload.model.vocabulary import RIG_PARAMETER_NAMES
from tests.conftest import random_designs

#: Ranges from which each design draws its rig values (all inside what Rig accepts and wide
#: enough that different constraints bind for different designs).
VALUE_RANGES = {
    "base_radius": (350.0, 700.0),
    "dead_length": (50.0, 250.0),
    "home_fraction": (0.3, 0.7),
    "u_joint_max": (35.0, 60.0),
    "s_joint_max": (45.0, 75.0),
    "leg_rigidity": (1e8, 3e8),
    "test_force": (2e3, 2e4),
    "min_inverse_condition": (0.005, 0.08),
    "psi_search_max": (30.0, 60.0),
    # the physical rig (SPEC §11): some designs' barrels do not fit
    "barrel_length": (200.0, 480.0),
    "barrel_diameter": (90.0, 200.0),  # always nested: bore < 90 and rod < 50
    "bore_diameter": (50.0, 85.0),
    "rod_diameter": (20.0, 45.0),
    "loading_rod_diameter": (0.0, 80.0),
    "leg_clearance": (0.0, 20.0),
    "gravity_x": (-5.0, 5.0),
    "gravity_y": (-5.0, 5.0),
    "gravity_z": (-12.0, 2.0),
    "moving_mass": (0.0, 600.0),
    "moving_com_x": (-50.0, 50.0),
    "moving_com_y": (-50.0, 50.0),
    "moving_com_z": (-100.0, 300.0),
    "barrel_mass": (0.0, 60.0),
    "barrel_com": (50.0, 300.0),
    "rod_mass": (0.0, 30.0),
    "rod_com": (50.0, 300.0),
    # the hydraulic leg (SPEC §11.3; the outboard case uses leg_model = "hydraulic")
    "youngs_modulus": (1.5e5, 2.5e5),
    "u_joint_stiffness": (0.0, 10.0),
    "s_joint_stiffness": (0.0, 10.0),
    "oil_bulk_modulus": (1000.0, 2000.0),
    "dead_volume": (1e4, 1e6),
    "load_cell_stiffness": (0.0, 5.0),
}
assert tuple(VALUE_RANGES) == RIG_PARAMETER_NAMES


def per_design_values(rng: np.random.Generator, n: int) -> dict[str, np.ndarray]:
    return {k: lo + (hi - lo) * rng.random(n) for k, (lo, hi) in VALUE_RANGES.items()}


def rig_of(values: dict[str, np.ndarray], i: int, base: Rig) -> Rig:
    return base.with_values({k: float(v[i]) for k, v in values.items()})


@pytest.mark.parametrize("side", ["inboard", "outboard"])
def test_per_design_rigs_give_the_indices_of_each_design_alone(rng, side):
    """Bit for bit: a batch whose rigs differ design by design equals design-by-design runs."""
    n = 12
    X = random_designs(rng, n)
    values = per_design_values(rng, n)
    base = Rig(loading_side=side)
    if side == "outboard":
        base = base.with_values({"barrel_diameter": 150.0, "bore_diameter": 80.0, "rod_diameter": 40.0})
        base = base.model_copy(update={"leg_model": "hydraulic", "test_force_sense": "both"})
    batch = compute_indices(X, base, rig_arrays=values)
    limits = set()
    for i in range(n):
        one = compute_indices(X[i], rig_of(values, i, base))
        for field in batch.__dataclass_fields__:
            a, b = getattr(batch, field)[i], getattr(one, field)
            assert a == b or (np.isnan(a) and np.isnan(b)), (i, field, a, b)
        limits.add(int(one.limit))
    assert len(limits) >= 2, "the varied rigs should make different constraints bind"
    # and the same through a prepared mechanism
    again = compute_indices(mechanism(X, base, rig_arrays=values))
    np.testing.assert_array_equal(again.wsi_deg, batch.wsi_deg)


def test_one_varied_parameter_leaves_the_others_at_the_rig(rng):
    X = random_designs(rng, 4)
    radii = np.array([400.0, 500.0, 600.0, 700.0])
    mech = mechanism(X, Rig(), rig_arrays={"base_radius": radii})
    np.testing.assert_array_equal(mech.rig_value("base_radius"), radii)
    np.testing.assert_array_equal(mech.rig_value("dead_length"), np.full(4, Rig().dead_length))
    np.testing.assert_allclose(np.linalg.norm(mech.base_joints[..., :2], axis=-1), radii[:, None] * np.ones(6))
    # a scalar broadcasts to every design
    same = mechanism(X, Rig(), rig_arrays={"base_radius": 500.0})
    np.testing.assert_array_equal(same.rig_value("base_radius"), np.full(4, 500.0))


def test_model_functions_use_each_designs_values(rng):
    """Kinematics, feasibility, statics and stiffness of a per-design batch equal the one-design
    evaluations under the matching Rig, on a grid of poses per design."""
    n = 5
    X = random_designs(rng, n)
    values = per_design_values(rng, n)
    base = Rig()
    mech = mechanism(X, base, rig_arrays=values)
    psi = rng.uniform(0.0, np.deg2rad(40.0), (n, 30))
    phi = rng.uniform(-np.pi, np.pi, (n, 30))
    p, R = loading_pose(mech, psi, phi)
    rep = check_poses(mech, p, R)
    lengths = leg_lengths(mech, p, R)
    k = leg_stiffnesses(mech, lengths)
    lsi = stiffness_index(mech, p, R)
    lli = load_index(mech, p, R)
    for i in range(n):
        one = mechanism(X[i], rig_of(values, i, base))
        p1, R1 = loading_pose(one, psi[i], phi[i])
        np.testing.assert_array_equal(p[i], p1)
        rep1 = check_poses(one, p1, R1)
        for a, b in zip(rep, rep1, strict=True):
            np.testing.assert_array_equal(a[i], b)
        np.testing.assert_array_equal(k[i], leg_stiffnesses(one, leg_lengths(one, p1, R1)))
        np.testing.assert_array_equal(lsi[i], stiffness_index(one, p1, R1))
        np.testing.assert_array_equal(lli[i], load_index(one, p1, R1))
    assert rep.feasible.any() and (~rep.feasible).any()


def test_forward_kinematics_with_per_design_rigs(rng):
    n = 4
    X = random_designs(rng, n)
    mech = mechanism(X, Rig(), rig_arrays=per_design_values(rng, n))
    psi = rng.uniform(0.0, 0.3, (n, 6))
    phi = rng.uniform(-np.pi, np.pi, (n, 6))
    p, R = loading_pose(mech, psi, phi)
    hp, hR = loading_pose(mech, np.zeros((n, 6)), np.zeros((n, 6)))
    res = forward_kinematics(mech, leg_lengths(mech, p, R), hp, hR)
    assert res.converged.all()
    np.testing.assert_allclose(res.position, p, atol=1e-7)
    np.testing.assert_allclose(res.rotation, R, atol=1e-9)


def test_slicing_and_reshape_keep_each_designs_values(rng):
    n = 6
    X = random_designs(rng, n)
    values = per_design_values(rng, n)
    mech = mechanism(X, Rig(), rig_arrays=values)
    sub = mech[2:5]
    for k, v in values.items():
        np.testing.assert_array_equal(sub.rig_value(k), v[2:5])
    assert float(mech[3].test_force) == values["test_force"][3]
    grid = mech.reshape(2, 3)
    assert grid.cos_u_max.shape == (2, 3) and grid.rig_values.shape == (2, 3, len(RIG_PARAMETER_NAMES))
    np.testing.assert_array_equal(grid.psi_search_max.ravel(), np.deg2rad(values["psi_search_max"]))
    two_d = compute_indices(grid)
    np.testing.assert_array_equal(two_d.wsi_deg.ravel(), compute_indices(mech).wsi_deg)


@pytest.mark.parametrize(
    ("rig_arrays", "message"),
    [
        ({"base_radius": [400.0, -1.0, 500.0]}, r"rig_arrays\['base_radius'\] \(design 1\): base_radius must lie in \(0, 10000\] mm, got -1.0"),
        ({"u_joint_max": [30.0, 30.0, np.nan]}, r"u_joint_max must lie in \(0, 90\] deg, got nan"),
        ({"home_fraction": 1.5}, r"rig_arrays\['home_fraction'\]: home_fraction must lie in \[0, 1\], got 1.5"),
        ({"loading_side": ["inboard"] * 3}, r"keys among base_radius.*loading_side is one value per rig.*'loading_side'"),
        ({"base_radious": 400.0}, r"got 'base_radious'"),
        ({"test_force": [1.0, 2.0]}, r"rig_arrays\['test_force'\] must broadcast to the designs' batch shape \(3,\), got shape \(2,\)"),
    ],
)
def test_bad_rig_arrays_are_refused(rng, rig_arrays, message):
    with pytest.raises(ValueError, match=message):
        mechanism(random_designs(rng, 3), Rig(), rig_arrays=rig_arrays)


def test_rig_value_names_the_allowed_parameters():
    mech = mechanism(np.array([300.0, 25.0, 25.0, 0.9, 350.0]))
    assert mech.rig_value("leg_rigidity") == Rig().leg_rigidity
    with pytest.raises(ValueError, match="name must be one of base_radius"):
        mech.rig_value("loading_side")
