"""Sampling runs: a Latin-hypercube sample evaluated with the full model, resumable (SPEC §6).

A run writes ``OUT`` (e.g. ``train.csv``) and its metadata ``OUT.run.json``. While it runs,
the work lives in the folder ``OUT.partial/`` beside the output:

``state.json``
    What the run is: ``n``, ``seed``, ``chunk``, the rig, the index settings and the SHA-256
    of the design array the seed gives (written once, atomically, before any evaluation).
``rows.csv``
    Append-only: a header, then one line per evaluated design in sample order, in the column
    order of :data:`SAMPLE_COLUMNS` with floats at ``repr`` precision. A chunk of designs is
    appended with one ``write`` and ``fsync``'d before the next chunk is recorded as done.
``lock``
    Held (``flock``) by the running process, so two runs cannot write the same output.

Resume rule: the LHS is regenerated from the seed (the same seed gives the same designs);
``state.json`` must agree with the new request (``n``, ``seed``, rig, settings, designs
hash, and ``chunk`` if one is asked for), otherwise the run is refused with a message naming
the field. Every complete line of ``rows.csv`` is checked (sample index, genes equal to the
regenerated design bit for bit, numbers, limit name); a torn last line (no newline: the run was
killed during a write) and the rows of an incomplete chunk are dropped and evaluated again, so
a resumed run is row for row (bit for bit) the uninterrupted one: every chunk is always the same
slice ``[k * chunk, (k + 1) * chunk)`` of the sample, evaluated in one batch. When all ``n``
rows are in, ``OUT`` is written atomically, then ``OUT.run.json``, then the partial folder is
removed.
"""

from __future__ import annotations

import contextlib
import csv
import io
import json
import math
import os
import shutil
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from hexaload.io.atomic import atomic_write_text
from hexaload.io.jsonio import dumps
from hexaload.io.tables import format_number, write_csv
from hexaload.model.design import Rig
from hexaload.model.indices import LIMIT_NAMES, IndexSettings
from hexaload.model.vocabulary import GENE_NAMES, OBJECTIVES
from hexaload.runs.guard import OutputGuard, remove_stale_temporaries
from hexaload.runs.lock import OutputLock
from hexaload.runs.metadata import package_versions, sidecar_path, write_run_info
from hexaload.runs.settings import differences
from hexaload.surrogate.sampling import designs_digest, lhs_designs
from hexaload.validation import MAX_CHUNK, MAX_DESIGNS, check_int, check_seed, check_size

__all__ = [
    "DEFAULT_CHUNK",
    "OBJECTIVE_COLUMNS",
    "SAMPLE_COLUMNS",
    "STATE_FORMAT",
    "SamplingResult",
    "SamplingRun",
    "partial_dir",
    "run_info_path",
    "sample_designs",
]

#: Objective columns of a sample file (:data:`hexaload.model.vocabulary.OBJECTIVES`).
OBJECTIVE_COLUMNS: tuple[str, ...] = OBJECTIVES
#: Columns of a sample file, in order.
SAMPLE_COLUMNS: tuple[str, ...] = ("sample", *GENE_NAMES, *OBJECTIVES, "wsi_limit")
#: Designs per chunk (the unit of work, of progress and of persistence) of a new run.
DEFAULT_CHUNK = 32
#: ``format`` of ``state.json``.
STATE_FORMAT = "hexaload-sampling-state-1"
_ROWS = "rows.csv"
_STATE = "state.json"
_LOCK = "lock"


def partial_dir(out: str | Path) -> Path:
    """Working folder of a run writing ``out``: ``train.csv`` -> ``train.csv.partial``."""
    out = Path(out)
    return out.with_name(out.name + ".partial")


def run_info_path(out: str | Path) -> Path:
    """Metadata of a finished sample file: ``train.csv`` -> ``train.csv.run.json``."""
    return sidecar_path(out)


