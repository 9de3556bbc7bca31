"""``hexaload sensitivity``: MARS importance (Figure 6), eta.json (Eq. 22) and Sobol' indices."""

from __future__ import annotations

from pathlib import Path

import typer


def register(app: typer.Typer) -> None:
    @app.command("sensitivity")
    def sensitivity(
        study: str | None = typer.Option(None, "--study", help="A design study file (or 'paper'): eta per free variable of its surrogates."),
        models: Path = typer.Option(..., "--models", help="Surrogate folder written by `hexaload fit`."),
        out: Path | None = typer.Option(None, "--out", "-o", help="Output folder (default: MODELS itself, where optimize looks for eta.json)."),
        normalisation: str = typer.Option(
            "sum", "--normalisation", help="eta rule: sum (paper: sum eta = c), mean (mean eta = c) or max (max eta = c)."
        ),
        floor: float | None = typer.Option(None, "--floor", help="Lower bound of every eta (applied last)."),
        c: float = typer.Option(20.0, "--c", help="Scale c of eta = c * w (paper: 20)."),
        sobol_n: int = typer.Option(4096, "--sobol-n", help="Sobol' base samples N (power of two; N*7 model runs)."),
        seed: int = typer.Option(0, "--seed", help="Seed of the Sobol' sampling and bootstrap (>= 0)."),
    ) -> None:
        """Gene importance per objective from the MARS surrogates, the eta vectors, and Sobol' indices."""
        from hexaload.cli.common import guard_output

        if study is not None:
            from hexaload.cli.study_steps import sensitivity_with_study

            target = models if out is None else out
            guard_output(target, kind="sensitivity", inputs={"models": models} if out is not None else {},
                         may_write_into=("fit",))
            sensitivity_with_study(study, models=models, out=out)
            return
        from hexaload.model.vocabulary import GENE_SYMBOLS as GENE_LABELS
        from hexaload.model.vocabulary import OBJECTIVE_LABELS, OBJECTIVES
        from hexaload.studies.sensitivity import run_sensitivity
        from hexaload.surrogate.sensitivity import ETA_KEYS

        if out is None or out.absolute() == models.absolute():  # eta.json beside the models, where optimize looks
            # its own files beside the models (eta.json, importance.csv, ...), never the models themselves
            guard_output(models, kind="sensitivity", may_write_into=("fit",))
        else:
            guard_output(out, kind="sensitivity", inputs={"models": models})
        rep = run_sensitivity(models, out, c=c, normalisation=normalisation, floor=floor, sobol_n=sobol_n, seed=seed)
        for o in OBJECTIVES:
            eta = rep.eta["eta"][ETA_KEYS[o]]
            top_m = ", ".join(GENE_LABELS[g] for g in rep.rankings[o]["mars_gcv"][:3])
            top_s = ", ".join(GENE_LABELS[g] for g in rep.rankings[o]["sobol_st"][:3])
            typer.echo(
                f"{OBJECTIVE_LABELS[o]:>12}: eta [{', '.join(f'{v:.3f}' for v in eta)}] | "
                f"top 3 MARS: {top_m} | Sobol' ST: {top_s}"
            )
        clipped = {o: [g for g, f in zip(rep.importance[o]["gcv"], rep.clipped[o], strict=True) if f] for o in OBJECTIVES}
        if any(clipped.values()):
            typer.echo("negative gcv importances were clipped at 0 (see importance.csv)", err=True)
        typer.echo(f"wrote eta.json, Figure 6 and the Sobol' comparison to {rep.out}", err=True)
