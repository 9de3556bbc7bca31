"""``hexaload tolerance``: spread of the indices under joint-position errors (beyond the paper)."""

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
    @app.command("tolerance")
    def tolerance_cmd(
        design: str = typer.Option(..., "--design", "-d", help="Built-in name or five comma-separated genes."),
        out: Path = typer.Option(..., "--out", "-o", help="Output folder."),
        sigma: float = typer.Option(0.5, "--sigma", help="Joint-position error per coordinate, mm (1 sigma)."),
        n: int = typer.Option(200, "--n", min=1, help="Number of perturbed rigs."),
        seed: int = typer.Option(0, "--seed", min=0, help="Seed of the errors."),
        rig: Path | None = RIG_OPTION,
        jobs: int = JOBS_OPTION,
        scheduler: str | None = SCHEDULER_OPTION,
        scheduler_file: Path | None = SCHEDULER_FILE_OPTION,
        dashboard: bool = DASHBOARD_OPTION,
        quiet: bool = QUIET_OPTION,
    ) -> None:
        """Monte Carlo of WSI, GSI, GLI when every joint centre is off by N(0, sigma) per axis."""
        from hexaload.io import progress
        from hexaload.model.design import parse_design
        from hexaload.studies.tolerance import tolerance_study, write_tolerance

        guard_output(out, kind="tolerance", inputs={"rig": rig})
        d = parse_design(design)
        the_rig = load_rig(rig)
        with open_scheduler(scheduler, scheduler_file, jobs, dashboard=dashboard) as sched, progress(
            "tolerance samples", n, enabled=not quiet
        ) as bar:
            res = tolerance_study(d, the_rig, sigma_joint_mm=sigma, n_samples=n, seed=seed, scheduler=sched,
                                  on_progress=bar.advance)  # fmt: skip
        config = {"design": d, "rig": the_rig, "sigma_mm": sigma, "n": n}
        md = write_tolerance(res, out, label=design, config=config)
        typer.echo(md, nl=False)
