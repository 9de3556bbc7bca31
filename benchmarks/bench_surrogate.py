"""Time the surrogate pipeline on real data: sampling, one MARS fit, the fit and sensitivity runs.

Usage::

    python benchmarks/bench_surrogate.py [--n 1000] [--jobs 2] [--repeat 5] [--train FILE.csv]

1. ``hexaload sample --n N --seed 1 --jobs J`` as a subprocess (wall time including start-up,
   and the evaluation time the command reports); target <= 30 s for 1000 designs with 2 jobs.
   With ``--train`` an existing sample file is used instead and this step is skipped.
2. ``MARS(degree=2).fit`` on the N x 5 samples for each objective: median of ``--repeat`` runs
   after a warm-up; target <= 1 s per fit.
3. ``run_fit`` (10-fold CV: 30 fits, plus 3 final fits, reports, figure) with ``--jobs`` and
   ``run_sensitivity`` (evimp, eta, Sobol' with N = 4096): wall time each.

Not a test: run it on purpose; the figures go into docs/surrogate.md.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from hexaload.model.vocabulary import OBJECTIVES
from hexaload.studies.fit import read_samples, run_fit
from hexaload.studies.sensitivity import run_sensitivity
from hexaload.surrogate import MARS


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=1000)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--train", type=Path, default=None, help="existing sample file (skips the sampling step)")
    args = ap.parse_args()
    print(f"python {sys.version.split()[0]}, {os.cpu_count()} CPUs")
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        if args.train is None:
            for seed, name in ((1, "train.csv"), (2, "holdout.csv")):
                t0 = time.perf_counter()
                proc = subprocess.run(
                    [sys.executable, "-m", "hexaload.cli", "sample", "--n", str(args.n), "--seed", str(seed),
                     "--out", name, "--jobs", str(args.jobs), "-q"],
                    cwd=tmp, capture_output=True, text=True, check=True,
                )  # fmt: skip
                wall = time.perf_counter() - t0
                print(f"sample --n {args.n} --seed {seed} --jobs {args.jobs}: {wall:.1f} s wall ({proc.stderr.strip()})")
            train, holdout = tmp / "train.csv", tmp / "holdout.csv"
        else:
            train = args.train
            holdout = args.train.with_name("holdout.csv")
        data = read_samples(train)
        print(f"MARS(degree=2).fit on {data.n} x 5 samples (median of {args.repeat} after a warm-up; target <= 1 s):")
        for j, o in enumerate(OBJECTIVES):
            y = data.Y[:, j]
            model = MARS(degree=2).fit(data.X, y)
            times = []
            for _ in range(args.repeat):
                t0 = time.perf_counter()
                model = MARS(degree=2).fit(data.X, y)
                times.append(time.perf_counter() - t0)
            print(f"  {o:>14}: {statistics.median(times):.3f} s (min {min(times):.3f}, max {max(times):.3f}), "
                  f"{model.n_terms_} terms, RSq {model.rsq_:.4f}")  # fmt: skip
        if holdout.exists():
            t0 = time.perf_counter()
            rep = run_fit(train, holdout, tmp / "models", jobs=args.jobs)
            print(f"run_fit (10-fold CV + final fits + reports), jobs={args.jobs}: {time.perf_counter() - t0:.1f} s "
                  f"(CV {rep.seconds['cross_validation']:.1f} s, final {rep.seconds['final_fit']:.2f} s)")  # fmt: skip
            t0 = time.perf_counter()
            run_sensitivity(tmp / "models")
            print(f"run_sensitivity (Sobol' N=4096, 28672 surrogate runs): {time.perf_counter() - t0:.1f} s")
        np.testing.assert_equal(data.X.shape[1], 5)
    return 0


if __name__ == "__main__":
    sys.exit(main())
