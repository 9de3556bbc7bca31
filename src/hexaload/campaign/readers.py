"""Chunked readers of controller/DAQ time-series logs: CSV/TSV, NI TDMS, HDF5.

Every reader yields :class:`Chunk` objects of at most ``chunk_size`` samples, already converted
to s, N and mm with the channel map's units, so memory stays bounded by the chunk size whatever
the file size. Formats, chosen by the file suffix:

* ``.csv``, ``.tsv``, ``.tab``, ``.txt``, ``.dat`` — text with a header line of channel names;
  the delimiter (tab, comma or semicolon) is sniffed from the header; an optional second line of
  units (``s, kN, kN, kN, -``; brackets allowed: ``[kN]``) is recognised by a non-numeric cell and
  checked against the channel map. ``nan`` cells are NaN samples; an empty or non-numeric cell is
  an error naming the line and the column.
* ``.tdms`` — NI TDMS (needs ``npTDMS``: ``pip install "hexaload[daq]"``); channels named
  ``group/channel`` or ``channel``; a channel's ``unit_string`` property, when present, is
  checked; a timestamp time channel is turned into seconds from its first sample.
* ``.h5``, ``.hdf5``, ``.hdf`` — HDF5 (needs ``h5py``: same extra); one 1-D dataset per channel,
  named by its path; a ``units`` (or ``unit``) attribute, when present, is checked.
"""

from __future__ import annotations

import csv
import itertools
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from hexaload.campaign.channel_map import ChannelMap

__all__ = ["DAQ_EXTRA", "Chunk", "TimeSeriesReader", "open_timeseries"]

#: pip extra that brings the optional readers.
DAQ_EXTRA = 'pip install "hexaload[daq]"'
TEXT_SUFFIXES = (".csv", ".tsv", ".tab", ".txt", ".dat")
TDMS_SUFFIXES = (".tdms",)
HDF5_SUFFIXES = (".h5", ".hdf5", ".hdf")

# Accepted spellings of the units a file may declare, by the channel map's unit.
_UNIT_ALIASES = {
    "s": {"s", "sec", "second", "seconds"},
    "ms": {"ms", "msec", "millisecond", "milliseconds"},
    "N": {"N", "newton", "newtons"},
    "kN": {"kN", "KN", "kilonewton", "kilonewtons"},
    "mm": {"mm", "millimetre", "millimeter", "millimetres", "millimeters"},
    "m": {"m", "metre", "meter", "metres", "meters"},
}


@dataclass(frozen=True)
class Chunk:
    """A block of consecutive samples, in s, N and mm.

    Attributes
    ----------
    start : int
        Index of the first sample in the file (0-based, data samples only).
    time : ndarray, shape (n,)
    force : ndarray, shape (n, 3)
        Sensor frame, as logged.
    step : ndarray, shape (n,), or None
    legs : ndarray, shape (n, 6), or None
    line : ndarray of int, shape (n,), or None
        Line number of each sample in a text file (1 = header); None for binary formats.
    """

    start: int
    time: np.ndarray
    force: np.ndarray
    step: np.ndarray | None
    legs: np.ndarray | None
    line: np.ndarray | None

    def __len__(self) -> int:
        return int(self.time.size)


def _normalise_unit(u: Any) -> str:
    if isinstance(u, bytes):
        u = u.decode("utf-8", "replace")
    u = str(u).strip()
    if len(u) >= 2 and u[0] in "[(" and u[-1] in "])":
        u = u[1:-1].strip()
    return u


def _expected_units(cmap: ChannelMap) -> dict[str, str]:
    out = {"time": cmap.units.time, "fx": cmap.units.force, "fy": cmap.units.force, "fz": cmap.units.force}
    for k in ("l1", "l2", "l3", "l4", "l5", "l6"):
        out[k] = cmap.units.length
    return out


def _check_unit(declared: Any, key: str, cmap: ChannelMap, where: str) -> None:
    """Refuse a declared unit that contradicts the channel map (empty or '-' declares nothing)."""
    expected = _expected_units(cmap).get(key)
    if expected is None:
        return
    u = _normalise_unit(declared)
    if u in ("", "-", "1", "none", "None"):
        return
    if u not in _UNIT_ALIASES[expected]:
        table = "units.time" if key == "time" else "units.length" if key.startswith("l") else "units.force"
        raise ValueError(f"{where}: unit mismatch: the file declares {u!r}, the channel map's {table} is {expected!r}")


