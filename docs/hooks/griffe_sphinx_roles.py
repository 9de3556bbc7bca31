"""A griffe extension for the documentation site: hexaload's reST-flavoured numpydoc docstrings
rendered as Markdown, without editing them.

The docstrings follow numpydoc, whose prose is reStructuredText. mkdocstrings renders docstring
prose as Markdown, so the reST constructs that the docstrings use are rewritten when griffe
has loaded the package (nothing in ``src/`` is changed):

* roles, ``:func:`name```, ``:class:`~pkg.mod.Name```, ``:mod:``, ``:data:``, ``:meth:``,
  ``:attr:`` …: a link to the object's entry in the API reference when the site renders it (an
  *optional* autorefs cross-reference, which renders as plain code, without a warning, when the
  object has no entry), resolved in the scope of the docstring's object;
* literal-block markers ``text::`` (the indented block after it is already a Markdown code
  block): ``text:``;
* simple tables (``====  ====`` rules, no header) and definition lists (a term line followed at
  once by its indented definition, in the prose before the first numpydoc section): Markdown
  definition lists (``def_list``).

Loaded by ``mkdocs.yml`` (``plugins.mkdocstrings.handlers.python.options.extensions``).
"""

from __future__ import annotations

import html
import importlib
import re
from typing import Any

import griffe

_ROLE = re.compile(r":(?:py:)?(?P<role>func|class|mod|data|meth|attr|exc|obj|const):`(?P<target>[^`]+)`")
_RULE = re.compile(r"^(?P<indent>[ \t]*)(?P<cols>=+(?:[ \t]+=+)+)[ \t]*$")
_LITERAL_MARK = re.compile(r"(?m)(?<=\S)::[ \t]*$")
_LONE_LITERAL_MARK = re.compile(r"(?m)^[ \t]*::[ \t]*$")


class SphinxRolesToMarkdown(griffe.Extension):
    """Rewrite the reST roles, literal-block markers, tables and definition lists of hexaload's docstrings."""

    def on_package(self, *, pkg: griffe.Module, loader: griffe.GriffeLoader, **kwargs: Any) -> None:
        if pkg.name != "hexaload":  # a dependency loaded for a base class keeps its docstrings
            return
        for obj in _walk(pkg):
            if obj.docstring is not None:
                obj.docstring.value = rewrite(obj.docstring.value, obj, loader)


def _walk(obj: griffe.Object):
    yield obj
    for member in obj.members.values():
        if member.is_alias:
            continue
        yield from _walk(member)


def rewrite(text: str, obj: griffe.Object, loader: griffe.GriffeLoader) -> str:
    """The docstring ``text`` of ``obj`` with its reST constructs in Markdown."""
    text = _tables_to_markdown(text)
    text = _definitions_to_markdown(text)
    text = _LONE_LITERAL_MARK.sub("", text)
    text = _LITERAL_MARK.sub(":", text)
    return _ROLE.sub(lambda m: _role_markup(m["target"], obj, loader), text)


def _role_markup(target: str, obj: griffe.Object, loader: griffe.GriffeLoader) -> str:
    """An optional cross-reference to ``target`` (reST role syntax: ``~`` shows the last part)."""
    explicit = re.fullmatch(r"(?P<title>.+?)\s*<(?P<target>[^>]+)>", target)  # :func:`title <target>`
    if explicit:
        title, target = explicit["title"], explicit["target"]
    else:
        short = target.startswith("~")
        target = target.lstrip("~.")
        title = target.rsplit(".", 1)[-1] if short else target
    path = _resolve(target, obj, loader)
    code = f"<code>{html.escape(title)}</code>"
    if path is None:
        return code
    return f'<autoref identifier="{html.escape(path)}" optional>{code}</autoref>'


def _resolve(target: str, obj: griffe.Object, loader: griffe.GriffeLoader) -> str | None:
    """The canonical path of ``target`` seen from ``obj``'s scope, or None (outside hexaload)."""
    target = target.rstrip("()")
    head, _, rest = target.partition(".")
    candidates = []
    if head == obj.package.name:
        candidates.append(target)
    try:
        resolved = obj.resolve(head)
    except griffe.NameResolutionError:
        resolved = _runtime_path(head, obj)
    if resolved is not None:
        candidates.append(f"{resolved}.{rest}" if rest else resolved)
    for candidate in candidates:
        final = _final_path(candidate, loader)
        if final is not None:
            return final
    return None


