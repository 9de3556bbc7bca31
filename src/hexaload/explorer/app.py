"""The explorer's Dash application: fields and sliders in, the full model's answer out.

Layout: on the left the five genes (slider and text field each), the rig parameters, the pose
(φ, ψ) and an optional actuator rating; on the right the indices (WSI, GSI, GLI and what limits
the WSI, where), the boundary profile with the regular cap and the pose, the mechanism at the
pose (legs coloured by their force at the test force, flagged legs dashed), and with a run
folder its front (click a point to load the design). A bad field shows a message in the page
(``#hx-message``) and keeps the last good view.

Dash serves its scripts from the installed package (``serve_locally=True``), so the page makes
no request outside the machine; the figures come from :mod:`hexaload.plotting.interactive`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from hexaload.explorer.state import GENE_FIELDS, RIG_FIELDS, default_values, evaluate_view
from hexaload.model.design import Design, Rig
from hexaload.model.vocabulary import GENE_LABELS, GENE_NAMES

__all__ = ["DASH_EXTRA_MESSAGE", "build_app", "require_dash"]

#: Shown when Dash is not installed.
DASH_EXTRA_MESSAGE = (
    "hexaload explore needs the optional extra 'explore' (Dash), which is not installed: "
    "pip install \"hexaload[explore]\""
)

_CSS = """
body { margin:0; font: 14px/1.45 system-ui, -apple-system, "Segoe UI", Roboto, Helvetica, Arial, sans-serif; color:#1d2330; }
.hx-app { display:flex; min-height:100vh; }
.hx-side { flex: 0 0 340px; padding: 12px 16px; background:#f6f8fb; border-right:1px solid #d8dde6; overflow-y:auto; }
.hx-main { flex: 1 1 auto; min-width:0; padding: 10px 18px; }
.hx-side h1 { font-size: 19px; margin: 2px 0 8px 0; }
.hx-side h2 { font-size: 14px; margin: 14px 0 4px 0; text-transform: uppercase; letter-spacing: .04em; color:#5b6473; }
.hx-row { display:grid; grid-template-columns: 118px 1fr 84px; align-items:center; gap: 6px; margin: 2px 0; }
.hx-row label { font-size: 13px; }
.hx-row input { width: 100%; padding: 2px 4px; font: inherit; border:1px solid #b9c0cc; border-radius: 4px; }
.hx-row .rc-slider { margin: 0 4px; }
.hx-field-only { grid-template-columns: 150px 1fr; }
#hx-message { min-height: 0; }
.hx-error { background:#fdecea; border:1px solid #f5a6a0; color:#8a1c1c; padding: 8px 10px; border-radius: 6px; margin: 6px 0; }
.hx-cards { display:flex; gap: 10px; flex-wrap: wrap; margin: 4px 0 8px 0; }
.hx-card { border:1px solid #d8dde6; border-radius: 8px; padding: 6px 14px; min-width: 150px; }
.hx-card .k { color:#5b6473; font-size: 12px; } .hx-card .v { font-size: 22px; font-weight: 600; }
.hx-stale .hx-card .v { color:#9aa1ad; }
.hx-limit { color:#1d2330; margin: 2px 0 6px 0; }
.hx-plots { display:grid; grid-template-columns: 1fr 1.25fr; gap: 10px; }
@media (max-width: 1200px) { .hx-plots { grid-template-columns: 1fr; } }
table.hx-legs { border-collapse: collapse; font-size: 12.5px; margin: 6px 0; }
table.hx-legs td, table.hx-legs th { border:1px solid #d8dde6; padding: 2px 8px; text-align:right; }
table.hx-legs tr.bad td { background:#fff2e0; }
table.hx-legs td:last-child { text-align:left; }
"""

_INDEX = """<!DOCTYPE html>
<html lang="en">
<head>{%metas%}<title>{%title%}</title>{%favicon%}{%css%}<style>""" + _CSS + """</style></head>
<body>{%app_entry%}<footer>{%config%}{%scripts%}{%renderer%}</footer></body>
</html>"""


def require_dash():
    """Import Dash, or raise ImportError with :data:`DASH_EXTRA_MESSAGE`."""
    try:
        import dash
    except ImportError as exc:
        raise ImportError(DASH_EXTRA_MESSAGE) from exc
    return dash


def _fmt(x: float) -> str:
    return f"{x:.6g}"


def _indices_children(html, view) -> list:
    ix = view.indices
    where = ""
    if ix["wsi_limit"] not in ("psi_search_max", "no_home_pose"):
        where = f" at φ = {ix['limit_azimuth_deg']:g}° (and its 120° / mirror images)"
        if ix["limit_leg"]:
            where += f", leg {ix['limit_leg']}"
    cards = [
        ("WSI", f"{ix['wsi_deg']:.3f}°", "hx-wsi", ix["wsi_deg"]),
        ("GSI", f"{ix['gsi_kn_per_um']:.4f} kN/µm", "hx-gsi", ix["gsi_kn_per_um"]),
        ("GLI", f"{ix['gli']:.4f}", "hx-gli", ix["gli"]),
    ]
    pose = view.pose
    state = "feasible" if pose["feasible"] else "infeasible: " + ", ".join(v.replace("_", " ") for v in pose["violations"])
    rows = [html.Tr([html.Th(h) for h in ("leg", "force (N)", "length (mm)", "flag")])]
    for i in range(6):
        flag = pose["leg_flags"][i]
        rows.append(html.Tr([html.Td(str(i + 1)), html.Td(f"{pose['leg_forces_N'][i]:+.0f}"),
                             html.Td(f"{pose['leg_lengths_mm'][i]:.1f}"), html.Td(flag or "—")],
                            className="bad" if flag else ""))
    return [
        html.Div([html.Div([html.Div(k, className="k"), html.Div(v, className="v", id=i, **{"data-value": repr(float(x))})],
                           className="hx-card") for k, v, i, x in cards], className="hx-cards"),
        html.P([html.B("WSI limited by "), html.Span(ix["wsi_limit"].replace("_", " "), id="hx-limit"), where, "."],
               className="hx-limit"),
        html.P(f"Design {view.design_text} (rod_length, theta_platform, theta_base, radius_ratio, stroke); "
               f"model evaluated in {1000 * view.seconds:.0f} ms.", id="hx-evaluated", **{"data-design": view.design_text}),
        html.P(f"Pose φ = {view.inputs.phi_deg:g}°, ψ = {view.inputs.psi_deg:g}°: {state}; legs {pose['l_min_mm']:.0f}–"
               f"{pose['l_max_mm']:.0f} mm, test force {view.inputs.rig.test_force:g} N." + "".join(" " + n for n in view.notes)),
        html.Table(rows, className="hx-legs"),
    ]


def _styled(fig):
    """The report's look (white template) for a figure of the explorer."""
    fig.update_layout(template="plotly_white")
    return fig


def build_app(run_dir: str | Path | None = None, *, rig: Rig | None = None, design: Design | None = None):
    """The explorer as a ``dash.Dash`` application (not started).

    Parameters
    ----------
    run_dir : path, optional
        An ``optimize`` run folder or a ``reproduce`` folder: its fronts are shown (clicking a
        point loads that design) and, unless ``rig`` is given, its recorded rig is the start.
    rig : Rig, optional
        Starting rig (default: the run's or the built-in rig).
    design : Design, optional
        Starting design (default the baseline).

    Raises
    ------
    ImportError
        Dash is not installed (the message names the extra).
    ValueError
        ``run_dir`` holds no front.
    """
    dash = require_dash()
    from dash import Input, Output, State, ctx, dcc, html, no_update

    from hexaload.plotting.interactive import front_projections

    fronts = None
    if run_dir is not None:
        from hexaload.studies.report import run_fronts

        fronts = run_fronts(run_dir)
        if rig is None and fronts[0].get("rig"):
            rig = Rig.from_mapping(fronts[0]["rig"], source=f"{run_dir} run.json rig")
    base_rig = Rig() if rig is None else rig
    start = default_values(design, base_rig)
    first = evaluate_view(start, base_rig)

    app = dash.Dash(__name__, serve_locally=True, title="hexaload explorer", update_title=None,
                    assets_folder=str(Path(__file__).parent / "_no_assets"), index_string=_INDEX)

    def field(name: str, label: str, value: str, *, slider: tuple | None = None):
        box = dcc.Input(id=f"in-{name}", type="text", value=value, debounce=True, spellCheck=False,
                        autoComplete="off", name=name)
        if slider is None:
            return html.Div([html.Label(label, htmlFor=f"in-{name}"), box], className="hx-row hx-field-only")
        lo, hi, step = slider
        sl = dcc.Slider(id=f"sl-{name}", min=lo, max=hi, step=step, value=float(value), marks=None,
                        updatemode="mouseup", tooltip={"placement": "bottom", "always_visible": False})
        return html.Div([html.Label(label, htmlFor=f"in-{name}"), sl, box], className="hx-row")

    gene_rows = [field(g, GENE_LABELS[g], start[g], slider=(lo, hi, step)) for g, _, lo, hi, step in GENE_FIELDS]
    rig_rows = [field(k, f"{k} ({u})", start[k]) for k, u in RIG_FIELDS]
    rig_rows.append(html.Div([html.Label("loading_side", htmlFor="in-loading_side"),
                              dcc.Dropdown(id="in-loading_side", options=["inboard", "outboard"], value=start["loading_side"],
                                           clearable=False)], className="hx-row hx-field-only"))
    pose_rows = [field("phi_deg", "φ (deg)", start["phi_deg"], slider=(0.0, 360.0, 1.0)),
                 field("psi_deg", "ψ (deg)", start["psi_deg"], slider=(0.0, 60.0, 0.5)),
                 field("rating_N", "leg rating (N, optional)", start["rating_N"])]
    side = html.Div([
        html.H1("hexaload explorer"),
        html.Div("Full model, live: change a field (Enter or leave it) or drag a slider.", style={"color": "#5b6473"}),
        html.H2("Design (genes)"), *gene_rows,
        html.H2("Rig"), *rig_rows,
        html.H2("Pose and rating"), *pose_rows,
    ], className="hx-side")
    plots = [dcc.Graph(id="hx-boundary", figure=_styled(first.boundary_figure), style={"height": "470px"}, config={"displaylogo": False}),
             dcc.Graph(id="hx-mechanism", figure=_styled(first.mechanism_figure), style={"height": "560px"}, config={"displaylogo": False})]
    front_block = []
    if fronts is not None:
        fig = _styled(front_projections(fronts))
        fig.update_layout(title=f"Fronts of {Path(run_dir).name} ({', '.join(f['label'] for f in fronts)}): "
                                "click a point to load its design", margin={"t": 60})
        front_block = [dcc.Graph(id="hx-front", figure=fig, style={"height": "430px"}, config={"displaylogo": False})]
    main = html.Div([
        html.Div(id="hx-message", role="alert"),
        html.Div(_indices_children(html, first), id="hx-indices"),
        html.Div(plots, className="hx-plots"),
        *front_block,
    ], className="hx-main")
    app.layout = html.Div([side, main], className="hx-app")

    # ---- sliders and fields stay in step (one callback per pair: no loop)
    def link(name: str) -> None:
        @app.callback(Output(f"in-{name}", "value"), Output(f"sl-{name}", "value"),
                      Input(f"in-{name}", "value"), Input(f"sl-{name}", "value"), prevent_initial_call=True)
        def _sync(text, slider):
            if ctx.triggered_id == f"sl-{name}":
                return _fmt(float(slider)), no_update
            try:
                return no_update, float(str(text).strip())
            except ValueError:
                return no_update, no_update

    for g, *_ in GENE_FIELDS:
        link(g)
    link("phi_deg")
    link("psi_deg")

    names = [*GENE_NAMES, *(k for k, _ in RIG_FIELDS), "loading_side", "phi_deg", "psi_deg", "rating_N"]

    @app.callback(Output("hx-indices", "children"), Output("hx-indices", "className"), Output("hx-message", "children"),
                  Output("hx-boundary", "figure"), Output("hx-mechanism", "figure"),
                  *[Input(f"in-{n}", "value") for n in names], prevent_initial_call=True)
    def _evaluate(*texts):
        values = dict(zip(names, texts, strict=True))
        try:
            view = evaluate_view(values, base_rig)
        except ValueError as exc:
            msg = html.Div([html.B("Not evaluated: "), str(exc)], className="hx-error", id="hx-error")
            return no_update, "hx-stale", msg, no_update, no_update
        return (_indices_children(html, view), "", None, _styled(view.boundary_figure),
                _styled(view.mechanism_figure))

    if fronts is not None:
        @app.callback(*[Output(f"in-{g}", "value", allow_duplicate=True) for g in GENE_NAMES],
                      Input("hx-front", "clickData"), State("hx-front", "figure"), prevent_initial_call=True)
        def _load(click: dict[str, Any] | None, _fig):
            if not click or not click.get("points"):
                return [no_update] * len(GENE_NAMES)
            custom = click["points"][0].get("customdata")
            if not custom or len(custom) < len(GENE_NAMES) or any(c is None for c in custom[: len(GENE_NAMES)]):
                return [no_update] * len(GENE_NAMES)
            return [_fmt(float(c)) for c in custom[: len(GENE_NAMES)]]

    return app
