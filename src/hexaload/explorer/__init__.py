"""The explorer: a local web application over the full model (``hexaload explore``).

Its own layer between the command line and the studies: it reads run folders through
:mod:`hexaload.studies.report` and draws with :mod:`hexaload.plotting.interactive` (the boundary,
the fronts) and :mod:`hexaload.explorer.mechanism_view` (the mechanism with its leg bodies), and
offers the design at its pose as glTF through :mod:`hexaload.export`.
Dash is an optional extra (``pip install "hexaload[explore]"``) imported only when the app is built.

==========================================  =========================================================
:mod:`~hexaload.explorer.state`             :func:`parse_inputs`, :func:`evaluate_view` — the page's
                                            fields to the model's answer and figures (no Dash)
:mod:`~hexaload.explorer.mechanism_view`    :func:`mechanism_bodies_3d` — the mechanism at a pose with
                                            its leg bodies as capsules (plotly JSON; no Dash)
:mod:`~hexaload.explorer.download`          :func:`gltf_download` — the ``.glb`` of the fields' design
                                            and rig at the pose shown (:mod:`hexaload.export`; no Dash)
:mod:`~hexaload.explorer.app`               :func:`build_app` — the Dash application
:mod:`~hexaload.explorer.server`            :func:`serve`, :func:`free_port` — 127.0.0.1 only
==========================================  =========================================================
"""

from hexaload.explorer.app import DASH_EXTRA_MESSAGE, build_app, require_dash
from hexaload.explorer.download import ExportUnavailable, GltfDownload, gltf_download
from hexaload.explorer.server import HOST, free_port, serve
from hexaload.explorer.state import ExplorerInputs, ExplorerView, default_values, evaluate_view, parse_inputs

__all__ = [
    "DASH_EXTRA_MESSAGE",
    "HOST",
    "ExplorerInputs",
    "ExplorerView",
    "ExportUnavailable",
    "GltfDownload",
    "build_app",
    "default_values",
    "evaluate_view",
    "free_port",
    "gltf_download",
    "parse_inputs",
    "require_dash",
    "serve",
]
