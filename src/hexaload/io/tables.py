"""CSV and Markdown tables with clear, line-numbered errors on reading."""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from hexaload.io.atomic import atomic_write_text
from hexaload.io.text import read_text

__all__ = ["check_unique_columns", "format_number", "read_numeric_csv", "table_to_markdown", "write_csv"]


def format_number(x: Any, digits: int = 6) -> str:
    """Compact text of a number for tables (``repr``-exact for floats in CSV when digits=17)."""
    if isinstance(x, str):
        return x
    if x is None:  # a NaN read back from strict JSON (null)
        return "nan"
    if isinstance(x, bool | np.bool_):
        return str(bool(x)).lower()
    if isinstance(x, int | np.integer):
        return str(int(x))
    x = float(x)
    if math.isnan(x):
        return "nan"
    return repr(x) if digits >= 17 else f"{x:.{digits}g}"


def _column_text(values: Any, digits: int) -> list[str]:
    """The cells of one column as :func:`format_number` writes them; arrays of one numeric kind
    are converted column-wise (the hot path of run folders), anything else cell by cell."""
    if isinstance(values, np.ndarray) and values.ndim == 1:
        kind = values.dtype.kind
        if kind == "f":
            # repr and the g format write nan, inf and -inf as format_number does
            return list(map(repr, values.tolist())) if digits >= 17 else [f"{x:.{digits}g}" for x in values.tolist()]
        if kind in "iu":
            return list(map(str, values.tolist()))
        if kind == "b":
            return ["true" if x else "false" for x in values.tolist()]
    seq = values if isinstance(values, list) else np.asarray(values).tolist()
    return [format_number(v, digits) for v in seq]


def write_csv(path: str | Path, columns: Mapping[str, Sequence[Any]], *, digits: int = 17) -> Path:
    """Write equal-length columns as CSV atomically (floats round-trip exactly by default)."""
    names = list(columns)
    cols = [_column_text(columns[n], digits) for n in names]
    lengths = {len(c) for c in cols}
    if len(lengths) > 1:
        raise ValueError(f"columns of unequal length: {dict(zip(names, map(len, cols), strict=True))}")
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(names)
    w.writerows(zip(*cols, strict=True))
    return atomic_write_text(path, buf.getvalue())


def read_numeric_csv(
    path: str | Path, required: Sequence[str], *, optional: Sequence[str] = (), allow_nan: bool = False
) -> dict[str, np.ndarray]:
    """Read named numeric columns of a CSV file.

    Extra columns are ignored. Errors name the file, the line (1 = header) and the column. The
    file is UTF-8 with or without a byte-order mark (:func:`hexaload.io.text.read_text`).

    Raises
    ------
    ValueError
        Missing file or column, a column name given twice, a row of the wrong length, a
        non-number, or (unless ``allow_nan``) a NaN; a file that is not UTF-8.
    """
    path = Path(path)
    text = read_text(path, what="CSV file")
    reader = csv.reader(io.StringIO(text))
    try:
        header = [h.strip() for h in next(reader)]
    except StopIteration:
        raise ValueError(f"{path}: the file is empty (expected a header with {', '.join(required)})") from None
    except csv.Error as exc:
        raise ValueError(f"{path}, line 1: malformed CSV: {exc}") from None
    check_unique_columns(header, path)
    missing = [c for c in required if c not in header]
    if missing:
        raise ValueError(
            f"{path}, line 1: missing column(s) {', '.join(missing)}; the header has {', '.join(header)}"
        )
    wanted = [c for c in (*required, *optional) if c in header]
    idx = {c: header.index(c) for c in wanted}
    data: dict[str, list[float]] = {c: [] for c in wanted}
    for row in _rows(reader, path):
        lineno = reader.line_num  # physical line (counts blank lines and quoted newlines)
        if not row or all(not cell.strip() for cell in row):
            continue
        if len(row) != len(header):
            raise ValueError(f"{path}, line {lineno}: {len(row)} fields, the header has {len(header)}")
        for c, j in idx.items():
            cell = row[j].strip()
            try:
                value = float(cell)
            except ValueError:
                raise ValueError(f"{path}, line {lineno}, column {c}: not a number: {cell!r}") from None
            if not allow_nan and not math.isfinite(value):
                raise ValueError(f"{path}, line {lineno}, column {c}: value must be finite, got {cell!r}")
            data[c].append(value)
    return {c: np.asarray(v, dtype=float) for c, v in data.items()}


def check_unique_columns(header: Sequence[str], path: str | Path) -> None:
    """Refuse a header that names a column twice (which of the two would be read is a guess)."""
    seen: set[str] = set()
    repeated = []
    for name in header:
        if name and name in seen and name not in repeated:
            repeated.append(name)
        seen.add(name)
    if repeated:
        raise ValueError(f"{path}, line 1: column(s) {', '.join(repeated)} appear more than once in the header")


def _rows(reader, path: Path):
    """The rows of a csv reader; a malformed line becomes a ValueError naming the file and line."""
    while True:
        try:
            yield next(reader)
        except StopIteration:
            return
        except csv.Error as exc:
            raise ValueError(f"{path}, line {reader.line_num}: malformed CSV: {exc}") from None


def table_to_markdown(header: Sequence[str], rows: Sequence[Sequence[Any]], *, digits: int = 4) -> str:
    """A GitHub-flavoured Markdown table."""
    cells = [[format_number(v, digits) for v in row] for row in rows]
    out = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    out += ["| " + " | ".join(r) + " |" for r in cells]
    return "\n".join(out) + "\n"
