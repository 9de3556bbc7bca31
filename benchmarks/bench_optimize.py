"""Benchmark of the optimisation workflows (issue 4, speed), beside the paper's timings.

Run on purpose (not part of the tests)::

    python benchmarks/bench_optimize.py --part b            # direct NSGA-II on the full model
    python benchmarks/bench_optimize.py --part b --quick    # 40 x 10, to check the script
    python benchmarks/bench_optimize.py --part a            # surrogate workflow end to end

(b) Direct NSGA-II, population 200 × 100 generations, objectives and the WSI >= 25° constraint
    from the full model (``FullModelProblem``, ``--jobs 2`` worker processes), GSI-free
    unweighted scheme (η = 20; the scheme does not change the cost), run folder with a
    checkpoint every generation. Goal: <= 5 min. Paper (MATLAB R2025a, Core Ultra 7 265KF):
    about 30 h.

(a) Surrogate workflow end to end, with the library functions behind the commands:
    ``sample_designs`` (1000 Latin-hypercube designs evaluated with the full model, ``--jobs``
    workers, the resumable CSV of ``hexaload sample``), ``fit_surrogates`` (three MARS fits,
    degree 2, one per worker), the sensitivity (``mars_importance`` → gcv sensitivities → η →
    ``eta.json``, the part of ``hexaload sensitivity`` the optimisation needs; its Sobol' indices
    and figures are reports and not timed) and NSGA-II 200 × 100 on the surrogate with the
    GSI-based η. Goal: <= 60 s. Paper: about 3 h (its 3 h covers sampling, full-model
    evaluation and MARS construction).
"""

from __future__ import annotations

import argparse
import os
import platform
import tempfile
import time
from pathlib import Path

PAPER_HOURS = {"a": 3.0, "b": 30.0}
GOAL_SECONDS = {"a": 60.0, "b": 300.0}


def part_b(pop: int, gen: int, jobs: int, seed: int, out: Path | None) -> float:
    from hexaload.model import Rig
    from hexaload.optimisation.problem import FullModelProblem
    from hexaload.optimisation.schemes import load_scheme
    from hexaload.runs.mechanism import run_scheme

    problem = FullModelProblem(Rig(), jobs=jobs)
    scheme = load_scheme("unweighted")
    with tempfile.TemporaryDirectory(prefix="bench_optimize_") as tmp:
        run_dir = out if out is not None else Path(tmp) / "run"
        t0 = time.perf_counter()
        result = run_scheme(problem, scheme, run_dir, seed=seed, pop_size=pop, n_gen=gen, show_progress=True)
        dt = time.perf_counter() - t0
        front = result.front_objectives
    print(
        f"(b) direct NSGA-II on the full model, pop {pop} x gen {gen}, jobs {jobs}: {dt:.1f} s "
        f"({result.n_eval} evaluations, {1e3 * dt / result.n_eval:.2f} ms each incl. the algorithm and checkpoints)"
    )
    print(
        f"    final front: {len(result.front)} points, WSI {front[:, 0].min():.2f}-{front[:, 0].max():.2f} deg, "
        f"GSI {front[:, 1].min():.4f}-{front[:, 1].max():.4f} kN/um, GLI {front[:, 2].min():.3f}-{front[:, 2].max():.3f}; "
        f"{problem.n_nan} designs without a home pose"
    )
    return dt


def part_a(n: int, pop: int, gen: int, jobs: int, seed: int, out: Path | None) -> float:
    from hexaload.model.vocabulary import OBJECTIVES
    from hexaload.optimisation.problem import SurrogateProblem
    from hexaload.optimisation.schemes import load_scheme
    from hexaload.runs.mechanism import run_scheme
    from hexaload.runs.sampling import sample_designs
    from hexaload.studies.fit import fit_surrogates, read_samples
    from hexaload.surrogate.eta import write_eta_file
    from hexaload.surrogate.sensitivity import ETA_KEYS, mars_importance, sensitivity_vectors

    with tempfile.TemporaryDirectory(prefix="bench_optimize_") as tmp:
        root = out if out is not None else Path(tmp)
        times = {}
        t0 = time.perf_counter()
        sample_designs(root / "train.csv", n, seed, jobs=jobs)
        times["sample"] = time.perf_counter() - t0
        t = time.perf_counter()
        data = read_samples(root / "train.csv", drop_nan=True)
        models = fit_surrogates(data.X, data.Y, degree=2, jobs=jobs, info={"train": str(root / "train.csv")})
        models.save(root / "models")
        times["fit"] = time.perf_counter() - t
        t = time.perf_counter()
        m, _ = sensitivity_vectors(mars_importance(models), "gcv")
        write_eta_file(root / "models" / "eta.json", {ETA_KEYS[o]: m[o] for o in OBJECTIVES})
        times["sensitivity"] = time.perf_counter() - t
        t = time.perf_counter()
        scheme = load_scheme("gsi", root / "models" / "eta.json")
        result = run_scheme(SurrogateProblem(models), scheme, root / "run_gsi", seed=seed, pop_size=pop, n_gen=gen,
                            show_progress=True)
        times["nsga2"] = time.perf_counter() - t
        dt = time.perf_counter() - t0
    parts = ", ".join(f"{k} {v:.1f} s" for k, v in times.items())
    print(
        f"(a) surrogate workflow, {n} samples (jobs {jobs}) + 3 MARS fits + sensitivity + NSGA-II {pop} x {gen} "
        f"(GSI-based eta {', '.join(f'{v:.3g}' for v in scheme.eta)}): {dt:.1f} s ({parts}); "
        f"{len(result.front)} front points"
    )
    return dt


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--part", choices=["a", "b", "all"], default="all")
    ap.add_argument("--pop", type=int, default=200)
    ap.add_argument("--gen", type=int, default=100)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--samples", type=int, default=1000, help="(a): training designs")
    ap.add_argument("--out", type=Path, default=None, help="keep the run folders here (default: temporary ones)")
    ap.add_argument("--quick", action="store_true", help="pop 40 x gen 10, 200 samples")
    args = ap.parse_args()
    if args.quick:
        args.pop, args.gen, args.samples = 40, 10, 200
    print(f"hexaload optimisation benchmark on {platform.processor() or platform.machine()}, {os.cpu_count()} cores")
    results = {}
    if args.part in ("a", "all"):
        results["a"] = part_a(args.samples, args.pop, args.gen, args.jobs, args.seed,
                              None if args.out is None else args.out / "a")
    if args.part in ("b", "all"):
        results["b"] = part_b(args.pop, args.gen, args.jobs, args.seed, None if args.out is None else args.out / "b")
    for k, dt in results.items():
        ok = "meets" if dt <= GOAL_SECONDS[k] else "MISSES"
        print(
            f"({k}) {dt:.1f} s: {ok} the goal of {GOAL_SECONDS[k]:.0f} s; paper {PAPER_HOURS[k]:g} h "
            f"({PAPER_HOURS[k] * 3600 / dt:.0f}x faster)"
        )


if __name__ == "__main__":
    main()
