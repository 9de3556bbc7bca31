"""Column names and objective senses of a pymoo problem, for files, tables and reports.

pymoo minimises. A problem that maximises a quantity returns its negative in ``F`` and declares
``objective_senses`` (``"max"``); every file and table reports such objectives with their
natural sign (:meth:`ProblemLabels.report`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike
from pymoo.core.problem import Problem

from hexaload.optimisation.pareto import nondominated_feasible

__all__ = ["RESERVED_COLUMNS", "ProblemLabels", "generation_summary", "problem_labels"]

#: Column names of run files that variables, objectives and constraints may not take.
RESERVED_COLUMNS: tuple[str, ...] = ("generation", "individual", "cv", "feasible", "rank")
_RESERVED = RESERVED_COLUMNS


@dataclass(frozen=True)
class ProblemLabels:
    """Column names and objective senses of a problem.

    Attributes
    ----------
    variables : tuple of str, length n_var
    objectives : tuple of str, length n_obj
    senses : tuple of {"min", "max"}, length n_obj
        ``"max"``: the problem returns ``F = -value`` (pymoo minimises) and files report
        ``value = -F``.
    constraints : tuple of str, length n_ieq_constr
        Names of the inequality constraints ``G <= 0``.
    equalities : tuple of str, length n_eq_constr
        Names of the equality constraints ``H = 0``.
    """

    variables: tuple[str, ...]
    objectives: tuple[str, ...]
    senses: tuple[str, ...]
    constraints: tuple[str, ...] = ()
    equalities: tuple[str, ...] = ()

    @property
    def signs(self) -> np.ndarray:
        """Shape (n_obj,): +1 for ``"min"``, -1 for ``"max"``; ``reported = F * signs``."""
        return np.array([1.0 if s == "min" else -1.0 for s in self.senses])

    def report(self, F: ArrayLike) -> np.ndarray:
        """Objectives in their natural sign: ``F`` of shape (n, n_obj) → shape (n, n_obj)."""
        return np.asarray(F, dtype=float) * self.signs

    def to_dict(self) -> dict[str, list[str]]:
        """JSON-ready form."""
        return {
            "variables": list(self.variables),
            "objectives": list(self.objectives),
            "senses": list(self.senses),
            "constraints": list(self.constraints),
            "equalities": list(self.equalities),
        }


def _names(value: Any, n: int, what: str, default_prefix: str) -> tuple[str, ...]:
    if value is None:
        return tuple(f"{default_prefix}{i + 1}" for i in range(n))
    if isinstance(value, str):
        raise ValueError(f"{what} must be a sequence of {n} names, got the string {value!r}")
    names = tuple(value)
    if len(names) != n or not all(isinstance(s, str) and s.strip() for s in names):
        raise ValueError(f"{what} must be {n} non-empty strings, got {list(names)!r}")
    return names


def problem_labels(
    problem: Problem,
    *,
    variables: Sequence[str] | None = None,
    objectives: Sequence[str] | None = None,
    senses: Sequence[str] | None = None,
    constraints: Sequence[str] | None = None,
    equalities: Sequence[str] | None = None,
) -> ProblemLabels:
    """Labels of ``problem``: explicit arguments, else the problem's attributes, else defaults.

    A problem may declare ``variable_names``, ``objective_names``, ``objective_senses``
    (``"min"``/``"max"``), ``constraint_names`` and ``equality_names``. Defaults are ``x1…``,
    ``f1…`` (all ``"min"``), ``g1…`` and ``h1…``.

    Raises
    ------
    ValueError
        Wrong counts, unknown senses, duplicated names, or names clashing with the reserved
        columns ``generation, individual, cv, feasible, rank``.
    """

    def pick(arg, attr):
        return arg if arg is not None else getattr(problem, attr, None)

    n_var, n_obj = int(problem.n_var), int(problem.n_obj)
    n_ieq, n_eq = int(problem.n_ieq_constr), int(problem.n_eq_constr)
    lab_x = _names(pick(variables, "variable_names"), n_var, "variable names", "x")
    lab_f = _names(pick(objectives, "objective_names"), n_obj, "objective names", "f")
    lab_g = _names(pick(constraints, "constraint_names"), n_ieq, "constraint names", "g")
    lab_h = _names(pick(equalities, "equality_names"), n_eq, "equality names", "h")
    sen = pick(senses, "objective_senses")
    sen = ("min",) * n_obj if sen is None else tuple(sen)
    if len(sen) != n_obj or any(s not in ("min", "max") for s in sen):
        raise ValueError(f"objective senses must be {n_obj} of 'min'/'max', got {list(sen)!r}")
    allnames = [*lab_x, *lab_f, *lab_g, *lab_h]
    dup = sorted({s for s in allnames if allnames.count(s) > 1})
    if dup:
        raise ValueError(f"variable/objective/constraint names must be unique; repeated: {dup}")
    clash = sorted(set(allnames) & set(_RESERVED))
    if clash:
        raise ValueError(f"names {clash} are reserved for run-folder columns ({', '.join(_RESERVED)})")
    return ProblemLabels(lab_x, lab_f, sen, lab_g, lab_h)


def generation_summary(generation: int, n_eval: int, labels: ProblemLabels, F: ArrayLike, CV: ArrayLike) -> dict[str, float]:
    """One row of a run's ``generations.csv``: counts, feasibility and the best value per objective.

    Parameters
    ----------
    generation, n_eval : int
    labels : ProblemLabels
    F : array_like, shape (n, n_obj)
        Raw minimised objectives of the population.
    CV : array_like, shape (n,)

    Returns
    -------
    dict
        ``generation, n_eval, n_feasible, n_front, min_cv`` and ``best_<objective>`` (natural
        sign; NaN when nothing is feasible).
    """
    F = np.asarray(F, dtype=float)
    CV = np.asarray(CV, dtype=float).reshape(-1)
    feas = CV <= 0.0
    row: dict[str, float] = {
        "generation": generation,
        "n_eval": n_eval,
        "n_feasible": int(feas.sum()),
        "n_front": int(len(nondominated_feasible(F, CV))) if feas.any() else 0,
        "min_cv": float(CV.min()) if len(CV) else math.nan,
    }
    obj = labels.report(F)
    for j, (name, sense) in enumerate(zip(labels.objectives, labels.senses, strict=True)):
        if feas.any():
            vals = obj[feas, j]
            row[f"best_{name}"] = float(vals.max() if sense == "max" else vals.min())
        else:
            row[f"best_{name}"] = math.nan
    return row
