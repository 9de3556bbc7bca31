"""``hexaload compare-optimizers``: NSGA-II schemes against NSGA-III, SPEA2, MOEA/D and MOPSO
(paper Table 3 and Figure A1)."""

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
    @app.command("compare-optimizers")
    def compare_optimizers(
        models: Path | None = typer.Option(
            None, "--models", help="Surrogate folder (written by `hexaload fit`); needed for --model surrogate."
        ),
        eta: Path | None = typer.Option(
            None, "--eta", help="eta.json of the weighted schemes (default: MODELS/eta.json if present)."
        ),
        out: Path = typer.Option(..., "--out", "-o", help="Study folder (one sub-folder per run; resumable)."),
        seeds: int = typer.Option(5, "--seeds", min=1, help="Number of seeds per method."),
        first_seed: int = typer.Option(0, "--first-seed", min=0, help="Seeds are FIRST..FIRST+N-1."),
        pop: int = typer.Option(200, "--pop", min=4, help="Population size of every method."),
        gen: int = typer.Option(100, "--gen", min=1, help="Generations (1 = the initial population)."),
        model: str = typer.Option("surrogate", "--model", help="Objectives from the 'surrogate' or the 'full' model."),
        methods: str | None = typer.Option(
            None,
            "--methods",
            help="Comma-separated subset of nsga2-unweighted, nsga2-gsi, nsga2-wsi, nsga2-gli, nsga3, spea2, "
            "moead, mopso (default: all).",
        ),
        rig: Path | None = RIG_OPTION,
        jobs: int = JOBS_OPTION,
        scheduler: str | None = SCHEDULER_OPTION,
        scheduler_file: Path | None = SCHEDULER_FILE_OPTION,
        dashboard: bool = DASHBOARD_OPTION,
        wsi_min: float = typer.Option(25.0, "--wsi-min", help="Constraint WSI >= this, deg."),
        quiet: bool = QUIET_OPTION,
    ) -> None:
        """Run every method over the same seeds and budget; write Table 3 and Figure A1.

        Runs that finished before are not redone; an interrupted NSGA-II run continues from its
        checkpoint.
        """
        from hexaload.optimisation.problem import mechanism_problem
        from hexaload.studies.optimisers import METHODS, run_optimiser_study

        guard_output(out, kind="compare-optimizers", inputs={"models": models, "eta_file": eta, "rig": rig})
        chosen = METHODS if methods is None else tuple(m.strip() for m in methods.split(",") if m.strip())
        sched = open_scheduler(scheduler, scheduler_file, jobs, dashboard=dashboard)
        # runs are tasks on the scheduler; a run made in this process (one run left) evaluates
        # a full-model population on the scheduler instead
        problem, eta_vectors, desc = mechanism_problem(
            model, models=models, eta_file=eta, rig=load_rig(rig), scheduler=sched, wsi_min=wsi_min
        )
        seed_list = tuple(range(first_seed, first_seed + seeds))
        typer.echo(
            f"compare-optimizers: {len(chosen)} methods x {len(seed_list)} seeds, pop {pop} x gen {gen} "
            f"({pop * gen} evaluations each), model {model}",
            err=True,
        )
        with sched:
            study = run_optimiser_study(
                problem,
                out,
                eta=eta_vectors,
                seeds=seed_list,
                pop_size=pop,
                n_gen=gen,
                methods=chosen,
                show_progress=not quiet,
                description=desc,
                scheduler=sched,
            )
        write_report_html(out)
        typer.echo((out / "table3.md").read_text(encoding="utf-8"))
        typer.echo(
            f"{len(study.ran)} runs made, {len(study.skipped)} found finished; reference front "
            f"{len(study.reference)} points; written to {out}",
            err=True,
        )
