"""One writer per output: an exclusive, non-blocking lock on a file in the output's work folder.

The lock is an ``flock`` on an open file: the operating system releases it when the holder
exits, however it ends (a crash or SIGKILL leaves no stale lock). A second process asking for
the same lock is refused at once with a message naming the output.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator
from pathlib import Path
from typing import IO

__all__ = ["OutputLock", "output_lock"]


class OutputLock:
    """A held lock; :meth:`release` (or leaving :func:`output_lock`) frees it.

    Parameters
    ----------
    path : pathlib.Path
        The lock file (created if needed).
    what : str
        The output it protects, for the refusal message.
    doing : str
        What the holder does (``"sampling into it"``).
    remove : bool
        Delete the lock file on :meth:`release` (a lock beside an output, not inside a work
        folder). Safe against a process that opened the file just before: it finds that its
        lock is on a deleted file and opens the path again.
    """

    def __init__(self, path: str | Path, *, what: str, doing: str = "writing it", remove: bool = False) -> None:
        self.path = Path(path)
        self.remove = remove
        self._fh: IO | None = _acquire(self.path, what, doing)

    @property
    def held(self) -> bool:
        """Whether this object still holds the lock."""
        return self._fh is not None

    def release(self) -> None:
        """Free the lock (idempotent); with ``remove``, the lock file is deleted first."""
        if self._fh is not None:
            if self.remove:
                with contextlib.suppress(OSError):
                    self.path.unlink()
            self._fh.close()
            self._fh = None


def _acquire(path: Path, what: str, doing: str) -> IO:
    path.parent.mkdir(parents=True, exist_ok=True)
    for _ in range(5):
        fh = open(path, "a+")  # noqa: SIM115 - held open while the lock is held
        try:
            _lock_file(fh)
        except OSError:
            fh.close()
            raise ValueError(f"{what}: another hexaload process is {doing} ({path} is locked)") from None
        # a holder that removes its lock file (remove=True) may have done so between our open
        # and our lock: then we hold a lock on a deleted file; open the path again
        try:
            same = os.path.samestat(os.fstat(fh.fileno()), os.stat(path))
        except OSError:
            same = False
        if same:
            return fh
        fh.close()
    raise ValueError(f"{what}: another hexaload process is {doing} ({path} keeps changing)")


def _lock_file(fh: IO) -> None:
    try:
        import fcntl
    except ImportError:  # pragma: no cover - Windows
        import msvcrt

        msvcrt.locking(fh.fileno(), msvcrt.LK_NBLCK, 1)
        return
    fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)


@contextlib.contextmanager
def output_lock(path: str | Path, *, what: str, doing: str = "writing it") -> Iterator[OutputLock]:
    """Hold the lock ``path`` for the block (see :class:`OutputLock`)."""
    lock = OutputLock(path, what=what, doing=doing)
    try:
        yield lock
    finally:
        lock.release()
