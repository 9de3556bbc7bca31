"""The documentation site (``mkdocs.yml``): built with ``mkdocs build --strict`` (any warning
fails), its command reference equal to the README's table, its API pages listing every public
name of the package faces, nothing loaded from outside the machine, and the built site opened
in headless Chromium (Debian's chromium via playwright, as ``tests/test_report_html.py``) from
``file://`` and from a server on 127.0.0.1: pages render without console errors, every
request outside the site is aborted and recorded, and the search box finds ``compute_indices``.
The tutorial notebook (``examples/tutorial.ipynb``) is a page of the site, rendered as stored
(``tests/test_notebook.py`` runs it).
"""

from __future__ import annotations

import functools
import html
import importlib
import os
import pkgutil
import re
import subprocess
import sys
import threading
from html.parser import HTMLParser
from http.server import SimpleHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path
from urllib.parse import urlsplit

import pytest

from tests.conftest import PageWatch, chromium_context

REPO = Path(__file__).resolve().parents[1]
FACES = (
    "hexaload.model",
    "hexaload.surrogate",
    "hexaload.optimisation",
    "hexaload.execution",
    "hexaload.campaign",
    "hexaload.studies",
    "hexaload.export",
)
BUILD_TIMEOUT_S = 300


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    """The site built strictly into a temporary folder (nothing is written into the repository)."""
    out = tmp_path_factory.mktemp("site")
    env = {**os.environ, "NO_MKDOCS_2_WARNING": "1", "PYTHONDONTWRITEBYTECODE": "1"}
    proc = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "--config-file", str(REPO / "mkdocs.yml"),
         "--site-dir", str(out)],
        cwd=REPO, env=env, capture_output=True, text=True, timeout=BUILD_TIMEOUT_S,
    )
    assert proc.returncode == 0, f"mkdocs build --strict failed:\n{proc.stdout}\n{proc.stderr}"
    return out, proc.stderr


def test_site_builds_strictly_with_every_page(site):
    out, log = site
    assert "WARNING" not in log
    for page in ("index.html", "cli.html", "real-rig.html", "model.html", "design-study.html", "campaign.html",
                 "scaling.html", "architecture.html", "testing.html", "tutorial.html", "search/search_index.js",
                 *(f"api/{face.split('.')[1]}.html" for face in FACES)):
        assert (out / page).is_file(), page
    # every Markdown page of docs/ is a page of the site
    for md in (REPO / "docs").glob("*.md"):
        assert (out / md.with_suffix(".html").name).is_file(), md.name


def test_tutorial_page_is_the_notebook_as_stored(site):
    """Every cell of examples/tutorial.ipynb on the page, in order, not run (no outputs), without
    nbconvert's scripts from a CDN; the notebook itself is not copied into the site."""
    import nbformat

    out, _ = site
    page = (out / "tutorial.html").read_text(encoding="utf-8")
    text = " ".join(html.unescape(re.sub(r"<[^>]+>", "", page)).split())
    nb = nbformat.read(REPO / "examples" / "tutorial.ipynb", as_version=4)
    where = 0
    for cell in nb.cells:
        # the first line of each cell, in the order of the cells (Markdown: its text, without the
        # heading's #s, the code's backticks and the emphasis)
        first = " ".join(re.sub(r"[`*]", "", cell.source.splitlines()[0].lstrip("# ")).split())
        found = text.find(first, where)
        assert found >= 0, first
        where = found
    # the code cells' classes (nbconvert nests each in a div of the same class without an id)
    code_cells = re.findall(r'<div class="jp-Cell jp-CodeCell([^"]*)" id=', page)
    assert len(code_cells) == sum(c.cell_type == "code" for c in nb.cells)
    assert all("jp-mod-noOutputs" in classes for classes in code_cells)
    assert "cdnjs" not in page and "mathjax" not in page.lower()
    assert not list(out.rglob("*.ipynb"))
    index = (out / "index.html").read_text(encoding="utf-8")
    assert re.search(r'<a [^>]*href="tutorial.html"[^>]*>\s*(<span[^>]*>)?\s*Tutorial', index)  # the nav
    assert '<td><a href="tutorial.html">Tutorial</a>' in index  # index.md's link to tutorial.ipynb


class _Tables(HTMLParser):
    """The cells' text of every table of an HTML page: [table][row][cell]."""

    def __init__(self):
        super().__init__()
        self.tables, self._cell = [], None

    def handle_starttag(self, tag, attrs):
        if tag == "table":
            self.tables.append([])
        elif tag == "tr" and self.tables:
            self.tables[-1].append([])
        elif tag in ("td", "th"):
            self._cell = []

    def handle_endtag(self, tag):
        if tag in ("td", "th") and self._cell is not None:
            self.tables[-1][-1].append(" ".join("".join(self._cell).split()))
            self._cell = None

    def handle_data(self, data):
        if self._cell is not None:
            self._cell.append(data)


