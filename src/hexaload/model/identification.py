"""Kinematic calibration of a built rig (SPEC §12): measurement equation, identification
Jacobian, least-squares fit of the 42 parameters, observability and measurement-pose planning.

Measurement model. At measurement pose ``j`` an external instrument (a laser tracker) gives the
platform pose ``(p_j, R_j)`` in the base frame and the controller gives its six leg readings
``r_ij``; with the base joints ``B_i`` (base frame), the platform joints ``A_i`` (platform frame)
and the leg offsets ``o_i``::

    r_ij + o_i = |R_j A_i + p_j - B_i|                                  (SPEC §12)

The 42 parameters are packed as ``theta = (B_1..B_6 (18), A_1..A_6 (18), o_1..o_6 (6))``, mm,
names :data:`PARAMETER_NAMES` (``B1_x`` ... ``A6_z``, ``o1`` ... ``o6``). Each leg's equations
involve only its own seven parameters ``(B_i, A_i, o_i)``, so the identification Jacobian is
block diagonal: six blocks of ``N x 7`` (:func:`leg_rows`), whose row for pose ``j`` is
``d r_ij / d (B_i, A_i, o_i) = (-u_ij, R_j^T u_ij, -1)`` with ``u_ij`` the unit leg vector. Its
singular values are the union of the blocks' singular values; a leg needs at least 7 poses.

What is identifiable. The poses are data, expressed in the base frame the tracker is
registered to and for the platform frame of the tracker's target: the fit has no gauge freedom
left, and for a general pose set all 42 parameters are identifiable. What the fit cannot see:

* the registration itself: moving the base frame rigidly together with the tracker's frame
  (all ``B_i`` and all measured poses by one rigid motion), or the platform frame together with
  the target (all ``A_i``), leaves every residual unchanged, so a misregistered tracker is not
  detected; the identified joints are exact *in the tracker's frames*, which is what the
  set-points need when the commanded poses are given in those frames;
* directions a degenerate pose set leaves unobservable: with the leg direction fixed (every
  pose a translation along one line, or all poses at home) a shift of ``B_i`` along the leg
  and the same change of ``o_i`` cancel; with no rotation (pure translations) ``A_i`` and
  ``B_i`` shifted together cancel. :func:`identify` finds such directions as singular values
  of the scaled Jacobian below ``rank_rtol`` of the largest, keeps the parameters at their
  nominal values along them (the fit runs in the observable subspace, a minimum-norm
  correction) and reports them; a parameter with a component in one is marked not identifiable
  (standard deviation NaN).

Observability index (Sun & Hollerbach, ICRA 2008: O1..O5 of the singular values
``sigma_1 >= ... >= sigma_L`` of the scaled Jacobian, ``L = 42`` parameters, ``m`` rows):
``O1 = (prod sigma)^(1/L) / sqrt(m)``, ``O2 = sigma_L / sigma_1``, ``O3 = sigma_L``,
``O4 = sigma_L^2 / sigma_1``, ``O5 = 1 / sum(1 / sigma)``. The Jacobian is column-scaled by the
expected parameter deviation (Hollerbach & Wampler 1996; ``parameter_scale``, 1 mm for every
parameter by default, so that its singular values read mm of leg reading per mm of parameter
error) and row-scaled by the inverse measurement standard deviation when a noise model is
given. :func:`plan_poses` maximises **O3** (the smallest singular value, E-optimality): the
parameter direction worst determined by the poses is determined as well as possible.

Everything here is pure numpy on arrays (SPEC units: mm, rad inside; the pose planner reads
degrees at its boundary); files and reports are in :mod:`hexaload.studies.rig_calibration`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hexaload.model.feasibility import check_poses
from hexaload.model.geometry import Mechanism
from hexaload.model.kinematics import leg_lengths
from hexaload.model.rotations import rotation_from_axis_angle
from hexaload.validation import ParameterError, check_int, check_real, check_size

__all__ = [
    "LEG_PARAMETERS",
    "MAX_CALIBRATION_POSES",
    "MAX_CANDIDATES",
    "MIN_POSES",
    "N_PARAMETERS",
    "OBSERVABILITY_INDICES",
    "PARAMETER_NAMES",
    "Identification",
    "Observability",
    "PosePlan",
    "candidate_poses",
    "identification_jacobian",
    "identify",
    "leg_readings",
    "leg_rows",
    "measurement_sigma",
    "model_readings",
    "observability",
    "pack_parameters",
    "parameter_scale_vector",
    "plan_poses",
    "quaternion_from_rotation",
    "rig_parameters",
    "rotation_from_quaternion",
    "select_poses",
    "unpack_parameters",
]

N_PARAMETERS = 42
#: Each leg has seven parameters and each pose gives one equation per leg.
MIN_POSES = 7
#: Largest pose set of a plan or a fit (size limit of ``n`` and of a measurement file).
MAX_CALIBRATION_POSES = 10_000
#: Largest candidate set of :func:`plan_poses`.
MAX_CANDIDATES = 200_000

PARAMETER_NAMES: tuple[str, ...] = (
    tuple(f"B{i}_{a}" for i in range(1, 7) for a in "xyz")
    + tuple(f"A{i}_{a}" for i in range(1, 7) for a in "xyz")
    + tuple(f"o{i}" for i in range(1, 7))
)
#: Indices into ``theta`` of each leg's parameters ``(B_i x y z, A_i x y z, o_i)``, shape (6, 7).
LEG_PARAMETERS: np.ndarray = np.array([[3 * i, 3 * i + 1, 3 * i + 2, 18 + 3 * i, 19 + 3 * i, 20 + 3 * i, 36 + i] for i in range(6)])
LEG_PARAMETERS.setflags(write=False)
OBSERVABILITY_INDICES = ("O1", "O2", "O3", "O4", "O5")


# ---------------------------------------------------------------------------------------------
# quaternions, parameter vectors
# ---------------------------------------------------------------------------------------------


def rotation_from_quaternion(q) -> np.ndarray:
    """Rotation matrices of quaternions ``(qw, qx, qy, qz)``, shape ``(..., 4)`` -> ``(..., 3, 3)``.

    The quaternion is normalised first (it must not be zero).
    """
    q = np.asarray(q, dtype=float)
    if q.shape[-1:] != (4,):
        raise ValueError(f"quaternions must have shape (..., 4) (qw, qx, qy, qz), got {q.shape}")
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    w, x, y, z = (q[..., k] for k in range(4))
    R = np.empty(q.shape[:-1] + (3, 3))
    R[..., 0, 0] = 1 - 2 * (y * y + z * z)
    R[..., 0, 1] = 2 * (x * y - w * z)
    R[..., 0, 2] = 2 * (x * z + w * y)
    R[..., 1, 0] = 2 * (x * y + w * z)
    R[..., 1, 1] = 1 - 2 * (x * x + z * z)
    R[..., 1, 2] = 2 * (y * z - w * x)
    R[..., 2, 0] = 2 * (x * z - w * y)
    R[..., 2, 1] = 2 * (y * z + w * x)
    R[..., 2, 2] = 1 - 2 * (x * x + y * y)
    return R


def quaternion_from_rotation(R) -> np.ndarray:
    """Unit quaternions ``(qw, qx, qy, qz)`` with ``qw >= 0`` of rotations ``(..., 3, 3)``.

    Shepperd's method (the largest of the four squared components first), accurate for every
    rotation.
    """
    R = np.asarray(R, dtype=float)
    t = np.stack(
        [
            1 + R[..., 0, 0] + R[..., 1, 1] + R[..., 2, 2],
            1 + R[..., 0, 0] - R[..., 1, 1] - R[..., 2, 2],
            1 - R[..., 0, 0] + R[..., 1, 1] - R[..., 2, 2],
            1 - R[..., 0, 0] - R[..., 1, 1] + R[..., 2, 2],
        ],
        axis=-1,
    )
    k = np.argmax(t, axis=-1)
    s = 2.0 * np.sqrt(np.maximum(np.take_along_axis(t, k[..., None], axis=-1)[..., 0], 1e-300))
    d21, d02, d10 = R[..., 2, 1] - R[..., 1, 2], R[..., 0, 2] - R[..., 2, 0], R[..., 1, 0] - R[..., 0, 1]
    s21, s02, s10 = R[..., 2, 1] + R[..., 1, 2], R[..., 0, 2] + R[..., 2, 0], R[..., 1, 0] + R[..., 0, 1]
    q = np.select(
        [k[..., None] == 0, k[..., None] == 1, k[..., None] == 2],
        [
            np.stack([s / 4, d21 / s, d02 / s, d10 / s], axis=-1),
            np.stack([d21 / s, s / 4, s10 / s, s02 / s], axis=-1),
            np.stack([d02 / s, s10 / s, s / 4, s21 / s], axis=-1),
        ],
        np.stack([d10 / s, s02 / s, s21 / s, s / 4], axis=-1),
    )
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    return np.where(q[..., :1] < 0, -q, q)


def pack_parameters(base, platform, offsets) -> np.ndarray:
    """``theta`` (..., 42) from ``base`` (..., 6, 3), ``platform`` (..., 6, 3), ``offsets`` (..., 6), mm."""
    b, a, o = (np.asarray(v, dtype=float) for v in (base, platform, offsets))
    shape = np.broadcast_shapes(b.shape[:-2], a.shape[:-2], o.shape[:-1])
    b, a, o = np.broadcast_to(b, shape + (6, 3)), np.broadcast_to(a, shape + (6, 3)), np.broadcast_to(o, shape + (6,))
    return np.concatenate([b.reshape(shape + (18,)), a.reshape(shape + (18,)), o], axis=-1)


def unpack_parameters(theta) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(base (..., 6, 3), platform (..., 6, 3), offsets (..., 6))`` of ``theta`` (..., 42)."""
    t = np.asarray(theta, dtype=float)
    if t.shape[-1:] != (N_PARAMETERS,):
        raise ValueError(f"theta must have shape (..., {N_PARAMETERS}), got {t.shape}")
    lead = t.shape[:-1]
    return t[..., :18].reshape(lead + (6, 3)), t[..., 18:36].reshape(lead + (6, 3)), t[..., 36:]


