"""Compiled per-pose kernel of the index search (numba): WSI, GSI, GLI and the SPEC §5a and §11 indices.

This is the one implementation of the search used by :func:`hexaload.model.compute_indices`
and :func:`hexaload.model.workspace_boundary`; the batched numpy functions of
:mod:`hexaload.model.feasibility`, :mod:`~hexaload.model.statics` and the dense-grid tests are
its independent references. Everything here is single-threaded and evaluates one design at a
time, so a design's results never depend on the other designs of a batch.

Per-design inputs are packed by :func:`pack_mechanism`: joints ``A`` and ``B`` of shape
``(n, 6, 3)`` and the scalars of each design in the columns ``_L ... _EIR`` of ``P`` (n, 85).
The arithmetic of the leg vectors and of the cheap tests follows the former numpy search
operation for operation, so that its decisions (and hence the WSI) are reproduced bit for bit.

Feasibility codes: -1 feasible, 0..5 the index into
:data:`~hexaload.model.feasibility.CONSTRAINTS` of the first violated constraint; legs 1..6 (0
when the constraint is not a leg constraint); for ``leg_interference`` the "leg" is the body
pair (1..72, :data:`hexaload.model.bodies.PAIRS` plus one).

Legs with a body (SPEC §11.1): the 13 capsules of :mod:`hexaload.model.bodies`; a pair's
distance is Ericson's closest points of two segments (plus, for nearly parallel segments, the
four endpoint-to-segment distances). A pair of legs is skipped when the distance of the two
whole leg axes, less the larger radii, already exceeds what is looked for. Gravity (§11.2):
the weight wrench ``W_g`` is a second right-hand side of the batched SVD, so the leg forces
``f F_n - F_g`` (push) and ``-f F_n - F_g`` (pull) come from the same decomposition as the
transmission index.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from hexaload.model.feasibility import LENGTH_RTOL
from hexaload.model.geometry import Mechanism

__all__ = [
    "N_FLOAT_OUT",
    "N_INT_OUT",
    "boundary_batch",
    "indices_batch",
    "inverse_condition_batch",
    "pack_mechanism",
    "poses_batch",
]

# columns of the per-design parameter array P
_L = 0  # rod length
_SL = 1  # rod_sign * rod length
_R = 2  # platform radius
_LMIN = 3  # l_min * (1 - LENGTH_RTOL)
_LMAX = 4  # l_max * (1 + LENGTH_RTOL)
_CU = 5  # cos u_joint_max
_CS = 6  # cos s_joint_max
_THR = 7  # min_inverse_condition
_EA = 8  # leg rigidity, N
_F = 9  # test force, N
_PSIMAX = 10  # psi_search_max, rad
_Q0 = 11  # specimen point Q (x, y, z); z is NaN without a home pose
_Q1 = 12
_Q2 = 13
_BODY = 14  # 1.0 when a diameter is set: interference is a feasibility condition
_CLEAR = 15  # leg_clearance, mm
_C = 16  # barrel length, mm
_RB = 17  # barrel, rod and loading-rod radii, mm
_RR = 18
_RL = 19
_FIT = 20  # -1.0 when the bodies fit the design, else the LIMIT_NAMES code of why not
_GX = 21  # gravity, m/s^2
_GY = 22
_GZ = 23
_M = 24  # moving mass, kg, and its centre (platform frame, mm)
_CMX = 25
_CMY = 26
_CMZ = 27
_MB = 28  # barrel mass (kg) and centre (mm from B_i); rod mass and centre (mm from A_i)
_CB = 29
_MR = 30
_CR = 31
_MASS = 32  # 1.0 when any mass is set
_SENSE = 33  # test_force_sense: 0 push, 1 pull, 2 both
_NCASE = 34  # load cases of the weight searched (1, or 6 on the sector with loads off the symmetry)
_CASES = 35  # case k: gravity (3) and moving centre of mass (3) at _CASES + 6 k
_HYD = 71  # 1.0 for leg_model = "hydraulic"
_E = 72  # Young's modulus, N/mm^2
_CJ = 73  # compliance of both joints in series, mm/N (0: rigid)
_BETA = 74  # oil bulk modulus, N/mm^2
_V0 = 75  # dead volume per chamber, mm^3
_STROKE = 76  # stroke, mm
_L0 = 77  # l_min, mm (exact; _LMIN holds it with the tolerance of the length test)
_AB = 78  # barrel wall, rod, piston and annulus areas, mm^2
_AR = 79
_AP = 80
_AA = 81
_SERIES = 82  # loading rod and load cell compliance in series, mm/N
_EIB = 83  # bending rigidities of barrel and rod, N mm^2 (both > 0: buckling is computed)
_EIR = 84
_NCHEB = 16  # Chebyshev nodes of the P_cr table the ranking table is built from (per design)
_NCAND = 16  # (pose, leg) candidates of the least buckling margin refined by the exact root
_NBINS = 64  # bins of the ranking table of P_cr (a cubic on each)
_NP = 85

#: Columns of the float output of :func:`indices_batch` beyond the SPEC §5a and §11.1-11.2 ones:
#: min axial stiffness at Q (kN/um) and min buckling margin.
_OUT_AXIAL = 9
_OUT_MARGIN = 10
#: The symmetry group of the joint layout (SPEC §1): rotations by -120 k deg about e_z, and those
#: followed by the mirror y -> -y. The configuration at azimuth +/-phi + 120 k is the one at phi
#: moved by such a map, so the weight of a load (g, c_m) there acts as the weight of the load
#: (T g, T c_m) at phi: the peaks of the full circle are those of the sector under the six loads.
_SYMMETRY_MAPS = tuple(
    m @ np.array([[np.cos(a), -np.sin(a), 0.0], [np.sin(a), np.cos(a), 0.0], [0.0, 0.0, 1.0]])
    for m in (np.eye(3), np.diag([1.0, -1.0, 1.0]))
    for a in np.deg2rad([0.0, -120.0, -240.0])
)
#: The same maps stacked, shape (6, 3, 3).
_SYMMETRY_MAP_STACK = np.stack(_SYMMETRY_MAPS)

_INTERF = 4
_SINGULAR = 5
_CAP = 6  # LIMIT_NAMES index of "psi_search_max"
_NOHOME = 7  # LIMIT_NAMES index of "no_home_pose"
_BARREL = 8  # LIMIT_NAMES index of "barrel_too_long"
_NESTING = 9  # LIMIT_NAMES index of "diameters_not_nested"
_SENSES = {"push": 0.0, "pull": 1.0, "both": 2.0}
_ONES6 = np.ones(6)

#: Columns of the float output of :func:`indices_batch`: WSI (rad), GSI (kN/um), GLI, peak leg
#: force (N), min LSI (kN/um), min inverse condition, min leg clearance (mm), peak push and
#: peak pull force (N), min axial stiffness at Q (kN/um), min buckling margin.
N_FLOAT_OUT = 11
#: Columns of the integer output: limit code, index of the limit azimuth, limit leg, limit
#: body pair (-1 when the limit is not ``leg_interference``).
N_INT_OUT = 4

#: Relative margin by which a bound on sigma_min/sigma_max must clear the singularity
#: threshold before it decides without the exact singular values.
_BOUND_MARGIN = 1e-12
#: Matrices per block of a batch (:func:`_batch_alloc`).
_BLOCK = 64
#: One-sided Jacobi SVD: columns count as orthogonal when |a_p . a_q| <= tol |a_p| |a_q|.
_JACOBI_TOL = 1e-14
#: Sweeps before the first convergence check, and the most sweeps (never reached in tests).
_JACOBI_MIN_SWEEPS = 4
_JACOBI_MAX_SWEEPS = 40
_N_PER_MM_PER_KN_PER_UM = 1e6
#: Below this sin^2 of the angle between two segments, their four endpoint-to-segment
#: distances are taken as well (the closest points of nearly parallel segments are ill-posed).
_NEAR_PARALLEL = 1e-6

#: Compiled once and cached on disk; IEEE division (x / 0 is inf, not an exception).
_jit = njit(cache=True, error_model="numpy")
#: The same for a function that allocates nothing: no reference counting of its array arguments
#: (its callers hold them). Numba counts references around every call of a function with
#: arrays as arguments and several returns (two atomic updates per array, about 10 ns each on
#: this machine, measured), which the per-pose functions paid thousands of times per design.
_leaf = njit(cache=True, error_model="numpy", _nrt=False)
#: The same, inlined where it is called (numba's own inlining, before LLVM): a small function
#: called at every pose. A call passes each array argument as a struct of 7-9 words on the
#: stack; inlining these saves about 15 % of the kernel's time (measured; inlining the
#: clearance search as well made it slower and the compile 60 % longer).
_inline = njit(cache=True, error_model="numpy", _nrt=False, inline="always")


def pack_mechanism(mech: Mechanism) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The kernel's inputs of a mechanism, its designs flattened to ``n`` (C order).

    Returns
    -------
    A, B : ndarray, shape (n, 6, 3)
        Platform joints (moving frame) and base joints.
    P : ndarray, shape (n, 85)
        Per-design scalars (see the module constants). One load case (``_NCASE``): the caller
        sets 6 for a design searched on the sector whose loads break the symmetry.
    """
    from hexaload.model.design import leg_sizes_nest

    flat = lambda v: np.reshape(v, -1)  # noqa: E731
    L = flat(mech.rod_length)
    P = np.empty((L.size, _NP))
    P[:, _L] = L
    P[:, _SL] = mech.rod_sign * L
    P[:, _R] = flat(mech.platform_radius)
    P[:, _LMIN] = flat(mech.l_min) * (1 - LENGTH_RTOL)
    P[:, _LMAX] = flat(mech.l_max) * (1 + LENGTH_RTOL)
    P[:, _CU] = flat(mech.cos_u_max)
    P[:, _CS] = flat(mech.cos_s_max)
    P[:, _THR] = flat(mech.min_inverse_condition)
    P[:, _EA] = flat(mech.leg_rigidity)
    P[:, _F] = flat(mech.test_force)
    P[:, _PSIMAX] = flat(mech.psi_search_max)
    P[:, _Q0 : _Q2 + 1] = np.reshape(mech.specimen_point, (-1, 3))
    P[:, _BODY] = flat(mech.has_body).astype(float)
    P[:, _CLEAR] = flat(mech.leg_clearance)
    barrel = flat(mech.barrel_length)
    P[:, _C] = barrel
    P[:, _RB] = flat(mech.barrel_radius)
    P[:, _RR] = flat(mech.rod_radius)
    P[:, _RL] = flat(mech.loading_rod_radius)
    nested = flat(leg_sizes_nest(2 * mech.barrel_radius, mech.rig_value("bore_diameter"), 2 * mech.rod_radius))
    P[:, _FIT] = np.where(~(barrel < flat(mech.l_min)), _BARREL, np.where(nested, -1.0, _NESTING))
    P[:, _GX : _GZ + 1] = np.reshape(mech.gravity, (-1, 3))
    P[:, _M] = flat(mech.moving_mass)
    P[:, _CMX : _CMZ + 1] = np.reshape(mech.moving_com, (-1, 3))
    P[:, _MB] = flat(mech.barrel_mass)
    P[:, _CB] = flat(mech.barrel_com)
    P[:, _MR] = flat(mech.rod_mass)
    P[:, _CR] = flat(mech.rod_com)
    P[:, _MASS] = flat(mech.has_mass).astype(float)
    P[:, _SENSE] = _SENSES[mech.force_sense]
    P[:, _NCASE] = 1.0
    cases = np.zeros((L.size, len(_SYMMETRY_MAPS), 2, 3))
    if np.any(P[:, _MASS] > 0.0):  # the load cases are read only for a rig with masses
        g = np.reshape(mech.gravity, (-1, 3))[:, None, :]
        c = np.reshape(mech.moving_com, (-1, 3))[:, None, :]
        # elementwise, not a matmul, whose rounding would depend on the batch size
        T = _SYMMETRY_MAP_STACK[None]
        cases[:, :, 0] = T[..., 0] * g[..., 0, None] + T[..., 1] * g[..., 1, None] + T[..., 2] * g[..., 2, None]
        cases[:, :, 1] = T[..., 0] * c[..., 0, None] + T[..., 1] * c[..., 1, None] + T[..., 2] * c[..., 2, None]
    P[:, _CASES : _CASES + 6 * len(_SYMMETRY_MAPS)] = cases.reshape(L.size, -1)
    # stiffness as the specimen sees it and buckling (SPEC §11.3-11.4)
    from hexaload.model.legs import leg_sections, series_compliance

    sec = {k: flat(v) for k, v in leg_sections(mech).items()}
    P[:, _HYD] = 1.0 if mech.leg_model == "hydraulic" else 0.0
    P[:, _E] = flat(mech.rig_value("youngs_modulus"))
    joints = np.zeros(L.size)
    for name in ("u_joint_stiffness", "s_joint_stiffness"):
        k_ = flat(mech.rig_value(name)) * _N_PER_MM_PER_KN_PER_UM
        joints += np.where(k_ > 0, 1.0 / np.where(k_ > 0, k_, 1.0), 0.0)
    P[:, _CJ] = joints
    P[:, _BETA] = flat(mech.rig_value("oil_bulk_modulus"))
    P[:, _V0] = flat(mech.rig_value("dead_volume"))
    P[:, _STROKE] = flat(mech.designs[..., 4])
    P[:, _L0] = flat(mech.l_min)
    P[:, _AB] = sec["A_b"]
    P[:, _AR] = sec["A_r"]
    P[:, _AP] = sec["A_p"]
    P[:, _AA] = sec["A_a"]
    P[:, _SERIES] = flat(series_compliance(mech))
    P[:, _EIB] = sec["EI_b"]
    P[:, _EIR] = sec["EI_r"]
    A = np.ascontiguousarray(np.reshape(mech.platform_joints, (-1, 6, 3)), dtype=float)
    B = np.ascontiguousarray(np.reshape(mech.base_joints, (-1, 6, 3)), dtype=float)
    return A, B, P


# ---------------------------------------------------------------------------------------------
# one pose


@_jit
def _design_work(nphi, kmax):
    """Per-design scratch of :func:`_design_indices` for ``nphi`` azimuths and up to ``kmax``
    scan rings, allocated once per batch so that the design's function allocates nothing (it
    is compiled without reference counting): the buckling candidates (``_NCAND``, 3); per ray
    its code, leg and batch slot (3, nphi); per ring its eight extremes (8, kmax); per slot its
    LSI and clearance (2, nphi); per ray its bracket (2, nphi) and whether it is refined."""
    return (
        np.empty((_NCAND, 3)),
        np.empty((3, nphi), dtype=np.int64),
        np.empty((8, max(kmax, 1))),
        np.empty((2, nphi)),
        np.empty((2, nphi)),
        np.empty(nphi, dtype=np.bool_),
    )


@_inline
def _frame(c, s, C, S):
    """R = Rz(phi) Ry(psi) Rz(-phi) at ``(cos psi, sin psi, cos phi, sin phi) = (c, s, C, S)``:
    its columns ``(r00, r10, r20)``, ``(r01, r11, r21)`` and ``n = (n0, n1, n2)``."""
    cm1 = c - 1.0
    r00 = 1.0 + C * C * cm1
    r10 = C * S * cm1
    r20 = -C * s
    r01 = C * S * cm1
    r11 = 1.0 + S * S * cm1
    r21 = -S * s
    return r00, r10, r20, r01, r11, r21, C * s, S * s, c


