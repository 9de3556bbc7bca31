"""The finite-element check of a design (issue 19, SPEC §11): the whole rig as a 3-D frame in PyNiteFEA.

hexaload's model treats each leg as an axial spring between two frictionless joints and the
platform as a rigid body (SPEC §3, §11.3). The check builds the same rig, independently, as a
linear 3-D frame in `PyNiteFEA <https://github.com/JWock82/Pynite>`_ (MIT licence, pure Python;
the optional extra ``hexaload[fe]``) at chosen poses, applies the test force at Q and puts the
frame's answers beside the model's.

The frame (mm, N; world axes of SPEC §1, every node at its world position):

* **Legs.** Leg i is three members on its axis: the **barrel** from B_i over ``barrel_length``
  c, a short **series member** (the first ``SERIES_FRACTION`` of the exposed rod) that carries
  the oil column and both joints' axial compliances, and the **rod** to A_i. Under
  ``leg_model = "hydraulic"`` the barrel has its tube section (``A_b = pi (D_b^2 - D^2) / 4``,
  ``I = pi (D_b^4 - D^4) / 64``) and the rod its solid one (``pi d^2 / 4``, ``pi d^4 / 64``); the
  series member has the rod's bending section and the axial area whose ``EA / L`` is that of its
  piece of rod, the oil column at the piston's position (``hexaload.model.legs.oil_stiffness``)
  and the two joints in series: PyNite's spring elements carry no bending, which would hinge the
  leg there, so the springs are this short member of equivalent ``EA / L``. Under ``"rigidity"``
  the three members have the axial area ``leg_rigidity / E`` (the model's definition of the leg),
  and the real bending sections when the barrel and rod diameters are set (else a solid round
  bar of that area; no bending stress is reported then).
* **Joints** are member-end releases: the universal joint at B_i frees both bending moments of
  the barrel's start (it still holds the leg's spin: a universal joint passes torsion), the
  spherical joint at A_i frees all three moments of the rod's end. B_i is fixed (the base).
* **Platform**: spokes P-A_i and the ring A_1 ... A_6, far stiffer than the legs: every member's
  axial and bending stiffness is ``PLATFORM_STIFFNESS_RATIO`` times the stiffest leg's.
* **Loading rod** P -> Q, a member of the ``loading_rod_diameter`` section (the platform's when
  0, rigid) whose axial area puts the ``load_cell_stiffness`` in series.
* **Loads.** Case ``test``: the specimen's reaction ``-force n`` at Q (``force > 0`` pushes the
  specimen, SPEC §3). Case ``weight`` (when a mass is set): the moving mass as its weight and
  moment at P (a rigid platform carries it the same wherever it is attached); each barrel's and
  rod's weight as member loads, split into its component along the leg, spread over the body's
  own member (the barrel's goes to the base through the barrel, the rod's to the platform
  through the rod, as in SPEC §11.2), and its transverse component, spread uniformly over a
  span centred on the body's centre of mass (``barrel_com`` from B_i, ``rod_com`` back from A_i;
  the largest such span inside the barrel, resp. inside the leg: the rod reaches into the
  barrel), on whichever members that span covers.

The analysis is PyNite's first-order (linear) one. By construction the legs then carry the test
force axially only, and the statics are those of the model: the axial force in each series
member (the actuator force) equals the model's ``F_i`` with gravity, and the frame's stiffness
along n at Q equals :func:`hexaload.model.statics.axial_stiffness` (``tests/test_fe_check.py``:
1e-4 relative at random poses of three designs, both leg models). What the frame adds is what
the model leaves out: the legs bend under their own weight (the largest bending stress per leg)
and Q sags under the weight.

Poses (:func:`check_poses_of`): home, the pose that limits the WSI, and the poses of least axial
stiffness and of least buckling margin found by a dense numpy search over the cap
(:func:`dense_cap_search`).
"""

from __future__ import annotations

import contextlib
import importlib.util
import io
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from hexaload.io import atomic_write_text, table_to_markdown
from hexaload.io.jsonio import dumps
from hexaload.model.design import Design, Rig
from hexaload.model.geometry import Mechanism, mechanism
from hexaload.model.indices import IndexSettings, compute_indices
from hexaload.model.kinematics import leg_vectors, loading_pose
from hexaload.model.legs import leg_sections, oil_stiffness
from hexaload.model.statics import (
    axial_compliance,
    axial_stiffness,
    buckling_margins,
    leg_stiffnesses,
    static_leg_forces,
    stiffness_index,
)
from hexaload.model.vocabulary import GENE_NAMES

__all__ = [
    "BENDING_POINTS",
    "FE_FORMAT",
    "INSTALL_HINT",
    "PLATFORM_STIFFNESS_RATIO",
    "SERIES_FRACTION",
    "CheckPose",
    "FeCheck",
    "FeExtraMissing",
    "FrameResult",
    "RigFrame",
    "UnstableFrame",
    "build_frame",
    "check_poses_of",
    "dense_cap_search",
    "fe_available",
    "fe_check",
    "frame_axial_stiffness",
    "model_at_pose",
    "run_fe_check",
    "solve_frame",
]

#: What to run when PyNiteFEA is missing.
INSTALL_HINT = 'pip install "hexaload[fe]"'
#: ``fe.json``'s format tag.
FE_FORMAT = "hexaload.fe-check"
#: Platform and rigid members: their axial and bending stiffness over the stiffest leg's.
PLATFORM_STIFFNESS_RATIO = 1e6
#: Length of the series member (oil column and joints) as a fraction of the exposed rod.
SERIES_FRACTION = 0.05
#: Points per member where the bending moment is sampled.
BENDING_POINTS = 41
#: Poisson's ratio of the steel (shear modulus G = E / (2 (1 + nu)) for torsion).
POISSON = 0.3
_N_PER_MM_PER_KN_PER_UM = 1e6
#: The frame is built in metres (m per mm): the platform's rotational and translational
#: stiffnesses then differ by a factor of order 1, not 1e5, which keeps PyNite's residual check
#: of the solution (relative 1e-6) meaningful with a platform 1e6 times stiffer than a leg.
_M_PER_MM = 1e-3
_PA_PER_MPA = 1e6
#: The pose labels, in report order.
POSE_LABELS = {
    "home": "home",
    "wsi_limit": "WSI limit",
    "least_axial_stiffness": "least axial stiffness",
    "least_buckling_margin": "least buckling margin",
}