def rig_parameters(mech: Mechanism) -> np.ndarray:
    """``theta`` (42,) of a single-design mechanism: its joints and its rig's leg offsets."""
    if mech.batch_shape != ():
        raise ValueError(f"mech must be a single design (batch shape ()), got batch shape {mech.batch_shape}")
    return pack_parameters(mech.base_joints, mech.platform_joints, np.asarray(mech.rig.leg_offsets, dtype=float))


def leg_readings(mech: Mechanism, p, R) -> np.ndarray:
    """The controller's leg readings (set-points) of poses: ``|l_i| - o_i``, shape ``(..., 6)``, mm.

    ``o_i`` are the rig's ``leg_offsets`` (SPEC §12; zero for a rig that gives none, so the
    readings are then the leg lengths).
    """
    return leg_lengths(mech, p, R) - np.asarray(mech.rig.leg_offsets, dtype=float)


def parameter_scale_vector(parameter_scale=(1.0, 1.0)) -> np.ndarray:
    """Column scales (42,), mm: ``parameter_scale = (joints, offsets)`` expected deviations."""
    try:
        js, os_ = (float(v) for v in parameter_scale)
    except (TypeError, ValueError):
        raise ParameterError("parameter_scale", f"parameter_scale must be two numbers (joints, offsets) in mm, got {parameter_scale!r}") from None
    for name, v in (("parameter_scale[0]", js), ("parameter_scale[1]", os_)):
        check_real(v, name, 0.0, 1e4, closed="right", unit="mm")
    return np.concatenate([np.full(36, js), np.full(6, os_)])


