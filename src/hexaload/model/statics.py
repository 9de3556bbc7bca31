"""Statics and stiffness (SPEC §3 and §5), batched.

Wrenches are ``W = (force, moment about P)`` in world axes, shape ``(..., 6)``; leg forces
``F`` (tension positive) satisfy ``W = J^T F``.
"""

from __future__ import annotations

import numpy as np

from hexaload.model.geometry import Mechanism
from hexaload.model.kinematics import _pose_ndim, expand, jacobian, leg_vectors

__all__ = [
    "leg_forces",
    "leg_stiffnesses",
    "load_index",
    "local_stiffness_matrix",
    "rod_wrench",
    "stiffness_index",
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
    """Axial leg stiffnesses ``k_i = EA / l_i`` in N/mm, shape ``(..., 6)``.

    ``lengths`` has shape ``D + P + (6,)``; each design uses its own ``EA``.
    """
    lengths = np.asarray(lengths, dtype=float)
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
    """Local stiffness index LSI = ``K_local[3, 3]`` = ``sum_i k_i (s_i . n)^2`` in kN/um.

    Shape ``(...)``; ``n`` is the platform axis ``R[..., :, 2]``.
    """
    v = leg_vectors(mech, p, R)
    length = np.linalg.norm(v, axis=-1)
    n = np.asarray(R, dtype=float)[..., None, :, 2]
    c = np.sum(v * n, axis=-1) / length
    return np.sum(_per_leg(mech, mech.leg_rigidity, length) / length * c * c, axis=-1) / N_PER_MM_PER_KN_PER_UM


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
