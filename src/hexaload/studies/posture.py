"""Mechanism-level comparison of paper §2.4 / Figure 3 (SPEC §9): fixed posture against
posture adjustment.

Two ways of applying the same world force ``f n`` to the specimen point Q:

* **conventional fixed-posture platform**: the platform stays at the home pose (P_home, R = I)
  and the force acts at Q, so the wrench about P is ``W = (f n, (Q - P_home) x f n)``;
* **posture-adjusting setup** (this mechanism): the platform is turned onto the loading sphere
  so that its axis z' is ``n`` (SPEC §2, zero torsion) and the rod carries a pure force through
  P: ``W = f (n, 0)``.

For each attitude ``(phi, psi)`` of a grid the largest leg force ``max_i |F_i|`` (``J^T F = W``)
of both is computed; the *reduction* is ``fixed - adjusting`` (positive: the posture-adjusting
setup needs less actuator force). The paper's attitude angles are ``alpha = phi + 90 deg`` and
``beta = psi`` (its ZXZ Euler angles of the zero-torsion pose, SPEC §2).

Angles at this interface are in degrees, forces in N.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from hexaload import paper
from hexaload.io import progress, table_to_markdown, write_csv
from hexaload.io.jsonio import dumps
from hexaload.model import (
    Design,
    Mechanism,
    Rig,
    check_poses,
    jacobian,
    leg_forces,
    loading_pose,
    mechanism,
    rod_wrench,
)
from hexaload.model.rotations import direction

__all__ = [
    "PostureComparison",
    "adjusting_leg_forces",
    "compare_posture",
    "fixed_posture_leg_forces",
    "fixed_posture_wrench",
    "grid_values",
    "run_compare_posture",
]

#: Largest number of grid cells accepted (memory guard; 10^6 cells is about 0.5 GB of work arrays).
MAX_CELLS = 1_000_000


def grid_values(low: float, high: float, step: float, name: str) -> np.ndarray:
    """``low, low + step, ...`` up to ``high`` inclusive (``high`` appended if the steps miss it).

    Raises
    ------
    ValueError
        Non-finite values, ``step <= 0`` or ``high < low``; the message names the option.
    """
    for label, v in (("min", low), ("max", high), ("step", step)):
        if not math.isfinite(v):
            raise ValueError(f"{name} {label} must be finite, got {v!r}")
    if not step > 0:
        raise ValueError(f"{name} step must be > 0 deg, got {step:g}")
    if high < low:
        raise ValueError(f"{name} range must have max >= min, got min {low:g}, max {high:g}")
    n = int(math.floor((high - low) / step + 1e-9))
    if n + 2 > MAX_CELLS:
        raise ValueError(f"{name}: {n + 1} grid values requested, at most {MAX_CELLS} allowed")
    vals = low + step * np.arange(n + 1)
    if high - vals[-1] > 1e-9 * max(1.0, abs(high)):
        vals = np.append(vals, high)
    return vals


def fixed_posture_wrench(mech: Mechanism, n, force) -> np.ndarray:
    """Wrench about P_home of the world force ``force * n`` acting at Q (SPEC §9).

    ``W = (f n, (Q - P_home) x f n)``, shape ``(..., 6)``; ``n`` has shape ``D + P + (3,)``
    (a single design: any leading shape).
    """
    n = np.asarray(n, dtype=float)
    fn = np.asarray(force, dtype=float)[..., None] * n
    nd = len(mech.batch_shape)
    arm = mech.specimen_point - mech.home_position  # (D, 3)
    arm = arm.reshape(arm.shape[:nd] + (1,) * (fn.ndim - 1 - nd) + (3,))
    return np.concatenate([fn, np.cross(arm, fn)], axis=-1)


def fixed_posture_leg_forces(mech: Mechanism, psi, phi, force) -> np.ndarray:
    """Leg forces (N) of the fixed-posture platform at home under ``force * n(psi, phi)`` at Q.

    ``psi``, ``phi`` in rad; result shape ``broadcast(psi, phi) + (6,)``.
    """
    n = direction(psi, phi)
    shape = n.shape[:-1]
    p = np.broadcast_to(mech.home_position.reshape(mech.batch_shape + (1,) * (len(shape) - len(mech.batch_shape)) + (3,)), shape + (3,))
    R = np.broadcast_to(np.eye(3), shape + (3, 3))
    J = jacobian(mech, p, R)
    return leg_forces(J, fixed_posture_wrench(mech, n, np.broadcast_to(force, shape)))


def adjusting_leg_forces(mech: Mechanism, psi, phi, force) -> tuple[np.ndarray, np.ndarray]:
    """Leg forces (N) at the loading-sphere pose of ``n(psi, phi)`` under ``W = f (n, 0)``.

    Returns ``(F, feasible)``: ``F`` shape ``(..., 6)``, ``feasible`` (SPEC §4) shape ``(...)``.
    """
    p, R = loading_pose(mech, psi, phi)
    J = jacobian(mech, p, R)
    F = leg_forces(J, rod_wrench(R[..., :, 2], np.broadcast_to(force, p.shape[:-1])))
    return F, check_poses(mech, p, R).feasible


@dataclass(frozen=True)
class PostureComparison:
    """Result of :func:`compare_posture`; grids have shape ``(n_psi, n_phi)``.

    Attributes
    ----------
    psi_deg, phi_deg : ndarray
        Grid axes, deg.
    force_N : float
        Magnitude of the applied force.
    fixed_max_N : ndarray
        ``max_i |F_i|`` of the fixed-posture platform.
    adjusting_max_N : ndarray
        ``max_i |F_i|`` of the posture-adjusting setup.
    adjusting_feasible : ndarray of bool
        Whether the loading-sphere pose is feasible (SPEC §4).
    home_feasible : bool
        Whether the home pose itself is feasible (the fixed-posture platform's only pose).
    design : ndarray (5,)
    rig : Rig
    """

    psi_deg: np.ndarray
    phi_deg: np.ndarray
    force_N: float
    fixed_max_N: np.ndarray
    adjusting_max_N: np.ndarray
    adjusting_feasible: np.ndarray
    home_feasible: bool
    design: np.ndarray
    rig: Rig

    @property
    def reduction_N(self) -> np.ndarray:
        """``fixed - adjusting`` (N); positive where posture adjustment needs less force."""
        return self.fixed_max_N - self.adjusting_max_N

    @property
    def valid(self) -> np.ndarray:
        """Cells where both setups are feasible (the comparison is meaningful)."""
        return self.adjusting_feasible & bool(self.home_feasible)

    def summary(self) -> dict[str, Any]:
        """Largest reduction and increase (over the feasible cells and over all cells)."""
        out: dict[str, Any] = {
            "force_N": self.force_N,
            "psi_range_deg": [float(self.psi_deg[0]), float(self.psi_deg[-1])],
            "phi_range_deg": [float(self.phi_deg[0]), float(self.phi_deg[-1])],
            "cells": int(self.reduction_N.size),
            "feasible_cells": int(self.valid.sum()),
            "home_feasible": bool(self.home_feasible),
        }
        for label, mask in (("feasible", self.valid), ("all", np.ones_like(self.valid))):
            red = np.where(mask, self.reduction_N, np.nan)
            if not np.isfinite(red).any():
                out[label] = None
                continue
            imax = _near_extreme(red)
            imin = _near_extreme(-red)
            out[label] = {
                "largest_reduction_N": float(red[imax]),
                "largest_reduction_at": self._where(imax),
                "largest_increase_N": float(-red[imin]),
                "largest_increase_at": self._where(imin),
                "mean_reduction_N": float(np.nanmean(red)),
                "fraction_adjusting_lower": float(np.mean(red[mask] > 0)),
                "max_fixed_N": float(np.nanmax(np.where(mask, self.fixed_max_N, np.nan))),
                "max_adjusting_N": float(np.nanmax(np.where(mask, self.adjusting_max_N, np.nan))),
            }
        return out

    def arrays(self) -> dict[str, Any]:
        """The grids and the feasible-cell summary as a mapping (what the posture figures take)."""
        return {
            "psi_deg": self.psi_deg, "phi_deg": self.phi_deg, "force_N": self.force_N,
            "fixed_max_N": self.fixed_max_N, "adjusting_max_N": self.adjusting_max_N,
            "adjusting_feasible": self.adjusting_feasible, "reduction_N": self.reduction_N, "valid": self.valid,
            "feasible": self.summary()["feasible"],
        }

    def _where(self, idx) -> dict[str, float]:
        psi, phi = float(self.psi_deg[idx[0]]), float(self.phi_deg[idx[1]])
        return {"phi_deg": phi, "psi_deg": psi, "alpha_deg": phi + 90.0, "beta_deg": psi}


def _resolve_psi_max(psi_max_deg: float | str, design: np.ndarray, rig: Rig) -> float:
    if isinstance(psi_max_deg, str):
        text = psi_max_deg.strip().lower()
        if text == "wsi":
            from hexaload.model import compute_indices

            wsi = float(compute_indices(design, rig).wsi_deg)
            if not wsi > 0:
                raise ValueError("psi max 'wsi': the design's WSI is 0 (the home direction is infeasible)")
            return wsi
        try:
            psi_max_deg = float(text)
        except ValueError:
            raise ValueError(f"psi max must be a number of degrees or 'wsi', got {psi_max_deg!r}") from None
    return float(psi_max_deg)


def compare_posture(
    design: Design | Any,
    rig: Rig | None = None,
    *,
    psi_min_deg: float = 0.0,
    psi_max_deg: float | str = 25.0,
    psi_step_deg: float = 1.0,
    phi_min_deg: float = 0.0,
    phi_max_deg: float = 360.0,
    phi_step_deg: float = 5.0,
    force_N: float | None = None,
    show_progress: bool = False,
) -> PostureComparison:
    """Max leg force of the fixed-posture and the posture-adjusting setup over a (phi, psi) grid.

    Parameters
    ----------
    design : Design or array_like (5,)
    rig : Rig, optional
    psi_min_deg, psi_max_deg, psi_step_deg : float
        Polar-angle grid, deg, ``0 <= psi < 90``. ``psi_max_deg = "wsi"`` ends the grid at the
        design's WSI.
    phi_min_deg, phi_max_deg, phi_step_deg : float
        Azimuth grid, deg (360 is included by default so that surfaces close).
    force_N : float, optional
        Force magnitude; the rig's ``test_force`` by default.
    show_progress : bool
        Show a progress bar over the polar-angle rows.
    """
    rig = Rig() if rig is None else rig
    mech = mechanism(design, rig)
    if mech.batch_shape != ():
        raise ValueError("compare_posture takes a single design")
    if not bool(mech.has_home):
        raise ValueError("the design has no home pose under this rig (home leg length too short)")
    psi_max = _resolve_psi_max(psi_max_deg, mech.designs, rig)
    psi = grid_values(float(psi_min_deg), psi_max, float(psi_step_deg), "psi")
    if psi[0] < 0 or psi[-1] >= 90:
        raise ValueError(f"psi must lie in [0, 90) deg, got range [{psi[0]:g}, {psi[-1]:g}]")
    phi = grid_values(float(phi_min_deg), float(phi_max_deg), float(phi_step_deg), "phi")
    if psi.size * phi.size > MAX_CELLS:
        raise ValueError(f"grid of {psi.size} x {phi.size} cells is larger than {MAX_CELLS}; use coarser steps")
    f = rig.test_force if force_N is None else float(force_N)
    if not (math.isfinite(f) and f > 0):
        raise ValueError(f"force must be a positive number of N, got {force_N!r}")

    fixed = np.empty((psi.size, phi.size))
    adj = np.empty((psi.size, phi.size))
    feas = np.empty((psi.size, phi.size), dtype=bool)
    phi_r = np.deg2rad(phi)
    with progress("fixed vs adjusting posture", psi.size, enabled=show_progress) as bar:
        for i, ps in enumerate(np.deg2rad(psi)):
            psi_row = np.full_like(phi_r, ps)
            fixed[i] = np.max(np.abs(fixed_posture_leg_forces(mech, psi_row, phi_r, f)), axis=-1)
            F, ok = adjusting_leg_forces(mech, psi_row, phi_r, f)
            adj[i] = np.max(np.abs(F), axis=-1)
            feas[i] = ok
            bar.advance()
    home = check_poses(mech, mech.home_position, np.eye(3)).feasible
    return PostureComparison(
        psi_deg=psi,
        phi_deg=phi,
        force_N=f,
        fixed_max_N=fixed,
        adjusting_max_N=adj,
        adjusting_feasible=feas,
        home_feasible=bool(home),
        design=mech.designs,
        rig=rig,
    )


def _summary_markdown(comp: PostureComparison, name: str) -> str:
    s = comp.summary()
    lines = [
        f"# Fixed-posture vs posture-adjusting setup: {name}",
        "",
        f"Design `[{', '.join(f'{x:g}' for x in comp.design)}]`, force {comp.force_N:g} N, "
        f"psi {s['psi_range_deg'][0]:g}..{s['psi_range_deg'][1]:g} deg, phi "
        f"{s['phi_range_deg'][0]:g}..{s['phi_range_deg'][1]:g} deg ({s['cells']} cells, "
        f"{s['feasible_cells']} with a feasible loading-sphere pose).",
        "",
        "Reduction = max|F_i| fixed posture - max|F_i| posture adjusting (positive: the "
        f"posture-adjusting setup needs less actuator force). Paper (Figure 3): up to {paper.POSTURE_MAX_REDUCTION_N:.0f} N.",
        "Paper angles: alpha = phi + 90 deg, beta = psi.",
        "",
    ]
    rows = []
    for label in ("feasible", "all"):
        d = s[label]
        if d is None:
            rows.append([label, "-", "-", "-", "-", "-"])
            continue
        a, b = d["largest_reduction_at"], d["largest_increase_at"]
        rows.append(
            [
                label,
                d["largest_reduction_N"],
                f"phi {a['phi_deg']:g}, psi {a['psi_deg']:g}",
                d["largest_increase_N"],
                f"phi {b['phi_deg']:g}, psi {b['psi_deg']:g}",
                d["fraction_adjusting_lower"],
            ]
        )
    lines.append(
        table_to_markdown(
            ["cells", "largest reduction (N)", "at (deg)", "largest increase (N)", "at (deg)", "fraction lower"],
            rows,
            digits=6,
        )
    )
    return "\n".join(lines)


def run_compare_posture(
    comp: PostureComparison, out_dir: str | Path, *, name: str, command: str, config: dict[str, Any]
) -> list[Path]:
    """Write the grid CSV, the two figures, the summary (JSON, Markdown) and ``run.json``.

    All files are staged and moved into ``out_dir`` only when every one has been written.
    """
    from hexaload.io import atomic_write_text, save_figure, staged_dir
    from hexaload.plotting.posture import reduction_heatmap, surfaces_figure
    from hexaload.runs.metadata import write_run_info

    out_dir = Path(out_dir)
    names = ["posture_grid.csv", "posture_surfaces.png", "posture_reduction.png", "summary.json", "summary.md", "run.json"]
    with staged_dir(out_dir) as tmp:
        PS, PH = np.meshgrid(comp.psi_deg, comp.phi_deg, indexing="ij")
        write_csv(
            tmp / "posture_grid.csv",
            {
                "phi_deg": PH.ravel(),
                "psi_deg": PS.ravel(),
                "alpha_deg": PH.ravel() + 90.0,
                "beta_deg": PS.ravel(),
                "fixed_max_N": comp.fixed_max_N.ravel(),
                "adjusting_max_N": comp.adjusting_max_N.ravel(),
                "reduction_N": comp.reduction_N.ravel(),
                "adjusting_feasible": comp.adjusting_feasible.ravel().astype(int),
            },
        )
        grids = comp.arrays()
        save_figure(surfaces_figure(grids, title=name), tmp / "posture_surfaces.png")
        save_figure(reduction_heatmap(grids, title=name), tmp / "posture_reduction.png")
        summary = {"design_name": name, "design": comp.design.tolist(), **comp.summary()}
        atomic_write_text(tmp / "summary.json", dumps(summary, indent=2) + "\n")
        atomic_write_text(tmp / "summary.md", _summary_markdown(comp, name))
        write_run_info(tmp, command=command, config=config, seed=None)
    return [out_dir / n for n in names]


def _near_extreme(values: np.ndarray) -> tuple[int, ...]:
    """Index of the first cell (C order) within ``1e-9`` relative of the largest value (NaN
    cells ignored). The mechanism's 120-degree symmetry makes several cells equal up to
    rounding; taking the first of the near-equal ones reports the same cell on every platform,
    where ``argmax`` would follow the last bits of the platform's arithmetic."""
    top = np.nanmax(values)
    tol = 1e-9 * np.nanmax(np.abs(values))
    with np.errstate(invalid="ignore"):
        first = int(np.flatnonzero((values >= top - tol).ravel())[0])
    return tuple(int(i) for i in np.unravel_index(first, values.shape))

