"""Settings of a run and the check that a resumed or reused run was made with the same ones.

A run folder records its settings (the JSON of :func:`normalise`); resuming, or reusing a
finished step, compares them with the current settings by :func:`differences` and refuses a
mismatch with every differing key named (:func:`check_same_settings`).
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from typing import Any

import numpy as np

from hexaload.io.jsonio import dumps

__all__ = ["check_same_settings", "differences", "normalise", "problem_fingerprint"]

_MISSING = "<missing>"


def normalise(obj: Any) -> Any:
    """``obj`` as a JSON round trip gives it back (so recorded and current settings compare equal).

    pydantic models, numpy values, paths and tuples become JSON types, non-finite numbers None
    (strict JSON, as every file hexaload writes); anything else that JSON cannot hold is
    recorded as its ``str``.
    """
    return json.loads(dumps(obj, indent=None, fallback=str))


def differences(recorded: Any, current: Any, *, prefix: str = "") -> list[str]:
    """Every key path whose value differs, as ``"a.b: X -> Y"`` (recorded -> current, sorted by key)."""
    if isinstance(recorded, Mapping) and isinstance(current, Mapping):
        out: list[str] = []
        for k in sorted(set(recorded) | set(current), key=str):
            out += differences(recorded.get(k, _MISSING), current.get(k, _MISSING), prefix=f"{prefix}{k}.")
        return out
    if recorded == current:
        return []
    where = prefix.rstrip(".")
    return [f"{where + ': ' if where else ''}{recorded!r} -> {current!r}"]


def check_same_settings(recorded: Any, current: Any, *, what: str, hint: str = "", limit: int = 8) -> None:
    """Raise ``ValueError("<what>: <differences>[; <hint>]")`` unless the settings are equal.

    Parameters
    ----------
    recorded, current : JSON-able
        Compared after :func:`normalise`.
    what : str
        The lead-in naming the run and the refusal, e.g. ``"cannot resume runs/gsi: the
        settings differ from the checkpoint"`` or ``"runs/nsga3/seed_0 holds a finished run
        made with other settings"``.
    hint : str
        What to do instead.
    limit : int
        Differences listed at most (the count of the rest is given).
    """
    diffs = differences(normalise(recorded), normalise(current))
    if not diffs:
        return
    shown = "; ".join(diffs[:limit]) + (f"; ... and {len(diffs) - limit} more" if len(diffs) > limit else "")
    raise ValueError(f"{what}: {shown}" + (f"; {hint}" if hint else ""))


def problem_fingerprint(problem: Any) -> dict[str, Any]:
    """Class, sizes, bounds and ``run_config()`` of a pymoo problem (what a resumed run must match).

    The class is recorded by its module path; a problem class that moves keeps its path (or
    old run folders would no longer resume).
    """
    cls = type(problem)
    fp: dict[str, Any] = {
        "class": f"{cls.__module__}.{cls.__qualname__}",
        "n_var": int(problem.n_var),
        "n_obj": int(problem.n_obj),
        "n_ieq_constr": int(problem.n_ieq_constr),
        "n_eq_constr": int(problem.n_eq_constr),
        "xl": np.asarray(problem.xl, dtype=float).tolist(),
        "xu": np.asarray(problem.xu, dtype=float).tolist(),
    }
    describe = getattr(problem, "run_config", None)
    if callable(describe):
        fp["config"] = describe()
    return fp
