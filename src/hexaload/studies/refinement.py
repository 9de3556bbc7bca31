"""Surrogate refinement (beyond the paper): re-fit the MARS models on the full-model values of
each round's front, so the optimiser cannot keep exploiting the surrogate's errors.

The paper fits its surrogates once, on a Latin hypercube, and trusts them at the optimum. With
our full model cheap, each round here

1. fits one MARS per objective on all the data so far (the training sample plus every earlier
   round's front, each with its full-model indices);
2. runs the scheme's NSGA-II on those surrogates (checkpointed; a rerun resumes it);
3. evaluates the final front with the full model and appends it to the data.

The data after round r is ``round_r/data.csv``; ``rounds.csv`` records per round the number of
rows, the surrogate's error on the new front (bias, RMSE per index), how many front points are
feasible under the full model and how many beat the baseline in all three indices. The folder
of the last round's models is a surrogate folder (``hexaload select`` and ``optimize`` can use
it). Rounds that finished are not redone.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from hexaload.execution import resolve
from hexaload.io import read_numeric_csv, write_csv
from hexaload.model.design import Design, Rig
from hexaload.model.evaluate import evaluate_designs
from hexaload.model.indices import IndexSettings, compute_indices
from hexaload.model.vocabulary import GENE_NAMES, OBJECTIVES
from hexaload.optimisation.nsga2 import NSGA2Run
from hexaload.optimisation.problem import SurrogateProblem
from hexaload.optimisation.schemes import Scheme
from hexaload.runs.mechanism import run_scheme
from hexaload.runs.metadata import write_run_info
from hexaload.runs.steps import read_step, write_step
from hexaload.surrogate.fitting import fit_surrogates
from hexaload.validation import MAX_ROUNDS, check_size

__all__ = ["RefinementResult", "refine_surrogates", "write_rounds"]

#: Record of a finished round, and its format tag.
DONE = "done.json"
DONE_FORMAT = "hexaload.refinement-round"


@dataclass(frozen=True)
class RefinementResult:
    """Outcome of :func:`refine_surrogates`.

    Attributes
    ----------
    rounds : list of dict
        One summary per round (also in ``rounds.csv``).
    X, Y : ndarray, shapes (n, 5), (n, 3)
        The final data: training sample plus every round's front with full-model indices.
    last_run : Path or None
        The last round's NSGA-II run folder (None in memory).
    """

    rounds: list[dict[str, Any]]
    X: np.ndarray
    Y: np.ndarray
    last_run: Path | None


def _write_data(path: Path, X: np.ndarray, Y: np.ndarray, origin: np.ndarray) -> None:
    cols = {"sample": np.arange(X.shape[0]), **{g: X[:, j] for j, g in enumerate(GENE_NAMES)}}
    cols.update({o: Y[:, j] for j, o in enumerate(OBJECTIVES)})
    cols["origin"] = origin
    write_csv(path, cols)


def _read_data(path: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    import csv

    cols = read_numeric_csv(path, [*GENE_NAMES, *OBJECTIVES])
    with open(path, encoding="utf-8", newline="") as fh:
        origin = [r["origin"] for r in csv.DictReader(fh)]
    X = np.column_stack([cols[g] for g in GENE_NAMES])
    Y = np.column_stack([cols[o] for o in OBJECTIVES])
    return X, Y, np.array(origin, dtype=object)


def refine_surrogates(
    X0,
    Y0,
    scheme: Scheme,
    out: str | Path | None = None,
    *,
    rounds: int = 3,
    seed: int = 1,
    pop_size: int = 200,
    n_gen: int = 100,
    rig: Rig | None = None,
    settings: IndexSettings | None = None,
    wsi_min: float = 25.0,
    degree: int = 2,
    nk: int | None = None,
    jobs: int = 1,
    scheduler=None,
    show_progress: bool = True,
    on_round: Callable[[dict[str, Any]], None] | None = None,
) -> RefinementResult:
    """Run (or resume) the refinement loop of the module docstring.

    Parameters
    ----------
    X0, Y0 : array_like, shapes (n, 5), (n, 3)
        The initial training data (genes; WSI, GSI, GLI by the full model, no NaN).
    scheme : Scheme
        Weighting scheme of the NSGA-II runs (η fixed over the rounds).
    out : path, optional
        The refinement folder: every round's models, NSGA-II run folder, data and record, and
        ``rounds.csv`` (:func:`write_rounds`); finished rounds are reused, an interrupted
        NSGA-II run resumes. None: everything in memory.
    rounds : int
        Number of rounds (>= 1). Round r's NSGA-II uses seed ``seed + r - 1``.
    rig, settings : optional
        The full model of the evaluations.
    degree, nk : int, optional
        MARS settings (``nk`` None: earth's default).
    jobs : int
        Worker processes for the fits and the full-model verification of each front.
    scheduler : Scheduler or str, optional
        Where they run instead (:mod:`hexaload.execution`: the three fits are three tasks, the
        verification is split into chunks of designs). The result does not depend on it.
    """
    rounds = check_size(rounds, "rounds", MAX_ROUNDS, 0, items="rounds")
    X = np.asarray(X0, dtype=float)
    Y = np.asarray(Y0, dtype=float)
    if X.ndim != 2 or X.shape[1] != len(GENE_NAMES) or Y.shape != (X.shape[0], len(OBJECTIVES)):
        raise ValueError(f"X0, Y0 must have shapes (n, 5) and (n, 3), got {X.shape} and {Y.shape}")
    if not np.all(np.isfinite(Y)):
        raise ValueError("Y0 must be finite (drop designs without a home pose before refining)")
    rig = Rig() if rig is None else rig
    settings = IndexSettings() if settings is None else settings
    config = {
        "scheme": scheme.name, "eta": list(map(float, scheme.eta)), "rounds": rounds, "seed": seed,
        "pop_size": pop_size, "n_gen": n_gen, "wsi_min_deg": wsi_min, "degree": degree, "nk": nk,
        "rig": rig.model_dump(mode="json"), "settings": settings.model_dump(mode="json"), "n_initial": int(X.shape[0]),
    }
    if out is not None:
        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        write_run_info(out, command="refine", config=config, seed=seed)
    base = compute_indices(Design.from_name("baseline"), rig, settings)
    base_f = np.array([float(base.wsi_deg), float(base.gsi_kn_per_um), float(base.gli)])
    origin = np.array(["initial"] * X.shape[0], dtype=object)
    summaries: list[dict[str, Any]] = []
    run_dir = out
    with resolve(scheduler, jobs) as sched:  # one pool for every round
        for r in range(1, rounds + 1):
            rdir = None if out is None else out / f"round_{r}"
            run_dir = None if rdir is None else rdir / "run"
            done = None if rdir is None else read_step(rdir / DONE, config, kind=DONE_FORMAT, what="round",
                                                       hint="use a new output folder", untagged=True)
            if done is not None:
                X, Y, origin = _read_data(rdir / "data.csv")
                summaries.append(done["summary"])
                continue
            models = fit_surrogates(
                X, Y, degree=degree, scheduler=sched, mars_params=None if nk is None else {"nk": nk},
                info={"refinement_round": r, "rows": int(X.shape[0])},
            )
            problem = SurrogateProblem(models, wsi_min=wsi_min)
            if rdir is None:
                res = NSGA2Run(problem, seed=seed + r - 1, pop_size=pop_size, n_gen=n_gen, eta_c=scheme.eta_c,
                               eta_m=scheme.eta_m).run()
            else:
                models.save(rdir / "models")
                res = run_scheme(
                    problem, scheme, run_dir, seed=seed + r - 1, pop_size=pop_size, n_gen=n_gen, rig=rig,
                    resume=True, show_progress=show_progress, command="refine",
                )
            Xf = res.front_X
            pred = res.front_objectives
            full = evaluate_designs(Xf, rig, settings, scheduler=sched)
            F = np.column_stack([full[o] for o in OBJECTIVES])
            ok = np.all(np.isfinite(F), axis=1)
            err = pred[ok] - F[ok]
            feasible = F[:, 0] >= wsi_min
            beats = feasible & np.all(F > base_f, axis=1)
            summary = {
                "round": r,
                "rows_fitted": int(X.shape[0]),
                "front": int(Xf.shape[0]),
                "feasible_full": int(feasible.sum()),
                "beat_baseline_full": int(beats.sum()),
                **{f"bias_{o}": float(err[:, j].mean()) if err.size else float("nan") for j, o in enumerate(OBJECTIVES)},
                **{f"rmse_{o}": float(np.sqrt(np.mean(err[:, j] ** 2))) if err.size else float("nan") for j, o in enumerate(OBJECTIVES)},
                "best_gsi_beating_baseline": float(F[beats, 1].max()) if beats.any() else float("nan"),
            }
            X = np.vstack([X, Xf[ok]])
            Y = np.vstack([Y, F[ok]])
            origin = np.concatenate([origin, np.array([f"round_{r}"] * int(ok.sum()), dtype=object)])
            if rdir is not None:
                _write_data(rdir / "data.csv", X, Y, origin)
                write_step(rdir / DONE, config, {"summary": summary}, kind=DONE_FORMAT)
            summaries.append(summary)
            if on_round is not None:
                on_round(summary)
    result = RefinementResult(rounds=summaries, X=X, Y=Y, last_run=run_dir)
    if out is not None:
        write_rounds(result, out)
    return result


def write_rounds(result: RefinementResult, out: str | Path) -> Path:
    """Write ``rounds.csv``: one row per round (the summaries of :class:`RefinementResult`)."""
    return write_csv(Path(out) / "rounds.csv", {k: [s[k] for s in result.rounds] for k in result.rounds[0]})