class FeExtraMissing(ValueError):
    """PyNiteFEA is not installed (the optional extra ``hexaload[fe]``)."""

    def __init__(self) -> None:
        super().__init__(f"the finite-element check needs PyNiteFEA, which is not installed: {INSTALL_HINT}")


class UnstableFrame(ValueError):
    """PyNite reports the frame of a design at a pose unstable (a mechanism: a singular pose)."""


def fe_available() -> bool:
    """Whether PyNiteFEA (the ``Pynite`` package) can be imported."""
    return importlib.util.find_spec("Pynite") is not None


def _fe_model_class():
    if not fe_available():
        raise FeExtraMissing()
    from Pynite import FEModel3D

    return FEModel3D


def _pynite_version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("PyNiteFEA")
    except PackageNotFoundError:
        return "unknown"


# ---------------------------------------------------------------------------------------------
# the frame


@dataclass(frozen=True)
class RigFrame:
    """A rig built as a PyNite frame at one pose (:func:`build_frame`), not yet solved.

    Attributes
    ----------
    model : Pynite.FEModel3D
    n : numpy.ndarray, shape (3,)
        Loading direction (the platform axis).
    force : float
        Signed test force along n, N (> 0 pushes the specimen).
    legs : tuple of 6 (str, str, str)
        Member names of each leg: barrel, series member, rod.
    starts : numpy.ndarray, shape (6, 3)
        Where each of those members starts, mm from B_i along the leg.
    stress_per_moment : numpy.ndarray, shape (6, 3)
        Outer fibre distance over I of each member, 1/mm³ (bending stress = M times it); NaN
        when the leg sizes are not set.
    has_weight : bool
        The ``weight`` load case exists (a mass is set).
    """

    model: Any
    n: np.ndarray
    force: float
    legs: tuple[tuple[str, str, str], ...]
    starts: np.ndarray
    stress_per_moment: np.ndarray
    has_weight: bool

    @property
    def size(self) -> dict[str, int]:
        """Nodes and members of the frame."""
        return {"nodes": len(self.model.nodes), "members": len(self.model.members)}


def _node(model, name: str, point_mm) -> None:
    model.add_node(name, *(float(v) * _M_PER_MM for v in point_mm))


def _section(model, name: str, area_mm2: float, inertia_mm4: float) -> None:
    """A round section: area, both second moments, torsion constant 2 I (mm² and mm⁴ in)."""
    a, i = float(area_mm2) * _M_PER_MM**2, float(inertia_mm4) * _M_PER_MM**4
    model.add_section(name, a, i, i, 2.0 * i)


def _scalar(a) -> float:
    return float(np.asarray(a, dtype=float).reshape(()))


def _single(mech: Mechanism) -> None:
    if mech.batch_shape != ():
        raise ValueError(f"mech must be one design (batch shape ()), got batch shape {mech.batch_shape}")


