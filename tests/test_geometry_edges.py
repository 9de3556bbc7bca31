"""Mechanism helpers that the index tests pass through without looking at, found by mutation
testing (docs/testing.md): the symmetry of loads, ``reshape`` with a tuple, ``rig_value``'s
refusal."""

from __future__ import annotations

import numpy as np
import pytest

from hexaload.model import Design, Rig, mechanism
from hexaload.model.vocabulary import RIG_PARAMETER_NAMES

X = Design.from_name("baseline").to_array()


@pytest.mark.parametrize(
    ("rig", "symmetric"),
    [
        (Rig(), True),
        (Rig(moving_mass=100.0, gravity=(9.81, 0.0, 0.0)), False),  # gravity along e_x only
        (Rig(moving_mass=100.0, gravity=(0.0, 9.81, 0.0)), False),  # along e_y only
        (Rig(moving_mass=100.0, moving_com=(10.0, 0.0, 50.0)), False),  # off the axis along x only
        (Rig(moving_mass=100.0, moving_com=(0.0, 10.0, 50.0)), False),  # along y only
        (Rig(moving_mass=100.0, moving_com=(0.0, 0.0, 50.0)), True),
        # no moving mass: where its centre would be does not matter, the legs' weights keep the symmetry
        (Rig(barrel_mass=20.0, moving_com=(10.0, 10.0, 0.0)), True),
        (Rig(barrel_mass=20.0, gravity=(1.0, 0.0, -9.0)), False),
    ],
)
def test_symmetric_designs_by_hand(rig, symmetric):
    assert bool(mechanism(X, rig).symmetric_designs()) is symmetric


def test_reshape_takes_a_shape_or_a_tuple():
    mech = mechanism(np.tile(X, (6, 1)), rig_arrays={"base_radius": np.arange(400.0, 700.0, 50.0)})
    for grid in (mech.reshape(2, 3), mech.reshape((2, 3))):
        assert grid.batch_shape == (2, 3)
        assert grid.base_joints.shape == (2, 3, 6, 3)
        np.testing.assert_array_equal(grid.rig_value("base_radius"), [[400.0, 450.0, 500.0], [550.0, 600.0, 650.0]])
    assert mech.reshape((6,)).batch_shape == (6,)


def test_rig_value_refuses_an_unknown_name_listing_the_names():
    with pytest.raises(ValueError) as err:
        mechanism(X).rig_value("radius")
    assert str(err.value) == f"name must be one of {', '.join(RIG_PARAMETER_NAMES)}, got 'radius'"


def test_home_height_near_the_base_plane_by_hand():
    """``h = sqrt(l_home^2 - d^2)`` with ``d^2 = R^2 (1 + rho^2 - 2 rho cos(60 - th1/2 - th2/2))``
    (the baseline: rho = 0.9, th1 = th2 = 25 deg): a base radius chosen for h = 0.5 mm gives
    0.5 mm, a slightly larger one no home pose (NaN)."""
    rig = Rig()
    l_home = 350.0 + rig.dead_length + rig.home_fraction * 350.0
    c = 1 + 0.9**2 - 2 * 0.9 * np.cos(np.deg2rad(35.0))
    R = np.sqrt((l_home**2 - 0.25) / c)
    mech = mechanism(np.tile(X, (2, 1)), rig, rig_arrays={"base_radius": np.array([R, 1.001 * R])})
    assert mech.home_height[0] == pytest.approx(0.5, rel=1e-6)
    assert np.isnan(mech.home_height[1])
    assert mech.has_home.tolist() == [True, False]
    np.testing.assert_allclose(mech.home_position[0], [0.0, 0.0, 0.5], rtol=1e-6)
    # Q lies a rod length above (outboard) or below (inboard) the home position
    assert rig.loading_side == "inboard" and mech.rod_sign == -1.0
    assert mech.specimen_point[0, 2] == pytest.approx(0.5 - X[0], rel=1e-9)


