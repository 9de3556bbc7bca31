"""The loaded-pose test campaign (paper §4, SPEC §10): plan, virtual bench, analysis, and the
tools that work on a real rig's data.

Planning and the virtual bench
    :mod:`~hexaload.campaign.plan` — the test matrix with commanded poses, actuator set-points,
    leg forces and flags (:func:`build_plan`, :func:`write_plan`, :func:`read_plan`);
    :mod:`~hexaload.campaign.plan_poses` — commanded poses of a plan file;
    :mod:`~hexaload.campaign.bench` — the virtual test bench with its error model
    (:func:`simulate`, :func:`write_measurement`); :mod:`~hexaload.campaign.bench_log` — its
    time-series log (ramps, holds, sample rate, noise, sensor frame).
Analysis
    :mod:`~hexaload.campaign.analysis` — per-condition magnitude and direction errors,
    repeatability, Figure 13 (:func:`read_log`, :func:`analyse`, :func:`run_analysis`).
A real rig's data
    :mod:`~hexaload.campaign.channel_map` — the channel map TOML of a controller/DAQ log;
    :mod:`~hexaload.campaign.readers` — chunked CSV/TSV, NI TDMS and HDF5 readers (the last two
    need ``hexaload[daq]``); :mod:`~hexaload.campaign.holds` — hold detection;
    :mod:`~hexaload.campaign.extraction` — time series → per-condition log;
    :mod:`~hexaload.campaign.limits` — the controller's limit sheet per actuator;
    :mod:`~hexaload.campaign.correction` — the next pass's plan corrected for the measured
    systematic direction error.

See ``docs/campaign.md``.
"""