def build_frame(mech: Mechanism, p, R, force: float, *, self_weight: bool = True,
                stiffness_ratio: float = PLATFORM_STIFFNESS_RATIO) -> RigFrame:
    """The rig of one design at the pose ``(p, R)`` as a PyNite frame (the module docstring).

    Parameters
    ----------
    mech : Mechanism
        One design (batch shape ``()``).
    p, R : array_like, shapes (3,), (3, 3)
        The pose (platform centre, mm; rotation).
    force : float
        Signed test force along n, N: the load case ``test`` applies ``-force n`` at Q.
    self_weight : bool
        Add the load case ``weight`` when a mass is set.
    stiffness_ratio : float
        Stiffness of the platform members over the stiffest leg's.

    Returns
    -------
    RigFrame

    Raises
    ------
    FeExtraMissing
        PyNiteFEA is not installed.
    ValueError
        The design's leg bodies do not fit (``barrel_length`` not below every leg's length).
    """
    FEModel3D = _fe_model_class()
    _single(mech)
    p = np.asarray(p, dtype=float).reshape(3)
    R = np.asarray(R, dtype=float).reshape(3, 3)
    n = R[:, 2]
    v = leg_vectors(mech, p, R)
    lengths = np.linalg.norm(v, axis=-1)
    s = v / lengths[:, None]
    B = np.asarray(mech.base_joints, dtype=float)
    A = B + v
    c = _scalar(mech.barrel_length)
    if not np.all(c < lengths):
        raise ValueError(
            f"barrel_length must be below every leg's length for the frame, got {c:g} mm with legs of "
            f"{lengths.min():.6g} mm to {lengths.max():.6g} mm"
        )
    E = _scalar(mech.rig_value("youngs_modulus"))
    G = E / (2.0 * (1.0 + POISSON))
    sec = {k: _scalar(val) for k, val in leg_sections(mech).items()}
    sized = sec["EI_b"] > 0 and sec["EI_r"] > 0
    hydraulic = mech.leg_model == "hydraulic"
    exposed = lengths - c
    Ls = SERIES_FRACTION * exposed
    k_leg = leg_stiffnesses(mech, lengths)

    model = FEModel3D()
    model.add_material("steel", E * _PA_PER_MPA, G * _PA_PER_MPA, POISSON, 0.0)

    # sections of the legs: axial areas by leg model, bending sections (and torsion J = 2 I)
    if hydraulic:
        k_oil = oil_stiffness(mech, lengths)
        joints = 0.0
        for name in ("u_joint_stiffness", "s_joint_stiffness"):
            kj = _scalar(mech.rig_value(name)) * _N_PER_MM_PER_KN_PER_UM
            joints += 1.0 / kj if kj > 0 else 0.0
        series_compliance = Ls / (E * sec["A_r"]) + 1.0 / k_oil + joints
        A_barrel = np.full(6, sec["A_b"])
        A_rod = np.full(6, sec["A_r"])
        A_series = Ls / (E * series_compliance)
    else:
        area = _scalar(mech.leg_rigidity) / E
        A_barrel = A_rod = A_series = np.full(6, area)
    if sized:
        I_b, I_r = sec["EI_b"] / E, sec["EI_r"] / E
        fibre_b, fibre_r = _scalar(mech.barrel_radius) / I_b, _scalar(mech.rod_radius) / I_r
    else:
        I_b = I_r = (_scalar(mech.leg_rigidity) / E) ** 2 / (4.0 * math.pi)  # a solid bar of the leg's EA
        fibre_b = fibre_r = math.nan

    # the platform, far stiffer than the legs
    ra = A - p
    L_platform = [float(np.linalg.norm(ra[i])) for i in range(6)]
    L_platform += [float(np.linalg.norm(A[(i + 1) % 6] - A[i])) for i in range(6)]
    L_rod = _scalar(mech.rod_length)
    L_ref = max(max(L_platform), L_rod)
    k_ref = stiffness_ratio * float(np.max(k_leg))
    A_rigid = k_ref * L_ref / E
    I_rigid = k_ref * L_ref**3 / (3.0 * E)
    _section(model, "rigid", A_rigid, I_rigid)

    # the loading rod with the load cell in series
    r_lr = _scalar(mech.loading_rod_radius)
    A_lr, I_lr = (math.pi * r_lr**2, math.pi * r_lr**4 / 4.0) if r_lr > 0 else (A_rigid, I_rigid)
    k_cell = _scalar(mech.rig_value("load_cell_stiffness")) * _N_PER_MM_PER_KN_PER_UM
    if k_cell > 0:
        A_lr = L_rod / (E * (L_rod / (E * A_lr) + 1.0 / k_cell))
    _section(model, "loading_rod", A_lr, I_lr)

    q = p + mech.rod_sign * L_rod * n
    _node(model, "P", p)
    _node(model, "Q", q)
    model.add_member("loading_rod", "P", "Q", "steel", "loading_rod")
    legs = []
    starts = np.zeros((6, 3))
    for i in range(6):
        k = i + 1
        e1 = B[i] + c * s[i]
        e2 = B[i] + (c + Ls[i]) * s[i]
        for name, point in ((f"B{k}", B[i]), (f"E{k}", e1), (f"G{k}", e2), (f"A{k}", A[i])):
            _node(model, name, point)
        model.def_support(f"B{k}", True, True, True, True, True, True)
        _section(model, f"barrel{k}", A_barrel[i], I_b)
        _section(model, f"series{k}", A_series[i], I_r)
        _section(model, f"rod{k}", A_rod[i], I_r)
        names = (f"barrel{k}", f"series{k}", f"rod{k}")
        model.add_member(names[0], f"B{k}", f"E{k}", "steel", f"barrel{k}")
        model.add_member(names[1], f"E{k}", f"G{k}", "steel", f"series{k}")
        model.add_member(names[2], f"G{k}", f"A{k}", "steel", f"rod{k}")
        model.def_releases(names[0], Ryi=True, Rzi=True)  # universal joint: both bending moments free
        model.def_releases(names[2], Rxj=True, Ryj=True, Rzj=True)  # spherical joint: no moment
        legs.append(names)
        starts[i] = (0.0, c, c + Ls[i])
    for i in range(6):
        model.add_member(f"spoke{i + 1}", "P", f"A{i + 1}", "steel", "rigid")
        model.add_member(f"ring{i + 1}", f"A{i + 1}", f"A{(i + 1) % 6 + 1}", "steel", "rigid")

    load = -float(force) * n
    for axis, value in zip(("FX", "FY", "FZ"), load, strict=True):
        if value != 0.0:
            model.add_node_load("Q", axis, float(value), case="test")
    model.add_load_combo("test", {"test": 1.0})
    has_weight = bool(self_weight and mech.has_mass)
    if has_weight:
        _add_weight(model, mech, p, R, s, lengths, c, Ls)
        model.add_load_combo("weight", {"weight": 1.0})
    stress = np.array([[fibre_b, fibre_r, fibre_r]] * 6)
    return RigFrame(model, n.copy(), float(force), tuple(legs), starts, stress, has_weight)


def _add_weight(model, mech: Mechanism, p, R, s, lengths, c, Ls) -> None:
    """The load case ``weight``: the moving mass at P, the barrels' and rods' weights as member loads."""
    g = np.asarray(mech.gravity, dtype=float)
    m = _scalar(mech.moving_mass)
    if m > 0:
        w = m * g
        moment = np.cross(R @ np.asarray(mech.moving_com, dtype=float), w)
        for axis, value in zip(("FX", "FY", "FZ", "MX", "MY", "MZ"), (*w, *moment * _M_PER_MM), strict=True):
            if value != 0.0:
                model.add_node_load("P", axis, float(value), case="weight")
    mb, cb = _scalar(mech.barrel_mass), _scalar(mech.barrel_com)
    mr, cr = _scalar(mech.rod_mass), _scalar(mech.rod_com)
    for i in range(6):
        k = i + 1
        length = float(lengths[i])
        bounds = [(f"barrel{k}", 0.0, c), (f"series{k}", c, c + Ls[i]), (f"rod{k}", c + Ls[i], length)]
        for mass, centre, own, room in ((mb, cb, bounds[0], c), (mr, length - cr, bounds[2], length)):
            if mass <= 0:
                continue
            weight = mass * g
            along = float(weight @ s[i])
            name, x0, x1 = own
            if along != 0.0:
                w = along / ((x1 - x0) * _M_PER_MM)
                model.add_member_dist_load(name, "Fx", w, w, case="weight")
            across = weight - along * s[i]
            centre = min(max(centre, 0.0), length)  # a centre of mass outside the leg: its nearer end
            if not 0.0 < centre < room:
                room = length
            half = min(centre, room - centre)
            _spread(model, bounds, across, centre - half, centre + half)


