"""Figures of the fixed-posture comparison (paper Figure 3, SPEC §9).

Arrays in, a matplotlib ``Figure`` out (pyplot imported lazily, the backend never chosen). The
comparison is a mapping of named arrays over the (psi, phi) grid (what
:meth:`hexaload.studies.posture.PostureComparison.arrays` returns): ``psi_deg`` (npsi,),
``phi_deg`` (nphi,), ``fixed_max_N``, ``adjusting_max_N``, ``reduction_N`` (npsi, nphi),
``adjusting_feasible``, ``valid`` (npsi, nphi) bool, ``force_N`` (a number) and ``feasible``
(the largest reduction/increase over the valid cells, or None).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

__all__ = ["reduction_heatmap", "surfaces_figure"]

#: Colours of the paper's Figure 3: proposed (posture adjusting) red, conventional blue.
ADJUSTING_COLOUR = "tab:red"
FIXED_COLOUR = "tab:blue"


def surfaces_figure(comp: Mapping[str, Any], *, title: str = ""):
    """3-D surfaces of ``max_i |F_i|`` (kN) of both setups over (phi, psi).

    Cells whose loading-sphere pose is infeasible are left out of the posture-adjusting
    surface (holes).
    """
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D

    PS, PH = np.meshgrid(comp["psi_deg"], comp["phi_deg"], indexing="ij")
    fig = plt.figure(figsize=(8.0, 6.0))
    ax = fig.add_subplot(projection="3d")
    ax.plot_surface(PH, PS, comp["fixed_max_N"] / 1e3, color=FIXED_COLOUR, alpha=0.55, linewidth=0, antialiased=True)
    adj = np.where(comp["adjusting_feasible"], comp["adjusting_max_N"], np.nan) / 1e3
    ax.plot_surface(PH, PS, adj, color=ADJUSTING_COLOUR, alpha=0.75, linewidth=0, antialiased=True)
    ax.set_xlabel("azimuth φ (deg)  [α = φ + 90°]")
    ax.set_ylabel("polar angle ψ (deg)  [β = ψ]")
    ax.set_zlabel("max |F_i| (kN)")
    handles = [
        Line2D([], [], color=FIXED_COLOUR, lw=6, alpha=0.6, label="fixed posture (home, force at Q)"),
        Line2D([], [], color=ADJUSTING_COLOUR, lw=6, alpha=0.8, label="posture adjusting (W = f(n, 0))"),
    ]
    ax.legend(handles=handles, loc="upper left")
    ttl = f"Largest leg force at f = {comp['force_N'] / 1e3:g} kN" + (f" — {title}" if title else "")
    s = comp["feasible"]
    if s is not None:
        ttl += (
            f"\nlargest reduction {s['largest_reduction_N'] + 0.0:.0f} N, "
            f"largest increase {s['largest_increase_N'] + 0.0:.0f} N (fixed − adjusting, feasible poses)"
        )
    ax.set_title(ttl, fontsize=10)
    ax.view_init(elev=25, azim=-60)
    return fig


def reduction_heatmap(comp: Mapping[str, Any], *, title: str = ""):
    """Heat map of ``fixed - adjusting`` (N) over (phi, psi), infeasible cells grey."""
    import matplotlib.pyplot as plt
    from matplotlib.colors import ListedColormap

    red = comp["reduction_N"]
    fig, ax = plt.subplots(figsize=(9.0, 4.5))
    bad = ~comp["valid"]
    shown = np.where(bad, np.nan, red)
    span = float(np.nanmax(np.abs(shown))) if np.isfinite(shown).any() else 1.0
    span = span if span > 0 else 1.0
    # Symmetric limits: white is "no difference", red "adjusting needs less", blue "more".
    mesh = ax.pcolormesh(
        comp["phi_deg"], comp["psi_deg"], np.ma.masked_invalid(shown), shading="nearest", cmap="RdBu_r", vmin=-span, vmax=span
    )
    cb = fig.colorbar(mesh, ax=ax)
    cb.set_label("reduction of max |F_i| (N)\n(fixed − adjusting; > 0: adjusting needs less)")
    if bad.any():
        ax.pcolormesh(
            comp["phi_deg"],
            comp["psi_deg"],
            np.ma.masked_where(~bad, np.ones_like(red)),
            shading="nearest",
            cmap=ListedColormap(["0.75"]),
            vmin=0,
            vmax=1,
        )
    s = comp["feasible"]
    if s is not None:
        a = s["largest_reduction_at"]
        ax.plot([a["phi_deg"]], [a["psi_deg"]], marker="*", color="k", ms=12)
        ax.annotate(
            f"largest reduction {s['largest_reduction_N']:.0f} N",
            (a["phi_deg"], a["psi_deg"]),
            textcoords="offset points",
            xytext=(8, -12),
            fontsize=8,
        )
    ax.set_xlabel("azimuth φ (deg)   [paper α = φ + 90°]")
    ax.set_ylabel("polar angle ψ (deg)   [paper β = ψ]")
    ttl = f"Fixed posture − posture adjusting, f = {comp['force_N'] / 1e3:g} kN"
    if bad.any():
        ttl += " (grey: loading pose infeasible)"
    ax.set_title(ttl + (f"\n{title}" if title else ""))
    return fig
