"""Hostile outputs: one writer per output, inputs never outputs, bad places, oversize options.

The checks run every command of :data:`tests.hostile.WRITERS` in this process through the CLI
boundary; "another process" holds the output's lock through its own open file (an ``flock`` of
another open file conflicts also within one process), and one test uses two real processes.
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest

from hexaload.runs.guard import lock_path
from hexaload.runs.lock import OutputLock
from tests.hostile import WRITERS, assert_refused, cli, snapshot


@pytest.fixture(scope="module")
def inputs(tmp_path_factory, small_surrogate_dir):
    """Input files for every writer: they only need to exist (the guard comes first)."""
    d = tmp_path_factory.mktemp("inputs")
    for name in ("plan.csv", "measured.csv", "channels.toml", "designs.csv", "train.csv", "study.toml"):
        (d / name).write_text("rod_length\n300\n", encoding="utf-8")
    run = d / "run"
    run.mkdir()
    (run / "run.json").write_text(json.dumps({"command": "optimize", "config": {}}), encoding="utf-8")
    return {"models": small_surrogate_dir, "plan": d / "plan.csv", "measured": d / "measured.csv",
            "channels": d / "channels.toml", "designs": d / "designs.csv", "train": d / "train.csv", "run": run,
            "study": d / "study.toml"}  # fmt: skip


def _args(name: str, out: Path, inputs: dict) -> list[str]:
    return [a.format(out=out, **inputs) for a in WRITERS[name]["args"]]


def test_every_writing_command_is_listed():
    """A new command with --out must be added to WRITERS (and so gets these checks)."""
    import typer.main

    from hexaload.cli.main import app

    group = typer.main.get_command(app)
    found = set()

    def walk(cmd, prefix):
        for name, sub in getattr(cmd, "commands", {}).items():
            full = f"{prefix}{name}"
            if hasattr(sub, "commands"):
                walk(sub, full + " ")
            elif any(p.name == "out" for p in sub.params):
                found.add(full)

    walk(group, "")
    assert found, "no command with --out found"
    assert found == set(WRITERS), f"not in WRITERS: {sorted(found - set(WRITERS))}; stale: {sorted(set(WRITERS) - found)}"


@pytest.mark.parametrize("name", sorted(WRITERS))
def test_a_second_writer_is_refused(name, inputs, tmp_path):
    out = tmp_path / ("out.csv" if WRITERS[name]["file"] else "out")
    if name == "sensitivity":
        out = tmp_path / "sens"
    holder = OutputLock(lock_path(out), what=str(out), doing="writing it")  # another writer's lock
    try:
        before = snapshot(tmp_path)
        res = cli(*_args(name, out, inputs))
        assert_refused(res, "another hexaload process", str(out))
        assert snapshot(tmp_path) == before
    finally:
        holder.release()


@pytest.mark.parametrize("name", sorted(n for n in WRITERS if WRITERS[n]["file"]))
def test_file_output_that_is_a_folder_or_exists_is_refused(name, inputs, tmp_path):
    folder = tmp_path / "folder"
    folder.mkdir()
    assert_refused(cli(*_args(name, folder, inputs)), "is a folder", str(folder))
    if name == "sample":
        return  # sample resumes or refuses an existing output itself (tests/test_sampling.py)
    existing = tmp_path / "existing.csv"
    existing.write_text("keep me\n", encoding="utf-8")
    assert_refused(cli(*_args(name, existing, inputs)), "exists", "--overwrite", str(existing))
    assert existing.read_text(encoding="utf-8") == "keep me\n"


@pytest.mark.parametrize("name", sorted(n for n in WRITERS if not WRITERS[n]["file"]))
def test_folder_output_that_is_a_file_is_refused(name, inputs, tmp_path):
    existing = tmp_path / "a_file"
    existing.write_text("keep me\n", encoding="utf-8")
    assert_refused(cli(*_args(name, existing, inputs)), "is a file", str(existing))
    assert existing.read_text(encoding="utf-8") == "keep me\n"


@pytest.mark.parametrize("name", ["evaluate", "workspace", "sample", "campaign plan"])
def test_unwritable_or_impossible_places_are_refused(name, inputs, tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x", encoding="utf-8")
    leaf = "o.csv" if WRITERS[name]["file"] else "o"
    assert_refused(cli(*_args(name, blocker / leaf, inputs)), "--out", "is a file")
    assert_refused(cli(*_args(name, Path("/proc/hexaload-test") / leaf, inputs)), "--out", "cannot write there")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file"]


@pytest.mark.parametrize(
    ("name", "where"),
    [
        ("evaluate", "designs"),  # evaluate --designs F --out F
        ("select", "run"),  # select --out RUN would replace the run's run.json
        ("optimize", "models"),  # optimize --out MODELS writes into the surrogates it reads
        ("compare-schemes", "run"),
        ("fit", "train"),
        ("campaign simulate", "plan"),
        ("campaign correct", "measured"),
        ("rig identify", "measured"),
    ],
)
def test_out_that_is_or_holds_an_input_is_refused(name, where, inputs, tmp_path):
    target = inputs[where]
    before = snapshot(target)
    res = cli(*_args(name, target, inputs), *(["--overwrite"] if WRITERS[name]["file"] else []))
    assert_refused(res, str(target), "the input")
    assert snapshot(target) == before
    inside = target / "sub" if target.is_dir() else target.parent / "x"
    if target.is_dir():  # an output inside an input folder
        assert_refused(cli(*_args(name, inside, inputs)), "lies inside", str(target))
        assert not inside.exists()


def test_out_inside_another_commands_run_folder_is_refused(inputs, tmp_path):
    res = cli("workspace", "--design", "baseline", "--out", inputs["run"] / "figures", "--phi-step", "30")
    assert_refused(res, "lies inside the run folder", "'optimize'")
    res = cli("workspace", "--design", "baseline", "--out", inputs["run"], "--phi-step", "30")
    assert_refused(res, "holds the run of another command", "'optimize'")


@pytest.mark.parametrize(
    ("args", "flag"),
    [
        (["sample", "--n", "1000000000", "--seed", "1", "--out", "{tmp}/x.csv"], "--n"),
        (["optimize", "--model", "full", "--scheme", "unweighted", "--pop", "1000000000", "--seed", "1", "--out", "{tmp}/r"], "--pop"),
        (["optimize", "--model", "full", "--scheme", "unweighted", "--gen", "1000000000", "--seed", "1", "--out", "{tmp}/r"], "--gen"),
        (["sensitivity", "--models", "{models}", "--sobol-n", str(2**30), "--out", "{tmp}/s"], "--sobol-n"),
        (["campaign", "plan", "--design", "baseline", "--psi-step", "1e-9", "--out", "{tmp}/p.csv"], "psi_step_deg"),
        (["workspace", "--design", "baseline", "--phi-step", "1e-6", "--out", "{tmp}/w"], "--phi-step"),
        (["tolerance", "--design", "baseline", "--n", "1000000000", "--out", "{tmp}/t"], "--n"),
        (["compare-posture", "--design", "baseline", "--psi-step", "1e-9", "--out", "{tmp}/c"], "psi"),
        (["rig", "plan-calibration", "--design", "baseline", "--n", "1000000000", "--out", "{tmp}/p.csv"], "--n"),
        (["rig", "plan-calibration", "--design", "baseline", "--candidates", "1000000000", "--out", "{tmp}/p.csv"], "--candidates"),
    ],
)
def test_oversize_options_are_refused_before_allocating(args, flag, inputs, tmp_path):
    t0 = time.perf_counter()
    res = cli(*(a.format(tmp=tmp_path, models=inputs["models"]) for a in args))
    msg = assert_refused(res, flag)
    assert "at most" in msg
    assert time.perf_counter() - t0 < 20
    assert list(tmp_path.iterdir()) == []


def test_sample_overwrite_never_deletes_a_running_writers_work(tmp_path):
    out = tmp_path / "train.csv"
    partial = tmp_path / "train.csv.partial"
    partial.mkdir()
    (partial / "rows.csv").write_text("work in progress\n", encoding="utf-8")
    running = OutputLock(lock_path(out), what=str(out))  # the lock of the running process
    try:
        res = cli("sample", "--n", "4", "--seed", "2", "--out", out, "--overwrite", "-q")
        assert_refused(res, "another hexaload process")
        assert (partial / "rows.csv").read_text(encoding="utf-8") == "work in progress\n"
    finally:
        running.release()


@pytest.mark.slow
def test_two_processes_sampling_into_one_file(tmp_path):
    """A real second process is refused; the first one's output is complete and labelled with its seed."""
    out = tmp_path / "train.csv"
    n = "8000"  # several seconds in one process (about 1 ms a design), so the second one starts meanwhile
    first = subprocess.Popen([sys.executable, "-m", "hexaload.cli", "sample", "--n", n, "--seed", "1", "--out", str(out),
                              "-q"], cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)  # fmt: skip
    try:
        deadline = time.time() + 120
        while not (tmp_path / "train.csv.partial" / "state.json").exists():
            assert first.poll() is None, first.communicate()
            assert time.time() < deadline
            time.sleep(0.05)
        second = subprocess.run([sys.executable, "-m", "hexaload.cli", "sample", "--n", n, "--seed", "2", "--out", str(out),
                                 "--overwrite", "-q"], cwd=tmp_path, capture_output=True, text=True, timeout=300)  # fmt: skip
        _, err = first.communicate(timeout=600)
    finally:
        if first.poll() is None:
            first.kill()
    assert first.returncode == 0, err
    if second.returncode == 0:  # the first finished before the second started: then it replaced it cleanly
        pytest.skip("the first run finished before the second one started (a very fast machine)")
    assert second.returncode == 2 and "another hexaload process" in second.stderr and "Traceback" not in second.stderr
    info = json.loads((tmp_path / "train.csv.run.json").read_text(encoding="utf-8"))
    assert info["seed"] == 1 and info["config"]["n"] == int(n)
    assert len(out.read_text(encoding="utf-8").splitlines()) == int(n) + 1
    assert not lock_path(out).exists()


def test_reproduce_redo_with_other_settings_never_relabels(tmp_path):
    out = tmp_path / "study"
    assert cli("reproduce", "--quick", "--only", "indices", "--seed", "1", "--out", out, "-q").code == 0
    before = {name: (out / name).read_bytes() for name in ("run.json", "stages.json")}
    res = cli("reproduce", "--quick", "--only", "indices", "--seed", "2", "--redo", "--out", out, "-q")
    assert_refused(res, "another rig or settings", "seed")
    assert {name: (out / name).read_bytes() for name in before} == before
    assert json.loads(before["run.json"])["seed"] == 1
    # redo with the recorded settings is allowed
    assert cli("reproduce", "--quick", "--only", "indices", "--seed", "1", "--redo", "--out", out, "-q").code == 0


def test_the_lock_file_is_gone_after_a_command(tmp_path):
    out = tmp_path / "w"
    assert cli("workspace", "--design", "baseline", "--out", out, "--phi-step", "30", "--n-psi", "4").code == 0
    assert not lock_path(out).exists() and (out / "run.json").is_file()
    shutil.rmtree(out)
