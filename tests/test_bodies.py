"""Legs with a body (SPEC §11.1): capsule clearances against a real collision library and an
exact referee, the kernel's interference test against check_poses, and the WSI with
interference against a brute-force scan."""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest

from hexaload.model import (
    CONSTRAINTS,
    LIMIT_NAMES,
    Design,
    IndexSettings,
    Rig,
    _kernel,
    check_poses,
    compute_indices,
    first_violation,
    load_index,
    loading_pose,
    mechanism,
    stiffness_index,
)
from hexaload.model.bodies import BODY_NAMES, N_PAIRS, PAIRS, clearances, pair_name, segment_distance
from hexaload.model.indices import evaluate_loading_poses
from hexaload.model.registry import INDICES
from tests.conftest import random_designs

#: A 25 kN-class hydraulic rig: Ø160 barrels, Ø100 bore, Ø70 rods, a Ø60 loading rod.
FAT = Rig(barrel_diameter=160.0, bore_diameter=100.0, rod_diameter=70.0, loading_rod_diameter=60.0)


# ---------------------------------------------------------------------------------------------
# capsule pairs: random, crossing, parallel and nearly parallel


def capsule_pairs(rng: np.random.Generator, n: int):
    """``n`` segment pairs ``(p1, u1, p2, u2)`` (mm) and radii, a quarter of each kind:
    generic, crossing within 1 mm, exactly parallel (with and without overlap) and nearly
    parallel (angles 1e-9 to 1e-3 rad); returns the arrays and the kind of each pair."""
    k = n // 4
    p1 = rng.uniform(-500, 500, (n, 3))
    u1 = rng.uniform(-400, 400, (n, 3))
    p2 = rng.uniform(-500, 500, (n, 3))
    u2 = rng.uniform(-400, 400, (n, 3))
    kind = np.zeros(n, dtype=int)
    # crossing: both segments pass within 1 mm of a common point
    s = slice(k, 2 * k)
    x = rng.uniform(-300, 300, (k, 3))
    a, b = rng.uniform(0.05, 0.95, (2, k, 1))
    offset = rng.normal(size=(k, 3))
    offset *= rng.uniform(0, 1.0, (k, 1)) / np.linalg.norm(offset, axis=1, keepdims=True)
    p1[s] = x - a * u1[s]
    p2[s] = x + offset - b * u2[s]
    kind[s] = 1
    # parallel: u2 = lam u1, p2 = p1 + perpendicular offset + a shift along the axis
    s = slice(2 * k, 3 * k)
    lam = rng.choice([-1, 1], (k, 1)) * rng.uniform(0.2, 2.0, (k, 1))
    u2[s] = lam * u1[s]
    perp = np.cross(u1[s], rng.normal(size=(k, 3)))
    perp *= rng.uniform(0, 200, (k, 1)) / np.linalg.norm(perp, axis=1, keepdims=True)
    p2[s] = p1[s] + perp + rng.uniform(-1.5, 1.5, (k, 1)) * u1[s]
    kind[s] = 2
    # nearly parallel
    s = slice(3 * k, n)
    m = n - 3 * k
    w = np.cross(u1[s], rng.normal(size=(m, 3)))
    w *= (10.0 ** rng.uniform(-9, -3, (m, 1))) * np.linalg.norm(u1[s], axis=1, keepdims=True) / np.linalg.norm(
        w, axis=1, keepdims=True
    )
    lam = rng.choice([-1, 1], (m, 1)) * rng.uniform(0.2, 2.0, (m, 1))
    u2[s] = lam * (u1[s] + w)
    perp = np.cross(u1[s], rng.normal(size=(m, 3)))
    perp *= rng.uniform(0, 200, (m, 1)) / np.linalg.norm(perp, axis=1, keepdims=True)
    p2[s] = p1[s] + perp + rng.uniform(-1.5, 1.5, (m, 1)) * u1[s]
    kind[s] = 3
    radii = rng.uniform(0.0, 60.0, (n, 2))
    return p1, u1, p2, u2, radii, kind