@dataclass
class SamplingResult:
    """What a sampling run did.

    Attributes
    ----------
    path : Path
        The sample file.
    n, seed, chunk : int
    resumed_rows : int
        Rows found (and kept) from an earlier, interrupted run.
    evaluated_rows : int
        Rows evaluated by this run.
    seconds : float
        Wall time of this run's evaluations.
    nan_rows : int
        Rows with a NaN objective (designs without a home pose).
    limits : dict
        Number of designs per WSI limit.
    already_complete : bool
        The output existed for the same request; nothing was done.
    """

    path: Path
    n: int
    seed: int
    chunk: int
    resumed_rows: int = 0
    evaluated_rows: int = 0
    seconds: float = 0.0
    nan_rows: int = 0
    limits: dict[str, int] = field(default_factory=dict)
    already_complete: bool = False


def _eval_chunk(task):
    start, X, rig, settings = task
    from hexaload.model.evaluate import evaluate_designs

    res = evaluate_designs(X, rig, settings, jobs=1, chunk=X.shape[0])
    return start, res


def _format_rows(start: int, X: np.ndarray, res: dict[str, np.ndarray]) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    for i in range(X.shape[0]):
        row = [str(start + i)] + [format_number(float(v), 17) for v in X[i]]
        row += [format_number(float(res[c][i]), 17) for c in OBJECTIVES]
        row.append(str(res["wsi_limit"][i]))
        w.writerow(row)
    return buf.getvalue()


