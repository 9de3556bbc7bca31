"""``report.html`` of ``hexaload reproduce --quick`` opened in a real browser (Debian chromium via
playwright) from ``file://``, every other request aborted; and ``hexaload report`` on folders
that are incomplete or not run folders at all."""

from __future__ import annotations

import csv
import json
import shutil

import numpy as np
import pytest

from tests.conftest import PageWatch, chromium_context, run_cli

EXPECTED_FIGURES = (
    "workspace-boundary", "workspace-3d", "workspace-lli", "workspace-lsi", "surrogate-residuals", "sensitivity-bars",
    "fronts-3d", "fronts-2d", "fronts-parcoords", "fronts-brushed-3d", "campaign-errors", "table3-indicators",
    "single-objective-convergence",
)
SCHEMES = ("unweighted", "gsi", "wsi", "gli")
GENES = ("rod_length", "theta_platform", "theta_base", "radius_ratio", "stroke")
INDICES = ("wsi_deg", "gsi_kn_per_um", "gli")


def _front_rows(study, scheme):
    with open(study / "06_optimisation" / scheme / "front.csv", encoding="utf-8", newline="") as fh:
        return list(csv.DictReader(fh))


@pytest.fixture(scope="module")
def report_page(quick_study, tmp_path_factory):
    """The quick study's report.html open in one browser for the module (page, watch, shots folder)."""
    sync_api = pytest.importorskip("playwright.sync_api")
    shots = tmp_path_factory.mktemp("report-shots")
    with sync_api.sync_playwright() as pw:
        ctx = chromium_context(pw, tmp_path_factory.mktemp("chromium-profile"))
        try:
            page = ctx.new_page()
            watch = PageWatch(page, "file://")
            page.goto((quick_study / "report.html").as_uri())
            page.wait_for_function("document.body.dataset.hxReady === '1'", timeout=120_000)
            page.screenshot(path=str(shots / "report.png"))  # the top of the page; figures shot one by one below
            yield page, watch, shots
        finally:
            ctx.close()


def test_reproduce_writes_one_self_contained_report_html(quick_study):
    path = quick_study / "report.html"
    text = path.read_text(encoding="utf-8")
    assert path.stat().st_size < 15e6
    # plotly.js inlined exactly once, no script or stylesheet loaded from anywhere
    from plotly.offline import get_plotlyjs

    assert text.count(get_plotlyjs()[:200]) == 1
    assert "<script src" not in text and "<link " not in text
    # every Markdown table of the study is rendered (Table 1 … Table 4, the indicators)
    for heading in ("MSE (10-fold CV)", "Unweighted NSGA-II", "paper improvement", "WSI top 50 (deg)"):
        assert heading in text
    assert "<table>" in text


def test_report_opens_offline_without_errors(report_page):
    page, watch, _ = report_page
    assert watch.external == [], f"requests outside file:// were attempted: {watch.external}"
    assert watch.errors == []
    assert page.title() == "hexaload reproduce — report"


def test_report_holds_every_expected_plot(report_page):
    page, _, shots = report_page
    names = page.eval_on_selector_all("div.hx-plot", "els => els.map(e => e.dataset.hxFigure)")
    assert set(EXPECTED_FIGURES) <= set(names)
    drawn = page.evaluate("""() => Array.from(document.querySelectorAll('div.hx-plot')).map(
        d => [d.dataset.hxFigure, !!(d._fullLayout && d.data && d.data.length)])""")
    assert all(ok for _, ok in drawn), drawn
    missing = page.eval_on_selector_all("[data-hx-missing]", "els => els.length")
    assert missing == 0
    for name in ("fronts-3d", "fronts-parcoords", "workspace-boundary", "campaign-errors"):
        page.locator(f"#fig-{name}").screenshot(path=str(shots / f"{name}.png"))


def test_each_front_plot_holds_every_row_of_its_front_csv(report_page, quick_study):
    page, _, _ = report_page
    counts = {s: len(_front_rows(quick_study, s)) for s in SCHEMES}
    traces = page.evaluate("""() => {
        const out = {};
        for (const name of ['fronts-3d', 'fronts-2d', 'fronts-brushed-3d']) {
            out[name] = document.getElementById('fig-' + name)._fullData
                .filter(t => t.meta && t.meta.role === 'front').map(t => [t.meta.label, t._length]);
        }
        const pc = document.getElementById('fig-fronts-parcoords').data[0];
        out.parcoords = pc.dimensions.map(d => d.values.length);
        return out;
    }""")
    labels = {"unweighted": "Unweighted", "gsi": "GSI-based", "wsi": "WSI-based", "gli": "GLI-based"}
    assert [(lab, n) for lab, n in traces["fronts-3d"]] == [(labels[s], counts[s]) for s in SCHEMES]
    # three 2-D panels, each with every front
    assert traces["fronts-2d"] == [[labels[s], counts[s]] for s in SCHEMES] * 3
    assert traces["fronts-brushed-3d"] == [["GSI-based", counts["gsi"]]]
    assert traces["parcoords"] == [counts["gsi"]] * 8


