"""``report.html``: the interactive report of a finished run folder, read from its files.

:func:`html_report` reads a run folder and returns an :class:`HtmlReport` (sections of rendered
Markdown tables and plotly figures); :func:`write_html_report` writes it as ``report.html``
(atomically) into the folder. Nothing of the study is run again: tables and figures come from
the files the study wrote. The one exception is the workspace of the compared designs
(3-D reachable and regular workspace, LLI and LSI surfaces), which ``02_workspace`` does not
store: it is recomputed with :func:`hexaload.studies.workspace.workspace_maps` from the designs,
rig and grid recorded in ``02_workspace/run.json`` (0.04 s per design); the boundary profiles
ψ_b(φ) are read from ``boundary.csv``.

Folders understood (by ``stages.json``, else by the ``command`` of ``run.json``/``study.json``):

* ``hexaload reproduce`` — one section per stage (``01_indices`` … ``13_single_objective``); a
  stage not run is shown as missing.
* ``optimize`` run folders, ``compare-schemes``, ``select``, ``compare-optimizers``,
  ``single-objective``, ``campaign analyze``, ``workspace`` and ``fit`` output folders.
* any other folder with ``run.json`` or ``study.json``: its Markdown files.

A folder with none of ``stages.json``, ``run.json``, ``study.json`` is refused (ValueError).
"""

from __future__ import annotations

import csv
import html
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from hexaload import paper
from hexaload.io import atomic_write_text, read_json, read_numeric_csv
from hexaload.model.vocabulary import GENE_NAMES, GENE_SYMBOLS, INDEX_LABELS, OBJECTIVES
from hexaload.studies.html_page import FigureBlock, Section, figure_spec, markdown_html, page_html

__all__ = [
    "REPORT_HTML",
    "HtmlReport",
    "html_report",
    "run_fronts",
    "run_kind",
    "write_html_report",
]

#: File name of the report in the run folder.
REPORT_HTML = "report.html"

#: Stage → (folder, title used when the stage's summary is missing), for every stage of
#: :data:`hexaload.studies.reproduce.STAGES` in its order (the report reads the run folder and does
#: not import the study, which imports it; ``tests/test_stage_runner.py`` checks the two agree).
STAGE_FOLDERS: dict[str, tuple[str, str]] = {
    "indices": ("01_indices", "Indices of the paper's designs"),
    "workspace": ("02_workspace", "Workspace (Figures 2 and 10)"),
    "posture": ("03_posture", "Fixed posture against posture adjustment (Figure 3)"),
    "sample": ("04_samples", "Training and hold-out samples"),
    "fit": ("05_surrogates", "MARS surrogates: Table 1 and Figure 5"),
    "sensitivity": ("05_surrogates", "Sensitivity and distribution indices (Figure 6)"),
    "optimize": ("06_optimisation", "Sensitivity-weighted NSGA-II on the surrogates"),
    "compare": ("07_schemes", "Comparison of the weighting schemes: Table 2 and Figure 8"),
    "select": ("08_selection", "Design selection and full-model verification: Table 4"),
    "refine": ("09_refinement", "Surrogate refinement"),
    "direct": ("10_direct", "Direct NSGA-II on the full model"),
    "campaign": ("11_campaign", "Loaded-pose test campaign (Figure 13)"),
    "optimisers": ("12_optimisers", "NSGA-II schemes against reference optimisers: Table 3"),
    "single_objective": ("13_single_objective", "Single-objective study (Figure 7)"),
}
_SCHEME_ORDER = ("unweighted", "gsi", "wsi", "gli")


@dataclass(frozen=True)
class HtmlReport:
    """The report of one run folder.

    Attributes
    ----------
    run_dir : pathlib.Path
    kind : str
        ``reproduce``, ``optimize``, ``compare-schemes``, ``select``, ``compare-optimizers``,
        ``single-objective``, ``campaign analyze``, ``workspace``, ``fit`` or ``generic``.
    title : str
    header : str
        HTML of the run facts under the title.
    sections : tuple of Section
    """

    run_dir: Path
    kind: str
    title: str
    header: str
    sections: tuple[Section, ...]

    def figure_names(self) -> list[str]:
        """Names of every figure, in page order."""
        return [f.name for s in self.sections for f in s.figures]

    def html(self) -> str:
        """The self-contained page."""
        return page_html(self.title, self.header, list(self.sections))

    def write(self, path: str | Path | None = None) -> Path:
        """Write the page (atomically) to ``path``, default ``run_dir/report.html``; return the path."""
        path = self.run_dir / REPORT_HTML if path is None else Path(path)
        atomic_write_text(path, self.html())
        return path


