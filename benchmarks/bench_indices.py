"""Benchmark of the full-model indices (issue 13): the compiled kernel against the former numpy path.

Run on purpose (not part of the tests)::

    python benchmarks/bench_indices.py --legacy-src /work/legacy/src     # old and new in one run
    python benchmarks/bench_indices.py                                   # the new path only
    python benchmarks/bench_indices.py --quick --legacy-src /work/legacy/src
    python benchmarks/bench_indices.py --rig benchmarks/rig_25kN.toml   # the paper's model and a physical rig side by side

Each measurement runs in a fresh worker process pinned to one core, with one BLAS thread
(``threadpoolctl``); the numba kernel is single-threaded. Old (``--legacy-src``: a checkout of the
pre-kernel package, put first on ``PYTHONPATH``) and new workers alternate, repetition by
repetition, so that both see the same machine load; ``os.getloadavg()`` is printed around every
repetition. Per repetition a worker times ``--designs`` random designs of the paper's box one
per call and as one batch; the report gives the median over repetitions (and the range).

With ``--rig FILE`` (repeatable) the new path is also timed on FILE's rig (e.g. leg bodies,
masses and a tilted gravity: interference and gravity in the kernel; a hydraulic leg model),
alternating with the default rig (legs are lines, nothing weighs anything) repetition by
repetition.

It also reports the numba compile time of the first call (empty cache) and the start time with
the cache on disk, and, with ``--legacy-src``, the largest differences of WSI, GSI, GLI and the
WSI limit between the two paths on ``--compare`` random designs and the two built-in designs.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

SRC = Path(__file__).resolve().parents[1] / "src"
BUILTIN = np.array([[300.0, 25.0, 25.0, 0.90, 350.0], [300.0, 26.34, 27.22, 0.84, 378.15]])
FIELDS = ("wsi_deg", "gsi_kn_per_um", "gli", "limit", "limit_azimuth_deg", "limit_leg")


def paper_box_designs(n: int, seed: int) -> np.ndarray:
    """``n`` designs uniform in the paper's box (the bounds are those of the paper, SPEC §1)."""
    lo = np.array([300.0, 15.0, 15.0, 0.5, 300.0])
    hi = np.array([800.0, 40.0, 40.0, 1.0, 500.0])
    return lo + np.random.default_rng(seed).random((n, 5)) * (hi - lo)


# ---------------------------------------------------------------------------------------------
# worker (a fresh process: one path, one core)


def worker(args) -> None:
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {args.cpu})
    from threadpoolctl import threadpool_limits

    t0 = time.perf_counter()
    from hexaload.model import Rig, compute_indices

    t_import = time.perf_counter() - t0
    rig = Rig.from_toml(args.rig_file) if args.rig_file else Rig()
    out: dict = {"import_s": t_import}
    with threadpool_limits(1):
        x0 = BUILTIN[0]
        t0 = time.perf_counter()
        compute_indices(x0)
        out["first_call_s"] = time.perf_counter() - t0
        if args.task == "time":
            X = paper_box_designs(args.designs, args.seed)
            compute_indices(X[:4], rig)  # warm-up
            times = []
            for x in X:
                t0 = time.perf_counter()
                compute_indices(x, rig)
                times.append(time.perf_counter() - t0)
            out["one_per_call_ms"] = 1e3 * statistics.median(times)
            t0 = time.perf_counter()
            c0 = time.thread_time()
            res = compute_indices(X, rig)
            out["batch_cpu_ms"] = 1e3 * (time.thread_time() - c0) / len(X)
            out["batch_ms"] = 1e3 * (time.perf_counter() - t0) / len(X)
            out["mean_wsi_deg"] = float(np.mean(res.wsi_deg))
        elif args.task == "values":
            X = np.vstack([BUILTIN, paper_box_designs(args.designs, args.seed)])
            res = compute_indices(X)
            np.savez(args.out, X=X, **{f: np.asarray(getattr(res, f)) for f in FIELDS})
    print(json.dumps(out))


