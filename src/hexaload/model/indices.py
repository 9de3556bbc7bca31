"""Indices WSI, GSI, GLI (SPEC §5) and the design-study indices of SPEC §5a, batched over designs.

Method (all choices the SPEC leaves open are written in ``docs/model.md``); the search runs in
the compiled per-pose kernel :mod:`hexaload.model._kernel`, one design at a time:

* **WSI.** For each azimuth ``phi`` of a grid at most ``phi_step_deg`` apart, the polar angle
  is scanned from 0 in steps of ``psi_scan_step_deg``, ring by ring (every azimuth at one
  ``psi``), up to the first ring that holds an infeasible pose. Only the rays that fail there
  can hold the minimum; each bracket (last feasible, first infeasible scan point) is refined
  (7 interior samples per pass, keeping the interval before the first infeasible one; a ray
  whose bracket lies wholly above another's is dropped) to a width of at most
  ``psi_tol_deg``, and ``psi_b`` is its midpoint. ``WSI = min_phi psi_b(phi)``. By default the
  grid covers the fundamental sector ``[0, 60 deg]`` only: the joint layout is invariant under
  the 120 deg rotation and the mirror ``y -> -y``, which maps ``phi`` to ``-phi``.
* **Feasibility** is that of :func:`hexaload.model.feasibility.check_poses`. The singularity
  test needs ``rho = sigma_min / sigma_max`` of the normalised Jacobian; it is first bounded
  from ``t = |J_n|_F |J_n^-1|_F`` (``rho + 1/rho + 4 <= t <= 3 (rho + 1/rho)``) and the exact
  value (one-sided Jacobi SVD) is taken only where the bounds straddle the threshold, so
  decisions are those of ``check_poses``.
* **GSI** is the area-weighted mean of LSI over the cap ``psi <= WSI``: Gauss-Legendre nodes
  in ``u = 1 - cos psi`` (area is uniform in ``u``) times the azimuth grid (trapezoid rule,
  exact weights of the mirrored sector).
* **GLI** is the minimum of LLI over the pose set of the scan rings inside the cap (the pole
  included) and the boundary ring ``psi = WSI`` at every grid azimuth; the indices of SPEC §5a
  (peak leg force, min LSI, min inverse condition) and §11 (min leg clearance, peak push and
  pull force, with gravity) are taken over the same set.
* **Legs with a body** (SPEC §11.1): when a diameter is set, a pose whose smallest body-pair
  clearance is below ``leg_clearance`` is infeasible (limit ``leg_interference``, its pair in
  ``limit_pair``); a design whose bodies do not fit has WSI 0 (limits ``barrel_too_long``,
  ``diameters_not_nested``).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from hexaload.model.design import Rig
from hexaload.model.feasibility import CONSTRAINTS
from hexaload.model.geometry import Mechanism, mechanism

__all__ = [
    "IndexSettings",
    "Indices",
    "LIMIT_NAMES",
    "compute_indices",
    "workspace_boundary",
]

#: Names of the WSI limits: the constraints of :data:`CONSTRAINTS`, then the search cap, the
#: absence of a home pose, and two reasons why the leg bodies of SPEC §11 do not fit a design
#: (``barrel_length >= l_min``; diameters that do not nest, e.g. a rod wider than the bore).
LIMIT_NAMES: tuple[str, ...] = CONSTRAINTS + ("psi_search_max", "no_home_pose", "barrel_too_long", "diameters_not_nested")
_CAP = len(CONSTRAINTS)
_NOHOME = _CAP + 1
_INTERFERENCE = CONSTRAINTS.index("leg_interference")
#: Interior sample points per refinement pass of the boundary bracket.
_SECTIONS = 7


def _compiled():
    """The compiled kernel, :mod:`hexaload.model._kernel`, imported at the first evaluation:
    importing numba takes about 0.15 s, which commands that never evaluate (and the parent of a
    worker pool) need not pay. Its codes are those of :data:`LIMIT_NAMES` (``tests/test_kernel.py``)."""
    from hexaload.model import _kernel

    return _kernel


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
        Designs handed to the compiled kernel per call. The kernel evaluates one design at a
        time, so this affects neither the results nor (much) the memory.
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

    :mod:`hexaload.model.registry` declares each index (unit, sense, accuracy) and reads it
    from here.

    Attributes
    ----------
    wsi_deg : ndarray
        Workspace index, deg (0 when the home pose is infeasible or absent).
    gsi_kn_per_um : ndarray
        Global stiffness index, kN/um (NaN without a home pose; the home pose's LSI when WSI = 0).
    gli : ndarray
        Global load-carrying index (NaN without a home pose; the home pose's LLI when WSI = 0).
    limit : ndarray of int
        Index into :data:`LIMIT_NAMES` of what bounds the WSI.
    limit_azimuth_deg : ndarray
        Azimuth (deg) where the cap first touches the boundary (in [0, 60] with symmetry;
        the same limit recurs at +/-120 deg and mirrored).
    limit_leg : ndarray of int
        Leg (1..6) at the limit, 0 when the limit is not a leg constraint.
    peak_leg_force_n : ndarray
        Largest ``max_i |F_i|`` over the GLI pose set at the rig's test force, N (= f / GLI);
        NaN where WSI = 0 or without a home pose (SPEC §5a).
    min_lsi_kn_per_um : ndarray
        Smallest LSI over the GLI pose set, kN/um; NaN where WSI = 0.
    min_inverse_condition : ndarray
        Smallest ``sigma_min / sigma_max`` of the normalised Jacobian over the GLI pose set;
        NaN where WSI = 0.
    home_height_mm : ndarray
        Height H of the platform centre above the base at home, mm; NaN without a home pose
        (defined whatever the WSI).
    min_leg_clearance_mm : ndarray
        Smallest clearance of the 72 body pairs over the GLI pose set, mm (SPEC §11.1; with
        every diameter 0 the smallest distance of two axes); NaN where WSI = 0.
    peak_push_force_n, peak_pull_force_n : ndarray
        Largest push ``max(0, max_i F_i)`` and pull ``max(0, max_i -F_i)`` over the GLI pose set at
        the rig's test force and ``test_force_sense``, with gravity, N (SPEC §11.2); NaN where
        WSI = 0.
    limit_pair : ndarray of int
        Body pair (index into :data:`hexaload.model.bodies.PAIRS`) at a ``leg_interference``
        limit, -1 otherwise.
    min_axial_stiffness_kn_per_um : ndarray
        Smallest stiffness along n at Q over the GLI pose set, kN/µm (SPEC §11.3); NaN where
        WSI = 0.
    min_buckling_margin : ndarray
        Smallest ``P_cr,i / F_i`` of the compressed legs over the GLI pose set (SPEC §11.4); NaN
        where WSI = 0, no leg is compressed or the leg sizes are not set.
    """

    wsi_deg: np.ndarray
    gsi_kn_per_um: np.ndarray
    gli: np.ndarray
    limit: np.ndarray
    limit_azimuth_deg: np.ndarray
    limit_leg: np.ndarray
    peak_leg_force_n: np.ndarray
    min_lsi_kn_per_um: np.ndarray
    min_inverse_condition: np.ndarray
    home_height_mm: np.ndarray
    min_leg_clearance_mm: np.ndarray
    peak_push_force_n: np.ndarray
    peak_pull_force_n: np.ndarray
    limit_pair: np.ndarray
    min_axial_stiffness_kn_per_um: np.ndarray
    min_buckling_margin: np.ndarray

    def limit_names(self) -> np.ndarray:
        """The limits as strings."""
        return np.asarray(LIMIT_NAMES, dtype=object)[self.limit]

    def limit_descriptions(self) -> np.ndarray:
        """The limits as text naming the leg or the two bodies, e.g. ``"u_joint (leg 3)"`` or
        ``"leg_interference (leg1/rod - leg2/barrel)"``."""
        from hexaload.model.bodies import pair_name

        shape = np.shape(self.limit)
        names = np.asarray(LIMIT_NAMES, dtype=object)[np.ravel(self.limit)].reshape(shape)
        out = np.empty(shape, dtype=object)
        for idx in np.ndindex(names.shape):
            name = names[idx]
            if self.limit[idx] == _INTERFERENCE and self.limit_pair[idx] >= 0:
                out[idx] = f"{name} ({pair_name(int(self.limit_pair[idx]))})"
            elif self.limit_leg[idx] > 0:
                out[idx] = f"{name} (leg {int(self.limit_leg[idx])})"
            else:
                out[idx] = name
        return out