def exact_segment_distance(p1, u1, p2, u2) -> float:
    """The referee: the minimum of ``|p1 + s u1 - p2 - t u2|^2`` over the unit square in exact
    rational arithmetic (the interior stationary point and each edge's exact minimum), then one
    square root."""
    P1, U1, P2, U2 = ([Fraction(float(c)) for c in v] for v in (p1, u1, p2, u2))

    def sq(s, t):
        return sum((a + s * b - c - t * d) ** 2 for a, b, c, d in zip(P1, U1, P2, U2))

    def dot(x, y):
        return sum(i * j for i, j in zip(x, y))

    r = [a - c for a, c in zip(P1, P2)]
    A, E, B, C, F = dot(U1, U1), dot(U2, U2), dot(U1, U2), dot(U1, r), dot(U2, r)
    clamp = lambda v: min(max(v, Fraction(0)), Fraction(1))  # noqa: E731
    cands = []
    for t in (Fraction(0), Fraction(1)):  # edges t = 0, 1: s minimises A s^2 + 2 (C - t B) s
        cands.append(sq(clamp((t * B - C) / A), t))
    for s in (Fraction(0), Fraction(1)):  # edges s = 0, 1
        cands.append(sq(s, clamp((s * B + F) / E)))
    det = A * E - B * B
    if det != 0:
        s = (B * F - C * E) / det
        t = (A * F - B * C) / det
        if 0 < s < 1 and 0 < t < 1:
            cands.append(sq(s, t))
    return math.sqrt(float(min(cands)))


def coal_clearance(p1, u1, r1, p2, u2, r2) -> float:
    """Signed distance of two capsules by coal (hpp-fcl's successor)."""
    import coal

    def placed(p, u, r):
        length = float(np.linalg.norm(u))
        z = u / length
        x = np.cross(z, [1.0, 0.0, 0.0] if abs(z[0]) < 0.9 else [0.0, 1.0, 0.0])
        x /= np.linalg.norm(x)
        R = np.column_stack([x, np.cross(z, x), z])
        return coal.Capsule(float(r), length), coal.Transform3s(R, np.asarray(p + 0.5 * u, dtype=float))

    g1, t1 = placed(p1, u1, r1)
    g2, t2 = placed(p2, u2, r2)
    return coal.distance(g1, t1, g2, t2, coal.DistanceRequest(), coal.DistanceResult())


@pytest.mark.parametrize("pairs", ["axes", "bodies"])
def test_kernel_clearance_matches_coal_on_10000_capsule_pairs(pairs):
    """The kernel's capsule clearance against coal to 1e-6 mm on every pair coal gets right;
    where coal and the kernel differ by more (nearly parallel pairs: SPEC §11.1), the exact
    rational referee decides, and the kernel agrees with it to 1e-6 mm. Both of the kernel's
    distances: the leg axes' (divisions) and the leg bodies' (reciprocals)."""
    pytest.importorskip("coal")
    rng = np.random.default_rng(0)
    p1, u1, p2, u2, radii, kind = capsule_pairs(rng, 10_000)
    ours = _kernel.segment_distance_batch(p1, u1, p2, u2, pairs == "bodies") - radii[:, 0] - radii[:, 1]
    theirs = np.array([coal_clearance(p1[i], u1[i], radii[i, 0], p2[i], u2[i], radii[i, 1]) for i in range(len(p1))])
    off = np.flatnonzero(np.abs(ours - theirs) > 1e-6)
    assert (kind[off] >= 2).all(), "only (nearly) parallel pairs may disagree with coal"
    assert off.size < 0.05 * len(p1)
    for i in off:
        exact = exact_segment_distance(p1[i], u1[i], p2[i], u2[i]) - radii[i, 0] - radii[i, 1]
        assert ours[i] == pytest.approx(exact, abs=1e-6), (i, kind[i], ours[i], theirs[i], exact)
    assert (kind == 1).sum() > 2000 and (ours[kind == 1] < 0).mean() > 0.5  # crossing capsules overlap


@pytest.mark.parametrize("which", ["kernel", "kernel bodies", "numpy"])
def test_segment_distance_against_the_exact_referee(which):
    """The implementations against exact rational arithmetic on every kind of pair,
    parallel and nearly parallel ones included (absolute error 1e-9 mm at 1 m scale)."""
    rng = np.random.default_rng(1)
    p1, u1, p2, u2, _, kind = capsule_pairs(rng, 1200)
    if which == "kernel":
        ours = _kernel.segment_distance_batch(p1, u1, p2, u2)
    elif which == "kernel bodies":
        ours = _kernel.segment_distance_batch(p1, u1, p2, u2, True)
    else:
        ours = segment_distance(p1, p1 + u1, p2, p2 + u2)
    exact = np.array([exact_segment_distance(p1[i], u1[i], p2[i], u2[i]) for i in range(len(p1))])
    np.testing.assert_allclose(ours, exact, rtol=0, atol=1e-9)