class TimeSeriesReader:
    """Base class: ``chunks(chunk_size)`` yields :class:`Chunk`; ``n_samples`` may be None."""

    path: Path
    n_samples: int | None = None
    size_bytes: int = 0
    format: str = ""

    def __init__(self, path: Path, cmap: ChannelMap) -> None:
        self.path = path
        self.cmap = cmap
        f = cmap.units.factors()
        self._ft, self._ff, self._fl = f["time"], f["force"], f["length"]
        try:
            self.size_bytes = path.stat().st_size
        except OSError as exc:
            raise ValueError(f"cannot read {path}: {exc.strerror}") from None

    def chunks(self, chunk_size: int = 200_000) -> Iterator[Chunk]:  # pragma: no cover - abstract
        raise NotImplementedError

    def _make_chunk(self, start: int, cols: dict[str, np.ndarray], line: np.ndarray | None) -> Chunk:
        legs = None
        if self.cmap.channels.legs is not None:
            legs = np.stack([np.asarray(cols[f"l{i}"], dtype=float) for i in range(1, 7)], axis=-1) * self._fl
        step = np.asarray(cols["step"], dtype=float) if "step" in cols else None
        force = np.stack([np.asarray(cols[k], dtype=float) for k in ("fx", "fy", "fz")], axis=-1) * self._ff
        return Chunk(start, np.asarray(cols["time"], dtype=float) * self._ft, force, step, legs, line)


# ---------------------------------------------------------------------------------------------
# text
# ---------------------------------------------------------------------------------------------


def _is_number(cell: str) -> bool:
    try:
        float(cell)
    except ValueError:
        return False
    return True


class TextReader(TimeSeriesReader):
    """CSV/TSV with a header line and an optional units line."""

    format = "text"

    def __init__(self, path: Path, cmap: ChannelMap) -> None:
        super().__init__(path, cmap)
        from hexaload.io.text import decode_text

        try:
            with path.open("rb") as fh:
                head = fh.readline() + fh.readline()
        except OSError as exc:
            raise ValueError(f"cannot read {path}: {exc.strerror}") from None
        header_line, _, second = decode_text(head, path).partition("\n")
        header_line += "\n"
        if not header_line.strip():
            raise ValueError(f"{path}: the file is empty (expected a header line with the channel names)")
        counts = {d: header_line.count(d) for d in ("\t", ",", ";")}
        self.delimiter = max(counts, key=counts.get) if max(counts.values()) > 0 else ","
        header = [h.strip() for h in next(csv.reader([header_line], delimiter=self.delimiter))]
        from hexaload.io.tables import check_unique_columns

        check_unique_columns(header, path)
        self.header = header
        self.columns: dict[str, int] = {}
        for key, name in cmap.channels.used().items():
            hits = [j for j, h in enumerate(header) if h == name]
            if not hits:
                raise ValueError(
                    f"{path}, line 1: no column {name!r} (channels.{key}); the header has {', '.join(header)}"
                )
            if len(hits) > 1:
                raise ValueError(f"{path}, line 1: column {name!r} (channels.{key}) appears {len(hits)} times")
            self.columns[key] = hits[0]
        self.first_data_line = 2
        self.units_row: list[str] | None = None
        if second.strip():
            cells = [c.strip() for c in next(csv.reader([second], delimiter=self.delimiter))]
            if any(c and not _is_number(c) for c in cells):
                if len(cells) != len(header):
                    raise ValueError(f"{path}, line 2: units row has {len(cells)} fields, the header has {len(header)}")
                self.units_row = cells
                self.first_data_line = 3
                for key, j in self.columns.items():
                    _check_unit(cells[j], key, cmap, f"{path}, line 2, column {header[j]}")

    def units(self) -> dict[str, str] | None:
        if self.units_row is None:
            return None
        return {k: self.units_row[j] for k, j in self.columns.items()}

    def _locate_error(self, lines: list[str], first_line: int) -> ValueError | None:
        """The first bad line of a chunk, as a message with its line number (None: no bad line)."""
        ncol = len(self.header)
        names = {j: self.header[j] for j in self.columns.values()}
        for i, text in enumerate(lines):
            if not text.strip():
                continue
            cells = next(csv.reader([text], delimiter=self.delimiter))
            lineno = first_line + i
            if len(cells) != ncol:
                return ValueError(f"{self.path}, line {lineno}: {len(cells)} fields, the header has {ncol}")
            for j, name in names.items():
                cell = cells[j].strip()
                if cell == "":
                    return ValueError(f"{self.path}, line {lineno}, column {name}: missing value")
                if not _is_number(cell):
                    return ValueError(f"{self.path}, line {lineno}, column {name}: not a number: {cell!r}")
        return None

    def chunks(self, chunk_size: int = 200_000) -> Iterator[Chunk]:
        try:
            yield from self._text_chunks(chunk_size)
        except UnicodeDecodeError as exc:
            raise ValueError(f"{self.path}: not a UTF-8 text file ({exc.reason} at byte {exc.start} of a block); save it as UTF-8") from None

    def _text_chunks(self, chunk_size: int) -> Iterator[Chunk]:
        keys = list(self.columns)
        usecols = [self.columns[k] for k in keys]
        start = 0
        with self.path.open("r", encoding="utf-8-sig", newline="") as fh:
            for _ in range(self.first_data_line - 1):
                fh.readline()
            line_no = self.first_data_line
            while True:
                lines = list(itertools.islice(fh, chunk_size))
                if not lines:
                    break
                numbers = line_no + np.arange(len(lines))
                if min(map(len, lines)) <= 2 or not lines[-1].strip():  # a blank line is short
                    blank = np.array([not t.strip() for t in lines], dtype=bool)
                else:
                    blank = np.zeros(len(lines), dtype=bool)
                kept = lines if not blank.any() else [t for t, b in zip(lines, blank, strict=True) if not b]
                numbers = numbers[~blank]
                if kept:
                    try:
                        arr = np.loadtxt(kept, delimiter=self.delimiter, usecols=usecols, ndmin=2, dtype=float, comments=None)
                    except ValueError:
                        err = self._locate_error(lines, line_no)
                        raise (err or ValueError(f"{self.path}: unreadable data between lines {line_no} and {line_no + len(lines) - 1}")) from None
                    # numpy does not notice rows with missing or extra fields outside usecols
                    if "".join(kept).count(self.delimiter) != (len(self.header) - 1) * len(kept):
                        err = self._locate_error(lines, line_no)
                        if err is not None:  # else: quoted delimiters, the rows are fine
                            raise err
                    cols = {k: arr[:, i] for i, k in enumerate(keys)}
                    yield self._make_chunk(start, cols, numbers)
                    start += len(kept)
                line_no += len(lines)
        self.n_samples = start


