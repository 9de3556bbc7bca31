"""MkDocs hook of the documentation site (``mkdocs.yml``: ``hooks:``): pages made at build time.

Markers (HTML comments, each on a line of its own) are expanded before a page is rendered, so
neither the command reference nor the API pages can drift from their sources:

``<!-- hexaload:readme SECTION -->``
    The body of the README's section ``## SECTION`` (its command table, for ``docs/cli.md``);
    ``<!-- hexaload:readme-table SECTION -->`` only the first table of it;
    ``<!-- hexaload:readme-paragraph START -->`` the README's text from the line that starts
    with START to the end of its paragraph.
``<!-- hexaload:api PACKAGE -->``
    The API reference of a package face: its docstring, then every name of its ``__all__`` (for
    ``hexaload.campaign``, which has none, the ``__all__`` of each of its modules), documented
    where it is defined. The faces load many names lazily (module ``__getattr__``,
    :mod:`hexaload._lazy`), which griffe's static analysis cannot see through; the names are
    therefore read from the imported package and each is looked up in the module that defines
    it (griffe for the imports, the face's ``_LAZY`` table for the lazy ones). A name that
    cannot be placed fails the build.
``<!-- hexaload:api-module MODULE -->``
    One module of a package, with the names of its ``__all__`` (a module users import directly,
    such as ``hexaload.studies.design``).

The names are read from the imported packages (under ``mkdocs serve``, which keeps them
imported, a change of an ``__all__`` shows after a restart).

Notebooks outside ``docs/`` (:data:`NOTEBOOKS`: ``examples/tutorial.ipynb``) are added to the
site's files as they are, without a copy, before mkdocs-jupyter turns them into pages (it renders
them without running them, ``execute: false``); the scripts nbconvert puts into such a page that
would load MathJax or mermaid.js from a CDN are taken out (the notebooks use neither LaTeX nor
mermaid diagrams), so the site loads nothing from outside the machine.
"""

from __future__ import annotations

import importlib
import pkgutil
import re
from collections import defaultdict
from functools import lru_cache
from pathlib import Path

import griffe
from mkdocs.exceptions import PluginError
from mkdocs.plugins import event_priority
from mkdocs.structure.files import File

_MARKER = re.compile(
    r"^<!-- hexaload:(?P<kind>readme|readme-table|readme-paragraph|api|api-module) (?P<arg>[^>]+?) -->[ \t]*$", re.M
)

#: Packages whose pages are made; a marker naming another one fails the build.
API_PACKAGES = (
    "hexaload.model",
    "hexaload.surrogate",
    "hexaload.optimisation",
    "hexaload.execution",
    "hexaload.campaign",
    "hexaload.studies",
    "hexaload.export",
)
#: Modules outside the faces that users import directly (``<!-- hexaload:api-module ... -->``).
API_MODULES = ("hexaload.studies.study_file", "hexaload.studies.design")


#: Notebooks of the site, in the repository; each is a page named after its file (``tutorial.ipynb``).
NOTEBOOKS = ("examples/tutorial.ipynb",)
#: What nbconvert puts into a notebook's page that would load scripts from a CDN: the MathJax
#: loader, and the module that imports mermaid.js when the page has mermaid diagrams.
_CDN_SCRIPTS = (
    re.compile(r"<!-- Load mathjax -->.*?<!-- End of mathjax configuration -->", re.S),
    re.compile(r"<script type=\"module\">(?:(?!</script>).)*?\.jp-Mermaid(?:(?!</script>).)*</script>", re.S),
)


def _root(config) -> Path:
    return Path(config.config_file_path).resolve().parent


@event_priority(100)  # before mkdocs-jupyter's on_files, which makes pages of the notebooks
def on_files(files, config, **kwargs):
    root = _root(config)
    for path in NOTEBOOKS:
        source = root / path
        if not source.is_file():
            raise PluginError(f"the notebook {path} of the site (docs/hooks/hexaload_docs.py NOTEBOOKS) does not exist")
        # a file of the source folder itself (not File.generated: mkdocs-jupyter's wrapper finds the
        # source through src_dir)
        files.append(File(source.name, src_dir=str(source.parent), dest_dir=config.site_dir,
                          use_directory_urls=config.use_directory_urls))
    return files


