"""``hexaload verify --fe``: check a design with an engine nobody here wrote (issue 19).

``--fe`` builds the whole rig as a 3-D frame in PyNiteFEA (the optional extra ``hexaload[fe]``)
at home, the WSI-limiting pose and the poses of least axial stiffness and of least buckling
margin, and writes ``fe.json``, ``fe.md`` and ``report.html`` into ``--out``
(:mod:`hexaload.studies.fe_check`).

Exit codes: 0 done; 2 bad input, including a missing extra (the message says how to install
it) and a frame PyNite reports unstable (the message names the design and the pose); 3 an
internal error.
"""

from __future__ import annotations

from pathlib import Path

import typer

from hexaload.cli.common import RIG_OPTION, guard_output, load_rig, write_report_html


def register(app: typer.Typer) -> None:
    @app.command("verify")
    def verify_cmd(
        fe: bool = typer.Option(False, "--fe", help="The finite-element check: the whole rig as a 3-D frame in PyNiteFEA (pip install \"hexaload\\[fe]\")."),
        design: str | None = typer.Option(None, "--design", "-d", help="Built-in name (baseline, paper-optimum) or five comma-separated genes."),
        rig: Path | None = RIG_OPTION,
        selected: Path | None = typer.Option(None, "--selected", help="selected.json of `hexaload design`, `select --study` or `select`: its design and rig."),
        out: Path = typer.Option(..., "--out", "-o", help="Folder to write fe.json, fe.md and report.html into."),
    ) -> None:
        """Check a design against an independent engine: --fe, the rig as a PyNite frame beside the model."""
        if not fe:
            raise ValueError("choose a check: --fe (the finite-element check of the rig)")
        from hexaload.studies.fe_check import FeExtraMissing, fe_available

        if not fe_available():
            raise FeExtraMissing()
        guard_output(out, kind="verify", inputs={"rig": rig, "selected": selected})
        if (design is None) == (selected is None):
            raise ValueError("give either --design (with --rig) or --selected FILE")
        from hexaload.model import Design, Rig, parse_design

        if selected is not None:
            if rig is not None:
                raise ValueError("--selected brings its own rig; --rig is not used with it")
            d, the_rig = _selected_design(selected, Design, Rig)
            label = f"the design of {selected.name}"
        else:
            the_rig = load_rig(rig)
            d = parse_design(design)
            label = f"design {design}"
        from hexaload.runs.metadata import write_run_info
        from hexaload.studies.fe_check import run_fe_check

        result = run_fe_check(d, out, the_rig, label=label)
        write_run_info(out, command="verify", config={"check": "fe", "design": d.to_array().tolist(), "label": label,
                                                      "rig": the_rig, "selected": selected}, seed=None)
        write_report_html(out)
        worst = min(result.poses, key=lambda r: r["frame"]["axial_stiffness_kn_per_um"])
        gap = max(abs(r["difference"]["axial_stiffness_relative"]) for r in result.poses)
        typer.echo(
            f"{label}: frame and model at {len(result.poses)} poses in {result.seconds:.1f} s; least axial stiffness "
            f"{worst['frame']['axial_stiffness_kn_per_um']:.4g} kN/um ({worst['label']}), largest relative difference "
            f"{gap:.1e}; written to {out} (fe.md, fe.json, report.html)"
        )


def _selected_design(path: Path, Design, Rig):
    """The design and rig of a ``selected.json`` (of ``design``/``select --study``, or of ``select``)."""
    from hexaload.io.jsonio import read_json

    doc = read_json(path, missing=f"{path} not found")
    if not isinstance(doc, dict):
        raise ValueError(f"{path}: not a selected.json (a JSON object)")
    if "genes" in doc or "status" in doc:
        if doc.get("status") != "selected":
            raise ValueError(f"{path}: no selected design in it (status {doc.get('status')!r})")
        genes, rig_data = doc["genes"], doc.get("rig")
    elif isinstance(doc.get("selected"), dict) and "design" in doc["selected"]:
        genes, rig_data = doc["selected"]["design"], doc.get("rig")
    else:
        raise ValueError(f"{path}: no selected design in it (neither 'genes' nor 'selected.design')")
    rig = Rig.from_mapping(rig_data, source=f"{path} rig") if rig_data else Rig()
    return Design(**genes), rig
