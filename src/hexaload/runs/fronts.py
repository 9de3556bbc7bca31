"""The one schema of population and front tables in run folders, with its writer and readers.

Columns, in order: ``individual``, the variables, the objectives (natural sign: maximised
objectives as they are, not negated), the inequality constraints ``G`` and the equalities
``H`` by name, ``cv`` (total violation) and ``feasible`` (``true``/``false``). History files
(``history/generation_NNNN.csv``) put ``generation`` first and ``rank`` (NSGA-II front index,
-1 for infeasible or unranked) last. Floats are written so that they read back exactly.
"""

from __future__ import annotations

import csv
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from hexaload.io.tables import read_numeric_csv, write_csv
from hexaload.optimisation.labels import ProblemLabels
from hexaload.runs.metadata import read_run_info

__all__ = ["FrontTable", "population_columns", "read_front", "read_history", "write_population"]


def population_columns(
    labels: ProblemLabels,
    X: np.ndarray,
    F: np.ndarray,
    G: np.ndarray,
    H: np.ndarray | None,
    CV: np.ndarray,
    index: np.ndarray | None = None,
) -> dict[str, Any]:
    """The table of the individuals ``index`` (default all) of a population.

    Parameters
    ----------
    labels : ProblemLabels
    X : numpy.ndarray, shape (n, n_var)
    F : numpy.ndarray, shape (n, n_obj)
        Raw minimised objectives (pymoo sign).
    G : numpy.ndarray, shape (n, n_ieq_constr)
    H : numpy.ndarray, shape (n, n_eq_constr) or None
    CV : numpy.ndarray, shape (n,)
    index : numpy.ndarray of int, optional
        Rows to write; the ``individual`` column holds these indices.
    """
    index = np.arange(len(X)) if index is None else np.asarray(index, dtype=int)
    cols: dict[str, Any] = {"individual": index}
    obj = labels.report(np.asarray(F)[index])
    for j, name in enumerate(labels.variables):
        cols[name] = np.asarray(X)[index, j]
    for j, name in enumerate(labels.objectives):
        cols[name] = obj[:, j]
    for j, name in enumerate(labels.constraints):
        cols[name] = np.asarray(G)[index, j]
    if H is not None:
        for j, name in enumerate(labels.equalities):
            cols[name] = np.asarray(H)[index, j]
    cv = np.asarray(CV, dtype=float)[index]
    cols["cv"] = cv
    cols["feasible"] = [bool(c <= 0.0) for c in cv]
    return cols


def write_population(path: str | Path, columns: Mapping[str, Any]) -> Path:
    """Write a table of :func:`population_columns` (atomically)."""
    return write_csv(path, dict(columns))


@dataclass(frozen=True)
class FrontTable:
    """A front (or population) table read back.

    Attributes
    ----------
    individual : numpy.ndarray of int, shape (n,)
    X : numpy.ndarray, shape (n, n_var)
    objectives : numpy.ndarray, shape (n, n_obj)
        Natural sign.
    cv : numpy.ndarray, shape (n,)
    """

    individual: np.ndarray
    X: np.ndarray
    objectives: np.ndarray
    cv: np.ndarray

    @property
    def feasible(self) -> np.ndarray:
        """Shape (n,): ``cv <= 0``."""
        return self.cv <= 0.0


def read_front(path: str | Path, variables: tuple[str, ...] | list[str], objectives: tuple[str, ...] | list[str]) -> FrontTable:
    """Read a table of :func:`population_columns` (``front.csv``, ``population.csv``).

    Raises
    ------
    ValueError
        A missing file or column or a non-number, naming the file and line.
    """
    variables, objectives = list(variables), list(objectives)
    cols = read_numeric_csv(path, ["individual", *variables, *objectives, "cv"])
    n = len(cols["cv"])
    X = np.column_stack([cols[v] for v in variables]) if n else np.zeros((0, len(variables)))
    F = np.column_stack([cols[o] for o in objectives]) if n else np.zeros((0, len(objectives)))
    return FrontTable(cols["individual"].astype(int), X, F, cols["cv"])


def read_history(run_dir: str | Path) -> dict[str, np.ndarray]:
    """All ``history/generation_*.csv`` of a run folder, concatenated by column.

    Returns
    -------
    dict of str to numpy.ndarray, each of shape (n_rows,)
        Keys: ``generation, individual``, the variable, objective (natural sign) and constraint
        names, ``cv, feasible`` (1.0/0.0) and ``rank`` (front index, -1 for infeasible).
    """
    run_dir = Path(run_dir)
    files = sorted((run_dir / "history").glob("generation_*.csv"))
    if not files:
        raise ValueError(f"{run_dir}: no history/generation_*.csv files")
    info = read_run_info(run_dir)
    lab = info["config"]["labels"]
    names = ["generation", "individual", *lab["variables"], *lab["objectives"], *lab["constraints"],
             *lab["equalities"], "cv", "rank"]
    parts = [read_numeric_csv(f, names) for f in files]
    out = {k: np.concatenate([p[k] for p in parts]) for k in names}
    feas = []
    for f in files:
        with open(f, encoding="utf-8", newline="") as fh:
            rd = csv.DictReader(fh)
            feas.extend(1.0 if r["feasible"] == "true" else 0.0 for r in rd)
    out["feasible"] = np.asarray(feas)
    return out