# ---------------------------------------------------------------------------------------------
# measurement equation and its Jacobian
# ---------------------------------------------------------------------------------------------


def _leg_vectors(theta, p, R) -> np.ndarray:
    """``R_j A_i + p_j - B_i``, shape (..., N, 6, 3), for one ``theta`` (42,) and poses (..., N)."""
    B, A, _ = unpack_parameters(theta)
    p = np.asarray(p, dtype=float)
    R = np.asarray(R, dtype=float)
    return np.einsum("...ab,ib->...ia", R, A) + p[..., None, :] - B


def model_readings(theta, p, R) -> np.ndarray:
    """Leg readings the model ``theta`` (42,) predicts at poses ``p`` (..., 3), ``R`` (..., 3, 3):
    ``|R A_i + p - B_i| - o_i``, shape (..., 6), mm."""
    o = unpack_parameters(theta)[2]
    return np.linalg.norm(_leg_vectors(theta, p, R), axis=-1) - o


def leg_rows(theta, p, R) -> np.ndarray:
    """Per-leg rows of the identification Jacobian, shape ``(..., 6, 7)``.

    Row ``(j, i)`` is ``d r_ij / d (B_i x y z, A_i x y z, o_i) = (-u, R_j^T u, -1)`` with ``u`` the
    unit vector of leg ``i`` at pose ``j`` (``theta`` (42,), poses ``p`` (..., 3), ``R`` (..., 3, 3)).
    """
    v = _leg_vectors(theta, p, R)
    u = v / np.linalg.norm(v, axis=-1, keepdims=True)
    ua = np.einsum("...ba,...ib->...ia", np.asarray(R, dtype=float), u)  # R^T u
    return np.concatenate([-u, ua, -np.ones(u.shape[:-1] + (1,))], axis=-1)


def identification_jacobian(theta, p, R) -> np.ndarray:
    """The dense identification Jacobian ``d r / d theta``, shape ``(..., 6 N, 42)``.

    Rows are pose-major (row ``6 j + i`` is leg ``i`` at pose ``j``, poses ``p`` (..., N, 3)),
    columns follow :data:`PARAMETER_NAMES`; block diagonal in the legs (see :func:`leg_rows`).
    """
    rows = leg_rows(theta, p, R)  # (..., N, 6, 7)
    lead = rows.shape[:-3]
    N = rows.shape[-3]
    J = np.zeros(lead + (N, 6, N_PARAMETERS))
    for i in range(6):
        J[..., i, LEG_PARAMETERS[i]] = rows[..., i, :]
    return J.reshape(lead + (6 * N, N_PARAMETERS))


def measurement_sigma(theta, p, R, *, tracker_sigma_mm: float = 0.0, tracker_sigma_deg: float = 0.0,
                      encoder_sigma_mm: float = 0.0) -> np.ndarray:
    """Standard deviation of each equation's residual, shape (..., 6), mm.

    An isotropic tracker error (position ``tracker_sigma_mm`` per axis, orientation
    ``tracker_sigma_deg`` per axis of a small rotation in the base frame) and an encoder error
    ``encoder_sigma_mm`` give, to first order,
    ``sigma_ij^2 = encoder^2 + tracker_mm^2 + tracker_rad^2 |(R_j A_i) x u_ij|^2``.
    """
    s_p = check_real(tracker_sigma_mm, "tracker_sigma_mm", 0.0, 100.0, unit="mm")
    s_t = math.radians(check_real(tracker_sigma_deg, "tracker_sigma_deg", 0.0, 10.0, unit="deg"))
    s_e = check_real(encoder_sigma_mm, "encoder_sigma_mm", 0.0, 100.0, unit="mm")
    _, A, _ = unpack_parameters(theta)
    v = _leg_vectors(theta, p, R)
    u = v / np.linalg.norm(v, axis=-1, keepdims=True)
    ra = np.einsum("...ab,ib->...ia", np.asarray(R, dtype=float), A)
    lever = np.linalg.norm(np.cross(ra, u), axis=-1)
    return np.sqrt(s_e**2 + s_p**2 + (s_t * lever) ** 2)


