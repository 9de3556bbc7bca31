"""Benchmark of the execution layer (issue 11, issue 13 item 2): run on purpose, not a test.

    python benchmarks/bench_scaling.py --part pool        # warm worker vs fresh worker, heap settings
    python benchmarks/bench_scaling.py --part sample      # hexaload sample --n 1000 per scheduler
    python benchmarks/bench_scaling.py --part direct      # direct NSGA-II 200 x 100 on the full model
    python benchmarks/bench_scaling.py --part direct --quick

Each figure is the median of ``--repeat`` runs; the load average is printed beside it (the
machine is shared). Schedulers: ``local:1`` (in-process), ``local:2`` (the warm pool) and
``dask-local:2``; ``direct`` also runs the per-generation pool of hexaload 0.1 (a fork
``ProcessPoolExecutor`` started for every population, chunks of ``ceil(n / (4 jobs))``) so the
gain of the warm pool alone is measured on the same machine at the same time.
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def _load() -> str:
    try:
        return "load " + " ".join(Path("/proc/loadavg").read_text().split()[:3])
    except OSError:
        return "load ?"


# ---------------------------------------------------------------------------------------------
# pool: per-design cost of a fresh worker, a warm one, and the heap settings


def _chunk_cost(args):
    """Seconds per design of ``repeats`` evaluations of a batch, in this (worker) process."""
    X, repeats = args
    from hexaload.model.indices import compute_indices

    out = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        compute_indices(X)
        out.append((time.perf_counter() - t0) / X.shape[0])
    return out


def _pool_case(repeat: int) -> None:
    """One configuration (the environment is read when the fork server starts): print the medians."""
    import numpy as np

    from hexaload.execution import Scheduler
    from hexaload.model.design import GENE_BOUNDS

    rng = np.random.default_rng(0)
    X = GENE_BOUNDS[:, 0] + rng.random((25, 5)) * (GENE_BOUNDS[:, 1] - GENE_BOUNDS[:, 0])
    firsts, warms = [], []
    for _ in range(repeat):
        with Scheduler("local:2") as s:
            costs = s.map(_chunk_cost, [(X, 10), (X, 10)])
        firsts += [c[0] for c in costs]
        warms += [statistics.median(c[3:]) for c in costs]
    print(f"{1e3 * statistics.median(firsts):.2f} {1e3 * statistics.median(warms):.2f}")


def part_pool(repeat: int) -> None:
    for label, keep in (("heap kept (mallopt)", "1"), ("glibc defaults", "0")):
        env = {**os.environ, "HEXALOAD_KEEP_HEAP": keep}
        proc = subprocess.run([sys.executable, __file__, "--part", "pool-case", "--repeat", str(repeat)], env=env,
                              capture_output=True, text=True)  # fmt: skip
        if proc.returncode:
            raise SystemExit(proc.stderr)
        first, warm = proc.stdout.split()[-2:]
        print(f"pool, {label}: first batch of 25 designs in a fresh worker {first} ms/design, warm {warm} ms/design "
              f"({_load()})")  # fmt: skip


# ---------------------------------------------------------------------------------------------
# sample


def part_sample(repeat: int, n: int) -> None:
    for spec in ("local:1", "local:2", "dask-local:2"):
        times = []
        for _ in range(repeat):
            with tempfile.TemporaryDirectory(prefix="bench_scaling_") as tmp:
                t0 = time.perf_counter()
                proc = subprocess.run(
                    [sys.executable, "-m", "hexaload.cli", "sample", "--n", str(n), "--seed", "1", "--out",
                     str(Path(tmp) / "train.csv"), "--scheduler", spec, "-q"], capture_output=True, text=True,
                )  # fmt: skip
                times.append(time.perf_counter() - t0)
                if proc.returncode:
                    raise SystemExit(proc.stderr)
        print(f"hexaload sample --n {n} --scheduler {spec}: median {statistics.median(times):.1f} s "
              f"(runs {', '.join(f'{t:.1f}' for t in times)}; {_load()})")  # fmt: skip


# ---------------------------------------------------------------------------------------------
# direct NSGA-II on the full model


def _old_chunk(args):
    from hexaload.model.evaluate import _chunk_indices

    return _chunk_indices(args)


class _PerGenerationPool:
    """hexaload 0.1's population evaluation: a new fork pool for every call."""

    def __init__(self, jobs: int) -> None:
        self.jobs = jobs

    def evaluate(self, X, rig, settings):
        import multiprocessing as mp
        from concurrent.futures import ProcessPoolExecutor

        import numpy as np
        from threadpoolctl import threadpool_limits

        n = X.shape[0]
        chunk = max(1, math.ceil(n / (4 * self.jobs)))
        from hexaload.model.vocabulary import INDEX_NAMES

        tasks = [(X[i : i + chunk], rig, settings, {}, INDEX_NAMES) for i in range(0, n, chunk)]
        with ProcessPoolExecutor(self.jobs, mp_context=mp.get_context("fork"), initializer=threadpool_limits,
                                 initargs=(1,)) as pool:  # fmt: skip
            parts = list(pool.map(_old_chunk, tasks))
        return np.concatenate(parts, axis=0)


def _direct(pop: int, gen: int, spec: str | None, old_jobs: int | None) -> float:
    import numpy as np

    from hexaload.execution import Scheduler
    from hexaload.model.vocabulary import OBJECTIVES
    from hexaload.optimisation.problem import FullModelProblem
    from hexaload.optimisation.schemes import load_scheme
    from hexaload.runs.mechanism import run_scheme

    class OldProblem(FullModelProblem):
        def indices(self, X):
            out = _PerGenerationPool(old_jobs).evaluate(X, self.rig, self.settings)
            return np.column_stack([out[:, j] for j in range(len(OBJECTIVES))])

    with tempfile.TemporaryDirectory(prefix="bench_scaling_") as tmp:
        if old_jobs is not None:
            problem, sched = OldProblem(), None
        else:
            sched = Scheduler(spec)
            problem = FullModelProblem(scheduler=sched)
        try:
            t0 = time.perf_counter()
            run_scheme(problem, load_scheme("unweighted"), Path(tmp) / "run", seed=1, pop_size=pop, n_gen=gen,
                       show_progress=False)  # fmt: skip
            return time.perf_counter() - t0
        finally:
            if sched is not None:
                sched.close()


def part_direct(repeat: int, pop: int, gen: int) -> None:
    cases = [("per-generation pool of hexaload 0.1, 2 processes", None, 2), ("local:1", "local:1", None),
             ("local:2 (warm pool)", "local:2", None), ("dask-local:2", "dask-local:2", None)]  # fmt: skip
    for label, spec, old in cases:
        times = [_direct(pop, gen, spec, old) for _ in range(repeat)]
        print(f"direct NSGA-II {pop} x {gen}, {label}: median {statistics.median(times):.1f} s "
              f"(runs {', '.join(f'{t:.1f}' for t in times)}; {_load()})")  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--part", choices=("pool", "pool-case", "sample", "direct"), required=True)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--quick", action="store_true", help="small sizes, to check the script")
    a = ap.parse_args()
    if a.part == "pool-case":
        _pool_case(a.repeat)
        return
    print(f"{os.cpu_count()} CPUs, Python {sys.version.split()[0]}")
    if a.part == "pool":
        part_pool(a.repeat)
    elif a.part == "sample":
        part_sample(a.repeat, 100 if a.quick else 1000)
    else:
        part_direct(a.repeat, *((40, 6) if a.quick else (200, 100)))


if __name__ == "__main__":
    main()
