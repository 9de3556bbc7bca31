"""Legs with a body (SPEC §11.1): barrels, rods and the loading rod as capsules, and their clearances.

Leg ``i`` is two bodies on its axis ``s_i``: the **barrel** from the base joint centre ``B_i``
over ``barrel_length`` c, and the **rod** from the barrel's end to the platform joint centre
``A_i`` (world). The **loading rod** runs from the platform centre P to the specimen joint Q
along the platform axis. Each body is a capsule: a segment and a radius (half its diameter; 0
is a line). The clearance of two capsules is the distance between their segments minus both
radii.

The 13 bodies, in the order of :data:`BODY_NAMES`: ``leg1/barrel``, ``leg1/rod``, ...,
``leg6/rod``, ``loading_rod``. The 72 pairs of :data:`PAIRS`: for each pair of legs ``i < j``
(in order) barrel-barrel, barrel-rod, rod-barrel and rod-rod (60), then each leg's barrel and
rod with the loading rod (12).

This module is the batched numpy reference of the compiled kernel's interference test
(:mod:`hexaload.model._kernel`); its segment distance takes the smallest of the interior
stationary point and the four endpoint-to-segment distances (every candidate evaluated as a
distance of two actual points, so nearly parallel segments are exact to rounding).
"""

from __future__ import annotations

import numpy as np

from hexaload.model.geometry import Mechanism
from hexaload.model.kinematics import _pose_ndim, expand, leg_vectors, world_platform_joints

__all__ = [
    "BODY_NAMES",
    "N_PAIRS",
    "PAIRS",
    "body_segments",
    "clearances",
    "pair_name",
    "point_segment_distance",
    "segment_distance",
]

#: The bodies: each leg's barrel and rod, then the loading rod.
BODY_NAMES: tuple[str, ...] = tuple(f"leg{i + 1}/{part}" for i in range(6) for part in ("barrel", "rod")) + (
    "loading_rod",
)
_LOADING_ROD = 12


def _pairs() -> np.ndarray:
    out = []
    for i in range(6):
        for j in range(i + 1, 6):
            out += [(2 * i, 2 * j), (2 * i, 2 * j + 1), (2 * i + 1, 2 * j), (2 * i + 1, 2 * j + 1)]
    for i in range(6):
        out += [(2 * i, _LOADING_ROD), (2 * i + 1, _LOADING_ROD)]
    arr = np.array(out, dtype=np.int64)
    arr.setflags(write=False)
    return arr


#: Body indices (into :data:`BODY_NAMES`) of the 72 pairs, shape (72, 2).
PAIRS: np.ndarray = _pairs()
#: Number of body pairs.
N_PAIRS: int = len(PAIRS)


def pair_name(k: int) -> str:
    """``"leg1/barrel - leg2/rod"``: the two bodies of pair ``k``."""
    if not 0 <= int(k) < N_PAIRS:
        raise ValueError(f"k must be a pair index in [0, {N_PAIRS - 1}], got {k}")
    a, b = PAIRS[int(k)]
    return f"{BODY_NAMES[a]} - {BODY_NAMES[b]}"


