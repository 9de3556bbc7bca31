"""Poses written in files: the commanded poses of a plan, and the pose tables of a calibration.

A plan of ``campaign plan`` commands the loading-sphere pose of each direction; a plan of
``campaign correct`` commands corrected poses. The tools that need the commanded pose (frame
rotation of a platform sensor, the limit sheet, the next correction, the virtual bench) read it
from these columns rather than recomputing it from ``phi_deg``/``psi_deg``.

A *pose table* (SPEC §12, ``rig plan-calibration`` writes one, ``rig identify`` reads one, the
virtual bench turns the first into the second) has one row per pose with the columns
:data:`POSE_TABLE_COLUMNS`: ``x_mm, y_mm, z_mm`` (platform centre in the base frame),
``qw, qx, qy, qz`` (a unit quaternion of the platform's rotation R) and ``l1_mm .. l6_mm`` (the
controller's leg readings, or set-points). Other columns (``pose``, a comment) are ignored.
:func:`read_pose_table` accepts what spreadsheets and tracker software write: a UTF-8 byte-order
mark, comma, semicolon or tab as delimiter (sniffed from the header), a decimal comma in a
semicolon file, and a units row under the header (a row whose ``_mm`` cells hold no number:
``mm`` for the ``_mm`` columns; ``-``, ``1`` or nothing for the quaternion; brackets allowed:
``[mm]``). A malformed row is refused with its line number (1 = header).
"""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from hexaload.io import read_numeric_csv
from hexaload.model.rotations import rotation_zxz

__all__ = [
    "POSE_COLUMNS",
    "POSE_TABLE_COLUMNS",
    "QUATERNION_TOLERANCE",
    "PoseTable",
    "pose_table_columns",
    "read_plan_poses",
    "read_pose_table",
]

POSE_COLUMNS = ("x_mm", "y_mm", "z_mm", "alpha_deg", "beta_deg", "gamma_deg")
READING_COLUMNS = tuple(f"l{i}_mm" for i in range(1, 7))
POSE_TABLE_COLUMNS = ("x_mm", "y_mm", "z_mm", "qw", "qx", "qy", "qz") + READING_COLUMNS
#: A quaternion whose norm differs from 1 by more than this is refused (a smaller difference,
#: from rounding in the file, is normalised away).
QUATERNION_TOLERANCE = 1e-3

_MM = {"mm", "millimetre", "millimeter", "millimetres", "millimeters"}
_NO_UNIT = {"", "-", "1", "none"}