def _count_inside(rows, ranges):
    """Designs of a front.csv inside every (column, lo, hi) range: the count computed in Python."""
    ok = np.ones(len(rows), bool)
    for col, lo, hi in ranges:
        v = np.array([float(r[col]) for r in rows])
        ok &= (v >= lo) & (v <= hi)
    return int(ok.sum())


def _between(values, q):
    """A cut between two neighbouring sorted values near quantile q (no value on the edge)."""
    v = np.unique(values)
    i = int(np.clip(round(q * (len(v) - 1)), 0, len(v) - 2))
    return float(0.5 * (v[i] + v[i + 1]))


def test_brushing_the_parallel_coordinates_counts_the_designs_python_counts(report_page, quick_study):
    page, _, shots = report_page
    rows = _front_rows(quick_study, "gsi")
    n = len(rows)
    assert page.inner_text("#count-fronts-parcoords") == f"{n} of {n} selected"
    columns = [*GENES, *INDICES]
    gsi = [float(r["gsi_kn_per_um"]) for r in rows]
    lo, hi = _between(gsi, 0.3), _between(gsi, 0.8)
    steps = [[("gsi_kn_per_um", lo, hi)]]
    stroke = [float(r["stroke"]) for r in rows]
    steps.append(steps[0] + [("stroke", _between(stroke, 0.2), _between(stroke, 1.0))])
    for ranges in steps:
        page.evaluate("""(ranges) => {
            const gd = document.getElementById('fig-fronts-parcoords');
            const upd = {};
            for (const [j, lo, hi] of ranges) upd['dimensions[' + j + '].constraintrange'] = [[lo, hi]];
            return Plotly.restyle(gd, upd);
        }""", [[columns.index(c), a, b] for c, a, b in ranges])
        k = _count_inside(rows, ranges)
        assert 0 < k < n
        page.wait_for_function("([k, n]) => document.getElementById('count-fronts-parcoords').textContent === k + ' of ' + n + ' selected'",
                               arg=[k, n], timeout=10_000)
        # the same designs are highlighted in the linked 3-D front
        coloured = page.evaluate("""() => {
            const t = document.getElementById('fig-fronts-brushed-3d').data[0];
            return t.marker.color.filter(c => c !== '#c8c8c8').length;
        }""")
        assert coloured == k
    page.locator("#fig-fronts-parcoords").screenshot(path=str(shots / "parcoords-brushed.png"))


def test_report_command_rebuilds_and_shows_a_missing_stage(quick_study, tmp_path):
    study = tmp_path / "study"
    shutil.copytree(quick_study, study, ignore=shutil.ignore_patterns("history", "checkpoint", "report.html"))
    shutil.rmtree(study / "11_campaign")
    (study / "campaign.summary.md").unlink()
    proc = run_cli("report", study, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert "missing: campaign" in proc.stdout
    text = (study / "report.html").read_text(encoding="utf-8")
    assert 'data-hx-missing="campaign"' in text
    assert 'data-hx-figure="campaign-errors"' not in text
    assert 'data-hx-figure="fronts-3d"' in text


def test_report_command_refuses_a_folder_that_is_not_a_run_folder(tmp_path):
    (tmp_path / "notes.md").write_text("# not a run\n", encoding="utf-8")
    proc = run_cli("report", tmp_path, cwd=tmp_path)
    assert proc.returncode == 2
    assert "is not a hexaload run folder" in proc.stderr and "stages.json, run.json, study.json" in proc.stderr
    assert "Traceback" not in proc.stderr
    assert not (tmp_path / "report.html").exists()
    proc = run_cli("report", tmp_path / "nowhere", cwd=tmp_path)
    assert proc.returncode == 2 and "is not a folder" in proc.stderr


def test_report_of_a_selection_folder_marks_the_selected_design(quick_study):
    from hexaload.studies.report import html_report

    rep = html_report(quick_study / "08_selection" / "paper_rule")
    assert rep.kind == "select"
    assert {"fronts-3d", "fronts-2d", "fronts-parcoords"} <= set(rep.figure_names())
    spec = next(f.spec for s in rep.sections for f in s.figures if f.name == "fronts-3d")
    sel = json.loads((quick_study / "08_selection" / "paper_rule" / "selected.json").read_text(encoding="utf-8"))
    marker = next(t for t in spec["data"] if t["meta"]["role"] == "marker" and t["meta"]["label"].startswith("selected"))
    assert _decoded(marker["customdata"])[0, :5].tolist() == [sel["selected"]["design"][g] for g in GENES]


def _decoded(value):
    """A plotly typed array (``{"dtype", "bdata", "shape"}``) or a nested list as a numpy array."""
    import base64

    if isinstance(value, dict) and "bdata" in value:
        arr = np.frombuffer(base64.b64decode(value["bdata"]), dtype=np.dtype(value["dtype"]))
        shape = value.get("shape")
        return arr.reshape([int(x) for x in str(shape).split(",")]) if shape else arr
    return np.asarray(value)
