"""``hexaload select``: pick a design from a run's front, verify it with the full model."""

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
    write_report_html,
)


def register(app: typer.Typer) -> None:
    @app.command("select")
    def select_cmd(
        study: str | None = typer.Option(None, "--study", help="A design study file (or 'paper'): verify the run's front with the full model and apply the study's rule."),
        run: Path = typer.Option(..., "--run", help="A finished `hexaload optimize` run folder (the GSI-based one in the paper)."),
        out: Path = typer.Option(..., "--out", help="Output folder (files staged, written together)."),
        rule: str = typer.Option(
            "max-gsi", "--rule", help="max-gsi (paper), max-wsi, max-gli, compromise or max-gsi-improving."
        ),
        values: str = typer.Option(
            "run", "--values", help="Apply the rule to the run's values ('run', the paper's way) or to full-model values ('full')."
        ),
        rig: Path | None = typer.Option(None, "--rig", help="TOML \\[rig] for the full model (default: the run's rig)."),
        jobs: int = JOBS_OPTION,
        scheduler: str | None = SCHEDULER_OPTION,
        scheduler_file: Path | None = SCHEDULER_FILE_OPTION,
        dashboard: bool = DASHBOARD_OPTION,
    ) -> None:
        """Selected design, Table 4 against the baseline, Figure 9 and the front's full-model check."""
        from hexaload.studies.selection import select_design, write_selection

        if study is not None:
            from hexaload.cli.study_steps import select_with_study
            from hexaload.studies.study_file import BUILTIN_STUDIES

            guard_output(out, kind="select", inputs={"run": run, **({} if study in BUILTIN_STUDIES else {"study": Path(study)})})
            with open_scheduler(scheduler, scheduler_file, jobs, dashboard=dashboard) as sched:
                code = select_with_study(study, run=run, out=out, scheduler=sched)
            if code:
                raise typer.Exit(code)
            return

        guard_output(out, kind="select", inputs={"run": run, "rig": rig})
        the_rig = load_rig(rig) if rig is not None else None
        with open_scheduler(scheduler, scheduler_file, jobs, dashboard=dashboard) as sched:
            sel = select_design(run, rule=rule, values=values, rig=the_rig, scheduler=sched)
        config = {"run": str(run), "rule": rule, "values": values, "rig": sel.rig, "settings": sel.settings}
        write_selection(sel, out, command="select", config=config)
        write_report_html(out)
        s = sel.summary()
        d = ", ".join(f"{v:.4g}" for v in sel.design)
        b, x, imp = sel.baseline_full, sel.full_objectives, sel.improvement_pct
        typer.echo(f"selected ({rule}, {values} values): [{d}]")
        typer.echo(
            f"full model: WSI {x[0]:.2f} deg ({imp[0]:+.1f} %), GSI {x[1]:.4f} kN/um ({imp[1]:+.1f} %), "
            f"GLI {x[2]:.3f} ({imp[2]:+.1f} %) against baseline {b[0]:.2f} / {b[1]:.4f} / {b[2]:.3f}; "
            f"feasible {'yes' if sel.feasible_full[sel.index] else 'NO'}, beats baseline on all three "
            f"{'yes' if sel.beats_baseline else 'NO'}"
        )
        v = s["front_verification"]
        typer.echo(
            f"front: {v['n_front']} points, {v['n_feasible_full_model']} feasible and "
            f"{v['n_feasible_and_nondominated_full_model']} feasible & non-dominated under the full model; written to {out}"
        )
