"""Workspace data of a design for the paper's Figures 2 and 10: boundary, cap, LSI/LLI maps."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from hexaload.model.design import Design, Rig
from hexaload.model.geometry import mechanism
from hexaload.model.indices import IndexSettings, compute_indices, workspace_boundary
from hexaload.model.kinematics import loading_pose
from hexaload.model.statics import load_index, stiffness_index
from hexaload.validation import MAX_POSES, check_size

__all__ = ["WorkspaceMaps", "workspace_maps", "write_workspace_outputs"]


@dataclass(frozen=True)
class WorkspaceMaps:
    """Everything the workspace figures draw for one design (angles in deg).

    Attributes
    ----------
    phi_deg : ndarray (nphi,)
        Azimuths of the boundary and the maps (a full circle, closed: last = first + 360).
    boundary_deg : ndarray (nphi,)
        Reachable boundary psi_b(phi).
    limit : ndarray of int (nphi,)
        What ends each ray (index into :data:`hexaload.model.LIMIT_NAMES`).
    wsi_deg, gsi_kn_per_um, gli : float
        The design's indices.
    psi_deg : ndarray (npsi,)
        Polar angles of the maps, 0 .. max boundary.
    lsi, lli : ndarray (npsi, nphi)
        LSI (kN/um) and LLI on the (psi, phi) grid; NaN outside the reachable set.
    positions : ndarray (npsi, nphi, 3)
        Platform centre P on the grid (mm); NaN outside the reachable set.
    """

    phi_deg: np.ndarray
    boundary_deg: np.ndarray
    limit: np.ndarray
    wsi_deg: float
    gsi_kn_per_um: float
    gli: float
    psi_deg: np.ndarray
    lsi: np.ndarray
    lli: np.ndarray
    positions: np.ndarray

    def arrays(self) -> dict[str, Any]:
        """The fields as a mapping (what the workspace figures take)."""
        return dataclasses.asdict(self)


def workspace_maps(
    design: Design,
    rig: Rig | None = None,
    *,
    phi_step_deg: float = 2.0,
    n_psi: int = 60,
    settings: IndexSettings | None = None,
) -> WorkspaceMaps:
    """Boundary, indices and LSI/LLI maps of one design over the full circle of azimuths."""
    if not 0 < phi_step_deg <= 30:
        raise ValueError(f"phi_step_deg must lie in (0, 30] deg, got {phi_step_deg}")
    if not 2 <= n_psi <= 2000:
        raise ValueError(f"n_psi must lie in [2, 2000], got {n_psi}")
    rig = Rig() if rig is None else rig
    x = design.to_array()
    # the maps evaluate n_phi x n_psi poses: about 0.5 KiB each (6 legs, joints, forces), an estimate
    check_size(phi_step_deg, "phi_step_deg", MAX_POSES, 512, count=(360.0 / phi_step_deg + 1) * n_psi, items="poses")
    phi = np.deg2rad(np.arange(0.0, 360.0 + 1e-9, phi_step_deg))
    psi_b, limit = workspace_boundary(x, rig, phi=phi, settings=settings)
    res = compute_indices(x, rig, settings)
    top = max(float(psi_b.max()), 1e-6)
    psi = np.linspace(0.0, top, n_psi)
    mech = mechanism(x, rig)
    P, F = np.meshgrid(psi, phi, indexing="ij")
    p, R = loading_pose(mech, P, F)
    inside = P <= psi_b[None, :] + 1e-12
    lsi = np.where(inside, stiffness_index(mech, p, R), np.nan)
    lli = np.where(inside, load_index(mech, p, R), np.nan)
    positions = np.where(inside[..., None], p, np.nan)
    return WorkspaceMaps(
        phi_deg=np.rad2deg(phi),
        boundary_deg=np.rad2deg(psi_b),
        limit=limit,
        wsi_deg=float(res.wsi_deg),
        gsi_kn_per_um=float(res.gsi_kn_per_um),
        gli=float(res.gli),
        psi_deg=np.rad2deg(psi),
        lsi=lsi,
        lli=lli,
        positions=positions,
    )


def write_workspace_outputs(
    out,
    labels,
    designs,
    rig: Rig | None = None,
    *,
    phi_step_deg: float = 2.0,
    n_psi: int = 60,
    fmt: str = "png",
) -> list[WorkspaceMaps]:
    """Figures 2 and 10 and ``boundary.csv`` of one or two designs into folder ``out``."""
    from hexaload.io import save_figure, write_csv
    from hexaload.model.indices import LIMIT_NAMES
    from hexaload.plotting.workspace import figure_boundary, figure_workspace
    from hexaload.runs.metadata import write_run_info

    if not 1 <= len(designs) <= 2:
        raise ValueError(f"give one or two designs, got {len(designs)}")
    if fmt not in ("png", "svg", "pdf"):
        raise ValueError(f"figure format must be png, svg or pdf, got {fmt!r}")
    rig = Rig() if rig is None else rig
    out = Path(out)
    maps = [workspace_maps(d, rig, phi_step_deg=phi_step_deg, n_psi=n_psi) for d in designs]
    out.mkdir(parents=True, exist_ok=True)
    cols = {"phi_deg": maps[0].phi_deg}
    for label, m in zip(labels, maps, strict=True):
        cols[f"{label}_psi_b_deg"] = m.boundary_deg
        cols[f"{label}_limit"] = [LIMIT_NAMES[i] for i in m.limit]
    write_csv(out / "boundary.csv", cols)
    arrays = [m.arrays() for m in maps]
    save_figure(figure_boundary(arrays, labels), out / f"figure2_workspace.{fmt}")
    save_figure(figure_workspace(arrays, labels), out / f"figure10_workspace.{fmt}")
    write_run_info(
        out,
        command="workspace",
        config={"designs": [d.model_dump() for d in designs], "labels": list(labels), "rig": rig,
                "phi_step_deg": phi_step_deg, "n_psi": n_psi},
        seed=None,
    )
    return maps
