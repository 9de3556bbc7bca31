"""Histograms of the indices under joint-position errors (tolerance study).

Arrays in, a matplotlib ``Figure`` out (pyplot imported lazily, the backend never chosen).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from hexaload.model.vocabulary import INDEX_LABELS

__all__ = ["figure_tolerance"]


def figure_tolerance(
    samples: Mapping[str, np.ndarray], summary: Mapping[str, Mapping[str, Any]], *, title: str = ""
):
    """One histogram per index with the nominal value and the 5-95 % band.

    Parameters
    ----------
    samples : mapping index name → numpy.ndarray, shape (n,)
        ``wsi_deg``, ``gsi_kn_per_um``, ``gli`` of the perturbed rigs.
    summary : mapping index name → mapping
        ``nominal``, ``q05``, ``q95`` of each index.
    title : str
    """
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(13, 3.8))
    for ax, key in zip(axes, ("wsi_deg", "gsi_kn_per_um", "gli"), strict=True):
        v = np.asarray(samples[key], dtype=float)
        s = summary[key]
        ax.hist(v, bins=min(40, max(5, v.size // 5)), color="tab:blue", alpha=0.7)
        ax.axvline(s["nominal"], color="k", lw=1.5, label=f"nominal {s['nominal']:.4g}")
        ax.axvspan(s["q05"], s["q95"], color="tab:orange", alpha=0.2, label=f"5–95 %: {s['q05']:.4g}–{s['q95']:.4g}")
        ax.set(xlabel=INDEX_LABELS[key], ylabel="samples")
        ax.legend(fontsize=8)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    return fig