def _spread(model, bounds, force, a: float, b: float) -> None:
    """The global force vector ``force`` spread uniformly over ``[a, b]`` (mm from B_i) across
    the members ``bounds`` = [(name, start, end)], or at the point ``a`` when ``b - a`` is 0."""
    comps = [(axis, float(f)) for axis, f in zip(("FX", "FY", "FZ"), force, strict=True) if f != 0.0]
    if not comps:
        return
    if b - a <= 1e-9 * max(1.0, b):
        for name, x0, x1 in bounds:
            if x0 <= a <= x1:
                for axis, f in comps:
                    model.add_member_pt_load(name, axis, f, (a - x0) * _M_PER_MM, case="weight")
                return
        return
    for name, x0, x1 in bounds:
        lo, hi = max(a, x0), min(b, x1)
        if hi - lo > 1e-12 * max(1.0, hi):
            for axis, f in comps:
                w = f / ((b - a) * _M_PER_MM)
                model.add_member_dist_load(name, axis, w, w, (lo - x0) * _M_PER_MM, (hi - x0) * _M_PER_MM,
                                           case="weight")


# ---------------------------------------------------------------------------------------------
# solving


@dataclass(frozen=True)
class FrameResult:
    """What the solved frame of one pose says (:func:`solve_frame`).

    Attributes
    ----------
    axial_stiffness_kn_per_um : float
        Test force over Q's deflection along it, kN/µm.
    deflection_um : float
        Q's deflection along the test force under it, µm (> 0).
    leg_forces_n : numpy.ndarray, shape (6,)
        Axial force of each series member (the actuator) under the test force and the weight,
        N (> 0 compression: the leg pushes the platform, as the model's ``F_i``).
    leg_forces_test_n : numpy.ndarray, shape (6,)
        The same under the test force alone.
    weight_deflection_um : float
        Q's deflection along the test force under the weight alone, µm (0 without masses).
    max_bending_moment_n_mm, moment_at_mm : numpy.ndarray, shape (6,)
        The largest resultant bending moment along each leg under the weight, N mm, and where it
        is (mm from B_i).
    max_bending_stress_mpa, stress_at_mm : numpy.ndarray, shape (6,)
        The largest bending stress (outer fibre) along each leg under the weight, MPa, and where
        it is (mm from B_i; the rod's smaller section may put it elsewhere than the largest
        moment); NaN when the leg sizes are not set.
    """

    axial_stiffness_kn_per_um: float
    deflection_um: float
    leg_forces_n: np.ndarray
    leg_forces_test_n: np.ndarray
    weight_deflection_um: float
    max_bending_moment_n_mm: np.ndarray
    moment_at_mm: np.ndarray
    max_bending_stress_mpa: np.ndarray
    stress_at_mm: np.ndarray


def _analyse(frame: RigFrame, label: str) -> None:
    model = frame.model
    console = io.StringIO()
    try:
        with contextlib.redirect_stdout(console):
            model.analyze_linear(check_stability=True, sparse=True)
    except Exception as exc:  # PyNite raises a bare Exception for an unstable structure
        text = " ".join(str(exc).split()).rstrip(".")
        if not any(word in text.lower() for word in ("unstable", "singular", "instability")):
            raise
        printed = [line.strip("* ").strip() for line in console.getvalue().splitlines() if line.strip()]
        detail = f" ({'; '.join(printed[:3])})" if printed else ""
        raise UnstableFrame(
            f"{label}: PyNite reports the frame unstable: {text}{detail}. The pose is singular (or nearly so): "
            "the legs cannot hold the platform there; check the design with `hexaload pose`"
        ) from None


def _displacement(model, node: str, combo: str) -> np.ndarray:
    nd = model.nodes[node]
    return np.array([nd.DX[combo], nd.DY[combo], nd.DZ[combo]], dtype=float) / _M_PER_MM


#: A linear solution whose largest displacement exceeds this fraction of the shortest leg is no
#: small-displacement solution: the frame is (nearly) a mechanism there.
SMALL_DISPLACEMENT = 0.01


def _check_small(frame: RigFrame, label: str) -> None:
    model = frame.model
    legs = [model.members[names[0]].L() + model.members[names[1]].L() + model.members[names[2]].L()
            for names in frame.legs]
    limit = SMALL_DISPLACEMENT * min(legs) / _M_PER_MM
    for combo in model.load_combos:
        worst = max(float(np.linalg.norm(_displacement(model, name, combo))) for name in model.nodes)
        if not worst <= limit:
            raise UnstableFrame(
                f"{label}: the frame's largest displacement under the {combo} load is {worst:.6g} mm, more than "
                f"{SMALL_DISPLACEMENT:g} of the shortest leg ({limit:.6g} mm): PyNite's linear solution is no "
                "small-displacement one, the frame is (nearly) a mechanism there; the pose is singular or nearly so"
            )