_DEFAULT_SETTINGS = IndexSettings()


@functools.lru_cache(maxsize=32)
def _search_arrays(st: IndexSettings) -> tuple:
    """The kernel's settings arrays (read-only, cached per settings): azimuths (rad) and their
    weights, Gauss-Legendre nodes and weights, scan step (rad), refinement passes and the
    interior fractions of a pass."""
    phi = np.ascontiguousarray(st.azimuths())
    wphi = np.ascontiguousarray(st.azimuth_weights())
    gx, gw = np.polynomial.legendre.leggauss(st.gsi_nodes)
    step = math.radians(st.psi_scan_step_deg)
    tol = math.radians(st.psi_tol_deg)
    k = _SECTIONS
    n_iter = max(0, math.ceil(math.log(step / tol) / math.log(k + 1) - 1e-12))
    frac = np.arange(1, k + 1) / (k + 1)
    for a in (phi, wphi, gx, gw, frac):
        a.setflags(write=False)
    return phi, wphi, gx, gw, step, n_iter, frac


def compute_indices(
    designs, rig: Rig | None = None, settings: IndexSettings | None = None, *, rig_arrays=None
) -> Indices:
    """WSI, GSI, GLI, the WSI limit and the indices of SPEC §5a of one design or a batch.

    Parameters
    ----------
    designs : Design, array_like (..., 5) or Mechanism
        Genes in SPEC units, or a prepared mechanism (then ``rig`` and ``rig_arrays`` are
        ignored; its joints are used as they are). A mechanism marked ``symmetric=False``
        (measured or perturbed joints) is searched over the full circle; loads that break the
        symmetry (:meth:`Mechanism.symmetric_designs`) are searched on the sector as their six
        images under the symmetry.
    rig : Rig, optional
    settings : IndexSettings, optional
    rig_arrays : mapping of str to array_like, optional
        Rig parameters that differ design by design, as for
        :func:`~hexaload.model.geometry.mechanism`.

    Returns
    -------
    Indices
        Arrays of the designs' batch shape. A design's values do not depend on the other
        designs of the batch (bit for bit).
    """
    st = _DEFAULT_SETTINGS if settings is None else settings
    mech = designs if isinstance(designs, Mechanism) else mechanism(designs, rig, rig_arrays=rig_arrays)
    shape = mech.batch_shape
    n = int(np.prod(shape, dtype=int))
    _kernel = _compiled()
    outf = np.empty((n, _kernel.N_FLOAT_OUT))
    outi = np.empty((n, _kernel.N_INT_OUT), dtype=np.int64)
    limit_phi = np.empty(n)
    A, B, P = _kernel.pack_mechanism(mech)
    # The fundamental sector serves a design whose joints have the layout's symmetry (measured or
    # perturbed joints take the full circle); where its loads break the symmetry (an off-axis
    # centre of mass, a tilted gravity), the sector's poses carry the six images of the load
    # under the symmetry, which stand for the rest of the circle. The choice is per design, so
    # a design's values do not depend on its batch.
    sector = np.full(n, bool(st.use_symmetry and mech.symmetric))
    P[:, _kernel._NCASE] = np.where(sector & ~np.reshape(mech.symmetric_designs(), -1), 6.0, 1.0)
    for use_sector in (True, False):
        rows = np.flatnonzero(sector == use_sector)
        if rows.size == 0:
            continue
        grid = st if use_sector == st.use_symmetry else st.model_copy(update={"use_symmetry": use_sector})
        phi, wphi, gx, gw, step, n_iter, frac = _search_arrays(grid)
        contiguous = rows.size == n
        a_, b_, p_ = (A, B, P) if contiguous else (A[rows], B[rows], P[rows])
        of = outf if contiguous else np.empty((rows.size, _kernel.N_FLOAT_OUT))
        oi = outi if contiguous else np.empty((rows.size, _kernel.N_INT_OUT), dtype=np.int64)
        for start in range(0, rows.size, st.chunk_size):
            stop = min(start + st.chunk_size, rows.size)
            _kernel.indices_batch(
                a_[start:stop], b_[start:stop], p_[start:stop], phi, wphi, gx, gw, frac, step, n_iter,
                of[start:stop], oi[start:stop],
            )
        if not contiguous:
            outf[rows] = of
            outi[rows] = oi
        limit_phi[rows] = phi[oi[:, 1]]
    f = outf.reshape(shape + (_kernel.N_FLOAT_OUT,))
    i = outi.reshape(shape + (_kernel.N_INT_OUT,))
    arr = np.asarray  # 0-d arrays (not numpy scalars) for a single design, as every field
    return Indices(
        wsi_deg=arr(np.rad2deg(f[..., 0])),
        gsi_kn_per_um=arr(f[..., 1].copy()),
        gli=arr(f[..., 2].copy()),
        limit=arr(i[..., 0].astype(int)),
        limit_azimuth_deg=arr(np.rad2deg(limit_phi.reshape(shape))),
        limit_leg=arr(i[..., 2].astype(int)),
        peak_leg_force_n=arr(f[..., 3].copy()),
        min_lsi_kn_per_um=arr(f[..., 4].copy()),
        min_inverse_condition=arr(f[..., 5].copy()),
        home_height_mm=np.array(mech.home_height, dtype=float),
        min_leg_clearance_mm=arr(f[..., 6].copy()),
        peak_push_force_n=arr(f[..., 7].copy()),
        peak_pull_force_n=arr(f[..., 8].copy()),
        limit_pair=arr(i[..., 3].astype(int)),
        min_axial_stiffness_kn_per_um=arr(f[..., 9].copy()),
        min_buckling_margin=arr(f[..., 10].copy()),
    )


