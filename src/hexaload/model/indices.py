"""Workspace, stiffness and load-capacity indices WSI, GSI, GLI (SPEC §5), batched over designs.

Method (all choices the SPEC leaves open are written in ``docs/model.md``):

* **WSI.** For each azimuth ``phi`` of a grid at most ``phi_step_deg`` apart, the polar angle
  is scanned from 0 in steps of ``psi_scan_step_deg``; the first infeasible scan point and the
  last feasible one bracket ``psi_b(phi)``, which is then refined (7 interior samples per
  pass, keeping the interval before the first infeasible one) to a bracket no wider than
  ``psi_tol_deg`` and reported as its midpoint. ``WSI = min_phi psi_b(phi)``. By default the
  grid covers the fundamental sector ``[0, 60 deg]`` only: the joint layout is invariant under
  the 120 deg rotation and the mirror ``y -> -y``, which maps ``phi`` to ``-phi``.
* **Feasibility** is that of :func:`hexaload.model.feasibility.check_poses`. The singularity
  test needs ``sigma_min / sigma_max`` of the normalised Jacobian; it is first bounded with the
  Frobenius norms of ``J_n`` and its inverse (``1/(|J_n|_F |J_n^-1|_F) <= ratio <=
  6/(|J_n|_F |J_n^-1|_F)``) and the exact SVD is taken only where the bounds straddle the
  threshold, so decisions are identical to ``check_poses``.
* **GSI** is the area-weighted mean of LSI over the cap ``psi <= WSI``: Gauss-Legendre nodes
  in ``u = 1 - cos psi`` (area is uniform in ``u``) times the azimuth grid (trapezoid rule,
  exact weights of the mirrored sector).
* **GLI** is the minimum of LLI over the scan rings inside the cap and the boundary ring
  ``psi = WSI`` at every grid azimuth.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from hexaload.model.design import Rig
from hexaload.model.feasibility import CONSTRAINTS, LENGTH_RTOL
from hexaload.model.geometry import Mechanism, mechanism
from hexaload.model.statics import N_PER_MM_PER_KN_PER_UM

__all__ = [
    "IndexSettings",
    "Indices",
    "LIMIT_NAMES",
    "compute_indices",
    "workspace_boundary",
]

#: Names of the WSI limits: the constraints of :data:`CONSTRAINTS`, then the search cap and
#: the absence of a home pose.
LIMIT_NAMES: tuple[str, ...] = CONSTRAINTS + ("psi_search_max", "no_home_pose")
_CAP = len(CONSTRAINTS)
_NOHOME = _CAP + 1
#: Interior sample points per refinement pass of the boundary bracket.
_SECTIONS = 7


class IndexSettings(BaseModel):
    """Accuracy settings of the indices (defaults meet SPEC §5's accuracy).

    Attributes
    ----------
    phi_step_deg : float
        Largest spacing of the azimuth grid, deg (SPEC: at most 1).
    psi_scan_step_deg : float
        Step of the outward scan in polar angle, deg. An infeasible island narrower than this
        between two feasible scan points can be missed; see ``docs/model.md``.
    psi_tol_deg : float
        Width of the final bisection bracket of ``psi_b(phi)``, deg; the reported midpoint is
        within half of it of the sampled boundary (SPEC: accuracy 0.05).
    gsi_nodes : int
        Gauss-Legendre nodes in ``1 - cos psi`` for GSI.
    use_symmetry : bool
        Search the fundamental sector [0, 60] deg instead of the full circle.
    chunk_size : int
        Designs evaluated together (bounds memory: about 5 MB per design at the defaults).
    """

    model_config = ConfigDict(extra="forbid", frozen=True)

    phi_step_deg: float = Field(1.0, gt=0.0, le=1.0)
    psi_scan_step_deg: float = Field(1.0, gt=0.0, le=5.0)
    psi_tol_deg: float = Field(0.02, gt=0.0, le=0.05)
    gsi_nodes: int = Field(12, ge=2, le=200)
    use_symmetry: bool = True
    chunk_size: int = Field(8, ge=1, le=4096)

    def azimuths(self) -> np.ndarray:
        """The azimuth grid, rad."""
        if self.use_symmetry:
            n = math.ceil(60.0 / self.phi_step_deg - 1e-9) + 1
            return np.deg2rad(np.linspace(0.0, 60.0, n))
        n = math.ceil(360.0 / self.phi_step_deg - 1e-9)
        return np.deg2rad(np.linspace(0.0, 360.0, n, endpoint=False))

    def azimuth_weights(self) -> np.ndarray:
        """Quadrature weights of the azimuth grid (sum 1)."""
        n = self.azimuths().size
        w = np.ones(n)
        if self.use_symmetry:
            w[0] = w[-1] = 0.5
        return w / w.sum()


@dataclass(frozen=True)
class Indices:
    """Indices of a batch of designs; every field has the designs' batch shape.

    Attributes
    ----------
    wsi_deg : ndarray
        Workspace index, deg.
    gsi_kn_per_um : ndarray
        Global stiffness index, kN/um.
    gli : ndarray
        Global load-carrying index (dimensionless).
    limit : ndarray of int
        Index into :data:`LIMIT_NAMES` of what bounds the WSI.
    limit_azimuth_deg : ndarray
        Azimuth (deg) where the cap first touches the boundary (in [0, 60] with symmetry;
        the same limit recurs at +/-120 deg and mirrored).
    limit_leg : ndarray of int
        Leg (1..6) at the limit, 0 when the limit is not a leg constraint.
    """

    wsi_deg: np.ndarray
    gsi_kn_per_um: np.ndarray
    gli: np.ndarray
    limit: np.ndarray
    limit_azimuth_deg: np.ndarray
    limit_leg: np.ndarray

    def limit_names(self) -> np.ndarray:
        """The limits as strings."""
        return np.asarray(LIMIT_NAMES, dtype=object)[self.limit]


# --------------------------------------------------------------------------------------------
# Fused pose evaluation for the search (mechanism arrays of shape (d,) and poses (d, m)).
# --------------------------------------------------------------------------------------------


class _Chunk:
    """Per-design arrays of a chunk, shaped for poses of shape ``(d, m)``."""

    def __init__(self, mech: Mechanism):
        self.mech = mech
        self.ax = mech.platform_joints[:, None, :, 0]  # (d, 1, 6)
        self.ay = mech.platform_joints[:, None, :, 1]
        self.bx = mech.base_joints[:, None, :, 0]
        self.by = mech.base_joints[:, None, :, 1]
        self.q = mech.specimen_point[:, None, :]  # (d, 1, 3)
        self.L = mech.rod_length[:, None]
        self.lmin = mech.l_min[:, None, None] * (1 - LENGTH_RTOL)
        self.lmax = mech.l_max[:, None, None] * (1 + LENGTH_RTOL)
        self.r = mech.platform_radius[:, None, None, None]
        self.sign = mech.rod_sign
        self.cu = _uniform(mech.cos_u_max)
        self.cs = _uniform(mech.cos_s_max)
        self.threshold = _uniform(mech.min_inverse_condition)
        self.leg_rigidity = _uniform(mech.leg_rigidity)
        self.psi_search_max = _uniform(mech.psi_search_max)

    def legs(self, psi, phi):
        """Leg vectors ``(d, m, 6, 3)`` components, lengths, n and R a_i at poses (d, m)."""
        c, s = np.cos(psi), np.sin(psi)
        C, S = np.cos(phi), np.sin(phi)
        cm1 = c - 1.0
        # columns of R = Rz(phi) Ry(psi) Rz(-phi)
        r0 = (1.0 + C * C * cm1, C * S * cm1, -C * s)
        r1 = (C * S * cm1, 1.0 + S * S * cm1, -S * s)
        n = (C * s, S * s, c)
        px = self.q[..., 0] - self.sign * self.L * n[0]
        py = self.q[..., 1] - self.sign * self.L * n[1]
        pz = self.q[..., 2] - self.sign * self.L * n[2]
        ax, ay = self.ax, self.ay
        rax = ax * r0[0][..., None] + ay * r1[0][..., None]
        ray = ax * r0[1][..., None] + ay * r1[1][..., None]
        raz = ax * r0[2][..., None] + ay * r1[2][..., None]
        vx = rax + px[..., None] - self.bx
        vy = ray + py[..., None] - self.by
        vz = raz + pz[..., None]
        length = np.sqrt(vx * vx + vy * vy + vz * vz)
        return (vx, vy, vz), length, n, (rax, ray, raz)

    def cheap_codes(self, v, length, n) -> np.ndarray:
        """Index of the first violated non-singularity constraint, or -1; shape (d, m)."""
        vx, vy, vz = v
        with np.errstate(invalid="ignore"):
            bad = np.stack(
                [
                    ~(length >= self.lmin).all(axis=-1),
                    ~(length <= self.lmax).all(axis=-1),
                    ~(vz >= self.cu * length).all(axis=-1),
                    ~(vx * n[0][..., None] + vy * n[1][..., None] + vz * n[2][..., None] >= self.cs * length).all(axis=-1),
                ],
                axis=-1,
            )
        return np.where(bad.any(axis=-1), np.argmax(bad, axis=-1), -1)

    def cheap_legs(self, v, length, n, code) -> np.ndarray:
        """Leg (1..6) that violates constraint ``code`` (0 where none)."""
        vx, vy, vz = v
        with np.errstate(invalid="ignore"):
            per_leg = np.stack(
                [
                    ~(length >= self.lmin),
                    ~(length <= self.lmax),
                    ~(vz >= self.cu * length),
                    ~(vx * n[0][..., None] + vy * n[1][..., None] + vz * n[2][..., None] >= self.cs * length),
                ],
                axis=-2,
            )  # (d, m, 4, 6)
        sel = np.take_along_axis(per_leg, np.clip(code, 0, 3)[..., None, None], axis=-2)[..., 0, :]
        return np.where((code >= 0) & (code < 4), np.argmax(sel, axis=-1) + 1, 0)

    def statics(self, v, length, n, ra, sel):
        """Singularity flags and LLI at the poses selected by boolean mask ``sel`` (d, m).

        Returns flat arrays over the selected poses: ``singular`` (bool) and ``lli`` (computed
        whenever the Jacobian can be inverted, singular or not; 0 where it cannot).
        """
        if not sel.any():
            return np.zeros(0, dtype=bool), np.zeros(0)
        vx, vy, vz = v
        rax, ray, raz = ra
        sx, sy, sz = vx / length, vy / length, vz / length
        r = self.r[..., 0]
        Jn = np.stack(
            [sx, sy, sz, (ray * sz - raz * sy) / r, (raz * sx - rax * sz) / r, (rax * sy - ray * sx) / r],
            axis=-1,
        )[sel]  # (k, 6, 6)
        nn = np.stack([np.broadcast_to(x, sel.shape)[sel] for x in n], axis=-1)  # (k, 3)
        finite = np.isfinite(Jn).all(axis=(-1, -2))
        Jn = np.where(finite[:, None, None], Jn, np.eye(6))
        try:
            inv = np.linalg.inv(Jn)
            ok = np.isfinite(inv).all(axis=(-1, -2))
        except np.linalg.LinAlgError:
            inv, ok = _safe_inv(Jn)
        inv = np.where(ok[:, None, None], inv, 0.0)
        if self.threshold > 0:
            cf = np.sqrt(np.sum(Jn * Jn, axis=(-1, -2)) * np.sum(inv * inv, axis=(-1, -2)))
            with np.errstate(divide="ignore"):
                ratio_lb = np.where(ok, 1.0 / cf, 0.0)
            singular = np.zeros(Jn.shape[0], dtype=bool)
            undecided = ratio_lb < self.threshold
            sure_singular = undecided & ok & (6.0 * ratio_lb < self.threshold)
            singular |= sure_singular | ~ok
            exact = undecided & ~sure_singular & ok
            if exact.any():
                sv = np.linalg.svd(Jn[exact], compute_uv=False)
                singular[exact] = ~(sv[:, -1] >= self.threshold * sv[:, 0])
        else:
            singular = ~ok
        singular |= ~finite
        # Leg forces for W = (n, 0): F_i = sum_j inv[j, i] n_j (first three rows of J^-1 = Jn^-1)
        F = np.einsum("kji,kj->ki", inv[:, :3, :], nn)
        with np.errstate(divide="ignore"):
            lli = np.where(ok & finite, 1.0 / np.max(np.abs(F), axis=-1), 0.0)
        return singular, lli


def _uniform(values) -> float:
    """The single value of a per-design rig array of a chunk (chunks share their rig values)."""
    v = np.asarray(values).ravel()
    if v.size and not (v == v[0]).all():
        raise AssertionError("a chunk of the index search must share its rig values")
    return float(v[0])


def _safe_inv(Jn):
    """Inverse of a batch that contains exactly singular matrices (those are flagged)."""
    inv = np.zeros_like(Jn)
    ok = np.zeros(Jn.shape[0], dtype=bool)
    sv = np.linalg.svd(Jn, compute_uv=False)
    good = sv[:, -1] > 1e-14 * sv[:, 0]
    if good.any():
        inv[good] = np.linalg.inv(Jn[good])
        ok[good] = True
    return inv, ok


def _evaluate(ch: _Chunk, psi, phi):
    """Full feasibility code (-1 feasible), violating leg and LLI at poses (d, m)."""
    v, length, n, ra = ch.legs(psi, phi)
    code = ch.cheap_codes(v, length, n)
    leg = ch.cheap_legs(v, length, n, code)
    sel = code < 0
    singular, lli_sel = ch.statics(v, length, n, ra, sel)
    code = code.copy()
    c_sel = code[sel]
    c_sel[singular] = len(CONSTRAINTS) - 1
    code[sel] = c_sel
    lli = np.full(code.shape, np.nan)
    lli[sel] = lli_sel
    return code, leg, lli


def _search(ch: _Chunk, phi: np.ndarray, st: IndexSettings):
    """psi_b(phi) (rad), limit code/leg at each azimuth and the scan's LLI; arrays (d, nphi)."""
    d = ch.L.shape[0]
    psi_max = ch.psi_search_max
    step = math.radians(st.psi_scan_step_deg)
    k = math.ceil(psi_max / step - 1e-9)
    psi_grid = np.minimum(np.arange(k + 1) * step, psi_max)  # (K,)
    nphi = phi.size
    K = psi_grid.size
    PSI = np.broadcast_to(psi_grid[None, None, :], (d, nphi, K)).reshape(d, -1)
    PHI = np.broadcast_to(phi[None, :, None], (d, nphi, K)).reshape(d, -1)
    v, length, n, ra = ch.legs(PSI, PHI)
    code = ch.cheap_codes(v, length, n).reshape(d, nphi, K)
    # only poses before the first cheap violation on each ray need the statics
    bad = code >= 0
    first_cheap = np.where(bad.any(axis=-1), np.argmax(bad, axis=-1), K)  # (d, nphi)
    prefix = np.arange(K)[None, None, :] < first_cheap[..., None]
    singular, lli_sel = ch.statics(v, length, n, ra, prefix.reshape(d, -1))
    sing = np.zeros((d, nphi, K), dtype=bool)
    sing[prefix] = singular
    lli = np.full((d, nphi, K), np.nan)
    lli[prefix] = lli_sel
    first_sing = np.where(sing.any(axis=-1), np.argmax(sing, axis=-1), K)
    first_bad = np.minimum(first_cheap, first_sing)  # (d, nphi)

    # what ends each ray: the first violated constraint at its first bad scan point
    kb = np.minimum(first_bad, K - 1)
    lim, leg, _ = _evaluate(ch, psi_grid[kb], np.broadcast_to(phi, (d, nphi)))
    lim = np.where(first_bad >= K, _CAP, lim)
    leg = np.where(first_bad >= K, 0, leg)

    # refine the bracket of rays whose first bad point is inside the grid and not the home
    # pose: each pass samples `_SECTIONS` interior points and keeps the interval before the
    # first infeasible one (fewer, larger evaluations than bisection; same resolution)
    inner = (first_bad > 0) & (first_bad < K)
    lo = psi_grid[np.maximum(first_bad - 1, 0)]
    hi = psi_grid[np.minimum(first_bad, K - 1)]
    tol = math.radians(st.psi_tol_deg)
    if inner.any():
        ii = np.nonzero(inner)
        lo_i, hi_i = lo[ii], hi[ii]
        lim_i, leg_i = lim[ii], leg[ii]
        phi_i = phi[ii[1]]
        k = _SECTIONS
        frac = np.arange(1, k + 1) / (k + 1)
        n_iter = max(0, math.ceil(math.log(step / tol) / math.log(k + 1) - 1e-12))
        rows = np.arange(lo_i.size)
        for _ in range(n_iter):
            pts = lo_i[:, None] + (hi_i - lo_i)[:, None] * frac[None, :]  # (n, k)
            c, lg = _evaluate_flat(ch, np.repeat(ii[0], k), pts.ravel(), np.repeat(phi_i, k))
            c, lg = c.reshape(-1, k), lg.reshape(-1, k)
            bad = c >= 0
            any_bad = bad.any(axis=1)
            j = np.argmax(bad, axis=1)  # first infeasible sample (0 if none)
            new_hi = np.where(any_bad, pts[rows, j], hi_i)
            new_lo = np.where(any_bad, np.where(j > 0, pts[rows, np.maximum(j - 1, 0)], lo_i), pts[:, -1])
            lim_i = np.where(any_bad, c[rows, j], lim_i)
            leg_i = np.where(any_bad, lg[rows, j], leg_i)
            lo_i, hi_i = new_lo, new_hi
        lo[ii], hi[ii], lim[ii], leg[ii] = lo_i, hi_i, lim_i, leg_i
    psi_b = np.where(first_bad >= K, psi_max, np.where(first_bad == 0, 0.0, 0.5 * (lo + hi)))
    return psi_b, lim, leg, lli, psi_grid, first_bad


def _evaluate_flat(ch: _Chunk, design_idx, psi, phi):
    """Evaluate poses given as flat arrays with a design index each; returns (code, leg)."""
    d = ch.L.shape[0]
    m = np.bincount(design_idx, minlength=d).max()
    # scatter into a (d, m) grid padded with the home pose
    P = np.zeros((d, m))
    F = np.zeros((d, m))
    pos = _positions(design_idx, d)
    P[design_idx, pos] = psi
    F[design_idx, pos] = phi
    code, leg, _ = _evaluate(ch, P, F)
    return code[design_idx, pos], leg[design_idx, pos]


def _positions(design_idx, d):
    """Position of each element within its design group (stable)."""
    order = np.argsort(design_idx, kind="stable")
    counts = np.bincount(design_idx, minlength=d)
    starts = np.concatenate([[0], np.cumsum(counts)[:-1]])
    pos = np.empty_like(design_idx)
    pos[order] = np.arange(design_idx.size) - np.repeat(starts, counts)
    return pos


def _lsi(ch: _Chunk, psi, phi):
    """LSI (kN/um) at poses (d, m)."""
    v, length, n, _ = ch.legs(psi, phi)
    c = (v[0] * n[0][..., None] + v[1] * n[1][..., None] + v[2] * n[2][..., None]) / length
    return np.sum(ch.leg_rigidity / length * c * c, axis=-1) / N_PER_MM_PER_KN_PER_UM


def _indices_chunk(mech: Mechanism, st: IndexSettings):
    ch = _Chunk(mech)
    d = mech.batch_shape[0]
    phi = st.azimuths()
    wphi = st.azimuth_weights()
    psi_b, lim, leg, lli, psi_grid, first_bad = _search(ch, phi, st)
    j = np.argmin(psi_b, axis=1)
    rows = np.arange(d)
    wsi = psi_b[rows, j]
    limit = lim[rows, j]
    limit_leg = leg[rows, j]
    limit_phi = np.rad2deg(phi[j])
    nohome = ~mech.has_home
    limit = np.where(nohome, _NOHOME, limit)
    limit_leg = np.where(nohome, 0, limit_leg)

    # GSI: Gauss-Legendre in u = 1 - cos psi on [0, 1 - cos WSI] x azimuth grid
    x, w = np.polynomial.legendre.leggauss(st.gsi_nodes)
    umax = 1.0 - np.cos(wsi)  # (d,)
    u = 0.5 * (x[None, :] + 1.0) * umax[:, None]  # (d, g)
    psi_nodes = np.arccos(np.clip(1.0 - u, -1.0, 1.0))
    PSI = np.broadcast_to(psi_nodes[:, :, None], (d, st.gsi_nodes, phi.size)).reshape(d, -1)
    PHI = np.broadcast_to(phi[None, None, :], (d, st.gsi_nodes, phi.size)).reshape(d, -1)
    weights = (w[:, None] * wphi[None, :]).reshape(-1) / 2.0
    lsi = _lsi(ch, PSI, PHI)
    # area-weighted mean (weights sum to 1); a row-wise sum, not a BLAS matrix-vector product,
    # so that a design's GSI does not depend on the other designs of its chunk
    gsi = np.sum(lsi * weights, axis=1)

    # GLI: scan rings strictly inside the cap plus the boundary ring psi = WSI
    inside = psi_grid[None, None, :] < wsi[:, None, None]
    lli_in = np.where(inside, lli, np.inf)
    gli_in = np.min(lli_in.reshape(d, -1), axis=1)
    ring_psi = np.broadcast_to(wsi[:, None], (d, phi.size))
    v, length, n, ra = ch.legs(ring_psi, np.broadcast_to(phi, (d, phi.size)))
    _, lli_b = ch.statics(v, length, n, ra, np.ones((d, phi.size), dtype=bool))
    lli_b = lli_b.reshape(d, phi.size)
    gli = np.minimum(gli_in, np.min(lli_b, axis=1))
    gsi = np.where(nohome, np.nan, gsi)
    gli = np.where(nohome, np.nan, gli)
    return np.rad2deg(wsi), gsi, gli, limit, limit_phi, limit_leg


def compute_indices(
    designs, rig: Rig | None = None, settings: IndexSettings | None = None, *, rig_arrays=None
) -> Indices:
    """WSI, GSI, GLI and the WSI limit of one design or a batch of designs (SPEC §5).

    Parameters
    ----------
    designs : Design, array_like (..., 5) or Mechanism
        Genes in SPEC units, or a prepared mechanism (then ``rig`` and ``rig_arrays`` are
        ignored; its joints are used as they are, and a mechanism marked ``symmetric=False``
        is searched over the full circle).
    rig : Rig, optional
    settings : IndexSettings, optional
    rig_arrays : mapping of str to array_like, optional
        Rig parameters that differ design by design, as for
        :func:`~hexaload.model.geometry.mechanism`.

    Returns
    -------
    Indices
        Arrays of the designs' batch shape.
    """
    st = IndexSettings() if settings is None else settings
    mech = designs if isinstance(designs, Mechanism) else mechanism(designs, rig, rig_arrays=rig_arrays)
    if st.use_symmetry and not mech.symmetric:
        st = st.model_copy(update={"use_symmetry": False})
    shape = mech.batch_shape
    n = int(np.prod(shape, dtype=int))
    flat = mech.reshape(n)
    out = [np.empty(n) for _ in range(6)]
    uniform_rig = bool((flat.rig_values == flat.rig_values[:1]).all()) if n else True
    chunk = st.chunk_size if uniform_rig else 1
    for start in range(0, n, chunk):
        sub = flat[start : start + chunk]
        for arr, val in zip(out, _indices_chunk(sub, st), strict=True):
            arr[start : start + chunk] = val
    wsi, gsi, gli, limit, lphi, lleg = (a.reshape(shape) for a in out)
    return Indices(wsi, gsi, gli, limit.astype(int), lphi, lleg.astype(int))


def workspace_boundary(design, rig: Rig | None = None, phi=None, settings: IndexSettings | None = None):
    """Reachable boundary ``psi_b(phi)`` of one design (SPEC §5), e.g. for Figure 2.

    Parameters
    ----------
    design : Design, array_like (5,) or Mechanism of batch shape ()
    rig : Rig, optional
        Ignored for a Mechanism.
    phi : array_like, rad, optional
        Azimuths; default a full circle at the settings' step.
    settings : IndexSettings, optional

    Returns
    -------
    psi_b : ndarray, rad, shape (nphi,)
    limit : ndarray of int, shape (nphi,)
        Index into :data:`LIMIT_NAMES` of the constraint that ends each ray.
    """
    st = IndexSettings() if settings is None else settings
    if isinstance(design, Mechanism):
        if design.batch_shape != ():
            raise ValueError(f"workspace_boundary takes one design; got a batch of shape {design.batch_shape}")
        mech = design.reshape(1)
    else:
        mech = mechanism(np.asarray(design.to_array() if hasattr(design, "to_array") else design)[None, :], rig)
    if phi is None:
        phi = np.deg2rad(np.arange(0.0, 360.0, st.phi_step_deg))
    phi = np.asarray(phi, dtype=float).ravel()
    psi_b, lim, _, _, _, _ = _search(_Chunk(mech), phi, st)
    if not mech.has_home[0]:
        lim = np.full_like(lim, _NOHOME)
    return psi_b[0], lim[0]