def _readme_table(heading):
    """The first Markdown table of the README's section ``## heading``: rows of cell texts, the
    Markdown of a cell reduced to its text (backticks and the escaped ``|`` removed)."""
    text = (REPO / "README.md").read_text(encoding="utf-8")
    section = text.split(f"\n## {heading}\n", 1)[1].split("\n## ", 1)[0]
    lines = [ln for ln in section.splitlines() if ln.startswith("|")]
    rows = []
    for ln in lines:
        cells = [c.strip() for c in re.split(r"(?<!\\)\|", ln.strip()[1:-1])]
        if all(re.fullmatch(r":?-+:?", c) for c in cells):
            continue
        rows.append([" ".join(c.replace("`", "").replace("\\|", "|").split()) for c in cells])
    return rows


@pytest.mark.parametrize(("heading", "table_index"), [("Commands", 0), ("Running on many cores or a cluster", 1)])
def test_cli_page_holds_the_readme_tables_cell_for_cell(site, heading, table_index):
    out, _ = site
    parser = _Tables()
    parser.feed((out / "cli.html").read_text(encoding="utf-8"))
    expected = _readme_table(heading)
    assert len(expected) > 3
    assert parser.tables[table_index] == expected


def _public_names(face):
    """The names a face exports: its ``__all__``, or (``hexaload.campaign``) its modules'."""
    module = importlib.import_module(face)
    if hasattr(module, "__all__"):
        return list(module.__all__)
    names = []
    for info in pkgutil.iter_modules(module.__path__):
        if not info.name.startswith("_"):
            names += importlib.import_module(f"{face}.{info.name}").__all__
    return names


@pytest.mark.parametrize("face", FACES)
def test_api_page_documents_every_public_name_of_its_face(site, face):
    out, _ = site
    page = (out / "api" / f"{face.split('.')[1]}.html").read_text(encoding="utf-8")
    anchors = set(re.findall(r'id="(hexaload\.[\w.]+)"', page))
    links = set(re.findall(r'href="[^"#]*#(hexaload\.[\w.]+)"', page))
    names = _public_names(face)
    assert len(names) >= 10
    # each name has its own entry on the page (an anchor hexaload.<module>.<name>) or, when
    # another API page documents it, a link to that entry
    missing = [n for n in names if not any(a.endswith(f".{n}") for a in anchors | links)]
    assert missing == []


def test_compute_indices_is_documented_with_its_parameters(site):
    out, _ = site
    page = (out / "api" / "model.html").read_text(encoding="utf-8")
    start = page.index('id="hexaload.model.indices.compute_indices"')
    entry = html.unescape(re.sub(r"<[^>]+>", " ", page[start:page.index('id="hexaload.model.indices.workspace_boundary"')]))
    for word in ("designs", "rig", "settings", "rig_arrays", "Returns", "Indices"):
        assert word in entry, word


def test_api_pages_render_the_rest_markup_of_the_docstrings(site):
    """Roles become links (or code), reST tables and definition lists become <dl>, ``text::``
    loses its second colon (docs/hooks/griffe_sphinx_roles.py)."""
    out, _ = site
    pages = {p.stem: p.read_text(encoding="utf-8") for p in (out / "api").glob("*.html")}
    for name, page in pages.items():
        body = html.unescape(re.sub(r"<[^>]+>", "", page[page.index("<article"):page.index("</article>")]))
        assert re.search(r":(func|class|mod|data|meth|attr|exc):`", body) is None, name
    optimisation = pages["optimisation"]
    # the face's docstring (":class:`MechanismProblem`") links the entry of the class
    assert re.search(r'<a [^>]*href="#hexaload\.optimisation\.problem\.MechanismProblem"', optimisation)
    assert optimisation.count("<dl>") >= 2  # "Problems (...)" / its definition; ga.py's table
    studies = pages["studies"]
    assert re.search(r"<dt><a [^>]*><code>fit</code></a></dt>", studies)  # the face's simple table
    assert "Run folder:</p>" in studies and "Run folder::" not in studies


_EXTERNAL_ATTR = re.compile(r"""<(?:script|link|img|iframe|source|video|audio|embed)\b[^>]*?\b(?:src|href)=["']?((?:https?:)?//[^"' >]+)""", re.I)
_EXTERNAL_CSS = re.compile(r"""(?:url\(\s*["']?|@import\s+["'])((?:https?:)?//[^"')]+)""", re.I)


