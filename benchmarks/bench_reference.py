"""Benchmark of the reference optimisers SPEA2 and MOEA/D on a MARS surrogate (issue 13, item 3).

Run on purpose (not part of the tests)::

    python benchmarks/bench_reference.py                  # 200 x 100, 3 repeats, old and new
    python benchmarks/bench_reference.py --quick          # 40 x 10, 1 repeat, to check the script
    python benchmarks/bench_reference.py --models DIR     # a surrogate folder of `hexaload fit`

Without ``--models`` the surrogate is fitted first on ``--samples`` (300) full-model designs
(uniform in the paper's box, seed 0; three MARS fits of degree 2, as the tests' surrogate), which
takes a few seconds and is not timed.

Each repeat runs, in this order, SPEA2 old, SPEA2 new, MOEA/D old, MOEA/D new with
``run_reference(problem, name, seed=SEED, pop_size=200, n_gen=100)`` (the time is the run's own
``seconds``, the optimisation loop only):

* **SPEA2 old**: pymoo 0.6.2's ``SPEA2Survival`` (archive truncation re-sorting the distance
  matrix for every removal); **new**: ``FastSPEA2Survival`` (hexaload.optimisation._spea2).
* **MOEA/D old**: the MARS basis evaluated term by term (the loop ``basis_matrix`` used before,
  kept below as ``loop_basis_matrix``); **new**: ``BasisEvaluator`` (all factors at once, kept
  per model). MOEA/D evaluates one offspring at a time, so it calls the basis once per row.

Old and new runs of the same seed must give bit-identical final populations; the script checks
this and says so. It prints every run, the medians, ``os.getloadavg()`` before each run and a
micro-benchmark of the basis on one row and on 200 rows. Goals: SPEA2 <= 6 s, MOEA/D <= 15 s.
The machine is shared: compare medians, and look at the load.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import platform
import statistics
import tempfile
import timeit
from pathlib import Path

import numpy as np

GOAL_SECONDS = {"spea2": 6.0, "moead": 15.0}
LABELS = {"spea2": "SPEA2", "moead": "MOEA/D"}


def loop_basis_matrix(X: np.ndarray, dirs: np.ndarray, cuts: np.ndarray) -> np.ndarray:
    """The term-by-term ``basis_matrix`` of hexaload before issue 13 (the "old" basis)."""
    n = X.shape[0]
    bx = np.ones((n, dirs.shape[0]))
    for k in range(dirs.shape[0]):
        for j in np.flatnonzero(dirs[k]):
            d = int(dirs[k, j])
            if d == 2:
                bx[:, k] *= X[:, j]
            else:
                t = d * (X[:, j] - cuts[k, j])
                bx[:, k] *= np.where(t > 0.0, t, 0.0)
    return bx


class LoopBasis:
    """Stands in for ``BasisEvaluator`` in ``MARS.basis`` and evaluates with the old loop."""

    def __init__(self, dirs: np.ndarray, cuts: np.ndarray) -> None:
        self.dirs, self.cuts = dirs, cuts

    def __call__(self, X: np.ndarray) -> np.ndarray:
        return loop_basis_matrix(X, self.dirs, self.cuts)


def _forget_basis(surrogates) -> None:
    for m in surrogates.models.values():
        m.__dict__.pop("_basis_evaluator", None)


@contextlib.contextmanager
def old_code(name: str, surrogates):
    """Swap in the code the new one replaced: pymoo's SPEA2 survival, or the loop MARS basis."""
    import hexaload.optimisation._spea2 as spea2_module
    import hexaload.surrogate.mars as mars_module

    if name == "spea2":
        from pymoo.algorithms.moo.spea2 import SPEA2Survival

        from hexaload.optimisation.reference import make_reference_optimiser

        saved, spea2_module.FastSPEA2Survival = spea2_module.FastSPEA2Survival, SPEA2Survival
        try:
            assert type(make_reference_optimiser("spea2", 5, 3)[0].survival) is SPEA2Survival
            yield
        finally:
            spea2_module.FastSPEA2Survival = saved
    else:
        saved_basis = mars_module.BasisEvaluator
        mars_module.BasisEvaluator = LoopBasis
        _forget_basis(surrogates)
        try:
            m = next(iter(surrogates.models.values()))
            m.basis(np.zeros((1, m.n_features_in_)))
            assert type(m.__dict__["_basis_evaluator"]) is LoopBasis
            yield
        finally:
            mars_module.BasisEvaluator = saved_basis
            _forget_basis(surrogates)


def fit_surrogates(n: int, folder: Path):
    """Three MARS fits (degree 2) on ``n`` full-model designs uniform in the box (seed 0)."""
    from hexaload.model.design import GENE_BOUNDS, GENE_NAMES
    from hexaload.model.evaluate import evaluate_designs
    from hexaload.surrogate.mars import MARS
    from hexaload.surrogate.surrogates import OBJECTIVES, SurrogateSet

    lo, hi = GENE_BOUNDS[:, 0], GENE_BOUNDS[:, 1]
    X = lo + np.random.default_rng(0).random((n, len(GENE_NAMES))) * (hi - lo)
    res = evaluate_designs(X)
    models = {}
    for o in OBJECTIVES:
        ok = np.isfinite(res[o])
        models[o] = MARS(degree=2).fit(X[ok], res[o][ok], feature_names=list(GENE_NAMES))
    SurrogateSet(models, info={"benchmark": "bench_reference", "samples": n}).save(folder)
    return SurrogateSet.load(folder)  # as the commands use it: loaded from JSON


