"""The self-contained HTML page of a report: Markdown rendered, plotly figures, one script.

A page is a title, a header, and sections of HTML with figures. :func:`page_html` inlines
plotly.js exactly once, stores each figure as a JSON block (``<script type="application/json">``)
without its template (the template is stored once and applied by the page's loader), and adds
the page script: it draws every figure, then links each parallel-coordinates plot to a 3-D
front (brushing an axis counts the designs inside every constraint range, shows "k of N
selected" and greys the others in the linked plot). When all figures are drawn the page sets
``document.body.dataset.hxReady = "1"``.

Markdown is rendered with markdown-it-py (CommonMark with GitHub tables), which hexaload already
depends on through rich: a maintained, spec-compliant parser with no extra dependency. Images of
the Markdown (the PNG figures of a run folder) become links to the files, so the page loads
nothing but itself.
"""

from __future__ import annotations

import html
import json
import re
from dataclasses import dataclass, field
from typing import Any

__all__ = ["FigureBlock", "Section", "figure_spec", "markdown_html", "page_html"]


@dataclass(frozen=True)
class FigureBlock:
    """One interactive figure of a section.

    Attributes
    ----------
    name : str
        Stable id of the figure in the page (``data-hx-figure`` and the element id ``fig-<name>``).
    title : str
        Caption above the figure.
    spec : dict
        The plotly figure as ``{"data": [...], "layout": {...}}`` (see :func:`figure_spec`).
    height : int
        Height of the plot, px.
    note : str
        HTML below the figure (e.g. the brush counter); may be empty.
    brush : dict, optional
        For a parallel-coordinates figure: ``{"target": <name of a 3-D front figure>,
        "trace": <trace index>, "colour": <highlight colour>}``.
    """

    name: str
    title: str
    spec: dict[str, Any]
    height: int = 520
    note: str = ""
    brush: dict[str, Any] | None = None


@dataclass(frozen=True)
class Section:
    """A section of the page: an anchor, a heading, HTML, figures, or a missing-stage notice."""

    key: str
    title: str
    body: str = ""
    figures: tuple[FigureBlock, ...] = ()
    missing: str | None = None
    notes: tuple[str, ...] = field(default_factory=tuple)


def figure_spec(fig) -> dict[str, Any]:
    """A plotly figure as a JSON-ready ``{"data", "layout"}`` dict without its template.

    Numpy arrays are kept as plotly's typed-array encoding (base64), which plotly.js decodes.
    """
    import plotly.io as pio

    doc = json.loads(pio.to_json(fig, validate=False))
    doc.get("layout", {}).pop("template", None)
    return {"data": doc.get("data", []), "layout": doc.get("layout", {})}


def _md():
    from markdown_it import MarkdownIt

    md = MarkdownIt("commonmark", {"html": False, "linkify": False, "typographer": False}).enable("table")

    def image(renderer, tokens, idx, options, env):
        tok = tokens[idx]
        src = tok.attrGet("src") or ""
        alt = "".join(t.content for t in (tok.children or [])) or tok.content or src
        return (f'<a class="hx-png" href="{html.escape(src, quote=True)}">{html.escape(alt)} '
                f'(static PNG: <code>{html.escape(src)}</code>)</a>')

    md.add_render_rule("image", image)
    return md


_MD = None


def markdown_html(text: str) -> str:
    """Markdown (CommonMark + tables) to HTML; raw HTML in the source is escaped, images are links."""
    global _MD
    if _MD is None:
        _MD = _md()
    return _MD.render(text)


def _json_script(obj: Any) -> str:
    """JSON safe inside a ``<script>`` element (no ``</`` sequence)."""
    return json.dumps(obj, separators=(",", ":"), allow_nan=False).replace("</", "<\\/")


def _slug(text: str) -> str:
    return re.sub(r"[^a-z0-9]+", "-", text.lower()).strip("-") or "section"


