"""``hexaload compare-posture``: fixed-posture platform against posture adjustment (SPEC §9)."""

from __future__ import annotations

from pathlib import Path

import typer

from hexaload.cli.common import QUIET_OPTION, RIG_OPTION, guard_output, load_rig


def register(app: typer.Typer) -> None:
    @app.command("compare-posture")
    def compare_posture_cmd(
        design: str = typer.Option(..., "--design", help="Built-in name (baseline, paper-optimum) or five numbers."),
        out: Path = typer.Option(..., "--out", help="Output folder (created; files staged, written together)."),
        rig: Path | None = RIG_OPTION,
        psi_min: float = typer.Option(0.0, "--psi-min", help="Smallest polar angle psi, deg."),
        psi_max: str = typer.Option("25", "--psi-max", help="Largest polar angle psi, deg, or 'wsi' for the design's WSI."),
        psi_step: float = typer.Option(1.0, "--psi-step", help="Polar-angle step, deg."),
        phi_min: float = typer.Option(0.0, "--phi-min", help="Smallest azimuth phi, deg."),
        phi_max: float = typer.Option(360.0, "--phi-max", help="Largest azimuth phi, deg."),
        phi_step: float = typer.Option(5.0, "--phi-step", help="Azimuth step, deg."),
        force: float | None = typer.Option(None, "--force", help="Force magnitude, N (default: the rig's test_force)."),
        quiet: bool = QUIET_OPTION,
    ) -> None:
        """Max leg force of a fixed-posture platform vs the posture-adjusting pose over (phi, psi)."""
        from hexaload.model import parse_design
        from hexaload.studies.posture import compare_posture, run_compare_posture

        guard_output(out, kind="compare-posture", inputs={"rig": rig})
        rig_obj = load_rig(rig)
        d = parse_design(design)
        comp = compare_posture(
            d,
            rig_obj,
            psi_min_deg=psi_min,
            psi_max_deg=psi_max,
            psi_step_deg=psi_step,
            phi_min_deg=phi_min,
            phi_max_deg=phi_max,
            phi_step_deg=phi_step,
            force_N=force,
            show_progress=not quiet,
        )
        config = {
            "design": design,
            "design_vector": d.to_array().tolist(),
            "rig": rig_obj,
            "psi_deg": [float(comp.psi_deg[0]), float(comp.psi_deg[-1]), psi_step],
            "phi_deg": [float(comp.phi_deg[0]), float(comp.phi_deg[-1]), phi_step],
            "force_N": comp.force_N,
        }
        run_compare_posture(comp, out, name=design, command="compare-posture", config=config)
        s = comp.summary()["feasible"]
        if s is None:
            typer.echo(f"no feasible cell on the grid; files written to {out}")
            return
        a, b = s["largest_reduction_at"], s["largest_increase_at"]
        typer.echo(
            f"largest reduction {s['largest_reduction_N'] + 0.0:.1f} N at phi {a['phi_deg']:g}, psi {a['psi_deg']:g} deg; "
            f"largest increase {s['largest_increase_N'] + 0.0:.1f} N at phi {b['phi_deg']:g}, psi {b['psi_deg']:g} deg "
            f"(feasible cells, f = {comp.force_N:g} N); written to {out}"
        )