def _median_seconds(fn, number: int = 200, repeat: int = 7) -> float:
    """Median over ``repeat`` timings of one call of ``fn`` (each the mean of ``number`` calls)."""
    return statistics.median(timeit.repeat(fn, number=number, repeat=repeat)) / number


def basis_micro(surrogates) -> None:
    """Median time of one basis evaluation, old loop and new evaluator, on 1 and 200 rows."""
    from hexaload.model.design import GENE_BOUNDS
    from hexaload.surrogate._mars_basis import BasisEvaluator

    rng = np.random.default_rng(1)
    lo, hi = GENE_BOUNDS[:, 0], GENE_BOUNDS[:, 1]
    for n in (1, 200):
        X = lo + rng.random((n, len(lo))) * (hi - lo)
        old, new = [], []
        for m in surrogates.models.values():
            ev = BasisEvaluator(m.dirs_, m.cuts_)
            assert np.array_equal(ev(X), loop_basis_matrix(X, m.dirs_, m.cuts_))
            old.append(_median_seconds(lambda X=X, m=m: loop_basis_matrix(X, m.dirs_, m.cuts_)))
            new.append(_median_seconds(lambda X=X, ev=ev: ev(X)))
        terms = ", ".join(str(m.n_terms_) for m in surrogates.models.values())
        print(
            f"basis of {n} row(s), models with {terms} terms: loop {1e6 * statistics.mean(old):.1f} us, "
            f"BasisEvaluator {1e6 * statistics.mean(new):.1f} us (mean over the models of the median of 7)"
        )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--models", type=Path, default=None, help="surrogate folder (default: fit one)")
    ap.add_argument("--samples", type=int, default=300, help="full-model designs for the fitted surrogate")
    ap.add_argument("--pop", type=int, default=200)
    ap.add_argument("--gen", type=int, default=100)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--algorithms", default="spea2,moead")
    ap.add_argument("--no-old", action="store_true", help="run the new code only")
    ap.add_argument("--quick", action="store_true", help="pop 40 x gen 10, 1 repeat")
    args = ap.parse_args()
    if args.quick:
        args.pop, args.gen, args.repeats = 40, 10, 1
    names = [s for s in args.algorithms.split(",") if s]
    for s in names:
        if s not in GOAL_SECONDS:
            raise SystemExit(f"error: --algorithms must be a comma list of {', '.join(GOAL_SECONDS)}; got {s!r}")

    from hexaload.optimisation.problem import SurrogateProblem
    from hexaload.optimisation.reference import run_reference
    from hexaload.surrogate.surrogates import SurrogateSet

    print(f"hexaload reference-optimiser benchmark on {platform.processor() or platform.machine()}, "
          f"{os.cpu_count()} cores; pop {args.pop} x gen {args.gen}, seed {args.seed}, {args.repeats} repeats")  # fmt: skip
    with tempfile.TemporaryDirectory(prefix="bench_reference_") as tmp:
        if args.models is not None:
            surrogates = SurrogateSet.load(args.models)
            print(f"surrogate: {args.models}")
        else:
            surrogates = fit_surrogates(args.samples, Path(tmp) / "models")
            print(f"surrogate: MARS degree 2 fitted on {args.samples} full-model designs (seed 0)")
    problem = SurrogateProblem(surrogates)
    basis_micro(surrogates)

    variants = ["new"] if args.no_old else ["old", "new"]
    seconds = {(n, v): [] for n in names for v in variants}
    final = {}
    for rep in range(args.repeats):
        for name in names:
            for variant in variants:
                load = os.getloadavg()
                ctx = old_code(name, surrogates) if variant == "old" else contextlib.nullcontext()
                with ctx:
                    run = run_reference(problem, name, seed=args.seed, pop_size=args.pop, n_gen=args.gen)
                seconds[(name, variant)].append(run.seconds)
                pop = np.hstack([run.X, run.F, run.CV[:, None]])
                same = ""
                if (name, variant) in final:
                    same = "" if np.array_equal(final[(name, variant)], pop) else "  NOT REPRODUCIBLE"
                final.setdefault((name, variant), pop)
                print(f"  repeat {rep + 1}: {LABELS[name]:6} {variant}: {run.seconds:6.2f} s "
                      f"({run.n_eval} evaluations; load {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}){same}")  # fmt: skip
    print()
    for name in names:
        med = {v: statistics.median(seconds[(name, v)]) for v in variants}
        line = f"{LABELS[name]} {args.pop} x {args.gen}: new median {med['new']:.2f} s"
        if "old" in med:
            identical = np.array_equal(final[(name, "old")], final[(name, "new")])
            line += (f", old median {med['old']:.2f} s ({med['old'] / med['new']:.1f}x); final populations "
                     f"{'bit-identical' if identical else 'DIFFER'}")  # fmt: skip
        goal = GOAL_SECONDS[name]
        if (args.pop, args.gen) == (200, 100):
            line += f"; goal {goal:g} s: {'met' if med['new'] <= goal else 'MISSED'}"
        print(line)
    print(f"load average at the end: {' '.join(f'{v:.2f}' for v in os.getloadavg())}")


if __name__ == "__main__":
    main()
