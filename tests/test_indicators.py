"""Quality indicators (hexaload.optimisation.indicators): values computed by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hexaload.optimisation.indicators import (
    HV_REFERENCE,
    Normalisation,
    generational_distance,
    hypervolume,
    inverted_generational_distance,
    quality_indicators,
    reference_front,
    spacing,
    to_minimisation,
)
from hexaload.optimisation.pareto import nondominated

# --- Spacing (Schott) ---------------------------------------------------------------------------


def test_spacing_of_evenly_spaced_points_is_zero():
    t = np.linspace(0.0, 1.0, 11)
    assert spacing(np.column_stack([t, 1.0 - t])) == pytest.approx(0.0, abs=1e-15)
    # a 3-objective evenly spaced line too
    assert spacing(np.column_stack([t, 2 * t, 1 - t])) == pytest.approx(0.0, abs=1e-15)


def test_spacing_by_hand():
    # Manhattan nearest-neighbour distances d = (1, 1, 2): mean 4/3,
    # S = sqrt(((1/3)^2 + (1/3)^2 + (2/3)^2) / 2) = sqrt(1/3)
    F = np.array([[0.0, 0.0], [1.0, 0.0], [3.0, 0.0]])
    assert spacing(F) == pytest.approx(math.sqrt(1.0 / 3.0), rel=1e-14)
    # Manhattan, not Euclidean: (0,0), (1,1), (3,3) has d = (2, 2, 4) -> twice the above
    G = np.array([[0.0, 0.0], [1.0, 1.0], [3.0, 3.0]])
    assert spacing(G) == pytest.approx(2.0 * math.sqrt(1.0 / 3.0), rel=1e-14)


def test_spacing_needs_two_points():
    assert math.isnan(spacing(np.array([[0.1, 0.2]])))


# --- GD / IGD -----------------------------------------------------------------------------------


def test_gd_and_igd_of_the_reference_itself_are_zero():
    ref = np.array([[0.0, 1.0], [0.5, 0.5], [1.0, 0.0]])
    assert generational_distance(ref, ref) == 0.0
    assert inverted_generational_distance(ref, ref) == 0.0
    # any subset of the reference front is "on" it: GD 0, IGD > 0
    assert generational_distance(ref[:1], ref) == 0.0
    assert inverted_generational_distance(ref[:1], ref) > 0


def test_gd_and_igd_by_hand():
    ref = np.array([[0.0, 1.0], [1.0, 0.0]])
    F = np.array([[1.0, 1.0]])
    # the point is at distance 1 from both reference points
    assert generational_distance(F, ref) == pytest.approx(1.0)
    assert inverted_generational_distance(F, ref) == pytest.approx(1.0)
    # GD is pymoo's mean distance (power 1): points at distances 0 and 1 -> 0.5
    F2 = np.array([[0.0, 1.0], [2.0, 0.0]])
    assert generational_distance(F2, ref) == pytest.approx(0.5 * (0.0 + 1.0))
    F3 = np.array([[0.0, 1.0], [3.0, 0.0]])
    assert generational_distance(F3, ref) == pytest.approx(0.5 * (0.0 + 2.0))
    # IGD: mean over reference points of the distance to the nearest point of the set
    assert inverted_generational_distance(np.array([[0.0, 1.0]]), ref) == pytest.approx(0.5 * math.sqrt(2.0))


# --- HV -----------------------------------------------------------------------------------------


def test_hv_of_a_single_point_by_hand():
    assert hypervolume(np.array([[0.2, 0.5]]), [1.1, 1.1]) == pytest.approx(0.9 * 0.6)
    assert hypervolume(np.array([[0.1, 0.2, 0.3]]), [1.1, 1.1, 1.1]) == pytest.approx(1.0 * 0.9 * 0.8)


def test_hv_of_two_points_by_hand_and_edge_cases():
    # union of [0,1.1]x[1,1.1] and [1,1.1]x[0,1.1] = 0.11 + 0.11 - 0.01
    assert hypervolume(np.array([[0.0, 1.0], [1.0, 0.0]]), [1.1, 1.1]) == pytest.approx(0.21)
    # a dominated extra point changes nothing; a point beyond the reference counts 0
    assert hypervolume(np.array([[0.0, 1.0], [1.0, 0.0], [1.05, 1.05]]), [1.1, 1.1]) == pytest.approx(0.21)
    assert hypervolume(np.array([[1.2, 0.0]]), [1.1, 1.1]) == 0.0
    assert hypervolume(np.zeros((0, 2)), [1.1, 1.1]) == 0.0


# --- fronts, normalisation, sign convention -----------------------------------------------------


def test_nondominated_and_reference_front():
    F = np.array([[0.0, 1.0], [1.0, 0.0], [0.5, 0.5], [1.0, 1.0], [0.0, 1.0], [0.6, 0.6]])
    assert nondominated(F, unique=True).tolist() == [0, 1, 2]  # duplicate row 4 dropped, 3 and 5 dominated
    ref = reference_front([F[:2], F[2:], np.zeros((0, 2))])
    np.testing.assert_array_equal(ref, [[0.0, 1.0], [0.5, 0.5], [1.0, 0.0]])
    with pytest.raises(ValueError, match="non-empty"):
        reference_front([np.zeros((0, 2))])


def test_to_minimisation_negates_maximised_objectives():
    v = np.array([[30.0, 1.2, 5.0]])
    np.testing.assert_array_equal(to_minimisation(v, ("max", "min", "max")), [[-30.0, 1.2, -5.0]])
    with pytest.raises(ValueError):
        to_minimisation(v, ("max", "up", "max"))


def test_normalisation_maps_the_reference_front_to_unit_box():
    ref = np.array([[-40.0, -1.0, -6.0], [-30.0, -1.5, -5.0], [-25.0, -1.2, -7.0]])
    norm = Normalisation.from_front(ref)
    np.testing.assert_array_equal(norm.ideal, [-40.0, -1.5, -7.0])
    np.testing.assert_array_equal(norm.nadir, [-25.0, -1.0, -5.0])
    R = norm.apply(ref)
    np.testing.assert_allclose(R.min(axis=0), 0.0)
    np.testing.assert_allclose(R.max(axis=0), 1.0)
    # a degenerate objective (zero span) is left unscaled
    deg = Normalisation.from_front(np.array([[0.0, 2.0], [1.0, 2.0]]))
    np.testing.assert_array_equal(deg.span, [1.0, 1.0])


def test_quality_indicators_of_the_reference_front():
    ref = np.array([[0.0, 1.0], [1.0, 0.0]])
    q = quality_indicators(ref, ref)
    assert q["gd"] == 0.0 and q["igd"] == 0.0 and q["hv_ratio"] == pytest.approx(1.0)
    assert q["hv"] == pytest.approx(0.21)  # normalised coordinates equal the raw ones here
    assert q["spacing"] == 0.0 and q["n"] == 2
    empty = quality_indicators(np.zeros((0, 2)), ref)
    assert empty["hv"] == 0.0 and empty["n"] == 0 and math.isnan(empty["gd"])


def test_indicators_are_invariant_to_objective_scaling_and_consistent_for_maximisation():
    rng = np.random.default_rng(3)
    t = np.sort(rng.random(20))
    # natural-sign maximisation of (a, b) on the front a + b = 1, and a worse set below it
    best = np.column_stack([t, 1.0 - t])
    worse = 0.8 * best[::2]
    senses = ("max", "max")
    ref = reference_front([to_minimisation(best, senses), to_minimisation(worse, senses)])
    q_best = quality_indicators(to_minimisation(best, senses), ref)
    q_worse = quality_indicators(to_minimisation(worse, senses), ref)
    assert q_best["hv"] > q_worse["hv"] and q_best["gd"] < q_worse["gd"] and q_best["igd"] < q_worse["igd"]
    # scaling an objective (units: deg vs rad, N vs kN) changes nothing after normalisation
    scale = np.array([1000.0, 0.01])
    ref_s = reference_front([to_minimisation(best * scale, senses), to_minimisation(worse * scale, senses)])
    q_scaled = quality_indicators(to_minimisation(worse * scale, senses), ref_s)
    for k in ("hv", "gd", "igd", "spacing"):
        assert q_scaled[k] == pytest.approx(q_worse[k], rel=1e-12)


def test_hv_reference_point_default():
    assert HV_REFERENCE == 1.1
    # ideal point of the normalised box: HV = 1.1^m
    ref = np.array([[0.0, 1.0], [1.0, 0.0]])
    assert quality_indicators(np.array([[-0.0, -0.0]]), ref)["hv"] == pytest.approx(1.21)


def test_bad_input_is_rejected():
    with pytest.raises(ValueError, match="finite"):
        spacing(np.array([[0.0, np.nan], [1.0, 0.0]]))
    with pytest.raises(ValueError, match="shape"):
        generational_distance(np.zeros(3), np.zeros((2, 2)))
