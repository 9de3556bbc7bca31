"""JSON files: one reader with clear errors, one strict writer, and one conversion of hexaload's
values to JSON.

:func:`to_jsonable` is the single place that decides how numpy arrays and scalars, pydantic
models, paths and tuples become JSON; :func:`json_default` is the same as a ``default=`` hook
of :func:`json.dumps`. :func:`dumps` is the one way hexaload writes JSON (files and ``--json``
output): strict JSON, so a non-finite number is written as ``null``, never as ``NaN`` or
``Infinity`` (which standard JSON parsers refuse).
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

from hexaload.io.text import read_text

__all__ = ["dumps", "json_default", "read_json", "strict_json", "to_jsonable"]


def json_default(obj: Any) -> Any:
    """``default=`` hook of :func:`json.dumps` for numpy values, pydantic models and paths."""
    if hasattr(obj, "model_dump"):
        return obj.model_dump(mode="json")
    if hasattr(obj, "tolist"):
        return obj.tolist()
    if isinstance(obj, Path):
        return str(obj)
    raise TypeError(f"not JSON serialisable: {type(obj).__name__}")


def to_jsonable(obj: Any) -> Any:
    """``obj`` with every pydantic model, numpy value, path and tuple turned into plain JSON types."""
    if hasattr(obj, "model_dump"):
        return obj.model_dump(mode="json")
    if isinstance(obj, dict):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, Path):
        return str(obj)
    if hasattr(obj, "tolist"):
        return obj.tolist()
    return obj


def strict_json(obj: Any, *, fallback: Any = json_default) -> Any:
    """``obj`` as plain JSON types (:func:`to_jsonable`) with every non-finite float as None.

    ``fallback(value)`` converts what is none of those (default :func:`json_default`, which
    raises TypeError; ``str`` records the text).
    """
    obj = to_jsonable(obj)
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {str(k): strict_json(v, fallback=fallback) for k, v in obj.items()}
    if isinstance(obj, list):
        return [strict_json(v, fallback=fallback) for v in obj]
    if isinstance(obj, str | int | bool) or obj is None:
        return obj
    return strict_json(fallback(obj), fallback=fallback)


def dumps(obj: Any, *, indent: int | None = 2, sort_keys: bool = False, fallback: Any = json_default) -> str:
    """Strict JSON text of ``obj``: non-finite numbers become ``null`` (see :func:`strict_json`)."""
    return json.dumps(strict_json(obj, fallback=fallback), indent=indent, sort_keys=sort_keys, allow_nan=False)


def read_json(path: str | Path, *, missing: str) -> Any:
    """The content of a JSON file; ValueError with ``missing`` when there is no such file, and
    one naming the file when it is not UTF-8 or malformed (with the parser's position)."""
    path = Path(path)
    if not path.exists():
        raise ValueError(missing)
    text = read_text(path, what="JSON file")
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise ValueError(f"{path}: malformed JSON: {exc}") from None
    except RecursionError:
        raise ValueError(f"{path}: malformed JSON: nested too deeply") from None
