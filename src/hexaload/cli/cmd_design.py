"""``hexaload design``: the designer's whole pipeline on a study file (resumable, stage by stage).

Exit codes: 0 a design was selected; 4 (``EXIT_NO_FEASIBLE``) no design of the final front meets
every constraint (``selected.json`` says which constraint binds most often); 2 bad input; 1 a task
failed; 130/143 interrupted (Ctrl-C/SIGTERM; run it again to resume).
"""

from __future__ import annotations

from pathlib import Path

import typer

from hexaload.cli.common import (
    DASHBOARD_OPTION,
    EXIT_NO_FEASIBLE,
    JOBS_OPTION,
    QUIET_OPTION,
    SCHEDULER_FILE_OPTION,
    SCHEDULER_OPTION,
    guard_output,
    open_scheduler,
)


def register(app: typer.Typer) -> None:
    @app.command("design")
    def design_cmd(
        study: str = typer.Option(..., "--study", help="Study file (TOML; `hexaload study init`), or 'paper'."),
        out: Path = typer.Option(..., "--out", "-o", help="Run folder of the study (resumable)."),
        jobs: int = JOBS_OPTION,
        scheduler: str | None = SCHEDULER_OPTION,
        scheduler_file: Path | None = SCHEDULER_FILE_OPTION,
        dashboard: bool = DASHBOARD_OPTION,
        quiet: bool = QUIET_OPTION,
    ) -> None:
        """Sample, fit, optimise, refine, verify with the full model, select, plan the campaign.

        Writes OUT/selected.json, OUT/report.md and one folder per stage; run again to continue.
        """
        from hexaload.studies.design import run_design_study
        from hexaload.studies.study_file import BUILTIN_STUDIES, load_study

        guard_output(out, kind="design", inputs={} if study in BUILTIN_STUDIES else {"study": Path(study)})
        st = load_study(study)

        def on_stage(name: str, what: str) -> None:
            if not quiet:
                typer.echo(f"[{what:>5}] {name}", err=True)

        with open_scheduler(scheduler, scheduler_file, jobs, dashboard=dashboard) as sched:
            res = run_design_study(st, out, scheduler=sched, show_progress=not quiet, on_stage=on_stage)
        sel = res.selected
        for note in res.notes:
            typer.echo(f"note: {note}", err=True)
        if not res.feasible:
            typer.echo(
                f"no design of the final front meets every constraint; most often violated: "
                f"{sel.get('most_violated_constraint')}; see {out / 'report.md'}",
                err=True,
            )
            raise typer.Exit(EXIT_NO_FEASIBLE)
        genes = ", ".join(f"{k} {v:.4g}" for k, v in sel["genes"].items())
        extra = ", ".join(f"{k} {v:.4g}" for k, v in sel["variables"].items() if k not in sel["genes"])
        objectives = ", ".join(f"{k} {sel['indices'][k]:.4g}" for k in sel["objectives"])
        typer.echo(f"selected ({sel['rule']}): {genes}" + (f"; {extra}" if extra else ""))
        typer.echo(f"full model: {objectives}; all constraints met; written to {out} (selected.json, report.md)")