_CSS = """
:root { --fg:#1d2330; --muted:#5b6473; --line:#d8dde6; --accent:#d62728; --bg:#ffffff; --panel:#f6f8fb; }
* { box-sizing: border-box; }
body { margin:0; font: 15px/1.5 system-ui, -apple-system, "Segoe UI", Roboto, Helvetica, Arial, sans-serif; color:var(--fg); background:var(--bg); }
header.hx-top { padding: 18px 28px 10px 28px; border-bottom: 1px solid var(--line); background: var(--panel); }
header.hx-top h1 { margin: 0 0 4px 0; font-size: 24px; }
header.hx-top p { margin: 2px 0; color: var(--muted); }
.hx-wrap { display:flex; align-items:flex-start; }
nav.hx-nav { position: sticky; top: 0; flex: 0 0 250px; max-height: 100vh; overflow-y:auto; padding: 14px 12px 14px 20px; border-right: 1px solid var(--line); font-size: 13.5px; }
nav.hx-nav a { display:block; padding: 3px 0; color: var(--fg); text-decoration:none; }
nav.hx-nav a:hover { color: var(--accent); }
nav.hx-nav a.hx-missing-link { color: #9aa1ad; }
main { flex: 1 1 auto; min-width: 0; padding: 8px 28px 60px 28px; }
section.hx-section { border-bottom: 1px solid var(--line); padding: 8px 0 18px 0; }
section.hx-section > h2 { font-size: 21px; margin: 18px 0 8px 0; }
h3 { font-size: 17px; } h4, h5, h6 { font-size: 15px; }
table { border-collapse: collapse; margin: 10px 0 14px 0; font-size: 13.5px; display:block; overflow-x:auto; max-width:100%; }
th, td { border: 1px solid var(--line); padding: 4px 8px; text-align: right; white-space: nowrap; }
th { background: var(--panel); text-align: center; }
td:first-child, th:first-child { text-align: left; }
tr:nth-child(even) td { background: #fbfcfe; }
code { background: var(--panel); padding: 0 3px; border-radius: 3px; font-size: 90%; }
.hx-missing { background: #fff6e5; border: 1px solid #f0c36d; padding: 8px 12px; border-radius: 6px; }
.hx-note { color: var(--muted); font-size: 13.5px; }
figure.hx-figure { margin: 14px 0 20px 0; }
figure.hx-figure figcaption { font-weight: 600; margin-bottom: 4px; }
.hx-plot { width: 100%; border: 1px solid var(--line); border-radius: 6px; }
.hx-brush-count { display:inline-block; margin: 6px 0; padding: 3px 10px; border-radius: 12px; background: #fde8e8; color: #8a1c1c; font-weight: 600; }
.hx-pair { display:grid; grid-template-columns: 1fr 1fr; gap: 14px; }
@media (max-width: 1100px) { .hx-pair { grid-template-columns: 1fr; } nav.hx-nav { display:none; } }
a.hx-png { font-size: 13px; color: var(--muted); }
"""

_SCRIPT = r"""
(function () {
  "use strict";
  var TEMPLATE = JSON.parse(document.getElementById("hx-template").textContent);
  var CONFIG = {responsive: true, displaylogo: false, showLink: false, showSendToCloud: false, showEditInChartStudio: false};
  function ranges(cr) {
    if (!cr || !cr.length) return null;
    return (typeof cr[0] === "number") ? [cr] : cr;
  }
  // Designs inside every constraint range of a parcoords trace: boolean array.
  function brushed(trace) {
    var dims = trace.dimensions, n = dims.length ? dims[0].values.length : 0;
    var sel = new Array(n).fill(true);
    dims.forEach(function (d) {
      var r = ranges(d.constraintrange);
      if (!r) return;
      for (var i = 0; i < n; i++) {
        if (!sel[i]) continue;
        var v = d.values[i], ok = false;
        for (var j = 0; j < r.length; j++) { if (v >= r[j][0] && v <= r[j][1]) { ok = true; break; } }
        sel[i] = ok;
      }
    });
    return sel;
  }
  function linkBrush(pc, brush) {
    var target = document.getElementById("fig-" + brush.target);
    var counter = document.getElementById("count-" + pc.dataset.hxFigure);
    function update() {
      var sel = brushed(pc.data[0]);
      var k = sel.filter(Boolean).length, n = sel.length;
      counter.textContent = k + " of " + n + " selected";
      counter.dataset.k = String(k); counter.dataset.n = String(n);
      if (target && target.data) {
        Plotly.restyle(target, {"marker.color": [sel.map(function (s) { return s ? brush.colour : "#c8c8c8"; })],
                                "marker.size": [sel.map(function (s) { return s ? 5 : 2.5; })]}, [brush.trace]);
      }
    }
    pc.on("plotly_restyle", update);
    update();
  }
  var blocks = Array.prototype.slice.call(document.querySelectorAll("div.hx-plot"));
  var links = [];
  var drawn = blocks.map(function (div) {
    var spec = JSON.parse(document.getElementById("spec-" + div.dataset.hxFigure).textContent);
    var layout = spec.layout || {};
    layout.template = TEMPLATE;
    if (div.dataset.hxBrush) links.push([div, JSON.parse(div.dataset.hxBrush)]);
    return Plotly.newPlot(div, spec.data, layout, CONFIG);
  });
  Promise.all(drawn).then(function () {
    links.forEach(function (l) { linkBrush(l[0], l[1]); });
    document.body.dataset.hxReady = "1";
  });
})();
"""


