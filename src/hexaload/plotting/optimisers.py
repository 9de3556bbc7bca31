"""Figures of the optimiser comparisons: paper Figure A1 (Pareto-front projections per method)
and Figure 7 (single-objective convergence histories).

Arrays in, a matplotlib ``Figure`` out (pyplot imported lazily, the backend never chosen); the
caller saves (``hexaload.io.save_figure``, which closes the figure) or shows it.
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping, Sequence

import numpy as np

__all__ = ["METHOD_COLOURS", "convergence_figure", "projections_figure"]

#: Colours per method name (NSGA-II schemes, reference optimisers, single-objective variants).
METHOD_COLOURS: dict[str, str] = {
    "nsga2-unweighted": "tab:blue",
    "nsga2-gsi": "tab:red",
    "nsga2-wsi": "tab:green",
    "nsga2-gli": "tab:purple",
    "nsga3": "tab:orange",
    "spea2": "tab:brown",
    "moead": "tab:pink",
    "mopso": "tab:cyan",
    "standard": "tab:blue",
    "weighted": "tab:red",
    "sa-sbx": "tab:green",
    "dynamic-pm": "tab:orange",
}


def projections_figure(
    fronts: Mapping[str, np.ndarray],
    reference: np.ndarray,
    pairs: Sequence[tuple[int, int]],
    axis_labels: Sequence[str],
    *,
    method_labels: Mapping[str, str] | None = None,
    notes: Mapping[str, str] | None = None,
    title: str = "",
):
    """Pairwise projections of each method's final non-dominated set (paper Figure A1).

    One row per method (in the order of ``fronts``), one column per pair: the reference front
    in light grey behind the method's set, ``n`` = the number of points of the set.

    Parameters
    ----------
    fronts : mapping of method name to numpy.ndarray, shape (n_i, n_obj)
        Natural-sign objectives of the set shown for each method.
    reference : numpy.ndarray, shape (n_ref, n_obj)
        The reference front (natural sign).
    pairs : sequence of (i, j)
        Objective columns on the x and y axes of each column of panels.
    axis_labels : sequence of str, length n_obj
    method_labels : mapping, optional
        Row titles (default: the method names).
    notes : mapping, optional
        Extra text per method put under ``n`` (e.g. which seed is shown).
    title : str
    """
    import matplotlib.pyplot as plt

    names = list(fronts)
    n_rows, n_cols = max(1, len(names)), max(1, len(pairs))
    fig, axes = plt.subplots(n_rows, n_cols, figsize=(3.6 * n_cols, 2.6 * n_rows), squeeze=False)
    letters = "abcdefghijklmnopqrstuvwxyz"
    ref = np.asarray(reference, dtype=float)
    for r, name in enumerate(names):
        F = np.asarray(fronts[name], dtype=float).reshape(-1, ref.shape[1])
        label = (method_labels or {}).get(name, name)
        colour = METHOD_COLOURS.get(name, "tab:blue")
        for c, (i, j) in enumerate(pairs):
            ax = axes[r, c]
            ax.scatter(ref[:, i], ref[:, j], s=6, color="0.8", lw=0, label="reference front")
            ax.scatter(F[:, i], F[:, j], s=9, color=colour, lw=0, label=label)
            ax.set_xlabel(axis_labels[i], fontsize=8)
            ax.set_ylabel(axis_labels[j], fontsize=8)
            ax.tick_params(labelsize=7)
            ax.set_title(f"({letters[c % 26]}{r + 1}) {label}", fontsize=8)
            text = f"n = {len(F)}"
            if notes and name in notes:
                text += f"\n{notes[name]}"
            ax.text(0.03, 0.04, text, transform=ax.transAxes, fontsize=7, va="bottom",
                    bbox={"boxstyle": "round", "fc": "white", "ec": "0.7", "alpha": 0.8})
    if title:
        fig.suptitle(title, fontsize=10)
        fig.tight_layout(rect=(0, 0, 1, 1 - 0.45 / (2.6 * n_rows)))  # 0.45 in for the title
    else:
        fig.tight_layout()
    return fig


def convergence_figure(
    histories: Mapping[str, Mapping[str, np.ndarray]],
    *,
    task_labels: Mapping[str, str] | None = None,
    method_labels: Mapping[str, str] | None = None,
    n_bars: int = 8,
    title: str = "",
):
    """Mean best-so-far per generation with min–max error bars (paper Figure 7).

    Parameters
    ----------
    histories : mapping task → (mapping method → numpy.ndarray, shape (n_seeds, n_gen))
        Best-so-far value of each seed at each generation (NaN before the first feasible
        design); one panel per task.
    task_labels, method_labels : mapping, optional
        Panel titles / y labels and legend entries.
    n_bars : int
        Number of generations with min–max bars (evenly spaced from a tenth of the window to
        the last generation).
    """
    import matplotlib.pyplot as plt

    tasks = list(histories)
    fig, axes = plt.subplots(1, max(1, len(tasks)), figsize=(5.0 * max(1, len(tasks)), 3.8), squeeze=False)
    for c, task in enumerate(tasks):
        ax = axes[0, c]
        methods = list(histories[task])
        for k, method in enumerate(methods):
            H = np.asarray(histories[task][method], dtype=float)
            if H.ndim != 2 or H.shape[1] == 0:
                continue
            gens = np.arange(1, H.shape[1] + 1)
            with warnings.catch_warnings():  # all-NaN generations (nothing feasible yet)
                warnings.simplefilter("ignore", RuntimeWarning)
                mean = np.nanmean(H, axis=0)
                lo, hi = np.nanmin(H, axis=0), np.nanmax(H, axis=0)
            colour = METHOD_COLOURS.get(method, None)
            label = (method_labels or {}).get(method, method)
            ax.plot(gens, mean, color=colour, lw=1.5, label=label)
            if n_bars > 0:
                # bars from a tenth of the window on (the initial spread would hide everything)
                idx = np.unique(np.linspace(H.shape[1] // 10, H.shape[1] - 1, n_bars).round().astype(int))
                # stagger the bars of the methods slightly so that they do not hide each other
                shift = (k - (len(methods) - 1) / 2) * 0.25 * max(1.0, H.shape[1] / 60)
                ok = np.isfinite(mean[idx])
                ax.errorbar(gens[idx][ok] + shift, mean[idx][ok],
                            yerr=np.vstack([mean[idx] - lo[idx], hi[idx] - mean[idx]])[:, ok],
                            fmt="none", ecolor=colour, elinewidth=1.0, capsize=2.5)
        lab = (task_labels or {}).get(task, task)
        ax.set_title(f"{lab}-oriented task", fontsize=10)
        ax.set_xlabel("generation")
        ax.set_ylabel(f"best {lab}")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="lower right")
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return fig