# ----------------------------------------------------------------------------------------------
# reading helpers


def _rows(path: Path) -> list[dict[str, str]]:
    """The rows of a CSV file as dicts (ValueError naming the file when it cannot be read)."""
    try:
        with open(path, encoding="utf-8", newline="") as fh:
            return list(csv.DictReader(fh))
    except OSError as exc:
        raise ValueError(f"cannot read {path}: {exc.strerror}") from None


def _json(path: Path) -> Any:
    return read_json(path, missing=f"{path}: no such file")


def _info(folder: Path) -> dict[str, Any] | None:
    for name in ("run.json", "study.json"):
        p = folder / name
        if p.is_file():
            return _json(p)
    return None


def _strip_heading(text: str) -> tuple[str | None, str]:
    """(the first heading's text, the Markdown without it)."""
    lines = text.strip().splitlines()
    if lines and lines[0].startswith("#"):
        return lines[0].lstrip("#").strip(), "\n".join(lines[1:])
    return None, text


def _guard(notes: list[str], what: str, fn: Callable[..., list[FigureBlock]], *args: Any) -> list[FigureBlock]:
    """Figures of ``fn(*args)``, or none and a note when their files are missing or unreadable."""
    try:
        return fn(*args)
    except (ValueError, OSError, KeyError, IndexError) as exc:
        notes.append(f"{html.escape(what)}: not shown ({html.escape(str(exc))})")
        return []


def _float(x: Any) -> float:
    try:
        return float(x)
    except (TypeError, ValueError):
        return float("nan")


# ----------------------------------------------------------------------------------------------
# fronts


def _front_of(run_dir: Path) -> dict[str, Any]:
    """One front mapping (every row of ``front.csv``, feasible flags) of an optimisation run."""
    from hexaload.optimisation.schemes import SCHEME_LABELS
    from hexaload.runs.fronts import read_front

    info = _info(run_dir) or {}
    extra = (info.get("config") or {}).get("extra") or {}
    scheme = str(extra.get("scheme", run_dir.name))
    table = read_front(run_dir / "front.csv", GENE_NAMES, OBJECTIVES)
    return {
        "label": SCHEME_LABELS.get(scheme, scheme),
        "scheme": scheme,
        "X": table.X,
        "F": table.objectives,
        "feasible": table.feasible,
        "model": str(extra.get("model", "unknown")),
        "run_dir": run_dir,
        "rig": extra.get("rig"),
    }


def run_fronts(run_dir: str | Path) -> list[dict[str, Any]]:
    """The final fronts of a run folder: an ``optimize`` run (one) or a ``reproduce`` folder
    (``06_optimisation/<scheme>``, in the order unweighted, GSI, WSI, GLI).

    Returns
    -------
    list of dict
        ``label``, ``scheme``, ``X`` (n, 5), ``F`` (n, 3) WSI, GSI, GLI, ``feasible`` (n,),
        ``model``, ``run_dir`` and ``rig`` (the recorded rig mapping or None). Every row of
        ``front.csv`` is kept.

    Raises
    ------
    ValueError
        No front in the folder.
    """
    run_dir = Path(run_dir)
    if (run_dir / "front.csv").is_file():
        return [_front_of(run_dir)]
    opt = run_dir / "06_optimisation"
    if opt.is_dir():
        dirs = [d for d in opt.iterdir() if (d / "front.csv").is_file()]
        dirs.sort(key=lambda d: (_SCHEME_ORDER.index(d.name) if d.name in _SCHEME_ORDER else 99, d.name))
        if dirs:
            return [_front_of(d) for d in dirs]
    raise ValueError(f"{run_dir}: no front (neither front.csv nor 06_optimisation/<scheme>/front.csv)")