def test_measured_joints_replace_the_layout_for_every_design():
    """``Rig(joints=...)`` (SPEC §12): every design of a batch gets the measured joints, the
    mechanism is not symmetric, and the home height stays that of the nominal layout."""
    from hexaload.model.design import Joints

    nominal = mechanism(X)
    rng = np.random.default_rng(4)
    B = nominal.base_joints + rng.normal(0.0, 2.0, (6, 3))
    A = nominal.platform_joints + rng.normal(0.0, 2.0, (6, 3))
    rig = Rig(joints=Joints(base=B.tolist(), platform=A.tolist()))
    mech = mechanism(np.tile(X, (3, 1)), rig)
    assert mech.base_joints.shape == mech.platform_joints.shape == (3, 6, 3)
    np.testing.assert_array_equal(mech.base_joints, np.broadcast_to(B, (3, 6, 3)))
    np.testing.assert_array_equal(mech.platform_joints, np.broadcast_to(A, (3, 6, 3)))
    assert mech.symmetric is False and nominal.symmetric is True
    np.testing.assert_array_equal(mech.home_height, np.full(3, float(nominal.home_height)))
    one = mechanism(X, rig)
    np.testing.assert_array_equal(one.base_joints, B)
    np.testing.assert_array_equal(one.platform_joints, A)


def test_fits_and_has_body_by_hand():
    """``fits``: the barrel shorter than ``l_min`` and the diameters nested (bore inside the
    barrel, rod inside the bore); ``has_body``: any diameter of barrel, rod or loading rod set,
    however small. Per design (``rig_arrays``), as a design study varies them."""
    l_min = 350.0 + Rig().dead_length  # the baseline's stroke plus the dead length
    cases = {  # barrel_diameter, bore_diameter, rod_diameter, loading_rod_diameter, barrel_length: fits, has_body
        "no bodies": ((0.0, 0.0, 0.0, 0.0, 0.9 * l_min), True, False),
        "nested": ((80.0, 60.0, 40.0, 0.0, 0.9 * l_min), True, True),
        "thin barrel only": ((0.5, 0.0, 0.0, 0.0, 0.9 * l_min), True, True),
        "thin rod only": ((0.0, 0.0, 0.5, 0.0, 0.9 * l_min), True, True),
        "thin loading rod only": ((0.0, 0.0, 0.0, 0.5, 0.9 * l_min), True, True),
        "bore as wide as the barrel": ((60.0, 60.0, 40.0, 0.0, 0.9 * l_min), False, True),
        "rod as wide as the bore": ((80.0, 40.0, 40.0, 0.0, 0.9 * l_min), False, True),
        "rod wider than the barrel, no bore": ((40.0, 0.0, 50.0, 0.0, 0.9 * l_min), False, True),
        "barrel as long as l_min": ((80.0, 60.0, 40.0, 0.0, l_min), False, True),
        "barrel just shorter": ((80.0, 60.0, 40.0, 0.0, np.nextafter(l_min, 0.0)), True, True),
    }
    cols = np.array([c[0] for c in cases.values()]).T
    names = ("barrel_diameter", "bore_diameter", "rod_diameter", "loading_rod_diameter", "barrel_length")
    rig_arrays = dict(zip(names, cols))
    mech = mechanism(np.tile(X, (len(cases), 1)), rig_arrays=rig_arrays)
    assert float(mech.l_min[0]) == l_min
    assert dict(zip(cases, mech.fits.tolist())) == {k: v[1] for k, v in cases.items()}
    assert dict(zip(cases, mech.has_body.tolist())) == {k: v[2] for k, v in cases.items()}


def test_derived_defaults_of_the_leg_bodies():
    """Unset, the barrel is 0.9 l_min long, its centre of mass half-way along it, the rod's
    half a stroke back from A_i (SPEC §11); set, the values are kept."""
    rig = Rig(barrel_mass=10.0, rod_mass=5.0)
    mech = mechanism(X, rig)
    l_min, stroke = float(mech.l_min), float(X[4])
    assert float(mech.barrel_length) == pytest.approx(0.9 * l_min, rel=1e-15)
    assert float(mech.barrel_com) == pytest.approx(0.45 * l_min, rel=1e-15)
    assert float(mech.rod_com) == pytest.approx(0.5 * stroke, rel=1e-15)
    assert mech.rig is rig and mechanism(X).rig == Rig()
    set_ = mechanism(X, Rig(barrel_mass=10.0, barrel_length=300.0, barrel_com=120.0, rod_com=90.0))
    assert (float(set_.barrel_length), float(set_.barrel_com), float(set_.rod_com)) == (300.0, 120.0, 90.0)
