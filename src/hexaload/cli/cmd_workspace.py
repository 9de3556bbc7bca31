"""``hexaload workspace``: the paper's Figures 2 and 10 for one design or two side by side."""

from __future__ import annotations

from pathlib import Path

import typer

from hexaload.cli.common import RIG_OPTION, guard_output, load_rig


def register(app: typer.Typer) -> None:
    @app.command("workspace")
    def workspace(
        design: list[str] = typer.Option(
            ..., "--design", "-d", help="Built-in name or five comma-separated genes; give one or two."
        ),
        out: Path = typer.Option(..., "--out", "-o", help="Output folder."),
        rig: Path | None = RIG_OPTION,
        phi_step: float = typer.Option(2.0, "--phi-step", help="Azimuth step of the maps, deg."),
        n_psi: int = typer.Option(60, "--n-psi", help="Polar-angle samples of the maps."),
        fmt: str = typer.Option("png", "--format", help="Figure format: png, svg or pdf."),
    ) -> None:
        """Draw Figure 2 (boundary and regular cap) and Figure 10 (3-D workspace, profiles,
        LLI and LSI surfaces), and write the boundaries as CSV."""
        from hexaload.model.design import parse_design
        from hexaload.studies.workspace import write_workspace_outputs

        guard_output(out, kind="workspace", inputs={"rig": rig})
        parsed = [parse_design(t) for t in design]
        maps = write_workspace_outputs(out, design, parsed, load_rig(rig), phi_step_deg=phi_step, n_psi=n_psi, fmt=fmt)
        for label, m in zip(design, maps, strict=True):
            typer.echo(f"{label}: WSI {m.wsi_deg:.2f} deg, GSI {m.gsi_kn_per_um:.4f} kN/um, GLI {m.gli:.4f}")
        typer.echo(f"wrote figures and boundary.csv to {out}", err=True)
