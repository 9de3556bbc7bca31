"""``hexaload single-objective``: standard η, weighted η, SA-SBX and Dynamic-PM on each of GLI,
GSI and WSI alone (paper Figure 7)."""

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
    write_report_html,
)


def register(app: typer.Typer) -> None:
    @app.command("single-objective")
    def single_objective(
        models: Path | None = typer.Option(
            None, "--models", help="Surrogate folder (written by `hexaload fit`); needed for --model surrogate."
        ),
        eta: Path | None = typer.Option(
            None, "--eta", help="eta.json with the per-objective eta vectors (default: MODELS/eta.json if present)."
        ),
        out: Path = typer.Option(..., "--out", "-o", help="Study folder (one file per run; resumable)."),
        seeds: int = typer.Option(10, "--seeds", min=1, help="Number of seeds (the same for every variant)."),
        first_seed: int = typer.Option(0, "--first-seed", min=0, help="Seeds are FIRST..FIRST+N-1."),
        model: str = typer.Option("surrogate", "--model", help="Objectives from the 'surrogate' or the 'full' model."),
        tasks: str = typer.Option("gli,gsi,wsi", "--tasks", help="Comma-separated subset of gli, gsi, wsi."),
        variants: str = typer.Option(
            "standard,weighted,sa-sbx,dynamic-pm", "--variants", help="Comma-separated subset of the operator settings."
        ),
        pop_gli: int = typer.Option(40, "--pop-gli", min=2, help="Population of the GLI task."),
        gen_gli: int = typer.Option(60, "--gen-gli", min=1, help="Generations of the GLI task."),
        pop_gsi: int = typer.Option(60, "--pop-gsi", min=2, help="Population of the GSI task."),
        gen_gsi: int = typer.Option(150, "--gen-gsi", min=1, help="Generations of the GSI task."),
        pop_wsi: int = typer.Option(40, "--pop-wsi", min=2, help="Population of the WSI task."),
        gen_wsi: int = typer.Option(60, "--gen-wsi", min=1, help="Generations of the WSI task."),
        rig: Path | None = RIG_OPTION,
        jobs: int = JOBS_OPTION,
        scheduler: str | None = SCHEDULER_OPTION,
        scheduler_file: Path | None = SCHEDULER_FILE_OPTION,
        dashboard: bool = DASHBOARD_OPTION,
        wsi_min: float = typer.Option(25.0, "--wsi-min", help="Constraint WSI >= this (GLI and GSI tasks), deg."),
        quiet: bool = QUIET_OPTION,
    ) -> None:
        """Maximise each index alone with four operator settings over the same seeds (Figure 7)."""
        from hexaload.optimisation.problem import mechanism_problem
        from hexaload.studies.single_objective import run_single_objective_study

        guard_output(out, kind="single-objective", inputs={"models": models, "eta_file": eta, "rig": rig})
        sched = open_scheduler(scheduler, scheduler_file, jobs, dashboard=dashboard)
        # runs are tasks on the scheduler; a run made in this process (one run left) evaluates
        # a full-model population on the scheduler instead
        problem, eta_vectors, desc = mechanism_problem(
            model, models=models, eta_file=eta, rig=load_rig(rig), scheduler=sched, wsi_min=wsi_min
        )
        task_list = tuple(t.strip() for t in tasks.split(",") if t.strip())
        variant_list = tuple(v.strip() for v in variants.split(",") if v.strip())
        settings = {"gli": (pop_gli, gen_gli), "gsi": (pop_gsi, gen_gsi), "wsi": (pop_wsi, gen_wsi)}
        with sched:
            study = run_single_objective_study(
                problem,
                out,
                eta=eta_vectors,
                seeds=tuple(range(first_seed, first_seed + seeds)),
                tasks=task_list,
                variants=variant_list,
                settings={t: settings[t] for t in task_list if t in settings},
                show_progress=not quiet,
                description=desc,
                scheduler=sched,
            )
        write_report_html(out)
        typer.echo((out / "summary.md").read_text(encoding="utf-8"))
        typer.echo(f"{len(study.ran)} runs made, {len(study.skipped)} found finished; written to {out}", err=True)
