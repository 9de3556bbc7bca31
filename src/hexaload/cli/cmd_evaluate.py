"""``hexaload evaluate``: indices of designs (one, several, or a CSV file of many)."""

from __future__ import annotations

from pathlib import Path

import typer

from hexaload.cli.common import (
    DASHBOARD_OPTION,
    JOBS_OPTION,
    QUIET_OPTION,
    RIG_OPTION,
    SCHEDULER_FILE_OPTION,
    SCHEDULER_OPTION,
    echo_json,
    guard_output,
    load_rig,
    open_scheduler,
)


def register(app: typer.Typer) -> None:
    @app.command("evaluate")
    def evaluate(
        design: list[str] | None = typer.Option(
            None,
            "--design",
            "-d",
            help="Built-in name (baseline, paper-optimum) or five comma-separated genes "
            "rod_length,theta_platform,theta_base,radius_ratio,stroke (mm, deg). Repeatable.",
        ),
        designs: Path | None = typer.Option(None, "--designs", help="CSV of designs, one column per gene."),
        out: Path | None = typer.Option(None, "--out", "-o", help="Output CSV for --designs."),
        rig: Path | None = RIG_OPTION,
        as_json: bool = typer.Option(False, "--json", help="Print JSON instead of a table."),
        overwrite: bool = typer.Option(False, "--overwrite", help="Replace an existing --out file."),
        jobs: int = JOBS_OPTION,
        scheduler: str | None = SCHEDULER_OPTION,
        scheduler_file: Path | None = SCHEDULER_FILE_OPTION,
        dashboard: bool = DASHBOARD_OPTION,
        quiet: bool = QUIET_OPTION,
    ) -> None:
        """Evaluate WSI, GSI, GLI (SPEC §5) and what limits the WSI.

        Without --design or --designs, evaluates the paper's two designs.
        """
        from hexaload.model.design import BUILTIN_DESIGNS, parse_design

        if designs is not None:
            if design:
                raise ValueError("give either --design or --designs, not both")
            if out is None:
                raise ValueError("--designs needs --out FILE.csv for the results")
            guard_output(out, kind="evaluate", folder=False, replace=overwrite, inputs={"designs": designs, "rig": rig})
        the_rig = load_rig(rig)
        if designs is not None:
            with open_scheduler(scheduler, scheduler_file, jobs, dashboard=dashboard) as sched:
                _evaluate_file(designs, out, the_rig, sched, quiet)
            return
        if out is not None:
            raise ValueError("--out is only used with --designs")
        labels = list(design) if design else list(BUILTIN_DESIGNS)
        parsed = [parse_design(t) for t in labels]
        for label, d in zip(labels, parsed, strict=True):
            _check_bodies_fit(label, d, the_rig)
        _evaluate_few(labels, parsed, the_rig, as_json)


def _check_bodies_fit(label, design, rig) -> None:
    """A design given by hand whose leg bodies do not fit is refused with the reason (SPEC §11);
    in a CSV of many designs it is a row with WSI 0 and the limit ``barrel_too_long``."""
    from hexaload.model.geometry import mechanism

    mech = mechanism(design, rig)
    if not mech.fits:
        from hexaload.validation import plain

        raise ValueError(
            f"design {label}: barrel_length must be shorter than the shortest leg l_min = {plain(float(mech.l_min))} mm "
            f"(stroke + dead_length), got {plain(float(mech.barrel_length))}: no room for the rod"
        )


def _evaluate_few(labels, parsed, rig, as_json: bool) -> None:
    from hexaload.model.evaluate import index_records
    from hexaload.model.indices import IndexSettings

    settings = IndexSettings()
    records = index_records(labels, parsed, rig, settings)
    if as_json:
        meta = {"rig": rig.model_dump(), "settings": settings.model_dump()}
        if len(records) == 1:
            echo_json({**records[0], **meta})
        else:
            echo_json({"results": records, **meta})
        return
    from rich.console import Console
    from rich.table import Table

    table = Table(title="hexaload indices (SPEC §5, §5a)")
    for col in ("design", "WSI (deg)", "GSI (kN/um)", "GLI", "peak |F| (N)", "push / pull (N)", "min LSI",
                "min k at Q", "min buckling margin", "min σ ratio", "min clearance (mm)", "home H (mm)", "WSI limit",
                "paper WSI/GSI/GLI"):
        table.add_column(col)
    for rec in records:
        lim = rec["wsi_limit"]
        design_level = ("psi_search_max", "no_home_pose", "barrel_too_long", "diameters_not_nested")
        where = f" @ phi={lim['azimuth_deg']:g} deg" if lim["constraint"] not in design_level else ""
        leg = f", leg {lim['leg']}" if lim["leg"] else ""
        leg += f", {lim['pair']}" if lim.get("pair") else ""
        paper = rec.get("paper_table4")
        table.add_row(
            rec["label"],
            f"{rec['wsi_deg']:.2f}",
            f"{rec['gsi_kn_per_um']:.4f}",
            f"{rec['gli']:.4f}",
            f"{rec['peak_leg_force_n']:.0f}",
            f"{rec['peak_push_force_n']:.0f} / {rec['peak_pull_force_n']:.0f}",
            f"{rec['min_lsi_kn_per_um']:.4f}",
            f"{rec['min_axial_stiffness_kn_per_um']:.4f}",
            f"{rec['min_buckling_margin']:.1f}",
            f"{rec['min_inverse_condition']:.3f}",
            f"{rec['min_leg_clearance_mm']:.1f}",
            f"{rec['home_height_mm']:.1f}",
            f"{lim['constraint']}{where}{leg}",
            f"{paper['wsi_deg']:g} / {paper['gsi_kn_per_um']:g} / {paper['gli']:g}" if paper else "",
        )
    Console(width=max(Console().width, 230)).print(table)


def _evaluate_file(src: Path, out: Path, rig, sched, quiet: bool) -> None:
    from hexaload.io import progress, write_csv
    from hexaload.model.design import read_designs_csv
    from hexaload.model.evaluate import evaluate_designs, indices_table
    from hexaload.model.registry import INDICES

    X = read_designs_csv(src)
    with progress("evaluating designs", X.shape[0], enabled=not quiet) as bar:
        res = evaluate_designs(X, rig, scheduler=sched, on_progress=bar.advance, indices=tuple(INDICES))
    write_csv(out, indices_table(X, res))
    typer.echo(f"wrote {X.shape[0]} designs to {out}", err=True)
