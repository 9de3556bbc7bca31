"""``hexaload campaign plan|simulate|analyze``: the loaded-pose test campaign (SPEC §10)."""

from __future__ import annotations

from pathlib import Path

import typer

from hexaload.cli.common import QUIET_OPTION, RIG_OPTION, load_rig

CONFIG_OPTION = typer.Option(
    None, "--config", help="TOML file with a 'campaign' table (test matrix) and/or a 'bench' table (error model)."
)


def register(app: typer.Typer) -> None:
    camp = typer.Typer(no_args_is_help=True, help="Loaded-pose test campaign: plan, virtual bench, analysis (SPEC §10).")

    @camp.command("plan")
    def plan_cmd(
        design: str = typer.Option(..., "--design", help="Built-in name (baseline, paper-optimum) or five numbers."),
        out: Path = typer.Option(..., "--out", help="Plan CSV to write (metadata goes to <out>.run.json)."),
        rig: Path | None = RIG_OPTION,
        config: Path | None = CONFIG_OPTION,
        planes: str | None = typer.Option(None, "--planes", help="Loading planes phi, deg, comma-separated (default 0,90)."),
        psi_max: float | None = typer.Option(None, "--psi-max", help="Largest polar angle of a sweep, deg (default 25)."),
        psi_step: float | None = typer.Option(None, "--psi-step", help="Polar-angle step, deg (default 5)."),
        forces: str | None = typer.Option(None, "--forces", help="Force levels, N, comma-separated (default 2000,...,10000)."),
        passes: int | None = typer.Option(None, "--passes", help="Repetitions of the sequence (default 2)."),
        negative: bool | None = typer.Option(None, "--negative/--no-negative", help="Also sweep negative psi (default yes)."),
        rating: float | None = typer.Option(None, "--rating", help="Actuator rating, N: flag larger leg forces."),
    ) -> None:
        """The test matrix with commanded poses, actuator set-points, leg forces and flags."""
        from hexaload.cli.common import parse_float_list
        from hexaload.campaign.plan import build_plan, load_matrix, write_plan
        from hexaload.model import parse_design

        rig_obj = load_rig(rig)
        d = parse_design(design)
        matrix = load_matrix(
            config,
            planes_deg=parse_float_list(planes, "--planes") if planes is not None else None,
            psi_max_deg=psi_max,
            psi_step_deg=psi_step,
            forces_N=parse_float_list(forces, "--forces") if forces is not None else None,
            passes=passes,
            negative_sweep=negative,
            rating_N=rating,
        )
        plan = build_plan(d, rig_obj, matrix)
        cfg = {"design": design, "design_vector": d.to_array().tolist(), "rig": rig_obj, "matrix": matrix}
        write_plan(plan, out, command="campaign plan", config=cfg)
        n = plan.counts()
        typer.echo(
            f"{n['conditions']} conditions ({plan.conditions.per_pass} per pass); "
            f"{n['out_of_stroke']} out of stroke, {n['over_rating']} over rating, {n['infeasible']} infeasible; "
            f"written to {out}"
        )

    @camp.command("simulate")
    def simulate_cmd(
        plan: Path = typer.Option(..., "--plan", help="Plan CSV from 'campaign plan'."),
        seed: int = typer.Option(..., "--seed", min=0, help="Seed of numpy.random.default_rng (0 is a real seed)."),
        out: Path = typer.Option(..., "--out", help="Measured log CSV (plus <stem>.details.csv and <out>.run.json)."),
        config: Path | None = CONFIG_OPTION,
        design: str | None = typer.Option(None, "--design", help="Design of the plan (default: from the plan's metadata)."),
        rig: Path | None = RIG_OPTION,
        ideal: bool = typer.Option(False, "--ideal", help="Start from all error sources off (then apply --config/options)."),
        leg_offset_sigma: float | None = typer.Option(None, "--leg-offset-sigma", help="Actuator zero-point error sigma, mm (default 0.05)."),
        leg_noise_sigma: float | None = typer.Option(None, "--leg-noise-sigma", help="Actuator positioning error sigma, mm (default 0.01)."),
        compliance: bool | None = typer.Option(None, "--compliance/--no-compliance", help="Platform deflection K^-1 W (default on)."),
        compliance_factor: float | None = typer.Option(None, "--compliance-factor", help="Multiplier of the leg compliance (default 1)."),
        force_sigma: float | None = typer.Option(None, "--force-sigma", help="Force-control error sigma, N (default 5)."),
        force_rel_sigma: float | None = typer.Option(None, "--force-rel-sigma", help="Relative force-control error sigma (default 5e-4)."),
        sensor_sigma: float | None = typer.Option(None, "--sensor-sigma", help="Force-sensor noise per axis, N (default 2)."),
        sensor_misalignment: float | None = typer.Option(None, "--sensor-misalignment", help="Sensor mounting misalignment, deg (default 0)."),
        clamp: bool | None = typer.Option(None, "--clamp-stroke/--no-clamp-stroke", help="Stop legs at the stroke ends (default yes)."),
        quiet: bool = QUIET_OPTION,
    ) -> None:
        """Virtual bench: predict the rig's log for a plan from the model and an error model."""
        import numpy as np

        from hexaload.campaign.bench import load_bench, mechanism_for_plan, simulate, write_measurement
        from hexaload.campaign.plan import read_plan
        from hexaload.model import parse_design

        bench = load_bench(
            config,
            ideal=ideal,
            leg_offset_sigma_mm=leg_offset_sigma,
            leg_noise_sigma_mm=leg_noise_sigma,
            compliance=compliance,
            compliance_factor=compliance_factor,
            force_control_sigma_N=force_sigma,
            force_control_rel_sigma=force_rel_sigma,
            sensor_noise_sigma_N=sensor_sigma,
            sensor_misalignment_deg=sensor_misalignment,
            clamp_to_stroke=clamp,
        )
        plan_file = read_plan(plan)
        mech, dvec, rig_obj, source = mechanism_for_plan(
            plan_file, parse_design(design) if design is not None else None, load_rig(rig) if rig is not None else None
        )
        meas = simulate(mech, plan_file, bench, np.random.default_rng(seed), show_progress=not quiet)
        cfg = {"plan": str(plan), "design_vector": dvec.tolist(), "design_source": source, "rig": rig_obj, "bench": bench}
        write_measurement(meas, out, command="campaign simulate", config=cfg, seed=seed)
        sat = int(meas.saturated.sum())
        typer.echo(
            f"{len(plan_file.conditions)} conditions simulated (seed {seed})"
            + (f", {sat} with legs stopped at the stroke end" if sat else "")
            + f"; written to {out}"
        )

    @camp.command("analyze")
    def analyze_cmd(
        measured: Path = typer.Option(..., "--measured", help="Log CSV (simulated or from the rig)."),
        out: Path = typer.Option(..., "--out", help="Output folder."),
        plan: Path | None = typer.Option(None, "--plan", help="Plan CSV defining the conditions (default: the SPEC §10 matrix)."),
        config: Path | None = CONFIG_OPTION,
        window: int = typer.Option(10, "--window", min=1, help="Moving-mean window, samples."),
        skip_bad: bool = typer.Option(False, "--skip-bad", help="Leave bad rows out (counted and listed) instead of refusing the file."),
    ) -> None:
        """Magnitude and direction errors, RMSE/max, moving means, repeatability, Figure 13."""
        from hexaload.campaign.analysis import analyse, read_log, run_analysis
        from hexaload.campaign.plan import build_conditions, conditions_from_plan_file, load_matrix

        if plan is not None and config is not None:
            raise ValueError("give either --plan or --config for the test matrix, not both")
        conditions = conditions_from_plan_file(plan) if plan is not None else build_conditions(load_matrix(config))
        log = read_log(measured, conditions, skip_bad=skip_bad)
        an = analyse(log, conditions, window=window)
        cfg = {"measured": str(measured), "plan": str(plan) if plan else None, "config": str(config) if config else None, "window": window, "skip_bad": skip_bad}
        run_analysis(an, out, command="campaign analyze", config=cfg)
        m, d = an.magnitude, an.direction
        typer.echo(
            f"{log.condition.size} samples ({len(log.bad)} bad rows skipped): magnitude error RMSE {m['rmse']:.4g} N, "
            f"max {m['max']:.4g} N; direction error RMSE {d['rmse']:.4g} deg, max {d['max']:.4g} deg "
            f"(paper: 9.35 / 63.42 N, 0.175 / 1.15 deg); written to {out}"
        )

    app.add_typer(camp, name="campaign")