# ---------------------------------------------------------------------------------------------
# TDMS
# ---------------------------------------------------------------------------------------------


def _import_optional(module: str, fmt: str):
    import importlib

    try:
        return importlib.import_module(module)
    except ImportError:
        raise ValueError(f"reading {fmt} files needs the optional package {module!r}: {DAQ_EXTRA}") from None


class TdmsReader(TimeSeriesReader):
    """NI TDMS via npTDMS, read channel slices in streaming mode."""

    format = "tdms"

    def __init__(self, path: Path, cmap: ChannelMap) -> None:
        super().__init__(path, cmap)
        nptdms = _import_optional("nptdms", "TDMS")
        try:
            self._file = nptdms.TdmsFile.open(str(path))
        except Exception as exc:  # noqa: BLE001 - npTDMS raises many kinds
            raise ValueError(f"{path}: not a readable TDMS file ({exc})") from None
        self._channels = {}
        all_names = [f"{g.name}/{c.name}" for g in self._file.groups() for c in g.channels()]
        for key, name in cmap.channels.used().items():
            self._channels[key] = self._find(name, key, all_names)
        lengths = {k: len(ch) for k, ch in self._channels.items()}
        if len(set(lengths.values())) != 1:
            detail = ", ".join(f"{cmap.channels.used()[k]}: {n}" for k, n in lengths.items())
            raise ValueError(f"{path}: the channels have different lengths ({detail})")
        self.n_samples = next(iter(lengths.values()))
        for key, ch in self._channels.items():
            if "unit_string" in ch.properties:
                _check_unit(ch.properties["unit_string"], key, cmap, f"{path}, channel {cmap.channels.used()[key]}")
        self._t0 = None

    def _find(self, name: str, key: str, all_names: list[str]):
        if "/" in name:
            g, c = name.split("/", 1)
            try:
                return self._file[g][c]
            except KeyError:
                pass
        else:
            hits = [g for g in self._file.groups() if name in [c.name for c in g.channels()]]
            if len(hits) == 1:
                return hits[0][name]
            if len(hits) > 1:
                raise ValueError(
                    f"{self.path}: channel {name!r} (channels.{key}) is in several groups "
                    f"({', '.join(g.name for g in hits)}); write it as 'group/{name}'"
                )
        raise ValueError(f"{self.path}: no channel {name!r} (channels.{key}); the file has {', '.join(all_names) or 'none'}")

    def close(self) -> None:
        self._file.close()

    def chunks(self, chunk_size: int = 200_000) -> Iterator[Chunk]:
        n = int(self.n_samples or 0)
        try:
            for s in range(0, n, chunk_size):
                e = min(n, s + chunk_size)
                cols = {}
                for k, ch in self._channels.items():
                    v = np.asarray(ch[s:e])
                    if np.issubdtype(v.dtype, np.datetime64):
                        if self._t0 is None:
                            self._t0 = np.asarray(ch[0:1])[0]
                        v = (v - self._t0) / np.timedelta64(1, "ns") * 1e-9 / self._ft  # to s, undo units.time
                    cols[k] = v
                yield self._make_chunk(s, cols, None)
        finally:
            self.close()