def solve_frame(frame: RigFrame, *, label: str = "the frame") -> FrameResult:
    """Solve a frame of :func:`build_frame` (first-order) and read its results.

    Parameters
    ----------
    frame : RigFrame
    label : str
        Names the design and pose in an error message.

    Raises
    ------
    UnstableFrame
        PyNite reports the structure unstable, or its displacements are not finite or larger than
        ``SMALL_DISPLACEMENT`` of the shortest leg (a mechanism PyNite's residual check let pass).
    """
    _analyse(frame, label)
    model = frame.model
    _check_small(frame, label)
    direction = -math.copysign(1.0, frame.force) * frame.n  # the test force's direction at Q
    u = _displacement(model, "Q", "test")
    along = float(u @ direction)
    if not np.all(np.isfinite(u)) or along <= 0.0:
        raise UnstableFrame(f"{label}: the frame's deflection at Q is not finite and positive ({along!r} mm): "
                            "PyNite's solution is unusable; the pose is singular or nearly so")
    stiffness = abs(frame.force) / along / _N_PER_MM_PER_KN_PER_UM
    def series_force(combo_name: str) -> np.ndarray:
        return np.array([model.members[names[1]].axial(0.5 * model.members[names[1]].L(), combo_name)
                         for names in frame.legs])

    forces_test = series_force("test")
    forces = forces_test + series_force("weight") if frame.has_weight else forces_test  # linear: the cases add
    moment, moment_at = np.zeros(6), np.zeros(6)
    stress, stress_at = np.full(6, np.nan), np.full(6, np.nan)
    sag = 0.0
    if frame.has_weight:
        sag = float(_displacement(model, "Q", "weight") @ direction) * 1e3
        for i, names in enumerate(frame.legs):
            for j, name in enumerate(names):
                member = model.members[name]
                my = member.moment_array("My", BENDING_POINTS, "weight")
                mz = member.moment_array("Mz", BENDING_POINTS, "weight")
                m = np.hypot(my[1], mz[1]) / _M_PER_MM  # N mm
                x = frame.starts[i, j] + np.asarray(my[0], dtype=float) / _M_PER_MM
                k = int(np.argmax(m))
                if m[k] > moment[i]:
                    moment[i], moment_at[i] = m[k], x[k]
                sig = m[k] * frame.stress_per_moment[i, j]  # one section per member: the largest moment's
                if math.isfinite(sig) and not sig <= stress[i]:
                    stress[i], stress_at[i] = sig, x[k]
    return FrameResult(stiffness, along * 1e3, forces, forces_test, sag, moment, moment_at, stress, stress_at)


def frame_axial_stiffness(mech: Mechanism, p, R, *, stiffness_ratio: float = PLATFORM_STIFFNESS_RATIO) -> float:
    """The frame's stiffness along n at Q, kN/µm, with the model's physics: no weight, the legs
    loaded axially only (compare :func:`hexaload.model.statics.axial_stiffness`)."""
    force = _scalar(mech.test_force)
    frame = build_frame(mech, p, R, force, self_weight=False, stiffness_ratio=stiffness_ratio)
    return solve_frame(frame).axial_stiffness_kn_per_um


# ---------------------------------------------------------------------------------------------
# the model's side and the poses


def model_at_pose(mech: Mechanism, p, R, force: float) -> dict[str, Any]:
    """hexaload's numbers at one pose: axial stiffness and Q's deflection along the test force,
    leg forces with gravity, LSI and each leg's stiffness and buckling margin."""
    _single(mech)
    p = np.asarray(p, dtype=float)
    R = np.asarray(R, dtype=float)
    lengths = np.linalg.norm(leg_vectors(mech, p, R), axis=-1)
    margins = buckling_margins(mech, p, R, force)
    return {
        "axial_stiffness_kn_per_um": float(axial_stiffness(mech, p, R)),
        "deflection_um": float(axial_compliance(mech, p, R)) * abs(force) * 1e3,
        "lsi_kn_per_um": float(stiffness_index(mech, p, R)),
        "leg_forces_n": static_leg_forces(mech, p, R, force),
        "leg_stiffness_n_per_mm": leg_stiffnesses(mech, lengths),
        "leg_lengths_mm": lengths,
        "buckling_margins": margins,
    }


@dataclass(frozen=True)
class CheckPose:
    """A pose of the check.

    Attributes
    ----------
    key : str
        ``home``, ``wsi_limit``, ``least_axial_stiffness`` or ``least_buckling_margin``.
    psi_deg, phi_deg : float
        The loading direction n(ψ, φ).
    force_n : float
        Signed test force, N (> 0 pushes the specimen).
    """

    key: str
    psi_deg: float
    phi_deg: float
    force_n: float

    @property
    def label(self) -> str:
        """The pose's name in reports (``"least axial stiffness"``)."""
        return POSE_LABELS.get(self.key, self.key)


def _senses(mech: Mechanism) -> list[float]:
    f = _scalar(mech.test_force)
    return {"push": [f], "pull": [-f], "both": [f, -f]}[mech.force_sense]


def dense_cap_search(mech: Mechanism, wsi_deg: float, *, psi_step_deg: float = 0.5,
                     phi_step_deg: float = 1.0) -> dict[str, Any]:
    """The poses of least axial stiffness and of least buckling margin over the cap ψ ≤ WSI.

    A dense numpy grid: rings every ``psi_step_deg`` (at most) from the pole to the boundary
    ring ψ = WSI, each at every azimuth ``phi_step_deg`` apart over the full circle, the rig's
    test force (both senses for ``test_force_sense = "both"``).

    Returns
    -------
    dict
        ``poses`` (the grid's size), ``least_axial_stiffness`` (``psi_deg``, ``phi_deg``,
        ``value``) and ``least_buckling_margin`` (``psi_deg``, ``phi_deg``, ``force_n``,
        ``value``, or None when no leg is compressed or the leg sizes are not set).
    """
    _single(mech)
    n_psi = max(2, math.ceil(wsi_deg / psi_step_deg - 1e-9) + 1) if wsi_deg > 0 else 1
    psi = np.linspace(0.0, wsi_deg, n_psi)
    phi = np.arange(0.0, 360.0, phi_step_deg)
    pp, ff = np.meshgrid(np.deg2rad(psi), np.deg2rad(phi), indexing="ij")
    p, R = loading_pose(mech, pp, ff)
    k = axial_stiffness(mech, p, R)
    a = np.unravel_index(int(np.nanargmin(k)), k.shape)
    out: dict[str, Any] = {
        "poses": int(k.size),
        "psi_step_deg": float(psi[1] - psi[0]) if n_psi > 1 else 0.0,
        "phi_step_deg": float(phi_step_deg),
        "least_axial_stiffness": {"psi_deg": float(psi[a[0]]), "phi_deg": float(phi[a[1]]), "value": float(k[a])},
        "least_buckling_margin": None,
    }
    best = None
    for force in _senses(mech):
        margin = buckling_margins(mech, p, R, force).min(axis=-1)
        finite = np.isfinite(margin)
        if not finite.any():
            continue
        j = np.unravel_index(int(np.argmin(np.where(finite, margin, np.inf))), margin.shape)
        if best is None or margin[j] < best["value"]:
            best = {"psi_deg": float(psi[j[0]]), "phi_deg": float(phi[j[1]]), "force_n": float(force),
                    "value": float(margin[j])}
    out["least_buckling_margin"] = best
    return out


