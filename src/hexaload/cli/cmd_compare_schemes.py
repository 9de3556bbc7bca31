"""``hexaload compare-schemes``: the schemes' final fronts (Figure 8) and top-50 means (Table 2)."""

from __future__ import annotations

from pathlib import Path

import typer

from hexaload.cli.common import write_report_html


def register(app: typer.Typer) -> None:
    @app.command("compare-schemes")
    def compare_schemes_cmd(
        run: list[Path] = typer.Option(..., "--run", help="A finished `hexaload optimize` run folder. Repeatable."),
        out: Path = typer.Option(..., "--out", help="Output folder (files staged, written together)."),
        top: int = typer.Option(50, "--top", min=1, help="Size of the elite subset of each front."),
        ranking: str = typer.Option(
            "ideal-distance", "--ranking", help="How the elite subset is ranked: ideal-distance or crowding."
        ),
    ) -> None:
        """Figure 8 and Table 2 of the paper from one run folder per scheme."""
        from hexaload.cli.common import guard_output
        from hexaload.studies.schemes import load_and_compare, write_comparison

        guard_output(out, kind="compare-schemes", inputs={"run": list(run)})

        comp = load_and_compare(list(run), n_top=top, ranking=ranking)
        config = {"runs": [str(r) for r in run], "top": top, "ranking": ranking}
        write_comparison(comp, out, command="compare-schemes", config=config)
        write_report_html(out)
        for f, t, m in zip(comp.fronts, comp.top, comp.means, strict=True):
            typer.echo(
                f"{f.label:<12} top {len(t):>3} of {len(f.objectives):>3}: WSI {m[0]:.3f} deg, GSI {m[1]:.4f} kN/um, GLI {m[2]:.4f}"
            )
        typer.echo(f"top {comp.n_top}: {comp.caption}; written to {out}")
