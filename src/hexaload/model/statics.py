"""Statics and stiffness (SPEC §3, §5 and §11.2), batched.

Wrenches are ``W = (force, moment about P)`` in world axes, shape ``(..., 6)``, forces in N and
moments in N mm. Leg forces ``F`` satisfy ``W = J^T F``, where ``W`` is the wrench the legs
apply to the platform; ``F_i > 0`` pushes the platform away from the base along ``s_i`` (the
actuator in compression). The rod pushing the specimen with ``f n`` needs ``W = f (n, 0)``
(SPEC §3); with masses, ``J^T F = f (n, 0) - W_g`` (SPEC §11.2, :func:`gravity_wrench`).
"""

from __future__ import annotations

import numpy as np

from hexaload.model.geometry import Mechanism
from hexaload.model.kinematics import _pose_ndim, expand, jacobian, leg_vectors, world_platform_joints
from hexaload.model.legs import critical_loads, hydraulic_stiffnesses, series_compliance

__all__ = [
    "axial_compliance",
    "axial_stiffness",
    "buckling_margins",
    "gravity_wrench",
    "leg_forces",
    "leg_weights",
    "leg_stiffnesses",
    "load_index",
    "local_stiffness_matrix",
    "rod_wrench",
    "stiffness_index",
    "static_leg_forces",
    "stiffness_matrix",
    "wrench_from_leg_forces",
]

#: N/mm per kN/um.
N_PER_MM_PER_KN_PER_UM = 1e6


def rod_wrench(n, force) -> np.ndarray:
    """Pure force ``force * n`` along the rod through P: ``W = (f n, 0)``, shape ``(..., 6)``."""
    n = np.asarray(n, dtype=float)
    f = np.asarray(force, dtype=float)[..., None]
    fn = f * n
    return np.concatenate([fn, np.zeros_like(fn)], axis=-1)


def leg_forces(J, wrench) -> np.ndarray:
    """Leg forces ``F = J^{-T} W`` (paper Eq. 20), shape ``(..., 6)``.

    Parameters
    ----------
    J : array_like, shape (..., 6, 6)
    wrench : array_like, shape (..., 6), broadcastable against ``J``'s batch
    """
    J = np.asarray(J, dtype=float)
    W = np.asarray(wrench, dtype=float)
    shape = np.broadcast_shapes(J.shape[:-2], W.shape[:-1])
    Jt = np.broadcast_to(np.swapaxes(J, -1, -2), shape + (6, 6))
    W = np.broadcast_to(W, shape + (6,))
    return np.linalg.solve(Jt, W[..., None])[..., 0]


def wrench_from_leg_forces(J, forces) -> np.ndarray:
    """``W = J^T F`` (paper Eq. 11), shape ``(..., 6)``."""
    return np.einsum("...ji,...j->...i", np.asarray(J, dtype=float), np.asarray(forces, dtype=float))


def _per_leg(mech: Mechanism, values: np.ndarray, legs: np.ndarray) -> np.ndarray:
    """A per-design array ``D`` shaped to broadcast against leg quantities ``D + P + (6,)``."""
    pose_ndim = legs.ndim - 1 - len(mech.batch_shape)
    if pose_ndim < 0:
        raise ValueError(
            f"leg arrays must have shape (D + P + (6,)) with D = {mech.batch_shape}, got shape {legs.shape}"
        )
    return expand(np.asarray(values), mech, pose_ndim)[..., None]


def leg_stiffnesses(mech: Mechanism, lengths) -> np.ndarray:
    """Axial leg stiffnesses in N/mm, shape ``(..., 6)``, under the rig's leg model (SPEC §11.3):
    ``k_i = EA / l_i`` (``"rigidity"``) or barrel, rod, oil column and joints in series
    (``"hydraulic"``, :func:`hexaload.model.legs.hydraulic_stiffnesses`).

    ``lengths`` has shape ``D + P + (6,)``; each design uses its own parameters.
    """
    lengths = np.asarray(lengths, dtype=float)
    if mech.leg_model == "hydraulic":
        return hydraulic_stiffnesses(mech, lengths)
    return _per_leg(mech, mech.leg_rigidity, lengths) / lengths