def _final_path(path: str, loader: griffe.GriffeLoader) -> str | None:
    """``path`` with every alias on the way followed to its definition, or None if not loaded."""
    parts = path.split(".")
    try:
        current = loader.modules_collection[parts[0]]
        for part in parts[1:]:
            current = current.members[part]
            if current.is_alias:
                current = current.final_target
    except (KeyError, griffe.AliasResolutionError, griffe.CyclicAliasError):
        return None
    if current.is_alias:
        try:
            current = current.final_target
        except (griffe.AliasResolutionError, griffe.CyclicAliasError):
            return None
    return current.path


def _runtime_path(name: str, obj: griffe.Object) -> str | None:
    """Where a name that static analysis cannot see comes from: a lazily loaded name of a package
    face (``hexaload._lazy.lazy_attributes``, a ``_LAZY`` table of name -> module)."""
    module_path = obj.module.path
    try:
        module = importlib.import_module(module_path)
    except ImportError:  # the reference falls back to plain code
        return None
    table = getattr(module, "_LAZY", None)
    if isinstance(table, dict) and name in table:
        return f"{table[name]}.{name}"
    return None


def _tables_to_markdown(text: str) -> str:
    """reST simple tables (``===  ===`` rules around a header-less body) as definition lists."""
    lines = text.split("\n")
    out: list[str] = []
    i = 0
    while i < len(lines):
        rule = _RULE.match(lines[i])
        end = _closing_rule(lines, i) if rule else None
        if end is None:
            out.append(lines[i])
            i += 1
            continue
        starts = [m.start() for m in re.finditer(r"=+", rule["cols"])]
        indent = len(rule["indent"])
        rows: list[list[str]] = []
        for line in lines[i + 1 : end]:
            if not line.strip():
                continue
            cells = _split_cells(line[indent:], starts)
            if rows and not cells[0]:  # a continuation line of the row above
                rows[-1] = [f"{a} {b}".strip() for a, b in zip(rows[-1], cells)]
            else:
                rows.append(cells)
        out.append("")
        for term, *rest in rows:  # a definition list (``def_list``): the table has no header
            out.extend([term, f":   {' '.join(c for c in rest if c)}", ""])
        i = end + 1
    return "\n".join(out)


_SECTION_RULE = re.compile(r"^[ \t]*-{3,}[ \t]*$")
_LIST_ITEM = re.compile(r"^[ \t]*(?:[*+-]|\d+[.)]|:)[ \t]")


def _definitions_to_markdown(text: str) -> str:
    """reST definition lists (``term`` / indented definition) of the prose as ``def_list`` items."""
    lines = text.split("\n")
    prose_end = next((i - 1 for i, line in enumerate(lines) if i and _SECTION_RULE.match(line)), len(lines))
    out: list[str] = []
    i = 0
    while i < len(lines):
        line = lines[i]
        nxt = lines[i + 1] if i + 1 < prose_end else ""
        indent = len(line) - len(line.lstrip())
        if (
            i < prose_end
            and line.strip()
            and indent == 0  # an indented line is a literal block's or a list item's
            and not _LIST_ITEM.match(line)
            and not line.rstrip().endswith(":")
            and nxt.strip()
            and len(nxt) - len(nxt.lstrip()) > indent
            and (not out or not out[-1].strip() or out[-1].startswith(":   "))
        ):
            body, j = [], i + 1
            while j < prose_end and lines[j].strip() and len(lines[j]) - len(lines[j].lstrip()) > indent:
                body.append(lines[j].strip())
                j += 1
            if out and out[-1].startswith(":   "):
                out.append("")
            out += [line.strip(), ":   " + " ".join(body)]
            i = j
            continue
        out.append(line)
        i += 1
    return "\n".join(out)


def _closing_rule(lines: list[str], start: int) -> int | None:
    for j in range(start + 1, len(lines)):
        if _RULE.match(lines[j]):
            return j
    return None


def _split_cells(line: str, starts: list[int]) -> list[str]:
    """Cells of one table line; a first cell that runs past its column ends at two spaces."""
    bounds = list(starts)
    second = bounds[1]
    if line[second - 1 : second + 1].strip() and " " not in line[second - 1 : second + 1]:
        gap = re.search(r"\S(\s{2,})\S", line[second:])
        if gap:
            bounds[1] = second + gap.end(1)
    ends = [*bounds[1:], None]
    return [line[a:b].strip() for a, b in zip(bounds, ends)]
