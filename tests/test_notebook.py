"""The tutorial notebook (``examples/tutorial.ipynb``), run top to bottom as a rig engineer runs it.

nbclient executes every cell in a fresh ``python3`` kernel of this interpreter (a kernelspec
``python3`` running ``sys.executable``, first on ``JUPYTER_PATH``, so no other kernel of that name
on the machine is taken), its working directory and ``TMPDIR`` in a temporary folder: a cell that
raises fails the test. The figures it shows are checked against the files the notebook wrote
(the front against the study's ``front.csv``, the CAD preview against the parts of the selected
design), and the repository is left as it was. The notebook takes about 35–40 s on 2 cores (the
design study about 20 s of it).
"""

from __future__ import annotations

import base64
import csv
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[1]
NOTEBOOK = REPO / "examples" / "tutorial.ipynb"
#: Per cell; the slowest (the design study) takes about 20 s on 2 cores.
CELL_TIMEOUT_S = 600
PLOTLY = "application/vnd.plotly.v1+json"


def _repo_state() -> str | None:
    """``git status`` of the repository (None outside a git checkout)."""
    try:
        proc = subprocess.run(["git", "status", "--porcelain", "--untracked-files=all"], cwd=REPO,
                              capture_output=True, text=True, timeout=60)
    except (OSError, subprocess.TimeoutExpired):
        return None
    return proc.stdout if proc.returncode == 0 else None


@pytest.fixture(scope="module")
def executed(tmp_path_factory):
    """The notebook after a run, the folder it ran in (also its TMPDIR) and the repository's state
    before and after."""
    import nbformat
    from nbclient import NotebookClient

    where = tmp_path_factory.mktemp("notebook")
    jupyter = tmp_path_factory.mktemp("jupyter")
    spec = jupyter / "kernels" / "python3"
    spec.mkdir(parents=True)
    (spec / "kernel.json").write_text(json.dumps({
        "argv": [sys.executable, "-m", "ipykernel_launcher", "-f", "{connection_file}"],
        "display_name": "Python 3 (this interpreter)", "language": "python",
    }), encoding="utf-8")
    nb = nbformat.read(NOTEBOOK, as_version=4)
    before = _repo_state()
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("JUPYTER_PATH", str(jupyter))
        client = NotebookClient(nb, kernel_name="python3", timeout=CELL_TIMEOUT_S, allow_errors=False,
                                resources={"metadata": {"path": str(where)}})
        # raises CellExecutionError, naming the cell and its traceback, when a cell fails
        client.execute(env={**os.environ, "TMPDIR": str(where),
                            "MPLBACKEND": "module://matplotlib_inline.backend_inline"})
    return nb, where, before, _repo_state()


def _outputs(nb, kind: str) -> list[dict]:
    return [o["data"][kind] for c in nb.cells if c.cell_type == "code" for o in c.outputs
            if o.output_type in ("display_data", "execute_result") and kind in o.get("data", {})]


def _array(value) -> np.ndarray:
    """A coordinate array of a plotly figure's JSON (plotly writes numpy arrays as typed arrays)."""
    if isinstance(value, dict):
        return np.frombuffer(base64.b64decode(value["bdata"]), dtype=value["dtype"]).astype(float)
    return np.asarray(value, dtype=float)


def _run_dir(where: Path) -> Path:
    (work,) = where.glob("hexaload-tutorial-*")
    return work / "study"


def test_every_cell_runs_without_error(executed):
    nb, _, _, _ = executed
    code = [c for c in nb.cells if c.cell_type == "code"]
    assert len(code) >= 8
    assert [c.execution_count for c in code] == list(range(1, len(code) + 1))
    assert not [o for c in code for o in c.outputs if o.output_type == "error"]
    markdown = [c for c in nb.cells if c.cell_type == "markdown"]
    assert len(markdown) >= len(code) // 2  # each step explained


def test_the_study_ran_into_the_temporary_folder_and_selected_a_design(executed):
    nb, where, before, after = executed
    run_dir = _run_dir(where)
    selected = json.loads((run_dir / "selected.json").read_text(encoding="utf-8"))
    stages = json.loads((run_dir / "stages.json").read_text(encoding="utf-8"))["stages"]
    for stage in ("samples", "rounds", "verification", "selection", "campaign"):
        assert stages[stage]["done"], stage
    assert selected["status"] == "selected"
    assert all(selected["constraints_met"].values())
    printed = "".join(o.get("text", "") for c in nb.cells if c.cell_type == "code" for o in c.outputs)
    assert all(name in printed for name in selected["variables"])
    # nothing written into the repository (the kernel's working folder and TMPDIR were ``where``)
    if before is not None:
        assert after == before


def test_figures_show_the_front_and_the_parts_that_were_computed(executed):
    nb, where, _, _ = executed
    from hexaload.export import cad_parts, read_selected, rig_pose

    assert len(_outputs(nb, "image/png")) >= 1  # the workspace boundary (matplotlib)
    figures = _outputs(nb, PLOTLY)
    assert len(figures) == 3  # the 3-D workspace, the front, the CAD preview
    workspace, front, cad = figures
    assert {t["type"] for t in workspace["data"]} == {"surface"}

    run_dir = _run_dir(where)
    with open(run_dir / "03_verification" / "front.csv", newline="", encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    axes = ("wsi_deg", "gsi_kn_per_um", "gli")
    front_trace = next(t for t in front["data"] if t.get("meta", {}).get("role") == "front")
    assert front_trace["meta"]["n"] == len(rows) > 0
    for a, index in zip(("x", "y", "z"), axes):  # the plotted points are the verified front's
        np.testing.assert_allclose(_array(front_trace[a]), [float(r[index]) for r in rows], rtol=1e-12)
    selected = json.loads((run_dir / "selected.json").read_text(encoding="utf-8"))
    marker = next(t for t in front["data"] if t.get("meta", {}).get("label") == "selected")
    assert [float(_array(marker[a])[0]) for a in ("x", "y", "z")] == pytest.approx([selected["indices"][i] for i in axes])

    # one mesh per part of the selected design at the pose the notebook chose
    design, rig = read_selected(run_dir / "selected.json")
    pose = (30.0, 0.9 * selected["indices"]["wsi_deg"])
    parts = cad_parts(rig_pose(design, rig, pose=pose))
    meshes = [t for t in cad["data"] if t["type"] == "mesh3d"]
    assert [m["name"] for m in meshes] == [p.name for p in parts]
    glb = where.glob("hexaload-tutorial-*/selected_rig.glb")
    assert next(glb).read_bytes()[:4] == b"glTF"


def test_notebook_is_stored_without_outputs():
    """The file holds no outputs, as its first cell and docs/testing.md say (the site renders it as
    it is, without running it)."""
    import nbformat

    nb = nbformat.read(NOTEBOOK, as_version=4)
    nbformat.validate(nb)
    assert nb.metadata["kernelspec"]["name"] == "python3"
    code = [c for c in nb.cells if c.cell_type == "code"]
    assert code and all(c.outputs == [] and c.execution_count is None for c in code)
