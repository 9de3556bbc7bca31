"""Sensitivity study of a surrogate folder: MARS importance (Figure 6), η (Eq. 22), Sobol'.

Compute step :func:`sensitivity_study` (in memory), writer :func:`write_sensitivity`, and
:func:`run_sensitivity` doing both (what ``hexaload sensitivity`` calls). The quantities and
their definitions are :mod:`hexaload.surrogate.sensitivity` and :mod:`hexaload.surrogate.eta`.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from hexaload.io import atomic_write_text, save_figure, staged_dir, table_to_markdown, write_csv
from hexaload.io.jsonio import dumps
from hexaload.model.vocabulary import GENE_NAMES, GENE_SYMBOLS, OBJECTIVE_LABELS, OBJECTIVES
from hexaload.runs.metadata import write_run_info
from hexaload.surrogate.eta import eta_document, eta_from_sensitivity
from hexaload.surrogate.sensitivity import (
    ETA_KEYS,
    check_eta_args,
    check_sobol_args,
    mars_importance,
    positive_share,
    rank_genes,
    sensitivity_vectors,
    sobol_indices,
)
from hexaload.surrogate.surrogates import SurrogateSet

__all__ = ["SensitivityReport", "rankings_markdown", "run_sensitivity", "sensitivity_study", "write_sensitivity"]


@dataclass
class SensitivityReport:
    """What :func:`sensitivity_study` computed (:func:`write_sensitivity` writes all of it).

    Attributes
    ----------
    importance : dict objective → dict criterion → numpy.ndarray, shape (5,)
        MARS ``evimp`` (gcv, rss, nsubsets).
    sensitivity : dict objective → numpy.ndarray, shape (5,)
        The gcv importance with negatives clipped at 0 (``m`` of Eq. 22).
    clipped : dict objective → numpy.ndarray of bool, shape (5,)
    eta : dict
        The content of ``eta.json`` (:func:`hexaload.surrogate.eta.eta_document`).
    sobol : dict objective → dict → numpy.ndarray, shape (5,)
        S1, S1_conf, ST, ST_conf.
    rankings : dict objective → dict → list of str
    settings : dict
        The inputs (models folder, c, normalisation, floor, Sobol' settings, seed).
    models_info : dict
        The surrogate set's provenance.
    out : pathlib.Path or None
        The folder written by :func:`run_sensitivity` (None before writing).
    """

    importance: dict[str, dict[str, np.ndarray]]
    sensitivity: dict[str, np.ndarray]
    clipped: dict[str, np.ndarray]
    eta: dict[str, Any]
    sobol: dict[str, dict[str, np.ndarray]]
    rankings: dict[str, dict[str, list[str]]]
    settings: dict[str, Any] = field(default_factory=dict)
    models_info: dict[str, Any] = field(default_factory=dict)
    out: Path | None = None

    def figures(self) -> dict[str, Any]:
        """File name → figure: Figure 6 (MARS importance), the Sobol' indices, the ranking comparison."""
        from hexaload.plotting.surrogate import importance_figure, ranking_figure, sobol_figure

        imp, m, sob = self.importance, self.sensitivity, self.sobol
        return {
            "figure6_importance.png": importance_figure({o: imp[o]["gcv"] for o in OBJECTIVES}, clipped=self.clipped),
            "sobol_indices.png": sobol_figure(sob),
            "ranking_comparison.png": ranking_figure({o: m[o] / m[o].sum() for o in OBJECTIVES},
                                                     {o: positive_share(sob[o]["ST"]) for o in OBJECTIVES}),
        }


def rankings_markdown(importance, sobol, sensitivity) -> str:
    """Markdown: per objective, genes by rank under MARS gcv, Sobol' ST and Sobol' S1."""
    parts = ["Gene rankings (1 = most important): MARS evimp gcv (negatives clipped at 0) against Sobol' "
             "indices of the same surrogate\n"]  # fmt: skip
    for o in OBJECTIVES:
        m = sensitivity[o]
        w = m / m.sum()
        st, s1 = sobol[o]["ST"], sobol[o]["S1"]
        stc, s1c = sobol[o]["ST_conf"], sobol[o]["S1_conf"]
        rows = []
        for r, (a, b, c) in enumerate(zip(rank_genes(m), rank_genes(st), rank_genes(s1), strict=True), start=1):
            ia, ib, ic = (GENE_NAMES.index(g) for g in (a, b, c))
            rows.append([
                r, f"{GENE_SYMBOLS[a]} ({m[ia]:.1f}, w {w[ia]:.3f})", f"{GENE_SYMBOLS[b]} ({st[ib]:.3f} ± {stc[ib]:.3f})",
                f"{GENE_SYMBOLS[c]} ({s1[ic]:.3f} ± {s1c[ic]:.3f})",
            ])  # fmt: skip
        agree = "same" if rank_genes(m)[:3] == rank_genes(st)[:3] else "different"
        parts.append(f"### {OBJECTIVE_LABELS[o]} (top 3 {agree})\n")
        parts.append(table_to_markdown(["rank", "MARS gcv (m, w)", "Sobol' ST (± CI)", "Sobol' S1 (± CI)"], rows))
    return "\n".join(parts)


def sensitivity_study(
    models: SurrogateSet | str | Path,
    *,
    c: float = 20.0,
    normalisation: str = "sum",
    floor: float | None = None,
    sobol_n: int = 4096,
    seed: int = 0,
    num_resamples: int = 200,
) -> SensitivityReport:
    """MARS importance, η and Sobol' indices of a surrogate set (or of the folder holding one)."""
    check_eta_args(c, normalisation, floor)
    check_sobol_args(sobol_n, seed, num_resamples, name="sobol_n")
    source = None
    if not isinstance(models, SurrogateSet):
        source = Path(models)
        models = SurrogateSet.load(source)
    imp = mars_importance(models)
    m, clipped = sensitivity_vectors(imp, "gcv")
    for o in OBJECTIVES:  # validates the vectors now (the document repeats the computation)
        eta_from_sensitivity(m[o], c=c, normalisation=normalisation, floor=floor)
    sob = sobol_indices(models, n_base=sobol_n, seed=seed, num_resamples=num_resamples)
    ranks = {o: {"mars_gcv": rank_genes(m[o]), "sobol_st": rank_genes(sob[o]["ST"]), "sobol_s1": rank_genes(sob[o]["S1"])}
             for o in OBJECTIVES}  # fmt: skip
    doc = eta_document({ETA_KEYS[o]: m[o] for o in OBJECTIVES}, c=c, normalisation=normalisation, floor=floor,
                       criterion="gcv")  # fmt: skip
    settings = {"models": None if source is None else str(source), "c": c, "normalisation": normalisation,
                "floor": floor, "sobol_n": sobol_n, "seed": seed, "num_resamples": num_resamples}
    return SensitivityReport(imp, m, clipped, doc, sob, ranks, settings, dict(models.info))


def write_sensitivity(
    report: SensitivityReport, out: str | Path, *, command: str = "sensitivity", info_name: str = "run.json"
) -> Path:
    """Write ``eta.json``, ``importance.csv``, ``sobol.csv``, ``rankings.md``, the three figures
    and the metadata ``info_name`` into ``out`` (staged, moved in together at the end)."""
    imp, m, clipped, sob, doc, st = report.importance, report.sensitivity, report.clipped, report.sobol, report.eta, report.settings
    etas = {o: np.asarray(doc["eta"][ETA_KEYS[o]], dtype=float) for o in OBJECTIVES}
    with staged_dir(out) as tmp:
        atomic_write_text(tmp / "eta.json", dumps(doc, indent=2) + "\n")
        rows: dict[str, list[Any]] = {k: [] for k in ("objective", "gene", "gcv", "rss", "nsubsets", "m", "clipped",
                                                        "w", "eta", "S1", "S1_conf", "ST", "ST_conf")}  # fmt: skip
        for o in OBJECTIVES:
            w = m[o] / m[o].sum()
            for k, g in enumerate(GENE_NAMES):
                vals = [o, g, imp[o]["gcv"][k], imp[o]["rss"][k], int(imp[o]["nsubsets"][k]), m[o][k],
                        bool(clipped[o][k]), w[k], etas[o][k], *(sob[o][s][k] for s in ("S1", "S1_conf", "ST", "ST_conf"))]  # fmt: skip
                for key, v in zip(rows, vals, strict=True):
                    rows[key].append(v)
        write_csv(tmp / "importance.csv", {k: v for k, v in rows.items() if k not in ("S1", "S1_conf", "ST", "ST_conf")})
        write_csv(tmp / "sobol.csv", {k: rows[k] for k in ("objective", "gene", "S1", "S1_conf", "ST", "ST_conf", "m", "w")})
        atomic_write_text(tmp / "rankings.md", rankings_markdown(imp, sob, m))
        for name, fig in report.figures().items():
            save_figure(fig, tmp / name)
        sobol_n, num_resamples = st["sobol_n"], st["num_resamples"]
        config = {
            "models": st["models"], "models_info": report.models_info, "c": st["c"], "normalisation": st["normalisation"],
            "floor": st["floor"], "criterion": "gcv", "evimp_sqrt": True,
            "clipped_negative_gcv": {o: [g for g, f in zip(GENE_NAMES, clipped[o], strict=True) if f] for o in OBJECTIVES},
            "sobol": {"n_base": sobol_n, "model_runs": sobol_n * (len(GENE_NAMES) + 2), "num_resamples": num_resamples,
                      "conf_level": 0.95, "calc_second_order": False, "sampler": "SALib.sample.sobol (scrambled)"},
            "eta": doc["eta"], "rankings": report.rankings,
        }  # fmt: skip
        write_run_info(tmp, command=command, config=config, seed=st["seed"], filename=info_name)
    return Path(out)


def run_sensitivity(
    models_dir: str | Path,
    out: str | Path | None = None,
    *,
    c: float = 20.0,
    normalisation: str = "sum",
    floor: float | None = None,
    sobol_n: int = 4096,
    seed: int = 0,
    num_resamples: int = 200,
    command: str = "sensitivity",
) -> SensitivityReport:
    """MARS importance, η and Sobol' indices of a surrogate folder; write the output folder.

    ``out`` (default ``models_dir`` itself, where ``hexaload optimize`` looks for ``eta.json``)
    gets ``eta.json``, ``importance.csv``, ``figure6_importance.png``, ``sobol.csv``,
    ``sobol_indices.png``, ``rankings.md``, ``ranking_comparison.png`` and the metadata
    ``run.json`` (``sensitivity.run.json`` when ``out`` is the models folder, beside the fit's
    ``run.json``).
    """
    models_dir = Path(models_dir)
    out = models_dir if out is None else Path(out)
    # into the models folder (the default, where `hexaload optimize` looks for eta.json)
    # the metadata must not replace the fit's run.json
    info_name = "sensitivity.run.json" if out.absolute() == models_dir.absolute() else "run.json"
    report = sensitivity_study(models_dir, c=c, normalisation=normalisation, floor=floor, sobol_n=sobol_n, seed=seed,
                               num_resamples=num_resamples)
    write_sensitivity(report, out, command=command, info_name=info_name)
    return dataclasses.replace(report, out=out)
