"""``hexaload campaign plan|simulate|analyze|extract|limits|correct``: the loaded-pose test campaign (SPEC §10)."""

from __future__ import annotations

from pathlib import Path

import typer

from hexaload.cli.common import QUIET_OPTION, RIG_OPTION, guard_output, load_rig, write_report_html

CONFIG_OPTION = typer.Option(
    None, "--config", help="TOML file with a 'campaign' table (test matrix) and/or a 'bench' table (error model)."
)


def register(app: typer.Typer) -> None:
    camp = typer.Typer(no_args_is_help=True, help="Loaded-pose test campaign: plan, virtual bench, analysis (SPEC §10).")

    @camp.command("plan")
    def plan_cmd(
        design: str | None = typer.Option(None, "--design", help="Built-in name (baseline, paper-optimum) or five numbers."),
        out: Path = typer.Option(..., "--out", help="Plan CSV to write (metadata goes to <out>.run.json)."),
        selected: Path | None = typer.Option(None, "--selected", help="selected.json of `hexaload design` or `select --study`: its design and rig."),
        rig: Path | None = RIG_OPTION,
        config: Path | None = CONFIG_OPTION,
        planes: str | None = typer.Option(None, "--planes", help="Loading planes phi, deg, comma-separated (default 0,90)."),
        psi_max: float | None = typer.Option(None, "--psi-max", help="Largest polar angle of a sweep, deg (default 25)."),
        psi_step: float | None = typer.Option(None, "--psi-step", help="Polar-angle step, deg (default 5)."),
        forces: str | None = typer.Option(None, "--forces", help="Force levels, N, comma-separated (default 2000,...,10000)."),
        passes: int | None = typer.Option(None, "--passes", help="Repetitions of the sequence (default 2)."),
        negative: bool | None = typer.Option(None, "--negative/--no-negative", help="Also sweep negative psi (default yes)."),
        rating: float | None = typer.Option(None, "--rating", help="Actuator rating, N: flag larger leg forces."),
        overwrite: bool = typer.Option(False, "--overwrite", help="Replace an existing --out file."),
    ) -> None:
        """The test matrix with commanded poses, actuator set-points, leg forces and flags."""
        from hexaload.campaign.plan import build_plan, load_matrix, write_plan
        from hexaload.cli.common import parse_float_list
        from hexaload.model import parse_design
        from hexaload.runs.metadata import sidecar_path

        guard_output(out, kind="campaign plan", folder=False, replace=overwrite,
                     inputs={"rig": rig, "config": config, "selected": selected}, outputs=[sidecar_path(out)])

        if (design is None) == (selected is None):
            raise ValueError("give either --design (with --rig) or --selected FILE")
        if selected is not None:
            if rig is not None:
                raise ValueError("--selected brings its own rig; --rig is not used with it")
            from hexaload.io.jsonio import read_json
            from hexaload.model import Design, Rig

            doc = read_json(selected, missing=f"{selected} not found")
            if not isinstance(doc, dict) or doc.get("status") != "selected":
                raise ValueError(f"{selected}: no selected design in it (status {doc.get('status') if isinstance(doc, dict) else None!r})")
            d = Design(**doc["genes"])
            rig_obj = Rig.from_mapping(doc["rig"], source=f"{selected} rig")
            design = ",".join(f"{v!r}" for v in d.to_array())
        else:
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
        plan: Path | None = typer.Option(None, "--plan", help="Plan CSV from 'campaign plan' (or give --poses)."),
        poses: Path | None = typer.Option(None, "--poses", help="Pose table of 'rig plan-calibration': write calibration measurements (tracker pose, leg readings) for 'rig identify' instead of a campaign log."),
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
        misalignment_axis: str | None = typer.Option(None, "--misalignment-axis", help="Fixed axis x,y,z of the misalignment (default: drawn from the seed)."),
        leg_offsets: str | None = typer.Option(None, "--leg-offsets", help="Fixed zero-point error per actuator, mm: one number or six, comma-separated (default 0)."),
        clamp: bool | None = typer.Option(None, "--clamp-stroke/--no-clamp-stroke", help="Stop legs at the stroke ends (default yes)."),
        joint_sigma: float | None = typer.Option(None, "--joint-sigma", help="Built rig: planted error of every joint coordinate, mm (default 0; needs --rig-seed)."),
        offset_sigma: float | None = typer.Option(None, "--offset-sigma", help="Built rig: planted error of every leg offset, mm (default 0; needs --rig-seed)."),
        rig_seed: int | None = typer.Option(None, "--rig-seed", min=0, help="Seed of the planted errors: the same seed is the same built rig in every simulation."),
        nominal_rig: Path | None = typer.Option(None, "--nominal-rig", help="Rig TOML whose joints and offsets the planted errors are added to (default: the plan's rig with the layout's joints and zero offsets)."),
        tracker_sigma_mm: float | None = typer.Option(None, "--tracker-sigma-mm", help="With --poses: tracker position noise per axis, mm (default 0.02)."),
        tracker_sigma_deg: float | None = typer.Option(None, "--tracker-sigma-deg", help="With --poses: tracker orientation noise per axis, deg (default 0.005)."),
        encoder_sigma: float | None = typer.Option(None, "--encoder-sigma", help="With --poses: noise of the recorded leg readings, mm (default 0.005)."),
        timeseries: Path | None = typer.Option(None, "--timeseries", help="Also write the controller/DAQ time series (.csv, .tsv, .tdms, .h5) and its channel map <stem>.channels.toml."),
        sample_rate: float | None = typer.Option(None, "--sample-rate", help="Time series: samples per second (default 500)."),
        hold_s: float | None = typer.Option(None, "--hold", help="Time series: hold length, s (default 3)."),
        ramp_s: float | None = typer.Option(None, "--ramp", help="Time series: ramp length, s (default 1)."),
        sample_noise: float | None = typer.Option(None, "--sample-noise", help="Time series: force noise per axis and sample, N (default 2)."),
        sensor_frame: str | None = typer.Option(None, "--sensor-frame", help="Time series: frame of the force channels, base or platform (default base)."),
        overwrite: bool = typer.Option(False, "--overwrite", help="Replace an existing --out file."),
        quiet: bool = QUIET_OPTION,
    ) -> None:
        """Virtual bench: predict the rig's log for a plan (or its calibration measurements) from the model and an error model."""
        import numpy as np

        from hexaload.campaign.bench import (
            details_path,
            load_bench,
            mechanism_for_plan,
            physical_rig,
            simulate,
            write_measurement,
        )
        from hexaload.campaign.correction import is_corrected_plan
        from hexaload.campaign.plan import read_plan
        from hexaload.campaign.plan_poses import read_plan_poses
        from hexaload.cli.common import parse_float_list
        from hexaload.model import mechanism, parse_design
        from hexaload.runs.metadata import sidecar_path

        if (plan is None) == (poses is None):
            raise ValueError("give either --plan (a campaign) or --poses (calibration measurements)")
        if poses is not None and timeseries is not None:
            raise ValueError("--timeseries is for a campaign (--plan), not for calibration measurements (--poses)")
        inputs = {"plan": plan, "poses": poses, "config": config, "rig": rig, "nominal_rig": nominal_rig}
        guard_output(out, kind="campaign simulate", folder=False, replace=overwrite, inputs=inputs,
                     outputs=[sidecar_path(out)] + ([details_path(out)] if plan is not None else []))
        if timeseries is not None:
            from hexaload.campaign.bench_log import channel_map_path

            guard_output(timeseries, kind="campaign simulate", folder=False, replace=overwrite,
                         inputs={**inputs, "out": [out, sidecar_path(out), details_path(out)]},
                         outputs=[sidecar_path(timeseries), channel_map_path(timeseries)], name="timeseries")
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
            sensor_misalignment_axis=parse_float_list(misalignment_axis, "--misalignment-axis") if misalignment_axis is not None else None,
            leg_offsets_mm=_one_or_six(leg_offsets, "--leg-offsets"),
            clamp_to_stroke=clamp,
            joint_sigma_mm=joint_sigma,
            offset_sigma_mm=offset_sigma,
            rig_seed=rig_seed,
            tracker_sigma_mm=tracker_sigma_mm,
            tracker_sigma_deg=tracker_sigma_deg,
            encoder_sigma_mm=encoder_sigma,
        )
        nominal = load_rig(nominal_rig) if nominal_rig is not None else None
        if poses is not None:
            _simulate_calibration(poses, out, bench, seed, design, rig, nominal)
            return
        ts_settings = None
        if timeseries is not None:
            from hexaload.campaign.bench_log import load_timeseries_settings

            ts_settings = load_timeseries_settings(
                config, sample_rate_hz=sample_rate, hold_s=hold_s, ramp_s=ramp_s, sample_noise_sigma_N=sample_noise, sensor_frame=sensor_frame
            )
        plan_file = read_plan(plan)
        mech, dvec, rig_obj, source = mechanism_for_plan(
            plan_file, parse_design(design) if design is not None else None, load_rig(rig) if rig is not None else None
        )
        commanded = read_plan_poses(plan) if is_corrected_plan(plan) else None
        phys_rig = physical_rig(dvec, rig_obj, bench, nominal=nominal)
        physical = None if phys_rig is rig_obj else mechanism(dvec, phys_rig)
        rng = np.random.default_rng(seed)
        meas = simulate(mech, plan_file, bench, rng, show_progress=not quiet, commanded=commanded, physical=physical)
        cfg = {"plan": str(plan), "design_vector": dvec.tolist(), "design_source": source, "rig": rig_obj, "bench": bench,
               "commanded_poses": "plan columns (corrected plan)" if commanded is not None else "loading-sphere poses of the directions",
               "physical_rig": phys_rig if physical is not None else "the plan's rig"}
        if timeseries is not None:
            _write_bench_timeseries(timeseries, meas, ts_settings, rng, plan, out, {**cfg, "timeseries": ts_settings}, seed)
        write_measurement(meas, out, command="campaign simulate", config=cfg, seed=seed)
        sat = int(meas.saturated.sum())
        typer.echo(
            f"{len(plan_file.conditions)} conditions simulated (seed {seed})"
            + (f", {sat} with legs stopped at the stroke end" if sat else "")
            + f"; written to {out}"
            + (f" and {timeseries}" if timeseries is not None else "")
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
        guard_output(out, kind="campaign analyze", inputs={"measured": measured, "plan": plan, "config": config})
        conditions = conditions_from_plan_file(plan) if plan is not None else build_conditions(load_matrix(config))
        log = read_log(measured, conditions, skip_bad=skip_bad)
        an = analyse(log, conditions, window=window)
        cfg = {"measured": str(measured), "plan": str(plan) if plan else None, "config": str(config) if config else None, "window": window, "skip_bad": skip_bad}
        run_analysis(an, out, command="campaign analyze", config=cfg)
        write_report_html(out)
        m, d = an.magnitude, an.direction
        typer.echo(
            f"{log.condition.size} samples ({len(log.bad)} bad rows skipped): magnitude error RMSE {m['rmse']:.4g} N, "
            f"max {m['max']:.4g} N; direction error RMSE {d['rmse']:.4g} deg, max {d['max']:.4g} deg "
            f"(paper: 9.35 / 63.42 N, 0.175 / 1.15 deg); written to {out}"
        )

    @camp.command("extract")
    def extract_cmd(
        timeseries: Path = typer.Option(..., "--timeseries", help="Controller/DAQ time series: .csv/.tsv (optional units row), .tdms, .h5."),
        channels: Path = typer.Option(..., "--channels", help="Channel map TOML (docs/campaign.md §6)."),
        plan: Path = typer.Option(..., "--plan", help="The plan the log was recorded with."),
        out: Path = typer.Option(..., "--out", help="Per-condition log CSV for 'campaign analyze' (plus <stem>.holds.csv and <out>.run.json)."),
        design: str | None = typer.Option(None, "--design", help="Design of the plan, for pose = measured (default: the plan's metadata)."),
        rig: Path | None = RIG_OPTION,
        skip_bad: bool = typer.Option(False, "--skip-bad", help="Leave conditions with a missing, short, unsteady or NaN hold out (listed) instead of refusing."),
        overwrite: bool = typer.Option(False, "--overwrite", help="Replace an existing --out file."),
        quiet: bool = QUIET_OPTION,
    ) -> None:
        """Steady per-condition force vectors from a time-series log: holds, settling, frame."""
        from hexaload.campaign.bench import mechanism_for_plan
        from hexaload.campaign.channel_map import load_channel_map
        from hexaload.campaign.extraction import extract, holds_path, write_extraction
        from hexaload.campaign.plan import read_plan
        from hexaload.model import parse_design
        from hexaload.runs.metadata import sidecar_path

        guard_output(out, kind="campaign extract", folder=False, replace=overwrite,
                     inputs={"timeseries": timeseries, "channels": channels, "plan": plan, "rig": rig},
                     outputs=[holds_path(out), sidecar_path(out)])
        cmap = load_channel_map(channels)
        plan_file = read_plan(plan)
        mech = None
        if cmap.frame.sensor == "platform" and cmap.frame.pose == "measured":
            mech = mechanism_for_plan(plan_file, parse_design(design) if design is not None else None, load_rig(rig) if rig is not None else None)[0]
        ex = extract(timeseries, cmap, plan_file, mech=mech, show_progress=not quiet)
        cfg = {"timeseries_file": str(timeseries), "channels_file": str(channels), "plan": str(plan), "design": design}
        write_extraction(ex, out, command="campaign extract", config=cfg, skip_bad=skip_bad)
        n = ex.counts()
        typer.echo(
            f"{n['ok']} of {n['conditions']} conditions extracted from {ex.scan.n_samples} samples ({ex.scan.method}; "
            f"frame: {ex.rotation})" + (f"; {len(ex.problems)} left out, listed in {holds_path(out)}" if ex.problems else "") + f"; written to {out}"
        )
        for prob in ex.problems[:20]:
            typer.echo(f"  left out: {prob}", err=True)

    @camp.command("limits")
    def limits_cmd(
        plan: Path = typer.Option(..., "--plan", help="Plan CSV (from 'campaign plan' or 'campaign correct')."),
        out: Path = typer.Option(..., "--out", help="Output folder (limits.csv, limits.md, run.json)."),
        design: str | None = typer.Option(None, "--design", help="Design of the plan (default: the plan's metadata)."),
        rig: Path | None = RIG_OPTION,
        rating: float | None = typer.Option(None, "--rating", help="Actuator rating, N (default: the plan's, if any)."),
    ) -> None:
        """The controller's limit sheet: stroke, force rating, U- and S-joint angles per actuator."""
        from hexaload.campaign.bench import mechanism_for_plan
        from hexaload.campaign.limits import limit_sheet, write_limit_sheet
        from hexaload.campaign.plan import read_plan
        from hexaload.campaign.plan_poses import read_plan_poses
        from hexaload.model import parse_design

        guard_output(out, kind="campaign limits", inputs={"plan": plan, "rig": rig})
        plan_file = read_plan(plan)
        mech, dvec, rig_obj, source = mechanism_for_plan(
            plan_file, parse_design(design) if design is not None else None, load_rig(rig) if rig is not None else None
        )
        if rating is None:
            rating = ((plan_file.metadata or {}).get("config", {}).get("matrix") or {}).get("rating_N")
        p, R = read_plan_poses(plan)
        sheet = limit_sheet(mech, plan_file, p, R, rating_N=rating)
        write_limit_sheet(sheet, out, command="campaign limits", config={"plan": str(plan), "design_vector": dvec.tolist(), "design_source": source, "rig": rig_obj, "rating_N": rating})
        b = sheet.binding()
        exceeded = sum(1 for r in sheet.rows() if r["status"] == "EXCEEDED")
        typer.echo(
            f"smallest margin: actuator {b['actuator']} {b['quantity']} {b['margin']:.4g} {b['unit']} ({b['margin_pct']:.3g} %) at condition "
            f"{b['at_condition']}; {exceeded} limit(s) exceeded; written to {out}"
        )

    @camp.command("correct")
    def correct_cmd(
        plan: Path = typer.Option(..., "--plan", help="The plan the measured pass was run with."),
        measured: Path = typer.Option(..., "--measured", help="Its per-condition log (simulate or extract)."),
        out: Path = typer.Option(..., "--out", help="Corrected plan CSV for the next pass (plus <out>.run.json)."),
        design: str | None = typer.Option(None, "--design", help="Design of the plan (default: the plan's metadata)."),
        rig: Path | None = RIG_OPTION,
        group: str = typer.Option("direction", "--group", help="Rows pooled into one correction: direction (all forces and passes of a pose) or condition."),
        max_correction: float = typer.Option(2.0, "--max-correction", help="Larger corrections are flagged and not applied, deg."),
        rating: float | None = typer.Option(None, "--rating", help="Actuator rating, N, for the over_rating flag (default: the plan's)."),
        overwrite: bool = typer.Option(False, "--overwrite", help="Replace an existing --out file."),
    ) -> None:
        """Next pass's plan with the commanded poses corrected for the measured systematic direction error."""
        from hexaload.campaign.bench import mechanism_for_plan
        from hexaload.campaign.correction import correct_plan, write_corrected_plan
        from hexaload.campaign.plan import read_plan
        from hexaload.model import parse_design
        from hexaload.runs.metadata import sidecar_path

        guard_output(out, kind="campaign correct", folder=False, replace=overwrite,
                     inputs={"plan": plan, "measured": measured, "rig": rig}, outputs=[sidecar_path(out)])
        plan_file = read_plan(plan)
        mech, dvec, rig_obj, source = mechanism_for_plan(
            plan_file, parse_design(design) if design is not None else None, load_rig(rig) if rig is not None else None
        )
        cfg0 = (plan_file.metadata or {}).get("config", {})
        if rating is None:
            rating = (cfg0.get("matrix") or {}).get("rating_N")
        corr = correct_plan(plan_file, measured, mech, group=group, max_correction_deg=max_correction, rating_N=rating)
        cfg = {"plan": str(plan), "measured": str(measured), "design": cfg0.get("design", design), "design_vector": dvec.tolist(), "design_source": source, "rig": rig_obj,
               "matrix": cfg0.get("matrix")}
        write_corrected_plan(corr, out, command="campaign correct", config=cfg)
        n = corr.counts()
        typer.echo(
            f"{n['ok']} of {n['conditions']} poses corrected (largest {float(max(corr.correction_deg)):.3g} deg); "
            f"{n['no-data']} without data, {n['too-large']} too large (kept), {n['infeasible']} infeasible (flagged); written to {out}"
        )

    app.add_typer(camp, name="campaign")


def _simulate_calibration(poses: Path, out: Path, bench, seed: int, design: str | None, rig: Path | None, nominal) -> None:
    """``campaign simulate --poses``: the tracker's and the encoders' record of a pose table."""
    import numpy as np

    from hexaload.campaign.bench import (
        mechanism_for_file,
        physical_rig,
        simulate_calibration,
        write_calibration_measurement,
    )
    from hexaload.campaign.plan_poses import read_pose_table
    from hexaload.io.jsonio import read_json
    from hexaload.model import mechanism, parse_design
    from hexaload.runs.metadata import sidecar_path

    table = read_pose_table(poses)
    side = sidecar_path(poses)
    meta = read_json(side, missing=f"{side}: no such file") if side.exists() else None
    mech, dvec, rig_obj, source = mechanism_for_file(
        poses, meta, parse_design(design) if design is not None else None, load_rig(rig) if rig is not None else None,
        made_by="rig plan-calibration",
    )
    phys_rig = physical_rig(dvec, rig_obj, bench, nominal=nominal)
    physical = None if phys_rig is rig_obj else mechanism(dvec, phys_rig)
    meas = simulate_calibration(mech, table, bench, np.random.default_rng(seed), physical=physical)
    cfg = {"poses": str(poses), "design_vector": dvec.tolist(), "design_source": source, "rig": rig_obj, "bench": bench}
    write_calibration_measurement(meas, out, command="campaign simulate --poses", config=cfg, seed=seed)
    sat = int(meas.saturated.sum())
    typer.echo(
        f"{len(table)} calibration poses measured (seed {seed}; tracker {bench.tracker_sigma_mm:g} mm / "
        f"{bench.tracker_sigma_deg:g} deg, encoders {bench.encoder_sigma_mm:g} mm"
        + (f"; built rig: joints {bench.joint_sigma_mm:g} mm, offsets {bench.offset_sigma_mm:g} mm, rig seed {bench.rig_seed}" if bench.plants_errors else "")
        + (f"; {sat} with legs stopped at the stroke end" if sat else "")
        + f"); written to {out}"
    )


def _one_or_six(text: str | None, name: str):
    """``"0.3"`` -> 0.3, ``"0.3,0,0,0,0,0"`` -> six values; ValueError naming the option."""
    if text is None:
        return None
    from hexaload.cli.common import parse_float_list

    vals = parse_float_list(text, name)
    if len(vals) not in (1, 6):
        raise ValueError(f"{name}: give one number or six (one per actuator), got {len(vals)}")
    return vals[0] if len(vals) == 1 else vals


def _write_bench_timeseries(path: Path, meas, settings, rng, plan: Path, out: Path, cfg: dict, seed: int) -> None:
    """The bench's time series, its channel map and metadata (all before the log itself)."""
    from hexaload.campaign.bench_log import build_timeline, channel_map_path, channel_map_text, write_timeseries
    from hexaload.io import atomic_write_text
    from hexaload.runs.metadata import sidecar_path, write_sidecar_info

    for target in (path, channel_map_path(path), sidecar_path(path)):
        if target.absolute() in (Path(plan).absolute(), Path(out).absolute()):
            raise ValueError(f"--timeseries {path}: would overwrite {target}")
    tl = build_timeline(meas, settings)
    text = channel_map_text(settings, pose="measured" if settings.leg_channels else "commanded")
    write_timeseries(path, meas, settings, rng, timeline=tl)
    holds = [[int(c), float(a), float(b)] for c, a, b in zip(meas.plan.conditions.condition, tl.hold_start, tl.hold_end, strict=True)]
    write_sidecar_info(path, command="campaign simulate --timeseries", config={**cfg, "holds_condition_start_end_s": holds}, seed=seed)
    atomic_write_text(channel_map_path(path), text)
