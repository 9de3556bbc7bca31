"""``hexaload geometry``: joint coordinates, leg limits and the home pose of a design."""

from __future__ import annotations

from pathlib import Path

import typer

from hexaload.cli.common import RIG_OPTION, echo_json, load_rig


def register(app: typer.Typer) -> None:
    @app.command("geometry")
    def geometry_cmd(
        design: str = typer.Option("baseline", "--design", "-d", help="Built-in name or five comma-separated genes."),
        rig: Path | None = RIG_OPTION,
        as_json: bool = typer.Option(False, "--json", help="Print JSON."),
    ) -> None:
        """Print B_i (base, world frame), A_i (platform frame), leg limits, home height and Q, in mm."""
        from hexaload.model.design import parse_design
        from hexaload.model.geometry import mechanism

        d = parse_design(design)
        m = mechanism(d, load_rig(rig))
        info = {
            "design": d.model_dump(),
            "base_joints_mm": m.base_joints.round(6).tolist(),
            "platform_joints_mm": m.platform_joints.round(6).tolist(),
            "platform_radius_mm": float(m.platform_radius),
            "leg_length_min_mm": float(m.l_min),
            "leg_length_max_mm": float(m.l_max),
            "leg_length_home_mm": float(m.l_home),
            "home_height_mm": None if not m.has_home else float(m.home_height),
            "specimen_point_mm": m.specimen_point.round(6).tolist(),
            "joints": "measured ([rig.joints], SPEC §12)" if m.rig.joints is not None else "layout (SPEC §1)",
            "leg_offsets_mm": list(m.rig.leg_offsets),
        }
        if as_json:
            echo_json(info)
            return
        typer.echo(f"design {design}: " + ", ".join(f"{k} = {v:g}" for k, v in d.model_dump().items()))
        typer.echo(f"leg length {info['leg_length_min_mm']:g} .. {info['leg_length_max_mm']:g} mm, home {info['leg_length_home_mm']:g} mm")
        typer.echo(f"home height {info['home_height_mm']} mm, specimen point Q = {info['specimen_point_mm']} mm")
        typer.echo(f"joints: {info['joints']}; leg offsets " + ", ".join(f"{o:g}" for o in info["leg_offsets_mm"]) + " mm")
        typer.echo("joint   B_i (base frame, mm)                   A_i (platform frame, mm)")
        for i in range(6):
            b, a = info["base_joints_mm"][i], info["platform_joints_mm"][i]
            typer.echo(f"  {i + 1}   ({b[0]:9.3f}, {b[1]:9.3f}, {b[2]:7.3f})   ({a[0]:9.3f}, {a[1]:9.3f}, {a[2]:7.3f})")
