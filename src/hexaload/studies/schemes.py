"""Comparison of the weighting schemes: the final fronts (paper Figure 8) and their top-50
means (paper Table 2).

"Top 50" is not defined in the paper. hexaload ranks the points of each scheme's final front
(the feasible non-dominated members of its last population, ``front.csv``) by one of

``ideal-distance`` (default)
    the Euclidean distance to the ideal point in the objective space normalised by the ideal
    and nadir points of the **reference front** (the non-dominated union of all compared
    fronts; SPEC §7's normalisation for the quality indicators): ``z_j = (ideal_j - f_j) /
    (ideal_j - nadir_j)``, ``d = ||z||``. The 50 points nearest the ideal are the scheme's
    best compromise solutions on a yardstick common to all schemes (the same for every scheme,
    it favours none; with equal weights no objective is preferred).
``crowding``
    NSGA-II's own order within the front: crowding distance (pymoo's, on the front's
    objectives), largest first, the boundary points (infinite distance) first, ties by the
    ideal distance. This is the subset NSGA-II's survival would keep, and it spreads over the
    whole front.

A front with fewer than ``n_top`` points contributes all of them (the table says how many).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from hexaload.io.jsonio import dumps
from hexaload.model.vocabulary import GENE_NAMES, INDEX_KEYS, OBJECTIVE_LABELS, OBJECTIVES
from hexaload.optimisation.ranking import RANKINGS, ideal_nadir, rank_front
from hexaload.optimisation.schemes import SCHEMES
from hexaload.paper import TABLE2 as PAPER_TABLE2
from hexaload.plotting.fronts import fronts_figure
from hexaload.runs.mechanism import RunFront, read_run_front
from hexaload.validation import check_int, check_option

__all__ = [
    "TOP_N",
    "Comparison",
    "compare_schemes",
    "comparison_figure",
    "load_and_compare",
    "table2_markdown",
    "table2_rows",
    "unique_labels",
    "write_comparison",
]

#: Size of the elite subset of Table 2 and Figure 8.
TOP_N = 50

_CAPTIONS = {
    "ideal-distance": (
        "the {n} points of each scheme's final feasible non-dominated front nearest to the ideal "
        "point (Euclidean distance, objectives normalised by the ideal and nadir of the non-dominated "
        "union of the compared fronts)"
    ),
    "crowding": (
        "the {n} points of each scheme's final feasible non-dominated front of largest NSGA-II "
        "crowding distance (boundary points first)"
    ),
}


@dataclass(frozen=True)
class Comparison:
    """Result of :func:`compare_schemes`.

    Attributes
    ----------
    fronts : list of RunFront
    top : list of numpy.ndarray of int
        Per front, the indices (into the front) of its top-N subset, best first.
    means : numpy.ndarray, shape (n_runs, 3)
        Mean WSI, GSI, GLI of each top-N subset.
    ideal, nadir : numpy.ndarray, shape (3,)
        Of the reference front (non-dominated union of the fronts).
    n_top : int
    ranking : str
    """

    fronts: list[RunFront]
    top: list[np.ndarray]
    means: np.ndarray
    ideal: np.ndarray
    nadir: np.ndarray
    n_top: int
    ranking: str

    @property
    def caption(self) -> str:
        """How the top-N subset is ranked (for the table and the figure)."""
        return _CAPTIONS[self.ranking].format(n=self.n_top)


def compare_schemes(fronts: list[RunFront], *, n_top: int = TOP_N, ranking: str = "ideal-distance") -> Comparison:
    """Top-N subsets and their means for a list of run fronts (one per scheme, any order)."""
    if not fronts:
        raise ValueError("fronts must hold at least one run front to compare, got none")
    check_int(n_top, "n_top", 1)
    check_option(ranking, "ranking", RANKINGS)
    ideal, nadir = ideal_nadir([f.objectives for f in fronts])
    top = [rank_front(f.objectives, ranking, ideal=ideal, nadir=nadir)[:n_top] for f in fronts]
    means = np.stack([f.objectives[t].mean(axis=0) for f, t in zip(fronts, top, strict=True)])
    return Comparison(fronts, top, means, ideal, nadir, n_top, ranking)


def unique_labels(fronts: list[RunFront]) -> list[str]:
    """The fronts' labels, with the run folder's name added where two share a label."""
    labels = [f.label for f in fronts]
    return [f"{f.label} ({f.run_dir.name})" if labels.count(f.label) > 1 else f.label for f in fronts]


def table2_rows(comp: Comparison) -> dict[str, list[Any]]:
    """Table 2 as columns: ours beside the paper's (NaN where the paper has no row)."""
    labels = unique_labels(comp.fronts)
    cols: dict[str, list[Any]] = {
        "scheme": [f.scheme for f in comp.fronts],
        "label": labels,
        "model": [f.model for f in comp.fronts],
        "seed": [f.seed if f.seed is not None else "" for f in comp.fronts],
        "n_front": [len(f.objectives) for f in comp.fronts],
        "n_top": [len(t) for t in comp.top],
    }
    short = INDEX_KEYS
    for j, o in enumerate(OBJECTIVES):
        cols[f"{short[o]}_top_mean"] = comp.means[:, j].tolist()
    for j, o in enumerate(OBJECTIVES):
        cols[f"paper_{short[o]}_top50"] = [PAPER_TABLE2[f.scheme][j] if f.scheme in PAPER_TABLE2 else float("nan") for f in comp.fronts]
    return cols