def _figure_html(fig: FigureBlock) -> tuple[str, str]:
    """(the figure's HTML, its JSON block)."""
    name = html.escape(fig.name, quote=True)
    brush = f" data-hx-brush='{html.escape(json.dumps(fig.brush), quote=True)}'" if fig.brush else ""
    note = fig.note
    if fig.brush:
        n = len(fig.spec["data"][0]["dimensions"][0]["values"]) if fig.spec.get("data") else 0
        note = (f'<span class="hx-brush-count" id="count-{name}" data-k="{n}" data-n="{n}">{n} of {n} selected</span> '
                '<span class="hx-note">drag along an axis to brush it; the designs inside every brushed range stay '
                'coloured in the linked 3-D front</span>' + (f"<div>{note}</div>" if note else ""))
    body = (f'<figure class="hx-figure"><figcaption>{html.escape(fig.title)}</figcaption>'
            f'<div class="hx-plot" id="fig-{name}" data-hx-figure="{name}"{brush} style="height:{int(fig.height)}px"></div>'
            + (f'<div class="hx-note">{note}</div>' if note else "") + "</figure>")
    block = f'<script type="application/json" id="spec-{name}">{_json_script(fig.spec)}</script>'
    return body, block


def page_html(title: str, header: str, sections: list[Section]) -> str:
    """The whole page as one string (UTF-8), plotly.js inlined once.

    Parameters
    ----------
    title : str
    header : str
        HTML under the title (run facts).
    sections : list of Section
    """
    import plotly.io as pio
    from plotly.offline import get_plotlyjs

    nav, parts, blocks = [], [], []
    for s in sections:
        anchor = "sec-" + _slug(s.key)
        cls = ' class="hx-missing-link"' if s.missing else ""
        nav.append(f'<a href="#{anchor}"{cls}>{html.escape(s.title)}{" (missing)" if s.missing else ""}</a>')
        inner = [f'<h2>{html.escape(s.title)}</h2>']
        if s.missing:
            inner.append(f'<p class="hx-missing" data-hx-missing="{html.escape(s.key, quote=True)}">{html.escape(s.missing)}</p>')
        inner.append(s.body)
        for f in s.figures:
            body, block = _figure_html(f)
            inner.append(body)
            blocks.append(block)
        inner.extend(f'<p class="hx-note">{n}</p>' for n in s.notes)
        parts.append(f'<section class="hx-section" id="{anchor}" data-hx-section="{html.escape(s.key, quote=True)}">'
                     + "\n".join(inner) + "</section>")
    template = pio.templates["plotly_white"].to_plotly_json()
    return (
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
        "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n"
        f"<title>{html.escape(title)}</title>\n<style>{_CSS}</style>\n"
        f"<script type=\"text/javascript\">{get_plotlyjs()}</script>\n</head>\n<body>\n"
        f"<header class=\"hx-top\"><h1>{html.escape(title)}</h1>{header}</header>\n"
        f"<div class=\"hx-wrap\"><nav class=\"hx-nav\">{''.join(nav)}</nav>\n<main>\n" + "\n".join(parts) + "\n</main></div>\n"
        f"<script type=\"application/json\" id=\"hx-template\">{_json_script(template)}</script>\n"
        + "\n".join(blocks)
        + f"\n<script type=\"text/javascript\">{_SCRIPT}</script>\n</body>\n</html>\n"
    )
