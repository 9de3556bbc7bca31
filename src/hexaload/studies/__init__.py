"""The studies: each a compute step returning a result object (in memory) plus a writer.

A study's compute function runs without touching disk unless given a run store, in which case
its independent runs are kept there and an interrupted study resumes; its writer puts the
tables, figures and ``run.json`` into a folder; a ``run_*`` function does both, as the
command line does. Result objects present themselves: ``figure()`` draws through
:mod:`hexaload.plotting`.

=====================================  =========================================================
:mod:`~hexaload.studies.fit`           :func:`fit_study`, :func:`write_fit`, :func:`run_fit` —
                                       Table 1, Figure 5, the surrogate folder
:mod:`~hexaload.studies.sensitivity`   :func:`sensitivity_study`, :func:`write_sensitivity`,
                                       :func:`run_sensitivity` — Figure 6, ``eta.json``, Sobol'
:mod:`~hexaload.studies.schemes`       :func:`compare_schemes`, :func:`write_comparison`,
                                       :func:`load_and_compare` — Table 2, Figure 8
:mod:`~hexaload.studies.selection`     :func:`select_design`, :func:`write_selection` — Table 4,
                                       Figure 9, the full-model verification
:mod:`~hexaload.studies.optimisers`    :func:`compare_optimisers`, :func:`write_optimiser_study`,
                                       :func:`run_optimiser_study` — Table 3, Figure A1
:mod:`~hexaload.studies.single_objective`  :func:`single_objective_study`,
                                       :func:`write_single_objective_study`,
                                       :func:`run_single_objective_study` — Figure 7
:mod:`~hexaload.studies.refinement`    :func:`refine_surrogates` — surrogate refinement rounds
:mod:`~hexaload.studies.workspace`     :func:`workspace_maps`, :func:`write_workspace_outputs`
                                       — Figures 2 and 10
:mod:`~hexaload.studies.posture`       :func:`compare_posture`, :func:`run_compare_posture` —
                                       Figure 3
:mod:`~hexaload.studies.calibration`   :func:`calibrate`, :func:`score_rig`,
                                       :func:`write_calibration` — the rig defaults (SPEC §8)
:mod:`~hexaload.studies.rig_calibration`  :func:`plan_calibration`, :func:`identify_rig` (and
                                       their writers) — calibrating a built rig (SPEC §12)
:mod:`~hexaload.studies.tolerance`     :func:`tolerance_study`, :func:`write_tolerance`
:mod:`~hexaload.studies.reproduce`     :func:`reproduce` — the whole paper, stage by stage
:mod:`~hexaload.studies.report`        :func:`html_report`, :func:`write_html_report` —
                                       ``report.html`` of a run folder (``hexaload report``)
=====================================  =========================================================

The names are loaded on first use (the studies import much of pymoo and SALib).
"""

from hexaload._lazy import lazy_attributes

_LAZY = {
    "fit_study": "hexaload.studies.fit",
    "write_fit": "hexaload.studies.fit",
    "run_fit": "hexaload.studies.fit",
    "sensitivity_study": "hexaload.studies.sensitivity",
    "write_sensitivity": "hexaload.studies.sensitivity",
    "run_sensitivity": "hexaload.studies.sensitivity",
    "compare_schemes": "hexaload.studies.schemes",
    "load_and_compare": "hexaload.studies.schemes",
    "write_comparison": "hexaload.studies.schemes",
    "select_design": "hexaload.studies.selection",
    "write_selection": "hexaload.studies.selection",
    "compare_optimisers": "hexaload.studies.optimisers",
    "write_optimiser_study": "hexaload.studies.optimisers",
    "run_optimiser_study": "hexaload.studies.optimisers",
    "single_objective_study": "hexaload.studies.single_objective",
    "write_single_objective_study": "hexaload.studies.single_objective",
    "run_single_objective_study": "hexaload.studies.single_objective",
    "refine_surrogates": "hexaload.studies.refinement",
    "workspace_maps": "hexaload.studies.workspace",
    "write_workspace_outputs": "hexaload.studies.workspace",
    "compare_posture": "hexaload.studies.posture",
    "run_compare_posture": "hexaload.studies.posture",
    "calibrate": "hexaload.studies.calibration",
    "score_rig": "hexaload.studies.calibration",
    "write_calibration": "hexaload.studies.calibration",
    "plan_calibration": "hexaload.studies.rig_calibration",
    "write_calibration_plan": "hexaload.studies.rig_calibration",
    "identify_rig": "hexaload.studies.rig_calibration",
    "write_identification": "hexaload.studies.rig_calibration",
    "tolerance_study": "hexaload.studies.tolerance",
    "write_tolerance": "hexaload.studies.tolerance",
    "reproduce": "hexaload.studies.reproduce",
    "html_report": "hexaload.studies.report",
    "write_html_report": "hexaload.studies.report",
}
__all__ = sorted(_LAZY)

__getattr__, __dir__ = lazy_attributes(__name__, _LAZY, __all__)
