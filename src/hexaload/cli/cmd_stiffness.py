"""``hexaload stiffness``: the paper's GSI against the stiffness a specimen sees on a rig with
hydraulic legs (issue 19, SPEC §11.3; :mod:`hexaload.studies.stiffness`)."""

from __future__ import annotations

from pathlib import Path

import typer

from hexaload.cli.common import (
    DASHBOARD_OPTION,
    JOBS_OPTION,
    SCHEDULER_FILE_OPTION,
    SCHEDULER_OPTION,
    guard_output,
    load_rig,
    open_scheduler,
)


def register(app: typer.Typer) -> None:
    @app.command("stiffness")
    def stiffness_cmd(
        run: Path = typer.Option(
            ..., "--run", help="A `hexaload reproduce` folder (its GSI-based front) or a finished `hexaload optimize` run folder."
        ),
        out: Path = typer.Option(..., "--out", "-o", help="Output folder (files staged, written together)."),
        rig: Path | None = typer.Option(
            None, "--rig",
            help="TOML \\[rig] of the realistic rig (over the default rig). Default: the run's rig with the study's "
            "hydraulic legs (Ø100 bore, Ø70 rod, Ø160 barrel, 0.5 l dead volume; docs/stiffness.md).",
        ),
        jobs: int = JOBS_OPTION,
        scheduler: str | None = SCHEDULER_OPTION,
        scheduler_file: Path | None = SCHEDULER_FILE_OPTION,
        dashboard: bool = DASHBOARD_OPTION,
    ) -> None:
        """Rank the front's designs by the paper's GSI and by the realistic stiffness along n at Q; the selection under each."""
        from hexaload.studies.stiffness import run_stiffness

        guard_output(out, kind="stiffness", inputs={"run": run, "rig": rig})
        real_rig = load_rig(rig) if rig is not None else None
        with open_scheduler(scheduler, scheduler_file, jobs, dashboard=dashboard) as sched:
            _, md = run_stiffness(run, out, real_rig=real_rig, scheduler=sched)
        typer.echo(md, nl=False)
        typer.echo(f"written to {out}")
