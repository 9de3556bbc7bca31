"""``hexaload study init|check``: write a commented study file; validate one and show the problem."""

from __future__ import annotations

from pathlib import Path

import typer


def register(app: typer.Typer) -> None:
    study = typer.Typer(no_args_is_help=True, help="Study files of `hexaload design`: a template, and a check.")

    @study.command("init")
    def init_cmd(
        out: Path = typer.Option(..., "--out", "-o", help="The study file to write (TOML)."),
        overwrite: bool = typer.Option(False, "--overwrite", help="Replace an existing file."),
    ) -> None:
        """Write a commented study file to start from (it validates as it is)."""
        from hexaload.cli.common import guard_output
        from hexaload.io import atomic_write_text
        from hexaload.studies.study_file import study_template

        guard_output(out, kind="study init", folder=False, replace=overwrite)
        atomic_write_text(out, study_template())
        typer.echo(f"wrote {out}; check it with `hexaload study check {out}`")

    @study.command("check")
    def check_cmd(
        file: str = typer.Argument(..., help="A study file, or the built-in study 'paper'."),
    ) -> None:
        """Validate a study file and print the resolved problem."""
        from hexaload.model.registry import INDICES
        from hexaload.studies.study_file import describe_study, load_study

        st = load_study(file)
        typer.echo(describe_study(st), nl=False)
        typer.echo("indices: " + ", ".join(f"{n} ({s.sense})" for n, s in INDICES.items()))

    app.add_typer(study, name="study")
