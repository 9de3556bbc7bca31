"""Leg models (SPEC §11.3), the stiffness the specimen sees, and buckling (SPEC §11.4), batched.

* ``leg_model = "rigidity"``: ``k_i = leg_rigidity / l_i`` (the paper's optimisation-stage
  model). ``"hydraulic"``: barrel, rod, the closed oil column of a double-acting cylinder at the
  piston's position and both joints in series,
  ``1/k_i = c/(E A_b) + (l_i - c)/(E A_r) + 1/k_oil,i + 1/k_u + 1/k_s`` with
  ``k_oil = beta (A_p^2 / V_1 + A_a^2 / V_2)``, ``V_1 = A_p x_i + V_0``,
  ``V_2 = A_a (stroke - x_i) + V_0`` and the piston travel ``x_i = l_i - l_min``.
* The stiffness along n at the specimen joint Q (:func:`hexaload.model.statics.axial_stiffness`)
  puts :func:`series_compliance` (the loading rod and the load cell) in series with the
  platform's.
* A compressed leg is a pinned-pinned stepped column, barrel (length c, ``EI_b``) then rod
  (length ``b = l_i - c``, ``EI_r``): ``P_cr`` is the smallest P > 0 with
  ``k_r sin(k_b c) cos(k_r b) + k_b sin(k_r b) cos(k_b c) = 0``, ``k = sqrt(P / EI)``.

Units: mm, N, N/mm inside; stiffness indices in kN/µm at the interface.
"""

from __future__ import annotations

import math

import numpy as np

from hexaload.model.geometry import Mechanism
from hexaload.model.kinematics import expand

__all__ = [
    "critical_load",
    "critical_loads",
    "hydraulic_stiffnesses",
    "leg_sections",
    "oil_stiffness",
    "series_compliance",
]

#: N/mm per kN/um.
_N_PER_MM_PER_KN_PER_UM = 1e6


def leg_sections(mech: Mechanism) -> dict[str, np.ndarray]:
    """The areas (mm²) and bending rigidities (N mm²) of each design's legs, shape ``D`` each:
    barrel wall ``A_b``, rod ``A_r``, piston ``A_p``, annulus ``A_a``; ``EI_b``, ``EI_r``."""
    Db = 2.0 * np.asarray(mech.barrel_radius)
    D = np.asarray(mech.rig_value("bore_diameter"))
    d = 2.0 * np.asarray(mech.rod_radius)
    E = np.asarray(mech.rig_value("youngs_modulus"))
    return {
        "A_b": math.pi * (Db**2 - D**2) / 4.0,
        "A_r": math.pi * d**2 / 4.0,
        "A_p": math.pi * D**2 / 4.0,
        "A_a": math.pi * (D**2 - d**2) / 4.0,
        "EI_b": E * math.pi * (Db**4 - D**4) / 64.0,
        "EI_r": E * math.pi * d**4 / 64.0,
    }


def _per_leg(mech: Mechanism, values, legs: np.ndarray) -> np.ndarray:
    pose_ndim = legs.ndim - 1 - len(mech.batch_shape)
    return expand(np.asarray(values, dtype=float), mech, pose_ndim)[..., None]


def oil_stiffness(mech: Mechanism, lengths) -> np.ndarray:
    """Stiffness of the closed oil column of each leg at its piston position, N/mm, shape
    ``D + P + (6,)`` (``lengths`` in mm): ``beta (A_p^2 / V_1 + A_a^2 / V_2)``."""
    lengths = np.asarray(lengths, dtype=float)
    sec = leg_sections(mech)
    Ap, Aa = _per_leg(mech, sec["A_p"], lengths), _per_leg(mech, sec["A_a"], lengths)
    beta = _per_leg(mech, mech.rig_value("oil_bulk_modulus"), lengths)
    V0 = _per_leg(mech, mech.rig_value("dead_volume"), lengths)
    stroke = _per_leg(mech, mech.designs[..., 4], lengths)
    x = lengths - _per_leg(mech, mech.l_min, lengths)
    return beta * (Ap**2 / (Ap * x + V0) + Aa**2 / (Aa * (stroke - x) + V0))


def hydraulic_stiffnesses(mech: Mechanism, lengths) -> np.ndarray:
    """Axial stiffness of each leg under ``leg_model = "hydraulic"``, N/mm, shape ``D + P + (6,)``."""
    lengths = np.asarray(lengths, dtype=float)
    sec = leg_sections(mech)
    E = _per_leg(mech, mech.rig_value("youngs_modulus"), lengths)
    c = _per_leg(mech, mech.barrel_length, lengths)
    comp = c / (E * _per_leg(mech, sec["A_b"], lengths)) + (lengths - c) / (E * _per_leg(mech, sec["A_r"], lengths))
    comp = comp + 1.0 / oil_stiffness(mech, lengths)
    for name in ("u_joint_stiffness", "s_joint_stiffness"):
        k = _per_leg(mech, mech.rig_value(name), lengths) * _N_PER_MM_PER_KN_PER_UM
        comp = comp + np.where(k > 0, 1.0 / np.where(k > 0, k, 1.0), 0.0)
    return 1.0 / comp


