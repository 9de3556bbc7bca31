"""The tables of a ``hexaload reproduce`` run folder as plain data, for regression pins.

``python tests/pin_tables.py RUN_DIR OUT.json`` writes the pin file that
``tests/test_pins.py`` compares a fresh run against. Regenerate it only on purpose (a change
of numbers that an issue asks for), and say so in the commit message.

Columns that hold wall-clock times (``seconds``…) and paths are left out: they differ from run
to run without any number of the study changing. The pin file records the platform it was made
on (:func:`platform_record`: numpy, the BLAS library and the kernel architecture it chose for
this CPU); ``tests/test_pins.py`` compares exactly on that platform and to rounding elsewhere.
"""

from __future__ import annotations

import csv
import json
import sys
from pathlib import Path

#: The tables pinned, relative to the run folder.
TABLES: tuple[str, ...] = (
    "05_surrogates/table1.csv",
    "05_surrogates/holdout_metrics.csv",
    "05_surrogates/importance.csv",
    "05_surrogates/sobol.csv",
    "07_schemes/table2.csv",
    "08_selection/paper_rule/table4.csv",
    "08_selection/paper_rule/validation_stats.csv",
    "09_refinement/rounds.csv",
    "10_direct/paper_rule/table4.csv",
    "11_campaign/analysis/summary.csv",
    "12_optimisers/table3.csv",
    "12_optimisers/indicators.csv",
    "13_single_objective/summary.csv",
)
#: JSON documents pinned (a dotted key selects a part).
DOCUMENTS: tuple[tuple[str, str], ...] = (
    ("01_indices/indices.json", ""),
    ("05_surrogates/eta.json", "eta"),
    ("03_posture/baseline/summary.json", "feasible"),
    ("03_posture/paper-optimum/summary.json", "feasible"),
)
_TIMING = ("seconds", "seconds_mean")


def _cell(text: str):
    try:
        return float(text)
    except ValueError:
        return text


def read_table(path: Path) -> dict[str, list]:
    """A CSV file as columns (numbers as floats), timing columns left out."""
    with open(path, encoding="utf-8", newline="") as fh:
        rows = list(csv.reader(fh))
    header, body = rows[0], rows[1:]
    return {h: [_cell(r[j]) for r in body] for j, h in enumerate(header) if h not in _TIMING}


def pinned_values(run_dir: str | Path) -> dict[str, object]:
    """Every pinned table and document of a run folder."""
    run_dir = Path(run_dir)
    out: dict[str, object] = {}
    for rel in TABLES:
        out[rel] = read_table(run_dir / rel)
    for rel, key in DOCUMENTS:
        doc = json.loads((run_dir / rel).read_text(encoding="utf-8"))
        for part in filter(None, key.split(".")):
            doc = doc[part]
        out[f"{rel}:{key}"] = doc
    return out


#: Key of the platform record in a pin file.
PLATFORM_KEY = "_platform"


def platform_record() -> dict[str, str]:
    """What decides the last bits of the study's numbers: numpy's version, its BLAS library and
    the kernel architecture OpenBLAS picked for this CPU (AVX-512 and AVX2 kernels round
    differently), and the machine type."""
    import platform

    import numpy as np
    from threadpoolctl import threadpool_info

    blas = [i for i in threadpool_info() if i.get("user_api") == "blas"]
    return {
        "numpy": np.__version__,
        "blas": f"{blas[0].get('internal_api')} {blas[0].get('version')}" if blas else "none",
        "blas_architecture": str(blas[0].get("architecture")) if blas else "none",
        "machine": platform.machine(),
    }


if __name__ == "__main__":
    run, target = sys.argv[1:3]
    doc = {**pinned_values(run), PLATFORM_KEY: platform_record()}
    Path(target).write_text(json.dumps(doc, indent=1, sort_keys=True) + "\n", encoding="utf-8")
