"""The explorer's Dash application: fields and sliders in, the full model's answer out.

Layout: on the left the five genes (slider and text field each), the rig parameters, a
collapsible "physical rig" section (leg bodies, clearance, masses, gravity, test-force sense;
SPEC §11), the pose (φ, ψ) and an optional actuator rating; on the right the indices (WSI, GSI,
GLI, the smallest leg clearance, the peak push and pull leg forces, and what limits the WSI,
where, with the two bodies of an interference), the pose (smallest clearance and its pair, the
colliding pairs, each leg's push/pull force with gravity), the boundary profile with the regular
cap and the pose, the mechanism at the pose (:mod:`hexaload.explorer.mechanism_view`: the
bodies as capsules of their diameters, coloured by force, colliding ones magenta), and with a
run folder its front (click a point to load the design). A bad field shows a message in the
page (``#hx-message``) and keeps the last good view. The button ``#hx-download-button``, above
the two views, sends the glTF (``.glb``) of the fields' design and rig at the pose shown
(:mod:`hexaload.explorer.download`); what it sent, or why not, shows in ``#hx-download-message``.

Dash serves its scripts from the installed package (``serve_locally=True``), so the page makes
no request outside the machine.
"""

from __future__ import annotations

import functools
from pathlib import Path
from typing import Any

import numpy as np