def workspace_boundary(design, rig: Rig | None = None, phi=None, settings: IndexSettings | None = None):
    """Reachable boundary ``psi_b(phi)`` of one design (SPEC §5), e.g. for Figure 2.

    Every ray is scanned from the pole to its first infeasible scan point and its bracket
    refined as in :func:`compute_indices`.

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
    st = _DEFAULT_SETTINGS if settings is None else settings
    if isinstance(design, Mechanism):
        if design.batch_shape != ():
            raise ValueError(f"workspace_boundary takes one design; got a batch of shape {design.batch_shape}")
        mech = design.reshape(1)
    else:
        mech = mechanism(np.asarray(design.to_array() if hasattr(design, "to_array") else design)[None, :], rig)
    if phi is None:
        phi = np.deg2rad(np.arange(0.0, 360.0, st.phi_step_deg))
    phi = np.ascontiguousarray(np.asarray(phi, dtype=float).ravel())
    _, _, _, _, step, n_iter, frac = _search_arrays(st)
    _kernel = _compiled()
    A, B, P = _kernel.pack_mechanism(mech)
    psi_b = np.empty((1, phi.size))
    lim = np.empty((1, phi.size), dtype=np.int64)
    _kernel.boundary_batch(A, B, P, phi, frac, step, n_iter, psi_b, lim)
    lim = lim.astype(int)
    if not mech.has_home[0]:
        lim = np.full_like(lim, _NOHOME)
    return psi_b[0], lim[0]


def evaluate_loading_poses(mech: Mechanism, psi, phi) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The search kernel's decisions at loading poses, for testing it against ``check_poses``.

    Parameters
    ----------
    mech : Mechanism
        Batch shape ``(d,)``.
    psi, phi : array_like, rad, shape (d, m)

    Returns
    -------
    code : ndarray of int, shape (d, m)
        Index into :data:`CONSTRAINTS` of the first violated constraint, -1 when feasible.
    leg : ndarray of int, shape (d, m)
        Leg (1..6) violating that constraint, 0 for none or the singularity; for
        ``leg_interference`` the body pair plus one (1..72).
    lli : ndarray, shape (d, m)
        LLI where the cheap (non-singularity) tests pass, NaN elsewhere.
    """
    if len(mech.batch_shape) != 1:
        raise ValueError(f"mech must have a batch shape (d,), got {mech.batch_shape}")
    psi, phi = np.broadcast_arrays(np.asarray(psi, dtype=float), np.asarray(phi, dtype=float))
    psi, phi = np.ascontiguousarray(psi), np.ascontiguousarray(phi)
    if psi.ndim != 2 or psi.shape[0] != mech.batch_shape[0]:
        raise ValueError(f"psi and phi must have shape ({mech.batch_shape[0]}, m), got {psi.shape}")
    _kernel = _compiled()
    A, B, P = _kernel.pack_mechanism(mech)
    code = np.empty(psi.shape, dtype=np.int64)
    leg = np.empty(psi.shape, dtype=np.int64)
    lli = np.empty(psi.shape)
    _kernel.poses_batch(A, B, P, psi, phi, code, leg, lli)
    return code.astype(int), leg.astype(int), lli