def test_segment_distance_by_hand():
    """Crossing at right angles 3 mm apart; collinear with a 2 mm gap; a point on a segment."""
    d = _kernel.segment_distance_batch(
        np.array([[-1.0, 0, 0], [0.0, 0, 0], [0.0, 0, 0]]),
        np.array([[2.0, 0, 0], [1.0, 0, 0], [10.0, 0, 0]]),
        np.array([[0.0, -1, 3], [3.0, 0, 0], [4.0, 0, 0]]),
        np.array([[0.0, 2, 0], [5.0, 0, 0], [0.0, 0, 0.5]]),
    )
    np.testing.assert_allclose(d, [3.0, 2.0, 0.0], atol=1e-15)


# ---------------------------------------------------------------------------------------------
# the bodies of a mechanism


def test_pairs_are_every_pair_of_bodies_of_different_legs_and_each_with_the_loading_rod():
    assert N_PAIRS == 72 and len(BODY_NAMES) == 13
    legs = [set(), set()]
    for a, b in PAIRS:
        assert a < b
        if b == 12:
            legs[1].add(a)
        else:
            assert a // 2 != b // 2  # never two bodies of one leg
            legs[0].add((a, b))
    assert len(legs[0]) == 60 and legs[1] == set(range(12))
    assert pair_name(0) == "leg1/barrel - leg2/barrel" and pair_name(71) == "leg6/rod - loading_rod"
    with pytest.raises(ValueError, match="k must be a pair index in \\[0, 71\\], got 72"):
        pair_name(72)


def test_body_segments_meet_at_the_joints_and_the_barrel_end():
    from hexaload.model.bodies import body_segments

    mech = mechanism(Design.from_name("baseline"), FAT)
    p, R = loading_pose(mech, np.deg2rad(12.0), np.deg2rad(40.0))
    start, end, radius = body_segments(mech, p, R)
    np.testing.assert_allclose(start[0:12:2], mech.base_joints, atol=1e-12)
    np.testing.assert_allclose(end[1:12:2], p + mech.platform_joints @ R.T, atol=1e-9)
    np.testing.assert_allclose(end[0:12:2], start[1:12:2], atol=0)
    np.testing.assert_allclose(np.linalg.norm(end[0:12:2] - start[0:12:2], axis=-1), mech.barrel_length, rtol=1e-12)
    np.testing.assert_allclose(end[12], mech.specimen_point, atol=1e-9)  # the loading rod ends at Q
    assert mech.barrel_length == pytest.approx(0.9 * mech.l_min)  # the default barrel
    np.testing.assert_array_equal(radius, [80.0, 35.0] * 6 + [30.0])


def test_kernel_pose_clearances_match_the_numpy_reference(rng):
    X = random_designs(rng, 5)
    mech = mechanism(X, FAT)
    psi = rng.uniform(0, np.deg2rad(45), (5, 300))
    phi = rng.uniform(0, 2 * np.pi, (5, 300))
    A, B, P = _kernel.pack_mechanism(mech)
    clear = np.empty(psi.shape)
    pair = np.empty(psi.shape, dtype=np.int64)
    _kernel.clearance_batch(A, B, P, psi, phi, np.inf, clear, pair)
    ref = clearances(mech, *loading_pose(mech, psi, phi))
    np.testing.assert_allclose(clear, ref.min(axis=-1), rtol=0, atol=1e-9)
    # the pair reported holds the minimum (ties between pairs sharing a closest point allowed)
    np.testing.assert_allclose(np.take_along_axis(ref, pair[..., None], -1)[..., 0], clear, atol=1e-9)
    # with a cutoff, exact below it and at least the cutoff above it
    cut = np.median(clear)
    clear2 = np.empty(psi.shape)
    _kernel.clearance_batch(A, B, P, psi, phi, cut, clear2, pair)
    below = clear < cut
    np.testing.assert_allclose(clear2[below], clear[below], atol=1e-9)
    assert (clear2[~below] >= cut).all()


