"""The stage runner of the studies (:func:`hexaload.runs.steps.run_stages`): order, skipping the
finished stages, results handed on, ``only``/``redo``, progress events, an interrupted stage."""

from __future__ import annotations

import json

import pytest

from hexaload.runs.steps import StepLog, run_stages


def _stages(calls: list[str], results: dict, fail: str | None = None):
    def make(name: str, value):
        def run():
            calls.append(name)
            if name == fail:
                raise KeyboardInterrupt
            return {"value": value, "seen": sorted(results)}

        return run

    return [(n, make(n, i)) for i, n in enumerate(("a", "b", "c"))]


def test_stages_run_in_order_are_recorded_and_see_the_earlier_results(tmp_path):
    log = StepLog(tmp_path / "stages.json", steps_key="stages")
    log.set_config({"seed": 1})
    calls, results, events = [], {}, []
    out = run_stages(log, _stages(calls, results), results=results, on_stage=lambda n, e: events.append((n, e)))
    assert out is results and calls == ["a", "b", "c"]
    assert results["c"] == {"value": 2, "seen": ["a", "b"]}
    assert events == [("a", "start"), ("a", "done"), ("b", "start"), ("b", "done"), ("c", "start"), ("c", "done")]
    doc = json.loads((tmp_path / "stages.json").read_text(encoding="utf-8"))
    assert doc["config"] == {"seed": 1}
    assert [doc["stages"][n]["result"]["value"] for n in "abc"] == [0, 1, 2]
    assert all(doc["stages"][n]["done"] is True and doc["stages"][n]["seconds"] >= 0 for n in "abc")


def test_finished_stages_are_skipped_and_their_results_handed_on(tmp_path):
    path = tmp_path / "stages.json"
    first = StepLog(path, steps_key="stages")
    with pytest.raises(KeyboardInterrupt):
        run_stages(first, _stages([], {}, fail="c"))
    assert sorted(json.loads(path.read_text(encoding="utf-8"))["stages"]) == ["a", "b"]  # c interrupted: not done
    log = StepLog(path, steps_key="stages")
    calls, results, events = [], {}, []
    run_stages(log, _stages(calls, results), results=results, on_stage=lambda n, e: events.append((n, e)))
    assert calls == ["c"]
    assert results["a"]["value"] == 0 and results["c"]["seen"] == ["a", "b"]
    assert events == [("a", "skip"), ("b", "skip"), ("c", "start"), ("c", "done")]


def test_only_and_redo(tmp_path):
    log = StepLog(tmp_path / "stages.json", steps_key="stages")
    calls, results = [], {}
    run_stages(log, _stages(calls, results), results=results, only=["b"])
    assert calls == ["b"] and set(results) == {"b"}
    run_stages(log, _stages(calls, results), results=results, only=["b"])
    assert calls == ["b"]  # finished: not redone
    run_stages(log, _stages(calls, results), results=results, only=["b"], redo=True)
    assert calls == ["b", "b"]
    calls.clear()
    run_stages(log, _stages(calls, results), results=results, redo=True)
    assert calls == ["a", "b", "c"]


def test_unknown_stage_names_are_refused_before_any_stage_runs(tmp_path):
    log = StepLog(tmp_path / "stages.json", steps_key="stages")
    calls = []
    with pytest.raises(ValueError, match=r"unknown stage\(s\) x, y; stages: a, b, c"):
        run_stages(log, _stages(calls, {}), only=["a", "x", "y"])
    assert calls == [] and not (tmp_path / "stages.json").exists()


def test_the_report_lists_the_stages_of_reproduce_in_their_order():
    """``report.py`` does not import ``reproduce`` (no cycle); its stage table must agree with it."""
    from hexaload.studies.report import STAGE_FOLDERS
    from hexaload.studies.reproduce import STAGES

    assert list(STAGE_FOLDERS) == [name for name, _ in STAGES]
