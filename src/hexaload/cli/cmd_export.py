"""``hexaload export``: a design at a pose as a MuJoCo model (MJCF) or a CAD file (glTF, STL, STEP)."""

from __future__ import annotations

from pathlib import Path

import typer

from hexaload.cli.common import RIG_OPTION, guard_output, load_rig


def register(app: typer.Typer) -> None:
    @app.command("export")
    def export_cmd(
        design: str | None = typer.Option(None, "--design", "-d", help="Built-in name (baseline, paper-optimum) or five comma-separated genes."),
        selected: Path | None = typer.Option(None, "--selected", help="selected.json of `hexaload design` or `select --study`: its design and rig."),
        rig: Path | None = RIG_OPTION,
        pose: str = typer.Option("home", "--pose", help="home, or PHI,PSI in degrees: the loading direction n(psi, phi) (SPEC §2)."),
        file_format: str = typer.Option(..., "--format", help="mjcf (MuJoCo, SI units), gltf (.glb binary or .gltf), stl or step (mm); step needs the [cad] extra."),
        out: Path = typer.Option(..., "--out", help="File to write."),
        overwrite: bool = typer.Option(False, "--overwrite", help="Replace an existing --out file."),
    ) -> None:
        """Write the rig at a pose: a closed-chain MuJoCo model with the rig's masses and gravity
        (mjcf), or its plates, joints, barrels, rods and loading rod as named parts (gltf, stl, step)."""
        from hexaload.export import CAD_EXTRA_HINT, check_format, parse_pose, step_available

        check_format(file_format)
        parse_pose(pose)
        if file_format == "step" and not step_available():
            raise ValueError(f"--format step needs build123d, which is not installed: {CAD_EXTRA_HINT}")
        if (design is None) == (selected is None):
            raise ValueError("give either --design (with --rig) or --selected FILE")
        if selected is not None and rig is not None:
            raise ValueError("--selected brings its own rig; --rig is not used with it")
        guard_output(out, kind="export", folder=False, replace=overwrite, inputs={"rig": rig, "selected": selected})

        from hexaload.export import drawing_sizes, read_selected, rig_pose, write_export
        from hexaload.model import parse_design

        if selected is not None:
            d, rig_obj = read_selected(selected)
            label = f"the design of {selected}"
        else:
            d, rig_obj = parse_design(design), load_rig(rig)
            label = f"design {design}"
        rp = rig_pose(d, rig_obj, pose=pose)
        write_export(rp, out, file_format)
        if file_format == "mjcf":
            what = "SI units; leg forces: actuators legI/force"
        else:
            nominal = drawing_sizes(rp).nominal
            what = "mm, base frame" + (f"; nominal diameters: {', '.join(nominal)}" if nominal else "")
        typer.echo(f"wrote {out}: {file_format} of {label} at pose {rp.pose} ({what})")
        if not rp.feasible:
            typer.echo(f"warning: the pose violates {', '.join(rp.violations)} (written anyway)", err=True)
