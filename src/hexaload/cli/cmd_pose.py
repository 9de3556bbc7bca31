"""``hexaload pose``: one loaded pose of a design, everything a rig engineer checks there."""

from __future__ import annotations

from pathlib import Path

import typer

from hexaload.cli.common import RIG_OPTION, echo_json, load_rig


def register(app: typer.Typer) -> None:
    @app.command("pose")
    def pose_cmd(
        design: str = typer.Option("baseline", "--design", "-d", help="Built-in name or five comma-separated genes."),
        rig: Path | None = RIG_OPTION,
        phi: float = typer.Option(0.0, "--phi", help="Azimuth φ of the loading direction n, deg."),
        psi: float = typer.Option(0.0, "--psi", help="Polar angle ψ of n from the base normal, deg (0 = home)."),
        as_json: bool = typer.Option(False, "--json", help="Print JSON."),
    ) -> None:
        """The loaded pose n(ψ, φ): P, R, leg lengths, leg forces with gravity, B_i and A_i in the
        base frame, every body-pair clearance and each feasibility condition (SPEC §4, §11)."""
        import numpy as np

        from hexaload.model.design import parse_design
        from hexaload.model.geometry import mechanism
        from hexaload.model.pose import pose_state
        from hexaload.validation import check_real

        check_real(phi, "phi", -360.0, 360.0, unit="deg")
        check_real(psi, "psi", 0.0, 90.0, closed="left", unit="deg")
        d = parse_design(design)
        the_rig = load_rig(rig)
        mech = mechanism(d, the_rig)
        if not mech.has_home:
            raise ValueError(f"design {design}: no home pose (the home leg length is shorter than the joints' offset)")
        state = pose_state(mech, np.deg2rad(psi), np.deg2rad(phi))
        if as_json:
            echo_json({"design": d.model_dump(), "test_force_n": the_rig.test_force, **state.to_dict()})
            return
        _print(design, the_rig, mech, state)


def _print(label, rig, mech, st) -> None:
    from rich.console import Console
    from rich.table import Table

    from hexaload.model.bodies import pair_name

    con = Console(width=max(Console().width, 190))
    p, n = st.position_mm, st.rotation[:, 2]
    con.print(f"design {label}, loading direction phi = {st.phi_deg:g} deg, psi = {st.psi_deg:g} deg: "
              f"n = ({n[0]:.5f}, {n[1]:.5f}, {n[2]:.5f})")
    con.print(f"P = ({p[0]:.3f}, {p[1]:.3f}, {p[2]:.3f}) mm; Q = ({st.specimen_point_mm[0]:.3f}, "
              f"{st.specimen_point_mm[1]:.3f}, {st.specimen_point_mm[2]:.3f}) mm")
    con.print("R = " + "; ".join("[" + ", ".join(f"{v:.6f}" for v in row) + "]" for row in st.rotation))
    w = st.weight_wrench
    con.print(f"test force {rig.test_force:g} N ({rig.test_force_sense}); weight on the platform "
              f"({w[0]:.1f}, {w[1]:.1f}, {w[2]:.1f}) N, moment about P ({w[3]:.0f}, {w[4]:.0f}, {w[5]:.0f}) N mm; "
              f"LLI {st.load_index:.4f}")
    con.print(f"stiffness along n: LSI {st.lsi_kn_per_um:.4f} kN/um (rotations held), at Q "
              f"{st.axial_stiffness_kn_per_um:.4f} kN/um (free to turn; leg model {mech.leg_model})")
    table = Table(title="legs (forces > 0 push the platform)")
    oil = st.oil_stiffness_kn_per_um
    for col in ("leg", "length (mm)", "u angle (deg)", "s angle (deg)", *[f"F {k} (N)" for k in st.leg_forces_n],
                "k (kN/um)", *(["k oil (kN/um)"] if oil is not None else []), "P_cr (kN)",
                *[f"margin {k}" for k in st.buckling_margin], "B_i (mm)", "A_i (mm)"):
        table.add_column(col)
    for i in range(6):
        b, a = st.base_joints_mm[i], st.platform_joints_mm[i]
        table.add_row(
            str(i + 1), f"{st.leg_lengths_mm[i]:.3f}", f"{st.u_joint_deg[i]:.2f}", f"{st.s_joint_deg[i]:.2f}",
            *[f"{v[i]:.1f}" for v in st.leg_forces_n.values()],
            f"{st.leg_stiffness_kn_per_um[i]:.4f}", *([f"{oil[i]:.4f}"] if oil is not None else []),
            f"{st.critical_load_n[i] / 1e3:.1f}", *[f"{v[i]:.1f}" for v in st.buckling_margin.values()],
            f"({b[0]:.2f}, {b[1]:.2f}, {b[2]:.2f})", f"({a[0]:.2f}, {a[1]:.2f}, {a[2]:.2f})",
        )
    con.print(table)
    clear, pair = st.min_clearance
    order = st.clearances_mm.argsort()[:6]
    con.print(f"smallest clearances (of 72 body pairs; {'a condition' if mech.has_body else 'every diameter 0: axis distances, not a condition'}): "
              + "; ".join(f"{pair_name(int(k))} {st.clearances_mm[k]:.2f} mm" for k in order))
    ctable = Table(title=f"conditions: {'feasible' if st.feasible else 'INFEASIBLE'}")
    for col in ("condition", "holds", "detail"):
        ctable.add_column(col)
    for name, c in st.conditions.items():
        if name == "leg_interference" and not c["condition"]:
            detail = "not a condition: every diameter is 0"
        else:
            detail = ", ".join(
                f"{k} {', '.join(map(str, v)) if isinstance(v, list) else (f'{v:.6g}' if isinstance(v, float) else v)}"
                for k, v in c.items() if k not in ("ok", "condition") and v != []
            )
        ctable.add_row(name, "yes" if c["ok"] else "NO", detail)
    con.print(ctable)