def stiffness_matrix(J, k) -> np.ndarray:
    """Cartesian stiffness ``K = J^T diag(k) J`` (world frame), shape ``(..., 6, 6)``."""
    J = np.asarray(J, dtype=float)
    k = np.asarray(k, dtype=float)
    return np.swapaxes(J, -1, -2) @ (k[..., :, None] * J)


def local_stiffness_matrix(K, R) -> np.ndarray:
    """``K_local = diag(R^T, R^T) K diag(R, R)`` (platform axes), shape ``(..., 6, 6)``."""
    K = np.asarray(K, dtype=float)
    R = np.asarray(R, dtype=float)
    shape = np.broadcast_shapes(K.shape[:-2], R.shape[:-2])
    H = np.zeros(shape + (6, 6))
    H[..., :3, :3] = R
    H[..., 3:, 3:] = R
    return np.swapaxes(H, -1, -2) @ K @ H


def stiffness_index(mech: Mechanism, p, R) -> np.ndarray:
    """Local stiffness index LSI = ``K_local[3, 3]`` = ``sum_i k_i (s_i . n)^2`` in kN/um (``k_i``
    of the rig's leg model: :func:`leg_stiffnesses`).

    Shape ``(...)``; ``n`` is the platform axis ``R[..., :, 2]``.
    """
    v = leg_vectors(mech, p, R)
    length = np.linalg.norm(v, axis=-1)
    n = np.asarray(R, dtype=float)[..., None, :, 2]
    c = np.sum(v * n, axis=-1) / length
    return np.sum(leg_stiffnesses(mech, length) * c * c, axis=-1) / N_PER_MM_PER_KN_PER_UM


def load_index(mech: Mechanism, p, R) -> np.ndarray:
    """Local load-carrying index LLI = ``f / max_i |F_i|`` for ``W = f (n, 0)``, shape ``(...)``.

    The index does not depend on ``f`` (statics are linear); it is dimensionless.
    """
    J = jacobian(mech, p, R)
    R = np.asarray(R, dtype=float)
    pd = _pose_ndim(mech, np.asarray(p, dtype=float))
    f = expand(np.asarray(mech.test_force), mech, pd)
    F = leg_forces(J, rod_wrench(R[..., :, 2], f))
    return f / np.max(np.abs(F), axis=-1)


def leg_weights(mech: Mechanism, p, R) -> np.ndarray:
    """Each leg's weight as the force it applies to the platform at ``A_i`` (SPEC §11.2), N.

    By virtual work on a leg of barrel (mass ``m_b``, centre ``barrel_com`` from ``B_i``) and
    rod (``m_r``, ``rod_com`` back from ``A_i``) on frictionless joints:
    ``G_i = m_r g + ((m_b barrel_com - m_r rod_com) / l_i) (g - (g . s_i) s_i)``
    (g in m/s², masses in kg). Shape ``(..., 6, 3)``.
    """
    p = np.asarray(p, dtype=float)
    pd = _pose_ndim(mech, p)
    v = leg_vectors(mech, p, R)
    length = np.linalg.norm(v, axis=-1)
    s = v / length[..., None]
    g = expand(mech.gravity, mech, pd)[..., None, :]
    per_leg = lambda a: expand(np.asarray(a), mech, pd)[..., None]  # noqa: E731
    mb, cb, mr, cr = (per_leg(a) for a in (mech.barrel_mass, mech.barrel_com, mech.rod_mass, mech.rod_com))
    coef = (mb * cb - mr * cr) / length
    gs = np.sum(g * s, axis=-1)
    return mr[..., None] * g + coef[..., None] * (g - gs[..., None] * s)


