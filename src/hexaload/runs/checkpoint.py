"""NSGA-II checkpoints: the :class:`~hexaload.optimisation.nsga2.AlgorithmState` on disk.

``checkpoint/state.json`` (format tag, generation, evaluations, generator state, the run's
settings, the population file and its SHA-256) and ``checkpoint/population_NNNN.npz`` (the
population arrays; no pickle). The state file is written after the population file, both by
atomic rename, so a reader sees either the previous checkpoint or the new one.
"""

from __future__ import annotations

import hashlib
import io
import re
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from hexaload.io.atomic import atomic_write_bytes, atomic_write_text
from hexaload.io.jsonio import dumps, read_json
from hexaload.optimisation.nsga2 import AlgorithmState
from hexaload.runs.metadata import now
from hexaload.validation import plain

_POPULATION_FILE = re.compile(r"population_\d{4,}\.npz")

__all__ = ["CHECKPOINT_FORMAT", "CHECKPOINT_VERSION", "Checkpoint", "load_checkpoint", "write_checkpoint"]

#: Format tag and version written into ``checkpoint/state.json``.
CHECKPOINT_FORMAT = "hexaload.nsga2-checkpoint"
CHECKPOINT_VERSION = 1


@dataclass(frozen=True)
class Checkpoint:
    """A loaded checkpoint: ``state`` (the JSON) and ``arrays`` (the npz contents)."""

    state: dict[str, Any]
    arrays: dict[str, np.ndarray]

    @property
    def generation(self) -> int:
        """Completed generations."""
        return int(self.state["generation"])

    @property
    def completed(self) -> bool:
        """The run had reached its ``n_gen`` when this checkpoint was written."""
        return bool(self.state.get("completed"))

    @property
    def config(self) -> dict[str, Any]:
        """The settings of the run that wrote it."""
        return self.state["config"]

    def algorithm_state(self) -> AlgorithmState:
        """The state to restore an NSGA-II run from."""
        return AlgorithmState(
            generation=self.generation, n_eval=int(self.state["n_eval"]), rng=self.state["rng"], arrays=self.arrays
        )


def _npz_bytes(arrays: Mapping[str, np.ndarray]) -> bytes:
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    return buf.getvalue()


def load_checkpoint(run_dir: str | Path) -> Checkpoint | None:
    """Read ``checkpoint/state.json`` and its population file (None when there is none).

    Raises
    ------
    ValueError
        A malformed or inconsistent checkpoint (wrong format tag, missing or altered npz).
    """
    ck = Path(run_dir) / "checkpoint"
    state_path = ck / "state.json"
    if not state_path.exists():
        return None
    state = read_json(state_path, missing=f"{state_path}: no such file")
    if not isinstance(state, dict) or state.get("format") != CHECKPOINT_FORMAT or state.get("version") != CHECKPOINT_VERSION:
        doc = state if isinstance(state, dict) else {}
        raise ValueError(
            f"{state_path}: not a {CHECKPOINT_FORMAT} v{CHECKPOINT_VERSION} checkpoint "
            f"(format {doc.get('format')!r}, version {doc.get('version')!r})"
        )
    _check_state(state, state_path)
    npz_path = ck / state["population_file"]
    try:
        data = npz_path.read_bytes()
    except OSError as exc:
        raise ValueError(f"{npz_path}: cannot read the checkpoint population: {exc.strerror}") from None
    if hashlib.sha256(data).hexdigest() != state["population_sha256"]:
        raise ValueError(f"{npz_path}: content does not match the checksum in {state_path}")
    try:
        with np.load(io.BytesIO(data), allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
    except Exception as exc:  # noqa: BLE001 - BadZipFile, ValueError, EOFError, OSError: all mean a damaged file
        raise ValueError(f"{npz_path}: not a readable .npz population file ({type(exc).__name__}: {exc})") from None
    _check_arrays(arrays, npz_path)
    return Checkpoint(state=state, arrays=arrays)


def _check_state(state: dict[str, Any], path: Path) -> None:
    """Refuse a ``state.json`` whose fields have the wrong types or values (ValueError naming it)."""

    def bad(key: str, what: str) -> ValueError:
        return ValueError(f"{path}: {key} must be {what}, got {plain(state.get(key))}")

    for key, low in (("generation", 1), ("n_eval", 0)):
        v = state.get(key)
        if not isinstance(v, int) or isinstance(v, bool) or v < low:
            raise bad(key, f"an integer >= {low}")
    if not isinstance(state.get("completed", False), bool):
        raise bad("completed", "true or false")
    name = state.get("population_file")
    if not isinstance(name, str) or not _POPULATION_FILE.fullmatch(name):
        raise bad("population_file", "a file name population_NNNN.npz")
    digest = state.get("population_sha256")
    if not isinstance(digest, str) or not re.fullmatch(r"[0-9a-f]{64}", digest):
        raise bad("population_sha256", "a SHA-256 digest (64 hex digits)")
    for key in ("rng", "config"):
        if not isinstance(state.get(key), dict):
            raise ValueError(f"{path}: {key} must be a JSON object, got {type(state.get(key)).__name__}")


def _check_arrays(arrays: dict[str, np.ndarray], path: Path) -> None:
    """Refuse a population whose arrays are missing, of the wrong shape or not finite."""
    for key in ("X", "F"):
        if key not in arrays:
            raise ValueError(f"{path}: no array {key!r} (arrays: {', '.join(sorted(arrays)) or 'none'})")
    X = arrays["X"]
    if X.ndim != 2 or X.shape[0] == 0 or X.dtype.kind not in "fi" or not np.all(np.isfinite(X)):
        raise ValueError(f"{path}: X must be a non-empty 2-D array of finite numbers, got shape {X.shape}, dtype {X.dtype}")
    for key in ("F", "G", "H"):
        a = arrays.get(key)
        if a is not None and (a.ndim != 2 or a.shape[0] != X.shape[0] or a.dtype.kind not in "fi"):
            raise ValueError(f"{path}: {key} must be a 2-D numeric array of {X.shape[0]} rows, got shape {a.shape}")


def write_checkpoint(run_dir: str | Path, state: AlgorithmState, config: Mapping[str, Any], *, completed: bool) -> None:
    """Write the checkpoint of ``state`` (population file first, then ``state.json``)."""
    ck = Path(run_dir) / "checkpoint"
    data = _npz_bytes(state.arrays)
    name = f"population_{state.generation:04d}.npz"
    atomic_write_bytes(ck / name, data)
    doc = {
        "format": CHECKPOINT_FORMAT,
        "version": CHECKPOINT_VERSION,
        "generation": state.generation,
        "n_eval": int(state.n_eval),
        "completed": bool(completed),
        "rng": state.rng,
        "population_file": name,
        "population_sha256": hashlib.sha256(data).hexdigest(),
        "config": config,
        "written": now(),
    }
    atomic_write_text(ck / "state.json", dumps(doc, indent=1) + "\n")
    for old in ck.glob("population_*.npz"):
        if old.name != name:
            old.unlink(missing_ok=True)