def _fsync_dir(path: Path) -> None:
    with contextlib.suppress(OSError):
        fd = os.open(path, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


def _parse_float(text: str) -> float:
    x = float(text)
    if math.isinf(x):
        raise ValueError("infinite")
    return x


class SamplingRun:
    """A sampling run bound to its output file; create it with :meth:`open`.

    Attributes
    ----------
    out : Path
    n, seed, chunk : int
    designs : ndarray, shape (n, 5)
    done : int
        Rows already evaluated and persisted (resumed from ``rows.csv``).
    dropped : int
        Rows of an interrupted write (torn line, incomplete chunk) found and discarded on opening.
    """

    def __init__(self, out, n, seed, chunk, rig, settings, designs, state, done, dropped, lock_fh):
        self.out = out
        self.n, self.seed, self.chunk = n, seed, chunk
        self.rig, self.settings = rig, settings
        self.designs = designs
        self.state = state
        self.done = done
        self.dropped = dropped
        self._lock_fh = lock_fh
        self.already_complete = False
        self._guard = None

    # ------------------------------------------------------------------ opening
    @classmethod
    def open(
        cls,
        out: str | Path,
        n: int,
        seed: int,
        *,
        rig: Rig | None = None,
        settings: IndexSettings | None = None,
        chunk: int | None = None,
        overwrite: bool = False,
    ) -> SamplingRun:
        """Start a new run or pick up an interrupted one (see the module docstring).

        Raises
        ------
        ValueError
            Bad ``n``/``seed``/``chunk``; an ``out`` that is a folder; a partial run or a
            finished file for a different request (unless ``overwrite``); a corrupt
            ``rows.csv``; another process writing the same output.
        """
        out = Path(out)
        n = check_size(n, "n", MAX_DESIGNS, 200, items="designs")
        seed = check_seed(seed)
        if chunk is not None:
            chunk = check_size(chunk, "chunk", MAX_CHUNK, 200, items="designs per chunk")
        rig = Rig() if rig is None else rig
        settings = IndexSettings() if settings is None else settings
        if out.is_dir():
            raise ValueError(f"{out}: is a folder; give a file name such as {out / 'train.csv'}")
        # one writer: taken before overwrite deletes anything (re-entered if the command holds it)
        guard = OutputGuard(out, kind="sample", folder=False, replace=None, check_run_folders=False)
        try:
            run = cls._open(out, n, seed, rig, settings, chunk, overwrite)
        except BaseException:
            guard.release(failed=True)
            raise
        if run.already_complete:
            guard.release()
        else:
            run._guard = guard
        return run

    @classmethod
    def _open(cls, out: Path, n: int, seed: int, rig: Rig, settings: IndexSettings, chunk: int | None,
              overwrite: bool) -> SamplingRun:  # fmt: skip
        designs = lhs_designs(n, seed)
        request = {
            "n": n,
            "seed": seed,
            "rig": rig.model_dump(mode="json"),
            "settings": settings.model_dump(mode="json"),
            "designs_sha256": designs_digest(designs),
        }
        pdir = partial_dir(out)
        if overwrite:
            shutil.rmtree(pdir, ignore_errors=True)
        elif not pdir.exists() and out.exists():
            done_info = _finished_request(out)
            if done_info is not None and all(done_info.get(k) == v for k, v in request.items()):
                run = cls(out, n, seed, done_info.get("chunk", chunk or DEFAULT_CHUNK), rig, settings, designs,
                          done_info, n, 0, None)  # fmt: skip
                run.already_complete = True
                return run
            raise ValueError(
                f"{out} exists and was not made by this request (n={n}, seed={seed}, this rig and settings); "
                "pass overwrite=True to replace it or choose another output file"
            )
        pdir.mkdir(parents=True, exist_ok=True)
        lock_fh = OutputLock(pdir / _LOCK, what=str(out), doing="sampling into it")
        try:
            remove_stale_temporaries(pdir, folder=True)  # a killed run's, now that the lock is ours
            state_path = pdir / _STATE
            if state_path.exists():
                state = _read_state(state_path)
                for key, value in request.items():
                    if state.get(key) != value:
                        raise ValueError(_mismatch_message(out, key, state.get(key), value))
                if chunk is not None and state.get("chunk") != chunk:
                    raise ValueError(
                        f"{out}: the interrupted run uses chunk={state.get('chunk')}, not {chunk}; resume without "
                        "chunk (or with the same value), or pass overwrite=True to start again"
                    )
                chunk = int(state["chunk"])
            else:
                chunk = DEFAULT_CHUNK if chunk is None else chunk
                state = {"format": STATE_FORMAT, **request, "chunk": chunk, "columns": list(SAMPLE_COLUMNS),
                         "versions": package_versions()}  # fmt: skip
                (pdir / _ROWS).unlink(missing_ok=True)
                atomic_write_text(state_path, dumps(state, indent=2) + "\n")
                _fsync_dir(pdir)
            done, dropped = _recover_rows(pdir / _ROWS, designs, chunk)
        except BaseException:
            lock_fh.release()
            raise
        return cls(out, n, seed, chunk, rig, settings, designs, state, done, dropped, lock_fh)

    # ------------------------------------------------------------------ running
    def run(self, *, jobs: int = 1, scheduler=None, on_progress: Callable[[int], None] | None = None,
            command: str = "sample", extra_config: dict[str, Any] | None = None) -> SamplingResult:  # fmt: skip
        """Evaluate the remaining chunks in ``jobs`` processes (or on ``scheduler``, see
        :mod:`hexaload.execution`), then write the output.

        The chunks are persisted in sample order as they come back (the workers return
        arrays; only this process writes files). ``on_progress(k)`` is called after each chunk
        of ``k`` designs has been persisted (an exception raised by it stops the run; what was
        persisted stays and can be resumed).
        """
        result = SamplingResult(self.out, self.n, self.seed, self.chunk, resumed_rows=self.done)
        if self.already_complete:
            result.already_complete = True
            result.resumed_rows = 0
            summary = (self.state or {}).get("summary", {})
            result.nan_rows = int(summary.get("nan_rows", 0))
            result.limits = dict(summary.get("wsi_limits", {}))
            return result
        from hexaload.execution import map_tasks

        check_int(jobs, "jobs", 1)
        pdir = partial_dir(self.out)
        tasks = [
            (s, self.designs[s : s + self.chunk], self.rig, self.settings) for s in range(self.done, self.n, self.chunk)
        ]
        t0 = time.perf_counter()
        try:
            with open(pdir / _ROWS, "a", encoding="utf-8", newline="") as fh:

                def persist(_task, res) -> None:
                    start, cols = res
                    k = len(cols["wsi_deg"])
                    fh.write(_format_rows(start, self.designs[start : start + k], cols))
                    fh.flush()
                    os.fsync(fh.fileno())
                    self.done = start + k
                    result.evaluated_rows += k
                    if on_progress is not None:
                        on_progress(k)

                names = [f"designs {s}-{min(s + self.chunk, self.n) - 1}" for s, *_ in tasks]
                map_tasks(_eval_chunk, tasks, jobs=jobs, scheduler=scheduler, on_done=persist, names=names)
            result.seconds = time.perf_counter() - t0
            self._finish(result, command, extra_config or {})
        finally:
            self.close()
        return result

    def close(self) -> None:
        """Release the locks (the partial folder stays if the run is not finished)."""
        if self._lock_fh is not None:
            self._lock_fh.release()
            self._lock_fh = None
        guard = getattr(self, "_guard", None)
        if guard is not None:
            guard.release()
            self._guard = None

    def _finish(self, result: SamplingResult, command: str, extra: dict[str, Any]) -> None:
        pdir = partial_dir(self.out)
        cols = _read_rows(pdir / _ROWS, self.n)
        nan = np.zeros(self.n, dtype=bool)
        for c in OBJECTIVES:
            nan |= np.isnan(cols[c])
        limits = {name: int(np.count_nonzero(cols["wsi_limit"] == name)) for name in LIMIT_NAMES}
        result.nan_rows = int(nan.sum())
        result.limits = {k: v for k, v in limits.items() if v}
        write_csv(self.out, cols)
        config = {
            **extra,
            "out": str(self.out),
            "n": self.n,
            "seed": self.seed,
            "chunk": self.chunk,
            "rig": self.state["rig"],
            "settings": self.state["settings"],
            "designs_sha256": self.state["designs_sha256"],
            "sampler": "scipy.stats.qmc.LatinHypercube(d=5, seed=seed).random(n), scaled to GENE_BOUNDS",
            "columns": list(SAMPLE_COLUMNS),
            "summary": {
                "nan_rows": result.nan_rows,
                "nan_samples": np.flatnonzero(nan).tolist(),
                "wsi_limits": result.limits,
                "resumed_rows": result.resumed_rows,
                "evaluated_rows": result.evaluated_rows,
                "seconds_this_run": round(result.seconds, 3),
            },
        }
        write_run_info(self.out.absolute().parent, command=command, config=config, seed=self.seed,
                       filename=run_info_path(self.out).name)  # fmt: skip
        self.close()
        shutil.rmtree(pdir, ignore_errors=True)


def sample_designs(
    out: str | Path,
    n: int,
    seed: int,
    *,
    rig: Rig | None = None,
    settings: IndexSettings | None = None,
    jobs: int = 1,
    scheduler=None,
    chunk: int | None = None,
    overwrite: bool = False,
    on_progress: Callable[[int], None] | None = None,
) -> SamplingResult:
    """Open (or resume) and run a sampling run in one call; see :class:`SamplingRun`."""
    run = SamplingRun.open(out, n, seed, rig=rig, settings=settings, chunk=chunk, overwrite=overwrite)
    return run.run(jobs=jobs, scheduler=scheduler, on_progress=on_progress)


# ---------------------------------------------------------------------------------------------
# the partial folder


def _read_state(path: Path) -> dict[str, Any]:
    try:
        state = json.loads(path.read_text(encoding="utf-8"))
    except json.JSONDecodeError as exc:
        raise ValueError(f"{path}: malformed JSON ({exc}); pass overwrite=True to start again") from None
    if state.get("format") != STATE_FORMAT:
        raise ValueError(f"{path}: not a hexaload sampling state (format {state.get('format')!r}, expected {STATE_FORMAT})")
    if not isinstance(state.get("chunk"), int) or state["chunk"] < 1:
        raise ValueError(f"{path}: chunk must be a positive integer, got {state.get('chunk')!r}")
    return state


def _finished_request(out: Path) -> dict[str, Any] | None:
    try:
        info = json.loads(run_info_path(out).read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError):
        return None
    cfg = info.get("config", {})
    return cfg if isinstance(cfg, dict) else None


def _mismatch_message(out: Path, key: str, old: Any, new: Any) -> str:
    what = {"designs_sha256": "designs (the LHS the seed gives, e.g. another scipy version)"}.get(key, key)
    detail = "; ".join(differences(old, new))
    return (
        f"{out}: an interrupted run with a different {what} is in {partial_dir(out)} ({detail}); "
        "resume it with the same settings, or pass overwrite=True to start again"
    )


def _recover_rows(path: Path, designs: np.ndarray, chunk: int) -> tuple[int, int]:
    """Check ``rows.csv``, cut it to its last complete chunk; return (rows kept, rows dropped)."""
    n = designs.shape[0]
    header = ",".join(SAMPLE_COLUMNS) + "\n"
    if not path.exists():
        with open(path, "w", encoding="utf-8", newline="") as fh:
            fh.write(header)
            fh.flush()
            os.fsync(fh.fileno())
        _fsync_dir(path.parent)
        return 0, 0
    data = path.read_bytes()
    if not data.startswith(header.encode()):
        if header.encode().startswith(data):  # killed while writing the header
            path.write_bytes(header.encode())
            return 0, 0
        raise ValueError(f"{path}, line 1: not the expected header {header.strip()!r}; pass overwrite=True to start again")
    offsets = [len(header)]  # byte offset after each complete row
    rows = 0
    pos = len(header)
    torn = 0
    while pos < len(data):
        end = data.find(b"\n", pos)
        if end < 0:
            torn = 1  # the last line has no newline: an interrupted write
            break
        line = data[pos:end].decode("utf-8")
        _check_row(path, rows + 2, rows, line, designs)
        rows += 1
        pos = end + 1
        offsets.append(pos)
    if rows > n:
        raise ValueError(f"{path}: {rows} rows for a run of n={n}; pass overwrite=True to start again")
    keep = rows if rows == n else (rows // chunk) * chunk
    if keep != rows or torn:
        with open(path, "r+b") as fh:
            fh.truncate(offsets[keep])
            fh.flush()
            os.fsync(fh.fileno())
    return keep, rows - keep + torn


def _check_row(path: Path, lineno: int, i: int, line: str, designs: np.ndarray) -> None:
    fields = next(csv.reader([line]))
    where = f"{path}, line {lineno}"
    if len(fields) != len(SAMPLE_COLUMNS):
        raise ValueError(f"{where}: {len(fields)} fields, expected {len(SAMPLE_COLUMNS)}; pass overwrite=True to start again")
    if fields[0] != str(i):
        raise ValueError(f"{where}: sample index {fields[0]!r}, expected {i}; pass overwrite=True to start again")
    try:
        genes = [float(v) for v in fields[1:6]]
        for v in fields[6:9]:
            _parse_float(v)
    except ValueError:
        raise ValueError(f"{where}: a value is not a number; pass overwrite=True to start again") from None
    if genes != designs[i].tolist():
        raise ValueError(f"{where}: the genes differ from design {i} of the seed's LHS; pass overwrite=True to start again")
    if fields[9] not in LIMIT_NAMES:
        raise ValueError(f"{where}: unknown wsi_limit {fields[9]!r}; pass overwrite=True to start again")


def _read_rows(path: Path, n: int) -> dict[str, np.ndarray]:
    with open(path, encoding="utf-8", newline="") as fh:
        reader = csv.reader(fh)
        next(reader)
        rows = list(reader)
    if len(rows) != n:
        raise ValueError(f"{path}: {len(rows)} rows, expected {n}")
    cols: dict[str, Any] = {"sample": np.array([int(r[0]) for r in rows], dtype=int)}
    for j, g in enumerate(GENE_NAMES):
        cols[g] = np.array([float(r[1 + j]) for r in rows])
    for j, c in enumerate(OBJECTIVES):
        cols[c] = np.array([float(r[6 + j]) for r in rows])
    cols["wsi_limit"] = np.array([r[9] for r in rows], dtype=object)
    return cols