def body_segments(mech: Mechanism, p, R) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Segments and radii of the 13 bodies at poses ``(p, R)``.

    Parameters
    ----------
    mech : Mechanism
        Batch shape ``D``.
    p, R : array_like, shapes (D + P + (3,)), (D + P + (3, 3))

    Returns
    -------
    start, end : ndarray, shape (D + P + (13, 3))
        End points of each body's segment (world, mm): barrel ``B_i -> B_i + c s_i``, rod
        ``B_i + c s_i -> A_i``, loading rod ``P -> Q`` with ``Q = P + rod_sign L_rod n``.
    radius : ndarray, shape (D + P + (13,))
        Capsule radii, mm.
    """
    p = np.asarray(p, dtype=float)
    R = np.asarray(R, dtype=float)
    pd = _pose_ndim(mech, p)
    v = leg_vectors(mech, p, R)
    length = np.linalg.norm(v, axis=-1, keepdims=True)
    s = v / length
    b = np.broadcast_to(expand(mech.base_joints, mech, pd), v.shape)
    c = expand(mech.barrel_length, mech, pd)[..., None, None]
    mid = b + c * s
    a = world_platform_joints(mech, p, R) + p[..., None, :]
    L = expand(mech.rod_length, mech, pd)[..., None]
    q = p + mech.rod_sign * L * R[..., :, 2]
    shape = v.shape[:-2]
    start = np.empty(shape + (13, 3))
    end = np.empty(shape + (13, 3))
    start[..., 0:12:2, :] = b
    end[..., 0:12:2, :] = mid
    start[..., 1:12:2, :] = mid
    end[..., 1:12:2, :] = a
    start[..., 12, :] = p
    end[..., 12, :] = q
    radius = np.empty(shape + (13,))
    radius[..., 0:12:2] = expand(mech.barrel_radius, mech, pd)[..., None]
    radius[..., 1:12:2] = expand(mech.rod_radius, mech, pd)[..., None]
    radius[..., 12] = expand(mech.loading_rod_radius, mech, pd)
    return start, end, radius


def point_segment_distance(x, a, b) -> np.ndarray:
    """Distance from points ``x`` to segments ``a -> b`` (arrays ``(..., 3)``), shape ``(...)``."""
    x, a, b = (np.asarray(v, dtype=float) for v in (x, a, b))
    d = b - a
    dd = np.sum(d * d, axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        t = np.where(dd > 0, np.sum((x - a) * d, axis=-1) / dd, 0.0)
    t = np.clip(t, 0.0, 1.0)
    return np.linalg.norm(x - (a + t[..., None] * d), axis=-1)


def segment_distance(p1, q1, p2, q2) -> np.ndarray:
    """Distance between segments ``p1 -> q1`` and ``p2 -> q2`` (arrays ``(..., 3)``), shape ``(...)``.

    The squared distance ``|p1 + s d1 - p2 - t d2|^2`` is a convex quadratic on the unit
    square, so its minimum lies at the interior stationary point or on an edge; an edge is a
    point-to-segment problem. The result is the smallest of the four endpoint-to-segment
    distances and, where the stationary point lies inside the square, the distance of its two
    points.
    """
    p1, q1, p2, q2 = (np.asarray(v, dtype=float) for v in (p1, q1, p2, q2))
    edge = np.minimum(
        np.minimum(point_segment_distance(p1, p2, q2), point_segment_distance(q1, p2, q2)),
        np.minimum(point_segment_distance(p2, p1, q1), point_segment_distance(q2, p1, q1)),
    )
    d1 = q1 - p1
    d2 = q2 - p2
    r = p1 - p2
    a = np.sum(d1 * d1, axis=-1)
    e = np.sum(d2 * d2, axis=-1)
    b = np.sum(d1 * d2, axis=-1)
    c = np.sum(d1 * r, axis=-1)
    f = np.sum(d2 * r, axis=-1)
    det = a * e - b * b
    with np.errstate(invalid="ignore", divide="ignore"):
        s = (b * f - c * e) / det
        t = (a * f - b * c) / det
    inside = (det > 0) & (s > 0) & (s < 1) & (t > 0) & (t < 1)
    s = np.where(inside, s, 0.0)
    t = np.where(inside, t, 0.0)
    interior = np.linalg.norm(p1 + s[..., None] * d1 - p2 - t[..., None] * d2, axis=-1)
    return np.where(inside, np.minimum(edge, interior), edge)


def clearances(mech: Mechanism, p, R) -> np.ndarray:
    """Clearances of the 72 body pairs of :data:`PAIRS` at poses ``(p, R)``, mm.

    Shape ``D + P + (72,)``: segment distance minus both radii (with every diameter 0, the
    distance of the axes). Negative where two bodies overlap.
    """
    start, end, radius = body_segments(mech, p, R)
    i, j = PAIRS[:, 0], PAIRS[:, 1]
    dist = segment_distance(start[..., i, :], end[..., i, :], start[..., j, :], end[..., j, :])
    return dist - radius[..., i] - radius[..., j]