from hexaload.explorer.state import (
    CHOICE_FIELDS,
    DERIVED_DEFAULTS,
    FIELD_NAMES,
    GENE_FIELDS,
    PHYSICAL_FIELDS,
    RIG_FIELDS,
    default_values,
    evaluate_view,
    has_physical_values,
)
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
.hx-card { border:1px solid #d8dde6; border-radius: 8px; padding: 5px 12px; min-width: 118px; }
.hx-card .k { color:#5b6473; font-size: 12px; } .hx-card .v { font-size: 20px; font-weight: 600; }
.hx-stale .hx-card .v { color:#9aa1ad; }
.hx-limit { color:#1d2330; margin: 2px 0 6px 0; }
.hx-plots { display:grid; grid-template-columns: 1fr 1.25fr; gap: 10px; }
@media (max-width: 1200px) { .hx-plots { grid-template-columns: 1fr; } }
table.hx-legs { border-collapse: collapse; font-size: 12.5px; margin: 6px 0; }
table.hx-legs td, table.hx-legs th { border:1px solid #d8dde6; padding: 2px 8px; text-align:right; }
table.hx-legs tr.bad td { background:#fff2e0; }
table.hx-legs td:last-child { text-align:left; }
details.hx-physical { margin: 10px 0 0 0; border:1px solid #d8dde6; border-radius: 6px; padding: 2px 8px 6px 8px; background:#fbfcfe; }
details.hx-physical > summary { cursor: pointer; font-size: 14px; font-weight: 600; text-transform: uppercase; letter-spacing: .04em; color:#5b6473; padding: 4px 0; }
.hx-physical .hx-sub { font-size: 12px; color:#5b6473; margin: 6px 0 2px 0; }
.hx-pose p { margin: 3px 0; }
.hx-colliding { color:#8a1c6e; }
.hx-export { margin: 2px 0 8px 0; }
.hx-export-row { display:flex; gap: 10px; align-items: center; flex-wrap: wrap; }
.hx-export button { font: inherit; padding: 5px 12px; border:1px solid #3d5a80; border-radius: 6px; background:#3d5a80; color:#fff; cursor:pointer; }
.hx-export button:hover { background:#2c4463; }
.hx-export .hx-sub { font-size: 12px; color:#5b6473; }
.hx-download-note { font-size: 12px; color:#1d5a2e; margin: 6px 0; overflow-wrap:anywhere; }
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


def _shown(x: float, fmt: str) -> str:
    """A number as shown in a card ("—" where the model leaves it undefined, NaN)."""
    return fmt.format(x) if np.isfinite(x) else "—"


def _card(html, key: str, text: str, ident: str, value: float, title: str = ""):
    return html.Div([html.Div(key, className="k"), html.Div(text, className="v", id=ident, **{"data-value": repr(float(value))})],
                    className="hx-card", title=title)


def _indices_children(html, view) -> list:
    ix = view.indices
    where = ""
    if ix["wsi_limit"] not in ("psi_search_max", "no_home_pose", "barrel_too_long", "diameters_not_nested"):
        where = f" at φ = {ix['limit_azimuth_deg']:g}° (and its 120° / mirror images)"
        if ix["limit_leg"]:
            where += f", leg {ix['limit_leg']}"
    pair = []
    if ix["limit_pair"]:
        pair = [" (", html.Span(ix["limit_pair"], id="hx-limit-pair"), ")"]
    cards = [
        ("WSI", _shown(ix["wsi_deg"], "{:.3f}°"), "hx-wsi", ix["wsi_deg"], ""),
        ("GSI", _shown(ix["gsi_kn_per_um"], "{:.4f} kN/µm"), "hx-gsi", ix["gsi_kn_per_um"], ""),
        ("GLI", _shown(ix["gli"], "{:.4f}"), "hx-gli", ix["gli"], ""),
        ("min leg clearance", _shown(ix["min_leg_clearance_mm"], "{:.2f} mm"), "hx-min-clearance", ix["min_leg_clearance_mm"],
         "smallest clearance of the 72 body pairs over the cap's pose set (with every diameter 0: of the axes)"),
        ("peak push", _shown(ix["peak_push_force_n"], "{:.0f} N"), "hx-peak-push", ix["peak_push_force_n"],
         "largest leg force pushing the platform over the cap's pose set, with gravity"),
        ("peak pull", _shown(ix["peak_pull_force_n"], "{:.0f} N"), "hx-peak-pull", ix["peak_pull_force_n"],
         "largest leg force pulling the platform over the cap's pose set, with gravity"),
    ]
    return [
        html.Div([_card(html, *c) for c in cards], className="hx-cards"),
        html.P([html.B("WSI limited by "), html.Span(ix["wsi_limit"].replace("_", " "), id="hx-limit"), *pair, where, "."],
               className="hx-limit", **{"data-limit": ix["limit_text"]}),
        html.P(f"Design {view.design_text} (rod_length, theta_platform, theta_base, radius_ratio, stroke); "
               f"model evaluated in {1000 * view.seconds:.0f} ms.", id="hx-evaluated", **{"data-design": view.design_text, "data-key": view.key}),
        *_pose_children(html, view),
    ]


def _pose_children(html, view) -> list:
    pose, rig = view.pose, view.inputs.rig
    state = "feasible" if pose["feasible"] else "infeasible: " + ", ".join(v.replace("_", " ") for v in pose["violations"])
    w = pose["weight_N"]
    weight = (f" weight on the platform ({w[0]:.1f}, {w[1]:.1f}, {w[2]:.1f}) N;" if np.isfinite(w).all() and np.any(w != 0) else "")
    barrels = f", barrels {pose['barrel_length_mm']:.1f} mm" if pose["has_body"] else ""
    out = [html.P(f"Pose φ = {view.inputs.phi_deg:g}°, ψ = {view.inputs.psi_deg:g}°: {state}; legs {pose['l_min_mm']:.0f}–"
                  f"{pose['l_max_mm']:.0f} mm{barrels}; test force "
                  f"{rig.test_force:g} N ({rig.test_force_sense});{weight}" + "".join(" " + n for n in view.notes),
                  id="hx-pose-state", **{"data-feasible": str(pose["feasible"]).lower()})]
    clear, pair = pose["min_clearance_mm"], pose["min_clearance_pair"]
    what = (f"a condition: at least leg_clearance {pose['leg_clearance_mm']:g} mm" if pose["has_body"]
            else "every diameter 0: the distance of two axes, not a condition")
    out.append(html.P([html.B("Smallest clearance at this pose: "),
                       html.Span(_shown(clear, "{:.2f} mm"), id="hx-pose-clearance", **{"data-value": repr(float(clear))}),
                       f" ({pair or '—'}; {what})."], **{"data-pair": pair or ""}, id="hx-pose-clearance-line"))
    if pose["colliding_pairs"]:
        values = view.state.clearances_mm
        from hexaload.model.bodies import pair_name

        named = {pair_name(k): float(values[k]) for k in range(len(values))}
        out.append(html.P([html.B(f"Colliding (below {pose['leg_clearance_mm']:g} mm): "),
                           "; ".join(f"{p} {named[p]:.2f} mm" for p in pose["colliding_pairs"])],
                          className="hx-colliding", id="hx-colliding", **{"data-pairs": "|".join(pose["colliding_pairs"])}))
    senses = pose["senses"]
    head = ["leg", *[f"F {s} (N)" for s in senses], "length (mm)", "flag"]
    rows = [html.Tr([html.Th(h) for h in head])]
    for i in range(6):
        flag = pose["leg_flags"][i]
        cells = [html.Td(str(i + 1))]
        for s in senses:
            f = float(pose["leg_forces_N"][s][i])
            cells.append(html.Td(_shown(f, "{:+.1f}"), className=f"hx-f-{s}", **{"data-value": repr(f)}))
        length = float(pose["leg_lengths_mm"][i])
        cells += [html.Td(_shown(length, "{:.2f}"), className="hx-len", **{"data-value": repr(length)}), html.Td(flag or "—")]
        rows.append(html.Tr(cells, className="bad" if flag else ""))
    out.append(html.Table(rows, className="hx-legs", id="hx-legs",
                          title="leg forces hold the pose against the test force and gravity; > 0 pushes the platform"))
    return out


@functools.lru_cache(maxsize=1)
def _white_template() -> dict:
    """plotly's "plotly_white" template in JSON form (for figures built as dicts; read only)."""
    import plotly.io as pio

    return pio.templates["plotly_white"].to_plotly_json()


def _styled(fig):
    """The report's look (white template) for a figure of the explorer (a plotly Figure, or a
    figure in JSON form as :mod:`hexaload.explorer.mechanism_view` builds it)."""
    if isinstance(fig, dict):
        fig["layout"]["template"] = _white_template()
        return fig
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

    from hexaload.explorer.download import GLB_MEDIA_TYPE, ExportUnavailable, gltf_download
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

    def field(name: str, label: str, value: str, *, slider: tuple | None = None, placeholder: str | None = None):
        box = dcc.Input(id=f"in-{name}", type="text", value=value, debounce=True, spellCheck=False,
                        autoComplete="off", name=name, placeholder=placeholder)
        if slider is None:
            return html.Div([html.Label(label, htmlFor=f"in-{name}"), box], className="hx-row hx-field-only")
        lo, hi, step = slider
        sl = dcc.Slider(id=f"sl-{name}", min=lo, max=hi, step=step, value=float(value), marks=None,
                        updatemode="mouseup", tooltip={"placement": "bottom", "always_visible": False})
        return html.Div([html.Label(label, htmlFor=f"in-{name}"), sl, box], className="hx-row")

    def choice(name: str):
        return html.Div([html.Label(name, htmlFor=f"in-{name}"),
                         dcc.Dropdown(id=f"in-{name}", options=list(CHOICE_FIELDS[name]), value=start[name], clearable=False)],
                        className="hx-row hx-field-only")

    def unit(u: str) -> str:
        return f" ({u})" if u else ""

    gene_rows = [field(g, GENE_LABELS[g], start[g], slider=(lo, hi, step)) for g, _, lo, hi, step in GENE_FIELDS]
    rig_rows = [field(k, f"{k}{unit(u)}", start[k]) for k, u in RIG_FIELDS]
    rig_rows.append(choice("loading_side"))
    groups = (("leg bodies and clearance (empty: the default)", PHYSICAL_FIELDS[:6]),
              ("masses (per leg for barrel and rod; centres: moving from P in the platform frame, barrel from B_i, "
               "rod from A_i)", PHYSICAL_FIELDS[6:14]),
              ("gravity (base frame)", PHYSICAL_FIELDS[14:]))
    physical_rows = []
    for title, fields in groups:
        physical_rows.append(html.Div(title, className="hx-sub"))
        physical_rows += [field(k, f"{k}{unit(u)}", start[k], placeholder=DERIVED_DEFAULTS.get(k)) for k, u in fields]
    physical_rows.append(choice("test_force_sense"))
    physical = html.Details([html.Summary("Physical rig (SPEC §11)"), *physical_rows], className="hx-physical",
                            id="hx-physical", open=has_physical_values(base_rig))
    pose_rows = [field("phi_deg", "φ (deg)", start["phi_deg"], slider=(0.0, 360.0, 1.0)),
                 field("psi_deg", "ψ (deg)", start["psi_deg"], slider=(0.0, 60.0, 0.5)),
                 field("rating_N", "leg rating (N, optional)", start["rating_N"])]
    side = html.Div([
        html.H1("hexaload explorer"),
        html.Div("Full model, live: change a field (Enter or leave it) or drag a slider.", style={"color": "#5b6473"}),
        html.H2("Design (genes)"), *gene_rows,
        html.H2("Rig"), *rig_rows,
        physical,
        html.H2("Pose and rating"), *pose_rows,
    ], className="hx-side")
    # the export sits above the views it exports (in the sidebar's end it was out of sight)
    export = html.Div([
        html.Div([
            html.Button("Download glTF (.glb)", id="hx-download-button", n_clicks=0, type="button",
                        title="the design, rig and pose of the fields (hexaload export --format gltf)"),
            html.Span("the rig of these fields at the pose (φ, ψ) shown: named parts (platform, leg1/barrel, …), "
                      "mm, base frame", className="hx-sub"),
        ], className="hx-export-row"),
        dcc.Download(id="hx-download"),
        html.Div(id="hx-download-message", role="status"),
    ], className="hx-export", id="hx-export")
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
        export,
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

    names = list(FIELD_NAMES)

    @app.callback(Output("hx-indices", "children"), Output("hx-indices", "className"), Output("hx-message", "children"),
                  Output("hx-boundary", "figure"), Output("hx-mechanism", "figure"),
                  Output("hx-download-message", "children", allow_duplicate=True),
                  *[Input(f"in-{n}", "value") for n in names], prevent_initial_call=True)
    def _evaluate(*texts):
        # a field changed: what the download button last said is about other values (cleared)
        values = dict(zip(names, texts, strict=True))
        try:
            view = evaluate_view(values, base_rig)
        except ValueError as exc:
            msg = html.Div([html.B("Not evaluated: "), str(exc)], className="hx-error", id="hx-error")
            return no_update, "hx-stale", msg, no_update, no_update, None
        return (_indices_children(html, view), "", None, _styled(view.boundary_figure),
                _styled(view.mechanism_figure), None)

    @app.callback(Output("hx-download", "data"), Output("hx-download-message", "children"),
                  Input("hx-download-button", "n_clicks"), *[State(f"in-{n}", "value") for n in names],
                  prevent_initial_call=True)
    def _download(_clicks, *texts):
        values = dict(zip(names, texts, strict=True))
        try:
            dl = gltf_download(values, base_rig)
        except (ValueError, ExportUnavailable) as exc:
            msg = html.Div([html.B("No glTF: "), str(exc)], className="hx-error", id="hx-download-error")
            return no_update, msg
        note = html.Div(["Sent ", dl.note], className="hx-download-note", id="hx-download-note",
                        **{"data-filename": dl.filename, "data-pose": dl.rig_pose.pose})
        return dcc.send_bytes(dl.content, dl.filename, type=GLB_MEDIA_TYPE), note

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
