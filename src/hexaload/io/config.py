"""Configuration files: TOML tables into validated pydantic models, with clear errors.

Every reader here turns a problem into a ``ValueError`` that names the file, the table or key,
what is allowed and what was given; unknown keys are errors, never ignored.

Types are strict (:func:`check_strict_types`): a TOML string is never read as a number
(``base_radius = "600"`` is refused; write ``600``), a boolean is never a number and a number
never a boolean; an integer is accepted where a real number is expected. :func:`build_model`
applies the check to every model it builds; :class:`StrictTypes` is the same check as a pydantic
mix-in for a model that is also built from Python mappings (``class Rig(StrictTypes, BaseModel)``).
"""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any

from pydantic import BaseModel, ValidationError, model_validator

from hexaload.io.text import read_text

__all__ = ["StrictTypes", "build_model", "check_strict_types", "format_validation_error", "read_toml_table"]


def format_validation_error(exc: ValidationError) -> str:
    """A one-line-per-problem message from a pydantic error, without pydantic's boilerplate."""
    lines = []
    for err in exc.errors():
        msg = str(err.get("msg", ""))
        msg = msg.removeprefix("Value error, ")
        loc = ".".join(str(x) for x in err.get("loc", ()))
        if err.get("type") == "extra_forbidden":
            msg = f"unknown parameter {loc!r}"
        elif loc and not msg.startswith(loc):
            msg = f"{loc}: {msg}"
        lines.append(msg)
    return "; ".join(lines)


def read_toml_table(path: str | Path | None, table: str, *, required: bool = False) -> dict[str, Any]:
    """The ``[table]`` of a TOML file as a dict.

    An absent ``path`` (None) gives ``{}``; so does a file without the table unless
    ``required``, in which case that is an error naming the tables present.
    """
    if path is None:
        return {}
    path = Path(path)
    text = read_text(path, what="config file")
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"{path}: malformed TOML: {exc}") from None
    if table not in doc:
        if required:
            raise ValueError(f"{path}: no [{table}] table found (tables present: {', '.join(doc) or 'none'})")
        return {}
    data = doc[table]
    if not isinstance(data, dict):
        raise ValueError(f"{path}: '{table}' must be a table, got {type(data).__name__}")
    return dict(data)


def _kinds(annotation: Any) -> set[str]:
    """The scalar kinds an annotation admits: ``"bool"``, ``"int"``, ``"float"``, ``"str"``, ``"other"``."""
    import types
    import typing

    if annotation is bool:
        return {"bool"}
    if annotation is int:
        return {"int"}
    if annotation is float:
        return {"float"}
    if annotation is str:
        return {"str"}
    if annotation is type(None):
        return {"none"}
    origin = typing.get_origin(annotation)
    if origin is typing.Annotated:
        return _kinds(typing.get_args(annotation)[0])
    if origin in (typing.Union, types.UnionType):
        out: set[str] = set()
        for arg in typing.get_args(annotation):
            out |= _kinds(arg)
        return out
    if origin is typing.Literal:
        return {type(a).__name__ for a in typing.get_args(annotation)}
    return {"other"}


def _item_kinds(annotation: Any) -> set[str] | None:
    """Kinds of the items of a list/tuple annotation (None when it is no sequence of scalars)."""
    import typing

    origin = typing.get_origin(annotation)
    if origin in (list, tuple):
        out: set[str] = set()
        for arg in typing.get_args(annotation):
            if arg is not Ellipsis:
                out |= _kinds(arg)
        return out or None
    if origin is typing.Union or type(annotation).__name__ == "UnionType":
        for arg in typing.get_args(annotation):
            kinds = _item_kinds(arg)
            if kinds:
                return kinds
    return None


def _type_problem(value: Any, kinds: set[str]) -> str | None:
    """Why ``value`` is of the wrong type for ``kinds`` (None when it is fine or not checked)."""
    if "other" in kinds:
        return None
    if isinstance(value, bool):
        return None if "bool" in kinds else "a number is expected, got the boolean " + str(value).lower()
    if isinstance(value, int | float):
        if kinds & {"int", "float"}:
            return None
        if "bool" in kinds:
            return f"true or false is expected, got the number {value!r}"
        return None if "str" in kinds else f"expected {' or '.join(sorted(kinds))}, got the number {value!r}"
    if isinstance(value, str):
        if "str" in kinds:
            return None
        if kinds & {"int", "float"}:
            return f"a number is expected, got the string {value!r} (write it without quotes)"
        if "bool" in kinds:
            return f"true or false is expected, got the string {value!r} (write it without quotes)"
    return None


def check_strict_types(cls: type[BaseModel], data: Any, source: str = "") -> None:
    """Refuse values of the wrong TOML type for the fields of pydantic model ``cls``.

    A string is not a number or a boolean, a boolean not a number, a number not a boolean
    (pydantic's lax mode would convert them); items of list and tuple fields are checked too.

    Raises
    ------
    ValueError
        ``"<source>: <key>: a number is expected, got the string '600' (write it without
        quotes)"``, every wrong key named.
    """
    if not isinstance(data, dict):
        return
    problems = []
    for name, value in data.items():
        field = cls.model_fields.get(name)
        if field is None:
            continue
        why = _type_problem(value, _kinds(field.annotation))
        if why is None and isinstance(value, list | tuple):
            items = _item_kinds(field.annotation)
            if items:
                for i, item in enumerate(value):
                    why = _type_problem(item, items)
                    if why is not None:
                        why = f"item {i}: {why}"
                        break
        if why is not None:
            problems.append(f"{name}: {why}")
    if problems:
        raise ValueError(f"{source + ': ' if source else ''}{'; '.join(problems)}")


class StrictTypes:
    """Pydantic mix-in: :func:`check_strict_types` before validation (``class M(StrictTypes, BaseModel)``)."""

    @model_validator(mode="before")
    @classmethod
    def _strict_types(cls, data: Any) -> Any:
        check_strict_types(cls, data)
        return data


def build_model(cls, data: dict[str, Any], source: str):
    """Validate ``data`` into pydantic model ``cls``; unknown keys, values of the wrong type
    (:func:`check_strict_types`) and bad values are ValueErrors that start with ``source``
    (e.g. ``"rig.toml [rig]"``)."""
    unknown = sorted(set(data) - set(cls.model_fields))
    if unknown:
        raise ValueError(f"{source}: unknown key(s) {', '.join(unknown)}; allowed: {', '.join(cls.model_fields)}")
    check_strict_types(cls, data, source)
    try:
        return cls(**data)
    except ValidationError as exc:
        raise ValueError(f"{source}: {format_validation_error(exc)}") from None