def _selected_markers(paths: list[Path]) -> tuple[list[dict[str, Any]], dict[str, Any] | None, str | None]:
    """Markers of the selected designs of ``selected.json`` files, the baseline's, the scheme."""
    markers, baseline, scheme = [], None, None
    styles = ({"symbol": "diamond", "colour": "#ffd700"}, {"symbol": "diamond", "colour": "#00e5ff"})
    for k, p in enumerate(paths):
        if not p.is_file():
            continue
        s = _json(p)
        sel = s["selected"]
        rule = s.get("rule", "")
        markers.append({
            "label": f"selected: {rule} ({p.parent.name}; {s.get('model', 'run')} values)",
            "x": [sel["design"][g] for g in GENE_NAMES],
            "f": [sel["run_model"][o] for o in OBJECTIVES],
            **styles[k % len(styles)],
        })
        scheme = scheme or s.get("scheme")
        if baseline is None and "baseline" in s:
            b = s["baseline"]
            baseline = {"label": "baseline x_init (full model)", "x": [b["design"][g] for g in GENE_NAMES],
                        "f": [b["full_model"][o] for o in OBJECTIVES], "symbol": "square", "colour": "#000000"}
    return markers, baseline, scheme


def _baseline_from_indices(path: Path) -> dict[str, Any] | None:
    if not path.is_file():
        return None
    for rec in _json(path):
        if rec.get("label") == "baseline":
            return {"label": "baseline x_init (full model)", "x": [rec["design"][g] for g in GENE_NAMES],
                    "f": [rec[o] for o in OBJECTIVES], "symbol": "square", "colour": "#000000"}
    return None


def _baseline_computed(rig_data: dict[str, Any] | None) -> dict[str, Any]:
    """The baseline under a run's rig, by the full model (one design: milliseconds)."""
    from hexaload.model.design import Design, Rig
    from hexaload.model.indices import compute_indices

    rig = Rig.from_mapping(rig_data, source="run.json rig") if rig_data else Rig()
    x = Design.from_name("baseline").to_array()
    r = compute_indices(x, rig)
    return {"label": "baseline x_init (full model)", "x": x.tolist(),
            "f": [float(r.wsi_deg), float(r.gsi_kn_per_um), float(r.gli)], "symbol": "square", "colour": "#000000"}


def _front_figures(fronts: list[dict[str, Any]], markers: list[dict[str, Any]], scheme: str | None, *,
                   prefix: str = "fronts") -> list[FigureBlock]:
    """3-D fronts, the 2-D projections, and a parallel-coordinates view linked to a 3-D front."""
    from hexaload.plotting.interactive import SCHEME_COLOURS, front_3d, front_parcoords, front_projections

    n_txt = ", ".join(f"{f['label']} {len(f['F'])}" for f in fronts)
    blocks = [
        FigureBlock(f"{prefix}-3d", f"Final fronts in objective space ({n_txt} points; hover: genes and indices)",
                    figure_spec(front_3d(fronts, markers=markers)), height=620),
        FigureBlock(f"{prefix}-2d", "The fronts' 2-D projections", figure_spec(front_projections(fronts, markers=markers)),
                    height=430),
    ]
    pick = next((f for f in fronts if f["scheme"] == scheme), fronts[0])
    colour = SCHEME_COLOURS.get(pick["scheme"], "#d62728")
    linked = dict(pick, colour=colour)
    blocks.append(FigureBlock(
        f"{prefix}-parcoords", f"Parallel coordinates of the {pick['label']} front ({len(pick['F'])} designs) over genes and indices",
        figure_spec(front_parcoords(pick["X"], pick["F"], label=f"{pick['label']} front")), height=460,
        brush={"target": f"{prefix}-brushed-3d", "trace": 0, "colour": colour},
    ))
    blocks.append(FigureBlock(
        f"{prefix}-brushed-3d", f"The {pick['label']} front, brushed designs coloured",
        figure_spec(front_3d([linked], markers=markers)), height=520,
    ))
    return blocks


# ----------------------------------------------------------------------------------------------
# figures of the other stages


