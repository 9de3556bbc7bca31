"""Figures of the multi-objective study: scheme fronts (paper Figure 8) and the surrogate
validation on the Pareto region (paper Figure 9).

Arrays in, a matplotlib ``Figure`` out (pyplot imported lazily; the backend is never chosen
here). The caller saves (``hexaload.io.save_figure``, which closes the figure) or shows it.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from hexaload.model.vocabulary import OBJECTIVE_LABELS, OBJECTIVES

__all__ = ["SCHEME_STYLE", "fronts_figure", "validation_figure"]

#: Colour and marker of each scheme.
SCHEME_STYLE: dict[str, tuple[str, str]] = {
    "unweighted": ("tab:gray", "o"),
    "gsi": ("tab:red", "s"),
    "wsi": ("tab:blue", "^"),
    "gli": ("tab:green", "D"),
}
_EXTRA = [("tab:purple", "v"), ("tab:orange", "P"), ("tab:brown", "X"), ("tab:pink", "*"), ("tab:olive", "h")]
_AXES = tuple(OBJECTIVE_LABELS[o] for o in OBJECTIVES)


def _styles(schemes: Sequence[str]) -> list[tuple[str, str]]:
    out, k, used = [], 0, set()
    for scheme in schemes:
        if scheme in SCHEME_STYLE and scheme not in used:
            out.append(SCHEME_STYLE[scheme])
            used.add(scheme)
        else:
            out.append(_EXTRA[k % len(_EXTRA)])
            k += 1
    return out


def fronts_figure(
    fronts: Sequence[np.ndarray],
    means: np.ndarray,
    labels: Sequence[str],
    schemes: Sequence[str],
    *,
    subset: str = "",
    title: str = "",
):
    """Final fronts of the compared runs in 3-D objective space and its three 2-D projections.

    Parameters
    ----------
    fronts : sequence of numpy.ndarray, each shape (n_k, 3)
        WSI, GSI, GLI of each run's feasible non-dominated points (small markers).
    means : numpy.ndarray, shape (n_runs, 3)
        Mean of each run's top-N subset (large filled markers with a black edge).
    labels : sequence of str
        Legend label of each run.
    schemes : sequence of str
        Scheme of each run (its colour and marker, :data:`SCHEME_STYLE`).
    subset : str
        What the large markers are (``"mean of the top 50, ..."``), for the title.
    title : str

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib.pyplot as plt

    styles = _styles(schemes)
    fig = plt.figure(figsize=(12.0, 10.0))
    ax3 = fig.add_subplot(2, 2, 1, projection="3d")
    for F, (c, m), lab in zip(fronts, styles, labels, strict=True):
        ax3.scatter(F[:, 0], F[:, 1], F[:, 2], s=8, c=c, marker=m, alpha=0.45, depthshade=False, label=lab)
    for mean, (c, m) in zip(means, styles, strict=True):
        ax3.scatter([mean[0]], [mean[1]], [mean[2]], s=220, c=c, marker=m, edgecolors="k", linewidths=1.2, depthshade=False)
    ax3.set_xlabel(_AXES[0])
    ax3.set_ylabel(_AXES[1])
    ax3.set_zlabel(_AXES[2])
    ax3.view_init(elev=22, azim=-58)
    ax3.set_title("final fronts, 3-D objective space", fontsize=10)
    for k, (a, b) in enumerate(((0, 1), (0, 2), (1, 2))):
        ax = fig.add_subplot(2, 2, k + 2)
        for F, (c, m), lab in zip(fronts, styles, labels, strict=True):
            ax.scatter(F[:, a], F[:, b], s=10, c=c, marker=m, alpha=0.45, label=lab)
        for mean, (c, m) in zip(means, styles, strict=True):
            ax.scatter([mean[a]], [mean[b]], s=220, c=c, marker=m, edgecolors="k", linewidths=1.2, zorder=5)
        ax.set_xlabel(_AXES[a])
        ax.set_ylabel(_AXES[b])
        ax.grid(True, alpha=0.3)
        if k == 0:
            ax.legend(fontsize=8, loc="best")
    ttl = "Final non-dominated sets of the weighting schemes" + (f" — {title}" if title else "")
    if subset:
        ttl += f"\nlarge filled markers: {subset}"
    fig.suptitle(_wrap(ttl, 120), fontsize=10)
    fig.tight_layout(rect=(0, 0, 1, 0.95))
    return fig


def _wrap(text: str, width: int) -> str:
    import textwrap

    return "\n".join(textwrap.fill(line, width) for line in text.split("\n"))


def validation_figure(pred: np.ndarray, full: np.ndarray, stats: dict, *, what: str = "MARS", title: str = ""):
    """Predicted against full-model indices of the validation points, one panel per index.

    Parameters
    ----------
    pred, full : numpy.ndarray, shape (n, 3)
        Run-model (surrogate) and full-model WSI, GSI, GLI.
    stats : dict
        Per objective name (``wsi_deg, gsi_kn_per_um, gli``): ``r2, bias, rmse,
        mean_rel_error_pct`` (see :func:`hexaload.studies.selection.validation_stats`).
    what : str
        Name of the predicting model in the labels.
    """
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(14.0, 4.6))
    for j, (ax, o) in enumerate(zip(axes, OBJECTIVES, strict=True)):
        x, y = full[:, j], pred[:, j]
        ax.scatter(x, y, s=22, c="tab:blue", edgecolors="k", linewidths=0.4, alpha=0.8)
        lo = float(min(x.min(), y.min()))
        hi = float(max(x.max(), y.max()))
        pad = 0.05 * (hi - lo) if hi > lo else max(abs(hi), 1.0) * 0.01
        ax.plot([lo - pad, hi + pad], [lo - pad, hi + pad], "k--", lw=1.0, label="y = x")
        ax.set_xlim(lo - pad, hi + pad)
        ax.set_ylim(lo - pad, hi + pad)
        ax.set_aspect("equal", adjustable="box")
        ax.set_xlabel(f"{_AXES[j]}, full model")
        ax.set_ylabel(f"{_AXES[j]}, {what}")
        s = stats[o]
        r2 = "n/a" if not np.isfinite(s["r2"]) else f"{s['r2']:.3f}"
        ax.text(
            0.04,
            0.96,
            f"R² = {r2}\nbias = {s['bias']:.3g}\nRMSE = {s['rmse']:.3g}\nmean rel. error = {s['mean_rel_error_pct']:.2f} %",
            transform=ax.transAxes,
            va="top",
            fontsize=9,
            bbox={"boxstyle": "round", "fc": "white", "ec": "0.7"},
        )
        ax.grid(True, alpha=0.3)
        ax.legend(loc="lower right", fontsize=8)
    ttl = f"Local validation on {len(full)} Pareto-region points: {what} against the full model"
    fig.suptitle(ttl + (f" — {title}" if title else ""), fontsize=10)
    fig.tight_layout(rect=(0, 0, 1, 0.93))
    return fig