@_inline
def _rotated(ax, ay, az, r00, r10, r20, r01, r11, r21, n0, n1, n2):
    """``R a`` for the frame of :func:`_frame`."""
    return ax * r00 + ay * r01 + az * n0, ax * r10 + ay * r11 + az * n1, ax * r20 + ay * r21 + az * n2


@_inline
def _legs(c, s, C, S, a, b, P, V, RA, length, nvec, Rm):
    """Leg vectors ``V``, ``R a_i`` (``RA``), lengths, the direction ``n`` and ``R`` (``Rm``) at
    the pose with ``(cos psi, sin psi, cos phi, sin phi) = (c, s, C, S)``."""
    r00, r10, r20, r01, r11, r21, n0, n1, n2 = _frame(c, s, C, S)
    nvec[0] = n0
    nvec[1] = n1
    nvec[2] = n2
    Rm[0, 0] = r00
    Rm[1, 0] = r10
    Rm[2, 0] = r20
    Rm[0, 1] = r01
    Rm[1, 1] = r11
    Rm[2, 1] = r21
    Rm[0, 2] = n0
    Rm[1, 2] = n1
    Rm[2, 2] = n2
    sl = P[_SL]
    px = P[_Q0] - sl * n0
    py = P[_Q1] - sl * n1
    pz = P[_Q2] - sl * n2
    for i in range(6):
        rax, ray, raz = _rotated(a[i, 0], a[i, 1], a[i, 2], r00, r10, r20, r01, r11, r21, n0, n1, n2)
        vx = rax + px - b[i, 0]
        vy = ray + py - b[i, 1]
        vz = raz + pz - b[i, 2]
        RA[i, 0] = rax
        RA[i, 1] = ray
        RA[i, 2] = raz
        V[i, 0] = vx
        V[i, 1] = vy
        V[i, 2] = vz
        length[i] = math.sqrt(vx * vx + vy * vy + vz * vz)


@_leaf
def _batch_put_ring(work, nb, c, s, cphi, sphi, a, b, P):
    """Put the poses ``(psi, phi_k)`` (``c, s = cos psi, sin psi``; ``cphi``, ``sphi`` of the
    first ``nb`` azimuths) into slots 0..nb-1 of a batch as :func:`_legs` and
    :func:`_batch_put_pose` would, the fields that :func:`_batch_lsi` reads (the legs' vectors,
    ``n``, the lengths), in passes over each block's lanes: the frames first (into the rows of
    ``R a_i``, not needed here), then leg by leg with its joints in locals (a pass vectorises
    only with few arrays to check for overlap)."""
    W = work[0]
    y = work[1]
    G = work[12]
    lens = work[15]
    work[10][0] = 0
    work[10][1] = 0
    B = _BLOCK
    sl = P[_SL]
    q0 = P[_Q0]
    q1 = P[_Q1]
    q2 = P[_Q2]
    for blk in range((nb + B - 1) // B):
        Wb = W[blk * 36 * B : (blk + 1) * 36 * B]
        yb = y[blk * 6 * B : (blk + 1) * 6 * B]
        Gb = G[blk * 27 * B : (blk + 1) * 27 * B]
        lb = lens[blk * 6 * B : (blk + 1) * 6 * B]
        cb = cphi[blk * B : blk * B + B]
        sb = sphi[blk * B : blk * B + B]
        n = min(B, nb - blk * B)
        for kk in range(n):
            r00, r10, r20, r01, r11, r21, n0, n1, n2 = _frame(c, s, cb[kk], sb[kk])
            Gb[9 * B + kk] = r00
            Gb[10 * B + kk] = r10
            Gb[11 * B + kk] = r20
            Gb[12 * B + kk] = r01
            Gb[13 * B + kk] = r11
            Gb[14 * B + kk] = r21
            Gb[15 * B + kk] = q0 - sl * n0
            Gb[16 * B + kk] = q1 - sl * n1
            Gb[17 * B + kk] = q2 - sl * n2
            yb[kk] = n0
            yb[B + kk] = n1
            yb[2 * B + kk] = n2
            yb[3 * B + kk] = 0.0
            yb[4 * B + kk] = 0.0
            yb[5 * B + kk] = 0.0
        for i in range(6):
            ax = a[i, 0]
            ay = a[i, 1]
            az = a[i, 2]
            bx = b[i, 0]
            by = b[i, 1]
            bz = b[i, 2]
            for kk in range(n):
                rax, ray, raz = _rotated(
                    ax, ay, az, Gb[9 * B + kk], Gb[10 * B + kk], Gb[11 * B + kk], Gb[12 * B + kk], Gb[13 * B + kk],
                    Gb[14 * B + kk], yb[kk], yb[B + kk], yb[2 * B + kk],
                )
                vx = rax + Gb[15 * B + kk] - bx
                vy = ray + Gb[16 * B + kk] - by
                vz = raz + Gb[17 * B + kk] - bz
                Wb[6 * i * B + kk] = vx
                Wb[(6 * i + 1) * B + kk] = vy
                Wb[(6 * i + 2) * B + kk] = vz
                lb[i * B + kk] = math.sqrt(vx * vx + vy * vy + vz * vz)


@_inline
def _cheap(P, V, length, nvec):
    """First violated non-singularity constraint (-1: none) and its first leg (1..6)."""
    lmin = P[_LMIN]
    lmax = P[_LMAX]
    cu = P[_CU]
    cs = P[_CS]
    # the comparisons are written as "not (ok)" so that NaN counts as a violation
    for i in range(6):
        if not (length[i] >= lmin):
            return 0, i + 1
    for i in range(6):
        if not (length[i] <= lmax):
            return 1, i + 1
    for i in range(6):
        if not (V[i, 2] >= cu * length[i]):
            return 2, i + 1
    n0 = nvec[0]
    n1 = nvec[1]
    n2 = nvec[2]
    for i in range(6):
        if not (V[i, 0] * n0 + V[i, 1] * n1 + V[i, 2] * n2 >= cs * length[i]):
            return 3, i + 1
    return -1, 0


@_inline
def _leg_k(P, li):
    """Axial stiffness of a leg of length ``li`` under the rig's leg model, N/mm (SPEC §11.3)."""
    if not (P[_HYD] > 0.0):
        return P[_EA] / li
    return _hydraulic_k(
        li, P[_C], P[_E] * P[_AB], P[_E] * P[_AR], P[_L0], P[_AP], P[_AA], P[_BETA], P[_V0], P[_STROKE], P[_CJ]
    )


@_inline
def _hydraulic_k(li, c, eab, ear, l0, Ap, Aa, beta, v0, stroke, cj):
    """The hydraulic leg's axial stiffness (N/mm) at length ``li``: barrel (``c``, ``E A_b``),
    rod (``E A_r``), the oil columns of the piston (``Ap``) and annulus (``Aa``) sides over the
    piston's position ``li - l0`` of ``stroke``, with dead volume ``v0`` each, and the joints'
    compliance ``cj`` in series (SPEC §11.3); the rig's scalars as arguments, so that a pass
    over a batch reads them once."""
    x = li - l0
    koil = beta * (Ap * Ap / (Ap * x + v0) + Aa * Aa / (Aa * (stroke - x) + v0))
    return 1.0 / (c / eab + (li - c) / ear + 1.0 / koil + cj)


@_inline
def _lsi(P, V, length, nvec):
    """LSI = sum_i k_i (s_i . n)^2 in kN/um (k_i of the rig's leg model)."""
    total = 0.0
    if P[_HYD] > 0.0:
        for i in range(6):
            c = (V[i, 0] * nvec[0] + V[i, 1] * nvec[1] + V[i, 2] * nvec[2]) / length[i]
            total += _leg_k(P, length[i]) * c * c
    else:
        ea = P[_EA]
        for i in range(6):
            c = (V[i, 0] * nvec[0] + V[i, 1] * nvec[1] + V[i, 2] * nvec[2]) / length[i]
            total += ea / length[i] * c * c
    return total / _N_PER_MM_PER_KN_PER_UM


@_leaf
def _buckling_g(lam, alpha, beta, isb, isr):
    """The pole-free buckling function of SPEC §11.4 divided by lam = sqrt(P)."""
    return math.sin(alpha * lam) * math.cos(beta * lam) * isr + math.sin(beta * lam) * math.cos(alpha * lam) * isb


@_leaf
def _critical_load(EIb, EIr, c, b):
    """Euler load of a pinned-pinned stepped column (barrel c, EIb; rod b, EIr), N.

    The smallest root of the pole-free form in lam = sqrt(P), which lies in
    ``[pi sqrt(EI_min) / l, pi sqrt(EI_max) / l]``: scanned there in steps of an eighth of the
    half-period ``pi / (alpha + beta)`` of its fastest term to the first sign change, then
    refined by the Illinois variant of regula falsi. A uniform column gives pi^2 EI / l^2.
    """
    l_ = c + b
    if EIb == EIr:
        return math.pi * math.pi * EIb / (l_ * l_)
    sb = math.sqrt(EIb)
    sr = math.sqrt(EIr)
    alpha = c / sb
    beta = b / sr
    isb = 1.0 / sb
    isr = 1.0 / sr
    lam = math.pi * min(sb, sr) / l_ * (1.0 - 1e-9)
    top = math.pi * max(sb, sr) / l_ * (1.0 + 1e-9)
    h = math.pi / (8.0 * (alpha + beta))
    a = lam
    fa = _buckling_g(a, alpha, beta, isb, isr)
    bb = top
    fb = _buckling_g(top, alpha, beta, isb, isr)
    while lam < top:
        nxt = min(lam + h, top)
        fn = _buckling_g(nxt, alpha, beta, isb, isr)
        if fn <= 0.0:
            bb = nxt
            fb = fn
            break
        lam = nxt
        a = lam
        fa = fn
    if fb == 0.0:
        return bb * bb
    side = 0
    x = bb
    for _ in range(200):
        x_new = (a * fb - bb * fa) / (fb - fa)
        fx = _buckling_g(x_new, alpha, beta, isb, isr)
        done = abs(x_new - x) <= 1e-15 * x_new
        x = x_new
        if fx == 0.0 or done:
            break
        if fx > 0.0:
            a = x
            fa = fx
            if side == 1:
                fb *= 0.5
            side = 1
        else:
            bb = x
            fb = fx
            if side == -1:
                fa *= 0.5
            side = -1
    return x * x


@_leaf
def _buckling_table(P, nodes, values, q):
    """The table the legs' critical loads are ranked by (sampled on bins by
    :func:`_table_bins`): the Chebyshev series of ``1 / sqrt(P_cr)`` (proportional to an
    effective length) in ``u = log(l - c)`` over the design's leg-length
    interval, from its values at the Chebyshev-Lobatto points (``values`` out: the series'
    coefficients; ``nodes[0:2]`` out: the interval's ends in u). Returns the interval ``(lo, hi)``
    in ``l``, or ``(0, 0)`` when the leg sizes are not set. The interval runs from halfway
    between the barrel's length and l_min to 5 % of the stroke beyond l_max. ``P_cr`` rises
    steeply as the rod part shortens (the barrel takes over), hence the logarithm; the table is
    within about 1e-3 of the root (measured 2e-3 at worst, with a barrel of 0.98 l_min) and only
    ranks the candidates, whose margins :func:`_refined_margin` then takes from the exact root.
    ``q`` is scratch of ``values.size``."""
    if not (P[_EIB] > 0.0 and P[_EIR] > 0.0):
        return 0.0, 0.0
    c = P[_C]
    lo = 0.5 * (c + P[_L0])
    hi = P[_L0] + 1.05 * P[_STROKE]
    ul = math.log(lo - c)
    uh = math.log(hi - c)
    n = values.size
    for j in range(n):
        u = 0.5 * (ul + uh) + 0.5 * (uh - ul) * math.cos(math.pi * j / (n - 1))
        q[j] = 1.0 / math.sqrt(_critical_load(P[_EIB], P[_EIR], c, math.exp(u)))
    for k in range(n):  # DCT-I: the interpolating series sum'' c_k T_k at the Lobatto points
        acc = 0.0
        for j in range(n):
            w = 0.5 if (j == 0 or j == n - 1) else 1.0
            acc += w * q[j] * math.cos(math.pi * j * k / (n - 1))
        values[k] = 2.0 * acc / (n - 1) * (0.5 if (k == 0 or k == n - 1) else 1.0)
    nodes[0] = ul
    nodes[1] = uh
    return lo, hi


@_leaf
def _chebyshev_critical(P, li, lo, hi, nodes, values):
    """The Chebyshev table's ``P_cr`` of a leg of length ``li`` (clamped to the table's interval):
    the series of ``1 / sqrt(P_cr)`` in ``log(l - c)`` summed by Clenshaw's recurrence."""
    x = math.log(min(max(li, lo), hi) - P[_C])
    t = (2.0 * x - nodes[0] - nodes[1]) / (nodes[1] - nodes[0])
    b1 = 0.0
    b2 = 0.0
    for k in range(values.size - 1, 0, -1):
        b0 = values[k] + 2.0 * t * b1 - b2
        b2 = b1
        b1 = b0
    q = values[0] + t * b1 - b2
    return 1.0 / (q * q)


@_leaf
def _table_bins(P, lo, hi, nodes, values, coef):
    """The P_cr table the legs are ranked by, on ``coef.size / 4`` equal bins of ``[lo, hi]``: in
    each bin ``q`` the cubic in ``x`` in [0, 1] through the Chebyshev table's ``1 / sqrt(P_cr)``
    at ``x = 0, 1/3, 2/3, 1`` (``coef[4 q : 4 q + 4]``, from the constant term up). The cubics
    follow the series to 2e-6 relative, 4e-4 in the first bins with a barrel of 0.98 l_min,
    where P_cr is steepest in l (measured); a look-up (:func:`_critical_at`) is then a few
    operations instead of a logarithm and a 16-term recurrence."""
    nb = coef.size // 4
    for q in range(nb):
        if not (hi > lo):
            for k in range(4):
                coef[4 * q + k] = 0.0
            continue
        y0 = 1.0 / math.sqrt(_chebyshev_critical(P, lo + (hi - lo) * q / nb, lo, hi, nodes, values))
        y1 = 1.0 / math.sqrt(_chebyshev_critical(P, lo + (hi - lo) * (q + 1.0 / 3.0) / nb, lo, hi, nodes, values))
        y2 = 1.0 / math.sqrt(_chebyshev_critical(P, lo + (hi - lo) * (q + 2.0 / 3.0) / nb, lo, hi, nodes, values))
        y3 = 1.0 / math.sqrt(_chebyshev_critical(P, lo + (hi - lo) * (q + 1) / nb, lo, hi, nodes, values))
        coef[4 * q] = y0
        coef[4 * q + 1] = 0.5 * (-11.0 * y0 + 18.0 * y1 - 9.0 * y2 + 2.0 * y3)
        coef[4 * q + 2] = 4.5 * (2.0 * y0 - 5.0 * y1 + 4.0 * y2 - y3)
        coef[4 * q + 3] = 4.5 * (-y0 + 3.0 * y1 - 3.0 * y2 + y3)


@_inline
def _critical_at(coef, li, lo, hi, scale):
    """The ranking table's ``P_cr`` (:func:`_table_bins`) of a leg of length ``li``, clamped to
    the table's interval ``[lo, hi]`` (``scale = nbins / (hi - lo)``)."""
    t = (min(max(li, lo), hi) - lo) * scale
    t = t if t > 0.0 else 0.0  # (NaN included)
    q = min(int(t), coef.size // 4 - 1)
    x = t - q
    o = 4 * q
    v = ((coef[o + 3] * x + coef[o + 2]) * x + coef[o + 1]) * x + coef[o]
    return 1.0 / (v * v)


@_inline
def _candidate_worst(cand):
    """The largest margin the buckling candidates keep (inf while a row is unused)."""
    w = cand[0, 0]
    for k in range(1, cand.shape[0]):
        w = max(w, cand[k, 0])
    return w


@_inline
def _push_candidate(cand, m, li, F, worst):
    """Keep ``(m, l, F)`` among the ``_NCAND`` smallest table margins in ``cand`` (rows: margin,
    leg length, leg force; unused rows hold inf), given the largest margin kept, ``worst``
    (:func:`_candidate_worst`); returns the largest margin kept then. A margin not below it
    is not kept, which costs the comparison only."""
    if not (m < worst):
        return worst
    w = 0
    for k in range(1, cand.shape[0]):
        if cand[k, 0] > cand[w, 0]:
            w = k
    cand[w, 0] = m
    cand[w, 1] = li
    cand[w, 2] = F
    return _candidate_worst(cand)


@_leaf
def _refined_margin(P, cand):
    """The least buckling margin of the candidates by the exact root (NaN without any)."""
    best = math.inf
    for k in range(cand.shape[0]):
        if not (cand[k, 0] < math.inf):
            continue
        if not (cand[k, 2] < math.inf):  # a pose whose Jacobian cannot be inverted
            best = 0.0
            continue
        li = cand[k, 1]
        best = min(best, _critical_load(P[_EIB], P[_EIR], P[_C], li - P[_C]) / cand[k, 2])
    return best if best < math.inf else math.nan


@_leaf
def _point_segment(x0, x1, x2, a0, a1, a2, u0, u1, u2, uu):
    """Distance from point x to the segment a + t u, t in [0, 1] (``uu = u . u > 0``)."""
    t = min(max(((x0 - a0) * u0 + (x1 - a1) * u1 + (x2 - a2) * u2) / uu, 0.0), 1.0)
    d0 = a0 + t * u0 - x0
    d1 = a1 + t * u1 - x1
    d2 = a2 + t * u2 - x2
    return math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)


@_inline
def _segment_terms(a0, a1, a2, u0, u1, u2, b0, b1, b2, v0, v1, v2):
    """The terms of the closest points of segments a + s u and b + t v (Ericson): r = a - b,
    A = u.u, E = v.v, B = u.v, C = u.r, F = v.r and the determinant A E - B^2."""
    r0 = a0 - b0
    r1 = a1 - b1
    r2 = a2 - b2
    A = u0 * u0 + u1 * u1 + u2 * u2
    E = v0 * v0 + v1 * v1 + v2 * v2
    B = u0 * v0 + u1 * v1 + u2 * v2
    Cc = u0 * r0 + u1 * r1 + u2 * r2
    F = v0 * r0 + v1 * r1 + v2 * r2
    return r0, r1, r2, A, E, B, Cc, F, A * E - B * B


@_inline
def _clamped_steps(r0, r1, r2, u0, u1, u2, v0, v1, v2, A, E, B, Cc, F, denom):
    """The distance at Ericson's closest points of two segments (:func:`_segment_distance`'s
    terms): the stationary ``s`` clamped, ``t`` for it clamped, ``s`` for that ``t`` clamped,
    ``t`` once more."""
    s = min(max((B * F - Cc * E) / denom, 0.0), 1.0) if denom > 0.0 else 0.0
    t = min(max((B * s + F) / E, 0.0), 1.0)
    s = min(max((B * t - Cc) / A, 0.0), 1.0)
    t = min(max((B * s + F) / E, 0.0), 1.0)
    d0 = r0 + s * u0 - t * v0
    d1 = r1 + s * u1 - t * v1
    d2 = r2 + s * u2 - t * v2
    return math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)


