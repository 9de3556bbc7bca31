"""Benchmark of ``campaign extract`` (issue 14): a 10^6-sample x 8-channel log, per format.

Run on purpose (not part of the tests)::

    python benchmarks/bench_campaign_extract.py            # 10^6 samples, CSV, TDMS, HDF5
    python benchmarks/bench_campaign_extract.py --samples 200000

The log is a virtual-bench campaign (SPEC §10 matrix, paper-optimum, seed 0) with 8 channels:
t, Fx, Fy, Fz, step and three auxiliary channels, the sample rate chosen to give the number of
samples asked for. Each extraction runs in a fresh process; the script prints its wall time and
the peak of numpy/Python allocations during a second extraction (tracemalloc) and the peak resident memory (``ru_maxrss``), with and without the step channel (plateau search).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

CHILD = r"""
import json, resource, sys, time, tracemalloc
t0 = time.perf_counter()
from hexaload.campaign.channel_map import load_channel_map
from hexaload.campaign.extraction import extract
from hexaload.campaign.plan import read_plan
rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
t1 = time.perf_counter()
ex = extract(sys.argv[1], load_channel_map(sys.argv[2]), read_plan(sys.argv[3]))
t2 = time.perf_counter()
tracemalloc.start()
extract(sys.argv[1], load_channel_map(sys.argv[2]), read_plan(sys.argv[3]))
peak = tracemalloc.get_traced_memory()[1] / 2**20
print(json.dumps({"import_s": t1 - t0, "extract_s": t2 - t1, "ok": int(ex.ok.sum()), "samples": ex.scan.n_samples,
                  "maxrss_MiB": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, "rss_imports_MiB": rss0, "traced_peak_MiB": peak}))
"""


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--samples", type=int, default=1_000_000)
    ap.add_argument("--keep", type=Path, default=None, help="folder to keep the files in")
    args = ap.parse_args()

    import numpy as np

    from hexaload.campaign.bench import BenchSettings, simulate
    from hexaload.campaign.bench_log import TimeSeriesSettings, build_timeline, channel_map_text, write_timeseries
    from hexaload.campaign.plan import build_plan, read_plan, write_plan
    from hexaload.model import Design, Rig, mechanism

    folder = args.keep or Path(tempfile.mkdtemp(prefix="hexaload-extract-bench-"))
    folder.mkdir(parents=True, exist_ok=True)
    design, rig = Design.from_name("paper-optimum"), Rig()
    plan_path = folder / "plan.csv"
    write_plan(build_plan(design, rig), plan_path, command="bench", config={"design_vector": design.to_array().tolist(), "rig": rig})
    plan = read_plan(plan_path)
    meas = simulate(mechanism(design, rig), plan, BenchSettings(), np.random.default_rng(0))
    base = TimeSeriesSettings(leg_channels=False, extra_channels=3)
    end = build_timeline(meas, base).end
    rate = (args.samples - 1) / end
    print(f"hexaload extract benchmark on {platform.processor() or platform.machine()}, {os.cpu_count()} cores, python {platform.python_version()}")
    for step in (True, False):
        st = TimeSeriesSettings(leg_channels=False, extra_channels=3, sample_rate_hz=rate, step_channel=step)
        cmap = folder / f"map_step{int(step)}.toml"
        cmap.write_text(channel_map_text(st))
        for suffix in (".csv", ".tdms", ".h5"):
            path = folder / f"ts_step{int(step)}{suffix}"
            t0 = time.perf_counter()
            write_timeseries(path, meas, st, np.random.default_rng(1))
            tw = time.perf_counter() - t0
            out = subprocess.run([sys.executable, "-c", CHILD, str(path), str(cmap), str(plan_path)], capture_output=True, text=True, check=True)
            r = json.loads(out.stdout)
            size = path.stat().st_size / 2**20
            print(
                f"{suffix:6s} step={'yes' if step else 'no ':3s} {r['samples']} samples x {8 if step else 7} channels, "
                f"{size:7.1f} MiB: extract {r['extract_s']:.2f} s, peak allocations {r['traced_peak_MiB']:.1f} MiB (tracemalloc), "
                f"peak RSS {r['maxrss_MiB']:.0f} MiB ({r['rss_imports_MiB']:.0f} MiB after the imports), {r['ok']} conditions ok; written in {tw:.1f} s"
            )


if __name__ == "__main__":
    main()
