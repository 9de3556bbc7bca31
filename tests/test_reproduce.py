"""`hexaload reproduce --quick` end to end in tmp_path, and its resume behaviour."""

from __future__ import annotations

import json

import pytest

from hexaload.model import Rig
from hexaload.studies.reproduce import STAGES, ReproduceSettings, reproduce


@pytest.mark.slow
def test_reproduce_quick_writes_every_stage_and_resumes(quick_study):
    out = quick_study
    status = json.loads((out / "stages.json").read_text())
    assert [n for n, _ in STAGES] == list(status["stages"])
    assert all(v["done"] for v in status["stages"].values())
    report = (out / "report.md").read_text()
    for heading in ("Table 4", "Table 1", "Figure 6", "Table 2", "Figure 9", "Figure 13", "Table 3", "Figure 7"):
        assert heading in report, heading
    for path in (
        "02_workspace/figure2_workspace.png",
        "05_surrogates/surrogates.json",
        "05_surrogates/eta.json",
        "07_schemes/figure8.png",
        "09_refinement/rounds.csv",
        "11_campaign/analysis/figure13.png",
        "12_optimisers/table3.md",
        "13_single_objective/figure_7.png",
    ):
        assert (out / path).stat().st_size > 0, path
    info = json.loads((out / "run.json").read_text())
    assert info["seed"] == 1 and info["config"]["settings"]["quick"] is True
    # a second run finds every stage done and does nothing
    calls = []
    reproduce(out, settings=ReproduceSettings(quick=True), show_progress=False, on_stage=lambda n, w: calls.append(w))
    assert set(calls) == {"skip"}


def test_reproduce_refuses_a_folder_of_another_study(tmp_path):
    reproduce(tmp_path, settings=ReproduceSettings(quick=True), only=["indices"], show_progress=False)
    with pytest.raises(ValueError, match="another rig or settings"):
        reproduce(tmp_path, Rig(base_radius=500.0), ReproduceSettings(quick=True), only=["indices"], show_progress=False)
    with pytest.raises(ValueError, match="unknown stage"):
        reproduce(tmp_path, settings=ReproduceSettings(quick=True), only=["nonsense"], show_progress=False)
