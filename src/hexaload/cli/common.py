"""Helpers shared by the CLI commands: loading the rig, printing, parsing lists, and the map from
the library's parameter names to the command-line flags.

The library names Python parameters in its messages (``pop_size must be an integer >= 2, got
1``; ``pass overwrite=True to replace it``); :func:`cli_message` rewrites them for the command
line (``--pop must be ...``; ``pass --overwrite to replace it``). The flag of a parameter is the
one of :data:`PARAMETER_FLAGS` unless the command's entry of :data:`COMMAND_FLAGS` names another
(``n_samples`` is ``--n`` of ``tolerance`` but ``--samples`` of ``calibrate``); the error
handler of :mod:`hexaload.cli.main` passes the command's arguments, so the flags are those of
the command that failed.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import typer

from hexaload.io.jsonio import dumps
from hexaload.model.design import Rig
from hexaload.validation import ParameterError

__all__ = ["COMMAND_FLAGS", "EXIT_NO_FEASIBLE", "PARAMETER_FLAGS", "cli_message", "command_flags", "echo_json",
           "guard_output", "load_rig", "open_scheduler", "parse_float_list", "release_outputs", "write_report_html"]

#: Exit code of ``design`` and ``select --study`` when no design meets every constraint (the
#: others: 0 done, 1 a task failed, 2 bad input, 3 an internal error, 130/143 interrupted).
EXIT_NO_FEASIBLE = 4

RIG_OPTION = typer.Option(None, "--rig", help="TOML file with a \\[rig] table overriding the default rig.")
JOBS_OPTION = typer.Option(1, "--jobs", "-j", min=1, help="Worker processes (the same as --scheduler local:N).")
QUIET_OPTION = typer.Option(False, "--quiet", "-q", help="No progress bar.")
SCHEDULER_OPTION = typer.Option(
    None,
    "--scheduler",
    help="Where the work runs: local:N (N worker processes), dask-local:N (a Dask LocalCluster on 127.0.0.1) "
    "or tcp://HOST:PORT (an existing Dask scheduler). Default: local:JOBS.",
)
SCHEDULER_FILE_OPTION = typer.Option(
    None, "--scheduler-file", help="Scheduler file of an existing Dask cluster (`dask scheduler --scheduler-file`)."
)
DASHBOARD_OPTION = typer.Option(False, "--dashboard", help="With dask-local:N, serve Dask's dashboard on 127.0.0.1.")

#: Library parameter name → command-line flag: the flag of every command that does not name
#: another in :data:`COMMAND_FLAGS`.
PARAMETER_FLAGS: dict[str, str] = {
    "pop_size": "--pop",
    "n_gen": "--gen",
    "seed": "--seed",
    "jobs": "--jobs",
    "out": "--out",
    "models": "--models",
    "eta_file": "--eta",
    "overwrite": "--overwrite",
    "resume": "--resume",
    "model": "--model",
    "scheme": "--scheme",
    "rule": "--rule",
    "values": "--values",
    "sobol_n": "--sobol-n",
    "chunk": "--chunk",
    "ranking": "--ranking",
    "n_top": "--top",
    "skip_bad": "--skip-bad",
    "design": "--design",
    "rig": "--rig",
    "redo": "--redo",
    "normalisation": "--normalisation",
    "floor": "--floor",
    "rounds": "--rounds",
    "folds": "--folds",
    "degree": "--degree",
    "cv_seed": "--cv-seed",
    "drop_nan": "--drop-nan",
    "sigma_joint_mm": "--sigma",
    "n_samples": "--n",
    "phi_step_deg": "--phi-step",
    "n_psi": "--n-psi",
    "timeseries": "--timeseries",
    "n": "--n",
    "sample_rate_hz": "--sample-rate",
    "train": "--train",
    "holdout": "--holdout",
    "designs": "--designs",
    "measured": "--measured",
    "plan": "--plan",
    "config": "--config",
    "channels": "--channels",
    "psi_step_deg": "--psi-step",
    "n_base": "--sobol-n",
    "n_gen_max": "--gen",
    "samples": "--samples",
    "port": "--port",
    "checkpoint_seconds": "--checkpoint-every",
    "scheduler": "--scheduler",
    "scheduler_file": "--scheduler-file",
    "seeds": "--seeds",
    "candidates": "--candidates",
    "max_angle_deg": "--max-angle",
    "max_translation_mm": "--max-translation",
    "margin_mm": "--margin",
    "tracker_sigma_mm": "--tracker-sigma-mm",
    "tracker_sigma_deg": "--tracker-sigma-deg",
    "encoder_sigma_mm": "--encoder-sigma",
    "nominal_rig": "--nominal-rig",
    "joint_sigma_mm": "--joint-sigma",
    "offset_sigma_mm": "--offset-sigma",
    "rig_seed": "--rig-seed",
}

#: Per command (its words as typed: ``"calibrate"``, ``"campaign plan"``): the library
#: parameters whose flag differs from :data:`PARAMETER_FLAGS`. A parameter that two commands
#: spell differently gets the less common spelling here.
COMMAND_FLAGS: dict[str, dict[str, str]] = {
    "calibrate": {"n_samples": "--samples"},
}


def command_flags(command: str | Sequence[str] | None = None) -> dict[str, str]:
    """The flag of each library parameter in ``command``: :data:`PARAMETER_FLAGS` with the
    command's entry of :data:`COMMAND_FLAGS` over it.

    Parameters
    ----------
    command : str or sequence of str, optional
        The command (``"campaign plan"``), or the argument list of a command line (``["campaign",
        "plan", "--design", "baseline"]``: the longest entry of :data:`COMMAND_FLAGS` its leading
        words spell). None: the defaults.
    """
    if command is None:
        return dict(PARAMETER_FLAGS)
    words = command.split() if isinstance(command, str) else [str(a) for a in command]
    lead: list[str] = []
    for word in words:
        if word.startswith("-"):
            break
        lead.append(word)
    matches = [name for name in COMMAND_FLAGS if lead[: len(name.split())] == name.split()]
    overrides: Mapping[str, str] = COMMAND_FLAGS[max(matches, key=lambda n: len(n.split()))] if matches else {}
    return {**PARAMETER_FLAGS, **overrides}

_ASSIGN = re.compile(r"\b([a-z_][a-z0-9_]*)=(\S+?)(?=[\s),;]|$)")


def cli_message(exc: ValueError, command: str | Sequence[str] | None = None) -> str:
    """The message of a library error with its Python parameter names turned into the flags of
    ``command`` (a name or an argument list, see :func:`command_flags`; None: the defaults)."""
    flags = command_flags(command)
    text = str(exc)
    parameter = exc.parameter if isinstance(exc, ParameterError) else getattr(exc, "parameter", None)
    if isinstance(parameter, str) and parameter in flags and text.startswith(parameter):
        text = flags[parameter] + text[len(parameter):]

    def flag(m: re.Match) -> str:
        name, value = m.group(1), m.group(2)
        if name not in flags:
            return m.group(0)
        return flags[name] if value == "True" else f"{flags[name]} {value}"

    return _ASSIGN.sub(flag, text)


#: Guards taken by the running command, released by :func:`release_outputs` (``cli.main``).
_GUARDS: list[Any] = []


def guard_output(
    out: Path,
    *,
    kind: str,
    inputs: dict[str, Any] | None = None,
    folder: bool = True,
    replace: bool | None = False,
    outputs: tuple[Path, ...] | list[Path] = (),
    may_write_into: tuple[str, ...] = (),
    name: str = "out",
) -> Any:
    """Take the output guard of ``out`` for the rest of the command (:class:`hexaload.runs.guard.OutputGuard`).

    Every command that writes calls this first, before reading its inputs or computing: the
    output is checked (not an input, the right shape, not another command's run folder,
    writable) and locked against a second writer. :func:`hexaload.cli.main.main` releases it
    when the command ends.
    """
    from hexaload.runs.guard import OutputGuard

    guard = OutputGuard(out, kind=kind, inputs=inputs, folder=folder, replace=replace, outputs=outputs,
                        may_write_into=may_write_into, name=name)  # fmt: skip
    _GUARDS.append(guard)
    return guard


def release_outputs(*, failed: bool) -> None:
    """Release the guards of the command (newest first); ``failed`` removes what they created empty."""
    while _GUARDS:
        _GUARDS.pop().release(failed=failed)


def open_scheduler(
    scheduler: str | None, scheduler_file: Path | None, jobs: int, *, dashboard: bool = False, default_jobs: int = 1
):
    """The :class:`hexaload.execution.Scheduler` of a command's ``--scheduler``, ``--scheduler-file``
    and ``--jobs`` (``--jobs N`` alone: ``local:N``); use it as a context manager.

    Raises
    ------
    ValueError
        Both ``--jobs`` (other than its default) and a scheduler; a malformed specification; a
        missing Dask extra.
    """
    from hexaload.execution import Scheduler, SchedulerError, parse_scheduler

    if (scheduler is not None or scheduler_file is not None) and jobs != default_jobs:
        raise SchedulerError("jobs", f"give either --jobs or --scheduler/--scheduler-file, not both (--jobs {jobs})")
    spec = parse_scheduler(scheduler, scheduler_file=scheduler_file, jobs=None if scheduler or scheduler_file else jobs)
    sched = Scheduler(spec, dashboard=dashboard)
    # start now: an unreachable cluster is reported before any work starts, and local workers
    # get ready while the command reads its inputs
    sched.start()
    if spec.is_dask:
        if dashboard and spec.kind == "dask-local":
            typer.echo(f"Dask dashboard: {sched.dashboard_link()}", err=True)
    return sched


def load_rig(path: Path | None) -> Rig:
    """The default rig, or the one of a TOML file (ValueError with the file and key on error)."""
    return Rig() if path is None else Rig.from_toml(path)


def echo_json(obj: Any) -> None:
    """Print one JSON object on stdout."""
    typer.echo(dumps(obj, indent=2))


def parse_float_list(text: str, name: str, *, min_len: int = 1) -> list[float]:
    """Parse ``"0,90"`` into ``[0.0, 90.0]``; ValueError naming the option on bad input."""
    parts = [p.strip() for p in str(text).split(",")]
    parts = [p for p in parts if p]
    if len(parts) < min_len:
        raise ValueError(f"{name}: give at least {min_len} comma-separated number(s), got {text!r}")
    out = []
    for p in parts:
        try:
            x = float(p)
        except ValueError:
            raise ValueError(f"{name}: not a number: {p!r} (in {text!r})") from None
        if not math.isfinite(x):
            raise ValueError(f"{name}: values must be finite, got {p!r}")
        out.append(x)
    return out


def write_report_html(out: Path) -> Path:
    """Write ``OUT/report.html`` (the interactive report of the folder a command just wrote)."""
    from hexaload.studies.report import write_html_report

    path = write_html_report(out)
    typer.echo(f"interactive report: {path}", err=True)
    return path
