"""``hexaload report``: rebuild ``report.html`` of a finished run folder from its files."""

from __future__ import annotations

from pathlib import Path

import typer


def register(app: typer.Typer) -> None:
    @app.command("report")
    def report_cmd(
        run_dir: Path = typer.Argument(..., help="A run folder (of `hexaload reproduce`, optimize, select, ...)."),
    ) -> None:
        """Write RUN_DIR/report.html: every table and interactive figure, one file that opens offline.

        Nothing is recomputed but the workspace maps of the compared designs (milliseconds); a
        stage that did not run is shown as missing.
        """
        from hexaload.studies.report import html_report

        report = html_report(run_dir)  # ValueError (exit 2) for a folder that is not a run folder
        path = report.write()
        missing = [s.key for s in report.sections if s.missing]
        size = path.stat().st_size / 1e6
        typer.echo(
            f"wrote {path} ({size:.1f} MB, {len(report.figure_names())} figures"
            + (f"; missing: {', '.join(missing)}" if missing else "")
            + ")"
        )
