"""Make the legacy run folders of tests/test_legacy_runs.py with hexaload 0.1.

Run with the 0.1 code (a checkout of commit 2da36cf): ``PYTHONPATH=<0.1 checkout>/src python
make_legacy.py OUT``. The problem is the surrogate one (MARS predictions do not depend on the
full model's implementation), on a small surrogate folder written into OUT/surrogate.
"""
import shutil
import sys
from pathlib import Path

import numpy as np
from hexaload.optimisation.benchmark_study import run_optimizer_study
from hexaload.optimisation.workflow import run_scheme

from hexaload.model.design import GENE_BOUNDS, GENE_NAMES
from hexaload.model.evaluate import evaluate_designs
from hexaload.optimisation.problem import SurrogateProblem
from hexaload.optimisation.schemes import load_scheme
from hexaload.surrogate.eta import write_eta_file
from hexaload.surrogate.mars import MARS
from hexaload.surrogate.surrogates import OBJECTIVES, SurrogateSet

out = Path(sys.argv[1])
shutil.rmtree(out, ignore_errors=True)
out.mkdir(parents=True)  # a scratch folder

rng = np.random.default_rng(0)
X = GENE_BOUNDS[:, 0] + rng.random((150, 5)) * (GENE_BOUNDS[:, 1] - GENE_BOUNDS[:, 0])
res = evaluate_designs(X)
models, sens = {}, {}
for o in OBJECTIVES:
    ok = np.isfinite(res[o])
    models[o] = MARS(degree=2).fit(X[ok], res[o][ok], feature_names=list(GENE_NAMES))
    sens[o.split("_")[0]] = models[o].importance("gcv")
SurrogateSet(models, info={"fixture": "legacy_0_1"}).save(out / "surrogate")
write_eta_file(out / "surrogate" / "eta.json", sens)
problem = SurrogateProblem(SurrogateSet.load(out / "surrogate"))


class Stop(Exception):
    pass


def stop_at_2(r):
    if r.generation == 2:
        raise Stop()


try:
    run_scheme(problem, load_scheme("unweighted"), out / "nsga2_run", seed=3, pop_size=8, n_gen=4, callback=stop_at_2,
               show_progress=False)
except Stop:
    pass
run_scheme(problem, load_scheme("unweighted"), out / "nsga2_full", seed=3, pop_size=8, n_gen=4, show_progress=False)

eta = {"unweighted": np.full(5, 20.0), "gsi": np.array([1.0, 2.0, 3.0, 4.0, 10.0])}


def stop_after_first(m, s, rec):
    raise Stop()


kw = dict(eta=eta, seeds=(0,), pop_size=8, n_gen=3, methods=("nsga2-gsi", "nsga3", "spea2"), show_progress=False,
          figure=False)
try:
    run_optimizer_study(problem, out / "optimisers", on_run=stop_after_first, **kw)
except Stop:
    pass
run_optimizer_study(problem, out / "optimisers_full", **kw)
print("made", out)
