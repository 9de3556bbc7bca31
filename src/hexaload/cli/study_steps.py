"""The individual commands with ``--study FILE``: each stage of a design study on its own.

``hexaload design`` runs them all in order; these let a designer run, inspect and redo one stage
at a time (the paper's problem stays the default of every command without ``--study``):

=====================================  ===========================================================
``sample --study F --out S.csv``       LHS over the study's free variables, every index
``fit --study F --train S.csv --out M`` one MARS per objective and constrained index, CV table
``sensitivity --study F --models M``   η per free variable (``M/eta.json``) from the sensitivities
``optimize --study F [--models M]``    NSGA-II on the surrogates (or the full model without M)
``refine --study F --train S.csv``     refinement rounds: fit, optimise, verify, add the front
``select --study F --run RUN``         full-model verification of the front, the study's rule
``campaign plan --selected SEL.json``  the campaign plan of a selected design
=====================================  ===========================================================
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import typer

from hexaload.cli.common import EXIT_NO_FEASIBLE

__all__ = [
    "fit_with_study",
    "optimize_with_study",
    "refine_with_study",
    "sample_with_study",
    "select_with_study",
    "sensitivity_with_study",
]

STUDY_OPTION = typer.Option(
    None, "--study", help="A design study file (or 'paper'): run this stage of `hexaload design` on it."
)


def _load(study: str):
    from hexaload.studies.study_file import load_study

    return load_study(study)


def sample_with_study(study: str, *, n: int | None, seed: int | None, out: Path, scheduler, quiet: bool) -> None:
    """``sample --study``: free variables, fixed genes as constant columns, every index."""
    from hexaload.io import write_csv
    from hexaload.runs.metadata import write_sidecar_info
    from hexaload.studies.design import sample_study, study_table

    st = _load(study)
    X, values = sample_study(st, n=n, seed=seed, scheduler=scheduler, show_progress=not quiet)
    cols = study_table(st.space, X, values, extra={"sample": np.arange(X.shape[0])})
    write_sidecar_info(out, command="sample", seed=st.info.seed if seed is None else seed,
                       config={"study": st.settings_record(), "source": st.source, "n": int(X.shape[0])})
    write_csv(out, cols)
    undefined = int((~np.isfinite(np.column_stack([values[k] for k in st.surrogate_outputs()]))).any(axis=1).sum())
    typer.echo(f"wrote {X.shape[0]} designs of study '{st.info.name}' to {out} ({undefined} with undefined indices)", err=True)


def fit_with_study(study: str, *, train: Path, out: Path, scheduler) -> None:
    """``fit --study``: the study's surrogates on a sample file of ``sample --study``."""
    from hexaload.runs.metadata import write_run_info
    from hexaload.studies.design import fit_study_surrogates, read_study_table

    st = _load(study)
    X, values = read_study_table(train, st.space)
    fit = fit_study_surrogates(st, X, values, scheduler=scheduler, info={"train": str(train)})
    fit.write(out)
    write_run_info(out, command="fit", seed=0, config={"study": st.settings_record(), "train": str(train),
                                                       "cv": fit.cv, "rows_undefined": fit.rows_undefined})
    for name, m in fit.cv.items():
        typer.echo(f"{name:>22}: CV R² {m['r2']:.4f}, NRMSE {m['nrmse']:.4g}")
    typer.echo(f"surrogates of {', '.join(fit.cv)} on {', '.join(st.space.free)} written to {out}", err=True)


def sensitivity_with_study(study: str, *, models: Path, out: Path | None) -> None:
    """``sensitivity --study``: η per free variable from the surrogates' gcv importance."""
    from hexaload.io import atomic_write_text
    from hexaload.io.jsonio import dumps
    from hexaload.studies.design import study_eta
    from hexaload.surrogate.surrogates import SurrogateSet

    st = _load(study)
    sset = SurrogateSet.load(models, inputs=st.space.free, outputs=st.surrogate_outputs())
    importance = {o: np.asarray(m.importance("gcv"), dtype=float) for o, m in sset.models.items()}
    eta, doc = study_eta(st, importance)
    target = (models if out is None else out) / "eta.json"
    atomic_write_text(target, dumps(doc, indent=2) + "\n")
    typer.echo("eta per free variable: " + ", ".join(f"{v} {e:.4g}" for v, e in zip(st.space.free, eta, strict=True)))
    typer.echo(f"written to {target}", err=True)


def _study_eta_file(path: Path, free: tuple[str, ...]) -> np.ndarray:
    from hexaload.io.jsonio import read_json

    doc = read_json(path, missing=f"eta file {path} not found")
    if not isinstance(doc, dict) or doc.get("variables") != list(free):
        raise ValueError(f"{path}: not the eta of this study's free variables {list(free)} (write it with "
                         "`hexaload sensitivity --study`)")
    eta = np.asarray(doc.get("eta"), dtype=float)
    if eta.shape != (len(free),) or not np.all(np.isfinite(eta)) or np.any(eta < 0):
        raise ValueError(f"{path}: eta must be {len(free)} finite values >= 0")
    return eta


