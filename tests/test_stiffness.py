"""Stiffness as the specimen sees it (SPEC §11.3) and buckling (§11.4): the hydraulic leg against
hand calculations and a chain of springs, the axial stiffness at Q against LSI, stepped columns
against a beam finite-element eigenvalue solution, and the kernel's indices against dense grids."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg
from hypothesis import assume, given
from hypothesis import strategies as st

from hexaload.model import Design, Rig, _kernel, compute_indices, leg_lengths, loading_pose, mechanism, stiffness_index
from hexaload.model.legs import critical_load, critical_loads, hydraulic_stiffnesses, leg_sections, oil_stiffness
from hexaload.model.registry import INDICES
from hexaload.model.statics import axial_stiffness, buckling_margins, leg_stiffnesses
from tests.conftest import design_strategy, random_designs

#: A hydraulic rig as issue 19 states it: Ø100 bore, Ø70 rod in Ø160 barrels, beta 1400 MPa,
#: 0.5 l dead volume per chamber, 5 kN/um joints, a Ø60 loading rod and a 2 kN/um load cell.
HYDRAULIC = Rig(
    leg_model="hydraulic", barrel_diameter=160.0, bore_diameter=100.0, rod_diameter=70.0, loading_rod_diameter=60.0,
    dead_volume=5e5, u_joint_stiffness=5.0, s_joint_stiffness=5.0, load_cell_stiffness=2.0,
)


# ---------------------------------------------------------------------------------------------
# the hydraulic leg


def test_oil_column_by_hand_at_three_piston_positions():
    mech = mechanism(Design.from_name("baseline"), HYDRAULIC)  # stroke 350, l_min 450
    A_p = math.pi * 100.0**2 / 4
    A_a = math.pi * (100.0**2 - 70.0**2) / 4
    for x in (0.0, 175.0, 350.0):
        V1 = A_p * x + 5e5
        V2 = A_a * (350.0 - x) + 5e5
        by_hand = 1400.0 * (A_p**2 / V1 + A_a**2 / V2)
        k = oil_stiffness(mech, np.full(6, 450.0 + x))
        np.testing.assert_allclose(k, by_hand, rtol=1e-14)
    # the figure: a Ø80 piston over a 0.4 m column is about 18 N/um
    assert 1400.0 * (math.pi * 80.0**2 / 4) ** 2 / (math.pi * 80.0**2 / 4 * 400.0) == pytest.approx(17.6e3, rel=1e-3)


def test_oil_column_is_softest_near_mid_stroke_when_the_dead_volume_is_small():
    rig = HYDRAULIC.model_copy(update={"dead_volume": 1e3})
    mech = mechanism(Design.from_name("baseline"), rig)
    x = np.linspace(1.0, 349.0, 3481)
    k = oil_stiffness(mech, 450.0 + x[:, None] * np.ones(6))[:, 0]
    x_soft = x[np.argmin(k)]
    # beta (A_p / x + A_a / (s - x)) is least where sqrt(A_p) (s - x) = sqrt(A_a) x
    A_p, A_a = math.pi * 100.0**2 / 4, math.pi * (100.0**2 - 70.0**2) / 4
    expected = 350.0 * math.sqrt(A_p) / (math.sqrt(A_p) + math.sqrt(A_a))
    assert x_soft == pytest.approx(expected, abs=0.5)
    assert 150.0 < x_soft < 250.0  # near mid-stroke
    assert k[0] > 3 * k.min() and k[-1] > 3 * k.min()


def test_series_formula_equals_a_chain_of_springs():
    """Barrel, rod, oil column and both joints as five springs in series."""
    mech = mechanism(Design.from_name("paper-optimum"), HYDRAULIC)
    lengths = np.array([500.0, 560.0, 610.0, 700.0, 760.0, 820.0])
    sec = leg_sections(mech)
    c = float(mech.barrel_length)
    E = 2.1e5
    springs = [
        E * sec["A_b"] / c,
        E * sec["A_r"] / (lengths - c),
        oil_stiffness(mech, lengths),
        np.full(6, 5e6),
        np.full(6, 5e6),
    ]
    chain = np.ones(6)
    for i in range(6):  # the force through every spring is the same; extensions add up
        force = 1.0
        chain[i] = force / sum(force / np.broadcast_to(k, (6,))[i] for k in springs)
    np.testing.assert_allclose(hydraulic_stiffnesses(mech, lengths), chain, rtol=1e-13)
    np.testing.assert_allclose(leg_stiffnesses(mech, lengths), chain, rtol=1e-13)


def test_rigid_joints_and_the_rigidity_model():
    mech = mechanism(Design.from_name("baseline"), Rig())
    lengths = np.full(6, 600.0)
    np.testing.assert_array_equal(leg_stiffnesses(mech, lengths), 1.8e8 / lengths)
    rigid = mechanism(Design.from_name("baseline"), HYDRAULIC.model_copy(update={"u_joint_stiffness": 0.0, "s_joint_stiffness": 0.0}))
    soft = mechanism(Design.from_name("baseline"), HYDRAULIC)
    assert (leg_stiffnesses(rigid, lengths) > leg_stiffnesses(soft, lengths)).all()


# ---------------------------------------------------------------------------------------------
# the stiffness the specimen sees


@given(design_strategy(), st.floats(0.0, 0.45), st.floats(0.0, 2 * math.pi), st.sampled_from(["rigidity", "hydraulic"]))
def test_axial_stiffness_is_never_above_lsi(x, psi, phi, model):
    rig = HYDRAULIC.model_copy(update={"leg_model": model, "loading_rod_diameter": 0.0, "load_cell_stiffness": 0.0})
    mech = mechanism(x, rig)
    p, R = loading_pose(mech, psi, phi)
    lengths = leg_lengths(mech, p, R)
    assume(np.all((lengths >= mech.l_min) & (lengths <= mech.l_max)))  # the oil columns exist
    assert axial_stiffness(mech, p, R) <= stiffness_index(mech, p, R) * (1 + 1e-12)


def test_axial_stiffness_equals_lsi_where_the_compliance_is_decoupled():
    """At home the threefold symmetry decouples the vertical translation from the rest of K."""
    for model in ("rigidity", "hydraulic"):
        rig = HYDRAULIC.model_copy(update={"leg_model": model, "loading_rod_diameter": 0.0, "load_cell_stiffness": 0.0})
        mech = mechanism(Design.from_name("baseline"), rig)
        p, R = loading_pose(mech, 0.0, 0.0)
        assert axial_stiffness(mech, p, R) == pytest.approx(stiffness_index(mech, p, R), rel=1e-12)
        tilted = loading_pose(mech, np.deg2rad(15.0), np.deg2rad(20.0))
        assert axial_stiffness(mech, *tilted) < 0.99 * stiffness_index(mech, *tilted)


def test_loading_rod_and_load_cell_in_series():
    base = HYDRAULIC.model_copy(update={"loading_rod_diameter": 0.0, "load_cell_stiffness": 0.0})
    mech0 = mechanism(Design.from_name("baseline"), base)
    mech = mechanism(Design.from_name("baseline"), HYDRAULIC)
    p, R = loading_pose(mech, np.deg2rad(10.0), 0.4)
    rod = 300.0 / (2.1e5 * math.pi * 60.0**2 / 4)
    cell = 1.0 / 2e6
    expected = 1.0 / (1.0 / (axial_stiffness(mech0, p, R) * 1e6) + rod + cell) / 1e6
    assert axial_stiffness(mech, p, R) == pytest.approx(expected, rel=1e-13)


# ---------------------------------------------------------------------------------------------
# buckling


def fe_critical_load(EI_b, EI_r, c, b, n_elements=60):
    """Euler load of a pinned-pinned stepped column by Euler-Bernoulli beam elements (cubic
    Hermite; elastic and geometric stiffness), the smallest eigenvalue of K v = P K_G v."""
    n_b = max(2, round(n_elements * c / (c + b)))
    lengths = [c / n_b] * n_b + [b / (n_elements - n_b)] * (n_elements - n_b)
    rigidity = [EI_b] * n_b + [EI_r] * (n_elements - n_b)
    ndof = 2 * (n_elements + 1)
    K = np.zeros((ndof, ndof))
    G = np.zeros((ndof, ndof))
    for e, (L, EI) in enumerate(zip(lengths, rigidity, strict=True)):
        k = EI / L**3 * np.array([[12, 6 * L, -12, 6 * L], [6 * L, 4 * L**2, -6 * L, 2 * L**2],
                                  [-12, -6 * L, 12, -6 * L], [6 * L, 2 * L**2, -6 * L, 4 * L**2]])
        g = 1 / (30 * L) * np.array([[36, 3 * L, -36, 3 * L], [3 * L, 4 * L**2, -3 * L, -L**2],
                                     [-36, -3 * L, 36, -3 * L], [3 * L, -L**2, -3 * L, 4 * L**2]])
        idx = slice(2 * e, 2 * e + 4)
        K[idx, idx] += k
        G[idx, idx] += g
    free = [i for i in range(ndof) if i not in (0, ndof - 2)]  # w = 0 at both pins
    ev = scipy.linalg.eigh(K[np.ix_(free, free)], G[np.ix_(free, free)], eigvals_only=True)
    return float(ev[ev > 0].min())


def test_uniform_column_is_euler_exactly():
    EI = 2.1e5 * math.pi * 70.0**4 / 64
    assert critical_load(EI, EI, 300.0, 400.0) == math.pi**2 * EI / 700.0**2
    assert _kernel._critical_load(EI, EI, 300.0, 400.0) == math.pi**2 * EI / 700.0**2
    # and the stepped column tends to it as the rigidities meet
    for eps in (1e-3, 1e-6):
        assert critical_load(EI * (1 + eps), EI, 300.0, 400.0) == pytest.approx(math.pi**2 * EI / 700**2, rel=2 * eps)
        assert _kernel._critical_load(EI * (1 + eps), EI, 300.0, 400.0) == pytest.approx(math.pi**2 * EI / 700**2, rel=2 * eps)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_stepped_columns_against_a_beam_finite_element_eigenvalue(seed):
    """Both root solvers (numpy's scan and bisection, the kernel's scan and regula falsi) agree
    to 1e-11, and with a 60-element beam model within 0.5 %, over barrel/rod rigidity ratios
    from 0.3 to 80 and barrel fractions 0.2 to 0.9."""
    rng = np.random.default_rng(seed)
    for _ in range(6):
        E = 2.1e5
        D_b = rng.uniform(100, 220)
        D = rng.uniform(0.4, 0.85) * D_b
        d = rng.uniform(0.25, 0.95) * D
        EI_b = E * math.pi * (D_b**4 - D**4) / 64
        EI_r = E * math.pi * d**4 / 64
        if rng.random() < 0.3:
            EI_r = EI_b * rng.uniform(1.0, 3.3)  # a rod stiffer than the barrel
        l_ = rng.uniform(400, 1500)
        c = rng.uniform(0.2, 0.9) * l_
        ours = critical_load(EI_b, EI_r, c, l_ - c)
        assert _kernel._critical_load(EI_b, EI_r, c, l_ - c) == pytest.approx(ours, rel=1e-11)
        assert min(EI_b, EI_r) * math.pi**2 / l_**2 <= ours <= max(EI_b, EI_r) * math.pi**2 / l_**2
        assert ours == pytest.approx(fe_critical_load(EI_b, EI_r, c, l_ - c), rel=5e-3)


@pytest.mark.parametrize("barrel", [None, 250.0, 0.98 * 478.15])
def test_kernel_table_ranks_the_critical_load(barrel):
    """The kernel's tables (which only rank the legs; the least margins come from the exact
    root): the Chebyshev series, and the cubics on equal bins in l that are looked up, are within
    3e-3 of the root over the leg-length interval, also with a barrel of 0.98 l_min, where the
    rod part is shortest; the cubics follow the series to 5e-4, and a length outside the
    interval takes the value at its end."""
    mech = mechanism(Design.from_name("paper-optimum"), HYDRAULIC.model_copy(update={"barrel_length": barrel}))
    A, B, P = _kernel.pack_mechanism(mech)
    nodes, values = np.empty(_kernel._NCHEB), np.empty(_kernel._NCHEB)
    lo, hi = _kernel._buckling_table(P[0], nodes, values, np.empty(_kernel._NCHEB))
    assert lo < float(mech.l_min) and hi > float(mech.l_max)
    coef = np.empty(4 * _kernel._NBINS)
    _kernel._table_bins(P[0], lo, hi, nodes, values, coef)
    scale = _kernel._NBINS / (hi - lo)

    def table(x):
        return _kernel._critical_at(coef, x, lo, hi, scale)

    lengths = np.linspace(float(mech.l_min) - 1, float(mech.l_max) + 5, 301)
    series = np.array([_kernel._chebyshev_critical(P[0], x, lo, hi, nodes, values) for x in lengths])
    exact = critical_loads(mech, lengths[:, None] * np.ones(6))[:, 0]
    np.testing.assert_allclose(series, exact, rtol=3e-3)
    looked_up = np.array([table(x) for x in lengths])
    np.testing.assert_allclose(looked_up, exact, rtol=3e-3)
    # measured 4.2e-4 with the 0.98 barrel (the first bins, where P_cr is steepest in l), 2e-6
    # and 5e-10 with the others
    np.testing.assert_allclose(looked_up, series, rtol=5e-4)
    assert (np.diff(exact) < 0).all()  # a longer leg buckles sooner
    assert table(lo - 20) == table(lo) and table(hi + 20) == table(hi) and table(math.nan) == table(lo)
    np.testing.assert_allclose([table(lo), table(hi)], [_kernel._chebyshev_critical(P[0], x, lo, hi, nodes, values) for x in (lo, hi)], rtol=1e-12)


def test_buckling_margin_of_compressed_legs_only():
    mech = mechanism(Design.from_name("baseline"), HYDRAULIC)
    p, R = loading_pose(mech, np.deg2rad(12.0), 0.7)
    push = buckling_margins(mech, p, R, 1e4)
    pull = buckling_margins(mech, p, R, -1e4)
    assert np.isfinite(push).all() and np.isinf(pull).all()  # pushing compresses every leg here
    unsized = mechanism(Design.from_name("baseline"), Rig())
    assert np.isnan(buckling_margins(unsized, p, R, 1e4)).all()


# ---------------------------------------------------------------------------------------------
# the indices


def reference_cap(x, rig, wsi_deg, n_psi=61, n_phi=361):
    mech = mechanism(x, rig)
    P_, F_ = np.meshgrid(np.deg2rad(np.linspace(0, wsi_deg, n_psi)), np.linspace(0, 2 * np.pi, n_phi, endpoint=False), indexing="ij")
    p, R = loading_pose(mech, P_, F_)
    senses = {"push": [1.0], "pull": [-1.0], "both": [1.0, -1.0]}[rig.test_force_sense]
    margins = np.stack([buckling_margins(mech, p, R, s * rig.test_force) for s in senses])
    return {
        "min_axial_stiffness_kn_per_um": axial_stiffness(mech, p, R).min(),
        "min_buckling_margin": margins[np.isfinite(margins)].min() if np.isfinite(margins).any() else np.nan,
        "min_lsi_kn_per_um": stiffness_index(mech, p, R).min(),
    }


@pytest.mark.parametrize(
    "rig",
    [
        Rig(),
        HYDRAULIC,
        HYDRAULIC.model_copy(update={"moving_mass": 2500.0, "barrel_mass": 30.0, "rod_mass": 12.0, "test_force": 3000.0,
                                     "test_force_sense": "both", "moving_com": (40.0, 0.0, -100.0)}),
    ],
    ids=["rigidity", "hydraulic", "hydraulic-heavy-both"],
)
def test_stiffness_and_buckling_indices_converge_to_dense_reference(rig):
    X = random_designs(np.random.default_rng(7), 3)
    res = compute_indices(X, rig)
    checked = 0
    for i, x in enumerate(X):
        if res.wsi_deg[i] == 0:
            continue
        ref = reference_cap(x, rig, float(res.wsi_deg[i]))
        for key, value in ref.items():
            got = getattr(res, key)[i]
            if np.isnan(value):
                assert np.isnan(got), key
            else:
                assert got == pytest.approx(value, rel=INDICES[key].rel_accuracy), (i, key)
        assert res.min_axial_stiffness_kn_per_um[i] <= res.min_lsi_kn_per_um[i]
        checked += 1
    assert checked >= 2


def test_hydraulic_gsi_against_the_dense_midpoint_rule():
    x = Design.from_name("paper-optimum")
    res = compute_indices(x, HYDRAULIC)
    mech = mechanism(x, HYDRAULIC)
    umax = 1 - np.cos(np.deg2rad(float(res.wsi_deg)))
    u = (np.arange(400) + 0.5) / 400 * umax
    P_, F_ = np.meshgrid(np.arccos(1 - u), np.linspace(0, 2 * np.pi, 720, endpoint=False), indexing="ij")
    assert res.gsi_kn_per_um == pytest.approx(stiffness_index(mech, *loading_pose(mech, P_, F_)).mean(), rel=1e-5)
    assert res.gsi_kn_per_um < 0.5 * compute_indices(x).gsi_kn_per_um  # the oil column is the softest element


def test_defaults_leave_the_paper_indices_and_give_no_margin():
    res = compute_indices(np.array([[300, 25, 25, 0.9, 350]]))
    assert np.isnan(res.min_buckling_margin).all()  # no leg sizes
    assert (res.min_axial_stiffness_kn_per_um < res.min_lsi_kn_per_um).all()
