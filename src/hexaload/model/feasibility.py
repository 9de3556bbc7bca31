"""Pose feasibility (SPEC §4 and §11.1): each constraint reported separately, batched.

A pose is feasible when every leg lies within ``[l_min, l_max]``, every leg makes at most
``u_joint_max`` with the base normal ``e_z`` and at most ``s_joint_max`` with the platform
normal ``n``, no two bodies come closer than ``leg_clearance`` (only when a diameter of the
legs or the loading rod is set: SPEC §11.1), and the normalised Jacobian
``J diag(1, 1, 1, 1/r, 1/r, 1/r)`` has ``sigma_min / sigma_max >= min_inverse_condition``. A
comparison with NaN (no home pose, for instance) counts as a violation.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from hexaload.model.bodies import clearances
from hexaload.model.geometry import Mechanism
from hexaload.model.kinematics import _pose_ndim, expand, jacobian, leg_vectors

__all__ = [
    "CONSTRAINTS",
    "Feasibility",
    "check_poses",
    "first_violation",
    "inverse_condition",
    "normalised_jacobian",
]

#: Names of the constraints, in the order used for codes (0 = the first), plus "none".
CONSTRAINTS: tuple[str, ...] = ("leg_too_short", "leg_too_long", "u_joint", "s_joint", "leg_interference", "singular")

#: Relative tolerance on the leg-length limits, so that a leg exactly at a limit (home pose with
#: ``home_fraction`` 0 or 1) is not rejected by rounding.
LENGTH_RTOL = 1e-12


class Feasibility(NamedTuple):
    """Per-constraint violations of poses of shape ``(...)``.

    Per-leg fields have shape ``(..., 6)``, per-pair fields ``(..., 72)`` (the pairs of
    :data:`hexaload.model.bodies.PAIRS`); ``singular`` and ``inverse_condition`` ``(...)``.
    """

    leg_too_short: np.ndarray
    leg_too_long: np.ndarray
    u_joint: np.ndarray
    s_joint: np.ndarray
    leg_interference: np.ndarray
    singular: np.ndarray
    inverse_condition: np.ndarray
    clearance: np.ndarray

    @property
    def violations(self) -> np.ndarray:
        """Boolean array ``(..., 6)``: pose violates constraint ``CONSTRAINTS[j]``."""
        return np.stack(
            [
                self.leg_too_short.any(axis=-1),
                self.leg_too_long.any(axis=-1),
                self.u_joint.any(axis=-1),
                self.s_joint.any(axis=-1),
                self.leg_interference.any(axis=-1),
                self.singular,
            ],
            axis=-1,
        )

    @property
    def feasible(self) -> np.ndarray:
        """Pose satisfies every constraint, shape ``(...)``."""
        return ~self.violations.any(axis=-1)


def normalised_jacobian(mech: Mechanism, J, pose_ndim: int) -> np.ndarray:
    """``J diag(1, 1, 1, 1/r, 1/r, 1/r)`` (SPEC §3), shape ``(..., 6, 6)``."""
    r = expand(mech.platform_radius, mech, pose_ndim)[..., None, None]
    Jn = np.array(J, dtype=float)
    Jn[..., 3:] = Jn[..., 3:] / r
    return Jn


def inverse_condition(Jn) -> np.ndarray:
    """``sigma_min / sigma_max`` of matrices ``(..., 6, 6)`` (0 for non-finite input)."""
    Jn = np.asarray(Jn, dtype=float)
    finite = np.isfinite(Jn).all(axis=(-1, -2))
    sv = np.linalg.svd(np.where(finite[..., None, None], Jn, 0.0), compute_uv=False)
    with np.errstate(invalid="ignore", divide="ignore"):
        ratio = sv[..., -1] / sv[..., 0]
    return np.where(finite & (sv[..., 0] > 0), ratio, 0.0)


def check_poses(mech: Mechanism, p, R, *, clearances_always: bool = False) -> Feasibility:
    """Check the constraints of SPEC §4 and §11.1 at poses ``(p, R)``.

    Parameters
    ----------
    mech : Mechanism
        Batch shape ``D``.
    p, R : array_like, shapes (D + P + (3,)), (D + P + (3, 3))
    clearances_always : bool
        Compute the 72 pair clearances also when no design of the batch has a body (they are
        then the axes' distances, not a condition, and NaN unless asked for: they cost most of
        this function's time).

    Returns
    -------
    Feasibility
        ``clearance`` holds the 72 pair clearances (mm); ``leg_interference`` marks those below
        ``leg_clearance`` where the mechanism has a body (all False otherwise).
    """
    p = np.asarray(p, dtype=float)
    R = np.asarray(R, dtype=float)
    pd = _pose_ndim(mech, p)
    v = leg_vectors(mech, p, R)
    length = np.linalg.norm(v, axis=-1)
    lmin = expand(mech.l_min, mech, pd)[..., None]
    lmax = expand(mech.l_max, mech, pd)[..., None]
    with np.errstate(invalid="ignore"):
        too_short = ~(length >= lmin * (1 - LENGTH_RTOL))
        too_long = ~(length <= lmax * (1 + LENGTH_RTOL))
        cos_u = v[..., 2] / length
        cos_s = np.sum(v * R[..., None, :, 2], axis=-1) / length
        u_bad = ~(cos_u >= expand(mech.cos_u_max, mech, pd)[..., None])
        s_bad = ~(cos_s >= expand(mech.cos_s_max, mech, pd)[..., None])
    Jn = normalised_jacobian(mech, jacobian(mech, p, R), pd)
    ratio = inverse_condition(Jn)
    singular = ~(ratio >= expand(mech.min_inverse_condition, mech, pd))
    if clearances_always or np.any(mech.has_body):
        clear = clearances(mech, p, R)
    else:
        clear = np.full(length.shape[:-1] + (72,), np.nan)
    body = expand(np.asarray(mech.has_body), mech, pd)[..., None]
    with np.errstate(invalid="ignore"):
        touching = body & ~(clear >= expand(mech.leg_clearance, mech, pd)[..., None])
    return Feasibility(too_short, too_long, u_bad, s_bad, touching, singular, ratio, clear)


def first_violation(violations) -> np.ndarray:
    """Index into :data:`CONSTRAINTS` of the first violated constraint, -1 when none.

    ``violations`` is a boolean array ``(..., 6)`` such as :attr:`Feasibility.violations`.
    """
    v = np.asarray(violations, dtype=bool)
    return np.where(v.any(axis=-1), np.argmax(v, axis=-1), -1)