def _workspace_figures(folder: Path) -> list[FigureBlock]:
    from hexaload.model.design import Design, Rig
    from hexaload.plotting.interactive import boundary_profiles, index_surfaces, workspace_3d
    from hexaload.studies.workspace import workspace_maps

    info = _json(folder / "run.json")
    cfg = info["config"]
    labels = list(cfg["labels"])
    cols = _rows(folder / "boundary.csv")
    phi = np.array([_float(r["phi_deg"]) for r in cols])
    bounds = [np.array([_float(r[f"{lab}_psi_b_deg"]) for r in cols]) for lab in labels]
    limits = [[r.get(f"{lab}_limit", "") for r in cols] for lab in labels]
    rig = Rig.from_mapping(cfg["rig"], source=f"{folder}/run.json rig") if cfg.get("rig") else Rig()
    maps = [workspace_maps(Design(**d), rig, phi_step_deg=float(cfg.get("phi_step_deg", 2.0)), n_psi=int(cfg.get("n_psi", 60)))
            for d in cfg["designs"]]
    wsi = [m.wsi_deg for m in maps]
    return [
        FigureBlock("workspace-boundary", "Boundary profiles ψ_b(φ) (boundary.csv) and regular caps ψ ≤ WSI",
                    figure_spec(boundary_profiles(phi, bounds, wsi, labels, limits=limits)), height=560),
        FigureBlock("workspace-3d", "Reachable (translucent) and regular (opaque) workspace of the platform centre P",
                    figure_spec(workspace_3d([m.positions for m in maps], [m.psi_deg for m in maps], wsi, labels)), height=600),
        FigureBlock("workspace-lli", "Local load-carrying index LLI over (φ, ψ)",
                    figure_spec(index_surfaces(maps[0].phi_deg, [m.psi_deg for m in maps], [m.lli for m in maps], labels,
                                               name="LLI")), height=560),
        FigureBlock("workspace-lsi", "Local stiffness index LSI over (φ, ψ)",
                    figure_spec(index_surfaces(maps[0].phi_deg, [m.psi_deg for m in maps], [m.lsi for m in maps], labels,
                                               name="LSI (kN/µm)")), height=560),
    ]


def _fit_figures(folder: Path) -> list[FigureBlock]:
    from hexaload.plotting.interactive import residual_scatter

    names = [c for o in OBJECTIVES for c in (o, f"{o}_cv_pred")]
    cv = read_numeric_csv(folder / "cv_predictions.csv", names, allow_nan=True)
    obs = {o: cv[o] for o in OBJECTIVES}
    pred = {o: cv[f"{o}_cv_pred"] for o in OBJECTIVES}
    hold_obs = hold_pred = None
    if (folder / "holdout_residuals.csv").is_file():
        h = read_numeric_csv(folder / "holdout_residuals.csv", [c for o in OBJECTIVES for c in (o, f"{o}_pred")], allow_nan=True)
        hold_obs, hold_pred = {o: h[o] for o in OBJECTIVES}, {o: h[f"{o}_pred"] for o in OBJECTIVES}
    fig = residual_scatter(obs, pred, holdout_observed=hold_obs, holdout_predicted=hold_pred)
    return [FigureBlock("surrogate-residuals", "Surrogate residuals (Figure 5): 10-fold CV and hold-out", figure_spec(fig), height=430)]


def _sensitivity_figures(folder: Path) -> list[FigureBlock]:
    from hexaload.plotting.interactive import sensitivity_bars

    imp = _rows(folder / "importance.csv")
    w = np.full((3, 5), np.nan)
    for r in imp:
        if r["objective"] in OBJECTIVES and r["gene"] in GENE_NAMES:
            w[OBJECTIVES.index(r["objective"]), GENE_NAMES.index(r["gene"])] = _float(r["w"])
    st = ci = None
    if (folder / "sobol.csv").is_file():
        st, ci = np.full((3, 5), np.nan), np.full((3, 5), np.nan)
        for r in _rows(folder / "sobol.csv"):
            if r["objective"] in OBJECTIVES and r["gene"] in GENE_NAMES:
                i, j = OBJECTIVES.index(r["objective"]), GENE_NAMES.index(r["gene"])
                st[i, j], ci[i, j] = _float(r["ST"]), _float(r["ST_conf"])
    fig = sensitivity_bars([GENE_SYMBOLS[g] for g in GENE_NAMES], [INDEX_LABELS[o] for o in OBJECTIVES], w,
                           sobol_total=st, sobol_total_ci=ci)
    return [FigureBlock("sensitivity-bars", "Gene sensitivities (Figure 6): MARS importance weights and Sobol' total indices",
                        figure_spec(fig), height=420)]