def on_page_content(html, page, config, files, **kwargs):
    """A notebook's page without nbconvert's scripts from a CDN (:data:`_CDN_SCRIPTS`)."""
    if page.file.src_uri in {Path(p).name for p in NOTEBOOKS}:
        for pattern in _CDN_SCRIPTS:
            html = pattern.sub("", html)
    return html


def on_page_markdown(markdown, page, config, files, **kwargs):
    root = _root(config)

    def expand(match: re.Match) -> str:
        kind, arg = match["kind"], match["arg"].strip().strip('"')
        where = f"{page.file.src_uri}: {match[0]}"
        if kind == "api":
            if arg not in API_PACKAGES:
                raise PluginError(f"{where}: unknown package {arg!r}, expected one of {', '.join(API_PACKAGES)}")
            return api_markdown(arg, str(root / "src"))
        if kind == "api-module":
            return module_markdown(arg, str(root / "src"))
        readme = (root / "README.md").read_text(encoding="utf-8")
        if kind == "readme-paragraph":
            return readme_paragraph(readme, arg, where)
        body = readme_section(readme, arg, where)
        return first_table(body, where) if kind == "readme-table" else body

    return _MARKER.sub(expand, markdown)


def on_serve(server, config, builder, **kwargs):
    """``mkdocs serve`` rebuilds when the README (the command reference's source) or a notebook
    changes."""
    server.watch(str(_root(config) / "README.md"))
    for path in NOTEBOOKS:
        server.watch(str(_root(config) / path))
    return server


# --- the README's sections ------------------------------------------------------------------------


def _headings(lines: list[str]) -> list[int]:
    """Indices of the lines that are headings of level 1 or 2 (not ``#`` lines of code blocks)."""
    found, fenced = [], False
    for i, line in enumerate(lines):
        if line.lstrip().startswith(("```", "~~~")):
            fenced = not fenced
        elif not fenced and re.match(r"#{1,2} ", line):
            found.append(i)
    return found


def readme_section(text: str, heading: str, where: str = "README.md") -> str:
    """The body of ``## heading`` in ``text`` (up to the next heading of level 1 or 2)."""
    lines = text.splitlines()
    headings = _headings(lines)
    try:
        start = next(i for i in headings if lines[i].strip() == f"## {heading}")
    except StopIteration:
        raise PluginError(f"{where}: README.md has no section '## {heading}'") from None
    end = next((i for i in headings if i > start), len(lines))
    return "\n".join(lines[start + 1 : end]).strip() + "\n"


def readme_paragraph(text: str, start: str, where: str = "README.md") -> str:
    """``text`` from the line that starts with ``start`` to the end of its paragraph (the next
    blank line)."""
    for paragraph in re.split(r"\n[ \t]*\n", text):
        lines = paragraph.strip("\n").splitlines()
        for i, line in enumerate(lines):
            if line.startswith(start):  # a paragraph may follow other lines without a blank one
                return "\n".join(lines[i:]) + "\n"
    raise PluginError(f"{where}: README.md has no paragraph starting with {start!r}")


def first_table(body: str, where: str = "README.md") -> str:
    """The first Markdown table (consecutive lines starting with ``|``) of ``body``."""
    lines = body.splitlines()
    try:
        start = next(i for i, line in enumerate(lines) if line.startswith("|"))
    except StopIteration:
        raise PluginError(f"{where}: the README section holds no table") from None
    end = next((i for i in range(start, len(lines)) if not lines[i].startswith("|")), len(lines))
    return "\n".join(lines[start:end]) + "\n"


# --- API pages ------------------------------------------------------------------------------------


@lru_cache(maxsize=None)
def _griffe_package(src: str) -> griffe.Module:
    return griffe.load("hexaload", search_paths=[src], resolve_aliases=False)


def _griffe_object(package: griffe.Module, path: str) -> griffe.Object | None:
    """The object at ``path`` (``hexaload.x.y``), aliases followed; None if it does not exist."""
    head, *parts = path.split(".")
    if head != package.name:
        return None
    current = package
    try:
        for part in parts:
            current = current.members[part]
            if current.is_alias:
                current = current.final_target
    except (KeyError, griffe.AliasResolutionError, griffe.CyclicAliasError):
        return None
    return current


