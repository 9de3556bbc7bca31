"""Figures of the loaded-pose campaign (paper Figure 13).

Arrays in, a matplotlib ``Figure`` out (pyplot imported lazily, the backend never chosen).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

__all__ = ["figure13"]


def _panel(ax, k, err, mm, *, unit: str, label: str, window: int, paper_rmse: float, paper_max: float, per_pass: int, n_total: int):
    rmse = float(np.sqrt(np.mean(err**2)))
    imax = int(np.argmax(err))
    ax.plot(k, err, lw=0.8, marker="o", ms=2.5, color="tab:blue", label=label)
    ax.plot(k, mm, lw=1.6, color="tab:orange", label=f"moving mean (window {window})")
    ax.axhline(rmse, color="tab:red", ls="--", lw=1.0, label=f"RMSE {rmse:.4g} {unit}")
    ax.plot([k[imax]], [err[imax]], marker="v", color="k", ms=7, ls="none", label=f"max {err[imax]:.4g} {unit} (condition {k[imax]})")
    ax.axhline(paper_rmse, color="0.5", ls=":", lw=1.0, label=f"paper RMSE {paper_rmse:g} {unit} (max {paper_max:g})")
    for b in range(per_pass, n_total, per_pass):
        ax.axvline(b + 0.5, color="0.6", lw=0.8, ls="-.")
    ax.set_ylabel(f"{label} ({unit})")
    top = max(float(err[imax]), paper_rmse)
    ax.set_ylim(0, 1.5 * top if top > 0 else 1.0)  # head room for the legend
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="upper right", ncol=3)


def figure13(
    condition: np.ndarray,
    magnitude_error_N: np.ndarray,
    magnitude_moving_mean_N: np.ndarray,
    direction_error_deg: np.ndarray,
    direction_moving_mean_deg: np.ndarray,
    *,
    window: int,
    per_pass: int,
    n_conditions: int,
    reference: Mapping[str, float],
    n_bad: int = 0,
):
    """(a) absolute force-magnitude error and (b) force-direction error over the sample index,
    with RMSE, maximum, moving mean and a reference RMSE; pass boundaries dash-dotted.

    Parameters
    ----------
    condition : numpy.ndarray of int, shape (n,)
        Condition id of each sample (the x axis).
    magnitude_error_N, magnitude_moving_mean_N : numpy.ndarray, shape (n,)
    direction_error_deg, direction_moving_mean_deg : numpy.ndarray, shape (n,)
    window : int
        Moving-mean window (for the legend).
    per_pass : int
        Conditions per pass (a dash-dotted line between passes).
    n_conditions : int
        The largest condition id of the plan.
    reference : mapping
        ``magnitude_rmse_N``, ``magnitude_max_N``, ``direction_rmse_deg``, ``direction_max_deg``
        drawn for comparison (the paper's prototype).
    n_bad : int
        Rows skipped as bad (noted in the title).
    """
    import matplotlib.pyplot as plt

    k = condition
    fig, axes = plt.subplots(2, 1, figsize=(10.0, 6.5), sharex=True)
    _panel(
        axes[0], k, magnitude_error_N, magnitude_moving_mean_N, unit="N", label="|ΔF|", window=window,
        paper_rmse=reference["magnitude_rmse_N"], paper_max=reference["magnitude_max_N"],
        per_pass=per_pass, n_total=n_conditions,
    )
    _panel(
        axes[1], k, direction_error_deg, direction_moving_mean_deg, unit="deg", label="|Δθ|", window=window,
        paper_rmse=reference["direction_rmse_deg"], paper_max=reference["direction_max_deg"],
        per_pass=per_pass, n_total=n_conditions,
    )
    axes[0].set_title("(a) force-magnitude error", loc="left", fontsize=10)
    axes[1].set_title("(b) force-direction error", loc="left", fontsize=10)
    axes[1].set_xlabel("sample index (condition id)")
    fig.suptitle(f"Loaded-pose accuracy: {np.asarray(k).size} samples" + (f" ({n_bad} bad rows skipped)" if n_bad else ""))
    fig.tight_layout()
    return fig
