"""Campaign tools that work on the rig's data (issue 14).

Modules
-------
channel_map
    The channel map TOML of a controller/DAQ time-series log (pydantic, unknown keys refused).
readers
    Chunked readers of time-series logs: CSV/TSV (optional units row), NI TDMS (npTDMS), HDF5
    (h5py); the last two need the optional extra ``hexaload[daq]``.
holds
    Hold detection: from the step channel, or from the plan's order and the force-magnitude
    plateaus.
extraction
    From a time-series log to the per-condition log that ``campaign analyze`` reads: hold
    statistics, sensor frame, problems reported by condition and time.
bench_log
    Time-series writer of the virtual bench (ramps, holds, sample rate, noise, sensor frame).
limits
    The controller's limit sheet per actuator (stroke, force rating, U- and S-joint angles).
correction
    The next pass's plan with the commanded poses corrected for the measured systematic
    direction error.

The plan, virtual bench and analyser themselves live in :mod:`hexaload.experiment.campaign`,
:mod:`hexaload.experiment.bench` and :mod:`hexaload.experiment.analysis`.
"""