def table2_markdown(comp: Comparison) -> str:
    """Table 2 in Markdown with its caption (which says how the top subset is ranked)."""
    from hexaload.io.tables import table_to_markdown

    cols = table2_rows(comp)
    n = comp.n_top
    header = [
        "scheme",
        "front",
        f"WSI top {n} (deg)",
        f"GSI top {n} (kN/µm)",
        f"GLI top {n}",
        "paper WSI",
        "paper GSI",
        "paper GLI",
    ]
    rows = []
    for i in range(len(comp.fronts)):
        rows.append(
            [
                cols["label"][i],
                f"{cols['n_top'][i]} of {cols['n_front'][i]}",
                f"{cols['wsi_top_mean'][i]:.3f}",
                f"{cols['gsi_top_mean'][i]:.4f}",
                f"{cols['gli_top_mean'][i]:.4f}",
                *(("–" if np.isnan(cols[k][i]) else f"{cols[k][i]:g}") for k in ("paper_wsi_top50", "paper_gsi_top50", "paper_gli_top50")),
            ]
        )
    models = sorted({f.model for f in comp.fronts})
    text = (
        f"**Table 2.** Mean WSI, GSI and GLI of the top-{n} subset of each scheme's final front "
        f"(objectives from the {'/'.join(models)} model, as the runs computed them), beside the paper's Table 2. "
        f"Top {n}: {comp.caption}.\n\n"
    )
    text += table_to_markdown(header, rows)
    best = [OBJECTIVE_LABELS[o] + ": " + unique_labels(comp.fronts)[int(np.argmax(comp.means[:, j]))] for j, o in enumerate(OBJECTIVES)]
    text += f"\nHighest top-{n} mean per index — " + "; ".join(best) + ".\n"
    text += (
        f"\nReference front (non-dominated union, {len(comp.fronts)} fronts): ideal "
        + ", ".join(f"{v:.4g}" for v in comp.ideal)
        + "; nadir "
        + ", ".join(f"{v:.4g}" for v in comp.nadir)
        + " (WSI deg, GSI kN/µm, GLI).\n"
    )
    return text


def _sort_key(front: RunFront) -> tuple[int, str]:
    return (SCHEMES.index(front.scheme) if front.scheme in SCHEMES else len(SCHEMES), str(front.run_dir))


def write_comparison(
    comp: Comparison, out_dir: str | Path, *, command: str = "compare-schemes", config: dict[str, Any] | None = None
) -> list[Path]:
    """Write ``table2.csv``, ``table2.md``, ``top_points.csv``, ``figure8.png``, ``run.json``.

    All files are staged and moved into ``out_dir`` together when every one is written.
    """

    from hexaload.io import atomic_write_text, save_figure, staged_dir, write_csv
    from hexaload.runs.metadata import write_run_info

    out_dir = Path(out_dir)
    names = ["table2.csv", "table2.md", "top_points.csv", "figure8.png", "comparison.json", "run.json"]
    with staged_dir(out_dir) as tmp:
        write_csv(tmp / "table2.csv", table2_rows(comp))
        atomic_write_text(tmp / "table2.md", table2_markdown(comp))
        rows: dict[str, list[Any]] = {"label": [], "scheme": [], "rank": [], "individual": []}
        for g in GENE_NAMES:
            rows[g] = []
        for o in OBJECTIVES:
            rows[o] = []
        for label, f, t in zip(unique_labels(comp.fronts), comp.fronts, comp.top, strict=True):
            for r, i in enumerate(t):
                rows["label"].append(label)
                rows["scheme"].append(f.scheme)
                rows["rank"].append(r + 1)
                rows["individual"].append(int(f.individual[i]))
                for j, g in enumerate(GENE_NAMES):
                    rows[g].append(float(f.X[i, j]))
                for j, o in enumerate(OBJECTIVES):
                    rows[o].append(float(f.objectives[i, j]))
        write_csv(tmp / "top_points.csv", rows)
        save_figure(comparison_figure(comp), tmp / "figure8.png")
        summary = {
            "ranking": comp.ranking,
            "caption": comp.caption,
            "n_top": comp.n_top,
            "ideal": dict(zip(OBJECTIVES, comp.ideal.tolist(), strict=True)),
            "nadir": dict(zip(OBJECTIVES, comp.nadir.tolist(), strict=True)),
            "runs": [
                {
                    "run_dir": str(f.run_dir),
                    "scheme": f.scheme,
                    "label": label,
                    "model": f.model,
                    "seed": f.seed,
                    "n_front": len(f.objectives),
                    "n_top": len(t),
                    "top_mean": dict(zip(OBJECTIVES, m.tolist(), strict=True)),
                    "paper_table2": dict(zip(OBJECTIVES, PAPER_TABLE2[f.scheme], strict=True)) if f.scheme in PAPER_TABLE2 else None,
                }
                for label, f, t, m in zip(unique_labels(comp.fronts), comp.fronts, comp.top, comp.means, strict=True)
            ],
        }
        atomic_write_text(tmp / "comparison.json", dumps(summary, indent=2) + "\n")
        write_run_info(tmp, command=command, config=config or {"runs": [str(f.run_dir) for f in comp.fronts]}, seed=None)
    return [out_dir / n for n in names]


def comparison_figure(comp: Comparison, *, title: str = ""):
    """Figure 8 of a comparison (:func:`hexaload.plotting.fronts.fronts_figure`)."""
    return fronts_figure(
        [f.objectives for f in comp.fronts], comp.means, unique_labels(comp.fronts), [f.scheme for f in comp.fronts],
        subset=f"mean of the top {comp.n_top}, {comp.caption}", title=title,
    )


def load_and_compare(run_dirs: list[str | Path], *, n_top: int = TOP_N, ranking: str = "ideal-distance") -> Comparison:
    """Read the run folders (ordered unweighted, gsi, wsi, gli, then others) and compare them."""
    fronts = sorted((read_run_front(d) for d in run_dirs), key=_sort_key)
    return compare_schemes(fronts, n_top=n_top, ranking=ranking)