# ---------------------------------------------------------------------------------------------
# observability
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Observability:
    """Singular-value analysis of the scaled identification Jacobian.

    Attributes
    ----------
    singular_values : ndarray, shape (42,)
        All singular values, largest first (the union of the six legs' blocks).
    leg_singular_values : ndarray, shape (6, 7)
        Each leg's block, largest first.
    leg_vectors : ndarray, shape (6, 7, 7)
        Right singular vectors of each block (row ``k`` of ``leg_vectors[i]`` belongs to
        ``leg_singular_values[i, k]``), in the scaled coordinates of the leg's parameters.
    rank_rtol : float
        Singular values ``<= rank_rtol * sigma_max`` count as zero.
    rows : int
        Rows of the Jacobian (6 N).
    """

    singular_values: np.ndarray
    leg_singular_values: np.ndarray
    leg_vectors: np.ndarray
    rank_rtol: float
    rows: int

    @property
    def sigma_max(self) -> float:
        return float(self.singular_values[0])

    @property
    def sigma_min(self) -> float:
        return float(self.singular_values[-1])

    @property
    def observable(self) -> np.ndarray:
        """Boolean (6, 7): the leg's singular direction ``k`` is observable."""
        return self.leg_singular_values > self.rank_rtol * self.sigma_max

    @property
    def rank(self) -> int:
        return int(self.observable.sum())

    @property
    def condition(self) -> float:
        """``sigma_max / sigma_min`` over the 42 parameters (inf when one is unobservable)."""
        return math.inf if self.rank < N_PARAMETERS else self.sigma_max / self.sigma_min

    @property
    def observable_condition(self) -> float:
        """``sigma_max / sigma_min`` over the observable directions only."""
        sv = self.leg_singular_values[self.observable]
        return float(sv.max() / sv.min()) if sv.size else math.inf

    def indices(self) -> dict[str, float]:
        """O1..O5 of Sun & Hollerbach (module docstring); 0 for a rank-deficient Jacobian."""
        s = self.singular_values
        if self.rank < N_PARAMETERS or s[-1] <= 0:
            return {"O1": 0.0, "O2": 0.0, "O3": 0.0, "O4": 0.0, "O5": 0.0}
        L = s.size
        return {
            "O1": float(np.exp(np.mean(np.log(s))) / math.sqrt(self.rows)) if L else 0.0,
            "O2": float(s[-1] / s[0]),
            "O3": float(s[-1]),
            "O4": float(s[-1] ** 2 / s[0]),
            "O5": float(1.0 / np.sum(1.0 / s)),
        }

    def null_directions(self) -> list[np.ndarray]:
        """Unobservable directions, each a unit vector (42,) in the scaled parameter coordinates."""
        out = []
        for i, k in zip(*np.nonzero(~self.observable), strict=True):
            v = np.zeros(N_PARAMETERS)
            v[LEG_PARAMETERS[i]] = self.leg_vectors[i, k]
            out.append(v)
        return out

    def weakest_direction(self) -> np.ndarray:
        """The observable direction of the smallest singular value (42,), scaled coordinates."""
        sv = np.where(self.observable, self.leg_singular_values, np.inf)
        i, k = np.unravel_index(int(np.argmin(sv)), sv.shape)
        v = np.zeros(N_PARAMETERS)
        v[LEG_PARAMETERS[i]] = self.leg_vectors[i, k]
        return v

    def identifiable(self, tol: float = 1e-6) -> np.ndarray:
        """Boolean (42,): the parameter has no component (above ``tol``) in an unobservable direction."""
        out = np.ones(N_PARAMETERS, dtype=bool)
        for i in range(6):
            null = self.leg_vectors[i][~self.observable[i]]  # (k, 7)
            if null.size:
                out[LEG_PARAMETERS[i]] = np.linalg.norm(null, axis=0) <= tol
        return out


def _scaled_blocks(rows, scale, weights) -> np.ndarray:
    """Leg blocks (6, N, 7) of ``W^(1/2) J diag(scale)``."""
    rows = np.asarray(rows, dtype=float)
    s = np.broadcast_to(np.asarray(scale, dtype=float), (N_PARAMETERS,))[LEG_PARAMETERS]  # (6, 7)
    blocks = np.moveaxis(rows, -2, 0) * s[:, None, :]  # (6, N, 7)
    if weights is not None:
        w = np.broadcast_to(np.asarray(weights, dtype=float), rows.shape[:-1])  # (N, 6)
        blocks = blocks * w.T[:, :, None]
    return blocks