def _campaign_figures(folder: Path) -> list[FigureBlock]:
    from hexaload.plotting.interactive import campaign_errors

    cols = ["condition", "magnitude_error_N", "direction_error_deg", "magnitude_moving_mean_N", "direction_moving_mean_deg"]
    e = read_numeric_csv(folder / "errors.csv", cols, allow_nan=True)
    window = 10
    if (folder / "summary.json").is_file():
        window = int(_json(folder / "summary.json").get("moving_mean_window", window))
    fig = campaign_errors(e["condition"].astype(int), e["magnitude_error_N"], e["magnitude_moving_mean_N"],
                          e["direction_error_deg"], e["direction_moving_mean_deg"], window=window,
                          reference=paper.CAMPAIGN_RESULTS)
    return [FigureBlock("campaign-errors", f"Campaign errors over the sample index (Figure 13, errors.csv, {len(e['condition'])} samples)",
                        figure_spec(fig), height=560)]


_INDICATORS = (("hv", "HV ↑"), ("igd", "IGD ↓"), ("gd", "GD ↓"), ("spacing", "Spacing ↓"))


def _indicator_figures(folder: Path) -> list[FigureBlock]:
    from hexaload.plotting.interactive import indicator_bars

    rows = _rows(folder / "table3.csv")
    if not rows:
        raise ValueError(f"{folder / 'table3.csv'}: no rows")
    methods = [r.get("label") or r["method"] for r in rows]
    means = np.array([[_float(r[f"{k}_mean"]) for k, _ in _INDICATORS] for r in rows])
    stds = np.array([[_float(r[f"{k}_std"]) for k, _ in _INDICATORS] for r in rows])
    pap = np.array([[_float(r.get(f"paper_{k}")) for k, _ in _INDICATORS] for r in rows])
    fig = indicator_bars(methods, means, stds, [t for _, t in _INDICATORS], paper=pap)
    return [FigureBlock("table3-indicators", "Table 3 indicators: mean ± std over the seeds, the paper's as diamonds",
                        figure_spec(fig), height=440)]


def _convergence_figures(folder: Path) -> list[FigureBlock]:
    from hexaload.plotting.interactive import convergence_lines
    from hexaload.studies.single_objective import TASK_LABELS, VARIANT_LABELS

    rows = _rows(folder / "histories.csv")
    acc: dict[tuple[str, str], dict[int, list[float]]] = {}
    for r in rows:
        acc.setdefault((r["task"], r["variant"]), {}).setdefault(int(r["generation"]), []).append(_float(r["best"]))
    tasks = list(dict.fromkeys(t for t, _ in acc))
    curves = []
    for (t, v), by_gen in acc.items():
        gens = sorted(by_gen)
        curves.append({"task": TASK_LABELS.get(t, t), "label": VARIANT_LABELS.get(v, v), "generation": np.array(gens),
                       "value": np.array([np.nanmean(by_gen[g]) for g in gens])})
    fig = convergence_lines(curves, [TASK_LABELS.get(t, t) for t in tasks])
    return [FigureBlock("single-objective-convergence", "Mean best-so-far over the seeds (Figure 7)", figure_spec(fig), height=420)]


def _selection_front_figures(folder: Path) -> list[FigureBlock]:
    """A ``select`` folder: the front by the run's model and by the full model, selected and baseline marked."""
    names = [*GENE_NAMES, *(f"{o}_run" for o in OBJECTIVES), *(f"{o}_full" for o in OBJECTIVES)]
    t = read_numeric_csv(folder / "front_full.csv", names, allow_nan=True)
    X = np.column_stack([t[g] for g in GENE_NAMES])
    s = _json(folder / "selected.json")
    fronts = [
        {"label": f"front ({s.get('model', 'run')} model)", "scheme": s.get("scheme"), "X": X,
         "F": np.column_stack([t[f"{o}_run"] for o in OBJECTIVES])},
        {"label": "same designs, full model", "scheme": "full", "colour": "#9467bd", "X": X,
         "F": np.column_stack([t[f"{o}_full"] for o in OBJECTIVES])},
    ]
    markers, baseline, scheme = _selected_markers([folder / "selected.json"])
    if baseline is not None:
        markers.append(baseline)
    return _front_figures(fronts, markers, scheme, prefix="fronts")


