"""Benchmark of the run-folder recording of a surrogate NSGA-II run (issue 13 item 4): run on
purpose, not a test.

    python benchmarks/bench_recording.py [--repeat 5] [--legacy-src PATH]

Fits the three MARS models on 1000 LHS designs (full model), then times ``run_scheme`` 200 × 100
(unweighted scheme, seed 1) ``--repeat`` times and prints the median. With ``--legacy-src`` (the
``src`` folder of another hexaload checkout, e.g. a ``git worktree`` of an older commit) the same
is timed with that code in a subprocess, so old and new are compared on the same machine at the
same time.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

_CHILD = r"""
import shutil, statistics, sys, time
from pathlib import Path
from hexaload.optimisation.problem import SurrogateProblem
from hexaload.optimisation.schemes import load_scheme
from hexaload.runs.mechanism import run_scheme
from hexaload.surrogate import SurrogateSet

models, work, repeat = Path(sys.argv[1]), Path(sys.argv[2]), int(sys.argv[3])
problem = SurrogateProblem(SurrogateSet.load(models))
times = []
for _ in range(repeat):
    shutil.rmtree(work / "run", ignore_errors=True)
    t0 = time.perf_counter()
    run_scheme(problem, load_scheme("unweighted"), work / "run", seed=1, pop_size=200, n_gen=100, show_progress=False)
    times.append(time.perf_counter() - t0)
print(statistics.median(times), " ".join(f"{t:.2f}" for t in times))
"""


def _time(src: Path | None, models: Path, work: Path, repeat: int) -> tuple[float, str]:
    env = dict(os.environ)
    if src is not None:
        env["PYTHONPATH"] = str(src)
    out = subprocess.run([sys.executable, "-c", _CHILD, str(models), str(work), str(repeat)], env=env,
                         capture_output=True, text=True, check=True).stdout.split()  # fmt: skip
    return float(out[0]), " ".join(out[1:])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--legacy-src", type=Path, default=None)
    args = ap.parse_args()
    from hexaload.runs.sampling import sample_designs
    from hexaload.surrogate.fitting import fit_surrogates, read_samples

    with tempfile.TemporaryDirectory(prefix="bench_recording_") as tmp:
        tmp = Path(tmp)
        sample_designs(tmp / "train.csv", 1000, 1, jobs=2)
        data = read_samples(tmp / "train.csv", drop_nan=True)
        fit_surrogates(data.X, data.Y).save(tmp / "models")
        print(f"load {' '.join(Path('/proc/loadavg').read_text().split()[:3]) if Path('/proc/loadavg').exists() else '?'}")
        cases = [("this checkout", None)] + ([("legacy", args.legacy_src)] if args.legacy_src else [])
        for label, src in cases:
            (tmp / label).mkdir()
            med, runs = _time(src, tmp / "models", tmp / label, args.repeat)
            print(f"surrogate NSGA-II 200 x 100 with its run folder, {label}: median {med:.2f} s (runs {runs})")
            shutil.rmtree(tmp / label, ignore_errors=True)


if __name__ == "__main__":
    main()
