"""Figures: arrays in, a matplotlib ``Figure`` out. A leaf: nothing here computes a result.

In the manner of scikit-learn's ``metrics/_plot``: pyplot is imported only when a figure is
drawn, the backend is never chosen (the command line selects ``Agg`` once at start-up; a
notebook keeps its own), and the caller saves the figure (:func:`hexaload.io.save_figure`,
which closes it) or shows it. Result objects of :mod:`hexaload.studies` have ``figure()``
methods that pass their arrays here.

:mod:`~hexaload.plotting.workspace`
    :func:`figure_boundary` (paper Figure 2), :func:`figure_workspace` (Figure 10).
:mod:`~hexaload.plotting.posture`
    :func:`surfaces_figure`, :func:`reduction_heatmap` (Figure 3).
:mod:`~hexaload.plotting.surrogate`
    :func:`residuals_figure` (Figure 5), :func:`importance_figure` (Figure 6),
    :func:`sobol_figure`, :func:`ranking_figure`.
:mod:`~hexaload.plotting.fronts`
    :func:`fronts_figure` (Figure 8), :func:`validation_figure` (Figure 9).
:mod:`~hexaload.plotting.optimisers`
    :func:`projections_figure` (Figure A1), :func:`convergence_figure` (Figure 7).
:mod:`~hexaload.plotting.campaign`
    :func:`figure13` (Figure 13).
:mod:`~hexaload.plotting.tolerance`
    :func:`figure_tolerance`.
:mod:`~hexaload.plotting.interactive`
    plotly figures of ``report.html`` and the explorer: :func:`front_3d`, :func:`front_projections`,
    :func:`front_parcoords`, :func:`boundary_profiles`, :func:`workspace_3d`, :func:`index_surfaces`,
    :func:`residual_scatter`, :func:`sensitivity_bars`, :func:`campaign_errors`, :func:`indicator_bars`,
    :func:`convergence_lines`, :func:`mechanism_3d` (import them from the module; plotly is loaded
    when a figure is built).
"""

from hexaload.plotting.campaign import figure13
from hexaload.plotting.fronts import fronts_figure, validation_figure
from hexaload.plotting.optimisers import convergence_figure, projections_figure
from hexaload.plotting.posture import reduction_heatmap, surfaces_figure
from hexaload.plotting.surrogate import importance_figure, ranking_figure, residuals_figure, sobol_figure
from hexaload.plotting.tolerance import figure_tolerance
from hexaload.plotting.workspace import figure_boundary, figure_workspace

__all__ = [
    "convergence_figure",
    "figure13",
    "figure_boundary",
    "figure_tolerance",
    "figure_workspace",
    "fronts_figure",
    "importance_figure",
    "projections_figure",
    "ranking_figure",
    "reduction_heatmap",
    "residuals_figure",
    "sobol_figure",
    "surfaces_figure",
    "validation_figure",
]
