"""The paper's Figure 2 (reachable boundary and regular cap) and Figure 10 (workspace maps).

Arrays in, a matplotlib ``Figure`` out (pyplot imported lazily, the backend never chosen). A
design's workspace is a mapping of named arrays (what
:meth:`hexaload.studies.workspace.WorkspaceMaps.arrays` returns):

``phi_deg`` (nphi,), ``boundary_deg`` (nphi,), ``wsi_deg``, ``gsi_kn_per_um``, ``gli`` (numbers),
``psi_deg`` (npsi,), ``lsi``, ``lli`` (npsi, nphi) and ``positions`` (npsi, nphi, 3).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

__all__ = ["COLOURS", "figure_boundary", "figure_workspace"]

#: Paper colours: baseline blue, optimised red; further designs follow matplotlib's cycle.
COLOURS = ("tab:blue", "tab:red", "tab:green", "tab:purple")


def figure_boundary(maps: Sequence[Mapping[str, Any]], labels: Sequence[str]):
    """Figure 2: reachable boundary psi_b(phi) (dashed) and the regular cap psi <= WSI (solid).

    One polar panel per design (r = psi in deg, angle = phi).
    """
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D

    n = len(maps)
    fig, axes = plt.subplots(1, n, subplot_kw={"projection": "polar"}, figsize=(5.0 * n, 5.0), squeeze=False)
    for ax, m, label, colour in zip(axes[0], maps, labels, COLOURS, strict=False):
        th = np.deg2rad(m["phi_deg"])
        ax.plot(th, m["boundary_deg"], "--", color=colour, lw=1.5)
        ax.fill_between(th, 0, m["boundary_deg"], color=colour, alpha=0.08)
        ax.plot(th, np.full_like(th, m['wsi_deg']), "-", color=colour, lw=2.0)
        ax.set_rmax(max(float(np.nanmax(m["boundary_deg"])) * 1.08, 1.0))
        ax.set_title(f"{label}\nWSI {m['wsi_deg']:.2f}°, GSI {m['gsi_kn_per_um']:.4g} kN/µm, GLI {m['gli']:.4g}", fontsize=10)
        ax.set_xlabel("azimuth $\\phi$ (polar angle $\\psi$ as radius, deg)", fontsize=8)
    # one legend for all panels, below them (the line styles; each panel's title gives its WSI)
    handles = [
        Line2D([], [], color="0.35", ls="--", lw=1.5, label="reachable boundary $\\psi_b(\\phi)$"),
        Line2D([], [], color="0.35", ls="-", lw=2.0, label="regular cap $\\psi \\leq$ WSI"),
    ]
    fig.legend(handles=handles, loc="lower center", ncol=2, fontsize=9, frameon=False)
    fig.tight_layout(rect=(0.0, 0.09, 1.0, 1.0))
    return fig


def figure_workspace(maps: Sequence[Mapping[str, Any]], labels: Sequence[str]):
    """Figure 10: (a) 3-D reachable and regular workspaces of P, (b) boundary profiles,
    (c) LLI and (d) LSI surfaces over (phi, psi)."""
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(13, 10))
    ax_a = fig.add_subplot(2, 2, 1, projection="3d")
    ax_b = fig.add_subplot(2, 2, 2)
    ax_c = fig.add_subplot(2, 2, 3, projection="3d")
    ax_d = fig.add_subplot(2, 2, 4, projection="3d")
    for m, label, colour in zip(maps, labels, COLOURS, strict=False):
        pos = m["positions"]
        ax_a.plot_surface(pos[..., 0], pos[..., 1], pos[..., 2], color=colour, alpha=0.25, linewidth=0)
        cap = m["psi_deg"][:, None] <= m["wsi_deg"]
        capped = np.where(cap[..., None], pos, np.nan)
        ax_a.plot_wireframe(capped[..., 0], capped[..., 1], capped[..., 2], color=colour, lw=0.4, rstride=4, cstride=6)
        ax_a.plot([], [], color=colour, label=f"{label}: reachable (surface), regular (mesh)")
        ax_b.plot(m['phi_deg'], m['boundary_deg'], color=colour, label=f"{label} $\\psi_b(\\phi)$")
        ax_b.fill_between(m["phi_deg"], 0, m["boundary_deg"], color=colour, alpha=0.12)
        ax_b.axhline(m['wsi_deg'], color=colour, ls="--", lw=1, label=f"{label} WSI = {m['wsi_deg']:.2f}°")
        PHI, PSI = np.meshgrid(m["phi_deg"], m["psi_deg"])
        ax_c.plot_surface(PHI, PSI, m["lli"], color=colour, alpha=0.55, linewidth=0)
        ax_d.plot_surface(PHI, PSI, m["lsi"], color=colour, alpha=0.55, linewidth=0)
        ax_c.plot([], [], color=colour, label=label)
        ax_d.plot([], [], color=colour, label=label)
    ax_a.set(xlabel="X (mm)", ylabel="Y (mm)", zlabel="Z (mm)", title="(a) workspace of P")
    ax_a.legend(fontsize=7, loc="upper left")
    ax_b.set(xlabel="azimuth $\\phi$ (deg)", ylabel="polar angle $\\psi$ (deg)", title="(b) boundary profiles", xlim=(0, 360))
    ax_b.legend(fontsize=8)
    ax_b.grid(alpha=0.3)
    ax_c.set(xlabel="$\\phi$ (deg)", ylabel="$\\psi$ (deg)", zlabel="LLI", title="(c) local load-carrying index")
    ax_d.set(xlabel="$\\phi$ (deg)", ylabel="$\\psi$ (deg)", zlabel="LSI (kN/µm)", title="(d) local stiffness index")
    ax_c.legend(fontsize=8)
    ax_d.legend(fontsize=8)
    fig.tight_layout()
    return fig
