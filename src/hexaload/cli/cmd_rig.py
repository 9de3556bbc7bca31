"""``hexaload rig show|plan-calibration|identify``: the rig's parameters, and the kinematic
calibration of a built rig (SPEC §12; ``hexaload calibrate`` is the other calibration, of the
rig defaults against the paper's Table 4)."""

from __future__ import annotations

from pathlib import Path

import typer

from hexaload.cli.common import RIG_OPTION, guard_output, load_rig


def register(app: typer.Typer) -> None:
    rig_app = typer.Typer(no_args_is_help=True, help="Rig parameters (SPEC §1) and the calibration of a built rig (SPEC §12).")

    @rig_app.command("show")
    def show(rig: Path | None = RIG_OPTION) -> None:
        """Print the rig (defaults, or FILE's overrides applied) as a TOML [rig] table."""
        typer.echo(load_rig(rig).to_toml(), nl=False)

    @rig_app.command("plan-calibration")
    def plan_calibration_cmd(
        design: str = typer.Option(..., "--design", "-d", help="Built-in name (baseline, paper-optimum) or five numbers."),
        out: Path = typer.Option(..., "--out", help="Pose table CSV to write (pose, x_mm..z_mm, qw..qz, l1_mm..l6_mm; metadata in <out>.run.json)."),
        rig: Path | None = RIG_OPTION,
        n: int = typer.Option(30, "--n", help="Measurement poses (at least 7; 30 or more recommended)."),
        seed: int = typer.Option(0, "--seed", min=0, help="Seed of the candidate poses and the exchange order (0 is a real seed)."),
        candidates: int = typer.Option(3000, "--candidates", help="Feasible candidate poses the n poses are chosen from."),
        max_angle: float = typer.Option(30.0, "--max-angle", help="Largest rotation of a candidate from home, deg."),
        max_translation: float | None = typer.Option(None, "--max-translation", help="Largest translation of a candidate per axis, mm (default: the stroke)."),
        margin: float = typer.Option(2.0, "--margin", help="Distance of every leg from the stroke ends, mm (room for the built rig's errors)."),
        overwrite: bool = typer.Option(False, "--overwrite", help="Replace an existing --out file."),
    ) -> None:
        """Measurement poses inside the feasible workspace that make B_i, A_i, o_i well identifiable (max. smallest singular value)."""
        from hexaload.model import parse_design
        from hexaload.runs.metadata import sidecar_path
        from hexaload.studies.rig_calibration import plan_calibration, write_calibration_plan

        guard_output(out, kind="rig plan-calibration", folder=False, replace=overwrite, inputs={"rig": rig},
                     outputs=[sidecar_path(out)])
        d = parse_design(design)
        result = plan_calibration(d, load_rig(rig), n=n, seed=seed, candidates=candidates, max_angle_deg=max_angle,
                                  max_translation_mm=max_translation, margin_mm=margin)
        write_calibration_plan(result, out, command="rig plan-calibration", config={"design": design})
        o, r = result.poses.observability, result.poses.random_observability
        typer.echo(
            f"{n} poses chosen from {result.poses.candidates} feasible candidates ({result.poses.drawn} drawn): smallest singular "
            f"value {o.sigma_min:.4g} (random choice: {r.sigma_min:.4g}), condition number {o.condition:.4g}; written to {out}"
        )
        for w in result.warnings:
            typer.echo(f"warning: {w}", err=True)

    @rig_app.command("identify")
    def identify_cmd(
        measurements: Path = typer.Option(..., "--measurements", help="CSV, one row per measured pose: x_mm, y_mm, z_mm, qw, qx, qy, qz, l1_mm..l6_mm (a units row, a BOM or semicolons are accepted)."),
        design: str = typer.Option(..., "--design", "-d", help="Built-in name or five numbers: the design of the built rig."),
        out: Path = typer.Option(..., "--out", help="Calibrated rig TOML ([rig] with leg_offsets, [rig.joints]); reports <stem>.report.md and .json beside it."),
        rig: Path | None = typer.Option(None, "--rig", help="The nominal rig (TOML [rig] table): start of the fit and every other parameter of the calibrated rig."),
        tracker_sigma_mm: float | None = typer.Option(None, "--tracker-sigma-mm", help="Noise model: tracker position noise per axis, mm (weights the fit; default: unweighted)."),
        tracker_sigma_deg: float | None = typer.Option(None, "--tracker-sigma-deg", help="Noise model: tracker orientation noise per axis, deg."),
        encoder_sigma: float | None = typer.Option(None, "--encoder-sigma", help="Noise model: noise of the leg readings, mm."),
        overwrite: bool = typer.Option(False, "--overwrite", help="Replace an existing --out file."),
    ) -> None:
        """Fit the joints B_i, A_i and leg offsets o_i (42 parameters) to measured poses and leg readings."""
        from hexaload.model import parse_design
        from hexaload.runs.metadata import sidecar_path
        from hexaload.studies.rig_calibration import identify_rig, report_paths, write_identification

        md, js = report_paths(out)
        guard_output(out, kind="rig identify", folder=False, replace=overwrite, inputs={"measurements": measurements, "rig": rig},
                     outputs=[md, js, sidecar_path(out)])
        d = parse_design(design)
        result = identify_rig(measurements, d, load_rig(rig), tracker_sigma_mm=tracker_sigma_mm,
                              tracker_sigma_deg=tracker_sigma_deg, encoder_sigma_mm=encoder_sigma)
        cfg = {"measurements": str(measurements), "design": design, "design_vector": d.to_array().tolist(),
               "nominal_rig": result.nominal, "noise_model": result.noise}
        write_identification(result, out, command="rig identify", config=cfg)
        f = result.fit
        typer.echo(
            f"{f.residuals.shape[0]} poses: residual RMS {f.rms_mm:.4g} mm (nominal rig {f.rms0_mm:.4g} mm); "
            f"{int(f.identifiable.sum())} of 42 parameters identifiable, condition number {f.observability.condition:.4g}, "
            f"largest deviation {float(abs(f.deviation).max()):.4g} mm; written to {out} and {md}"
        )
        for w in result.warnings:
            typer.echo(f"warning: {w}", err=True)

    app.add_typer(rig_app, name="rig")
