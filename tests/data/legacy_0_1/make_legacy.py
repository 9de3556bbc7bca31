"""Run with the pre-restructuring code (PYTHONPATH=/work/legacy/src) to make legacy run folders."""
import shutil
import sys
from pathlib import Path

import numpy as np

out = Path(sys.argv[1]); shutil.rmtree(out, ignore_errors=True); out.mkdir(parents=True)  # a scratch folder
from hexaload.optimisation.workflow import run_scheme

from hexaload.model import IndexSettings
from hexaload.optimisation.problem import make_problem
from hexaload.optimisation.schemes import load_scheme

st = IndexSettings(phi_step_deg=1.0, psi_scan_step_deg=2.0, psi_tol_deg=0.05, gsi_nodes=4)
problem = make_problem("full", settings=st)
class Stop(Exception): pass
def cb(r):
    if r.generation == 2: raise Stop()
try:
    run_scheme(problem, load_scheme("unweighted"), out / "nsga2_run", seed=3, pop_size=8, n_gen=4, callback=cb, show_progress=False)
except Stop:
    pass
# reference: the same run uninterrupted
res = run_scheme(problem, load_scheme("unweighted"), out / "nsga2_full", seed=3, pop_size=8, n_gen=4, show_progress=False)
from hexaload.optimisation.benchmark_study import run_optimizer_study

eta = {"unweighted": np.full(5, 20.0), "gsi": np.array([1., 2., 3., 4., 10.])}
def stop_after_first(m, s, rec):
    raise Stop()
try:
    run_optimizer_study(problem, out / "optimisers", eta=eta, seeds=(0,), pop_size=8, n_gen=3,
                        methods=("nsga2-gsi", "nsga3", "spea2"), show_progress=False, on_run=stop_after_first, figure=False)
except Stop:
    pass
run_optimizer_study(problem, out / "optimisers_full", eta=eta, seeds=(0,), pop_size=8, n_gen=3,
                    methods=("nsga2-gsi", "nsga3", "spea2"), show_progress=False, figure=False)
print("ok", res.front_objectives.shape)
