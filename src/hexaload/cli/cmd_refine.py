"""``hexaload refine``: surrogate refinement rounds (beyond the paper)."""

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
    @app.command("refine")
    def refine_cmd(
        study: str | None = STUDY_OPTION,
        train: Path = typer.Option(..., "--train", help="Training sample (from `hexaload sample`)."),
        out: Path = typer.Option(..., "--out", "-o", help="Folder of the rounds (resumable)."),
        scheme: str = typer.Option("gsi", "--scheme", help="Weighting scheme: unweighted, gsi, wsi or gli."),
        eta: Path | None = typer.Option(None, "--eta", help="eta.json of the weighted schemes."),
        rounds: int | None = typer.Option(None, "--rounds", min=1, help="Refinement rounds (default 3; with --study 1 + its refine_rounds)."),
        seed: int = typer.Option(1, "--seed", min=0, help="Seed of the first round's NSGA-II."),
        pop: int = typer.Option(200, "--pop", min=4, help="Population size."),
        gen: int = typer.Option(100, "--gen", min=1, help="Generations per round."),
        wsi_min: float = typer.Option(25.0, "--wsi-min", help="Constraint WSI >= this, deg."),
        nk: int | None = typer.Option(None, "--nk", min=3, help="MARS forward-pass term limit (default: earth's)."),
        rig: Path | None = RIG_OPTION,
        jobs: int = JOBS_OPTION,
        scheduler: str | None = SCHEDULER_OPTION,
        scheduler_file: Path | None = SCHEDULER_FILE_OPTION,
        dashboard: bool = DASHBOARD_OPTION,
        quiet: bool = QUIET_OPTION,
    ) -> None:
        """Fit MARS, optimise on it, evaluate the front with the full model, add it to the data; repeat.

        Writes round_R/{models,run,data.csv}, rounds.csv and run.json into OUT.
        """
        from hexaload.optimisation.schemes import load_scheme
        from hexaload.studies.refinement import refine_surrogates
        from hexaload.surrogate.fitting import read_samples

        if study is not None:
            from hexaload.cli.study_steps import refine_with_study
            from hexaload.studies.study_file import BUILTIN_STUDIES

            guard_output(out, kind="refine", inputs={"train": train, **({} if study in BUILTIN_STUDIES else {"study": Path(study)})})
            with open_scheduler(scheduler, scheduler_file, jobs, dashboard=dashboard) as sched:
                refine_with_study(study, train=train, out=out, rounds=rounds, seed=seed, scheduler=sched, quiet=quiet)
            return
        rounds = 3 if rounds is None else rounds

        guard_output(out, kind="refine", inputs={"train": train, "eta_file": eta, "rig": rig})
        samples = read_samples(train, role="training")

        def report(s) -> None:
            if not quiet:
                typer.echo(
                    f"round {s['round']}: {s['rows_fitted']} rows fitted; front {s['front']}, feasible under the full "
                    f"model {s['feasible_full']}, better than baseline {s['beat_baseline_full']}; surrogate WSI bias "
                    f"{s['bias_wsi_deg']:+.2f} deg",
                    err=True,
                )

        the_scheme, the_rig = load_scheme(scheme, eta), load_rig(rig)
        with open_scheduler(scheduler, scheduler_file, jobs, dashboard=dashboard) as sched:
            res = refine_surrogates(
                samples.X, samples.Y, the_scheme, out, rounds=rounds, seed=seed, pop_size=pop, n_gen=gen,
                rig=the_rig, wsi_min=wsi_min, nk=nk, scheduler=sched, show_progress=not quiet, on_round=report,
            )
        last = res.rounds[-1]
        typer.echo(
            f"{len(res.rounds)} rounds; last front: {last['feasible_full']} of {last['front']} feasible under the full "
            f"model, {last['beat_baseline_full']} better than the baseline; select from {res.last_run}"
        )
