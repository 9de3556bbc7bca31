"""Benchmark of `hexaload design` (issue 9): a six-gene study (the five genes and base_radius free),
1000 samples, 4 refinement rounds, full-model verification of the final front.

    python benchmarks/bench_design.py [--jobs 2] [--out DIR]

Prints the wall-clock time of each stage (from stages.json), the total, the machine load, and
the selected design. The study file is written into the output folder's parent.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

STUDY = """
[study]
name = "benchmark: six free genes"
seed = 1

[rig]
test_force = 20000.0

[design_space]
rod_length = [300.0, 900.0]
theta_platform = [15.0, 40.0]
theta_base = [15.0, 40.0]
radius_ratio = [0.5, 1.0]
stroke = [300.0, 500.0]
base_radius = [450.0, 700.0]

[objectives]
gsi_kn_per_um = "max"
min_lsi_kn_per_um = "max"
peak_leg_force_n = "min"

[constraints]
wsi_deg = { min = 25.0 }
peak_leg_force_n = { max = 15000.0 }

[search]
samples = 1000
pop = 200
gen = 100
refine_rounds = 4

[selection]
rule = "max:gsi_kn_per_um"
reference = "baseline"
"""


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args()
    root = Path(tempfile.mkdtemp(prefix="bench_design_")) if args.out is None else args.out.parent
    out = root / "run" if args.out is None else args.out
    root.mkdir(parents=True, exist_ok=True)
    study = root / "six_genes.toml"
    study.write_text(STUDY, encoding="utf-8")
    load0 = os.getloadavg()
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "hexaload.cli", "design", "--study", str(study), "--out", str(out),
                           "--jobs", str(args.jobs), "-q"], capture_output=True, text=True)
    total = time.perf_counter() - t0
    print(proc.stdout.strip())
    if proc.returncode not in (0, 3):
        print(proc.stderr, file=sys.stderr)
        sys.exit(proc.returncode)
    stages = json.loads((out / "stages.json").read_text())["stages"]
    for name, rec in stages.items():
        print(f"  {name:13s} {rec['seconds']:7.1f} s")
    print(f"total {total:.1f} s wall-clock with --jobs {args.jobs}; load average before {load0[0]:.2f}, "
          f"after {os.getloadavg()[0]:.2f}; run folder {out}")


if __name__ == "__main__":
    main()