@_leaf
def _segment_distance(a0, a1, a2, u0, u1, u2, b0, b1, b2, v0, v1, v2):
    """Distance between the segments a + s u and b + t v (s, t in [0, 1]; u, v not zero).

    Ericson's closest points (Real-Time Collision Detection, 5.1.9): the stationary ``s``
    clamped, ``t`` for it clamped, ``s`` for that ``t`` clamped, and ``t`` once more; for nearly
    parallel segments (sin^2 of their angle below ``_NEAR_PARALLEL``) also the four
    endpoint-to-segment distances, which hold the minimum wherever it lies on an edge.
    """
    r0, r1, r2, A, E, B, Cc, F, denom = _segment_terms(a0, a1, a2, u0, u1, u2, b0, b1, b2, v0, v1, v2)
    if Cc >= 0.0 and F <= 0.0 and not (denom < _NEAR_PARALLEL * A * E):
        # both starts are the closest points (each segment leads away from the other's start;
        # the squared distance is convex): the steps below end at s = t = 0 with these bits
        return math.sqrt(r0 * r0 + r1 * r1 + r2 * r2)
    d = _clamped_steps(r0, r1, r2, u0, u1, u2, v0, v1, v2, A, E, B, Cc, F, denom)
    if denom < _NEAR_PARALLEL * A * E:
        d = min(d, _point_segment(a0, a1, a2, b0, b1, b2, v0, v1, v2, E))
        d = min(d, _point_segment(a0 + u0, a1 + u1, a2 + u2, b0, b1, b2, v0, v1, v2, E))
        d = min(d, _point_segment(b0, b1, b2, a0, a1, a2, u0, u1, u2, A))
        d = min(d, _point_segment(b0 + v0, b1 + v1, b2 + v2, a0, a1, a2, u0, u1, u2, A))
    return d


@_leaf
def _body_distance(a0, a1, a2, u0, u1, u2, b0, b1, b2, v0, v1, v2):
    """:func:`_segment_distance` for the leg bodies' pairs: the clamped steps multiply by the
    reciprocals of the determinant, E and A, formed at once, instead of dividing by them, so
    that the chain of four steps waits for no division (about -1.5 % on the 25 kN rig,
    measured). The closest points, and so the distance, may differ from
    :func:`_segment_distance`'s in the last bits (the distance is that of two points of the
    segments either way); the axis pairs keep the divisions, which keeps the default rig's
    clearance index as it was. Nearly parallel pairs are :func:`_segment_distance`'s."""
    r0, r1, r2, A, E, B, Cc, F, denom = _segment_terms(a0, a1, a2, u0, u1, u2, b0, b1, b2, v0, v1, v2)
    near = denom < _NEAR_PARALLEL * A * E
    if Cc >= 0.0 and F <= 0.0 and not near:
        return math.sqrt(r0 * r0 + r1 * r1 + r2 * r2)
    if near:
        return _segment_distance(a0, a1, a2, u0, u1, u2, b0, b1, b2, v0, v1, v2)
    iA = 1.0 / A
    iE = 1.0 / E
    iD = 1.0 / denom
    s = min(max((B * F - Cc * E) * iD, 0.0), 1.0)
    t = min(max((B * s + F) * iE, 0.0), 1.0)
    s = min(max((B * t - Cc) * iA, 0.0), 1.0)
    t = min(max((B * s + F) * iE, 0.0), 1.0)
    d0 = r0 + s * u0 - t * v0
    d1 = r1 + s * u1 - t * v1
    d2 = r2 + s * u2 - t * v2
    return math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)


_LANES = 32  # lanes of the axis pairs' segment distances of one pose (>= 21)


@_leaf
def _segment_distances(S, n):
    """Distances of ``n`` <= ``_LANES`` segment pairs at once: lane ``k`` of rows 0-2, 3-5, 6-8
    and 9-11 of the flat scratch ``S`` (row ``r`` at ``r * _LANES``) holds a, u, b, v of
    :func:`_segment_distance`, and row 12 gets the distance. One pass over the lanes with
    :func:`_segment_distance`'s operations and both of its ways (the starts as closest points,
    or the clamped steps) selected lane by lane, which the compiler vectorises; the nearly
    parallel pairs (flagged in row 13) are computed again by :func:`_segment_distance` itself.
    The distances are those of :func:`_segment_distance`, bit for bit."""
    L = _LANES
    Sb = S[: 15 * L]
    n = min(n, L)
    for kk in range(n):
        a0 = Sb[kk]
        a1 = Sb[L + kk]
        a2 = Sb[2 * L + kk]
        u0 = Sb[3 * L + kk]
        u1 = Sb[4 * L + kk]
        u2 = Sb[5 * L + kk]
        b0 = Sb[6 * L + kk]
        b1 = Sb[7 * L + kk]
        b2 = Sb[8 * L + kk]
        v0 = Sb[9 * L + kk]
        v1 = Sb[10 * L + kk]
        v2 = Sb[11 * L + kk]
        r0, r1, r2, A, E, B, Cc, F, denom = _segment_terms(a0, a1, a2, u0, u1, u2, b0, b1, b2, v0, v1, v2)
        near = denom < _NEAR_PARALLEL * A * E
        starts = (Cc >= 0.0) & (F <= 0.0) & (not near)
        d_starts = math.sqrt(r0 * r0 + r1 * r1 + r2 * r2)
        d = _clamped_steps(r0, r1, r2, u0, u1, u2, v0, v1, v2, A, E, B, Cc, F, denom)
        Sb[12 * L + kk] = d_starts if starts else d
        Sb[13 * L + kk] = 1.0 if near else 0.0
    for kk in range(n):
        if Sb[13 * L + kk] != 0.0:
            Sb[12 * L + kk] = _segment_distance(
                Sb[kk], Sb[L + kk], Sb[2 * L + kk], Sb[3 * L + kk], Sb[4 * L + kk], Sb[5 * L + kk],
                Sb[6 * L + kk], Sb[7 * L + kk], Sb[8 * L + kk], Sb[9 * L + kk], Sb[10 * L + kk], Sb[11 * L + kk],
            )


#: Layout of the clearance cache (per design): for each of the 72 body pairs its segment distance
#: when last computed, the drift sum of its two bodies then and the drift sum at which it must be
#: looked at again; the same for the 21 axis pairs (15 leg pairs, 6 legs with the loading rod);
#: the drifts (barrels, rods, pairs of leg axes, leg axes with the loading rod, the loading
#: rod); R, p and the shortest leg of the last pose; the platform joints' radius; the cutoff of
#: the last call and a valid flag.
_CACHE_D = 0
_CACHE_T = 72
_CACHE_TRIG = 144
_CACHE_AXD = 216
_CACHE_AXT = 237
_CACHE_AXTRIG = 258
_CACHE_DRIFT = 279  # barrels, rods, pairs of leg axes, leg axes with the loading rod, loading rod
_CACHE_R = 284  # 3 x 3
_CACHE_P = 293  # 3
_CACHE_LMIN = 296
_CACHE_RA = 297
_CACHE_CUT = 298
_CACHE_VALID = 299
_CACHE_SIZE = 300
#: Relative and absolute (mm) allowance for rounding in a pose step's bound on how far a joint moved.
_DRIFT_RTOL = 1e-9
_DRIFT_ATOL = 1e-9


def _pair_bodies() -> tuple[np.ndarray, np.ndarray]:
    from hexaload.model.bodies import PAIRS

    return np.ascontiguousarray(PAIRS[:, 0]), np.ascontiguousarray(PAIRS[:, 1])


#: The two bodies of each pair (:data:`hexaload.model.bodies.PAIRS`), as compiled constants.
_PAIR_X, _PAIR_Y = _pair_bodies()
#: The two legs of each axis pair (leg 6: the loading rod), in the order of the body pairs' groups.
_GROUP_I = np.array([i for i in range(6) for _ in range(i + 1, 6)] + list(range(6)), dtype=np.int64)
_GROUP_J = np.array([j for i in range(6) for j in range(i + 1, 6)] + [6] * 6, dtype=np.int64)


@_leaf
def _body_segment(P, b, V, length, nvec, x, out):
    """Start (``out[0:3]``) and direction (``out[3:6]``) of body ``x`` (0..12) at the pose whose
    legs are in ``V``; returns its radius."""
    if x == 12:
        sl = P[_SL]
        for k in range(3):
            u = sl * nvec[k]
            out[k] = P[_Q0 + k] - u  # P
            out[3 + k] = u  # Q - P
        return P[_RL]
    i = x // 2
    f = P[_C] / length[i]
    if x % 2 == 0:
        for k in range(3):
            out[k] = b[i, k]
            out[3 + k] = f * V[i, k]
        return P[_RB]
    for k in range(3):
        out[k] = b[i, k] + f * V[i, k]
        out[3 + k] = V[i, k] - f * V[i, k]
    return P[_RR]