def check_poses_of(mech: Mechanism, *, settings: IndexSettings | None = None, label: str = "design",
                   psi_step_deg: float = 0.5, phi_step_deg: float = 1.0) -> tuple[list[CheckPose], dict[str, Any]]:
    """The poses of the check of one design and the record of how they were found.

    Home; the WSI-limiting pose (ψ = WSI at the limit's azimuth); the poses of least axial
    stiffness and of least buckling margin of :func:`dense_cap_search` (the latter when the leg
    sizes are set and a leg is compressed).

    Raises
    ------
    ValueError
        The design has no home pose.
    """
    _single(mech)
    if not bool(mech.has_home):
        raise ValueError(f"{label}: no home pose (the home leg length is shorter than the joints' offset)")
    ind = compute_indices(mech, settings=settings)
    wsi = float(ind.wsi_deg)
    senses = _senses(mech)
    poses = [CheckPose("home", 0.0, 0.0, senses[0])]
    dense = None
    if wsi > 0:  # WSI = 0: the home pose is infeasible (perhaps singular), there is no cap to search
        poses.append(CheckPose("wsi_limit", wsi, float(ind.limit_azimuth_deg), senses[0]))
        dense = dense_cap_search(mech, wsi, psi_step_deg=psi_step_deg, phi_step_deg=phi_step_deg)
        la = dense["least_axial_stiffness"]
        poses.append(CheckPose("least_axial_stiffness", la["psi_deg"], la["phi_deg"], senses[0]))
        lb = dense["least_buckling_margin"]
        if lb is not None:
            poses.append(CheckPose("least_buckling_margin", lb["psi_deg"], lb["phi_deg"], lb["force_n"]))
    record = {
        "wsi_deg": wsi,
        "wsi_limit": str(ind.limit_descriptions()),
        "wsi_limit_azimuth_deg": float(ind.limit_azimuth_deg),
        "dense_search": dense,
        "kernel_min_axial_stiffness_kn_per_um": _number(ind.min_axial_stiffness_kn_per_um),
        "kernel_min_buckling_margin": _number(ind.min_buckling_margin),
    }
    return poses, record


def _number(x) -> float | None:
    x = float(np.asarray(x, dtype=float).reshape(()))
    return x if math.isfinite(x) else None


def _numbers(a) -> list[float | None]:
    return [_number(v) for v in np.asarray(a, dtype=float).ravel()]


# ---------------------------------------------------------------------------------------------
# the check of a design


@dataclass(frozen=True)
class FeCheck:
    """The finite-element check of one design (:func:`fe_check`).

    Attributes
    ----------
    label : str
        The design as the user named it.
    design : numpy.ndarray, shape (5,)
    rig : Rig
    search : dict
        How the poses were found (:func:`check_poses_of`).
    poses : list of dict
        Per pose: the pose, ``model`` (:func:`model_at_pose`), ``frame`` (:class:`FrameResult`
        as a dict) and the differences.
    frame : dict
        The frame's settings and size.
    seconds : float
        Wall-clock time of the check.
    notes : tuple of str
        What the reader should know (no masses: no bending; no leg sizes: no stress, no margin).
    """

    label: str
    design: np.ndarray
    rig: Rig
    search: dict[str, Any]
    poses: list[dict[str, Any]]
    frame: dict[str, Any]
    seconds: float = 0.0
    notes: tuple[str, ...] = field(default_factory=tuple)

    def to_dict(self) -> dict[str, Any]:
        """The content of ``fe.json`` (strict JSON: NaN and inf as null; ``seconds`` is the only
        entry that differs between two runs of the same check)."""
        return {
            "format": FE_FORMAT,
            "version": 1,
            "design_label": self.label,
            "design": dict(zip(GENE_NAMES, self.design.tolist(), strict=True)),
            "rig": self.rig.model_dump(mode="json"),
            "leg_model": self.rig.leg_model,
            "frame": self.frame,
            "search": self.search,
            "poses": self.poses,
            "seconds": self.seconds,
            "notes": list(self.notes),
        }

    def markdown(self) -> str:
        """``fe.md``: the side-by-side tables."""
        return fe_markdown(self.to_dict())

    def write(self, out: str | Path) -> dict[str, Path]:
        """Write ``fe.json`` and ``fe.md`` into folder ``out`` (atomically); return their paths."""
        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        doc = self.to_dict()
        paths = {"json": out / "fe.json", "md": out / "fe.md"}
        atomic_write_text(paths["json"], dumps(doc, indent=2) + "\n")
        atomic_write_text(paths["md"], fe_markdown(doc))
        return paths