def read_plan_poses(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """Commanded poses of a plan CSV.

    Returns
    -------
    p : ndarray, shape (N, 3)
        Platform centre, mm.
    R : ndarray, shape (N, 3, 3)
        ``Rz(alpha) Rx(beta) Rz(gamma)`` of the ZXZ angles (deg in the file).
    """
    cols = read_numeric_csv(Path(path), POSE_COLUMNS)
    p = np.stack([cols["x_mm"], cols["y_mm"], cols["z_mm"]], axis=-1)
    R = rotation_zxz(*(np.deg2rad(cols[c]) for c in POSE_COLUMNS[3:]))
    return p, R


@dataclass(frozen=True)
class PoseTable:
    """A pose table read from a file (N rows).

    Attributes
    ----------
    position : ndarray, shape (N, 3)
        mm, base frame.
    quaternion : ndarray, shape (N, 4)
        ``(qw, qx, qy, qz)`` as given, normalised.
    rotation : ndarray, shape (N, 3, 3)
    readings : ndarray, shape (N, 6)
        Leg readings (set-points), mm.
    lines : ndarray of int, shape (N,)
        Line of each row in the file (1 = header).
    path : Path
    delimiter : str
    units_row : bool
    """

    position: np.ndarray
    quaternion: np.ndarray
    rotation: np.ndarray
    readings: np.ndarray
    lines: np.ndarray
    path: Path
    delimiter: str
    units_row: bool

    def __len__(self) -> int:
        return int(self.position.shape[0])


def _unit(cell: str) -> str:
    u = cell.strip()
    if len(u) >= 2 and u[0] in "[(" and u[-1] in "])":
        u = u[1:-1].strip()
    return u


def _number(cell: str, decimal_comma: bool) -> float:
    text = cell.strip()
    if decimal_comma:
        text = text.replace(",", ".")
    return float(text)


def read_pose_table(path: str | Path) -> PoseTable:
    """Read a pose table (see the module docstring).

    Raises
    ------
    ValueError
        A file that cannot be read or is not UTF-8, a missing or repeated column, a units row
        that contradicts a column's unit, a row with the wrong number of fields, a missing or
        non-numeric or non-finite value, a quaternion whose norm is not 1 (within
        :data:`QUATERNION_TOLERANCE`), or no rows; the message names the file, the line and the
        column.
    """
    from hexaload.io.tables import check_unique_columns
    from hexaload.io.text import read_text

    path = Path(path)
    text = read_text(path, what="pose table")
    lines = text.splitlines()
    first = next((k for k, t in enumerate(lines) if t.strip()), None)
    if first is None:
        raise ValueError(f"{path}: the file is empty (expected a header with {', '.join(POSE_TABLE_COLUMNS)})")
    header_text = lines[first]
    counts = {d: header_text.count(d) for d in (";", "\t", ",")}
    delimiter = max(counts, key=lambda d: counts[d]) if max(counts.values()) > 0 else ","
    decimal_comma = delimiter == ";"
    reader = csv.reader(io.StringIO("\n".join(lines[first:]) + "\n"), delimiter=delimiter)
    try:
        header = [h.strip() for h in next(reader)]
    except csv.Error as exc:
        raise ValueError(f"{path}, line {first + 1}: malformed CSV: {exc}") from None
    check_unique_columns(header, path)
    missing = [c for c in POSE_TABLE_COLUMNS if c not in header]
    if missing:
        raise ValueError(f"{path}, line {first + 1}: missing column(s) {', '.join(missing)}; the header has {', '.join(header)}")
    idx = {c: header.index(c) for c in POSE_TABLE_COLUMNS}
    rows: list[list[float]] = []
    line_numbers: list[int] = []
    units_row = False
    data_seen = False
    while True:
        try:
            row = next(reader)
        except StopIteration:
            break
        except csv.Error as exc:
            raise ValueError(f"{path}, line {first + reader.line_num}: malformed CSV: {exc}") from None
        lineno = first + reader.line_num
        if not row or all(not c.strip() for c in row):
            continue
        if len(row) != len(header):
            raise ValueError(f"{path}, line {lineno}: {len(row)} fields, the header has {len(header)}")
        cells = {c: row[j] for c, j in idx.items()}
        mm_cells = [v for c, v in cells.items() if c.endswith("_mm")]
        if (not data_seen and not units_row and any(_is_unit_text(v, decimal_comma) for v in mm_cells)
                and not any(_is_number(v, decimal_comma) for v in mm_cells)):
            for c, v in cells.items():
                u = _unit(v)
                allowed = _MM if c.endswith("_mm") else _NO_UNIT
                if u.lower() not in allowed and u not in allowed:
                    want = "mm" if c.endswith("_mm") else "none (a quaternion has no unit: '-', '1' or empty)"
                    raise ValueError(f"{path}, line {lineno}, column {c}: unit must be {want}, got {v.strip()!r}")
            units_row = True
            continue
        data_seen = True
        values = []
        for c in POSE_TABLE_COLUMNS:
            cell = cells[c]
            if not cell.strip():
                raise ValueError(f"{path}, line {lineno}, column {c}: missing value")
            try:
                x = _number(cell, decimal_comma)
            except ValueError:
                raise ValueError(f"{path}, line {lineno}, column {c}: not a number: {cell.strip()!r}") from None
            if not math.isfinite(x):
                raise ValueError(f"{path}, line {lineno}, column {c}: value must be finite, got {cell.strip()!r}")
            values.append(x)
        q = np.array(values[3:7])
        norm = float(np.linalg.norm(q))
        if not abs(norm - 1.0) <= QUATERNION_TOLERANCE:
            raise ValueError(
                f"{path}, line {lineno}: the quaternion (qw, qx, qy, qz) must be a unit quaternion (norm 1 within "
                f"{QUATERNION_TOLERANCE:g}), got norm {norm!r}"
            )
        rows.append(values)
        line_numbers.append(lineno)
    if not rows:
        raise ValueError(f"{path}: no poses (the file has a header but no rows)")
    arr = np.array(rows, dtype=float)
    from hexaload.model.identification import rotation_from_quaternion

    q = arr[:, 3:7] / np.linalg.norm(arr[:, 3:7], axis=-1, keepdims=True)
    return PoseTable(
        position=arr[:, :3],
        quaternion=q,
        rotation=rotation_from_quaternion(q),
        readings=arr[:, 7:],
        lines=np.array(line_numbers, dtype=int),
        path=path,
        delimiter=delimiter,
        units_row=units_row,
    )


def _is_number(cell: str, decimal_comma: bool) -> bool:
    try:
        _number(cell, decimal_comma)
    except ValueError:
        return False
    return True


def _is_unit_text(cell: str, decimal_comma: bool) -> bool:
    """A non-empty cell that is not a number (a units row has at least one)."""
    if not cell.strip():
        return False
    try:
        _number(cell, decimal_comma)
    except ValueError:
        return True
    return False


def pose_table_columns(p, R, readings, *, first: dict[str, Any] | None = None) -> dict[str, Any]:
    """The columns of a pose table: ``first`` (e.g. ``{"pose": 1..N}``), then
    :data:`POSE_TABLE_COLUMNS` from ``p`` (N, 3), ``R`` (N, 3, 3) and ``readings`` (N, 6)."""
    from hexaload.model.identification import quaternion_from_rotation

    p = np.asarray(p, dtype=float)
    q = quaternion_from_rotation(R)
    r = np.asarray(readings, dtype=float)
    cols: dict[str, Any] = dict(first or {})
    for j, name in enumerate(("x_mm", "y_mm", "z_mm")):
        cols[name] = p[:, j]
    for j, name in enumerate(("qw", "qx", "qy", "qz")):
        cols[name] = q[:, j]
    for j, name in enumerate(READING_COLUMNS):
        cols[name] = r[:, j]
    return cols