def gravity_wrench(mech: Mechanism, p, R) -> np.ndarray:
    """The weight of the moving mass and of the legs on the platform, about P (SPEC §11.2).

    ``W_g = (m g + sum_i G_i, (R c_m) x m g + sum_i (R a_i) x G_i)`` with the leg weights
    ``G_i`` of :func:`leg_weights`; forces in N, moments in N mm. Shape ``(..., 6)``; zero when
    every mass is 0.
    """
    p = np.asarray(p, dtype=float)
    R = np.asarray(R, dtype=float)
    pd = _pose_ndim(mech, p)
    G = leg_weights(mech, p, R)
    g = expand(mech.gravity, mech, pd)
    m = expand(np.asarray(mech.moving_mass), mech, pd)[..., None]
    rc = np.einsum("...ij,...j->...i", R, expand(mech.moving_com, mech, pd))
    ra = world_platform_joints(mech, p, R)
    force = m * g + np.sum(G, axis=-2)
    moment = np.cross(rc, m * g) + np.sum(np.cross(ra, G), axis=-2)
    return np.concatenate([force, moment], axis=-1)


def static_leg_forces(mech: Mechanism, p, R, force) -> np.ndarray:
    """Leg forces holding the platform at ``(p, R)`` against a test force and gravity (SPEC §11.2).

    Solves ``J^T F = force (n, 0) - W_g``: ``force > 0`` pushes the specimen along the platform
    axis ``n`` (``test_force_sense = "push"``), ``force < 0`` pulls it. ``F_i > 0`` pushes the
    platform (the actuator in compression).

    Parameters
    ----------
    mech : Mechanism
    p, R : array_like, shapes (D + P + (3,)), (D + P + (3, 3))
    force : array_like
        Signed test force along n, N, broadcastable to ``D + P``.

    Returns
    -------
    ndarray, shape (D + P + (6,))
        N.
    """
    R = np.asarray(R, dtype=float)
    W = rod_wrench(R[..., :, 2], force) - gravity_wrench(mech, p, R)
    return leg_forces(jacobian(mech, p, R), W)

def axial_compliance(mech: Mechanism, p, R) -> np.ndarray:
    """Compliance along n at the specimen joint Q, mm/N, shape ``D + P`` (SPEC §11.3):
    ``(n, 0)^T K^-1 (n, 0)`` with ``K = J^T diag(k) J`` of the rig's leg model (the platform free
    to turn; a force along n at Q has no moment about P), plus the loading rod and the load cell
    in series (:func:`hexaload.model.legs.series_compliance`).

    This solves with K; the compiled kernel uses the equal form ``sum_i F_i^2 / k_i`` with the
    unit leg forces ``F = J^-T (n, 0)`` (the strain energy of a unit force).
    """
    p = np.asarray(p, dtype=float)
    R = np.asarray(R, dtype=float)
    pd = _pose_ndim(mech, p)
    J = jacobian(mech, p, R)
    k = leg_stiffnesses(mech, np.linalg.norm(leg_vectors(mech, p, R), axis=-1))
    K = stiffness_matrix(J, k)
    n = R[..., :, 2]
    w = np.concatenate([n, np.zeros_like(n)], axis=-1)
    cn = np.sum(w * np.linalg.solve(K, w[..., None])[..., 0], axis=-1)
    return cn + expand(np.asarray(series_compliance(mech)), mech, pd)


def axial_stiffness(mech: Mechanism, p, R) -> np.ndarray:
    """The stiffness the specimen sees along n at Q, kN/um, shape ``D + P`` (SPEC §11.3); never
    above LSI (``K^-1`` lets the platform turn)."""
    return 1.0 / axial_compliance(mech, p, R) / N_PER_MM_PER_KN_PER_UM


def buckling_margins(mech: Mechanism, p, R, force) -> np.ndarray:
    """``P_cr,i / F_i`` of each compressed leg (``F_i > 0``, with gravity) under the signed test
    force ``force`` (see :func:`~hexaload.model.statics.static_leg_forces`), shape
    ``D + P + (6,)``; inf for a leg in tension, NaN where the leg sizes are not set."""
    F = static_leg_forces(mech, p, R, force)
    pcr = critical_loads(mech, np.linalg.norm(leg_vectors(mech, p, R), axis=-1))
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(F > 0, pcr / F, np.where(np.isnan(pcr), np.nan, np.inf))
