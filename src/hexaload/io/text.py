"""The one reader of text files: UTF-8 with or without a byte-order mark, errors naming the file.

Spreadsheet programs (Excel's "CSV UTF-8") write a byte-order mark at the start of a file;
it is accepted and removed. A file that is not UTF-8 is refused with the file, the byte offset
and what to do; a file that cannot be read with the operating system's reason.
"""

from __future__ import annotations

import codecs
from pathlib import Path

__all__ = ["decode_text", "read_text"]


def decode_text(data: bytes, path: str | Path) -> str:
    """``data`` decoded as UTF-8 (a leading byte-order mark removed).

    Raises
    ------
    ValueError
        ``data`` is not UTF-8; the message names ``path`` and the offset of the first bad byte.
    """
    if data.startswith(codecs.BOM_UTF8):
        data = data[len(codecs.BOM_UTF8):]
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        raise ValueError(
            f"{path}: not a UTF-8 text file (byte {exc.start} on line {line} is {data[exc.start:exc.start + 1]!r}); "
            "save it as UTF-8"
        ) from None


def read_text(path: str | Path, *, what: str = "file") -> str:
    """The text of a UTF-8 file (see :func:`decode_text`).

    Parameters
    ----------
    path : path
    what : str
        What the file is, for the message when it cannot be read (``"config file"``).

    Raises
    ------
    ValueError
        The file cannot be read (missing, a folder, no permission) or is not UTF-8.
    """
    path = Path(path)
    try:
        data = path.read_bytes()
    except IsADirectoryError:
        raise ValueError(f"cannot read {path} ({what}): it is a folder, not a file") from None
    except FileNotFoundError:
        raise ValueError(f"cannot read {path} ({what}): no such file") from None
    except OSError as exc:
        raise ValueError(f"cannot read {path} ({what}): {exc.strerror or exc}") from None
    return decode_text(data, path)