def observability(rows, *, scale=None, weights=None, rank_rtol: float = 1e-9) -> Observability:
    """Observability of a pose set from its per-leg rows (:func:`leg_rows`, shape (N, 6, 7)).

    Parameters
    ----------
    rows : array_like, shape (N, 6, 7)
    scale : array_like, shape (42,), optional
        Column scales (expected parameter deviations, mm; :func:`parameter_scale_vector`);
        default 1 mm each.
    weights : array_like, shape (N, 6), optional
        Row weights, 1 / (measurement standard deviation); default 1.
    rank_rtol : float
        Relative threshold of a zero singular value.
    """
    rows = np.asarray(rows, dtype=float)
    if rows.ndim != 3 or rows.shape[1:] != (6, 7):
        raise ValueError(f"rows must have shape (N, 6, 7), got {rows.shape}")
    scale = np.ones(N_PARAMETERS) if scale is None else scale
    blocks = _scaled_blocks(rows, scale, weights)
    N = rows.shape[0]
    if N >= 7:
        _, s, vt = np.linalg.svd(blocks, full_matrices=False)
    else:  # fewer rows than columns: pad with zero rows (their singular values are 0)
        pad = np.concatenate([blocks, np.zeros((6, 7 - N, 7))], axis=1)
        _, s, vt = np.linalg.svd(pad, full_matrices=False)
    return Observability(
        singular_values=np.sort(s.ravel())[::-1].copy(),
        leg_singular_values=s,
        leg_vectors=vt,
        rank_rtol=float(rank_rtol),
        rows=6 * N,
    )


