"""``hexaload calibrate``: search the rig parameters closest to the paper's Table 4 (SPEC §8)."""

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


def register(app: typer.Typer) -> None:
    @app.command("calibrate")
    def calibrate_cmd(
        out: Path | None = typer.Option(None, "--out", "-o", help="Run folder for the study."),
        score: bool = typer.Option(
            False, "--score", help="Only score the rig of --rig (or the default rig) against Table 4."
        ),
        rig: Path | None = RIG_OPTION,
        samples: int = typer.Option(2000, "--samples", min=1, help="Latin-hypercube samples per loading side."),
        refine: int = typer.Option(4, "--refine", min=0, help="Nelder-Mead refinements from the best samples."),
        refine_iter: int = typer.Option(150, "--refine-iter", min=1, help="Evaluations per refinement."),
        seed: int = typer.Option(0, "--seed", help="Seed of the Latin hypercube."),
        jobs: int = JOBS_OPTION,
        scheduler: str | None = SCHEDULER_OPTION,
        scheduler_file: Path | None = SCHEDULER_FILE_OPTION,
        dashboard: bool = DASHBOARD_OPTION,
        quiet: bool = QUIET_OPTION,
    ) -> None:
        """Find the rig whose indices of baseline and paper-optimum come closest to Table 4.

        Writes samples.csv (every rig evaluated), best_rig.toml, ordering_rig.toml,
        report.md and run.json into OUT.
        """
        from hexaload.studies.calibration import (
            CalibrationSpace,
            calibrate,
            score_markdown,
            score_rig,
            write_calibration,
        )

        if score:
            typer.echo(score_markdown(score_rig(load_rig(rig), refit_rigidity=False)))
            return
        if out is None:
            raise ValueError("--out DIR is needed for a calibration study (or use --score)")
        if rig is not None:
            raise ValueError("--rig is only used with --score; the study searches the rig parameters")
        guard_output(out, kind="calibrate")
        from hexaload.io import progress

        space = CalibrationSpace()
        total = samples * len(space.loading_sides) + refine * refine_iter
        with open_scheduler(scheduler, scheduler_file, jobs, dashboard=dashboard) as sched, progress(
            "calibrating rig", total, enabled=not quiet
        ) as bar:
            result = calibrate(
                space, n_samples=samples, refine=refine, refine_iter=refine_iter, seed=seed, scheduler=sched,
                on_progress=bar.advance,
            )
        settings = {"samples": samples, "refine": refine, "refine_iter": refine_iter, "jobs": jobs}
        report = write_calibration(result, out, space=space, settings=settings, seed=seed)
        typer.echo(report)