def fe_check(design: Design | Sequence[float] | np.ndarray, rig: Rig | None = None, *, label: str | None = None,
             settings: IndexSettings | None = None, psi_step_deg: float = 0.5,
             phi_step_deg: float = 1.0) -> FeCheck:
    """Build and solve the frame of one design at the poses of :func:`check_poses_of` and put
    its answers beside hexaload's model.

    Parameters
    ----------
    design : Design or array_like, shape (5,)
    rig : Rig, optional
    label : str, optional
        How the design is named in messages and reports (default: its genes).
    settings : IndexSettings, optional
        Accuracy of the WSI search.
    psi_step_deg, phi_step_deg : float
        Grid of the dense search over the cap.

    Returns
    -------
    FeCheck

    Raises
    ------
    FeExtraMissing
        PyNiteFEA is not installed.
    UnstableFrame
        PyNite reports a frame unstable (the message names the design and the pose).
    ValueError
        The design has no home pose, or its leg bodies do not fit it.
    """
    _fe_model_class()  # the extra first: nothing is computed without it
    t0 = time.perf_counter()
    rig = Rig() if rig is None else rig
    x = design.to_array() if isinstance(design, Design) else np.asarray(design, dtype=float)
    label = label if label is not None else "design " + ",".join(f"{v:g}" for v in x)
    mech = mechanism(x, rig)
    if not bool(mech.fits):
        from hexaload.model.design import leg_size_problem

        problem = leg_size_problem(rig.barrel_diameter, rig.bore_diameter, rig.rod_diameter)
        reason = problem or f"barrel_length {float(mech.barrel_length):g} mm is not below l_min {float(mech.l_min):g} mm"
        raise ValueError(f"{label}: the leg bodies do not fit the design ({reason})")
    poses, search = check_poses_of(mech, settings=settings, label=label, psi_step_deg=psi_step_deg,
                                   phi_step_deg=phi_step_deg)
    rows = []
    size: dict[str, int] = {}
    for pose in poses:
        p, R = loading_pose(mech, math.radians(pose.psi_deg), math.radians(pose.phi_deg))
        frame = build_frame(mech, p, R, pose.force_n)
        size = frame.size
        where = f"{label}, pose {pose.label} (psi {pose.psi_deg:.6g} deg, phi {pose.phi_deg:.6g} deg)"
        res = solve_frame(frame, label=where)
        try:
            mod = model_at_pose(mech, p, R, pose.force_n)
        except np.linalg.LinAlgError:
            raise UnstableFrame(
                f"{where}: hexaload's model is singular there (the Jacobian or K is not invertible), although PyNite "
                "solved the frame under these loads: the legs cannot hold the platform against every load"
            ) from None
        rows.append(_pose_row(pose, R[:, 2], mod, res))
    frame_doc = {
        "engine": f"PyNiteFEA {_pynite_version()}",
        "analysis": "first-order (linear) static",
        "platform_stiffness_ratio": PLATFORM_STIFFNESS_RATIO,
        "series_fraction": SERIES_FRACTION,
        "bending_points_per_member": BENDING_POINTS,
        "leg_sections_set": bool(mech.has_body) and float(np.asarray(leg_sections(mech)["EI_r"])) > 0,
        "masses_set": bool(mech.has_mass),
        **size,
    }
    notes = []
    if not bool(mech.has_mass):
        notes.append("no mass is set in the rig: the frame carries the test force only, so it adds no bending")
    if not frame_doc["leg_sections_set"]:
        notes.append("the barrel and rod diameters are not set: no bending stress (the moments are reported) "
                     "and no buckling margin")
    return FeCheck(label, x, rig, search, rows, frame_doc, time.perf_counter() - t0, tuple(notes))


def _pose_row(pose: CheckPose, n: np.ndarray, mod: dict[str, Any], res: FrameResult) -> dict[str, Any]:
    k_m, k_f = mod["axial_stiffness_kn_per_um"], res.axial_stiffness_kn_per_um
    dF = res.leg_forces_n - mod["leg_forces_n"]
    return {
        "key": pose.key,
        "label": pose.label,
        "psi_deg": pose.psi_deg,
        "phi_deg": pose.phi_deg,
        "n": n.tolist(),
        "force_n": pose.force_n,
        "model": {
            "axial_stiffness_kn_per_um": k_m,
            "deflection_um": mod["deflection_um"],
            "lsi_kn_per_um": mod["lsi_kn_per_um"],
            "leg_forces_n": _numbers(mod["leg_forces_n"]),
            "leg_stiffness_n_per_mm": _numbers(mod["leg_stiffness_n_per_mm"]),
            "leg_lengths_mm": _numbers(mod["leg_lengths_mm"]),
            "buckling_margins": _numbers(mod["buckling_margins"]),
        },
        "frame": {
            "axial_stiffness_kn_per_um": k_f,
            "deflection_um": res.deflection_um,
            "leg_forces_n": _numbers(res.leg_forces_n),
            "leg_forces_test_only_n": _numbers(res.leg_forces_test_n),
            "weight_deflection_um": res.weight_deflection_um,
            "total_deflection_um": res.deflection_um + res.weight_deflection_um,
            "max_bending_moment_n_mm": _numbers(res.max_bending_moment_n_mm),
            "max_bending_stress_mpa": _numbers(res.max_bending_stress_mpa),
            "max_moment_at_mm": _numbers(res.moment_at_mm),
            "max_bending_stress_at_mm": _numbers(res.stress_at_mm),
        },
        "difference": {
            "axial_stiffness_relative": (k_f - k_m) / k_m,
            "leg_force_max_abs_n": float(np.max(np.abs(dF))),
        },
    }


# ---------------------------------------------------------------------------------------------
# writing


def _fmt(x: Any, digits: int = 4) -> str:
    if x is None:
        return "—"
    if isinstance(x, str):
        return x
    x = float(x)
    if not math.isfinite(x):
        return "—"
    return f"{x:.{digits}g}"


