"""``hexaload fit``: MARS surrogates of WSI, GSI, GLI with Table 1 and Figure 5 (paper §3.2.1)."""

from __future__ import annotations

from pathlib import Path

import typer

from hexaload.cli.common import (
    DASHBOARD_OPTION,
    JOBS_OPTION,
    QUIET_OPTION,
    SCHEDULER_FILE_OPTION,
    SCHEDULER_OPTION,
    guard_output,
    open_scheduler,
)
from hexaload.cli.study_steps import STUDY_OPTION


def register(app: typer.Typer) -> None:
    @app.command("fit")
    def fit(
        study: str | None = STUDY_OPTION,
        train: Path = typer.Option(..., "--train", help="Training samples (hexaload sample output)."),
        holdout: Path | None = typer.Option(None, "--holdout", help="Independent hold-out samples (another seed); needed without --study."),
        out: Path = typer.Option(..., "--out", "-o", help="Output folder: the surrogate folder and the reports."),
        degree: int = typer.Option(2, "--degree", help="MARS interaction degree (1-5; paper/SPEC: 2)."),
        folds: int = typer.Option(10, "--folds", help="Cross-validation folds (paper: 10)."),
        cv_seed: int = typer.Option(0, "--cv-seed", help="Seed of the fold split (>= 0)."),
        nk: int | None = typer.Option(
            None, "--nk", help="MARS forward-pass term limit incl. intercept (default earth's: 21 for 5 genes)."
        ),
        drop_nan: bool = typer.Option(
            False, "--drop-nan", help="Leave rows with a NaN objective out (listed in excluded_rows.csv) instead of failing."
        ),
        jobs: int = JOBS_OPTION,
        scheduler: str | None = SCHEDULER_OPTION,
        scheduler_file: Path | None = SCHEDULER_FILE_OPTION,
        dashboard: bool = DASHBOARD_OPTION,
        quiet: bool = QUIET_OPTION,
    ) -> None:
        """Fit one MARS per objective; write Table 1 (k-fold CV), hold-out metrics, Figure 5, models."""
        from hexaload.model.vocabulary import OBJECTIVE_LABELS, OBJECTIVES
        from hexaload.studies.fit import run_fit

        if study is not None:
            from hexaload.cli.study_steps import fit_with_study
            from hexaload.studies.study_file import BUILTIN_STUDIES

            guard_output(out, kind="fit", inputs={"train": train, **({} if study in BUILTIN_STUDIES else {"study": Path(study)})})
            with open_scheduler(scheduler, scheduler_file, jobs, dashboard=dashboard) as sched:
                fit_with_study(study, train=train, out=out, scheduler=sched)
            return
        if holdout is None:
            raise ValueError("--holdout FILE is needed (an independent sample of the paper's box, another --seed)")

        guard_output(out, kind="fit", inputs={"train": train, "holdout": holdout})
        with open_scheduler(scheduler, scheduler_file, jobs, dashboard=dashboard) as sched:
            rep = run_fit(train, holdout, out, degree=degree, folds=folds, cv_seed=cv_seed, scheduler=sched,
                          drop_nan=drop_nan, mars_params=None if nk is None else {"nk": nk},
                          show_progress=not quiet)  # fmt: skip
        for o in OBJECTIVES:
            c, h = rep.cv.metrics[o], rep.holdout[o]
            typer.echo(
                f"{OBJECTIVE_LABELS[o]:>12}: CV MSE {c['mse']:.4g}, R² {c['r2']:.4f}, GCV {c['gcv']:.4g}, "
                f"NRMSE {c['nrmse']:.4g} | hold-out R² {h['r2']:.4f}, RMSE {h['rmse']:.4g}, "
                f"{100 * h['inside_1.96sigma']:.1f} % inside μ±1.96σ"
            )
        dropped = len(rep.train.excluded) + len(rep.holdout_set.excluded)
        if dropped:
            typer.echo(f"left out {dropped} row(s) with a NaN objective (see {out / 'excluded_rows.csv'})", err=True)
        typer.echo(f"wrote the surrogates and reports to {out}", err=True)
