"""``hexaload optimize``: NSGA-II with a weighting scheme on the surrogate or the full model."""

from __future__ import annotations

import sys
from pathlib import Path

import typer

from hexaload.cli.common import (
    DASHBOARD_OPTION,
    JOBS_OPTION,
    QUIET_OPTION,
    RIG_OPTION,
    SCHEDULER_FILE_OPTION,
    SCHEDULER_OPTION,
    guard_output,
    load_rig,
    open_scheduler,
)
from hexaload.cli.study_steps import STUDY_OPTION


def register(app: typer.Typer) -> None:
    @app.command("optimize")
    def optimize(
        study: str | None = STUDY_OPTION,
        scheme: str = typer.Option("gsi", "--scheme", help="Weighting scheme: unweighted, gsi, wsi or gli."),
        model: str = typer.Option("surrogate", "--model", help="Objectives from the 'surrogate' or the 'full' model."),
        seed: int = typer.Option(..., "--seed", min=0, help="Seed of the algorithm's generator."),
        out: Path = typer.Option(..., "--out", help="Run folder (created; checkpointed as it runs)."),
        pop: int = typer.Option(200, "--pop", min=2, help="Population size."),
        gen: int = typer.Option(100, "--gen", min=1, help="Generations (1 = the initial population)."),
        models: Path | None = typer.Option(
            None, "--models", help="Surrogate folder (written by `hexaload fit`); needed for --model surrogate."
        ),
        eta: Path | None = typer.Option(
            None, "--eta", help="eta.json of the weighted schemes (default: MODELS/eta.json if present)."
        ),
        rig: Path | None = RIG_OPTION,
        jobs: int = JOBS_OPTION,
        scheduler: str | None = SCHEDULER_OPTION,
        scheduler_file: Path | None = SCHEDULER_FILE_OPTION,
        dashboard: bool = DASHBOARD_OPTION,
        resume: bool = typer.Option(False, "--resume", help="Continue the run checkpointed in --out."),
        checkpoint_every: float = typer.Option(
            2.0, "--checkpoint-every", help="Longest time between two checkpoints, s (0: every generation)."
        ),
        wsi_min: float = typer.Option(25.0, "--wsi-min", help="Constraint WSI >= this, deg."),
        quiet: bool = QUIET_OPTION,
    ) -> None:
        """Maximise WSI, GSI and GLI subject to WSI >= --wsi-min (paper §3.3).

        SBX and polynomial mutation use the scheme's per-gene distribution indices.
        """
        from hexaload.optimisation.problem import MODEL_SOURCES, default_eta_file, load_surrogates, make_problem
        from hexaload.optimisation.schemes import load_scheme
        from hexaload.runs.mechanism import run_scheme
        from hexaload.validation import check_option

        if study is not None:
            from hexaload.cli.study_steps import optimize_with_study
            from hexaload.studies.study_file import BUILTIN_STUDIES

            guard_output(out, kind="optimize", inputs={"models": models, "eta_file": eta, **({} if study in BUILTIN_STUDIES else {"study": Path(study)})})
            with open_scheduler(scheduler, scheduler_file, jobs, dashboard=dashboard) as sched:
                optimize_with_study(study, models=models if model == "surrogate" else None, eta=eta, seed=seed,
                                    out=out, pop=pop, gen=gen, scheduler=sched, resume=resume, quiet=quiet,
                                    checkpoint_seconds=checkpoint_every)
            return
        check_option(model, "model", MODEL_SOURCES)
        guard_output(out, kind="optimize", inputs={"models": models, "eta_file": eta, "rig": rig})
        the_rig = load_rig(rig)
        the_scheme = load_scheme(scheme, default_eta_file(models, eta))
        surrogates = load_surrogates(models) if model == "surrogate" else None
        sched = open_scheduler(scheduler, scheduler_file, jobs, dashboard=dashboard)
        problem = make_problem(model, surrogates=surrogates, rig=the_rig, scheduler=sched, wsi_min=wsi_min)

        lines = not quiet and not sys.stderr.isatty()

        def report(r) -> None:
            if not lines:
                return
            obj = r.objectives
            feas = r.CV <= 0
            best = " ".join(
                f"{name} {obj[feas, j].max():.4g}" if feas.any() else f"{name} -"
                for j, name in enumerate(("WSI", "GSI", "GLI"))
            )
            typer.echo(
                f"generation {r.generation}/{r.n_gen}  evaluations {r.n_eval}  feasible {int(feas.sum())}/{len(feas)}  best {best}",
                err=True,
            )

        eta_text = ", ".join(f"{v:.4g}" for v in the_scheme.eta)
        typer.echo(
            f"optimize: scheme {the_scheme.label} (eta {eta_text}; from {the_scheme.source}), model {model}, "
            f"pop {pop} x gen {gen}, seed {seed}" + (", resuming" if resume else ""),
            err=True,
        )
        with sched:  # one warm pool for the whole run (a surrogate run evaluates in this process)
            result = run_scheme(
                problem,
                the_scheme,
                out,
                seed=seed,
                pop_size=pop,
                n_gen=gen,
                rig=the_rig,
                resume=resume,
                callback=report,
                show_progress=not quiet,
                checkpoint_seconds=checkpoint_every,
            )
        front = result.front_objectives
        feasible = bool((result.CV[result.front] <= 0).all()) if len(result.front) else False
        msg = f"{len(result.front)} {'feasible ' if feasible else 'INFEASIBLE '}front points"
        if feasible:
            msg += (
                f"; WSI {front[:, 0].min():.2f}-{front[:, 0].max():.2f} deg, GSI {front[:, 1].min():.4f}-"
                f"{front[:, 1].max():.4f} kN/um, GLI {front[:, 2].min():.3f}-{front[:, 2].max():.3f}"
            )
        if getattr(problem, "n_nan", 0):
            msg += f"; {problem.n_nan} designs without a home pose (objectives set to 0)"
        typer.echo(f"{msg}; {result.n_eval} evaluations; written to {out}")