def critical_load(EI_b, EI_r, c, b, *, rtol: float = 1e-13) -> np.ndarray:
    """Euler load of pinned-pinned stepped columns, N, elementwise over broadcast arrays.

    Barrel of length ``c`` and rigidity ``EI_b`` then rod of length ``b`` and ``EI_r`` (mm, N mm²).
    The smallest root of the pole-free form ``g(lam) = sin(alpha lam) cos(beta lam) / sqrt(EI_r)
    + sin(beta lam) cos(alpha lam) / sqrt(EI_b)`` (``lam = sqrt(P)``, ``alpha = c / sqrt(EI_b)``,
    ``beta = b / sqrt(EI_r)``, the SPEC's equation divided by lam): ``g > 0`` just above 0, so
    the first sign change of a scan over ``[pi sqrt(EI_min) / l, pi sqrt(EI_max) / l]`` (where
    the root lies) in steps of a sixteenth of the shortest half-period ``pi / (alpha + beta)``
    brackets it, and bisection refines it. A uniform column (``EI_b = EI_r``) gives
    ``pi^2 EI / l^2`` exactly.
    """
    EI_b, EI_r, c, b = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (EI_b, EI_r, c, b)))
    sb, sr = np.sqrt(EI_b), np.sqrt(EI_r)
    alpha, beta = c / sb, b / sr

    def g(lam):
        return np.sin(alpha * lam) * np.cos(beta * lam) / sr + np.sin(beta * lam) * np.cos(alpha * lam) / sb

    l_ = c + b
    h = math.pi / (16.0 * (alpha + beta))
    lam = math.pi * np.minimum(sb, sr) / l_ * (1.0 - 1e-9)  # the root is not below pi sqrt(EI_min) / l
    top = math.pi * np.maximum(sb, sr) / l_ * (1.0 + 1e-9)  # nor above pi sqrt(EI_max) / l
    lo = lam.copy()
    hi = top.copy()
    open_ = np.ones(alpha.shape, dtype=bool)
    while open_.any():
        lam = np.minimum(lam + h, top)
        neg = open_ & (g(lam) <= 0)
        hi = np.where(neg, lam, hi)
        open_ &= ~neg & (lam < top)
        lo = np.where(open_, lam, lo)
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        pos = g(mid) > 0
        lo = np.where(pos, mid, lo)
        hi = np.where(pos, hi, mid)
        if np.all(hi - lo <= rtol * hi):
            break
    out = (0.5 * (lo + hi)) ** 2
    uniform = EI_b == EI_r
    return np.where(uniform, math.pi**2 * EI_b / (c + b) ** 2, out)


def critical_loads(mech: Mechanism, lengths) -> np.ndarray:
    """``P_cr`` of each leg at its length, N, shape ``D + P + (6,)`` (barrel over
    ``barrel_length``, rod over the rest; NaN when the barrel or rod diameter is not set)."""
    lengths = np.asarray(lengths, dtype=float)
    sec = leg_sections(mech)
    EIb, EIr = _per_leg(mech, sec["EI_b"], lengths), _per_leg(mech, sec["EI_r"], lengths)
    c = _per_leg(mech, mech.barrel_length, lengths)
    sized = (EIb > 0) & (EIr > 0)
    out = critical_load(np.where(sized, EIb, 1.0), np.where(sized, EIr, 1.0), c, lengths - c)
    return np.where(sized, out, np.nan)


def series_compliance(mech: Mechanism) -> np.ndarray:
    """Compliance of the loading rod and the load cell in series with the platform, mm/N, shape ``D``
    (0 diameter or stiffness = rigid)."""
    E = np.asarray(mech.rig_value("youngs_modulus"))
    r = np.asarray(mech.loading_rod_radius)
    with np.errstate(divide="ignore"):
        rod = np.where(r > 0, np.asarray(mech.rod_length) / (E * math.pi * r**2), 0.0)
    klc = np.asarray(mech.rig_value("load_cell_stiffness")) * _N_PER_MM_PER_KN_PER_UM
    cell = np.where(klc > 0, 1.0 / np.where(klc > 0, klc, 1.0), 0.0)
    return rod + cell
