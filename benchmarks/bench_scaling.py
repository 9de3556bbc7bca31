"""Benchmark of the execution layer (issue 11, issue 13 item 2): run on purpose, not a test.

    python benchmarks/bench_scaling.py --part pool        # warm worker vs fresh worker
    python benchmarks/bench_scaling.py --part sample      # hexaload sample --n 1000 per scheduler
    python benchmarks/bench_scaling.py --part sample --n 4000 --repeat 1
    python benchmarks/bench_scaling.py --part overhead    # cost of one task; designs/s by chunk size
    python benchmarks/bench_scaling.py --part projection --table3 STUDY/12_optimisers/indicators.csv
    python benchmarks/bench_scaling.py --part direct      # direct NSGA-II 200 x 100 on the full model
    python benchmarks/bench_scaling.py --part direct --quick

Each figure is the median of ``--repeat`` runs; the load average is printed beside it (the
machine is shared). Schedulers: ``local:1`` (in-process), ``local:2`` (the warm pool) and
``dask-local:2``; ``direct`` also runs the per-generation pool of hexaload 0.1 (a fork
``ProcessPoolExecutor`` started for every population, chunks of ``ceil(n / (4 jobs))``) so the
gain of the warm pool alone is measured on the same machine at the same time.

``projection`` estimates the paper-scale Table 3 on the full model (8 methods x 10 seeds x 20 000
evaluations, each run one task) on 2 and on 64 workers from measured costs: the per-design cost
of the full model in a warm worker while the other worker is busy too (a population at once, and
one design per call as MOEA/D evaluates), plus each method's own cost per 200 x 100 run, taken
from a study's Table 3 on the MARS surrogate (``indicators.csv`` of ``hexaload reproduce`` or
``compare-optimizers``: ``seconds`` per run, where the surrogate's share is small). The runs are
placed longest first on the least loaded worker (the submission order of the studies).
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
# pool: per-design cost of the first batch in a fresh worker and of a warm one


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


def part_pool(repeat: int) -> None:
    from hexaload.execution import Scheduler

    X = _random_designs(25)
    firsts, warms = [], []
    for _ in range(repeat):
        with Scheduler("local:2") as s:
            costs = s.map(_chunk_cost, [(X, 10), (X, 10)])
        firsts += [c[0] for c in costs]
        warms += [statistics.median(c[3:]) for c in costs]
    print(f"pool: first batch of 25 designs in a fresh worker {1e3 * statistics.median(firsts):.2f} ms/design, "
          f"warm {1e3 * statistics.median(warms):.2f} ms/design (median of {repeat} x 2 workers; {_load()})")  # fmt: skip


# ---------------------------------------------------------------------------------------------
# sample


def part_sample(repeat: int, n: int) -> None:
    import re

    for spec in ("local:1", "local:2", "dask-local:2"):
        times, evaluated = [], []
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
                # the command reports the evaluation's own time: "(N evaluated in T s, ..."
                found = re.search(r"evaluated in ([0-9.]+) s", proc.stderr)
                if found:
                    evaluated.append(float(found.group(1)))
        wall = statistics.median(times)
        rate = f"; {n / statistics.median(evaluated):.0f} designs/s while evaluating" if evaluated else ""
        print(f"hexaload sample --n {n} --scheduler {spec}: median {wall:.1f} s wall clock, {n / wall:.0f} designs/s"
              f"{rate} (runs {', '.join(f'{t:.1f}' for t in times)}; {_load()})")  # fmt: skip


# ---------------------------------------------------------------------------------------------
# overhead: the cost of one task, and designs per second by chunk size


def _echo(x):
    return x


def _random_designs(n: int):
    import numpy as np

    from hexaload.model.design import GENE_BOUNDS

    rng = np.random.default_rng(0)
    return GENE_BOUNDS[:, 0] + rng.random((n, 5)) * (GENE_BOUNDS[:, 1] - GENE_BOUNDS[:, 0])


def part_overhead(repeat: int, n: int) -> None:
    from hexaload.execution import Scheduler
    from hexaload.model.evaluate import evaluate_designs

    X = _random_designs(n)
    for spec in ("local:2", "dask-local:2"):
        with Scheduler(spec) as s:
            s.map(_echo, range(8))
            evaluate_designs(X[:100], scheduler=s)  # workers up, kernel loaded
            m = 400
            times = []
            for _ in range(repeat):
                t0 = time.perf_counter()
                s.map(_echo, range(m))
                times.append(time.perf_counter() - t0)
            per = statistics.median(times) / m
            print(f"{spec}: {m} empty tasks on 2 workers, {1e3 * per:.2f} ms of wall clock per task "
                  f"(median of {repeat}; {_load()})")  # fmt: skip
            for chunk in (1, 5, 10, 25, 50, 100, None):
                times = []
                for _ in range(repeat):
                    t0 = time.perf_counter()
                    evaluate_designs(X, scheduler=s, chunk=chunk)
                    times.append(time.perf_counter() - t0)
                label = "balanced (default)" if chunk is None else f"{chunk:>3}"
                print(f"{spec}: {n} designs, chunk {label}: {n / statistics.median(times):.0f} designs/s "
                      f"(median of {repeat}; {_load()})")  # fmt: skip


# ---------------------------------------------------------------------------------------------
# projection: the paper-scale Table 3 on the full model


def _per_design_costs(args):
    """Seconds per design in this worker: a population of ``n`` at once, and one design per call."""
    X, repeats = args
    from hexaload.model.indices import compute_indices

    batch, single = [], []
    for _ in range(repeats):
        t0 = time.perf_counter()
        compute_indices(X)
        batch.append((time.perf_counter() - t0) / X.shape[0])
        t0 = time.perf_counter()
        for x in X[:50]:
            compute_indices(x)
        single.append((time.perf_counter() - t0) / 50)
    return statistics.median(batch[1:]), statistics.median(single[1:])


def _makespan(durations: list[float], workers: int) -> float:
    """Longest first, each on the least loaded worker."""
    loads = [0.0] * workers
    for d in sorted(durations, reverse=True):
        i = loads.index(min(loads))
        loads[i] += d
    return max(loads)


def part_projection(table3: Path, repeat: int) -> None:
    import csv

    from hexaload.execution import Scheduler

    with Scheduler("local:2") as s:
        costs = s.map(_per_design_costs, [(_random_designs(200), max(3, repeat + 1))] * 2)
    c_batch = statistics.median(c[0] for c in costs)
    c_single = statistics.median(c[1] for c in costs)
    print(f"full model in a warm worker, the other one busy too: {1e3 * c_batch:.2f} ms per design in a population "
          f"of 200, {1e3 * c_single:.2f} ms one design per call ({_load()})")  # fmt: skip
    rows = list(csv.DictReader(table3.open(encoding="utf-8")))
    own: dict[str, list[float]] = {}
    evals: dict[str, float] = {}
    for r in rows:
        own.setdefault(r["method"], []).append(float(r["seconds"]))
        evals[r["method"]] = float(r["n_eval"])
    n_eval, seeds = 20000, 10
    runs = []
    print(f"{'method':<18} own cost of a run on the surrogate (median of {len(next(iter(own.values())))}) "
          f"-> a run on the full model, {n_eval} evaluations")  # fmt: skip
    for method, secs in own.items():
        base = statistics.median(secs) * n_eval / evals[method]
        c = c_single if method == "moead" else c_batch
        run = base + n_eval * c
        runs += [run] * seeds
        print(f"{method:<18} {base:6.2f} s -> {run:6.1f} s")
    total = sum(runs)
    print(f"{len(own)} methods x {seeds} seeds: {total:.0f} s on one core ({total / 60:.1f} min)")
    for w in (2, 64):
        ms = _makespan(runs, w)
        print(f"  on {w} workers (longest first): {ms:.0f} s ({ms / 60:.1f} min); "
              f"all work / workers {total / w:.0f} s")  # fmt: skip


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
    ap.add_argument("--part", choices=("pool", "sample", "overhead", "projection", "direct"), required=True)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--n", type=int, default=None, help="designs of the sample and overhead parts (1000)")
    ap.add_argument("--table3", type=Path, help="projection: indicators.csv of a Table 3 study")
    ap.add_argument("--quick", action="store_true", help="small sizes, to check the script")
    a = ap.parse_args()
    print(f"{os.cpu_count()} CPUs, Python {sys.version.split()[0]}")
    if a.part == "pool":
        part_pool(a.repeat)
    elif a.part == "sample":
        part_sample(a.repeat, a.n or (100 if a.quick else 1000))
    elif a.part == "overhead":
        part_overhead(a.repeat, a.n or (200 if a.quick else 1000))
    elif a.part == "projection":
        if a.table3 is None:
            raise SystemExit("--part projection needs --table3 STUDY/12_optimisers/indicators.csv")
        part_projection(a.table3, a.repeat)
    else:
        part_direct(a.repeat, *((40, 6) if a.quick else (200, 100)))


if __name__ == "__main__":
    main()