@pytest.mark.parametrize("rig", [FAT, Rig()], ids=["bodies", "lines"])
def test_kernel_clearances_along_rings_are_exact_below_the_cutoff(rng, rig):
    """Along the search's path (rings a degree apart, every other one backwards), where the
    cache skips the pairs whose drift bound keeps them above the cutoff: exact below the cutoff
    and at least the cutoff above it, for a few cutoffs near the smallest clearance."""
    X = random_designs(rng, 4)
    mech = mechanism(X, rig)
    A, B, P = _kernel.pack_mechanism(mech)
    phi = np.deg2rad(np.linspace(0.0, 360.0, 121))
    rings = [phi if k % 2 == 0 else phi[::-1] for k in range(30)]
    ph = np.tile(np.concatenate(rings), (4, 1))
    ps = np.tile(np.repeat(np.deg2rad(np.arange(30.0)), phi.size), (4, 1))
    exact = np.empty(ps.shape)
    pair = np.empty(ps.shape, dtype=np.int64)
    _kernel.clearance_batch(A, B, P, ps, ph, np.inf, exact, pair)
    sub = slice(0, None, 37)
    ref = clearances(mech, *loading_pose(mech, ps[:, sub], ph[:, sub])).min(axis=-1)
    np.testing.assert_allclose(exact[:, sub], ref, rtol=0, atol=1e-9)
    for q in (0.0, 0.01, 0.1, 0.5):
        for i in range(4):
            cut = float(np.quantile(exact[i], q))
            got = np.empty((1, ps.shape[1]))
            _kernel.clearance_batch(A[i : i + 1], B[i : i + 1], P[i : i + 1], ps[i : i + 1], ph[i : i + 1], cut, got, pair[:1])
            below = exact[i] < cut
            np.testing.assert_array_equal(got[0, below], exact[i, below])
            assert (got[0, ~below] >= cut).all()


def test_interference_decisions_match_check_poses(rng):
    rig = FAT.model_copy(update={"leg_clearance": 20.0})
    X = random_designs(rng, 8)
    mech = mechanism(X, rig)
    psi = rng.uniform(0, np.deg2rad(50), (8, 400))
    phi = rng.uniform(0, 2 * np.pi, (8, 400))
    code, leg, _ = evaluate_loading_poses(mech, psi, phi)
    rep = check_poses(mech, *loading_pose(mech, psi, phi))
    np.testing.assert_array_equal(code, first_violation(rep.violations))
    hit = code == CONSTRAINTS.index("leg_interference")
    assert hit.sum() > 20
    # the pair the kernel names is one of those below the clearance
    pairs = leg[hit] - 1
    assert rep.leg_interference[hit][np.arange(hit.sum()), pairs].all()


def test_zero_diameters_report_axis_distances_but_no_interference():
    """With every diameter 0 the clearance is the axes' distance and never a condition (the
    paper's model); a leg clearance of 1 m changes nothing."""
    x = Design.from_name("baseline")
    base = compute_indices(x)
    wide = compute_indices(x, Rig(leg_clearance=1000.0))
    for f in ("wsi_deg", "gsi_kn_per_um", "gli", "limit", "min_leg_clearance_mm"):
        assert getattr(base, f) == getattr(wide, f), f
    mech = mechanism(x)
    rep = check_poses(mech, *loading_pose(mech, np.deg2rad(5.0), 0.3), clearances_always=True)
    assert not rep.leg_interference.any() and rep.clearance.min() < 1000.0
    assert np.isnan(check_poses(mech, *loading_pose(mech, 0.1, 0.3)).clearance).all()  # not asked: not computed


# ---------------------------------------------------------------------------------------------
# indices with interference


def brute_force_boundary(design, rig, phi, psi_max_deg, step_deg=0.02):
    """psi_b(phi) by a plain scan with check_poses (interference included) from the pole to
    ``psi_max_deg`` (a ray feasible throughout reports ``psi_max_deg``)."""
    mech = mechanism(design, rig)
    psi = np.deg2rad(np.arange(0.0, psi_max_deg + 1e-9, step_deg))
    P, F = np.meshgrid(psi, phi, indexing="ij")
    feas = check_poses(mech, *loading_pose(mech, P, F)).feasible
    first_bad = np.where((~feas).any(axis=0), np.argmax(~feas, axis=0), psi.size)
    return np.where(first_bad >= psi.size, psi[-1], np.where(first_bad == 0, 0.0, psi[np.maximum(first_bad - 1, 0)]))


def interference_limited(rng, n=12, clearance=10.0):
    """Designs and rigs whose WSI ends at leg interference: each design's barrels are made 40 mm
    thinner than the distance of its barrel axes at home, so home clears and a tilt does not."""
    X = random_designs(rng, n)
    out = []
    for x in X:
        mech = mechanism(x)
        clear = clearances(mech, *loading_pose(mech, 0.0, 0.0))
        barrels = [k for k, (a, b) in enumerate(PAIRS) if a % 2 == 0 and b % 2 == 0 and b < 12]
        diameter = float(clear[barrels].min()) - 40.0
        if diameter <= 110.0:
            continue
        rig = Rig(barrel_diameter=diameter, bore_diameter=100.0, rod_diameter=70.0, leg_clearance=clearance)
        res = compute_indices(x, rig)
        if LIMIT_NAMES[int(res.limit)] == "leg_interference" and res.wsi_deg > 0:
            out.append((x, rig, res))
    return out


