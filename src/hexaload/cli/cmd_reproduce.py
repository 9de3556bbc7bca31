"""``hexaload reproduce``: the whole study on the default rig and settings (resumable)."""

from __future__ import annotations

from pathlib import Path

import typer

from hexaload.cli.common import (
    DASHBOARD_OPTION,
    QUIET_OPTION,
    RIG_OPTION,
    SCHEDULER_FILE_OPTION,
    SCHEDULER_OPTION,
    guard_output,
    load_rig,
    open_scheduler,
)


def register(app: typer.Typer) -> None:
    @app.command("reproduce")
    def reproduce_cmd(
        out: Path = typer.Option(Path("runs/reproduce"), "--out", "-o", help="Run folder of the study."),
        rig: Path | None = RIG_OPTION,
        seed: int = typer.Option(1, "--seed", min=0, help="Base seed of the study."),
        jobs: int = typer.Option(2, "--jobs", "-j", min=1, help="Worker processes (the same as --scheduler local:N)."),
        scheduler: str | None = SCHEDULER_OPTION,
        scheduler_file: Path | None = SCHEDULER_FILE_OPTION,
        dashboard: bool = DASHBOARD_OPTION,
        quick: bool = typer.Option(False, "--quick", help="Small sizes: a smoke test in seconds."),
        only: list[str] | None = typer.Option(None, "--only", help="Run just this stage (repeatable)."),
        redo: bool = typer.Option(False, "--redo", help="Run finished stages again."),
        quiet: bool = QUIET_OPTION,
    ) -> None:
        """Run the paper's study stage by stage into OUT; run again to continue after an interruption.

        Writes OUT/report.md with every table and figure, OUT/stages.json and OUT/run.json.
        """
        from hexaload.studies.reproduce import ReproduceSettings, reproduce

        guard_output(out, kind="reproduce", inputs={"rig": rig})
        settings = ReproduceSettings(seed=seed, quick=quick)
        the_rig = load_rig(rig)

        def on_stage(name: str, what: str) -> None:
            if not quiet:
                typer.echo(f"[{what:>5}] {name}", err=True)

        with open_scheduler(scheduler, scheduler_file, jobs, dashboard=dashboard, default_jobs=2) as sched:
            reproduce(out, the_rig, settings, only=only, redo=redo, show_progress=not quiet, on_stage=on_stage,
                      scheduler=sched)  # fmt: skip
        typer.echo(f"study written to {out} (see {out / 'report.md'} and {out / 'report.html'})")