def _poses_text(se: dict[str, Any]) -> str:
    dense = se["dense_search"]
    if dense is None:
        return (f"Poses: WSI {se['wsi_deg']:.4g}° (limit {se['wsi_limit']}): the home pose is infeasible and there is no "
                "cap to search; the check is the home pose alone.\n\n")
    return (
        f"Poses: WSI {se['wsi_deg']:.4g}° (limit {se['wsi_limit']} at φ = {se['wsi_limit_azimuth_deg']:.4g}°); the "
        f"least axial stiffness and least buckling margin from a dense search of {dense['poses']} poses of the cap "
        f"(rings {dense['psi_step_deg']:.3g}° apart, azimuths {dense['phi_step_deg']:.3g}°): "
        f"{_fmt(dense['least_axial_stiffness']['value'])} kN/µm (the index `min_axial_stiffness_kn_per_um`: "
        f"{_fmt(se['kernel_min_axial_stiffness_kn_per_um'])}), buckling margin "
        f"{_fmt((dense['least_buckling_margin'] or {}).get('value'))} (the index `min_buckling_margin`: "
        f"{_fmt(se['kernel_min_buckling_margin'])}).\n\n"
    )


def fe_markdown(doc: dict[str, Any]) -> str:
    """``fe.md`` from the content of ``fe.json``."""
    design = ", ".join(f"{k} {v:g}" for k, v in doc["design"].items())
    fr = doc["frame"]
    se = doc["search"]
    parts = [
        f"# The finite-element check: {doc['design_label']}\n\n",
        f"Design {design}; leg model `{doc['leg_model']}`. The rig as a 3-D frame in {fr['engine']} "
        f"({fr['analysis']}; {fr.get('nodes', '?')} nodes, {fr.get('members', '?')} members; platform "
        f"{fr['platform_stiffness_ratio']:g} times stiffer than the stiffest leg), solved at {len(doc['poses'])} poses "
        f"(the time it took is in fe.json), beside hexaload's model (statics of SPEC §11.2, stiffness of §11.3). "
        "Stiffness along n at Q with the platform free to turn, the loading rod and load cell in series; "
        "leg forces > 0 push the platform; the test force's sense per pose.\n\n",
        _poses_text(se),
        "## Stiffness and deflection at Q\n\n",
    ]
    header = ["pose", "ψ (°)", "φ (°)", "force (N)", "k model (kN/µm)", "k frame (kN/µm)", "relative difference",
              "δ model (µm)", "δ frame (µm)", "largest |ΔF| (N)"]
    rows = []
    for r in doc["poses"]:
        rows.append([r["label"], _fmt(r["psi_deg"]), _fmt(r["phi_deg"]), _fmt(r["force_n"], 6),
                     _fmt(r["model"]["axial_stiffness_kn_per_um"], 6), _fmt(r["frame"]["axial_stiffness_kn_per_um"], 6),
                     f"{r['difference']['axial_stiffness_relative']:.2e}", _fmt(r["model"]["deflection_um"], 5),
                     _fmt(r["frame"]["deflection_um"], 5), f"{r['difference']['leg_force_max_abs_n']:.2e}"])
    parts.append(table_to_markdown(header, rows))
    parts.append("\n## What the frame adds: the legs' bending under their own weight\n\n")
    if not fr["masses_set"]:
        parts.append("No mass is set in the rig, so the frame carries the test force only and its legs do not bend "
                     "(set `barrel_mass`, `rod_mass`, `moving_mass` in `[rig]`).\n")
    else:
        header = ["pose", "sag of Q (µm)", "Q under force and weight (µm)",
                  *[f"leg {i} (MPa)" for i in range(1, 7)]]
        rows = []
        for r in doc["poses"]:
            f = r["frame"]
            stress = f["max_bending_stress_mpa"] if fr["leg_sections_set"] else [None] * 6
            rows.append([r["label"], _fmt(f["weight_deflection_um"]), _fmt(f["total_deflection_um"], 5),
                         *[_fmt(v) for v in stress]])
        parts.append("Largest bending stress per leg (outer fibre, under the weight alone; the test force bends "
                     "no leg), and Q's deflection along the test force under the weight:\n\n")
        parts.append(table_to_markdown(header, rows))
    parts.append("\n## Leg forces per pose\n\n")
    for r in doc["poses"]:
        m, f = r["model"], r["frame"]
        parts.append(f"### {r['label']}: ψ = {_fmt(r['psi_deg'])}°, φ = {_fmt(r['phi_deg'])}°, force {_fmt(r['force_n'], 6)} N\n\n")
        header = ["leg", "length (mm)", "k_i (N/µm)", "F model (N)", "F frame (N)", "difference (N)",
                  "largest bending moment (N mm)", "at (mm from B)", "largest bending stress (MPa)", "at (mm from B)",
                  "buckling margin (model)"]
        rows = []
        for i in range(6):
            fm, ff = m["leg_forces_n"][i], f["leg_forces_n"][i]
            rows.append([str(i + 1), _fmt(m["leg_lengths_mm"][i], 6), _fmt(m["leg_stiffness_n_per_mm"][i] / 1e3, 5),
                         _fmt(fm, 7), _fmt(ff, 7), f"{ff - fm:.2e}", _fmt(f["max_bending_moment_n_mm"][i]),
                         _fmt(f["max_moment_at_mm"][i]), _fmt(f["max_bending_stress_mpa"][i]),
                         _fmt(f["max_bending_stress_at_mm"][i]),
                         "tension" if m["buckling_margins"][i] is None and m["leg_forces_n"][i] <= 0
                         else _fmt(m["buckling_margins"][i])])
        parts.append(table_to_markdown(header, rows) + "\n")
    for note in doc.get("notes", []):
        parts.append(f"Note: {note}.\n\n")
    return "".join(parts)


def run_fe_check(design: Design | Sequence[float] | np.ndarray, out: str | Path, rig: Rig | None = None, *,
                 label: str | None = None, settings: IndexSettings | None = None) -> FeCheck:
    """:func:`fe_check` and write ``fe.json`` and ``fe.md`` into ``out``."""
    result = fe_check(design, rig, label=label, settings=settings)
    result.write(out)
    return result