def _definition(package: griffe.Module, owner, member: str) -> str | None:
    """Where ``owner.member`` (``owner`` an imported module) is defined, as a dotted path.

    A class or function says so itself (``__module__``, ``__qualname__``; this also tells the
    function ``scheduler`` from the module ``hexaload.execution.scheduler`` that shares its
    name); data is followed through the imports by griffe, or through the ``_LAZY`` table of a
    face when it is loaded lazily.
    """
    value = getattr(owner, member)
    module, qualname = getattr(value, "__module__", None), getattr(value, "__qualname__", None)
    if isinstance(module, str) and qualname == member and _griffe_object(package, f"{module}.{member}"):
        return f"{module}.{member}"
    candidates = [f"{owner.__name__}.{member}"]
    lazy = getattr(owner, "_LAZY", {})
    if member in lazy:
        candidates.append(f"{lazy[member]}.{member}")
    for path in candidates:
        obj = _griffe_object(package, path)
        if obj is not None and not obj.is_module:
            return obj.path
    return None


def exported(name: str, src: str) -> list[str]:
    """The definitions (dotted paths) of the public names of package or module ``name``: its
    ``__all__``, or for a package without one (``hexaload.campaign``) its modules' ``__all__``."""
    package = _griffe_package(src)
    try:
        face = importlib.import_module(name)
    except ImportError as exc:
        raise PluginError(f"cannot import {name} for its API page: {exc}") from exc
    if hasattr(face, "__all__"):
        wanted = [(face, n) for n in face.__all__]
    else:
        wanted = []
        for info in pkgutil.iter_modules(getattr(face, "__path__", ())):
            if not info.name.startswith("_"):
                module = importlib.import_module(f"{name}.{info.name}")
                wanted += [(module, n) for n in getattr(module, "__all__", ())]
        if not wanted:
            raise PluginError(f"{name}: neither it nor its modules define __all__")
    paths = []
    for owner, member in wanted:
        path = _definition(package, owner, member)
        if path is None:
            raise PluginError(f"{owner.__name__}.__all__ names {member!r}, which the docs cannot find where it is defined")
        if path not in paths:
            paths.append(path)
    return paths


@lru_cache(maxsize=None)
def owners(src: str) -> dict[str, str]:
    """Each documented object's page, as the API unit (package or module) that documents it.

    An object is documented once: among the units that export it, by the one whose name is the
    longest prefix of its path (the package that defines it), else by the first; the others link
    to it.
    """
    units = [*API_PACKAGES, *API_MODULES]
    exporters: dict[str, list[str]] = defaultdict(list)
    for unit in units:
        for path in exported(unit, src):
            exporters[path].append(unit)
    found = {}
    for path, candidates in exporters.items():
        inside = [u for u in candidates if path.startswith(u + ".")]
        found[path] = max(inside, key=len) if inside else candidates[0]
    return found


def api_markdown(name: str, src: str, *, face_docstring: bool = True) -> str:
    """The mkdocstrings blocks of one API unit: the face's docstring, the names it defines in
    one block per module, the ones it re-exports from outside its package one by one, and links
    to the ones that another page documents."""
    home = owners(src)
    blocks = []
    if face_docstring:
        blocks.append(
            f"::: {name}\n    options:\n      members: false\n      show_root_heading: false\n"
            "      show_root_toc_entry: false\n"
        )
    groups: dict[str, list[str]] = defaultdict(list)
    single, links = [], []
    for path in exported(name, src):
        module, _, member = path.rpartition(".")
        if home[path] != name:
            links.append(path)
        elif module == name or module.startswith(name + "."):
            groups[module].append(member)
        else:
            single.append(path)
    if not face_docstring and name not in groups:
        blocks.append(f"::: {name}\n    options:\n      members: false\n")
    for module in sorted(groups, key=lambda m: (m != name, m)):
        listed = "".join(f"        - {n}\n" for n in groups[module])
        blocks.append(f"::: {module}\n    options:\n      show_if_no_docstring: true\n      members:\n{listed}")
    if single or links:
        blocks.append(f"## Also exported by `{name}`\n")
    blocks += [f"::: {path}\n    options:\n      show_if_no_docstring: true\n      heading_level: 3\n" for path in single]
    if links:
        blocks.append("".join(f"* [`{p.rpartition('.')[2]}`][{p}] (`{p.rpartition('.')[0]}`)\n" for p in links))
    return "\n".join(blocks)


def module_markdown(name: str, src: str) -> str:
    """One module that users import directly: its docstring and the names of its ``__all__``."""
    if name not in API_MODULES:
        raise PluginError(f"unknown module {name!r}, expected one of {', '.join(API_MODULES)}")
    return api_markdown(name, src, face_docstring=False)