def optimize_with_study(study: str, *, models: Path | None, eta: Path | None, seed: int, out: Path, pop: int | None,
                        gen: int | None, scheduler, resume: bool, quiet: bool, checkpoint_seconds: float) -> None:
    """``optimize --study``: NSGA-II on the study's surrogates (``models``) or its full model."""
    from hexaload.runs.nsga2 import run_nsga2
    from hexaload.studies.design import study_eta, study_problem
    from hexaload.surrogate.surrogates import SurrogateSet

    st = _load(study)
    sset = None if models is None else SurrogateSet.load(models, inputs=st.space.free, outputs=st.surrogate_outputs())
    if eta is None and models is not None and (models / "eta.json").is_file():
        eta = models / "eta.json"
    if eta is not None:
        eta_vec = _study_eta_file(eta, st.space.free)
    else:
        importance = None if sset is None else {o: np.asarray(m.importance("gcv"), dtype=float) for o, m in sset.models.items()}
        eta_vec, _ = study_eta(st, importance)
    problem = study_problem(st, sset, scheduler=scheduler)
    pop = st.search.pop if pop is None else pop
    gen = st.search.gen if gen is None else gen
    res = run_nsga2(problem, out, seed=seed, pop_size=pop, n_gen=gen, eta_c=eta_vec, eta_m=eta_vec, resume=resume,
                    show_progress=not quiet, command="optimize", checkpoint_seconds=checkpoint_seconds,
                    extra_config={"kind": "hexaload.design-study", "study": st.info.name, "model": problem.source,
                                  "source": st.source})
    feasible = int((res.CV[res.front] <= 0).sum())
    typer.echo(f"{len(res.front)} front points ({feasible} feasible by the {problem.source} model); {res.n_eval} "
               f"evaluations; written to {out}")


def refine_with_study(study: str, *, train: Path, out: Path, rounds: int | None, seed: int | None, scheduler,
                      quiet: bool) -> None:
    """``refine --study``: the optimisation rounds of a study on a sample file."""
    from hexaload.runs.metadata import write_run_info
    from hexaload.studies.design import optimisation_rounds, read_study_table

    st = _load(study)
    X, values = read_study_table(train, st.space)
    write_run_info(out, command="refine", seed=st.info.seed if seed is None else seed,
                   config={"study": st.settings_record(), "train": str(train), "rounds": rounds})
    res = optimisation_rounds(st, X, values, out, rounds=rounds, seed=seed, scheduler=scheduler, show_progress=not quiet,
                              command="refine")
    for r in res["rounds"]:
        typer.echo(f"round {r['round']}: {r['rows_fitted']} rows fitted, front {r['front']}, "
                   f"{r['meet_all_constraints_full']} meet every constraint under the full model")
    typer.echo(f"written to {out} (last round: {out / ('round_' + str(res['last_round']))})", err=True)


def select_with_study(study: str, *, run: Path, out: Path, scheduler) -> int:
    """``select --study``: the run's final front by the full model, the study's rule; returns the exit code."""
    from hexaload.io import atomic_write_text, write_csv
    from hexaload.io.jsonio import dumps
    from hexaload.optimisation.design_problem import evaluate_space
    from hexaload.runs.fronts import read_front
    from hexaload.runs.metadata import read_run_info, write_run_info
    from hexaload.studies.design import selection_document, study_table, verify_designs

    st = _load(study)
    info = read_run_info(run)
    labels = info.get("config", {}).get("labels", {})
    if labels.get("variables") != list(st.space.free):
        raise ValueError(f"{run}: a run over {labels.get('variables')}, not this study's free variables {list(st.space.free)}")
    front_path = run / "front.csv"
    if not front_path.is_file():
        raise ValueError(f"{run}: no front.csv (the run has not finished; resume it: resume=True)")
    table = read_front(front_path, st.space.free, labels.get("objectives", []))
    X = table.X
    values = evaluate_space(st.space, X, scheduler=scheduler)
    ver = verify_designs(st, values)
    doc = selection_document(st, X, values)
    cols = study_table(st.space, X, values, extra={"front_index": np.arange(len(X))})
    for label, m in ver.met.items():
        cols[f"meets: {label}"] = m.tolist()
    cols["meets_all"] = ver.feasible.tolist()
    write_csv(out / "front_full.csv", cols)
    atomic_write_text(out / "selected.json", dumps(doc, indent=2) + "\n")
    write_run_info(out, command="select", seed=None, config={"study": st.settings_record(), "run": str(run)})
    if doc["status"] != "selected":
        typer.echo(f"no front point meets every constraint under the full model; most often violated: "
                   f"{doc['most_violated_constraint']}; written to {out}", err=True)
        return EXIT_NO_FEASIBLE
    typer.echo(f"selected ({doc['rule']}): " + ", ".join(f"{k} {v:.4g}" for k, v in doc["variables"].items())
               + f"; {int(ver.feasible.sum())} of {len(X)} front points meet every constraint; written to {out}")
    return 0
