"""``hexaload sample``: a Latin hypercube of designs evaluated with the full model (resumable)."""

from __future__ import annotations

from pathlib import Path

import typer

from hexaload.cli.common import (
    DASHBOARD_OPTION,
    JOBS_OPTION,
    QUIET_OPTION,
    RIG_OPTION,
    SCHEDULER_FILE_OPTION,
    SCHEDULER_OPTION,
    guard_output,
    load_rig,
    open_scheduler,
)
from hexaload.cli.study_steps import STUDY_OPTION


def register(app: typer.Typer) -> None:
    @app.command("sample")
    def sample(
        study: str | None = STUDY_OPTION,
        n: int | None = typer.Option(None, "--n", help="Number of designs (default 1000, the paper's; with --study the study's samples)."),
        seed: int = typer.Option(..., "--seed", help="Seed of the Latin hypercube (>= 0; use another seed for a hold-out set)."),
        out: Path = typer.Option(..., "--out", "-o", help="Output CSV; OUT.partial/ holds the work of an unfinished run."),
        rig: Path | None = RIG_OPTION,
        jobs: int = JOBS_OPTION,
        scheduler: str | None = SCHEDULER_OPTION,
        scheduler_file: Path | None = SCHEDULER_FILE_OPTION,
        dashboard: bool = DASHBOARD_OPTION,
        chunk: int | None = typer.Option(
            None, "--chunk", help="Designs per chunk (unit of persistence; default 32, a resumed run keeps its own)."
        ),
        overwrite: bool = typer.Option(False, "--overwrite", help="Discard an existing output or unfinished run."),
        quiet: bool = QUIET_OPTION,
    ) -> None:
        """Sample the design box (LHS), evaluate WSI, GSI, GLI of every design, write OUT.

        Interrupted runs resume where they stopped when the same command is run again.
        """
        from hexaload.io import progress
        from hexaload.runs.sampling import SamplingRun, run_info_path

        if study is not None:
            from hexaload.cli.study_steps import sample_with_study
            from hexaload.studies.study_file import BUILTIN_STUDIES

            guard_output(out, kind="sample", folder=False, replace=overwrite, inputs={} if study in BUILTIN_STUDIES else {"study": Path(study)},
                         outputs=[run_info_path(out)])
            with open_scheduler(scheduler, scheduler_file, jobs, dashboard=dashboard) as sched:
                sample_with_study(study, n=n, seed=seed, out=out, scheduler=sched, quiet=quiet)
            return
        n = 1000 if n is None else n

        guard_output(out, kind="sample", folder=False, replace=None, inputs={"rig": rig}, outputs=[run_info_path(out)])
        the_rig = load_rig(rig)
        sched = open_scheduler(scheduler, scheduler_file, jobs, dashboard=dashboard)
        run = SamplingRun.open(out, n, seed, rig=the_rig, chunk=chunk, overwrite=overwrite)
        if run.already_complete:
            typer.echo(f"{out} is already complete for n={n}, seed={seed} (nothing to do)", err=True)
            return
        if run.done:
            typer.echo(f"resuming {out}: {run.done} of {run.n} designs already evaluated", err=True)
        config = {"rig_file": str(rig) if rig else None, "scheduler": str(sched)}
        with sched, progress("sampling designs", run.n, enabled=not quiet, completed=run.done) as bar:
            res = run.run(scheduler=sched, on_progress=bar.advance, extra_config=config)
        nan = f", {res.nan_rows} with a NaN objective (no home pose)" if res.nan_rows else ""
        typer.echo(
            f"wrote {res.n} designs to {out} ({res.evaluated_rows} evaluated in {res.seconds:.1f} s, "
            f"{res.resumed_rows} resumed{nan}); metadata {run_info_path(out)}",
            err=True,
        )
