"""Interactive figures: arrays in, a ``plotly.graph_objects.Figure`` out.

The builders of the HTML report (:mod:`hexaload.studies.report`) and of the explorer
(:mod:`hexaload.explorer`). Like the matplotlib figures of this package they take plain
arrays, compute nothing about the mechanism, and import plotly only when a figure is built.
Large grids are stored as float32 (plotly serialises numpy arrays as typed arrays), the
values shown in hovers and compared in tests (fronts, parallel coordinates) as float64.

Fronts are given as a sequence of mappings with keys ``label`` (str), ``X`` (n, 5) genes,
``F`` (n, 3) WSI, GSI, GLI, and optionally ``scheme`` (colour key), ``feasible`` (n,) bool.
Markers (the selected design, the baseline) are mappings with ``label``, ``f`` (3,),
optionally ``x`` (5,) genes, ``symbol`` and ``colour``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from hexaload.model.vocabulary import GENE_LABELS, GENE_NAMES, INDEX_LABELS, INDEX_NAMES, INDEX_UNITS

__all__ = [
    "DESIGN_COLOURS",
    "SCHEME_COLOURS",
    "boundary_profiles",
    "campaign_errors",
    "convergence_lines",
    "front_3d",
    "front_parcoords",
    "front_projections",
    "index_surfaces",
    "indicator_bars",
    "mechanism_3d",
    "residual_scatter",
    "sensitivity_bars",
    "workspace_3d",
]

#: Colours of the weighting schemes (the matplotlib Figure 8's tab colours).
SCHEME_COLOURS: dict[str, str] = {"unweighted": "#7f7f7f", "gsi": "#d62728", "wsi": "#1f77b4", "gli": "#2ca02c"}
#: Colours of compared designs (baseline blue, optimised red, as the paper's Figure 10).
DESIGN_COLOURS: tuple[str, ...] = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b")
_EXTRA = ("#9467bd", "#ff7f0e", "#8c564b", "#e377c2", "#bcbd22", "#17becf")
_AXIS = {o: INDEX_LABELS[o] for o in INDEX_NAMES}
_PAIRS = ((0, 1), (0, 2), (1, 2))


def _go():
    import plotly.graph_objects as go

    return go


def _colours(fronts: Sequence[Mapping[str, Any]]) -> list[str]:
    out, k = [], 0
    for fr in fronts:
        c = fr.get("colour") or SCHEME_COLOURS.get(str(fr.get("scheme", "")))
        if c is None:
            c = _EXTRA[k % len(_EXTRA)]
            k += 1
        out.append(c)
    return out


def _hover(X: np.ndarray | None, F: np.ndarray, title: str) -> tuple[np.ndarray, str]:
    """customdata (n, 8) = genes then indices, and a hovertemplate that lists them."""
    F = np.asarray(F, dtype=float).reshape(-1, len(INDEX_NAMES))
    X = np.full((F.shape[0], len(GENE_NAMES)), np.nan) if X is None else np.asarray(X, dtype=float).reshape(-1, len(GENE_NAMES))
    custom = np.column_stack([X, F])
    lines = [f"<b>{title}</b>"]
    if np.isfinite(X).any():
        lines += [f"{GENE_LABELS[g]} = %{{customdata[{j}]:.4g}}" for j, g in enumerate(GENE_NAMES)]
    lines += [f"{INDEX_LABELS[o]} = %{{customdata[{5 + j}]:.4g}}" for j, o in enumerate(INDEX_NAMES)]
    return custom, "<br>".join(lines) + "<extra></extra>"


def _front_traces(fronts, markers, *, dims: tuple[int, ...], showlegend: bool = True, kind: str = "3d") -> list:
    go = _go()
    traces = []
    for fr, colour in zip(fronts, _colours(fronts), strict=True):
        F = np.asarray(fr["F"], dtype=float).reshape(-1, 3)
        feas = np.ones(len(F), bool) if fr.get("feasible") is None else np.asarray(fr["feasible"], bool)
        custom, tmpl = _hover(fr.get("X"), F, str(fr["label"]) + " · front point %{pointNumber}")
        symbol = "circle" if feas.all() else np.where(feas, "circle", "x").tolist()
        marker = {"color": colour, "size": 4 if kind == "3d" else 6, "symbol": symbol, "line": {"width": 0}}
        args = dict(name=f"{fr['label']} ({len(F)})", legendgroup=str(fr["label"]), showlegend=showlegend,
                    mode="markers", marker=marker, customdata=custom, hovertemplate=tmpl,
                    meta={"role": "front", "label": str(fr["label"]), "n": int(len(F))})
        if kind == "3d":
            traces.append(go.Scatter3d(x=F[:, 0], y=F[:, 1], z=F[:, 2], **args))
        else:
            traces.append(go.Scatter(x=F[:, dims[0]], y=F[:, dims[1]], **args))
    for k, mk in enumerate(markers):
        f = np.asarray(mk["f"], dtype=float).reshape(1, 3)
        custom, tmpl = _hover(mk.get("x"), f, str(mk["label"]))
        marker = {"color": mk.get("colour", "#000000"), "size": 9 if kind == "3d" else 13,
                  "symbol": mk.get("symbol", "diamond"), "line": {"width": 1.5, "color": "#000000"}}
        args = dict(name=str(mk["label"]), legendgroup=f"marker{k}", showlegend=showlegend, mode="markers",
                    marker=marker, customdata=custom, hovertemplate=tmpl, meta={"role": "marker", "label": str(mk["label"])})
        if kind == "3d":
            traces.append(go.Scatter3d(x=f[:, 0], y=f[:, 1], z=f[:, 2], **args))
        else:
            traces.append(go.Scatter(x=f[:, dims[0]], y=f[:, dims[1]], **args))
    return traces


def front_3d(fronts: Sequence[Mapping[str, Any]], *, markers: Sequence[Mapping[str, Any]] = (), title: str = ""):
    """Fronts in the 3-D objective space WSI × GSI × GLI, one trace per front, then the markers.

    Parameters
    ----------
    fronts : sequence of mapping
        See the module docstring; every row of ``F`` is one point (infeasible rows drawn as x).
    markers : sequence of mapping
        Designs drawn as large symbols with a black edge (selected design, baseline).
    title : str

    Returns
    -------
    plotly.graph_objects.Figure
        Trace ``k`` (``k < len(fronts)``) holds front ``k``; hover lists genes and indices.
    """
    go = _go()
    fig = go.Figure(_front_traces(fronts, markers, dims=(0, 1, 2)))
    fig.update_layout(
        title=title or None,
        scene={"xaxis_title": _AXIS["wsi_deg"], "yaxis_title": _AXIS["gsi_kn_per_um"], "zaxis_title": _AXIS["gli"]},
        margin={"l": 0, "r": 0, "t": 40 if title else 10, "b": 0},
        legend={"x": 0.0, "y": 1.0, "bgcolor": "rgba(255,255,255,0.7)"},
        uirevision="front",
    )
    return fig


def front_projections(fronts: Sequence[Mapping[str, Any]], *, markers: Sequence[Mapping[str, Any]] = (), title: str = ""):
    """The three 2-D projections WSI–GSI, WSI–GLI, GSI–GLI of the fronts (as :func:`front_3d`).

    Returns
    -------
    plotly.graph_objects.Figure
        Three panels; in each, trace order as :func:`front_3d` (the legend is the first panel's).
    """
    from plotly.subplots import make_subplots

    fig = make_subplots(rows=1, cols=3, horizontal_spacing=0.07)
    for col, (a, b) in enumerate(_PAIRS, start=1):
        for tr in _front_traces(fronts, markers, dims=(a, b), showlegend=col == 1, kind="2d"):
            fig.add_trace(tr, row=1, col=col)
        fig.update_xaxes(title_text=_AXIS[INDEX_NAMES[a]], row=1, col=col)
        fig.update_yaxes(title_text=_AXIS[INDEX_NAMES[b]], row=1, col=col)
    fig.update_layout(title=title or None, margin={"l": 50, "r": 10, "t": 40 if title else 10, "b": 50},
                      legend={"orientation": "h", "y": -0.22})
    return fig


def front_parcoords(X: np.ndarray, F: np.ndarray, *, label: str = "", colour_by: int = 1):
    """Parallel coordinates of one front over the five genes and the three indices.

    Parameters
    ----------
    X : numpy.ndarray, shape (n, 5)
    F : numpy.ndarray, shape (n, 3)
    label : str
        The front's name (kept in ``meta``; the caller captions the figure).
    colour_by : int
        Index column (0 WSI, 1 GSI, 2 GLI) that colours the lines.

    Returns
    -------
    plotly.graph_objects.Figure
        One ``parcoords`` trace; dimension ``j`` is gene ``j`` for ``j < 5``, then the indices.
        Values are plain float64 lists (a page script reads them to count brushed designs).
    """
    go = _go()
    X = np.asarray(X, dtype=float).reshape(-1, 5)
    F = np.asarray(F, dtype=float).reshape(-1, 3)
    cols = [(GENE_LABELS[g], X[:, j]) for j, g in enumerate(GENE_NAMES)] + [(INDEX_LABELS[o], F[:, j]) for j, o in enumerate(INDEX_NAMES)]
    dims = []
    for name, v in cols:
        lo, hi = (float(np.nanmin(v)), float(np.nanmax(v))) if v.size else (0.0, 1.0)
        pad = 0.02 * (hi - lo) if hi > lo else max(abs(lo) * 0.01, 1e-6)
        dims.append({"label": name, "values": [float(t) for t in v], "range": [lo - pad, hi + pad]})
    line = {"color": [float(t) for t in F[:, colour_by]], "colorscale": "Viridis", "showscale": True,
            "colorbar": {"title": {"text": INDEX_LABELS[INDEX_NAMES[colour_by]]}, "thickness": 12}}
    fig = go.Figure(go.Parcoords(dimensions=dims, line=line, meta={"role": "parcoords", "label": label, "n": int(len(F))}))
    fig.update_layout(margin={"l": 60, "r": 40, "t": 60, "b": 30})
    return fig


def boundary_profiles(
    phi_deg: np.ndarray,
    boundaries: Sequence[np.ndarray],
    wsi_deg: Sequence[float],
    labels: Sequence[str],
    *,
    limits: Sequence[Sequence[str]] | None = None,
    pose: tuple[float, float] | None = None,
    title: str = "",
):
    """Reachable boundary ψ_b(φ) (dashed) and the regular cap ψ ≤ WSI (filled), one polar panel
    per design (radius ψ in deg, angle φ), as the paper's Figure 2.

    Parameters
    ----------
    phi_deg : numpy.ndarray, shape (nphi,)
    boundaries : sequence of numpy.ndarray, each shape (nphi,)
        ψ_b of each design, deg.
    wsi_deg : sequence of float
    labels : sequence of str
    limits : sequence of sequence of str, optional
        What ends each ray (shown in the hover).
    pose : (phi_deg, psi_deg), optional
        A pose drawn as a star in every panel (the explorer's).
    """
    from plotly.subplots import make_subplots

    go = _go()
    phi = np.asarray(phi_deg, dtype=float)
    n = len(labels)
    fig = make_subplots(rows=1, cols=n, specs=[[{"type": "polar"}] * n], horizontal_spacing=0.12,
                        subplot_titles=[f"{lab}: WSI {w:.2f}°" for lab, w in zip(labels, wsi_deg, strict=True)])
    top = 1.0
    ring = np.linspace(0.0, 360.0, 181)
    for k, (b, w, lab) in enumerate(zip(boundaries, wsi_deg, labels, strict=True)):
        colour = DESIGN_COLOURS[k % len(DESIGN_COLOURS)]
        b = np.asarray(b, dtype=float)
        top = max(top, float(np.nanmax(b)) if np.isfinite(b).any() else 1.0, float(w))
        fig.add_trace(go.Scatterpolar(r=np.full(ring.size, float(w)), theta=ring, mode="lines", fill="toself",
                                      line={"color": colour, "width": 2.5}, fillcolor=_rgba(colour, 0.15), legendgroup=lab,
                                      name=f"{lab}: regular cap ψ ≤ WSI = {w:.2f}°", hoverinfo="skip"), row=1, col=k + 1)
        text = [""] * phi.size if limits is None else [f"limit: {s}" for s in limits[k]]
        fig.add_trace(go.Scatterpolar(r=b, theta=phi, mode="lines", line={"color": colour, "dash": "dash", "width": 2},
                                      name=f"{lab}: reachable boundary ψ_b(φ)", legendgroup=lab, text=text,
                                      hovertemplate="φ = %{theta:.1f}°<br>ψ_b = %{r:.2f}°<br>%{text}<extra>" + lab + "</extra>"),
                      row=1, col=k + 1)
        if pose is not None:
            fig.add_trace(go.Scatterpolar(r=[pose[1]], theta=[pose[0]], mode="markers", showlegend=k == 0,
                                          name=f"pose φ = {pose[0]:g}°, ψ = {pose[1]:g}°",
                                          marker={"symbol": "star", "size": 15, "color": "#000000"}), row=1, col=k + 1)
    polar = {"radialaxis": {"range": [0, 1.08 * top], "ticksuffix": "°", "angle": 90, "tickangle": 90},
             "angularaxis": {"direction": "counterclockwise", "rotation": 0, "ticksuffix": "°"}}
    fig.update_layout(**{("polar" if k == 0 else f"polar{k + 1}"): polar for k in range(n)})
    fig.update_annotations(yshift=28)  # the panel titles clear the 90° tick label
    fig.update_layout(title=title or None, legend={"orientation": "h", "y": -0.08}, uirevision="boundary",
                      margin={"l": 40, "r": 40, "t": 80, "b": 30})
    return fig


def _rgba(colour: str, alpha: float) -> str:
    c = colour.lstrip("#")
    return f"rgba({int(c[0:2], 16)},{int(c[2:4], 16)},{int(c[4:6], 16)},{alpha})"


def _flat_colourscale(colour: str) -> list:
    return [[0.0, colour], [1.0, colour]]


def workspace_3d(
    positions: Sequence[np.ndarray],
    psi_deg: Sequence[np.ndarray],
    wsi_deg: Sequence[float],
    labels: Sequence[str],
    *,
    title: str = "",
):
    """The reachable (translucent surface) and regular (opaque cap ψ ≤ WSI) workspaces of P.

    Parameters
    ----------
    positions : sequence of numpy.ndarray, each shape (npsi, nphi, 3)
        Platform centre on the (ψ, φ) grid, mm; NaN outside the reachable set.
    psi_deg : sequence of numpy.ndarray, each shape (npsi,)
    wsi_deg, labels : sequences of float, str
    """
    go = _go()
    fig = go.Figure()
    for k, (pos, psi, w, lab) in enumerate(zip(positions, psi_deg, wsi_deg, labels, strict=True)):
        colour = DESIGN_COLOURS[k % len(DESIGN_COLOURS)]
        pos = np.asarray(pos, dtype=np.float32)
        common = dict(colorscale=_flat_colourscale(colour), showscale=False, legendgroup=lab, showlegend=True,
                      hovertemplate="X %{x:.0f} mm<br>Y %{y:.0f} mm<br>Z %{z:.0f} mm<extra>" + lab + "</extra>")
        fig.add_trace(go.Surface(x=pos[..., 0], y=pos[..., 1], z=pos[..., 2], opacity=0.2, name=f"{lab}: reachable", **common))
        cap = np.asarray(psi, dtype=float) <= float(w) + 1e-9
        if cap.sum() >= 2:
            c = pos[cap]
            fig.add_trace(go.Surface(x=c[..., 0], y=c[..., 1], z=c[..., 2], opacity=0.6,
                                     name=f"{lab}: regular (ψ ≤ {w:.2f}°)", **common))
    fig.update_layout(title=title or None, scene={"xaxis_title": "X (mm)", "yaxis_title": "Y (mm)", "zaxis_title": "Z (mm)",
                                                  "aspectmode": "data", "camera": {"eye": {"x": 1.5, "y": 1.5, "z": 0.45}}},
                      margin={"l": 0, "r": 0, "t": 40 if title else 10, "b": 0}, legend={"x": 0, "y": 1})
    return fig


def index_surfaces(
    phi_deg: np.ndarray,
    psi_deg: Sequence[np.ndarray],
    values: Sequence[np.ndarray],
    labels: Sequence[str],
    *,
    name: str,
    title: str = "",
):
    """A local index (LLI or LSI) over (φ, ψ), one surface per design.

    Parameters
    ----------
    phi_deg : numpy.ndarray, shape (nphi,)
    psi_deg : sequence of numpy.ndarray, each shape (npsi,)
    values : sequence of numpy.ndarray, each shape (npsi, nphi)
        NaN outside the reachable set.
    labels : sequence of str
    name : str
        Axis title of the index (``"LLI"``, ``"LSI (kN/µm)"``).
    """
    go = _go()
    fig = go.Figure()
    phi = np.asarray(phi_deg, dtype=np.float32)
    for k, (psi, v, lab) in enumerate(zip(psi_deg, values, labels, strict=True)):
        colour = DESIGN_COLOURS[k % len(DESIGN_COLOURS)]
        fig.add_trace(go.Surface(x=phi, y=np.asarray(psi, dtype=np.float32), z=np.asarray(v, dtype=np.float32),
                                 colorscale=_flat_colourscale(colour), showscale=False, opacity=0.7, name=lab, showlegend=True,
                                 hovertemplate="φ %{x:.0f}°<br>ψ %{y:.1f}°<br>" + name + " %{z:.4g}<extra>" + lab + "</extra>"))
    fig.update_layout(title=title or None, scene={"xaxis_title": "φ (deg)", "yaxis_title": "ψ (deg)", "zaxis_title": name},
                      margin={"l": 0, "r": 0, "t": 40 if title else 10, "b": 0}, legend={"x": 0, "y": 1})
    return fig


def residual_scatter(
    observed: Mapping[str, np.ndarray],
    predicted: Mapping[str, np.ndarray],
    *,
    holdout_observed: Mapping[str, np.ndarray] | None = None,
    holdout_predicted: Mapping[str, np.ndarray] | None = None,
    title: str = "",
):
    """Surrogate residuals: predicted against full-model value per index (10-fold CV and hold-out).

    Parameters
    ----------
    observed, predicted : mapping of index name to numpy.ndarray, each shape (n,)
        Cross-validated predictions of the training rows.
    holdout_observed, holdout_predicted : mapping, optional
        The hold-out rows, shape (m,) each.

    Returns
    -------
    plotly.graph_objects.Figure
        Residual r = y − ŷ against ŷ, one panel per index.
    """
    from plotly.subplots import make_subplots

    go = _go()
    names = [o for o in INDEX_NAMES if o in observed]
    fig = make_subplots(rows=1, cols=len(names), subplot_titles=[INDEX_LABELS[o] for o in names], horizontal_spacing=0.08)
    for col, o in enumerate(names, start=1):
        sets = [("10-fold CV", observed, predicted, "#1f77b4")]
        if holdout_observed is not None and holdout_predicted is not None and o in holdout_observed:
            sets.append(("hold-out", holdout_observed, holdout_predicted, "#ff7f0e"))
        for name, Y, P, colour in sets:
            y, p = np.asarray(Y[o], dtype=float), np.asarray(P[o], dtype=float)
            fig.add_trace(go.Scatter(x=p, y=y - p, mode="markers", name=name, legendgroup=name, showlegend=col == 1,
                                     marker={"color": colour, "size": 5, "opacity": 0.7},
                                     hovertemplate="ŷ %{x:.4g}<br>r %{y:.3g}<extra>" + name + "</extra>"), row=1, col=col)
        fig.add_hline(y=0.0, line={"color": "#444444", "width": 1}, row=1, col=col)
        unit = INDEX_UNITS[o]
        fig.update_xaxes(title_text="predicted ŷ" + (f" ({unit})" if unit else ""), row=1, col=col)
        fig.update_yaxes(title_text="residual y − ŷ" if col == 1 else None, row=1, col=col)
    fig.update_layout(title=title or None, margin={"l": 60, "r": 10, "t": 60, "b": 50}, legend={"orientation": "h", "y": -0.2})
    return fig


def sensitivity_bars(
    genes: Sequence[str],
    objectives: Sequence[str],
    importance: np.ndarray,
    *,
    sobol_total: np.ndarray | None = None,
    sobol_total_ci: np.ndarray | None = None,
    title: str = "",
):
    """Gene sensitivities per index: MARS importance weights beside Sobol' total indices.

    Parameters
    ----------
    genes : sequence of str, length g
        Display names of the genes.
    objectives : sequence of str, length m
        Display names of the indices (one panel each).
    importance : numpy.ndarray, shape (m, g)
        Normalised MARS importance weights w (sum 1 per index).
    sobol_total, sobol_total_ci : numpy.ndarray, shape (m, g), optional
        Sobol' total indices and their confidence half-widths.
    """
    from plotly.subplots import make_subplots

    go = _go()
    imp = np.asarray(importance, dtype=float)
    fig = make_subplots(rows=1, cols=len(objectives), subplot_titles=list(objectives), horizontal_spacing=0.06)
    for i, _ in enumerate(objectives):
        fig.add_trace(go.Bar(x=list(genes), y=imp[i], name="MARS importance w", marker_color="#1f77b4", legendgroup="w",
                             showlegend=i == 0, hovertemplate="%{x}: w = %{y:.3f}<extra></extra>"), row=1, col=i + 1)
        if sobol_total is not None:
            err = None if sobol_total_ci is None else {"type": "data", "array": np.asarray(sobol_total_ci, float)[i]}
            fig.add_trace(go.Bar(x=list(genes), y=np.asarray(sobol_total, float)[i], name="Sobol' total index ST",
                                 marker_color="#ff7f0e", error_y=err, legendgroup="st", showlegend=i == 0,
                                 hovertemplate="%{x}: ST = %{y:.3f}<extra></extra>"), row=1, col=i + 1)
    fig.update_layout(barmode="group", title=title or None, margin={"l": 50, "r": 10, "t": 60, "b": 40},
                      legend={"orientation": "h", "y": -0.15})
    return fig


def campaign_errors(
    condition: np.ndarray,
    magnitude_error_N: np.ndarray,
    magnitude_moving_mean_N: np.ndarray,
    direction_error_deg: np.ndarray,
    direction_moving_mean_deg: np.ndarray,
    *,
    window: int,
    reference: Mapping[str, float] | None = None,
    title: str = "",
):
    """Figure 13: magnitude and direction errors over the sample (condition) index.

    Parameters
    ----------
    condition : numpy.ndarray of int, shape (n,)
    magnitude_error_N, magnitude_moving_mean_N : numpy.ndarray, shape (n,)
    direction_error_deg, direction_moving_mean_deg : numpy.ndarray, shape (n,)
    window : int
        Moving-mean window (legend).
    reference : mapping, optional
        The paper's ``magnitude_rmse_N`` and ``direction_rmse_deg`` (dotted lines).
    """
    from plotly.subplots import make_subplots

    go = _go()
    k = np.asarray(condition)
    fig = make_subplots(rows=2, cols=1, shared_xaxes=True, vertical_spacing=0.08,
                        subplot_titles=["force magnitude error (N)", "force direction error (deg)"])
    for row, (err, mm, unit, key) in enumerate(
        ((magnitude_error_N, magnitude_moving_mean_N, "N", "magnitude_rmse_N"),
         (direction_error_deg, direction_moving_mean_deg, "deg", "direction_rmse_deg")), start=1):
        err = np.asarray(err, dtype=float)
        rmse = float(np.sqrt(np.mean(err**2))) if err.size else float("nan")
        fig.add_trace(go.Scatter(x=k, y=err, mode="lines+markers", marker={"size": 4}, line={"width": 1, "color": "#1f77b4"},
                                 name="error", legendgroup="err", showlegend=row == 1,
                                 hovertemplate="condition %{x}<br>%{y:.4g} " + unit + "<extra></extra>"), row=row, col=1)
        fig.add_trace(go.Scatter(x=k, y=np.asarray(mm, dtype=float), mode="lines", line={"width": 2, "color": "#ff7f0e"},
                                 name=f"moving mean (window {window})", legendgroup="mm", showlegend=row == 1), row=row, col=1)
        fig.add_hline(y=rmse, line={"color": "#d62728", "dash": "dash", "width": 1}, row=row, col=1,
                      annotation_text=f"RMSE {rmse:.4g} {unit}", annotation_position="top left")
        if reference is not None and key in reference:
            fig.add_hline(y=float(reference[key]), line={"color": "#7f7f7f", "dash": "dot", "width": 1}, row=row, col=1,
                          annotation_text=f"paper RMSE {reference[key]:g} {unit}", annotation_position="top right")
    fig.update_xaxes(title_text="condition (sample index)", row=2, col=1)
    fig.update_layout(title=title or None, margin={"l": 60, "r": 10, "t": 50, "b": 40}, legend={"orientation": "h", "y": -0.12})
    return fig


def indicator_bars(
    methods: Sequence[str],
    means: np.ndarray,
    stds: np.ndarray,
    indicators: Sequence[str],
    *,
    paper: np.ndarray | None = None,
    title: str = "",
):
    """Table 3: mean ± std of each Pareto-quality indicator per method, the paper's as markers.

    Parameters
    ----------
    methods : sequence of str, length m
    means, stds : numpy.ndarray, shape (m, k)
    indicators : sequence of str, length k
        Panel titles (``HV ↑`` ...).
    paper : numpy.ndarray, shape (m, k), optional
        The paper's values (NaN where it gives none).
    """
    from plotly.subplots import make_subplots

    go = _go()
    means, stds = np.asarray(means, float), np.asarray(stds, float)
    fig = make_subplots(rows=1, cols=len(indicators), subplot_titles=list(indicators), horizontal_spacing=0.05)
    for j, _ in enumerate(indicators):
        fig.add_trace(go.Bar(y=list(methods), x=means[:, j], orientation="h", error_x={"type": "data", "array": stds[:, j]},
                             marker_color="#1f77b4", name="hexaload (mean ± std over seeds)", legendgroup="ours",
                             showlegend=j == 0, hovertemplate="%{y}: %{x:.4g}<extra></extra>"), row=1, col=j + 1)
        if paper is not None:
            fig.add_trace(go.Scatter(y=list(methods), x=np.asarray(paper, float)[:, j], mode="markers",
                                     marker={"symbol": "diamond", "size": 9, "color": "#d62728"}, name="paper (Table 3)",
                                     legendgroup="paper", showlegend=j == 0, hovertemplate="paper %{y}: %{x:.4g}<extra></extra>"),
                          row=1, col=j + 1)
        if j:
            fig.update_yaxes(showticklabels=False, row=1, col=j + 1)
    fig.update_yaxes(autorange="reversed")
    fig.update_layout(title=title or None, margin={"l": 150, "r": 10, "t": 50, "b": 40}, legend={"orientation": "h", "y": -0.15})
    return fig


def convergence_lines(curves: Sequence[Mapping[str, Any]], tasks: Sequence[str], *, title: str = ""):
    """Figure 7: mean best-so-far value over the generations, per task and operator variant.

    Parameters
    ----------
    curves : sequence of mapping
        ``task`` (str, one of ``tasks``), ``label`` (str), ``generation`` (n,), ``value`` (n,).
    tasks : sequence of str
        Panel order (display names).
    """
    from plotly.subplots import make_subplots

    go = _go()
    fig = make_subplots(rows=1, cols=len(tasks), subplot_titles=list(tasks), horizontal_spacing=0.07)
    labels = list(dict.fromkeys(str(c["label"]) for c in curves))
    for c in curves:
        col = list(tasks).index(c["task"]) + 1
        colour = DESIGN_COLOURS[labels.index(str(c["label"])) % len(DESIGN_COLOURS)]
        fig.add_trace(go.Scatter(x=np.asarray(c["generation"]), y=np.asarray(c["value"], float), mode="lines",
                                 line={"color": colour}, name=str(c["label"]), legendgroup=str(c["label"]),
                                 showlegend=col == 1), row=1, col=col)
        fig.update_xaxes(title_text="generation", row=1, col=col)
    fig.update_layout(title=title or None, margin={"l": 50, "r": 10, "t": 60, "b": 40}, legend={"orientation": "h", "y": -0.2})
    return fig


def _force_colour(f: float, fmax: float) -> str:
    """Blue (compression) – grey – red (tension)."""
    t = 0.0 if fmax <= 0 else max(-1.0, min(1.0, f / fmax))
    grey = np.array([190.0, 190.0, 190.0])
    end = np.array([214.0, 39.0, 40.0]) if t >= 0 else np.array([31.0, 119.0, 180.0])
    c = grey + abs(t) * (end - grey)
    return "rgb({:.0f},{:.0f},{:.0f})".format(*c)


def mechanism_3d(
    base_joints: np.ndarray,
    platform_joints: np.ndarray,
    centre: np.ndarray,
    specimen_point: np.ndarray,
    direction: np.ndarray,
    leg_forces_N: np.ndarray,
    *,
    leg_lengths_mm: np.ndarray | None = None,
    leg_flags: Sequence[str] | None = None,
    force_N: float | None = None,
    title: str = "",
    meta: Mapping[str, Any] | None = None,
):
    """The mechanism at one pose: base, platform, legs coloured by force, the rod and the force.

    Parameters
    ----------
    base_joints : numpy.ndarray, shape (6, 3)
        B_i, mm.
    platform_joints : numpy.ndarray, shape (6, 3)
        A_i in world coordinates (P + R a_i), mm.
    centre : numpy.ndarray, shape (3,)
        Platform centre P.
    specimen_point : numpy.ndarray, shape (3,)
        Q, the end of the rod at the specimen.
    direction : numpy.ndarray, shape (3,)
        Unit force direction n (the rod's axis).
    leg_forces_N : numpy.ndarray, shape (6,)
        Tension positive.
    leg_lengths_mm : numpy.ndarray, shape (6,), optional
    leg_flags : sequence of str, length 6, optional
        Non-empty for a leg out of stroke, over its rating or past a joint limit: marked with an
        orange diamond and "⚠ leg i" at its middle, the text in the hover.
    force_N : float, optional
        The test force (arrow label).
    meta : mapping, optional
        Stored in ``layout.meta`` (the explorer records the evaluated design there).
    """
    go = _go()
    B = np.asarray(base_joints, float).reshape(6, 3)
    A = np.asarray(platform_joints, float).reshape(6, 3)
    P = np.asarray(centre, float).reshape(3)
    Q = np.asarray(specimen_point, float).reshape(3)
    n = np.asarray(direction, float).reshape(3)
    F = np.asarray(leg_forces_N, float).reshape(6)
    flags = list(leg_flags) if leg_flags is not None else [""] * 6
    fmax = float(np.nanmax(np.abs(F))) if np.isfinite(F).any() else 1.0
    fig = go.Figure()
    ring = np.r_[np.arange(6), 0]
    fig.add_trace(go.Scatter3d(x=B[ring, 0], y=B[ring, 1], z=B[ring, 2], mode="lines+markers", name="base",
                               line={"color": "#444444", "width": 5}, marker={"size": 3, "color": "#444444"},
                               hovertemplate="B%{pointNumber}<extra>base</extra>"))
    fig.add_trace(go.Scatter3d(x=A[ring, 0], y=A[ring, 1], z=A[ring, 2], mode="lines+markers", name="platform",
                               line={"color": "#8c564b", "width": 6}, marker={"size": 3, "color": "#8c564b"},
                               surfaceaxis=2, surfacecolor="rgba(140,86,75,0.25)",
                               hovertemplate="A%{pointNumber}<extra>platform</extra>"))
    for i in range(6):
        bad = bool(flags[i])
        length = "" if leg_lengths_mm is None else f"<br>length {float(leg_lengths_mm[i]):.1f} mm"
        note = f"<br><b>{flags[i]}</b>" if bad else ""
        fig.add_trace(go.Scatter3d(
            x=[B[i, 0], A[i, 0]], y=[B[i, 1], A[i, 1]], z=[B[i, 2], A[i, 2]], mode="lines",
            line={"color": _force_colour(F[i], fmax), "width": 10},
            name=f"leg {i + 1}: {F[i]:+.0f} N" + (" ⚠" if bad else ""), showlegend=False,
            hovertemplate=f"leg {i + 1}<br>force {F[i]:+.1f} N (tension +){length}{note}<extra></extra>",
        ))
    bad_legs = [i for i in range(6) if flags[i]]
    if bad_legs:
        mid = 0.5 * (B[bad_legs] + A[bad_legs])
        fig.add_trace(go.Scatter3d(x=mid[:, 0], y=mid[:, 1], z=mid[:, 2], mode="markers+text",
                                   name="flagged leg (out of stroke, joint limit or over rating)",
                                   text=[f"⚠ leg {i + 1}" for i in bad_legs], textposition="middle right",
                                   textfont={"color": "#c45500", "size": 13},
                                   customdata=[flags[i] for i in bad_legs],
                                   hovertemplate="%{text}: %{customdata}<extra></extra>",
                                   marker={"symbol": "diamond-open", "size": 9, "color": "#ff7f0e", "line": {"width": 3}}))
    fig.add_trace(go.Scatter3d(x=[P[0], Q[0]], y=[P[1], Q[1]], z=[P[2], Q[2]], mode="lines+markers", name="rod P–Q",
                               line={"color": "#000000", "width": 8}, marker={"size": [4, 6], "color": "#000000"},
                               hovertemplate="%{x:.0f}, %{y:.0f}, %{z:.0f} mm<extra>rod</extra>"))
    span = float(np.ptp(np.vstack([B, A, Q[None, :]]), axis=0).max()) or 1.0
    # the rod lies along n, so the arrow starts at the rod's end furthest along n (clear of the rod)
    start = P if float(np.dot(P - Q, n)) > 0 else Q
    tip = start + 0.3 * span * n
    label = "force direction n" + (f" ({force_N:g} N)" if force_N is not None else "")
    fig.add_trace(go.Scatter3d(x=[start[0], tip[0]], y=[start[1], tip[1]], z=[start[2], tip[2]], mode="lines", name=label,
                               line={"color": "#9467bd", "width": 7}, hoverinfo="skip"))
    fig.add_trace(go.Cone(x=[tip[0]], y=[tip[1]], z=[tip[2]], u=[n[0]], v=[n[1]], w=[n[2]], sizemode="absolute",
                          sizeref=0.08 * span, anchor="tip", colorscale=_flat_colourscale("#9467bd"), showscale=False,
                          name="force", hoverinfo="skip", showlegend=False))
    # a colour bar for the leg forces (an invisible marker trace carries it)
    fig.add_trace(go.Scatter3d(x=[P[0]], y=[P[1]], z=[P[2]], mode="markers", showlegend=False, hoverinfo="skip",
                               marker={"size": 0.1, "opacity": 0, "color": [0.0], "cmin": -fmax, "cmax": fmax,
                                       "colorscale": [[0, "rgb(31,119,180)"], [0.5, "rgb(190,190,190)"], [1, "rgb(214,39,40)"]],
                                       "colorbar": {"title": {"text": "leg force (N)"}, "thickness": 12, "x": 1.0}}))
    fig.update_layout(title=title or None, meta=dict(meta or {}),
                      scene={"xaxis_title": "X (mm)", "yaxis_title": "Y (mm)", "zaxis_title": "Z (mm)", "aspectmode": "data"},
                      margin={"l": 20, "r": 0, "t": 40 if title else 10, "b": 0},
                      legend={"orientation": "h", "x": 0, "y": 0, "font": {"size": 11}, "bgcolor": "rgba(255,255,255,0.7)"},
                      uirevision="mechanism")
    return fig
