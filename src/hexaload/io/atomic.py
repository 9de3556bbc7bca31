"""Atomic file writes: write to a temporary file in the same folder, then rename.

A reader never sees a half-written file, and an interrupted run leaves either the old file or
the new one.

Temporaries are hidden and marked as hexaload's: ``.<name>.<8 random>.hexaload.tmp`` beside the
file ``<name>`` being written (:func:`atomic_path`), ``.<name>.<8 random>.hexaload.staging``
beside the folder ``<name>`` (:func:`staged_dir`). A process killed in the middle of a write
(SIGKILL) leaves one behind; :func:`temporary_target` recognises them, and the next writer that
holds the output's lock removes them (:mod:`hexaload.runs.guard`).
"""

from __future__ import annotations

import contextlib
import os
import re
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path

__all__ = [
    "STAGING_SUFFIX",
    "TEMP_SUFFIX",
    "atomic_path",
    "atomic_write_bytes",
    "atomic_write_text",
    "save_figure",
    "staged_dir",
    "temporary_target",
]

#: Suffix of the temporary file of an atomic write (after the 8 random characters of ``mkstemp``).
TEMP_SUFFIX = ".hexaload.tmp"
#: Suffix of the staging folder of :func:`staged_dir`.
STAGING_SUFFIX = ".hexaload.staging"
# tempfile's random part: 8 characters of a-z, 0-9 and "_"
_TEMPORARY = re.compile(
    r"^\.(?P<target>.+)\.[a-z0-9_]{8}(?:" + re.escape(TEMP_SUFFIX) + "|" + re.escape(STAGING_SUFFIX) + r")$"
)


def temporary_target(name: str) -> str | None:
    """The name of the file or folder whose temporary is called ``name``, or None.

    ``".front.csv.k2x9_a0b.hexaload.tmp"`` → ``"front.csv"``; a name of any other form (a
    temporary of another program, a hexaload file) → None.
    """
    m = _TEMPORARY.match(name)
    return m.group("target") if m else None


@contextlib.contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """Yield a temporary path next to ``path``; on success it replaces ``path`` atomically.

    On an exception the temporary file is removed and ``path`` is left untouched.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=TEMP_SUFFIX, dir=path.parent)
    os.close(fd)
    tmp_path = Path(tmp)
    try:
        yield tmp_path
        # mkstemp creates 0600; give the file the permissions a plain open() would
        os.chmod(tmp_path, 0o666 & ~_umask())
        os.replace(tmp_path, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            tmp_path.unlink()
        raise


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def atomic_write_bytes(path: str | Path, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically (fsync'd before the rename)."""
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
    return Path(path)


def atomic_write_text(path: str | Path, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    return atomic_write_bytes(path, text.encode("utf-8"))


def save_figure(fig, path: str | Path, *, close: bool = True, **kwargs) -> Path:
    """Save a matplotlib figure atomically; the format follows the suffix (png, svg, pdf).

    The figure is closed afterwards (``close=False`` keeps it open), also when saving fails,
    so that writers never leave figures in pyplot's registry. The backend is not touched.
    """
    path = Path(path)
    kwargs.setdefault("dpi", 150)
    kwargs.setdefault("bbox_inches", "tight")
    try:
        with atomic_path(path) as tmp:
            fig.savefig(tmp, format=path.suffix.lstrip(".") or "png", **kwargs)
    finally:
        if close:
            import matplotlib.pyplot as plt

            plt.close(fig)
    return path


@contextlib.contextmanager
def staged_dir(out: str | Path) -> Iterator[Path]:
    """Yield an empty staging folder; on success its files are moved into ``out``.

    Every file is written into a temporary sibling folder first. Only when the block finishes
    without an exception are the files moved (each by an atomic rename) into ``out``, which is
    created if needed; files of ``out`` that the run does not produce are left alone. On an
    exception the staging folder is deleted and ``out`` is untouched.
    """
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ValueError(f"{out}: exists and is not a folder")
    parent = out.absolute().parent
    parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.", suffix=STAGING_SUFFIX, dir=parent))
    try:
        yield tmp
        out.mkdir(parents=True, exist_ok=True)
        for item in sorted(tmp.iterdir()):
            os.replace(item, out / item.name)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
