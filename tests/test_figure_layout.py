"""Layout of the paper's Figure 2 (plotting/workspace.py): nothing overlaps the text."""

import numpy as np
import pytest


def _maps(n: int, rng: np.random.Generator) -> list[dict]:
    phi = np.arange(0.0, 361.0, 2.0)
    return [
        {
            "phi_deg": phi,
            "boundary_deg": 20.0 + 4.0 * rng.random() * np.cos(np.deg2rad(3.0 * phi)) ** 2,
            "wsi_deg": 18.0 + k,
            "gsi_kn_per_um": 1.16,
            "gli": 3.4,
        }
        for k in range(n)
    ]


def _overlap(a, b) -> bool:
    return a.x0 < b.x1 and b.x0 < a.x1 and a.y0 < b.y1 and b.y0 < a.y1


@pytest.mark.parametrize("n", [1, 2])
def test_figure2_legend_is_below_every_panel_and_its_axis_label(n):
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    from hexaload.plotting.workspace import figure_boundary

    fig = figure_boundary(_maps(n, np.random.default_rng(0)), [f"design {k}" for k in range(n)])
    try:
        FigureCanvasAgg(fig)  # a renderer for the text extents, the caller's backend left alone
        fig.canvas.draw()
        renderer = fig.canvas.get_renderer()
        assert len(fig.legends) == 1  # one legend for all panels: the line styles
        legend = fig.legends[0].get_window_extent(renderer)
        texts = [t.get_text() for t in fig.legends[0].get_texts()]
        assert any("reachable boundary" in t for t in texts) and any("regular cap" in t for t in texts)
        assert legend.y0 >= 0.0  # inside the figure
        for ax in fig.axes:
            assert ax.get_legend() is None
            label = ax.xaxis.label.get_window_extent(renderer)
            assert not _overlap(legend, label)
            assert not _overlap(legend, ax.get_tightbbox(renderer))
            assert legend.y1 <= label.y0  # below the panel's axis label
    finally:
        import matplotlib.pyplot as plt

        plt.close(fig)
