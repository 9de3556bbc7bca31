"""Package faces that load their heavier modules at the first access of a name (PEP 562).

``hexaload.optimisation``, ``hexaload.studies``, ``hexaload.runs`` and ``hexaload.surrogate``
list a table ``name -> module`` and end with::

    __getattr__, __dir__ = lazy_attributes(__name__, _LAZY, __all__)

so ``from hexaload.runs import run_nsga2`` imports :mod:`hexaload.runs.nsga2` (and pymoo) only
then, while ``import hexaload.runs.sampling`` does not. A few lines of our own rather than a
dependency (scientific Python's ``lazy_loader`` does the same with stub files).
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Callable, Iterable, Mapping
from typing import Any

__all__ = ["lazy_attributes"]


def lazy_attributes(
    package: str, table: Mapping[str, str], exported: Iterable[str]
) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """The module ``__getattr__`` and ``__dir__`` of ``package`` for the names of ``table``.

    Parameters
    ----------
    package : str
        The package's ``__name__``.
    table : mapping of str to str
        Each lazily loaded name and the module that defines it.
    exported : iterable of str
        The package's ``__all__`` (``dir()`` lists them, as it would eagerly imported names).
    """
    exported = tuple(exported)

    def __getattr__(name: str) -> Any:
        module = table.get(name)
        if module is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        return getattr(importlib.import_module(module), name)

    def __dir__() -> list[str]:
        return sorted(set(vars(sys.modules[package])) | set(exported))

    return __getattr__, __dir__
