"""Optimisation algorithms and problems: library code, no study and no file.

Problems (:mod:`~hexaload.optimisation.problem`)
    :class:`MechanismProblem`, :class:`SurrogateProblem`, :class:`FullModelProblem`,
    :func:`make_problem`, :func:`mechanism_problem` — the mechanism's problem for pymoo.
Variation (:mod:`~hexaload.optimisation.operators`, :mod:`~hexaload.optimisation.schemes`)
    :class:`VectorSBX`, :class:`VectorPM`, :func:`sbx`, :func:`polynomial_mutation`,
    :func:`per_variable`; :class:`Scheme`, :func:`load_scheme` (per-gene η of a scheme).
Algorithms
    :class:`NSGA2Run`, :func:`make_nsga2` (:mod:`~hexaload.optimisation.nsga2`, in memory;
    the resumable run folder is :func:`hexaload.runs.run_nsga2`); :func:`run_ga` and the
    SA-SBX / Dynamic-PM operators (:mod:`~hexaload.optimisation.ga`); :func:`run_reference`
    for NSGA-III, SPEA2, MOEA/D and :class:`MOPSO` (:mod:`~hexaload.optimisation.reference`,
    :mod:`~hexaload.optimisation.mopso`).
Pareto sets, indicators, ranking and selection
    :func:`nondominated`, :func:`nondominated_feasible`, :func:`constraint_dominates`
    (:mod:`~hexaload.optimisation.pareto`); :func:`quality_indicators`, :class:`Normalisation`
    (:mod:`~hexaload.optimisation.indicators`); :func:`rank_front`, :func:`ideal_nadir`
    (:mod:`~hexaload.optimisation.ranking`); :func:`select_index`, :data:`SELECTION_RULES`
    (:mod:`~hexaload.optimisation.selection`).
Labels (:mod:`~hexaload.optimisation.labels`)
    :class:`ProblemLabels`, :func:`problem_labels`.

The paper's studies built on these (Table 2, Table 3, Figure 7, the selection) are
:mod:`hexaload.studies`; see ``docs/architecture.md``.
"""

from hexaload._lazy import lazy_attributes
from hexaload.optimisation.labels import ProblemLabels, problem_labels
from hexaload.optimisation.nsga2 import AlgorithmState, GenerationReport, NSGA2Run, RunResult, make_nsga2
from hexaload.optimisation.operators import VectorPM, VectorSBX, per_variable, polynomial_mutation, sbx
from hexaload.optimisation.pareto import constraint_dominates, nondominated, nondominated_feasible
from hexaload.optimisation.problem import (
    FullModelProblem,
    MechanismProblem,
    SurrogateProblem,
    make_problem,
    mechanism_problem,
)
from hexaload.optimisation.ranking import RANKINGS, ideal_distance, ideal_nadir, rank_front
from hexaload.optimisation.schemes import SCHEMES, Scheme, load_scheme
from hexaload.optimisation.selection import SELECTION_RULES, improvements, select_index, validation_stats

__all__ = [
    "RANKINGS",
    "SCHEMES",
    "SELECTION_RULES",
    "AlgorithmState",
    "FullModelProblem",
    "GenerationReport",
    "MechanismProblem",
    "NSGA2Run",
    "ProblemLabels",
    "RunResult",
    "Scheme",
    "SurrogateProblem",
    "VectorPM",
    "VectorSBX",
    "constraint_dominates",
    "ideal_distance",
    "ideal_nadir",
    "improvements",
    "load_scheme",
    "make_nsga2",
    "make_problem",
    "mechanism_problem",
    "nondominated",
    "nondominated_feasible",
    "per_variable",
    "polynomial_mutation",
    "problem_labels",
    "rank_front",
    "sbx",
    "select_index",
    "validation_stats",
]

# The reference optimisers, the indicators and the GA import more of pymoo (NSGA-III, SPEA2,
# MOEA/D, moocore); they are loaded on first use.
_LAZY = {
    "MOPSO": "hexaload.optimisation.mopso",
    "REFERENCE_OPTIMISERS": "hexaload.optimisation.reference",
    "run_reference": "hexaload.optimisation.reference",
    "quality_indicators": "hexaload.optimisation.indicators",
    "reference_front": "hexaload.optimisation.indicators",
    "Normalisation": "hexaload.optimisation.indicators",
    "run_ga": "hexaload.optimisation.ga",
}
__all__ += sorted(_LAZY)

__getattr__, __dir__ = lazy_attributes(__name__, _LAZY, __all__)