# ----------------------------------------------------------------------------------------------
# reports by kind


def run_kind(run_dir: str | Path) -> str:
    """What wrote the folder: ``reproduce``, a command name, or ``generic``.

    Raises
    ------
    ValueError
        Not a folder, or a folder without ``stages.json``, ``run.json`` or ``study.json``.
    """
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise ValueError(f"run_dir {run_dir} is not a folder")
    info = _info(run_dir)
    if (run_dir / "stages.json").is_file() and (info is None or info.get("command") == "reproduce"):
        return "reproduce"
    if info is None:
        raise ValueError(
            f"{run_dir} is not a hexaload run folder: it holds none of stages.json, run.json, study.json "
            "(give the folder a hexaload command wrote, e.g. the --out of `hexaload reproduce`)"
        )
    command = str(info.get("command", "")).removeprefix("reproduce ").strip()
    if command in ("optimize", "direct") or ((run_dir / "front.csv").is_file() and (run_dir / "generations.csv").is_file()):
        return "optimize"
    if command in ("compare-schemes", "select", "compare-optimizers", "single-objective", "campaign analyze", "workspace", "fit"):
        return command
    return "generic"


def _header(run_dir: Path, info: dict[str, Any] | None, extra: str = "") -> str:
    facts = [f"Run folder <code>{html.escape(str(run_dir))}</code>"]
    if info:
        if info.get("command"):
            facts.append(f"command <code>hexaload {html.escape(str(info['command']))}</code>")
        if info.get("seed") is not None:
            facts.append(f"seed {html.escape(str(info['seed']))}")
        v = (info.get("versions") or {}).get("hexaload")
        if v:
            facts.append(f"hexaload {html.escape(str(v))}")
        when = info.get("created") or info.get("time")
        if when:
            facts.append(f"written {html.escape(str(when))}")
    text = "<p>" + " · ".join(facts) + "</p>"
    text += ("<p>Tables are the run folder's Markdown tables; figures are interactive (drag to rotate or zoom, hover "
             "for values, click legend entries to hide traces). The static PNG figures stay in the folder.</p>")
    return text + extra


def _reproduce_fronts(run_dir: Path, _folder: Path) -> list[FigureBlock]:
    """The fronts of ``06_optimisation``, the selections of ``08_selection`` and the baseline marked."""
    fronts = run_fronts(run_dir)
    sel = sorted((run_dir / "08_selection").glob("*/selected.json"), key=lambda p: (p.parent.name != "paper_rule", p.parent.name))
    markers, baseline, scheme = _selected_markers(sel)
    baseline = (baseline or _baseline_from_indices(run_dir / "01_indices" / "indices.json")
                or _baseline_computed(fronts[0].get("rig")))
    return _front_figures(fronts, [*markers, baseline], scheme or "gsi")


#: Stage → (what, figures of ``(run_dir, stage folder)``).
_STAGE_FIGURES: dict[str, tuple[str, Callable[[Path, Path], list[FigureBlock]]]] = {
    "workspace": ("workspace figures", lambda run, folder: _workspace_figures(folder)),
    "fit": ("residual figure", lambda run, folder: _fit_figures(folder)),
    "sensitivity": ("sensitivity figure", lambda run, folder: _sensitivity_figures(folder)),
    "optimize": ("front figures", _reproduce_fronts),
    "campaign": ("campaign figure", lambda run, folder: _campaign_figures(folder / "analysis")),
    "optimisers": ("indicator figure", lambda run, folder: _indicator_figures(folder)),
    "single_objective": ("convergence figure", lambda run, folder: _convergence_figures(folder)),
}


