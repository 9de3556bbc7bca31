"""Process hygiene of the command line with worker processes (``--jobs 2``): SIGTERM is handled
like Ctrl-C (state kept, exit 143, "resume with ..."), SIGKILL of the main process takes its
workers with it (even before anyone reaps the killed process), and the resumed run is the
uninterrupted one, for ``sample``, ``optimize`` and ``reproduce``.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tests.folders import assert_same_folder
from tests.pin_tables import pinned_values

psutil = pytest.importorskip("psutil")

pytestmark = pytest.mark.skipif(os.name != "posix", reason="POSIX signals")

#: Seconds a worker may outlive its killed parent.
GRACE = 5.0


def _start(args, cwd: Path) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "hexaload.cli", *map(str, args)], cwd=cwd, stdout=subprocess.PIPE,
        stderr=subprocess.PIPE, text=True, start_new_session=True,
    )  # fmt: skip


def _wait_until(proc: subprocess.Popen, ready, what: str, timeout: float = 300) -> None:
    t0 = time.monotonic()
    while not ready():
        if proc.poll() is not None:
            out, err = proc.communicate()
            raise AssertionError(f"the command ended (exit {proc.returncode}) before {what}:\n{err[-3000:]}")
        if time.monotonic() - t0 > timeout:
            proc.kill()
            raise AssertionError(f"timed out waiting for {what}")
        time.sleep(0.05)


def _workers(proc: subprocess.Popen) -> int:
    try:
        return len(psutil.Process(proc.pid).children(recursive=True))
    except psutil.NoSuchProcess:
        return 0


def _alive(procs) -> list[int]:
    out = []
    for p in procs:
        try:
            if p.is_running() and p.status() != psutil.STATUS_ZOMBIE:
                out.append(p.pid)
        except psutil.NoSuchProcess:
            pass
    return out


def _interrupt(proc: subprocess.Popen, sig: int) -> tuple[int, str]:
    """Send ``sig`` to the main process; check that its processes are gone within GRACE s.

    For SIGKILL the check runs before the killed process is reaped (as under a parent that reads
    its pipes first), so the workers must not rely on noticing that it was reaped.
    """
    kids = psutil.Process(proc.pid).children(recursive=True)
    assert len(kids) >= 2, f"expected worker processes, found {[k.cmdline() for k in kids]}"
    os.kill(proc.pid, sig)
    t0 = time.monotonic()
    while _alive(kids) and time.monotonic() - t0 < GRACE:
        time.sleep(0.05)
    survivors = _alive(kids)
    for pid in survivors:  # do not leave them behind if the check failed
        os.kill(pid, signal.SIGKILL)
    out, err = proc.communicate(timeout=120)
    assert not survivors, f"processes {survivors} outlived the main process by {GRACE:g} s after signal {sig}"
    return proc.returncode, err


def _check_term(proc: subprocess.Popen) -> None:
    code, err = _interrupt(proc, signal.SIGTERM)
    assert code == 143, err
    assert "interrupted; what was finished is kept; resume with: hexaload " in err, err
    assert "Traceback" not in err


def _check_kill(proc: subprocess.Popen) -> None:
    code, _ = _interrupt(proc, signal.SIGKILL)
    assert code == -signal.SIGKILL


def _rows(path: Path) -> int:
    try:
        return len(path.read_text(encoding="utf-8").splitlines()) - 1
    except OSError:
        return 0


def test_sample_survives_sigterm_and_sigkill(tmp_path):
    from hexaload.runs.sampling import sample_designs

    n = 4000  # a few seconds on two workers, so the signals arrive while it samples
    sample_designs(tmp_path / "reference.csv", n, 2)
    args = ["sample", "--n", n, "--seed", 2, "--out", "train.csv", "--jobs", 2, "-q"]
    rows = tmp_path / "train.csv.partial" / "rows.csv"
    proc = _start(args, tmp_path)
    _wait_until(proc, lambda: _rows(rows) >= 64, "two chunks")
    _check_term(proc)
    kept = _rows(rows)
    assert kept >= 64
    proc = _start(args, tmp_path)
    _wait_until(proc, lambda: _rows(rows) >= kept + 64, "two more chunks")
    _check_kill(proc)
    proc = subprocess.run([sys.executable, "-m", "hexaload.cli", *map(str, args)], cwd=tmp_path, capture_output=True,
                          text=True, timeout=600)  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert "resuming train.csv" in proc.stderr
    assert (tmp_path / "train.csv").read_bytes() == (tmp_path / "reference.csv").read_bytes()


def _generation(run: Path) -> int:
    try:
        return int(json.loads((run / "checkpoint" / "state.json").read_text())["generation"])
    except (OSError, ValueError, KeyError):
        return 0


def test_optimize_survives_sigterm_and_sigkill_and_resumes_on_another_scheduler(tmp_path):
    from hexaload.optimisation.problem import FullModelProblem
    from hexaload.optimisation.schemes import load_scheme
    from hexaload.runs.mechanism import run_scheme

    pop, gen = 60, 80  # seconds per run: the signals arrive mid-run
    run_scheme(FullModelProblem(jobs=2), load_scheme("unweighted"), tmp_path / "reference", seed=5, pop_size=pop,
               n_gen=gen, show_progress=False)  # fmt: skip
    args = ["optimize", "--model", "full", "--scheme", "unweighted", "--seed", 5, "--pop", pop, "--gen", gen,
            "--out", "run", "--checkpoint-every", 0, "-q"]  # fmt: skip
    run = tmp_path / "run"
    proc = _start([*args, "--jobs", 2], tmp_path)
    _wait_until(proc, lambda: _generation(run) >= 3, "generation 3")
    _check_term(proc)
    reached = _generation(run)
    proc = _start([*args, "--jobs", 2, "--resume"], tmp_path)
    _wait_until(proc, lambda: _generation(run) >= reached + 3, "three more generations")
    _check_kill(proc)
    # a run started on the local pool resumes on a Dask cluster: the scheduler is no setting
    pytest.importorskip("distributed")
    proc = subprocess.run([sys.executable, "-m", "hexaload.cli", *map(str, args), "--scheduler", "dask-local:2", "--resume"],
                          cwd=tmp_path, capture_output=True, text=True, timeout=600)  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert_same_folder(run, tmp_path / "reference", ignore=("history",))
    for g in range(1, gen + 1):  # every generation's population, whichever process made it
        name = f"generation_{g:04d}.csv"
        assert (run / "history" / name).read_bytes() == (tmp_path / "reference" / "history" / name).read_bytes()


def _stage_done(out: Path, name: str) -> bool:
    try:
        return bool(json.loads((out / "stages.json").read_text())["stages"].get(name, {}).get("done"))
    except (OSError, ValueError, KeyError):
        return False


def _finished_runs(out: Path) -> int:
    return len(list((out / "12_optimisers" / "runs").glob("*/seed_*/done.json")))


@pytest.mark.slow
def test_reproduce_survives_sigterm_and_sigkill(tmp_path, quick_study):
    out = tmp_path / "study"
    args = ["reproduce", "--out", out, "--quick", "--seed", 1, "-q"]  # --jobs 2 is the default
    proc = _start(args, tmp_path)
    # from the sampling stage on (the quick study's sampling itself is over in about a second)
    _wait_until(proc, lambda: (out / "04_samples").is_dir() and _workers(proc) >= 2, "the sampling stage")
    _check_term(proc)
    proc = _start(args, tmp_path)
    _wait_until(proc, lambda: _finished_runs(out) >= 2, "two Table 3 runs")
    _check_kill(proc)
    proc = subprocess.run([sys.executable, "-m", "hexaload.cli", *map(str, args)], cwd=tmp_path, capture_output=True,
                          text=True, timeout=900)  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    # NaN cells compare equal through their JSON text
    assert json.dumps(pinned_values(out), sort_keys=True) == json.dumps(pinned_values(quick_study), sort_keys=True)
    assert_same_folder(out, quick_study)


@pytest.mark.parametrize("signame, code", [("SIGTERM", 143), ("SIGINT", 130)])
def test_an_interrupt_that_surfaces_as_another_error_is_an_interrupt(monkeypatch, capsys, signame, code):
    """A signal that lands inside an import (a module imported on first use) comes out of the
    import as ``ImportError: initialization failed``: still exit 130/143 with the resume hint."""
    from hexaload.cli import main as cli_main

    def interrupted_inside_an_import(*args, **kwargs):
        cli_main._INTERRUPTED["signal"] = signame
        raise ImportError("initialization failed")

    monkeypatch.setattr(cli_main, "app", interrupted_inside_an_import)
    assert cli_main._main(["sample", "--n", "10", "--seed", "1", "--out", "x.csv"]) == code
    err = capsys.readouterr().err
    assert "interrupted; what was finished is kept; resume with: hexaload sample" in err
    assert "internal error" not in err


def test_an_error_without_an_interrupt_is_reported_as_such(monkeypatch, capsys):
    from hexaload.cli import main as cli_main

    def fails(*args, **kwargs):
        raise ImportError("initialization failed")

    monkeypatch.setattr(cli_main, "app", fails)
    assert cli_main._main(["sample"]) == 3
    assert "internal error (ImportError: initialization failed)" in capsys.readouterr().err


@pytest.mark.filterwarnings("ignore::pytest.PytestUnraisableExceptionWarning")  # the planted, dropped one
def test_an_interrupt_lost_in_a_weakref_callback_is_delivered_again(monkeypatch, capsys):
    """The exception a signal handler raises inside a weakref callback is printed and dropped by
    Python ("Exception ignored"), and the command would run on; the signal is delivered again
    until the command takes it: exit 143 with the resume hint."""
    import weakref

    from hexaload.cli import main as cli_main

    after_the_lost_one = []

    def runs_on_after_a_lost_interrupt(*args, **kwargs):
        class Thing:
            pass

        def callback(_ref):
            os.kill(os.getpid(), signal.SIGTERM)
            for _ in range(200):  # the handler runs here, inside the callback
                time.sleep(0.001)

        thing = Thing()
        ref = weakref.ref(thing, callback)  # noqa: F841 - kept alive until the object dies
        del thing  # the callback runs now; the Terminated it raises is dropped
        after_the_lost_one.append(cli_main._INTERRUPTED["signal"])
        deadline = time.monotonic() + 10 * cli_main.REDELIVERY_S + 5
        while time.monotonic() < deadline:
            time.sleep(0.01)
        # not delivered again: the command ends normally (exit 0), which the test refuses

    monkeypatch.setattr(cli_main, "app", runs_on_after_a_lost_interrupt)
    assert cli_main._main(["sample", "--n", "10", "--seed", "1", "--out", "x.csv"]) == 143
    assert after_the_lost_one == ["SIGTERM"]  # the first delivery was noted, its exception lost
    assert "interrupted; what was finished is kept; resume with: hexaload sample" in capsys.readouterr().err
