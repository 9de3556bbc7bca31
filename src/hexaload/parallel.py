"""Deprecated alias of :mod:`hexaload.execution` (hexaload 0.1's ``map_tasks``), kept for scripts.

hexaload itself imports :mod:`hexaload.execution`; new code should too.
"""

from hexaload.execution import map_tasks

__all__ = ["map_tasks"]
