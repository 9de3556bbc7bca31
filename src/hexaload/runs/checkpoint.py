"""NSGA-II checkpoints: the :class:`~hexaload.optimisation.nsga2.AlgorithmState` on disk.

``checkpoint/state.json`` (format tag, generation, evaluations, generator state, the run's
settings, the population file and its SHA-256) and ``checkpoint/population_NNNN.npz`` (the
population arrays; no pickle). The state file is written after the population file, both by
atomic rename, so a reader sees either the previous checkpoint or the new one.
"""

from __future__ import annotations

import hashlib
import io
import json
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from hexaload.io.atomic import atomic_write_bytes, atomic_write_text
from hexaload.optimisation.nsga2 import AlgorithmState
from hexaload.runs.metadata import now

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
    try:
        state = json.loads(state_path.read_text(encoding="utf-8"))
    except json.JSONDecodeError as exc:
        raise ValueError(f"{state_path}: malformed JSON: {exc}") from None
    if state.get("format") != CHECKPOINT_FORMAT or state.get("version") != CHECKPOINT_VERSION:
        raise ValueError(
            f"{state_path}: not a {CHECKPOINT_FORMAT} v{CHECKPOINT_VERSION} checkpoint "
            f"(format {state.get('format')!r}, version {state.get('version')!r})"
        )
    npz_path = ck / state["population_file"]
    try:
        data = npz_path.read_bytes()
    except OSError as exc:
        raise ValueError(f"{npz_path}: cannot read the checkpoint population: {exc.strerror}") from None
    if hashlib.sha256(data).hexdigest() != state["population_sha256"]:
        raise ValueError(f"{npz_path}: content does not match the checksum in {state_path}")
    with np.load(io.BytesIO(data), allow_pickle=False) as z:
        arrays = {k: z[k] for k in z.files}
    return Checkpoint(state=state, arrays=arrays)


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
    atomic_write_text(ck / "state.json", json.dumps(doc, indent=1) + "\n")
    for old in ck.glob("population_*.npz"):
        if old.name != name:
            old.unlink(missing_ok=True)
