"""Run folders written by hexaload 0.1 (before the layered restructuring) still resume, and
reach the results the 0.1 code reached uninterrupted.

``tests/data/legacy_0_1/`` was made with the 0.1 code by ``make_legacy.py`` (kept beside it),
on a small surrogate folder (``surrogate/``, fitted by 0.1): an NSGA-II run interrupted after
generation 2 of 4, and a Table 3 study (NSGA-II GSI-based, NSGA-III, SPEA2; one seed)
interrupted after its first run. ``expected/`` holds the outputs of the same runs made
uninterrupted by the 0.1 code. (The surrogate problem, because its values do not depend on
the full model's implementation, which has changed in its last bits since 0.1.)
"""

from __future__ import annotations

import csv
import shutil
from pathlib import Path

import numpy as np

from hexaload.optimisation.problem import SurrogateProblem
from hexaload.optimisation.schemes import load_scheme
from hexaload.runs.checkpoint import load_checkpoint
from hexaload.runs.mechanism import run_scheme
from hexaload.studies.optimisers import run_optimiser_study
from hexaload.surrogate.surrogates import SurrogateSet

DATA = Path(__file__).parent / "data" / "legacy_0_1"


def _rows(path: Path, drop=()) -> list[dict[str, str]]:
    with open(path, encoding="utf-8", newline="") as fh:
        return [{k: v for k, v in r.items() if k not in drop} for r in csv.DictReader(fh)]


def test_an_interrupted_nsga2_run_of_0_1_resumes_to_the_uninterrupted_result(tmp_path):
    run = tmp_path / "nsga2_run"
    shutil.copytree(DATA / "nsga2_run", run)
    assert load_checkpoint(run).generation == 2
    problem = SurrogateProblem(SurrogateSet.load(DATA / "surrogate"))
    res = run_scheme(problem, load_scheme("unweighted"), run, seed=3, pop_size=8, n_gen=4, resume=True,
                     show_progress=False)
    assert res.generation == 4
    assert _rows(run / "front.csv") == _rows(DATA / "expected" / "nsga2_front.csv")


def test_an_interrupted_optimiser_study_of_0_1_resumes_to_the_uninterrupted_table(tmp_path):
    out = tmp_path / "optimisers"
    shutil.copytree(DATA / "optimisers", out)
    problem = SurrogateProblem(SurrogateSet.load(DATA / "surrogate"))
    eta = {"unweighted": np.full(5, 20.0), "gsi": np.array([1.0, 2.0, 3.0, 4.0, 10.0])}
    study = run_optimiser_study(problem, out, eta=eta, seeds=(0,), pop_size=8, n_gen=3,
                                methods=("nsga2-gsi", "nsga3", "spea2"), show_progress=False, figure=False)
    assert study.skipped == [("nsga2-gsi", 0)] and study.ran == [("nsga3", 0), ("spea2", 0)]
    timing = ("seconds", "seconds_mean")
    assert _rows(out / "table3.csv", timing) == _rows(DATA / "expected" / "optimisers_table3.csv", timing)
    assert _rows(out / "indicators.csv", timing) == _rows(DATA / "expected" / "optimisers_indicators.csv", timing)