# ---------------------------------------------------------------------------------------------
# HDF5
# ---------------------------------------------------------------------------------------------


class Hdf5Reader(TimeSeriesReader):
    """HDF5 via h5py: one 1-D dataset per channel."""

    format = "hdf5"

    def __init__(self, path: Path, cmap: ChannelMap) -> None:
        super().__init__(path, cmap)
        h5py = _import_optional("h5py", "HDF5")
        try:
            self._file = h5py.File(str(path), "r")
        except OSError as exc:
            raise ValueError(f"{path}: not a readable HDF5 file ({exc})") from None
        self._ds = {}
        try:
            names: list[str] = []
            self._file.visititems(lambda n, o: names.append(n) if isinstance(o, h5py.Dataset) else None)
            for key, name in cmap.channels.used().items():
                obj = self._file.get(name)
                if obj is None and "/" not in name:
                    hits = [n for n in names if n.rsplit("/", 1)[-1] == name]
                    if len(hits) > 1:
                        raise ValueError(
                            f"{path}: dataset name {name!r} (channels.{key}) is ambiguous ({', '.join(hits)}); give its path"
                        )
                    obj = self._file[hits[0]] if hits else None
                if obj is None or not isinstance(obj, h5py.Dataset):
                    raise ValueError(f"{path}: no dataset {name!r} (channels.{key}); the file has {', '.join(names) or 'none'}")
                if not (obj.ndim == 1 or (obj.ndim == 2 and obj.shape[1] == 1)):
                    raise ValueError(f"{path}: dataset {name!r} (channels.{key}) must be 1-D, has shape {obj.shape}")
                self._ds[key] = obj
                for attr in ("units", "unit"):
                    if attr in obj.attrs:
                        _check_unit(obj.attrs[attr], key, cmap, f"{path}, dataset {name}")
                        break
            lengths = {k: int(d.shape[0]) for k, d in self._ds.items()}
            if len(set(lengths.values())) != 1:
                detail = ", ".join(f"{cmap.channels.used()[k]}: {n}" for k, n in lengths.items())
                raise ValueError(f"{path}: the datasets have different lengths ({detail})")
        except BaseException:
            self._file.close()
            raise
        self.n_samples = next(iter(lengths.values()))

    def chunks(self, chunk_size: int = 200_000) -> Iterator[Chunk]:
        n = int(self.n_samples or 0)
        try:
            for s in range(0, n, chunk_size):
                e = min(n, s + chunk_size)
                cols = {k: np.asarray(d[s:e]).reshape(-1) for k, d in self._ds.items()}
                yield self._make_chunk(s, cols, None)
        finally:
            self._file.close()


def open_timeseries(path: str | Path, cmap: ChannelMap) -> TimeSeriesReader:
    """A reader for ``path`` (format from the suffix), with the channels of ``cmap`` checked.

    Raises
    ------
    ValueError
        Unknown suffix, unreadable file, a channel missing, units contradicting the channel map,
        or a missing optional package (the message names the extra ``hexaload[daq]``).
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if not path.exists():
        raise ValueError(f"cannot read {path}: No such file or directory")
    if suffix in TEXT_SUFFIXES:
        return TextReader(path, cmap)
    if suffix in TDMS_SUFFIXES:
        return TdmsReader(path, cmap)
    if suffix in HDF5_SUFFIXES:
        return Hdf5Reader(path, cmap)
    allowed = ", ".join(TEXT_SUFFIXES + TDMS_SUFFIXES + HDF5_SUFFIXES)
    raise ValueError(f"{path}: unknown time-series format {suffix or '(no suffix)'!r}; allowed suffixes: {allowed}")