def test_wsi_with_interference_matches_brute_force(rng):
    """Against a 0.02 deg scan with check_poses at the search's azimuths: within 0.05 deg."""
    cases = interference_limited(rng)
    assert len(cases) >= 3, "expected some designs limited by interference"
    phi = IndexSettings().azimuths()
    for x, rig, res in cases[:3]:
        ref = brute_force_boundary(x, rig, phi, float(res.wsi_deg) + 1.0)
        assert res.wsi_deg == pytest.approx(np.rad2deg(ref.min()), abs=0.05)
        # the limit names a pair that is below the clearance just outside the cap
        mech = mechanism(x, rig)
        out = check_poses(mech, *loading_pose(mech, np.deg2rad(res.wsi_deg + 0.02), np.deg2rad(res.limit_azimuth_deg)))
        assert out.leg_interference[int(res.limit_pair)]
        assert str(res.limit_descriptions()).startswith("leg_interference (leg")


def test_symmetric_search_equals_full_circle_with_bodies(rng):
    X = random_designs(rng, 6)
    sym = compute_indices(X, FAT)
    full = compute_indices(X, FAT, IndexSettings(use_symmetry=False))
    np.testing.assert_allclose(sym.wsi_deg, full.wsi_deg, atol=1e-9)
    np.testing.assert_array_equal(sym.limit, full.limit)
    for key in ("gsi_kn_per_um", "gli", "min_leg_clearance_mm", "peak_leg_force_n"):
        np.testing.assert_allclose(getattr(sym, key), getattr(full, key), rtol=1e-9, err_msg=key)


def reference_min_clearance(x, rig, wsi_deg, n_psi=61, n_phi=361):
    mech = mechanism(x, rig)
    P, F = np.meshgrid(np.deg2rad(np.linspace(0, wsi_deg, n_psi)), np.linspace(0, 2 * np.pi, n_phi, endpoint=False), indexing="ij")
    return clearances(mech, *loading_pose(mech, P, F)).min()


@pytest.mark.parametrize("rig", [Rig(), FAT], ids=["lines", "bodies"])
def test_min_leg_clearance_converges_to_dense_reference(rng, rig):
    X = random_designs(rng, 4)
    res = compute_indices(X, rig)
    acc = INDICES["min_leg_clearance_mm"].abs_accuracy
    checked = 0
    for i, x in enumerate(X):
        if res.wsi_deg[i] == 0 or checked == 2:
            continue
        ref = reference_min_clearance(x, rig, float(res.wsi_deg[i]))
        assert res.min_leg_clearance_mm[i] == pytest.approx(ref, abs=acc), i
        checked += 1
    assert checked >= 2


def test_a_home_pose_that_collides_gives_zero_wsi_with_the_pair():
    """Barrels of 400 mm on joints 260 mm apart collide at home: WSI 0, not an error."""
    rig = Rig(barrel_diameter=400.0)
    x = Design.from_name("baseline")
    res = compute_indices(x, rig)
    assert res.wsi_deg == 0.0
    assert LIMIT_NAMES[int(res.limit)] == "leg_interference"
    assert pair_name(int(res.limit_pair)).count("barrel") == 2
    mech = mechanism(x, rig)
    p, R = loading_pose(mech, 0.0, 0.0)
    assert res.gsi_kn_per_um == pytest.approx(stiffness_index(mech, p, R))
    assert res.gli == pytest.approx(load_index(mech, p, R))
    assert np.isnan(res.min_leg_clearance_mm)  # no cap: the SPEC §5a indices are undefined


def test_bodies_that_do_not_fit_give_zero_wsi():
    X = np.array([[300, 25, 25, 0.9, 350]] * 3, dtype=float)
    # l_min = 450: a 450 mm barrel leaves no room for the rod; design 2 has a rod wider than its bore
    res = compute_indices(
        X, Rig(barrel_diameter=160.0, bore_diameter=100.0, rod_diameter=70.0),
        rig_arrays={"barrel_length": [300.0, 450.0, 300.0], "rod_diameter": [70.0, 70.0, 120.0]},
    )
    assert res.wsi_deg[0] > 0
    assert [LIMIT_NAMES[k] for k in res.limit[1:]] == ["barrel_too_long", "diameters_not_nested"]
    assert (res.wsi_deg[1:] == 0).all() and np.isnan(res.gli[1:]).all()
