"""Run-folder metadata: every run folder records its command, config, seed and versions.

``run.json`` in a folder, or ``<file>.run.json`` beside a single-file output (a side-car).
"""

from __future__ import annotations

import platform
import sys
from datetime import UTC, datetime
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path
from typing import Any

from hexaload.io.atomic import atomic_write_text
from hexaload.io.jsonio import dumps, read_json, to_jsonable

__all__ = [
    "RUN_INFO",
    "note_resume",
    "now",
    "package_versions",
    "read_run_info",
    "sidecar_path",
    "write_run_info",
    "write_sidecar_info",
]

#: File name of the metadata in a run folder.
RUN_INFO = "run.json"

_PACKAGES = ("hexaload", "numpy", "scipy", "pymoo", "matplotlib", "pydantic", "SALib", "threadpoolctl")


def now() -> str:
    """The current UTC time as recorded in run files (ISO 8601, seconds)."""
    return datetime.now(UTC).isoformat(timespec="seconds")


def package_versions() -> dict[str, str]:
    """Versions of Python and of the packages the results depend on."""
    out = {"python": sys.version.split()[0], "platform": platform.platform()}
    for name in _PACKAGES:
        try:
            out[name] = version(name)
        except PackageNotFoundError:
            out[name] = "not installed"
    return out


def write_run_info(
    run_dir: str | Path, *, command: str, config: dict[str, Any], seed: int | None, filename: str = RUN_INFO
) -> Path:
    """Write ``run.json`` (command, config, seed, versions, time, argv) into ``run_dir``.

    ``filename`` names the file instead (e.g. ``plan.csv.run.json`` beside a single output).
    """
    run_dir = Path(run_dir)
    info = {
        "command": command,
        "seed": seed,
        "config": to_jsonable(config),
        "versions": package_versions(),
        "argv": sys.argv,
        "created": now(),
    }
    return atomic_write_text(run_dir / filename, dumps(info, indent=2) + "\n")


def read_run_info(run_dir: str | Path) -> dict[str, Any]:
    """Read ``run.json`` of a run folder (ValueError when missing or malformed)."""
    path = Path(run_dir) / RUN_INFO
    return read_json(path, missing=f"{path}: no run metadata (is {run_dir} a hexaload run folder?)")


def note_resume(run_dir: str | Path, **record: Any) -> None:
    """Append a resume record (with the time) to ``run.json``; the creation record is kept.

    Keys of ``record`` that name top-level config entries (e.g. ``n_gen``) also update them.
    """
    run_dir = Path(run_dir)
    try:
        info = read_run_info(run_dir)
    except ValueError:
        return
    info.setdefault("resumed", []).append({**record, "time": now()})
    for key, value in record.items():
        if key in info.get("config", {}):
            info["config"][key] = value
    atomic_write_text(run_dir / RUN_INFO, dumps(info, indent=2) + "\n")


def sidecar_path(path: str | Path) -> Path:
    """Metadata file of a single-file output: ``plan.csv`` -> ``plan.csv.run.json``."""
    path = Path(path)
    return path.with_name(path.name + ".run.json")


def write_sidecar_info(path: str | Path, *, command: str, config: dict[str, Any], seed: int | None) -> Path:
    """Write the run metadata of a single-file output next to it (``<file>.run.json``)."""
    target = sidecar_path(path)
    return write_run_info(target.parent, command=command, config=config, seed=seed, filename=target.name)