def test_no_page_or_stylesheet_loads_anything_from_outside_the_machine(site):
    out, _ = site
    found = []
    for path in out.rglob("*.html"):
        found += [(path.name, url) for url in _EXTERNAL_ATTR.findall(path.read_text(encoding="utf-8"))]
    for path in out.rglob("*.css"):
        found += [(path.name, url) for url in _EXTERNAL_CSS.findall(path.read_text(encoding="utf-8"))]
    assert found == []
    # features whose scripts Material would fetch from a CDN at run time are not used
    index = (out / "index.html").read_text(encoding="utf-8")
    assert "iframe-worker-shim.js" in index  # the file:// search polyfill is the site's own copy
    assert all('class="mermaid"' not in p.read_text(encoding="utf-8") for p in out.rglob("*.html"))


# --- in the browser -------------------------------------------------------------------------------


class _Requests:
    """Every URL the browser context requested outside ``allowed`` (pages, frames, workers)."""

    def __init__(self, ctx, allowed):
        self.external = []
        ctx.on("request", lambda r: None if r.url.startswith(allowed) else self.external.append(r.url))


def _search(page, query):
    """Type ``query`` into the search box as a person does; the result links' hrefs."""
    page.click("input.md-search__input")
    page.keyboard.type(query, delay=20)
    page.wait_for_selector(".md-search-result__item", timeout=30_000)
    return page.eval_on_selector_all(".md-search-result__item a", "els => els.map(e => e.href)")


def _check_site(page, base, shots, allowed):
    watch = PageWatch(page, allowed)
    # the home page: the theme's stylesheet and script loaded, the navigation drawn
    page.goto(base + "index.html")
    page.wait_for_load_state("load")
    assert page.title().startswith("hexaload")
    assert page.inner_text("article h1").rstrip("¶").strip() == "hexaload"  # ¶: the heading's permalink
    assert page.evaluate("getComputedStyle(document.querySelector('.md-header')).position") == "sticky"
    assert page.evaluate("document.documentElement.classList.contains('js')")  # Material's script ran
    nav = page.inner_text("nav.md-nav--primary")
    for entry in ("Evaluate a design", "Design study", "A real rig", "Command line", "Developer guide"):
        assert entry in nav
    page.screenshot(path=str(shots / "home.png"))
    # an API page: the entry of compute_indices with its parameter table
    page.goto(base + "api/model.html#hexaload.model.indices.compute_indices")
    page.wait_for_load_state("load")
    heading = page.locator('[id="hexaload.model.indices.compute_indices"]')
    assert heading.is_visible()
    assert "compute_indices" in heading.inner_text()
    assert page.locator("table").count() >= 10
    page.screenshot(path=str(shots / "api-model.png"))
    # search, from the API page
    hrefs = _search(page, "compute_indices")
    targets = {(urlsplit(h).path.rpartition("/")[2], urlsplit(h).fragment) for h in hrefs}  # ?h=…: highlight
    assert ("model.html", "hexaload.model.indices.compute_indices") in targets, hrefs
    page.screenshot(path=str(shots / "search.png"))
    # the tutorial notebook's page: its headings and code drawn with the theme
    page.goto(base + "tutorial.html")
    page.wait_for_load_state("load")
    assert page.inner_text("article h1").rstrip("¶").strip().startswith("Tutorial")
    assert page.locator(".jp-CodeCell[id]").count() >= 8
    assert page.locator("article h2").count() >= 5
    page.screenshot(path=str(shots / "tutorial.png"))
    assert watch.external == []
    assert watch.errors == []


@pytest.fixture
def browser(tmp_path):
    sync_api = pytest.importorskip("playwright.sync_api")
    with sync_api.sync_playwright() as pw:
        ctx = chromium_context(pw, tmp_path / "chromium-profile")
        try:
            yield ctx
        finally:
            ctx.close()


def test_site_from_disk_renders_offline_and_search_finds_compute_indices(site, browser, tmp_path):
    out, _ = site
    requests = _Requests(browser, "file://")
    _check_site(browser.new_page(), out.as_uri() + "/", tmp_path, "file://")
    assert requests.external == []


@pytest.fixture
def served(site):
    """The built site served on 127.0.0.1 (a free port) for the test, stopped after it."""
    out, _ = site
    handler = functools.partial(_QuietHandler, directory=str(out))
    server = ThreadingHTTPServer(("127.0.0.1", 0), handler)
    thread = threading.Thread(target=server.serve_forever, kwargs={"poll_interval": 0.1}, daemon=True)
    thread.start()
    try:
        yield f"http://127.0.0.1:{server.server_address[1]}/"
    finally:
        server.shutdown()
        server.server_close()
        thread.join(timeout=10)


class _QuietHandler(SimpleHTTPRequestHandler):
    def log_message(self, format, *args):  # noqa: A002 - the base class's signature
        pass


def test_served_site_renders_offline_and_search_finds_compute_indices(served, browser, tmp_path):
    requests = _Requests(browser, served)
    _check_site(browser.new_page(), served, tmp_path, served)
    assert requests.external == []
