"""One entry point for every export format: :func:`write_export`."""

from __future__ import annotations

from pathlib import Path

from hexaload.export.cad import CAD_FORMATS, write_cad
from hexaload.export.mjcf import write_mjcf
from hexaload.export.rig import RigPose
from hexaload.validation import check_option

__all__ = ["FORMATS", "check_format", "write_export"]

#: The formats of :func:`write_export`.
FORMATS: tuple[str, ...] = ("mjcf",) + CAD_FORMATS


def check_format(file_format: str) -> str:
    """``file_format`` if it is one of :data:`FORMATS` (ParameterError otherwise)."""
    return check_option(file_format, "file_format", FORMATS)


def write_export(rp: RigPose, out: str | Path, file_format: str) -> Path:
    """Write the rig at a pose as ``file_format`` (one of :data:`FORMATS`) to ``out``, atomically.

    ``mjcf``: :func:`~hexaload.export.mjcf.write_mjcf`; ``gltf``, ``stl``, ``step``:
    :func:`~hexaload.export.cad.write_cad` (STEP needs the ``[cad]`` extra).
    """
    check_format(file_format)
    if file_format == "mjcf":
        return write_mjcf(rp, out)
    return write_cad(rp, out, file_format)
