"""Figures of the surrogate study: residuals (paper Figure 5), MARS importance (Figure 6), Sobol'.

Arrays in, a matplotlib ``Figure`` out (pyplot imported lazily, the backend never chosen); the
caller saves (``hexaload.io.save_figure``, which closes the figure) or shows it.
"""

from __future__ import annotations

import numpy as np

from hexaload.model.vocabulary import GENE_NAMES, GENE_SYMBOLS, OBJECTIVE_LABELS, OBJECTIVES

__all__ = ["importance_figure", "ranking_figure", "residuals_figure", "sobol_figure"]
_COLOURS = {"wsi_deg": "tab:blue", "gsi_kn_per_um": "tab:orange", "gli": "tab:green"}


def residuals_figure(sample, residuals, stats):
    """Hold-out residuals ``y - ŷ`` per objective over the sample index, with μ and μ ± 1.96σ.

    Parameters
    ----------
    sample : ndarray, shape (n,)
        Sample index of each hold-out row.
    residuals : ndarray, shape (n, 3)
        Residuals in :data:`OBJECTIVES` order.
    stats : dict
        ``stats[objective]`` with ``mean_residual``, ``std_residual``, ``inside_1.96sigma``.
    """
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(
        len(OBJECTIVES), 2, figsize=(10.0, 8.5), gridspec_kw={"width_ratios": [4, 1], "wspace": 0.04, "hspace": 0.45}, sharey="row"
    )
    for j, o in enumerate(OBJECTIVES):
        ax, hx = axes[j]
        r = residuals[:, j]
        mu, sd = stats[o]["mean_residual"], stats[o]["std_residual"]
        ax.scatter(sample, r, s=6, color=_COLOURS[o], alpha=0.7, linewidths=0)
        ax.axhline(mu, color="k", lw=1.2, label=f"mean μ = {mu:.3g}")
        for s in (-1, 1):
            ax.axhline(mu + s * 1.96 * sd, color="tab:red", lw=1.0, ls="--",
                       label="μ ± 1.96σ" if s == 1 else None)  # fmt: skip
        ax.set_ylabel(f"residual {OBJECTIVE_LABELS[o]}")
        ax.set_title(
            f"{OBJECTIVE_LABELS[o]}: σ = {sd:.3g}, {100 * stats[o]['inside_1.96sigma']:.1f} % inside μ ± 1.96σ",
            fontsize=10,
            loc="left",
        )
        ax.legend(loc="upper right", fontsize=8)
        ax.grid(alpha=0.3)
        hx.hist(r, bins=30, orientation="horizontal", color=_COLOURS[o], alpha=0.8)
        hx.axhline(mu, color="k", lw=1.2)
        for s in (-1, 1):
            hx.axhline(mu + s * 1.96 * sd, color="tab:red", lw=1.0, ls="--")
        hx.set_xlabel("count" if j == len(OBJECTIVES) - 1 else "")
        hx.tick_params(labelleft=False)
    axes[-1][0].set_xlabel("hold-out sample index")
    fig.suptitle("Figure 5: hold-out residuals y − ŷ of the MARS surrogates", fontsize=12)
    return fig


def importance_figure(importance, *, criterion: str = "gcv", clipped=None):
    """Grouped bars of the MARS importance of each gene for each objective (paper Figure 6).

    ``importance[objective]`` is a vector over :data:`GENE_NAMES` (earth's ``evimp`` scale,
    largest 100). ``clipped[objective]`` (optional): boolean vector of genes whose negative
    value was set to 0.
    """
    import matplotlib.pyplot as plt

    x = np.arange(len(GENE_NAMES))
    width = 0.8 / len(OBJECTIVES)
    fig, ax = plt.subplots(figsize=(9.0, 4.8))
    for j, o in enumerate(OBJECTIVES):
        v = np.asarray(importance[o], dtype=float)
        bars = ax.bar(x + (j - 1) * width, v, width, label=OBJECTIVE_LABELS[o], color=_COLOURS[o])
        for b, val in zip(bars, v, strict=True):
            ax.annotate(f"{val:.0f}", (b.get_x() + b.get_width() / 2, max(val, 0)), ha="center", va="bottom", fontsize=7,
                        xytext=(0, 1), textcoords="offset points")  # fmt: skip
        if clipped is not None:
            for k in np.flatnonzero(np.asarray(clipped[o], dtype=bool)):
                ax.annotate("→0", (x[k] + (j - 1) * width, 0), ha="center", va="bottom", fontsize=7, color="tab:red")
    ax.set_xticks(x, [f"{GENE_SYMBOLS[g]}\n({g})" for g in GENE_NAMES])
    ax.set_ylabel(f"MARS importance ({criterion}, evimp scale)")
    low = min(0.0, *(float(np.min(importance[o])) for o in OBJECTIVES))
    ax.set_ylim(1.1 * low, 125)
    ax.axhline(0, color="k", lw=0.8)
    ax.legend(loc="upper center", ncol=len(OBJECTIVES), fontsize=9)
    ax.grid(axis="y", alpha=0.3)
    ax.set_title("Figure 6: MARS-based sensitivity of WSI, GSI and GLI to the design genes", fontsize=11)
    return fig