def run_worker(
    path_src: Path, task: str, *, designs: int, seed: int, cpu: int, out: str = "", env_extra=None, rig_file=None
) -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = str(path_src)
    env.setdefault("OPENBLAS_NUM_THREADS", "1")
    env.setdefault("OMP_NUM_THREADS", "1")
    env.update(env_extra or {})
    cmd = [sys.executable, __file__, "--worker", task, "--designs", str(designs), "--seed", str(seed), "--cpu", str(cpu)]
    if out:
        cmd += ["--out", out]
    if rig_file:
        cmd += ["--rig-file", str(rig_file)]
    proc = subprocess.run(cmd, env=env, capture_output=True, text=True, check=False)
    if proc.returncode != 0:
        raise SystemExit(f"worker failed ({path_src}, {task}):\n{proc.stderr}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


# ---------------------------------------------------------------------------------------------
# driver


def load() -> str:
    return "load %.2f %.2f %.2f" % os.getloadavg()


def summary(values: list[float]) -> str:
    return f"median {statistics.median(values):.3f} (range {min(values):.3f}-{max(values):.3f})"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--legacy-src", type=Path, help="src/ folder of the pre-kernel package, for old-vs-new runs")
    ap.add_argument("--designs", type=int, default=300, help="designs timed per repetition")
    ap.add_argument("--repeats", type=int, default=5, help="repetitions (each in a fresh worker per path)")
    ap.add_argument("--compare", type=int, default=1000, help="random designs for the old-vs-new value comparison")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--cpu", type=int, default=0, help="core the workers are pinned to")
    ap.add_argument("--quick", action="store_true", help="100 designs, 3 repetitions, 200 compared")
    ap.add_argument("--rig", type=Path, action="append", default=[],
                    help="also time the new path on this rig (TOML with a [rig] table); repeatable")
    ap.add_argument("--worker", choices=("time", "values"), help=argparse.SUPPRESS)
    ap.add_argument("--rig-file", default="", help=argparse.SUPPRESS)
    ap.add_argument("--out", default="", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.worker:
        args.task = args.worker
        worker(args)
        return
    if args.quick:
        args.designs, args.repeats, args.compare = 100, 3, 200
    paths = {"new": SRC}
    if args.legacy_src is not None:
        paths = {"old": args.legacy_src.resolve(), "new": SRC}
    rigs = {name: None for name in paths}
    for rig_file in args.rig:
        paths[f"new on {rig_file.name}"] = SRC
        rigs[f"new on {rig_file.name}"] = rig_file.resolve()
    print(f"hexaload indices benchmark on {platform.processor() or platform.machine()}, {os.cpu_count()} cores; "
          f"workers pinned to core {args.cpu}, 1 BLAS thread; {args.designs} designs x {args.repeats} repetitions")
    print(f"start: {load()}")

    # compile time of the kernel: empty numba cache, then the cache on disk
    with tempfile.TemporaryDirectory() as cache:
        env = {"NUMBA_CACHE_DIR": cache}
        cold = run_worker(SRC, "values", designs=0, seed=args.seed, cpu=args.cpu, out=os.path.join(cache, "v.npz"), env_extra=env)
        warm = run_worker(SRC, "values", designs=0, seed=args.seed, cpu=args.cpu, out=os.path.join(cache, "v.npz"), env_extra=env)
    print(f"new: import {cold['import_s']:.2f} s; first call with an empty numba cache {cold['first_call_s']:.2f} s "
          f"(compiles); with the cache on disk {warm['first_call_s'] * 1e3:.0f} ms")

    results: dict[str, dict[str, list[float]]] = {k: {"one_per_call_ms": [], "batch_ms": [], "batch_cpu_ms": []} for k in paths}
    for rep in range(args.repeats):
        for name, src in paths.items():
            before = load()
            r = run_worker(src, "time", designs=args.designs, seed=args.seed + rep, cpu=args.cpu, rig_file=rigs[name])
            for key in results[name]:
                results[name][key].append(r[key])
            print(f"  rep {rep + 1} {name}: {r['one_per_call_ms']:.3f} ms/design one per call, "
                  f"{r['batch_ms']:.3f} ms/design batched ({r['batch_cpu_ms']:.3f} ms CPU), mean WSI {r['mean_wsi_deg']:.2f} deg   ({before} -> {load()})")
    for name in paths:
        print(f"{name}: one design per call {summary(results[name]['one_per_call_ms'])} ms/design; "
              f"batched {summary(results[name]['batch_ms'])} ms/design, "
              f"its CPU time {summary(results[name]['batch_cpu_ms'])} ms/design")
    if "old" in paths:
        for key in ("one_per_call_ms", "batch_ms"):
            ratio = statistics.median(results["old"][key]) / statistics.median(results["new"][key])
            print(f"speed-up ({key.replace('_ms', '').replace('_', ' ')}): {ratio:.1f}x")
        with tempfile.TemporaryDirectory() as tmp:
            vals = {}
            for name, src in paths.items():
                f = os.path.join(tmp, f"{name}.npz")
                run_worker(src, "values", designs=args.compare, seed=args.seed, cpu=args.cpu, out=f)
                with np.load(f) as z:
                    vals[name] = {k: z[k] for k in z.files}
        old, new = vals["old"], vals["new"]
        n = old["X"].shape[0]
        print(f"old vs new on {n} designs (the 2 built-in designs and {n - 2} random ones in the paper's box, seed {args.seed}):")
        for f in ("wsi_deg", "gsi_kn_per_um", "gli"):
            a, b = old[f], new[f]
            both = np.isfinite(a) & np.isfinite(b)
            rel = np.abs(a[both] - b[both]) / np.abs(a[both])
            print(f"  {f:15s} max |d| {np.abs(a[both] - b[both]).max():.3g}, max rel {rel.max():.3g}; "
                  f"NaN mismatches {int((np.isnan(a) != np.isnan(b)).sum())}; bit-identical {int((a == b).sum() + (np.isnan(a) & np.isnan(b)).sum())}/{n}")
        for f in ("limit", "limit_azimuth_deg", "limit_leg"):
            print(f"  {f:15s} differs for {int((old[f] != new[f]).sum())} designs")
        for i, label in enumerate(("baseline", "paper-optimum")):
            print(f"  {label}: " + ", ".join(f"{f} {float(old[f][i])!r} -> {float(new[f][i])!r}" for f in ("wsi_deg", "gsi_kn_per_um", "gli")))
    print(f"end: {load()}")


if __name__ == "__main__":
    main()
