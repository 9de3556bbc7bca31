"""Comparing two output folders file by file, bit for bit except what records when and how a run
was made (times, durations, the command line, the scheduler).

* CSV files: equal text, except the wall-clock columns (``seconds``, ``seconds_mean``), whose
  cells must be numbers in both.
* JSON files: equal after dropping the keys in :data:`VOLATILE_KEYS` at any depth, with each
  folder's own path written as ``<ROOT>`` (a run records the paths it read).
* ``.npz`` files: equal arrays (the zip container stamps the time).
* ``report.md``, ``report.html`` and the stage summaries: present in both (they quote stage
  durations; the tables they show are compared as the CSV and JSON files they are made from).
* every other file: equal bytes.

Temporaries of atomic writes (``.NAME.XXXX.tmp``) are left out: a process killed with SIGKILL
in the middle of a write leaves one behind (the file it was replacing stays intact).
"""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path

import numpy as np

#: Keys that record when and how a run was made, not what it computed.
VOLATILE_KEYS = frozenset({
    "created", "finished", "written", "time", "argv", "seconds", "seconds_this_run", "scheduler", "jobs",
    "population_sha256", "resumed", "resumed_rows", "evaluated_rows",
})  # fmt: skip
TIMING_COLUMNS = ("seconds", "seconds_mean")
#: Files that hold the durations of a study's stages (compared for existence).
TIMING_FILES = ("stages.json",)


def _strip(obj):
    if isinstance(obj, dict):
        return {k: _strip(v) for k, v in obj.items() if k not in VOLATILE_KEYS}
    if isinstance(obj, list):
        return [_strip(v) for v in obj]
    return obj


def _csv(path: Path):
    rows = list(csv.reader(io.StringIO(path.read_text(encoding="utf-8"))))
    if not rows:
        return rows
    drop = {j for j, h in enumerate(rows[0]) if h in TIMING_COLUMNS}
    for r in rows[1:]:
        for j in drop:
            float(r[j])  # a number in every row
    return [[c for j, c in enumerate(r) if j not in drop] for r in rows]


def _text(path: Path, root: Path) -> str:
    text = path.read_text(encoding="utf-8")
    for form in {str(root.resolve()), str(root)}:
        text = text.replace(form, "<ROOT>")
    return text


def _json(path: Path, root: Path):
    text = path.read_text(encoding="utf-8")
    for form in {str(root.resolve()), str(root)}:
        text = text.replace(json.dumps(form)[1:-1], "<ROOT>")
    return json.loads(text)


def folder_differences(a: Path, b: Path, *, ignore: tuple[str, ...] = ()) -> list[str]:
    """Relative paths whose content differs (or that exist on one side only)."""
    a, b = Path(a), Path(b)
    fa = {p.relative_to(a) for p in a.rglob("*") if p.is_file()}
    fb = {p.relative_to(b) for p in b.rglob("*") if p.is_file()}
    def skip(rel: Path) -> bool:
        temporary = rel.name.startswith(".") and rel.name.endswith(".tmp")
        return temporary or any(part in ignore for part in rel.parts) or rel.name in ignore

    out = [f"only in {a}: {r}" for r in sorted(fa - fb) if not skip(r)]
    out += [f"only in {b}: {r}" for r in sorted(fb - fa) if not skip(r)]
    for rel in sorted(fa & fb):
        if skip(rel) or rel.name in TIMING_FILES:
            continue
        pa, pb = a / rel, b / rel
        if rel.suffix == ".csv":
            same = _csv(pa) == _csv(pb)
        elif rel.suffix == ".json":
            same = _strip(_json(pa, a)) == _strip(_json(pb, b))
        elif rel.suffix == ".npz":
            with np.load(pa) as za, np.load(pb) as zb:
                same = sorted(za.files) == sorted(zb.files) and all(np.array_equal(za[k], zb[k]) for k in za.files)
        elif rel.name.endswith(".summary.md") or rel.name in ("report.md", "report.html"):
            same = True  # the study's reports quote stage durations; their tables are compared as CSV
        elif rel.suffix in (".md", ".toml", ".txt"):
            same = _text(pa, a) == _text(pb, b)
        else:
            same = pa.read_bytes() == pb.read_bytes()
        if not same:
            out.append(f"differs: {rel}")
    return out


def assert_same_folder(a: Path, b: Path, *, ignore: tuple[str, ...] = ()) -> None:
    """:func:`folder_differences` is empty."""
    diffs = folder_differences(a, b, ignore=ignore)
    assert not diffs, f"{len(diffs)} difference(s) between {a} and {b}:\n" + "\n".join(diffs[:30])
