"""JSON files: one reader with clear errors, and one conversion of hexaload's values to JSON.

:func:`to_jsonable` is the single place that decides how numpy arrays and scalars, pydantic
models, paths and tuples become JSON; :func:`json_default` is the same as a ``default=`` hook
of :func:`json.dumps`.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

__all__ = ["json_default", "read_json", "to_jsonable"]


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


def read_json(path: str | Path, *, missing: str) -> Any:
    """The content of a JSON file; ValueError with ``missing`` when there is no such file and
    with the parser's position when it is malformed."""
    path = Path(path)
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ValueError(missing) from None
    except json.JSONDecodeError as exc:
        raise ValueError(f"{path}: malformed JSON: {exc}") from None