def sobol_figure(sobol):
    """First-order and total Sobol' indices with their confidence intervals, one panel per objective.

    ``sobol[objective]`` has ``S1``, ``S1_conf``, ``ST``, ``ST_conf`` over :data:`GENE_NAMES`.
    """
    import matplotlib.pyplot as plt

    x = np.arange(len(GENE_NAMES))
    fig, axes = plt.subplots(1, len(OBJECTIVES), figsize=(13.0, 4.2), sharey=True)
    for ax, o in zip(axes, OBJECTIVES, strict=True):
        s = sobol[o]
        ax.bar(x - 0.2, s["S1"], 0.4, yerr=s["S1_conf"], capsize=3, label="first order S1", color="tab:gray")
        ax.bar(x + 0.2, s["ST"], 0.4, yerr=s["ST_conf"], capsize=3, label="total ST", color=_COLOURS[o])
        ax.set_xticks(x, [GENE_SYMBOLS[g] for g in GENE_NAMES])
        ax.set_title(OBJECTIVE_LABELS[o])
        ax.grid(axis="y", alpha=0.3)
        ax.legend(fontsize=8)
    axes[0].set_ylabel("Sobol' index of the surrogate")
    fig.suptitle("Sobol' indices of the MARS surrogates over the design box (bars: 95 % confidence)", fontsize=11)
    return fig


def ranking_figure(mars_share, sobol_share):
    """MARS (gcv) share ``m / Σm`` beside the Sobol' total-index share ``ST / ΣST``, per objective.

    Both arguments map objective → vector over :data:`GENE_NAMES`. The rank (1 = most
    important) is written above each bar.
    """
    import matplotlib.pyplot as plt

    x = np.arange(len(GENE_NAMES))
    fig, axes = plt.subplots(1, len(OBJECTIVES), figsize=(13.0, 4.2), sharey=True)
    for ax, o in zip(axes, OBJECTIVES, strict=True):
        for off, vals, label, colour in ((-0.2, mars_share[o], "MARS gcv  m/Σm", "tab:purple"),
                                         (0.2, sobol_share[o], "Sobol' ST/ΣST", "tab:cyan")):  # fmt: skip
            vals = np.asarray(vals, dtype=float)
            bars = ax.bar(x + off, vals, 0.4, label=label, color=colour)
            ranks = _ranks(vals)
            for b, rk in zip(bars, ranks, strict=True):
                ax.annotate(str(rk), (b.get_x() + b.get_width() / 2, b.get_height()), ha="center", va="bottom",
                            fontsize=8, xytext=(0, 1), textcoords="offset points")  # fmt: skip
        ax.set_xticks(x, [GENE_SYMBOLS[g] for g in GENE_NAMES])
        ax.set_title(OBJECTIVE_LABELS[o])
        ax.grid(axis="y", alpha=0.3)
        ax.legend(fontsize=8)
    axes[0].set_ylabel("share of the objective's importance")
    fig.suptitle("Gene rankings: MARS importance against Sobol' total indices (numbers: rank)", fontsize=11)
    return fig


def _ranks(v: np.ndarray) -> list[int]:
    order = np.argsort(-v, kind="stable")
    ranks = np.empty(v.size, dtype=int)
    ranks[order] = np.arange(1, v.size + 1)
    return ranks.tolist()