@_leaf
def _clearance(P, b, V, length, nvec, Rm, cutoff, seg, lanes, cache):
    """Smallest clearance (mm) of the 72 body pairs at the pose whose legs are in ``V`` (and
    rotation in ``Rm``) and the pair (0..71) where it occurs, in the pair order of
    :mod:`hexaload.model.bodies`.

    Exact when it is below ``cutoff``; otherwise a value >= ``cutoff`` (inf, pair -1, when every
    pair was skipped). ``cache`` keeps each pair's distance from the pose where it was last
    computed, and the *drift* of each kind of body: the sum over the poses evaluated of a bound
    on how far any point of such a body moved. No pair's distance falls by more than the growth
    of its two bodies' drifts, so a pair whose clearance was ``e`` above the cutoff needs no look
    before they have grown by ``e`` (its trigger). Successive poses of a ring differ by a degree
    of azimuth, so at most poses only the pairs near the smallest clearance are computed again.
    The triggers hold while the cutoff does not grow (the callers' cutoffs are running minima; a
    larger one looks at every pair again). ``lanes`` is scratch of :func:`_segment_distances`,
    ``seg`` scratch (3, 7) for the two segments of a
    pair. Reset the cache (``cache[_CACHE_VALID] = 0``) at each design.

    A pose step's bound is the same for the six legs, from two numbers of the whole pose: every
    joint A_i moved by at most ``dA = |dp| + r_a |dR|_2`` (``r_a`` the largest ``|a_i|``;
    ``|dR|_2 = |dR|_F / sqrt 2`` for a difference of rotations), and every leg direction by at
    most ``|ds_i| <= 2 |dA_i| / (l_i + l_i') <= dA / l_min`` (the Dunkl-Williams inequality;
    ``l_min`` the shortest leg of both poses). Hence a barrel's points moved by at most
    ``c dA / l_min``, a rod's by ``max(c dA / l_min, dA)``, a leg axis's (B_i to A_i, or to the
    barrel's end at a leg shorter than the barrel) by ``dA`` (``2 dA + c dA / l_min`` when a leg
    of either pose is shorter than the barrel) and the loading rod's by ``|dp|`` (Q is fixed).
    Two segments whose points move by ``t a`` and ``t' b`` (t, t' in [0, 1] along each, from a
    fixed end) come closer by at most ``max(|a|, |b|, |a - b|)``, the largest value of the convex
    ``|t a - t' b|`` at a corner of the square; for two leg axes ``|a - b| = |dR (a_i - a_j)| <=
    2 r_a |dR|_2`` (the platform's translation cancels), so a pair of axes drifts by
    ``max(dA, 2 r_a |dR|_2)`` instead of ``2 dA``, and an axis with the loading rod by ``dA``
    (``|a - dp| = |dR a_i|``).

    Pairs are looked at in two levels: the 21 pairs of leg axes (and of each axis with the loading
    rod), whose distance less the larger radii bounds the clearances of their bodies, and the
    body pairs of the groups that come close. With every diameter 0 the axis pairs are the answer
    (the pair reported is then -1).
    """
    c = P[_C]
    sl = P[_SL]
    fresh = not (cache[_CACHE_VALID] > 0.0 and cutoff <= cache[_CACHE_CUT])
    dp2 = 0.0
    for k in range(3):
        x = P[_Q0 + k] - sl * nvec[k]
        dp2 += (x - cache[_CACHE_P + k]) * (x - cache[_CACHE_P + k])
        cache[_CACHE_P + k] = x
    dr2 = 0.0
    for q in range(3):
        for k in range(3):
            x = Rm[q, k]
            dr2 += (x - cache[_CACHE_R + 3 * q + k]) * (x - cache[_CACHE_R + 3 * q + k])
            cache[_CACHE_R + 3 * q + k] = x
    lm = length[0]
    for i in range(1, 6):
        lm = min(lm, length[i])
    if fresh:  # a new design, or a larger cutoff: look at every pair
        cache[_CACHE_VALID] = 1.0
        ra = 0.0
        for i in range(6):
            r2 = 0.0
            for k in range(3):
                x = b[i, k] + V[i, k] - cache[_CACHE_P + k]
                r2 += x * x
            ra = max(ra, math.sqrt(r2))
        cache[_CACHE_RA] = ra
        for k in range(5):
            cache[_CACHE_DRIFT + k] = 0.0
        for k in range(72):
            cache[_CACHE_D + k] = -math.inf
            cache[_CACHE_T + k] = 0.0
            cache[_CACHE_TRIG + k] = -math.inf
        for k in range(21):
            cache[_CACHE_AXD + k] = -math.inf
            cache[_CACHE_AXT + k] = 0.0
            cache[_CACHE_AXTRIG + k] = -math.inf
    else:
        dpp = (1.0 + _DRIFT_RTOL) * math.sqrt(dp2) + _DRIFT_ATOL
        rot = cache[_CACHE_RA] * math.sqrt(0.5 * dr2)
        da = (1.0 + _DRIFT_RTOL) * (math.sqrt(dp2) + rot) + _DRIFT_ATOL
        ml = min(lm, cache[_CACHE_LMIN])
        db = c * da / ml
        cache[_CACHE_DRIFT] += db
        cache[_CACHE_DRIFT + 1] += max(db, da)
        if ml >= c:  # every axis runs from B_i to A_i in both poses
            cache[_CACHE_DRIFT + 2] += max(da, (1.0 + _DRIFT_RTOL) * 2.0 * rot + _DRIFT_ATOL)
            cache[_CACHE_DRIFT + 3] += da
        else:
            h = 2.0 * da + db
            cache[_CACHE_DRIFT + 2] += 2.0 * h
            cache[_CACHE_DRIFT + 3] += h + dpp
        cache[_CACHE_DRIFT + 4] += dpp
    cache[_CACHE_LMIN] = lm
    cache[_CACHE_CUT] = cutoff
    d_barrel = cache[_CACHE_DRIFT]
    d_rod = cache[_CACHE_DRIFT + 1]
    drift_legs = cache[_CACHE_DRIFT + 2]
    drift_load = cache[_CACHE_DRIFT + 3]
    d_lrod = cache[_CACHE_DRIFT + 4]
    best = math.inf
    kbest = -1
    s1 = seg[0]
    s2 = seg[1]
    # Level 1: the 21 axis pairs, whose distances bound those of their bodies. With every
    # diameter 0 they are the answer; otherwise a group of body pairs is looked at only where its
    # axes come within the bodies' radii of the cutoff.
    body = P[_BODY] > 0.0
    rmax = max(P[_RB], P[_RR])
    radius = (P[_RB], P[_RR])
    reach_legs = 2.0 * rmax
    reach_load = rmax + P[_RL]
    # the axis pairs to look at: gathered against the cutoff, computed at once (a superset of
    # those below min(best, cutoff): a pair's distance less its reach is at least its bound, so
    # the extra ones change neither the least distance nor the groups of bodies looked at)
    L = _LANES
    lrod = seg[2]  # the loading rod's segment, once per pose
    _body_segment(P, b, V, length, nvec, 12, lrod)
    ng = 0
    for g in range(21):
        j = _GROUP_J[g]
        drift = drift_legs if j < 6 else drift_load
        reach = reach_legs if j < 6 else reach_load
        if drift < cache[_CACHE_AXTRIG + g]:
            continue
        bound = cache[_CACHE_AXD + g] - (drift - cache[_CACHE_AXT + g]) - reach
        if bound >= cutoff:
            continue
        i = _GROUP_I[g]
        # the leg's hull B_i -> B_i + max(1, c / l_i) V_i holds both its bodies (the barrel passes
        # A_i only at a leg shorter than the barrel, never at a feasible pose); the pair's lane
        # through a view from it (rows at constant offsets: no wrap-around fix per entry)
        col = lanes[ng:]
        hi = c / length[i] if length[i] < c else 1.0  # (max(1, c / l_i), the division only where needed)
        for q in range(3):
            col[q * L] = b[i, q]
            col[(3 + q) * L] = hi * V[i, q]
        if j < 6:
            hj = c / length[j] if length[j] < c else 1.0
            for q in range(3):
                col[(6 + q) * L] = b[j, q]
                col[(9 + q) * L] = hj * V[j, q]
        else:
            for q in range(6):
                col[(6 + q) * L] = lrod[q]
        col[14 * L] = g
        ng += 1
    # whole vectors only (the compiler's loop takes 4 lanes at a time and leaves the rest to
    # scalar code): copies of the first pair, not looked at
    npad = ng
    while npad % 4 != 0:
        for r in range(12):
            lanes[r * L + npad] = lanes[r * L]
        npad += 1
    _segment_distances(lanes, npad)
    for m in range(ng):
        g = int(lanes[14 * L + m])
        d = lanes[12 * L + m]
        j = _GROUP_J[g]
        drift = drift_legs if j < 6 else drift_load
        reach = reach_legs if j < 6 else reach_load
        thr = min(best, cutoff)
        cache[_CACHE_AXD + g] = d
        cache[_CACHE_AXT + g] = drift
        cache[_CACHE_AXTRIG + g] = drift + (d - reach - cutoff)
        if not body:
            if d < best:
                best = d
            continue
        if d - reach >= thr:
            continue
        # level 2: the group's body pairs
        k0 = 4 * g if g < 15 else 60 + 2 * (g - 15)
        for k in range(k0, k0 + (4 if g < 15 else 2)):
            x = _PAIR_X[k]
            y = _PAIR_Y[k]
            drift = (d_barrel if x % 2 == 0 else d_rod) + (d_lrod if y == 12 else (d_barrel if y % 2 == 0 else d_rod))
            if drift < cache[_CACHE_TRIG + k]:
                continue
            radii = radius[x % 2] + (P[_RL] if y == 12 else radius[y % 2])
            if cache[_CACHE_D + k] - (drift - cache[_CACHE_T + k]) - radii >= min(best, cutoff):
                continue
            _body_segment(P, b, V, length, nvec, x, s1)
            _body_segment(P, b, V, length, nvec, y, s2)
            d = _body_distance(s1[0], s1[1], s1[2], s1[3], s1[4], s1[5], s2[0], s2[1], s2[2], s2[3], s2[4], s2[5])
            cache[_CACHE_D + k] = d
            cache[_CACHE_T + k] = drift
            cache[_CACHE_TRIG + k] = drift + (d - radii - cutoff)
            d = d - radii
            if d < best:
                best = d
                kbest = k
    return best, kbest


@_leaf
def _interferes(P, b, V, length, nvec, Rm, seg, lanes, cache):
    """Interference test of a pose (SPEC §11.1): ``(True, pair)`` when a clearance is below
    ``leg_clearance`` on a rig with a body; ``(False, -1)`` otherwise."""
    if not (P[_BODY] > 0.0):
        return False, -1
    cl, kp = _clearance(P, b, V, length, nvec, Rm, P[_CLEAR], seg, lanes, cache)
    if not (cl >= P[_CLEAR]):
        return True, kp
    return False, -1


@_inline
def _normalised_jacobian(P, V, RA, length, Jn):
    """``J diag(1, 1, 1, 1/r, 1/r, 1/r)`` into ``Jn``; returns whether every entry is finite."""
    r = P[_R]
    finite = True
    for i in range(6):
        sx = V[i, 0] / length[i]
        sy = V[i, 1] / length[i]
        sz = V[i, 2] / length[i]
        rax = RA[i, 0]
        ray = RA[i, 1]
        raz = RA[i, 2]
        Jn[i, 0] = sx
        Jn[i, 1] = sy
        Jn[i, 2] = sz
        Jn[i, 3] = (ray * sz - raz * sy) / r
        Jn[i, 4] = (raz * sx - rax * sz) / r
        Jn[i, 5] = (rax * sy - ray * sx) / r
    for i in range(6):
        for j in range(6):
            if not math.isfinite(Jn[i, j]):
                finite = False
    return finite


@_leaf
def _invert(Jn, M, Inv):
    """Inverse of the 6x6 ``Jn`` into ``Inv`` by Gauss-Jordan elimination with partial pivoting.

    Returns False when a pivot vanishes or the inverse is not finite (``Inv`` then undefined).
    """
    for i in range(6):
        for j in range(6):
            M[i, j] = Jn[i, j]
            Inv[i, j] = 1.0 if i == j else 0.0
    for col in range(6):
        piv = col
        best = abs(M[col, col])
        for row in range(col + 1, 6):
            v = abs(M[row, col])
            if v > best:
                best = v
                piv = row
        if not (best > 0.0):
            return False
        if piv != col:
            for j in range(6):
                t = M[col, j]
                M[col, j] = M[piv, j]
                M[piv, j] = t
                t = Inv[col, j]
                Inv[col, j] = Inv[piv, j]
                Inv[piv, j] = t
        d = 1.0 / M[col, col]
        for j in range(6):
            M[col, j] *= d
            Inv[col, j] *= d
        for row in range(6):
            if row != col:
                f = M[row, col]
                if f != 0.0:
                    for j in range(6):
                        M[row, j] -= f * M[col, j]
                        Inv[row, j] -= f * Inv[col, j]
    for i in range(6):
        for j in range(6):
            if not math.isfinite(Inv[i, j]):
                return False
    return True


@_leaf
def _ratio_bounds(Jn, Inv):
    """Bounds ``lo <= sigma_min/sigma_max <= hi`` from ``t = |Jn|_F |Jn^-1|_F``.

    For 6x6 matrices ``rho + 1/rho + 4 <= t <= 3 (rho + 1/rho)`` (Cauchy-Schwarz and the
    convexity of the product in each squared singular value), so ``rho`` lies between the
    smaller roots of ``x + 1/x = t - 4`` and ``x + 1/x = t / 3``. The bounds are widened by a
    relative margin for rounding.
    """
    sa = 0.0
    sb = 0.0
    for i in range(6):
        for j in range(6):
            sa += Jn[i, j] * Jn[i, j]
            sb += Inv[i, j] * Inv[i, j]
    t = math.sqrt(sa * sb)
    g = t - 4.0
    lo = 2.0 / (g + math.sqrt(max(g * g - 4.0, 0.0)))
    g = t / 3.0
    hi = 2.0 / (g + math.sqrt(max(g * g - 4.0, 0.0)))
    return lo * (1.0 - _BOUND_MARGIN), min(hi * (1.0 + _BOUND_MARGIN), 1.0)


# ---------------------------------------------------------------------------------------------
# singular values of a batch of 6x6 matrices: one-sided Jacobi, vectorised over the batch


