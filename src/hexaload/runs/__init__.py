"""The one run-folder layer: every resumable command records, checks and resumes through it.

Metadata (:mod:`~hexaload.runs.metadata`)
    :func:`write_run_info`, :func:`read_run_info`, :func:`write_sidecar_info`,
    :func:`sidecar_path`, :func:`package_versions` — ``run.json``: command, config, seed,
    versions.
Settings (:mod:`~hexaload.runs.settings`)
    :func:`normalise`, :func:`differences`, :func:`check_same_settings`,
    :func:`problem_fingerprint` — what a resume must match, and the refusal naming every
    difference.
Finished steps (:mod:`~hexaload.runs.steps`)
    :func:`write_step`, :func:`read_step`, :class:`StepLog` — one record per finished run,
    round or stage, reused when its settings match; :func:`run_stages` — the stage runner of
    the studies made of stages (``reproduce``, ``design``).
One writer per output (:mod:`~hexaload.runs.guard`, :mod:`~hexaload.runs.lock`)
    :func:`output_guard`, :class:`OutputGuard` — lock, inputs never outputs, shape and run-folder
    checks before any work, a killed writer's temporaries removed
    (:func:`remove_stale_temporaries`); :class:`OutputLock`, :func:`output_lock`.
NSGA-II run folders (:mod:`~hexaload.runs.nsga2`, :mod:`~hexaload.runs.checkpoint`, :mod:`~hexaload.runs.fronts`)
    :func:`run_nsga2`, :class:`RunRecorder` — the in-memory algorithm of
    :mod:`hexaload.optimisation.nsga2` with a per-generation recorder; :func:`prepare_nsga2`,
    :func:`compute_nsga2`, :func:`record_nsga2` — the same run computed on a worker and
    recorded here; :func:`load_checkpoint`;
    :func:`population_columns`, :func:`read_front`, :func:`read_history` — the one schema of
    population and front tables.
Mechanism optimisation runs (:mod:`~hexaload.runs.mechanism`)
    :func:`run_scheme` (``hexaload optimize``), :func:`prepare_scheme`, :func:`read_run_front`,
    :class:`RunFront`.
Sampling runs (:mod:`~hexaload.runs.sampling`)
    :class:`SamplingRun`, :func:`sample_designs` — ``hexaload sample``, append-only and
    resumable row for row.

See ``docs/architecture.md``.
"""

from hexaload._lazy import lazy_attributes
from hexaload.runs.guard import OutputGuard, output_guard, remove_stale_temporaries
from hexaload.runs.lock import OutputLock, output_lock
from hexaload.runs.metadata import package_versions, read_run_info, sidecar_path, write_run_info, write_sidecar_info
from hexaload.runs.settings import check_same_settings, differences, normalise, problem_fingerprint
from hexaload.runs.steps import StepLog, read_step, run_stages, write_step

# The NSGA-II and sampling run folders import the optimisation layer (pymoo) and the surrogate
# layer; they are loaded on first use, so that a command, or a worker's task, that needs one of
# them does not import the others (``import hexaload.runs.sampling`` runs this file first).
_LAZY = {
    **dict.fromkeys(("Checkpoint", "load_checkpoint"), "hexaload.runs.checkpoint"),
    **dict.fromkeys(("FrontTable", "population_columns", "read_front", "read_history"), "hexaload.runs.fronts"),
    **dict.fromkeys(("RunFront", "prepare_scheme", "read_run_front", "run_scheme"), "hexaload.runs.mechanism"),
    **dict.fromkeys(
        ("ComputedRun", "NSGA2Task", "PreparedRun", "RunRecorder", "compute_nsga2", "prepare_nsga2",
         "record_nsga2", "run_nsga2"),
        "hexaload.runs.nsga2",
    ),
    **dict.fromkeys(("SamplingResult", "SamplingRun", "sample_designs"), "hexaload.runs.sampling"),
}

__all__ = [
    "Checkpoint",
    "ComputedRun",
    "FrontTable",
    "NSGA2Task",
    "OutputGuard",
    "OutputLock",
    "PreparedRun",
    "RunFront",
    "RunRecorder",
    "SamplingResult",
    "SamplingRun",
    "StepLog",
    "check_same_settings",
    "compute_nsga2",
    "differences",
    "load_checkpoint",
    "normalise",
    "output_guard",
    "output_lock",
    "package_versions",
    "population_columns",
    "prepare_nsga2",
    "prepare_scheme",
    "problem_fingerprint",
    "read_front",
    "read_history",
    "read_run_front",
    "read_run_info",
    "read_step",
    "record_nsga2",
    "remove_stale_temporaries",
    "run_nsga2",
    "run_scheme",
    "run_stages",
    "sample_designs",
    "sidecar_path",
    "write_run_info",
    "write_sidecar_info",
    "write_step",
]

__getattr__, __dir__ = lazy_attributes(__name__, _LAZY, __all__)