# ---------------------------------------------------------------------------------------------
# the fit
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Identification:
    """Result of :func:`identify` (mm throughout).

    Attributes
    ----------
    theta : ndarray, shape (42,)
        Identified parameters.
    theta0 : ndarray, shape (42,)
        The nominal start.
    std : ndarray, shape (42,)
        Standard deviation of each parameter (``s^2 (J^T W J)^+``, at the solution, over the
        observable directions); NaN for a parameter that is not identifiable or when the fit
        has no redundancy (6 N equal to the rank).
    covariance : ndarray, shape (42, 42)
    identifiable : ndarray of bool, shape (42,)
    residuals : ndarray, shape (N, 6)
        Model minus measured leg readings at the solution.
    residuals0 : ndarray, shape (N, 6)
        The same for the nominal parameters.
    weights : ndarray, shape (N, 6)
        Row weights used (1 / sigma, or ones).
    sigma0 : float
        Standard deviation of unit weight ``sqrt(sum (w r)^2 / (6 N - rank))`` (mm without a
        noise model, about 1 when the noise model is right); NaN without redundancy.
    observability : Observability
        Of the scaled, weighted Jacobian at the solution.
    scale : ndarray, shape (42,)
    nfev : int
    success : bool
    message : str
    """

    theta: np.ndarray
    theta0: np.ndarray
    std: np.ndarray
    covariance: np.ndarray
    identifiable: np.ndarray
    residuals: np.ndarray
    residuals0: np.ndarray
    weights: np.ndarray
    sigma0: float
    observability: Observability
    scale: np.ndarray
    nfev: int
    success: bool
    message: str

    @property
    def deviation(self) -> np.ndarray:
        """``theta - theta0`` (42,), mm."""
        return self.theta - self.theta0

    @property
    def rms_mm(self) -> float:
        """RMS of the residuals at the solution, mm."""
        return float(np.sqrt(np.mean(self.residuals**2)))

    @property
    def rms0_mm(self) -> float:
        """RMS of the residuals of the nominal parameters, mm."""
        return float(np.sqrt(np.mean(self.residuals0**2)))

    @property
    def dof(self) -> int:
        return int(self.residuals.size - self.observability.rank)

    def parts(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(base (6, 3), platform (6, 3), offsets (6,))`` of :attr:`theta`."""
        return unpack_parameters(self.theta)


def _check_pose_arrays(p, R, readings) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    p = np.asarray(p, dtype=float)
    R = np.asarray(R, dtype=float)
    r = np.asarray(readings, dtype=float)
    if p.ndim != 2 or p.shape[1] != 3 or R.shape != (p.shape[0], 3, 3) or r.shape != (p.shape[0], 6):
        raise ValueError(
            f"p, R and readings must have shapes (N, 3), (N, 3, 3), (N, 6), got {p.shape}, {R.shape}, {r.shape}"
        )
    for name, a in (("p", p), ("R", R), ("readings", r)):
        if not np.isfinite(a).all():
            raise ParameterError(name, f"{name} must be finite numbers, got a non-finite value")
    return p, R, r


def identify(p, R, readings, theta0, *, sigma=None, scale=None, rank_rtol: float = 1e-9,
             max_nfev: int = 200) -> Identification:
    """Fit the 42 parameters to measured poses and leg readings (nonlinear least squares).

    Parameters
    ----------
    p : array_like, shape (N, 3)
        Measured platform positions, base frame, mm.
    R : array_like, shape (N, 3, 3)
        Measured platform rotations.
    readings : array_like, shape (N, 6)
        The controller's leg readings, mm.
    theta0 : array_like, shape (42,)
        Nominal parameters (start of the fit; kept along unobservable directions).
    sigma : array_like, shape (N, 6), optional
        Standard deviation of each equation (:func:`measurement_sigma`); rows are weighted by
        ``1 / sigma``. Default: unweighted (every equation 1 mm).
    scale : array_like, shape (42,), optional
        Column scales (:func:`parameter_scale_vector`), default 1 mm.
    rank_rtol : float
        Singular values of the scaled, weighted Jacobian at ``theta0`` below ``rank_rtol`` times
        the largest are unobservable: the fit leaves ``theta0`` unchanged along them.
    max_nfev : int
        Evaluations of :func:`scipy.optimize.least_squares` (Levenberg-Marquardt).

    Returns
    -------
    Identification

    Raises
    ------
    ValueError
        Fewer than :data:`MIN_POSES` poses (each leg has 7 parameters and each pose gives one
        equation per leg), shapes that do not match, non-finite data.
    """
    from scipy.optimize import least_squares

    p, R, r = _check_pose_arrays(p, R, readings)
    N = p.shape[0]
    if N < MIN_POSES:
        raise ParameterError(
            "measurements",
            f"measurements must have at least {MIN_POSES} poses (each leg has 7 parameters B_i, A_i, o_i and each "
            f"pose gives one equation per leg), got {N}",
        )
    check_size(N, "measurements", MAX_CALIBRATION_POSES, 200, minimum=MIN_POSES, items="poses")
    theta0 = np.asarray(theta0, dtype=float)
    if theta0.shape != (N_PARAMETERS,):
        raise ValueError(f"theta0 must have shape ({N_PARAMETERS},), got {theta0.shape}")
    scale = np.ones(N_PARAMETERS) if scale is None else np.asarray(scale, dtype=float)
    if sigma is None:
        w = np.ones((N, 6))
    else:
        sig = np.broadcast_to(np.asarray(sigma, dtype=float), (N, 6))
        if not (np.isfinite(sig).all() and (sig > 0).all()):
            raise ParameterError("sigma", "sigma must be positive finite numbers (mm), got a value <= 0 or not finite")
        w = 1.0 / sig
    obs0 = observability(leg_rows(theta0, p, R), scale=scale, weights=w, rank_rtol=rank_rtol)
    # the fit runs in the observable subspace of each leg: theta = theta0 + scale * (V z)
    basis = []
    for i in range(6):
        keep = obs0.observable[i]
        basis.append(obs0.leg_vectors[i][keep])  # (r_i, 7)
    sizes = [b.shape[0] for b in basis]
    offs = np.concatenate([[0], np.cumsum(sizes)])
    n_z = int(offs[-1])
    s_leg = scale[LEG_PARAMETERS]  # (6, 7)

    def theta_of(z):
        t = theta0.copy()
        for i in range(6):
            if sizes[i]:
                t[LEG_PARAMETERS[i]] += s_leg[i] * (z[offs[i]:offs[i + 1]] @ basis[i])
        return t

    def fun(z):
        return ((model_readings(theta_of(z), p, R) - r) * w).ravel()

    def jac(z):
        rows = leg_rows(theta_of(z), p, R) * w[..., None]  # (N, 6, 7)
        Jz = np.zeros((N, 6, n_z))
        for i in range(6):
            if sizes[i]:
                Jz[:, i, offs[i]:offs[i + 1]] = (rows[:, i, :] * s_leg[i]) @ basis[i].T
        return Jz.reshape(6 * N, n_z)

    if n_z:
        sol = least_squares(fun, np.zeros(n_z), jac=jac, method="lm", xtol=1e-15, ftol=1e-15, gtol=1e-15,
                            max_nfev=max_nfev)
        z, nfev, success, message = sol.x, int(sol.nfev), bool(sol.status > 0), str(sol.message)
    else:
        z, nfev, success, message = np.zeros(0), 0, False, "no observable parameter direction"
    theta = theta_of(z)
    res = model_readings(theta, p, R) - r
    res0 = model_readings(theta0, p, R) - r
    obs = observability(leg_rows(theta, p, R), scale=scale, weights=w, rank_rtol=rank_rtol)
    dof = res.size - obs.rank
    sigma0 = float(np.sqrt(np.sum((res * w) ** 2) / dof)) if dof > 0 else math.nan
    cov = np.zeros((N_PARAMETERS, N_PARAMETERS))
    for i in range(6):
        keep = obs.observable[i]
        V = obs.leg_vectors[i][keep]  # (k, 7)
        sv = obs.leg_singular_values[i][keep]
        c = (V.T / sv**2) @ V  # scaled coordinates
        idx = LEG_PARAMETERS[i]
        cov[np.ix_(idx, idx)] = c * np.outer(s_leg[i], s_leg[i])
    cov = cov * (sigma0**2 if dof > 0 else math.nan)
    ident = obs.identifiable()
    std = np.where(ident, np.sqrt(np.maximum(np.diagonal(cov), 0.0)), np.nan)
    return Identification(
        theta=theta, theta0=theta0, std=std, covariance=cov, identifiable=ident, residuals=res, residuals0=res0,
        weights=w, sigma0=sigma0, observability=obs, scale=scale, nfev=nfev, success=success, message=message,
    )


# ---------------------------------------------------------------------------------------------
# planning the measurement poses
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class PosePlan:
    """Measurement poses chosen by :func:`plan_poses`.

    Attributes
    ----------
    position : ndarray, shape (n, 3)
    rotation : ndarray, shape (n, 3, 3)
    readings : ndarray, shape (n, 6)
        Leg set-points (the controller's readings, :func:`leg_readings`), mm.
    observability : Observability
        Of the chosen poses (nominal parameters, column-scaled, unweighted).
    random_observability : Observability
        Of ``n`` candidates drawn at random (same generator), for comparison.
    candidates : int
        Feasible candidates the poses were chosen from.
    drawn : int
        Poses drawn to find them (the rest was infeasible).
    exchanges : int
        Swaps made by the exchange phase.
    """

    position: np.ndarray
    rotation: np.ndarray
    readings: np.ndarray
    observability: Observability
    random_observability: Observability
    candidates: int
    drawn: int
    exchanges: int


def candidate_poses(mech: Mechanism, n: int, rng: np.random.Generator, *, max_translation_mm: float | None = None,
                    max_angle_deg: float = 30.0, margin_mm: float = 2.0, batch: int = 20_000,
                    max_draws: int = 2_000_000) -> tuple[np.ndarray, np.ndarray, int]:
    """``n`` feasible general 6-DOF poses around home, drawn at random.

    Each draw has a scale ``lambda ~ U(0, 1)``: translation ``lambda * max_translation_mm``
    times a point uniform in the cube ``[-1, 1]^3`` from the home position, rotation
    ``lambda * max_angle_deg`` times a vector uniform in the unit ball (axis-angle, tilt and
    torsion alike), so that small and large poses both appear. A draw is kept when it satisfies
    every condition of SPEC §4 (:func:`~hexaload.model.check_poses`, with interference when the
    rig has bodies) and its legs stay ``margin_mm`` inside the stroke.

    Parameters
    ----------
    mech : Mechanism
        A single design.
    n : int
        Feasible poses wanted.
    rng : numpy.random.Generator
    max_translation_mm : float, optional
        Default: the stroke.
    max_angle_deg : float
    margin_mm : float
        Distance of every leg from the stroke ends (room for the built rig's errors).
    batch, max_draws : int
        Poses drawn per batch, and at most in all.

    Returns
    -------
    p : ndarray, shape (n, 3)
    R : ndarray, shape (n, 3, 3)
    drawn : int

    Raises
    ------
    ValueError
        No home pose, or fewer than ``n`` feasible poses within ``max_draws``.
    """
    if not isinstance(rng, np.random.Generator):
        raise TypeError("rng must be a numpy.random.Generator (numpy.random.default_rng(seed))")
    if mech.batch_shape != ():
        raise ValueError(f"mech must be a single design (batch shape ()), got batch shape {mech.batch_shape}")
    if not bool(mech.has_home):
        raise ValueError("the design has no home pose under this rig (home leg length too short)")
    stroke = float(mech.l_max - mech.l_min)
    t_max = stroke if max_translation_mm is None else check_real(max_translation_mm, "max_translation_mm", 0.0, 1e5, closed="right", unit="mm")
    a_max = math.radians(check_real(max_angle_deg, "max_angle_deg", 0.0, 90.0, closed="right", unit="deg"))
    margin = check_real(margin_mm, "margin_mm", 0.0, 0.5 * stroke, closed="left", unit="mm")
    home = mech.home_position
    lo, hi = float(mech.l_min) + margin, float(mech.l_max) - margin
    ps, Rs = [], []
    found = drawn = 0
    while found < n:
        if drawn >= max_draws:
            raise ValueError(
                f"only {found} feasible calibration poses in {drawn} draws, {n} wanted: the workspace (with a "
                f"{margin:g} mm stroke margin) is too small; lower n or margin_mm"
            )
        lam = rng.random(batch)
        t = home + (lam * t_max)[:, None] * rng.uniform(-1.0, 1.0, (batch, 3))
        v = rng.standard_normal((batch, 3))
        v *= (lam * a_max * rng.random(batch) ** (1 / 3) / np.linalg.norm(v, axis=-1))[:, None]
        Rb = rotation_from_axis_angle(v)
        drawn += batch
        length = leg_lengths(mech, t, Rb)
        pre = np.flatnonzero(((length >= lo) & (length <= hi)).all(axis=-1))
        if pre.size == 0:
            continue
        ok = check_poses(mech, t[pre], Rb[pre]).feasible
        keep = pre[ok]
        ps.append(t[keep])
        Rs.append(Rb[keep])
        found += keep.size
    return np.concatenate(ps)[:n], np.concatenate(Rs)[:n], drawn


def _objective(M) -> np.ndarray:
    """``min_i lambda_min(M_i)`` of information matrices (..., 6, 7, 7): O3 squared."""
    return np.linalg.eigvalsh(M)[..., 0].min(axis=-1)


def select_poses(G, n: int, rng: np.random.Generator, *, max_sweeps: int = 20, screen: int = 48) -> tuple[np.ndarray, int]:
    """Choose ``n`` of the candidate rows ``G`` (C, 6, 7) maximising the smallest singular value.

    1. Greedy D-optimal start: add, one by one, the candidate that most increases
       ``sum_i log det(M_i + delta I)`` (``M_i = sum g g^T`` over the chosen poses of leg ``i``).
    2. Exchange (Fedorov type) on O3: for each chosen pose in a random order, the candidate that
       replacing it most increases ``min_i lambda_min(M_i)``; candidates are screened by the
       first-order change ``(v . g_c)^2 - (v . g_k)^2`` of each leg's weakest eigenvalue, and the
       ``screen`` best are evaluated exactly. Sweeps repeat until none improves (relative
       1e-9), at most ``max_sweeps``.

    Returns
    -------
    chosen : ndarray of int, shape (n,)
        Indices into ``G`` (distinct).
    exchanges : int
    """
    G = np.asarray(G, dtype=float)
    C = G.shape[0]
    if n > C:
        raise ValueError(f"n ({n}) must not exceed the number of candidates ({C})")
    outer = np.einsum("cia,cib->ciab", G, G)  # (C, 6, 7, 7)
    delta = 1e-6 * float(np.mean(np.einsum("ciaa->ci", outer)))
    M = np.broadcast_to(delta * np.eye(7), (6, 7, 7)).copy()
    chosen: list[int] = []
    free = np.ones(C, dtype=bool)
    for _ in range(n):
        Minv = np.linalg.inv(M)
        gain = np.log1p(np.einsum("cia,iab,cib->ci", G, Minv, G)).sum(axis=-1)
        gain[~free] = -np.inf
        c = int(np.argmax(gain))
        chosen.append(c)
        free[c] = False
        M += outer[c]
    M -= delta * np.eye(7)
    best = _objective(M)
    exchanges = 0
    for _ in range(max_sweeps):
        improved = False
        for pos in rng.permutation(n):
            k = chosen[pos]
            Mk = M - outer[k]  # (6, 7, 7)
            w, V = np.linalg.eigh(Mk)
            lam, v = w[:, 0], V[:, :, 0]  # each leg's weakest eigenpair
            first = lam + (np.einsum("cia,ia->ci", G, v) ** 2)  # (C, 6)
            score = first.min(axis=-1)
            score[~free] = -np.inf
            top = np.argpartition(-score, min(screen, C - 1))[:screen] if C > screen else np.arange(C)
            top = top[np.isfinite(score[top])]
            if top.size == 0:
                continue
            exact = _objective(Mk[None] + outer[top])
            j = int(np.argmax(exact))
            if exact[j] > best * (1 + 1e-9) + 1e-300:
                c = int(top[j])
                free[k], free[c] = True, False
                chosen[pos] = c
                M = Mk + outer[c]
                best = float(exact[j])
                exchanges += 1
                improved = True
        if not improved:
            break
    return np.array(chosen, dtype=int), exchanges


def plan_poses(mech: Mechanism, n: int, rng: np.random.Generator, *, candidates: int = 3000,
               scale=None, max_translation_mm: float | None = None, max_angle_deg: float = 30.0,
               margin_mm: float = 2.0, max_sweeps: int = 20) -> PosePlan:
    """Measurement poses that make the 42 parameters well identifiable (maximum O3).

    ``candidates`` feasible general poses are drawn (:func:`candidate_poses`) and ``n`` of them
    chosen (:func:`select_poses`) to maximise the smallest singular value of the column-scaled
    identification Jacobian at the nominal parameters (the mechanism's joints and offsets).

    Parameters
    ----------
    mech : Mechanism
        A single design (its rig's joints and leg offsets are the nominal parameters).
    n : int
        Poses, at least :data:`MIN_POSES` and at most ``candidates``.
    rng : numpy.random.Generator
        All randomness (candidates, exchange order, the random comparison set).
    candidates : int
    scale : array_like, shape (42,), optional
        Column scales (:func:`parameter_scale_vector`), default 1 mm.
    max_translation_mm, max_angle_deg, margin_mm
        Of :func:`candidate_poses`.
    max_sweeps : int
        Of :func:`select_poses`.

    Returns
    -------
    PosePlan
    """
    n = check_size(n, "n", MAX_CALIBRATION_POSES, 200, minimum=MIN_POSES, items="poses")
    candidates = check_size(candidates, "candidates", MAX_CANDIDATES, 2000, minimum=1, items="candidate poses")
    if candidates < n:
        raise ParameterError("candidates", f"candidates must be an integer >= n ({n}), got {candidates}")
    max_sweeps = check_int(max_sweeps, "max_sweeps", 0, 1000)
    theta0 = rig_parameters(mech)
    scale = np.ones(N_PARAMETERS) if scale is None else np.asarray(scale, dtype=float)
    p, R, drawn = candidate_poses(mech, candidates, rng, max_translation_mm=max_translation_mm,
                                  max_angle_deg=max_angle_deg, margin_mm=margin_mm)
    rows = leg_rows(theta0, p, R)  # (C, 6, 7)
    G = rows * scale[LEG_PARAMETERS][None]
    chosen, exchanges = select_poses(G, n, rng, max_sweeps=max_sweeps)
    rand = rng.choice(candidates, size=n, replace=False)
    ps, Rs = p[chosen], R[chosen]
    return PosePlan(
        position=ps,
        rotation=Rs,
        readings=leg_readings(mech, ps, Rs),
        observability=observability(rows[chosen], scale=scale),
        random_observability=observability(rows[rand], scale=scale),
        candidates=candidates,
        drawn=drawn,
        exchanges=exchanges,
    )