def _reproduce_sections(run_dir: Path) -> list[Section]:
    status = _json(run_dir / "stages.json").get("stages", {})
    sections = []
    for name in STAGE_FOLDERS:  # the stages of reproduce.STAGES, in their order
        folder_name, default_title = STAGE_FOLDERS[name]
        folder = run_dir / folder_name
        summary = run_dir / f"{name}.summary.md"
        done = bool(status.get(name, {}).get("done"))
        if not summary.is_file():
            why = "stage not run" if not done else "its summary file is missing"
            sections.append(Section(name, default_title, missing=f"Missing: stage `{name}` ({folder_name}/): {why}."))
            continue
        title, body = _strip_heading(summary.read_text(encoding="utf-8"))
        secs = status.get(name, {}).get("seconds")
        notes: list[str] = []
        if secs is not None:
            notes.append(f"stage <code>{html.escape(name)}</code>: {float(secs):.1f} s; files in <code>{html.escape(folder_name)}/</code>")
        figures: list[FigureBlock] = []
        if name in _STAGE_FIGURES:
            what, fn = _STAGE_FIGURES[name]
            figures = _guard(notes, what, fn, run_dir, folder)
        sections.append(Section(name, title or default_title, body=markdown_html(body), figures=tuple(figures), notes=tuple(notes)))
    return sections


def _folder_sections(run_dir: Path, kind: str, info: dict[str, Any]) -> list[Section]:
    notes: list[str] = []
    md = sorted(p for p in run_dir.glob("*.md"))
    body = "".join(markdown_html(p.read_text(encoding="utf-8")) for p in md)
    figures: list[FigureBlock] = []
    if kind == "optimize":
        def figs():
            fronts = run_fronts(run_dir)
            return _front_figures(fronts, [_baseline_computed(fronts[0].get("rig"))], fronts[0]["scheme"])
        figures = _guard(notes, "front figures", figs)
        gen = run_dir / "generations.csv"
        if not md and gen.is_file():
            body = f"<p>{len(_rows(gen))} generations (<code>generations.csv</code>).</p>"
    elif kind == "compare-schemes":
        def figs():
            runs = [Path(r) for r in (info.get("config") or {}).get("runs", [])]
            fronts = [_front_of(r) for r in runs]
            if not fronts:
                raise ValueError("run.json lists no runs")
            return _front_figures(fronts, [_baseline_computed(fronts[0].get("rig"))], "gsi")
        figures = _guard(notes, "front figures (from the runs recorded in run.json)", figs)
    elif kind == "select":
        figures = _guard(notes, "front figures", lambda: _selection_front_figures(run_dir))
    elif kind == "compare-optimizers":
        figures = _guard(notes, "indicator figure", lambda: _indicator_figures(run_dir))
    elif kind == "single-objective":
        figures = _guard(notes, "convergence figure", lambda: _convergence_figures(run_dir))
    elif kind == "campaign analyze":
        figures = _guard(notes, "campaign figure", lambda: _campaign_figures(run_dir))
    elif kind == "workspace":
        figures = _guard(notes, "workspace figures", lambda: _workspace_figures(run_dir))
    elif kind == "fit":
        figures = _guard(notes, "residual figure", lambda: _fit_figures(run_dir))
        if (run_dir / "importance.csv").is_file():
            figures += _guard(notes, "sensitivity figure", lambda: _sensitivity_figures(run_dir))
    if not body and not figures:
        body = "<p>This folder has no Markdown report.</p>"
    return [Section(kind, f"hexaload {kind}", body=body, figures=tuple(figures), notes=tuple(notes))]


def html_report(run_dir: str | Path) -> HtmlReport:
    """Read a finished (or partly finished) run folder into an :class:`HtmlReport`.

    Parameters
    ----------
    run_dir : path
        A folder written by ``hexaload reproduce`` or one of the commands listed in the
        module docstring.

    Raises
    ------
    ValueError
        ``run_dir`` is not a hexaload run folder.
    """
    run_dir = Path(run_dir)
    kind = run_kind(run_dir)
    info = _info(run_dir)
    if kind == "reproduce":
        sections = _reproduce_sections(run_dir)
        done = sum(1 for s in sections if not s.missing)
        extra = f"<p>{done} of {len(sections)} stages present.</p>"
        title = "hexaload reproduce — report"
    else:
        sections = _folder_sections(run_dir, kind, info or {})
        extra, title = "", f"hexaload {kind} — report"
    return HtmlReport(run_dir=run_dir, kind=kind, title=title, header=_header(run_dir, info, extra), sections=tuple(sections))


def write_html_report(run_dir: str | Path, *, out: str | Path | None = None) -> Path:
    """Write ``report.html`` of a run folder (atomically) and return its path.

    Parameters
    ----------
    run_dir : path
    out : path, optional
        Where to write; default ``run_dir/report.html``.
    """
    return html_report(run_dir).write(out)
