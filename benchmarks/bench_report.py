"""Size of ``report.html`` (issue 10): measured for a run folder, estimated for the default study.

Run on purpose (not part of the tests)::

    hexaload reproduce --quick --out /tmp/quick -q
    python benchmarks/bench_report.py /tmp/quick

Prints the size of every figure's JSON block and of the page for the folder given, then an
estimate for the default (non-quick) ``hexaload reproduce``: the figures whose data grow with
the study's sizes (fronts 4 × 200 points, 1000 training and 1000 hold-out rows, the
single-objective histories of 60/150/60 generations × 4 variants × 10 seeds averaged to one
curve each) are rebuilt with arrays of the default shapes; the others (workspace maps on the same
grid, the 240 campaign samples, Table 3's 8 methods, plotly.js, the page shell) do not change
size, and the tables are taken as measured (they grow by a few digits at most).
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

from hexaload.model.vocabulary import OBJECTIVES
from hexaload.plotting.interactive import (
    convergence_lines,
    front_3d,
    front_parcoords,
    front_projections,
    residual_scatter,
)
from hexaload.studies.html_page import _json_script, figure_spec
from hexaload.studies.report import html_report


def _kb(spec) -> float:
    return len(_json_script(spec).encode()) / 1e3


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run_dir")
    args = ap.parse_args(argv)
    rep = html_report(args.run_dir)
    page = len(rep.html().encode()) / 1e6
    measured = {}
    for s in rep.sections:
        for f in s.figures:
            measured[f.name] = _kb(f.spec)
            print(f"{f.name:32s} {measured[f.name]:9.1f} kB")
    print(f"page: {page:.2f} MB")

    rng = np.random.default_rng(0)
    lo = np.array([300.0, 15, 15, 0.5, 300]); hi = np.array([800.0, 40, 40, 1.0, 500])
    fronts = [{"label": s, "scheme": s, "X": lo + rng.random((200, 5)) * (hi - lo),
               "F": np.column_stack([25 + 12 * rng.random(200), 0.9 + 0.4 * rng.random(200), 1.7 + 2.8 * rng.random(200)])}
              for s in ("unweighted", "gsi", "wsi", "gli")]
    markers = [{"label": "selected", "x": fronts[1]["X"][0], "f": fronts[1]["F"][0]},
               {"label": "baseline", "x": lo, "f": [18.2, 1.16, 3.45], "symbol": "square"}]
    obs = {o: rng.random(1000) for o in OBJECTIVES}
    curves = [{"task": t, "label": v, "generation": np.arange(1, g + 1), "value": rng.random(g)}
              for t, g in (("GLI", 60), ("GSI", 150), ("WSI", 60)) for v in ("a", "b", "c", "d")]
    default = {
        "fronts-3d": _kb(figure_spec(front_3d(fronts, markers=markers))),
        "fronts-2d": _kb(figure_spec(front_projections(fronts, markers=markers))),
        "fronts-parcoords": _kb(figure_spec(front_parcoords(fronts[1]["X"], fronts[1]["F"], label="GSI-based front"))),
        "fronts-brushed-3d": _kb(figure_spec(front_3d([fronts[1]], markers=markers))),
        "surrogate-residuals": _kb(figure_spec(residual_scatter(obs, obs, holdout_observed=obs, holdout_predicted=obs))),
        "single-objective-convergence": _kb(figure_spec(convergence_lines(curves, ["GLI", "GSI", "WSI"]))),
    }
    grow = sum(default[k] - measured.get(k, 0.0) for k in default) / 1e3
    for k, v in default.items():
        print(f"default {k:24s} {v:9.1f} kB (quick {measured.get(k, 0.0):.1f} kB)")
    print(f"estimated page of the default reproduce: {page + grow:.2f} MB (limit 15 MB)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