@_jit
def _batch_alloc(m):
    """Work arrays of :func:`_batch_svd` for up to ``m`` matrices.

    Blocked: matrix ``k`` is lane ``k % _BLOCK`` of block ``k // _BLOCK``, and a block's row
    ``r`` of an array of R rows per matrix holds its lanes contiguously at
    ``(k // _BLOCK) * R * _BLOCK + r * _BLOCK + k % _BLOCK`` (:func:`_at`). The distances
    between a block's rows are then constants, so that a loop over the lanes reading all six
    rows of two columns is vectorised by the compiler, which it is not for rows whose distance
    is a run-time batch size. Entry (i, j) of a matrix is row ``6 i + j``.
    """
    nblk = max(1, (m + _BLOCK - 1) // _BLOCK)
    mc = nblk * _BLOCK
    return (
        np.empty(36 * mc),  # W (36 rows), orthogonalised in place
        np.empty(6 * mc),  # y = V^T (n, 0), rotated with the columns (out: the forces F_n)
        np.empty(6 * mc),  # column norms squared
        np.empty(_BLOCK),  # per-pair scratch of a block: cos (sin, a_p . a_q and (|a_q|^2 - |a_p|^2) / 2 in 20-22)
        np.empty(mc),  # rho out
        np.empty(mc),  # max |F_i| out (unit force along n, no gravity)
        np.empty(36 * mc),  # y2: row 6 q + i = row i of Jn (W_g force, W_g moment / r) of load case q (not rotated;
        # put as the wrench itself, multiplied by Jn at the start of :func:`_batch_svd`)
        np.empty(mc),  # max |F_i| out with the test force and gravity
        np.empty(mc),  # max(0, max F_i) out: the largest push
        np.empty(mc),  # max(0, max -F_i) out: the largest pull
        np.zeros(2, dtype=np.int64),  # load cases held in y2; 1 when P_cr and lengths are held
        np.ones(6 * mc),  # leg axial stiffnesses k_i, N/mm (6 rows)
        np.empty(27 * mc),  # rows 0-8: R (row 3 q + c = R[q, c]); rows 9-26: R a_i (row 9 + 3 i + c)
        np.empty(mc),  # out: sum_i F_i^2 / k_i, the compliance along n at P, mm/N
        np.empty(mc),  # out: min P_cr,i / F_i over the compressed legs by the table (inf: none)
        np.empty(6 * mc),  # leg lengths, mm (6 rows)
        np.empty(mc),  # out: that leg's length
        np.empty(mc),  # out: and its force
        np.empty(mc),  # 1 where an entry of Jn is not finite (:func:`_batch_prepare`), else 0
        np.empty(12 * mc),  # scratch: each leg's least and largest weight force over the load cases (12 rows)
        # per-pair scratch of a block: sin, a_p . a_q, (|a_q|^2 - |a_p|^2) / 2 (arrays of their own, as the
        # cos of 3: the sweeps' loops over the lanes are vectorised only so)
        np.empty(_BLOCK),
        np.empty(_BLOCK),
        np.empty(_BLOCK),
        np.empty(18 * mc),  # A (rows 0-8, row 3 q + c = A[q, c]) and B (rows 9-17) of the weight's
        # load cases (:func:`_batch_prepare`)
        np.empty(6 * mc),  # scratch: each leg's P_cr by the ranking table (6 rows)
    )


@_inline
def _at(k, rows, r):
    """Index of row ``r`` of matrix ``k`` in a blocked batch array of ``rows`` rows per matrix."""
    blk = k // _BLOCK
    return blk * rows * _BLOCK + r * _BLOCK + (k - blk * _BLOCK)


@_inline
def _batch_put(W, y, flags, legk_b, k, Jn, nvec, legk):
    """Put matrix ``Jn``, the force direction ``n`` and the legs' stiffnesses ``legk`` into slot
    ``k`` of a batch without load cases, whose arrays ``work[0]``, ``work[1]``, ``work[10]`` and
    ``work[11]`` are passed (numba copies a tuple argument whole onto the stack at every call).
    The poses of a design's scan are put by :func:`_batch_put_pose`."""
    flags[0] = 0
    flags[1] = 0
    ow = _at(k, 36, 0)
    oy = _at(k, 6, 0)
    for i in range(6):
        legk_b[oy + i * _BLOCK] = legk[i]
    for i in range(6):
        for j in range(6):
            W[ow + (6 * i + j) * _BLOCK] = Jn[i, j]
    y[oy] = nvec[0]
    y[oy + _BLOCK] = nvec[1]
    y[oy + 2 * _BLOCK] = nvec[2]
    y[oy + 3 * _BLOCK] = 0.0
    y[oy + 4 * _BLOCK] = 0.0
    y[oy + 5 * _BLOCK] = 0.0


@_inline
def _batch_put_pose(W, y, lens, G, flags, k, V, RA, length, nvec, Rm, ncase, buck):
    """Put a pose of :func:`_design_indices` into slot ``k`` of a batch, whose arrays ``work[0]``
    (the legs' vectors ``v_i`` in the rows of Jn's first three columns), ``work[1]`` (``n``),
    ``work[15]`` (the leg lengths), ``work[12]`` (``R a_i`` and, with ``ncase`` load cases,
    ``R``) and ``work[10]`` are passed; :func:`_batch_prepare` then forms the slot's Jacobian,
    stiffnesses and weights. ``buck``: the batch also holds critical loads (every slot of a
    batch holds the same)."""
    flags[0] = ncase
    flags[1] = 1 if buck else 0
    # views from the slot's first entry: the rows are then at constant offsets, which the
    # compiler knows are not negative (an offset from a run-time start costs a wrap-around fix
    # per entry, and registers)
    Wk = W[_at(k, 36, 0) :]
    yk = y[_at(k, 6, 0) :]
    lk = lens[_at(k, 6, 0) :]
    Gk = G[_at(k, 27, 0) :]
    for i in range(6):
        for j in range(3):
            Wk[(6 * i + j) * _BLOCK] = V[i, j]
            Gk[(9 + 3 * i + j) * _BLOCK] = RA[i, j]
        lk[i * _BLOCK] = length[i]
    yk[0] = nvec[0]
    yk[_BLOCK] = nvec[1]
    yk[2 * _BLOCK] = nvec[2]
    yk[3 * _BLOCK] = 0.0
    yk[4 * _BLOCK] = 0.0
    yk[5 * _BLOCK] = 0.0
    if ncase > 0:
        for q in range(3):
            for c in range(3):
                Gk[(3 * q + c) * _BLOCK] = Rm[q, c]


@_leaf
def _batch_lsi(work, nb, P, lsi_out):
    """The legs' stiffnesses (``work[11]``) of the first ``nb`` slots put by
    :func:`_batch_put_pose` and their LSI (kN/um, into ``lsi_out[k]``), in passes over each
    block's lanes (vectorised); per slot the operations of :func:`_lsi`. The slots' legs'
    vectors must still be in ``work[0]`` (before :func:`_batch_prepare` forms Jn there)."""
    W = work[0]
    y = work[1]
    legk = work[11]
    lens = work[15]
    B = _BLOCK
    hyd = P[_HYD] > 0.0
    ea = P[_EA]
    # the hydraulic leg (:func:`_hydraulic_k`), its scalars read into locals first
    c_ = P[_C]
    E = P[_E]
    l0 = P[_L0]
    Ap = P[_AP]
    Aa = P[_AA]
    beta = P[_BETA]
    v0 = P[_V0]
    stroke = P[_STROKE]
    eab = E * P[_AB]
    ear = E * P[_AR]
    cj = P[_CJ]
    for blk in range((nb + B - 1) // B):
        Wb = W[blk * 36 * B : (blk + 1) * 36 * B]
        yb = y[blk * 6 * B : (blk + 1) * 6 * B]
        kb = legk[blk * 6 * B : (blk + 1) * 6 * B]
        lb = lens[blk * 6 * B : (blk + 1) * 6 * B]
        lsib = lsi_out[blk * B : blk * B + B]
        n = min(B, nb - blk * B)
        if hyd:
            for i in range(6):
                for kk in range(n):
                    kb[i * B + kk] = _hydraulic_k(lb[i * B + kk], c_, eab, ear, l0, Ap, Aa, beta, v0, stroke, cj)
        else:
            for i in range(6):
                for kk in range(n):
                    kb[i * B + kk] = ea / lb[i * B + kk]
        # LSI, from the legs' vectors (before Jn takes their place)
        for kk in range(n):
            n0 = yb[kk]
            n1 = yb[B + kk]
            n2 = yb[2 * B + kk]
            total = 0.0
            for i in range(6):
                o = 6 * i * B + kk
                c = (Wb[o] * n0 + Wb[o + B] * n1 + Wb[o + 2 * B] * n2) / lb[i * B + kk]
                total += kb[i * B + kk] * c * c
            lsib[kk] = total / _N_PER_MM_PER_KN_PER_UM


@_inline
def _lane_leg(Wb, Gb, lb, i, kk):
    """Leg ``i`` of lane ``kk`` of a block (views of ``work[0]`` once it holds Jn, ``work[12]``,
    ``work[15]``): its length, direction ``s_i`` (Jn's first columns) and ``R a_i``."""
    ow = 6 * i * _BLOCK + kk
    return (
        lb[i * _BLOCK + kk],
        Wb[ow], Wb[ow + _BLOCK], Wb[ow + 2 * _BLOCK],
        Gb[(9 + 3 * i) * _BLOCK + kk], Gb[(10 + 3 * i) * _BLOCK + kk], Gb[(11 + 3 * i) * _BLOCK + kk],
    )  # fmt: skip


@_inline
def _lane_com(Gb, kk, h0, h1, h2):
    """``R c`` of lane ``kk`` of a block (R in rows 0-8 of ``work[12]``) for the centre ``c``."""
    B = _BLOCK
    return (
        Gb[kk] * h0 + Gb[B + kk] * h1 + Gb[2 * B + kk] * h2,
        Gb[3 * B + kk] * h0 + Gb[4 * B + kk] * h1 + Gb[5 * B + kk] * h2,
        Gb[6 * B + kk] * h0 + Gb[7 * B + kk] * h1 + Gb[8 * B + kk] * h2,
    )


@_leaf
def _batch_prepare(work, nb, P, lsi_out):
    """The first ``nb`` slots' Jacobians ``Jn`` (in place of the legs' vectors), legs'
    stiffnesses, LSI (kN/um, into ``lsi_out[k]``) and the weight wrenches of the load cases
    (SPEC §11.2, into ``y2``: N, N mm about P) of the poses put by :func:`_batch_put_pose`, in
    passes over each block's lanes, which the compiler vectorises; per slot the operations of
    :func:`_normalised_jacobian`, :func:`_leg_k` and :func:`_lsi` (LSI from the stiffnesses).
    ``work[18][k]`` is set to 1 where an entry of a slot's Jn is not finite (its other results
    are then meaningless), else 0. The rig's scalars are read into locals first, and each pass
    touches few arrays: the vectoriser gives up on a loop that needs too many run-time alias
    checks.

    The weight: case k has gravity and centre of mass ``P[_CASES + 6 k : _CASES + 6 k + 6]``
    (the first case is the rig's own); the legs' directions ``s_i = v_i / l_i`` are read from
    Jn's first columns (the same quotients). The legs' weights are linear in g:
    ``sum_i G_i = A g`` and ``sum_i (R a_i) x G_i = B g`` with ``A = sum_i M_i``,
    ``B = sum_i [R a_i]_x M_i`` and ``M_i = m_r I + coef_i (I - s_i s_i^T)``; with several load
    cases A and B are formed once per pose, with one case the legs' weights are summed leg by
    leg (fewer operations)."""
    W = work[0]
    y2 = work[6]
    ncase = work[10][0]
    G = work[12]
    lens = work[15]
    dead = work[18]
    AB = work[23]
    B = _BLOCK
    r = P[_R]
    m = P[_M]
    mb_cb = P[_MB] * P[_CB]
    mr = P[_MR]
    mr_cr = mr * P[_CR]
    _batch_lsi(work, nb, P, lsi_out)
    for blk in range((nb + B - 1) // B):
        # a block's views: indices from 0 that the compiler sees are not negative
        Wb = W[blk * 36 * B : (blk + 1) * 36 * B]
        y2b = y2[blk * 36 * B : (blk + 1) * 36 * B]
        Gb = G[blk * 27 * B : (blk + 1) * 27 * B]
        lb = lens[blk * 6 * B : (blk + 1) * 6 * B]
        db = dead[blk * B : (blk + 1) * B]
        ABb = AB[blk * 18 * B : (blk + 1) * 18 * B]
        n = min(B, nb - blk * B)
        for kk in range(n):
            fin = 0.0
            for i in range(6):
                o = 6 * i * B + kk
                rax = Gb[(9 + 3 * i) * B + kk]
                ray = Gb[(10 + 3 * i) * B + kk]
                raz = Gb[(11 + 3 * i) * B + kk]
                li = lb[i * B + kk]
                sx = Wb[o] / li
                sy = Wb[o + B] / li
                sz = Wb[o + 2 * B] / li
                j3 = (ray * sz - raz * sy) / r
                j4 = (raz * sx - rax * sz) / r
                j5 = (rax * sy - ray * sx) / r
                Wb[o] = sx
                Wb[o + B] = sy
                Wb[o + 2 * B] = sz
                Wb[o + 3 * B] = j3
                Wb[o + 4 * B] = j4
                Wb[o + 5 * B] = j5
                # x - x is 0 for a finite x and NaN otherwise
                fin += (sx - sx) + (sy - sy) + (sz - sz) + (j3 - j3) + (j4 - j4) + (j5 - j5)
            db[kk] = 0.0 if fin == 0.0 else 1.0
        if ncase == 1:  # leg by leg
            o = _CASES
            g0 = P[o]
            g1 = P[o + 1]
            g2 = P[o + 2]
            h0 = P[o + 3]
            h1 = P[o + 4]
            h2 = P[o + 5]
            for kk in range(n):
                c0, c1, c2 = _lane_com(Gb, kk, h0, h1, h2)
                f0 = m * g0
                f1 = m * g1
                f2 = m * g2
                m0 = c1 * f2 - c2 * f1
                m1 = c2 * f0 - c0 * f2
                m2 = c0 * f1 - c1 * f0
                for i in range(6):
                    li, s0, s1, s2, a0, a1, a2 = _lane_leg(Wb, Gb, lb, i, kk)
                    coef = (mb_cb - mr_cr) / li
                    gs = g0 * s0 + g1 * s1 + g2 * s2
                    G0 = mr * g0 + coef * (g0 - gs * s0)
                    G1 = mr * g1 + coef * (g1 - gs * s1)
                    G2 = mr * g2 + coef * (g2 - gs * s2)
                    f0 += G0
                    f1 += G1
                    f2 += G2
                    m0 += a1 * G2 - a2 * G1
                    m1 += a2 * G0 - a0 * G2
                    m2 += a0 * G1 - a1 * G0
                y2b[kk] = f0
                y2b[B + kk] = f1
                y2b[2 * B + kk] = f2
                y2b[3 * B + kk] = m0
                y2b[4 * B + kk] = m1
                y2b[5 * B + kk] = m2
        elif ncase > 1:  # A and B once per pose, then the cases
            # leg by leg, each sum in a row of its own (the loop over the lanes innermost, so
            # the compiler vectorises it: with the 18 sums in locals it does not)
            for r_ in range(18):
                for kk in range(n):
                    ABb[r_ * B + kk] = 0.0
            for i in range(6):
                for kk in range(n):
                    li, sv0, sv1, sv2, a0, a1, a2 = _lane_leg(Wb, Gb, lb, i, kk)
                    coef = (mb_cb - mr_cr) / li
                    d = mr + coef
                    # column c of M_i: (m0c, m1c, m2c) = d e_c - coef s_i (s_i)_c
                    m00 = d - coef * sv0 * sv0
                    m10 = 0.0 - coef * sv1 * sv0
                    m20 = 0.0 - coef * sv2 * sv0
                    m01 = 0.0 - coef * sv0 * sv1
                    m11 = d - coef * sv1 * sv1
                    m21 = 0.0 - coef * sv2 * sv1
                    m02 = 0.0 - coef * sv0 * sv2
                    m12 = 0.0 - coef * sv1 * sv2
                    m22 = d - coef * sv2 * sv2
                    ABb[kk] += m00
                    ABb[B + kk] += m01
                    ABb[2 * B + kk] += m02
                    ABb[3 * B + kk] += m10
                    ABb[4 * B + kk] += m11
                    ABb[5 * B + kk] += m12
                    ABb[6 * B + kk] += m20
                    ABb[7 * B + kk] += m21
                    ABb[8 * B + kk] += m22
                    ABb[9 * B + kk] += a1 * m20 - a2 * m10
                    ABb[10 * B + kk] += a1 * m21 - a2 * m11
                    ABb[11 * B + kk] += a1 * m22 - a2 * m12
                    ABb[12 * B + kk] += a2 * m00 - a0 * m20
                    ABb[13 * B + kk] += a2 * m01 - a0 * m21
                    ABb[14 * B + kk] += a2 * m02 - a0 * m22
                    ABb[15 * B + kk] += a0 * m10 - a1 * m00
                    ABb[16 * B + kk] += a0 * m11 - a1 * m01
                    ABb[17 * B + kk] += a0 * m12 - a1 * m02
            for q in range(ncase):
                o = _CASES + 6 * q
                g0 = P[o]
                g1 = P[o + 1]
                g2 = P[o + 2]
                h0 = P[o + 3]
                h1 = P[o + 4]
                h2 = P[o + 5]
                y2q = y2b[6 * q * B : (6 * q + 6) * B]
                for kk in range(n):
                    c0, c1, c2 = _lane_com(Gb, kk, h0, h1, h2)
                    f0 = m * g0
                    f1 = m * g1
                    f2 = m * g2
                    y2q[kk] = f0 + ABb[0 * B + kk] * g0 + ABb[1 * B + kk] * g1 + ABb[2 * B + kk] * g2
                    y2q[B + kk] = f1 + ABb[3 * B + kk] * g0 + ABb[4 * B + kk] * g1 + ABb[5 * B + kk] * g2
                    y2q[2 * B + kk] = f2 + ABb[6 * B + kk] * g0 + ABb[7 * B + kk] * g1 + ABb[8 * B + kk] * g2
                    y2q[3 * B + kk] = c1 * f2 - c2 * f1 + ABb[9 * B + kk] * g0 + ABb[10 * B + kk] * g1 + ABb[11 * B + kk] * g2
                    y2q[4 * B + kk] = c2 * f0 - c0 * f2 + ABb[12 * B + kk] * g0 + ABb[13 * B + kk] * g1 + ABb[14 * B + kk] * g2
                    y2q[5 * B + kk] = c0 * f1 - c1 * f0 + ABb[15 * B + kk] * g0 + ABb[16 * B + kk] * g1 + ABb[17 * B + kk] * g2


@_leaf
def _batch_get(work, k, Jn, nvec):
    """Matrix ``Jn`` and the first three entries of ``y`` (``n`` before any rotation) of slot
    ``k``."""
    W = work[0]
    y = work[1]
    ow = _at(k, 36, 0)
    oy = _at(k, 6, 0)
    for i in range(6):
        for j in range(6):
            Jn[i, j] = W[ow + (6 * i + j) * _BLOCK]
    for i in range(3):
        nvec[i] = y[oy + i * _BLOCK]


@_leaf
def _batch_move(sW, sy_, snrm, ks, dW, dy_, dnrm, kd):
    """Copy the matrix, ``y`` and the column norms (``work[0]``, ``work[1]``, ``work[2]``) of
    slot ``ks`` of one batch to slot ``kd`` of another (what the sweeps change; the load cases
    are not rotated)."""
    sw_ = _at(ks, 36, 0)
    sy = _at(ks, 6, 0)
    dw = _at(kd, 36, 0)
    dy = _at(kd, 6, 0)
    for r in range(36):
        dW[dw + r * _BLOCK] = sW[sw_ + r * _BLOCK]
    for r in range(6):
        dy_[dy + r * _BLOCK] = sy_[sy + r * _BLOCK]
        dnrm[dy + r * _BLOCK] = snrm[sy + r * _BLOCK]


@_leaf
def _column_norms(W, nrm, nb):
    for blk in range((nb + _BLOCK - 1) // _BLOCK):
        # a block's views: indices from 0 that the compiler sees are not negative
        Wb = W[blk * 36 * _BLOCK : (blk + 1) * 36 * _BLOCK]
        nb_ = nrm[blk * 6 * _BLOCK : (blk + 1) * 6 * _BLOCK]
        n = min(_BLOCK, nb - blk * _BLOCK)
        for j in range(6):
            for kk in range(n):
                s = 0.0
                for i in range(6):
                    w = Wb[(6 * i + j) * _BLOCK + kk]
                    s += w * w
                nb_[j * _BLOCK + kk] = s


@_leaf
def _jacobi_sweeps(work, nb, min_sweeps, max_sweeps):
    """One-sided Jacobi sweeps over the first ``nb`` matrices of ``work``, with a convergence
    check before every sweep from ``min_sweeps`` on, and at most ``max_sweeps`` sweeps.

    On return the column norms ``work[2]`` are current if a check ran last, and ``work[4][k]``
    is 1 for a matrix whose columns are orthogonal to ``_JACOBI_TOL`` (0 otherwise, or when
    no check ran).
    """
    W = work[0]
    y = work[1]
    nrm = work[2]
    cos_ = work[3]
    conv = work[4]
    nblk = (nb + _BLOCK - 1) // _BLOCK
    sin_ = work[20]
    gs = work[21]
    hs = work[22]
    for k in range(nb):
        conv[k] = 0.0
    for sweep in range(max_sweeps + 1):
        if sweep >= min_sweeps:
            _column_norms(W, nrm, nb)
            for k in range(nb):
                conv[k] = 1.0
            for p in range(5):
                for q in range(p + 1, 6):
                    for blk in range(nblk):
                        Wb = W[blk * 36 * _BLOCK : (blk + 1) * 36 * _BLOCK]
                        nb_ = nrm[blk * 6 * _BLOCK : (blk + 1) * 6 * _BLOCK]
                        cb = conv[blk * _BLOCK : (blk + 1) * _BLOCK]
                        for kk in range(min(_BLOCK, nb - blk * _BLOCK)):
                            apq = 0.0
                            for i in range(6):
                                apq += Wb[(6 * i + p) * _BLOCK + kk] * Wb[(6 * i + q) * _BLOCK + kk]
                            ok = abs(apq) <= _JACOBI_TOL * math.sqrt(nb_[p * _BLOCK + kk] * nb_[q * _BLOCK + kk])
                            cb[kk] = cb[kk] if ok else 0.0
            done = True
            for k in range(nb):
                done = done and conv[k] == 1.0
            if done or sweep == max_sweeps:
                return
        for p in range(5):
            for q in range(p + 1, 6):
                for blk in range(nblk):
                    Wb = W[blk * 36 * _BLOCK : (blk + 1) * 36 * _BLOCK]
                    yb = y[blk * 6 * _BLOCK : (blk + 1) * 6 * _BLOCK]
                    n = min(_BLOCK, nb - blk * _BLOCK)
                    # the rotation that zeroes a_p . a_q: tan = sign(h) g / (|h| + r) with
                    # g = a_p . a_q, h = (|a_q|^2 - |a_p|^2) / 2, r = sqrt(h^2 + g^2);
                    # cos = sqrt((r + |h|) / 2r). Three passes over the lanes: g and h, the
                    # angle (two square roots and a division, so this pass runs at the
                    # divider's throughput when it is on its own), the rotation.
                    for kk in range(n):
                        app = 0.0
                        aqq = 0.0
                        apq = 0.0
                        for i in range(6):
                            up = Wb[(6 * i + p) * _BLOCK + kk]
                            uq = Wb[(6 * i + q) * _BLOCK + kk]
                            app += up * up
                            aqq += uq * uq
                            apq += up * uq
                        gs[kk] = apq
                        hs[kk] = 0.5 * (aqq - app)
                    for kk in range(n):
                        g = gs[kk]
                        h = hs[kk]
                        ah = abs(h)
                        r = math.sqrt(h * h + g * g)
                        inv = 1.0 / math.sqrt(2.0 * r * (r + ah))
                        zero = g == 0.0
                        cos_[kk] = 1.0 if zero else (r + ah) * inv
                        sin_[kk] = 0.0 if zero else math.copysign(1.0, h) * g * inv
                    for kk in range(n):
                        c = cos_[kk]
                        sn = sin_[kk]
                        for i in range(6):
                            up = Wb[(6 * i + p) * _BLOCK + kk]
                            uq = Wb[(6 * i + q) * _BLOCK + kk]
                            Wb[(6 * i + p) * _BLOCK + kk] = c * up - sn * uq
                            Wb[(6 * i + q) * _BLOCK + kk] = sn * up + c * uq
                        yp = yb[p * _BLOCK + kk]
                        yq = yb[q * _BLOCK + kk]
                        yb[p * _BLOCK + kk] = c * yp - sn * yq
                        yb[q * _BLOCK + kk] = sn * yp + c * yq


@_inline
def _w_times(Wb, kk, z0, z1, z2, z3, z4, z5, out):
    """``out = W z`` at lane ``kk`` of a block (``Wb``, ``out``: a block's views of W and of a
    6-row array), summed from 0 in the order of the columns."""
    for i in range(6):
        o = 6 * i * _BLOCK + kk
        t = 0.0
        t += Wb[o] * z0
        t += Wb[o + _BLOCK] * z1
        t += Wb[o + 2 * _BLOCK] * z2
        t += Wb[o + 3 * _BLOCK] * z3
        t += Wb[o + 4 * _BLOCK] * z4
        t += Wb[o + 5 * _BLOCK] * z5
        out[i * _BLOCK + kk] = t


@_inline
def _leg_extremes(a, g_lo, g_hi, push, pull):
    """A leg's largest and least force ``a - g_u`` over the senses (``a = f F_n`` with ``push``,
    ``-f F_n`` with ``pull``) and the load cases u, from its least and largest weight force
    ``g_lo``, ``g_hi``: the force is largest at the least g_u and least at the largest
    (rounding is monotone, so these are the largest and least of the rounded forces
    themselves)."""
    hi = -math.inf
    lo = math.inf
    if push:
        hi = max(hi, a - g_lo)
        lo = min(lo, a - g_hi)
    if pull:
        hi = max(hi, -a - g_lo)
        lo = min(lo, -a - g_hi)
    return hi, lo


@_inline
def _widened(lo, hi, x):
    """``(min(lo, x), max(hi, x))``."""
    return min(lo, x), max(hi, x)


@_inline
def _case_rows(y2b, u, ncase):
    """The six rows of load case ``u`` in a block's view of ``y2`` (case 0's when ``u`` is not
    below ``ncase``)."""
    o = 6 * _BLOCK * (u if u < ncase else 0)
    return y2b[o : o + 6 * _BLOCK]


@_leaf
def _batch_svd(work, nb, spare, f, sense, P, tab_lo, tab_hi, coef):
    """``rho = sigma_min / sigma_max`` and the leg forces of the first ``nb`` matrices held in
    ``work`` (see :func:`_batch_alloc`, :func:`_batch_put`, :func:`_batch_prepare`).

    One-sided (Hestenes) Jacobi: plane rotations from the right, ``Jn V = W``, until every pair
    of columns of ``W`` is orthogonal to ``_JACOBI_TOL`` (checked on the columns themselves);
    the singular values are the column norms, to high relative accuracy. With ``Jn = W V^T``,
    ``F = W diag(|w_j|^-2) V^T w`` solves ``Jn^T F = w``; ``y = V^T (n, 0)`` is rotated along
    with the columns, so ``V`` itself is never formed; the weight's load cases are held as
    ``y2 = Jn w_g`` and ``V^T w_g = diag(|w_j|^-2) W^T y2`` once the columns are orthogonal (a
    matrix-vector product per case instead of a rotation per case in every sweep). Every loop over the
    batch is innermost and runs over a block's lanes (:func:`_batch_alloc`), so the compiler
    vectorises it; per matrix the operations are those of one matrix at a time. The batch runs ``_JACOBI_MIN_SWEEPS``
    sweeps; the few matrices that need more continue one by one in ``spare`` (a work of size
    >= 1, not ``work`` itself).

    Outputs per matrix: ``max |F_n|`` of the unit force along n (``work[5]``), and with the test
    force ``f`` of sense ``sense`` (0 push ``f F_n - F_g``, 1 pull ``-f F_n - F_g``, 2 both) and
    the weight: ``max |F|`` (``work[7]``), the largest push ``max(0, max F)`` (``work[8]``) and
    pull ``max(0, max -F)`` (``work[9]``), each the largest over the load cases held
    (``work[10]``; none: no weight). A matrix with a zero singular value gets ``rho = 0`` and
    infinite forces.

    For a batch that holds leg lengths (:func:`_batch_put_pose`), also the least buckling margin
    of each matrix over its compressed legs by the design's ranking table of P_cr on the
    interval ``[tab_lo, tab_hi]`` (``coef`` of :func:`_table_bins`), with that leg's length and
    force (``work[14]``, ``work[16]``, ``work[17]``), every leg looked up in a pass over the
    lanes. Other batches pass any arrays of the same types (they are not read).
    """
    W = work[0]
    y = work[1]
    nrm = work[2]
    rho = work[4]
    fmax = work[5]
    y2 = work[6]
    fabs = work[7]
    fpush = work[8]
    fpull = work[9]
    ncase = work[10][0]
    legk = work[11]
    comp = work[13]
    marg = work[14]
    marg_l = work[16]
    marg_f = work[17]
    lens = work[15]
    buck = work[10][1] == 1
    z2 = work[19]
    if nb == 0:
        return
    nblk = (nb + _BLOCK - 1) // _BLOCK
    B = _BLOCK
    r = P[_R] if ncase > 0 else 1.0  # (batches without load cases pass any P)
    # the load cases' y2 = Jn w_g from the wrenches put in y2 (moments over r), while W is
    # still Jn
    for blk in range(nblk):
        Wb = W[blk * 36 * B : (blk + 1) * 36 * B]
        y2b = y2[blk * 36 * B : (blk + 1) * 36 * B]
        n = min(B, nb - blk * B)
        for u in range(ncase):
            y2u = y2b[6 * u * B : (6 * u + 6) * B]
            for kk in range(n):
                w0 = y2u[kk]
                w1 = y2u[B + kk]
                w2 = y2u[2 * B + kk]
                w3 = y2u[3 * B + kk] / r
                w4 = y2u[4 * B + kk] / r
                w5 = y2u[5 * B + kk] / r
                for i in range(6):
                    o = 6 * i * B + kk
                    y2u[i * B + kk] = Wb[o] * w0 + Wb[o + B] * w1 + Wb[o + 2 * B] * w2 + Wb[o + 3 * B] * w3 + Wb[o + 4 * B] * w4 + Wb[o + 5 * B] * w5
    if nb == 1:
        _jacobi_sweeps(work, 1, _JACOBI_MIN_SWEEPS, _JACOBI_MAX_SWEEPS)
        if rho[0] != 1.0:
            _column_norms(W, nrm, 1)
    else:
        _jacobi_sweeps(work, nb, _JACOBI_MIN_SWEEPS, _JACOBI_MIN_SWEEPS)
        for k in range(nb):
            if rho[k] == 1.0:
                continue
            _batch_move(W, y, nrm, k, spare[0], spare[1], spare[2], 0)
            _jacobi_sweeps(spare, 1, 0, _JACOBI_MAX_SWEEPS)
            if spare[4][0] != 1.0:
                _column_norms(spare[0], spare[2], 1)
            _batch_move(spare[0], spare[1], spare[2], 0, W, y, nrm, k)
    # The load cases' leg forces, in passes over the batch (per matrix the same operations as one
    # matrix at a time): V^T w_g = diag(|w_j|^-2) W^T Jn w_g (W^T W = diag |w_j|^2) from
    # y2 = Jn w_g, so that the load cases need no rotation in the sweeps, then the forces
    # W diag(|w_j|^-2) V^T w_g into y2, whose case is no longer needed.
    for blk in range(nblk):
        # a block's views: indices from 0 that the compiler sees are not negative
        Wb = W[blk * 36 * B : (blk + 1) * 36 * B]
        y2b = y2[blk * 36 * B : (blk + 1) * 36 * B]
        z2b = z2[blk * 12 * B : (blk + 1) * 12 * B]
        yb = y[blk * 6 * B : (blk + 1) * 6 * B]
        nrmb = nrm[blk * 6 * B : (blk + 1) * 6 * B]
        n = min(B, nb - blk * B)
        for u in range(ncase):
            y2u = y2b[6 * u * B : (6 * u + 6) * B]
            for kk in range(n):
                # z = diag(|w_j|^-2) W^T y2 (sums in the order of i), then y2 = W z
                z0 = 0.0
                z1 = 0.0
                z2_ = 0.0
                z3 = 0.0
                z4 = 0.0
                z5 = 0.0
                for i in range(6):
                    yi = y2u[i * B + kk]
                    o = 6 * i * B + kk
                    z0 += Wb[o] * yi
                    z1 += Wb[o + B] * yi
                    z2_ += Wb[o + 2 * B] * yi
                    z3 += Wb[o + 3 * B] * yi
                    z4 += Wb[o + 4 * B] * yi
                    z5 += Wb[o + 5 * B] * yi
                s = nrmb[kk]
                z0 = z0 / (s * s)
                s = nrmb[B + kk]
                z1 = z1 / (s * s)
                s = nrmb[2 * B + kk]
                z2_ = z2_ / (s * s)
                s = nrmb[3 * B + kk]
                z3 = z3 / (s * s)
                s = nrmb[4 * B + kk]
                z4 = z4 / (s * s)
                s = nrmb[5 * B + kk]
                z5 = z5 / (s * s)
                _w_times(Wb, kk, z0, z1, z2_, z3, z4, z5, y2u)
        # each leg's least and largest weight force over the load cases (0 without a weight),
        # into the scratch of V^T w_g (rows 0-5 and 6-11), which is no longer needed; in one
        # pass with the extremes in locals (accumulated in the scratch, the compiler makes
        # masked stores of them, which are slow), a case past the last repeating case 0
        # (which changes neither extreme)
        if ncase == 0:
            for r in range(12):
                for kk in range(n):
                    z2b[r * B + kk] = 0.0
        else:
            c1 = _case_rows(y2b, 1, ncase)
            c2 = _case_rows(y2b, 2, ncase)
            c3 = _case_rows(y2b, 3, ncase)
            c4 = _case_rows(y2b, 4, ncase)
            c5 = _case_rows(y2b, 5, ncase)
            for i in range(6):
                for kk in range(n):
                    o = i * B + kk
                    lo = y2b[o]
                    hi = lo
                    lo, hi = _widened(lo, hi, c1[o])
                    lo, hi = _widened(lo, hi, c2[o])
                    lo, hi = _widened(lo, hi, c3[o])
                    lo, hi = _widened(lo, hi, c4[o])
                    lo, hi = _widened(lo, hi, c5[o])
                    z2b[o] = lo
                    z2b[6 * B + o] = hi
        # the legs' forces F_n = W diag(|w_j|^-2) y of the unit force along n, into y
        for kk in range(n):
            z0 = yb[kk] / nrmb[kk]
            z1 = yb[B + kk] / nrmb[B + kk]
            z2_ = yb[2 * B + kk] / nrmb[2 * B + kk]
            z3 = yb[3 * B + kk] / nrmb[3 * B + kk]
            z4 = yb[4 * B + kk] / nrmb[4 * B + kk]
            z5 = yb[5 * B + kk] / nrmb[5 * B + kk]
            _w_times(Wb, kk, z0, z1, z2_, z3, z4, z5, yb)
    # rho and the forces' extremes, in a pass over each block's lanes (vectorised; a matrix with
    # a zero singular value gets infinite forces); the sense is the same for every lane
    push = sense != 1.0
    pull = sense != 0.0
    for blk in range(nblk):
        yb = y[blk * 6 * B : (blk + 1) * 6 * B]
        nrmb = nrm[blk * 6 * B : (blk + 1) * 6 * B]
        z2b = z2[blk * 12 * B : (blk + 1) * 12 * B]
        kb = legk[blk * 6 * B : (blk + 1) * 6 * B]
        rhob = rho[blk * B : (blk + 1) * B]
        fmaxb = fmax[blk * B : (blk + 1) * B]
        fabsb = fabs[blk * B : (blk + 1) * B]
        fpushb = fpush[blk * B : (blk + 1) * B]
        fpullb = fpull[blk * B : (blk + 1) * B]
        compb = comp[blk * B : (blk + 1) * B]
        margb = marg[blk * B : (blk + 1) * B]
        n = min(B, nb - blk * B)
        for kk in range(n):
            smax = 0.0
            smin = math.inf
            for j in range(6):
                smax = max(smax, nrmb[j * B + kk])
                smin = min(smin, nrmb[j * B + kk])
            rhob[kk] = math.sqrt(smin / smax) if smax > 0.0 else 0.0
            fn = 0.0
            fa = 0.0
            fp = 0.0
            fq = 0.0
            cn = 0.0
            for i in range(6):
                fi = yb[i * B + kk]
                fn = max(fn, abs(fi))
                cn += fi * fi / kb[i * B + kk]
                hi, lo = _leg_extremes(f * fi, z2b[i * B + kk], z2b[(6 + i) * B + kk], push, pull)
                fp = max(fp, hi)
                fq = max(fq, -lo)
                fa = max(fa, max(hi, -lo))
            ok = smin > 0.0
            fmaxb[kk] = fn if ok else math.inf
            fabsb[kk] = fa if ok else math.inf
            fpushb[kk] = fp if ok else math.inf
            fpullb[kk] = fq if ok else math.inf
            compb[kk] = cn if ok else math.inf
            margb[kk] = math.inf
    if not buck:
        return
    # The least buckling margin P_cr / fc of each matrix over its compressed legs (fc: a leg's
    # largest compression over the load cases and senses), by the ranking table, in two passes
    # over each block's lanes: the table's P_cr of every leg (a look-up each, scalar), then
    # the margins, the least and its leg (vectorised, branch-free); the first leg of the least
    # is kept, as leg by leg.
    tab = work[24]
    scale = (coef.size // 4) / (tab_hi - tab_lo)  # bins per mm
    for blk in range(nblk):
        lb = lens[blk * 6 * B : (blk + 1) * 6 * B]
        tb = tab[blk * 6 * B : (blk + 1) * 6 * B]
        n = min(B, nb - blk * B)
        for i in range(6):
            for kk in range(n):
                tb[i * B + kk] = _critical_at(coef, lb[i * B + kk], tab_lo, tab_hi, scale)
    for blk in range(nblk):
        yb = y[blk * 6 * B : (blk + 1) * 6 * B]
        z2b = z2[blk * 12 * B : (blk + 1) * 12 * B]
        lb = lens[blk * 6 * B : (blk + 1) * 6 * B]
        tb = tab[blk * 6 * B : (blk + 1) * 6 * B]
        nrmb = nrm[blk * 6 * B : (blk + 1) * 6 * B]
        margb = marg[blk * B : (blk + 1) * B]
        marglb = marg_l[blk * B : (blk + 1) * B]
        margfb = marg_f[blk * B : (blk + 1) * B]
        n = min(B, nb - blk * B)
        for kk in range(n):
            mg = math.inf
            mg_l = 0.0
            mg_f = 0.0
            for i in range(6):
                hi, lo = _leg_extremes(f * yb[i * B + kk], z2b[i * B + kk], z2b[(6 + i) * B + kk], push, pull)
                fc = max(hi, 0.0)
                li = lb[i * B + kk]
                m_ = tb[i * B + kk] / fc
                better = (fc > 0.0) & (m_ < mg)
                mg = m_ if better else mg
                mg_l = li if better else mg_l
                mg_f = fc if better else mg_f
            smin = math.inf
            for j in range(6):
                smin = min(smin, nrmb[j * B + kk])
            ok = smin > 0.0  # (a matrix with a zero singular value: no margin)
            margb[kk] = mg if ok else math.inf
            marglb[kk] = mg_l
            margfb[kk] = mg_f


@_jit
def _scalar_work():
    """Per-pose scratch: V, RA (6, 3), lengths (6), n (3), Jn, M, Inv (6, 6), R (3, 3), the
    lanes of a pose's axis-pair distances, body segments (13, 7; a 14th row spare), the P_cr
    table's scratch, ones (6), the design's P_cr tables (the ranking table's cubics on its bins,
    the Chebyshev table's nodes and values) and the clearance cache; the unused slots keep the
    others' places (the weight and the stiffnesses are formed in the batch:
    :func:`_batch_prepare`)."""
    return (
        np.empty((6, 3)),
        np.empty((6, 3)),
        np.empty(6),
        np.empty(3),
        np.empty((6, 6)),
        np.empty((6, 6)),
        np.empty((6, 6)),
        np.empty((3, 3)),
        np.empty(15 * _LANES),  # the axis pairs' lanes of :func:`_segment_distances`
        np.empty((14, 7)),
        np.empty(0),  # (unused)
        np.empty(0),  # (unused)
        np.empty(_NCHEB),  # scratch of :func:`_buckling_table`
        np.ones(6),
        np.empty(4 * _NBINS),  # the design's P_cr table that ranks the legs: cubics on the bins
        np.empty(_NCHEB),  # the design's Chebyshev table of P_cr: nodes
        np.empty(_NCHEB),  # and values
        np.zeros(_CACHE_SIZE),  # the clearance cache of :func:`_clearance`
    )


@_leaf
def _singular_bounds(thr, Jn, M, Inv):
    """Singularity test of a finite normalised Jacobian ``Jn`` by bounds: 1 singular, 0 not,
    -1 undecided (then :func:`_singular_exact` decides by the exact ratio).

    The ratio is bounded from the Frobenius norms of ``Jn`` and its inverse (0 for a matrix
    that cannot be inverted).
    """
    if not _invert(Jn, M, Inv):
        return 0 if 0.0 >= thr else 1
    lo, hi = _ratio_bounds(Jn, Inv)
    if lo >= thr:
        return 0
    if hi < thr:
        return 1
    return -1


@_leaf
def _singular_jn(thr, Jn, nvec, M, Inv, batch1):
    """Singularity test of a finite normalised Jacobian ``Jn``: the bounds of
    :func:`_singular_bounds`, and where they straddle the threshold the exact value (one-sided
    Jacobi on a batch of one). Same decision as ``not (rho >= threshold)`` with the exact
    ``rho`` (0 for a matrix that cannot be inverted).
    """
    d = _singular_bounds(thr, Jn, M, Inv)
    if d >= 0:
        return d == 1
    return _singular_exact(thr, Jn, nvec, batch1)


@_leaf
def _singular_exact(thr, Jn, nvec, batch1):
    """``not (rho >= thr)`` with the exact ratio of ``Jn`` (one-sided Jacobi on a batch of one)."""
    _batch_put(batch1[0], batch1[1], batch1[10], batch1[11], 0, Jn, nvec, _ONES6)
    _batch_svd(batch1, 1, batch1, 1.0, 0.0, nvec, 0.0, 0.0, nvec)
    return not (batch1[4][0] >= thr)


@_leaf
def _code(c, s, C, S, a, b, P, sw, batch1):
    """Full feasibility code and leg (the pair plus one for interference) at one pose; the
    interference and the statics only when the cheap tests pass."""
    V, RA, length, nvec, Rm = sw[0], sw[1], sw[2], sw[3], sw[7]
    _legs(c, s, C, S, a, b, P, V, RA, length, nvec, Rm)
    code, leg = _cheap(P, V, length, nvec)
    if code >= 0:
        return code, leg
    hit, kp = _interferes(P, b, V, length, nvec, Rm, sw[9], sw[8], sw[17])
    if hit:
        return _INTERF, kp + 1
    # singularity (the cheap tests passed); the exact ratio only where the bounds straddle
    Jn = sw[4]
    if not _normalised_jacobian(P, V, RA, length, Jn):
        return (_SINGULAR, 0) if not (0.0 >= P[_THR]) else (-1, 0)
    d = _singular_bounds(P[_THR], Jn, sw[5], sw[6])
    if d == 1 or (d < 0 and _singular_exact(P[_THR], Jn, nvec, batch1)):
        return _SINGULAR, 0
    return -1, 0


@_leaf
def _scan_length(psi_max, step):
    return int(math.ceil(psi_max / step - 1e-9)) + 1


@_inline
def _scan_angle(i, step, psi_max):
    return min(i * step, psi_max)


@_leaf
def _refine(a, b, P, C, S, lo, hi, code, leg, frac, cutoff, sw, batch1):
    """One pass of the bracket refinement of a ray: sample ``frac`` of [lo, hi] in order and
    keep the interval before the first infeasible sample.

    A feasible sample above ``cutoff`` ends the pass early: the ray's final bracket then lies
    wholly above ``cutoff`` (pass ``inf`` to refine fully). Returns ``(lo, hi, code, leg,
    above)`` with ``above`` True in that case.
    """
    width = hi - lo
    prev = lo
    for m in range(frac.size):
        pt = lo + width * frac[m]
        c, lg = _code(math.cos(pt), math.sin(pt), C, S, a, b, P, sw, batch1)
        if c >= 0:
            return prev, pt, c, lg, False
        if pt > cutoff:
            return pt, hi, code, leg, True
        prev = pt
    return prev, hi, code, leg, prev > cutoff


# ---------------------------------------------------------------------------------------------
# one design


@_leaf
def _design_indices(a, b, P, cphi, sphi, wphi, gx, gw, frac, step, n_iter, sw, batch, batch1, dw, outf, outi):
    """The indices of one design into ``outf`` and ``outi``; ``sw``, ``batch``, ``batch1`` and
    ``dw`` are scratch (:func:`_scalar_work`, :func:`_batch_alloc`, :func:`_design_work` for at
    least the design's scan rings)."""
    nphi = cphi.size
    V, RA, length, nvec, Jn, M, Inv, Rm, seg, lanes = sw[0], sw[1], sw[2], sw[3], sw[4], sw[5], sw[6], sw[7], sw[9], sw[8]
    nodes, values, coef = sw[15], sw[16], sw[14]
    cache = sw[17]
    cache[_CACHE_VALID] = 0.0
    bW, by, bflags, bG, blens, bdead = batch[0], batch[1], batch[10], batch[12], batch[15], batch[18]
    comp_b = batch[13]
    marg_b = batch[14]
    marg_lb = batch[16]
    marg_fb = batch[17]
    series = P[_SERIES]
    rho_b = batch[4]
    fmax_b = batch[5]
    fabs_b = batch[7]
    fpush_b = batch[8]
    fpull_b = batch[9]
    f = P[_F]
    sense = P[_SENSE]
    ncase = int(P[_NCASE]) if P[_MASS] > 0.0 else 0
    body = P[_BODY] > 0.0
    clear = P[_CLEAR]
    for j in range(N_FLOAT_OUT):
        outf[j] = math.nan
    outi[0] = _NOHOME
    outi[1] = 0
    outi[2] = 0
    outi[3] = -1
    if not math.isfinite(P[_Q2]):
        outf[0] = 0.0
        return
    if P[_FIT] >= 0.0:  # the leg bodies do not fit the design: no pose is feasible
        outf[0] = 0.0
        outi[0] = int(P[_FIT])
        return
    psi_max = P[_PSIMAX]
    thr = P[_THR]
    K = min(_scan_length(psi_max, step), dw[2].shape[1])  # (dw holds the batch's longest scan)
    t_lo, t_hi = _buckling_table(P, nodes, values, sw[12])
    _table_bins(P, t_lo, t_hi, nodes, values, coef)
    buck = t_hi > t_lo  # the batches hold the legs' critical loads
    cand = dw[0]  # buckling candidates of the GLI pose set
    for k in range(_NCAND):
        for q in range(3):
            cand[k, q] = math.inf
    cworst = math.inf  # the largest margin the candidates keep (:func:`_candidate_worst`)

    # ---- ring scan: ring by ring, up to the first ring that holds an infeasible pose ----------
    ray_code = dw[1][0]
    ray_leg = dw[1][1]
    slot = dw[1][2]
    for j in range(nphi):
        ray_code[j] = -1
        ray_leg[j] = 0
    rings = dw[2]
    ring_fmax = rings[0]  # max_i |F_i| (unit force) over the feasible poses of a ring
    ring_abs = rings[1]  # the same with the test force and gravity
    ring_push = rings[2]
    ring_pull = rings[3]
    ring_lsi = rings[4]
    ring_rho = rings[5]
    ring_clear = rings[6]
    ring_comp = rings[7]  # the largest compliance along n at Q (mm/N)
    for kr in range(K):
        ring_fmax[kr] = 0.0
        ring_abs[kr] = 0.0
        ring_push[kr] = 0.0
        ring_pull[kr] = 0.0
        ring_lsi[kr] = math.inf
        ring_rho[kr] = math.inf
        ring_clear[kr] = math.inf
        ring_comp[kr] = 0.0
    slot_lsi = dw[3][0]
    slot_clear = dw[3][1]
    k_bad = K
    clear_run = math.inf  # smallest clearance so far over the scanned rings
    for kr in range(K):
        psi = _scan_angle(kr, step, psi_max)
        c = math.cos(psi)
        s = math.sin(psi)
        n_eval = 1 if kr == 0 else nphi  # psi = 0 is the same pose at every azimuth
        nb = 0
        any_bad = False
        for jj in range(n_eval):
            # every other ring backwards, so that successive poses stay a degree apart (the
            # clearance cache); a pose's results do not depend on the order
            j = jj if kr % 2 == 0 else n_eval - 1 - jj
            _legs(c, s, cphi[j], sphi[j], a, b, P, V, RA, length, nvec, Rm)
            code, leg = _cheap(P, V, length, nvec)
            if code >= 0:
                ray_code[j] = code
                ray_leg[j] = leg
                any_bad = True
                continue
            # exact below the smallest clearance so far (the index) and below leg_clearance
            # (the feasibility of a rig with a body)
            cl, kp = _clearance(P, b, V, length, nvec, Rm, max(clear, clear_run) if body else clear_run, seg, lanes, cache)
            if body and not (cl >= clear):
                ray_code[j] = _INTERF
                ray_leg[j] = kp + 1
                any_bad = True
                continue
            clear_run = min(clear_run, cl)
            _batch_put_pose(bW, by, blens, bG, bflags, nb, V, RA, length, nvec, Rm, ncase, buck)
            slot[nb] = j
            slot_clear[nb] = cl
            nb += 1
        # the ring's Jacobians, stiffnesses, LSI and weights, in passes over the batch
        _batch_prepare(batch, nb, P, slot_lsi)
        for m in range(nb):
            if bdead[m] != 0.0 and not (0.0 >= thr):  # an entry of Jn is not finite
                ray_code[slot[m]] = _SINGULAR
                ray_leg[slot[m]] = 0
                any_bad = True
        if any_bad:
            # the last ring scanned: only the decisions are needed, from the cheap bounds
            for m in range(nb):
                if bdead[m] != 0.0:
                    continue
                _batch_get(batch, m, Jn, nvec)  # y is still (n, 0): the batch was not rotated
                if _singular_jn(thr, Jn, nvec, M, Inv, batch1):
                    ray_code[slot[m]] = _SINGULAR
                    ray_leg[slot[m]] = 0
            nb = 0
        _batch_svd(batch, nb, batch1, f, sense, P, t_lo, t_hi, coef)
        for m in range(nb):
            if bdead[m] != 0.0:
                continue
            j = slot[m]
            if not (rho_b[m] >= thr):
                ray_code[j] = _SINGULAR
                ray_leg[j] = 0
                any_bad = True
            else:
                ring_fmax[kr] = max(ring_fmax[kr], fmax_b[m])
                ring_abs[kr] = max(ring_abs[kr], fabs_b[m])
                ring_push[kr] = max(ring_push[kr], fpush_b[m])
                ring_pull[kr] = max(ring_pull[kr], fpull_b[m])
                ring_lsi[kr] = min(ring_lsi[kr], slot_lsi[m])
                ring_rho[kr] = min(ring_rho[kr], rho_b[m])
                ring_clear[kr] = min(ring_clear[kr], slot_clear[m])
                ring_comp[kr] = max(ring_comp[kr], comp_b[m] + series)
        if not any_bad:  # every pose of the ring is in the GLI pose set
            for m in range(nb):
                if bdead[m] == 0.0 and marg_b[m] < math.inf:
                    cworst = _push_candidate(cand, marg_b[m], marg_lb[m], marg_fb[m], cworst)
        if kr == 0 and any_bad:
            for j in range(1, nphi):
                ray_code[j] = ray_code[0]
                ray_leg[j] = ray_leg[0]
        if any_bad:
            k_bad = kr
            break

    # ---- WSI: refine the rays that fail at the first infeasible ring ---------------------------
    if k_bad >= K:
        wsi = psi_max
        j_min = 0
        limit = _CAP
        limit_leg = 0
    elif k_bad == 0:
        wsi = 0.0
        j_min = 0
        limit = ray_code[0]
        limit_leg = ray_leg[0]
    else:
        lo_b = dw[4][0]
        hi_b = dw[4][1]
        active = dw[5]
        for j in range(nphi):
            lo_b[j] = _scan_angle(k_bad - 1, step, psi_max)
            hi_b[j] = _scan_angle(k_bad, step, psi_max)
            active[j] = ray_code[j] >= 0
        # A ray whose bracket lies wholly above another ray's cannot hold the minimum (its
        # midpoint ends above the other's), so it is dropped as soon as a feasible sample lies
        # above the lowest upper end found so far; ties are kept, so the first azimuth of the
        # minimum is the same as with every ray refined.
        best_hi = hi_b[0]
        for _ in range(n_iter):
            for j in range(nphi):
                if not active[j]:
                    continue
                if lo_b[j] > best_hi:
                    active[j] = False
                    continue
                lo_b[j], hi_b[j], ray_code[j], ray_leg[j], above = _refine(
                    a, b, P, cphi[j], sphi[j], lo_b[j], hi_b[j], ray_code[j], ray_leg[j], frac, best_hi, sw, batch1
                )
                if above:
                    active[j] = False
                else:
                    best_hi = min(best_hi, hi_b[j])
        wsi = math.inf
        j_min = 0
        for j in range(nphi):
            if active[j]:
                mid = 0.5 * (lo_b[j] + hi_b[j])
                if mid < wsi:
                    wsi = mid
                    j_min = j
        limit = ray_code[j_min]
        limit_leg = ray_leg[j_min]
    outf[0] = wsi
    outi[0] = limit
    outi[1] = j_min
    if limit == _INTERF:
        outi[2] = 0
        outi[3] = limit_leg - 1
    else:
        outi[2] = limit_leg

    # ---- GSI: Gauss-Legendre in u = 1 - cos psi times the azimuth grid -------------------------
    umax = 1.0 - math.cos(wsi)
    gsi = 0.0
    for g in range(gx.size):
        u = 0.5 * (gx[g] + 1.0) * umax
        psi = math.acos(min(max(1.0 - u, -1.0), 1.0))
        c = math.cos(psi)
        s = math.sin(psi)
        _batch_put_ring(batch, nphi, c, s, cphi, sphi, a, b, P)
        _batch_lsi(batch, nphi, P, slot_lsi)  # the ring's LSI, vectorised
        for j in range(nphi):
            gsi += slot_lsi[j] * (gw[g] * wphi[j] / 2.0)
    outf[1] = gsi

    # ---- the GLI pose set: the scan rings inside the cap (the pole included) and the boundary
    # ring psi = WSI at every azimuth (feasible or not) ------------------------------------------
    fmax_set = 0.0
    abs_set = 0.0
    push_set = 0.0
    pull_set = 0.0
    lsi_min = math.inf
    rho_min = math.inf
    clear_min = math.inf
    comp_max = 0.0
    for kr in range(min(k_bad, K)):
        if _scan_angle(kr, step, psi_max) < wsi:
            fmax_set = max(fmax_set, ring_fmax[kr])
            abs_set = max(abs_set, ring_abs[kr])
            push_set = max(push_set, ring_push[kr])
            pull_set = max(pull_set, ring_pull[kr])
            lsi_min = min(lsi_min, ring_lsi[kr])
            rho_min = min(rho_min, ring_rho[kr])
            clear_min = min(clear_min, ring_clear[kr])
            comp_max = max(comp_max, ring_comp[kr])
    c = math.cos(wsi)
    s = math.sin(wsi)
    n_eval = 1 if wsi == 0.0 else nphi
    nb = 0
    for j in range(n_eval):
        _legs(c, s, cphi[j], sphi[j], a, b, P, V, RA, length, nvec, Rm)
        lsi_min = min(lsi_min, _lsi(P, V, length, nvec))
        cl, kp = _clearance(P, b, V, length, nvec, Rm, clear_min, seg, lanes, cache)
        clear_min = min(clear_min, cl)
        _batch_put_pose(bW, by, blens, bG, bflags, nb, V, RA, length, nvec, Rm, ncase, buck)
        nb += 1
    _batch_prepare(batch, nb, P, slot_lsi)
    for m in range(nb):
        if bdead[m] != 0.0:  # an entry of Jn is not finite
            fmax_set = math.inf
            abs_set = math.inf
            push_set = math.inf
            pull_set = math.inf
            rho_min = 0.0
            comp_max = math.inf
            cworst = _push_candidate(cand, 0.0, 0.0, math.inf, cworst)  # a singular pose: no margin
    _batch_svd(batch, nb, batch1, f, sense, P, t_lo, t_hi, coef)
    for m in range(nb):
        if bdead[m] != 0.0:
            continue
        fmax_set = max(fmax_set, fmax_b[m])
        abs_set = max(abs_set, fabs_b[m])
        push_set = max(push_set, fpush_b[m])
        pull_set = max(pull_set, fpull_b[m])
        rho_min = min(rho_min, rho_b[m])
        comp_max = max(comp_max, comp_b[m] + series)
        if marg_b[m] < math.inf:
            cworst = _push_candidate(cand, marg_b[m], marg_lb[m], marg_fb[m], cworst)
    outf[2] = 1.0 / fmax_set  # 0 where a Jacobian cannot be inverted
    if wsi == 0.0:
        return  # SPEC §5a: the further indices are NaN without a cap
    outf[3] = abs_set
    outf[4] = lsi_min
    outf[5] = rho_min
    outf[6] = clear_min
    outf[7] = push_set
    outf[8] = pull_set
    outf[_OUT_AXIAL] = 1.0 / comp_max / _N_PER_MM_PER_KN_PER_UM
    outf[_OUT_MARGIN] = _refined_margin(P, cand) if t_hi > t_lo else math.nan


@_jit
def indices_batch(A, B, P, phi, wphi, gx, gw, frac, step, n_iter, outf, outi):
    """Indices of every design of a packed batch, one design after the other.

    Parameters
    ----------
    A, B, P : ndarray
        From :func:`pack_mechanism` (n designs).
    phi, wphi : ndarray, shape (m,)
        Azimuth grid (rad) and its quadrature weights (sum 1).
    gx, gw : ndarray, shape (g,)
        Gauss-Legendre nodes and weights on [-1, 1].
    frac : ndarray, shape (7,)
        Interior sample fractions of a refinement pass.
    step : float
        Scan step in psi, rad.
    n_iter : int
        Refinement passes.
    outf : ndarray, shape (n, N_FLOAT_OUT)
    outi : ndarray of int64, shape (n, N_INT_OUT)
    """
    cphi = np.empty(phi.size)
    sphi = np.empty(phi.size)
    for j in range(phi.size):
        cphi[j] = math.cos(phi[j])
        sphi[j] = math.sin(phi[j])
    sw = _scalar_work()
    batch = _batch_alloc(phi.size)
    batch1 = _batch_alloc(1)
    kmax = 1
    for i in range(A.shape[0]):
        if P[i, _PSIMAX] >= 0.0:  # NaN: the design returns before its scan
            kmax = max(kmax, _scan_length(P[i, _PSIMAX], step))
    dw = _design_work(phi.size, kmax)
    for i in range(A.shape[0]):
        _design_indices(A[i], B[i], P[i], cphi, sphi, wphi, gx, gw, frac, step, n_iter, sw, batch, batch1, dw, outf[i], outi[i])


@_jit
def boundary_batch(A, B, P, phi, frac, step, n_iter, psi_b, limit):
    """``psi_b(phi)`` (rad) and the code of the constraint that ends each ray, per design.

    Every ray is scanned from psi = 0 to its first infeasible scan point and refined as in
    :func:`indices_batch`. Outputs ``psi_b`` (n, m) float and ``limit`` (n, m) int64.
    """
    sw = _scalar_work()
    batch1 = _batch_alloc(1)
    for i in range(A.shape[0]):
        sw[17][_CACHE_VALID] = 0.0
        a = A[i]
        b = B[i]
        p = P[i]
        psi_max = p[_PSIMAX]
        K = _scan_length(psi_max, step)
        if p[_FIT] >= 0.0:  # the leg bodies do not fit: no pose is feasible
            for j in range(phi.size):
                psi_b[i, j] = 0.0
                limit[i, j] = int(p[_FIT])
            continue
        for j in range(phi.size):
            C = math.cos(phi[j])
            S = math.sin(phi[j])
            fb = K
            code = -1
            leg = 0
            for kr in range(K):
                psi = _scan_angle(kr, step, psi_max)
                code, leg = _code(math.cos(psi), math.sin(psi), C, S, a, b, p, sw, batch1)
                if code >= 0:
                    fb = kr
                    break
            if fb >= K:
                psi_b[i, j] = psi_max
                limit[i, j] = _CAP
                continue
            if fb == 0:
                psi_b[i, j] = 0.0
                limit[i, j] = code
                continue
            lo = _scan_angle(fb - 1, step, psi_max)
            hi = _scan_angle(fb, step, psi_max)
            for _ in range(n_iter):
                lo, hi, code, leg, _ = _refine(a, b, p, C, S, lo, hi, code, leg, frac, math.inf, sw, batch1)
            psi_b[i, j] = 0.5 * (lo + hi)
            limit[i, j] = code


@_jit
def poses_batch(A, B, P, psi, phi, code, leg, lli):
    """Feasibility code, leg and LLI at poses ``(psi, phi)`` of shape (n, m) of n designs.

    LLI is computed wherever the cheap tests pass (singular or not; 0 where the Jacobian
    cannot be inverted) and NaN elsewhere.
    """
    sw = _scalar_work()
    V, RA, length, nvec, Jn = sw[0], sw[1], sw[2], sw[3], sw[4]
    batch1 = _batch_alloc(1)
    for i in range(A.shape[0]):
        sw[17][_CACHE_VALID] = 0.0
        for j in range(psi.shape[1]):
            c, lg = _code(
                math.cos(psi[i, j]), math.sin(psi[i, j]), math.cos(phi[i, j]), math.sin(phi[i, j]),
                A[i], B[i], P[i], sw, batch1,
            )
            lli[i, j] = math.nan
            if c < 0 or c == _SINGULAR:
                fmax = math.inf
                if _normalised_jacobian(P[i], V, RA, length, Jn):
                    _batch_put(batch1[0], batch1[1], batch1[10], batch1[11], 0, Jn, nvec, sw[13])
                    _batch_svd(batch1, 1, batch1, 1.0, 0.0, nvec, 0.0, 0.0, nvec)
                    fmax = batch1[5][0]
                lli[i, j] = 1.0 / fmax
            code[i, j] = c
            leg[i, j] = lg


@_jit
def inverse_condition_batch(Jn):
    """``sigma_min / sigma_max`` of matrices ``(k, 6, 6)`` by the kernel's one-sided Jacobi."""
    n = Jn.shape[0]
    work = _batch_alloc(max(n, 1))
    nvec = np.zeros(3)
    ones = np.ones(6)
    for k in range(n):
        _batch_put(work[0], work[1], work[10], work[11], k, Jn[k], nvec, ones)
    _batch_svd(work, n, _batch_alloc(1), 1.0, 0.0, nvec, 0.0, 0.0, nvec)
    return work[4][:n].copy()


@_jit
def segment_distance_batch(p1, u1, p2, u2, bodies=False):
    """The kernel's distance between segments ``p1 + s u1`` and ``p2 + t u2`` (arrays (k, 3)):
    the leg axes' (:func:`_segment_distance`), or with ``bodies`` the leg bodies'
    (:func:`_body_distance`)."""
    n = p1.shape[0]
    out = np.empty(n)
    for k in range(n):
        args = (
            p1[k, 0], p1[k, 1], p1[k, 2], u1[k, 0], u1[k, 1], u1[k, 2],
            p2[k, 0], p2[k, 1], p2[k, 2], u2[k, 0], u2[k, 1], u2[k, 2],
        )
        out[k] = _body_distance(*args) if bodies else _segment_distance(*args)
    return out


@_jit
def clearance_batch(A, B, P, psi, phi, cutoff, clear, pair):
    """Smallest body-pair clearance (mm) and its pair at poses ``(psi, phi)`` (n, m) of n
    designs, as the search computes it: exact below ``cutoff`` (pass inf for every pose); the pair
    is -1 for a rig whose diameters are all 0."""
    sw = _scalar_work()
    V, RA, length, nvec, Rm, seg, lanes = sw[0], sw[1], sw[2], sw[3], sw[7], sw[9], sw[8]
    for i in range(A.shape[0]):
        sw[17][_CACHE_VALID] = 0.0
        for j in range(psi.shape[1]):
            _legs(
                math.cos(psi[i, j]), math.sin(psi[i, j]), math.cos(phi[i, j]), math.sin(phi[i, j]),
                A[i], B[i], P[i], V, RA, length, nvec, Rm,
            )
            clear[i, j], pair[i, j] = _clearance(P[i], B[i], V, length, nvec, Rm, cutoff, seg, lanes, sw[17])
