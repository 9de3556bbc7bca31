"""LHS sampling of the design box: determinism, the file, and resuming an interrupted run."""

from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from hexaload.model import GENE_BOUNDS, GENE_NAMES, compute_indices
from hexaload.runs.sampling import (
    SAMPLE_COLUMNS,
    SamplingRun,
    lhs_designs,
    partial_dir,
    run_info_path,
    sample_designs,
)


def read_rows(path):
    with open(path, newline="") as fh:
        return list(csv.reader(fh))


def cli(*args, cwd, check=True):
    proc = subprocess.run(
        [sys.executable, "-m", "hexaload.cli", *map(str, args)], cwd=cwd, capture_output=True, text=True, timeout=300
    )
    if check and proc.returncode != 0:
        raise AssertionError(f"exit {proc.returncode}\nstdout:\n{proc.stdout}\nstderr:\n{proc.stderr}")
    return proc


# ---------------------------------------------------------------------------------------------
# the Latin hypercube


def test_lhs_is_a_latin_hypercube_in_the_box():
    n = 50
    X = lhs_designs(n, 0)
    assert X.shape == (n, 5)
    lo, hi = GENE_BOUNDS[:, 0], GENE_BOUNDS[:, 1]
    assert np.all(X >= lo) and np.all(X <= hi)
    cells = np.floor((X - lo) / (hi - lo) * n).astype(int)
    for j in range(5):  # one point in each of the n strata of every gene
        assert sorted(cells[:, j]) == list(range(n))


def test_same_seed_same_designs_different_seed_different():
    np.testing.assert_array_equal(lhs_designs(30, 0), lhs_designs(30, 0))
    a, b = lhs_designs(30, 1), lhs_designs(30, 2)
    assert not np.any(np.all(a == b, axis=1))  # no design in common


@pytest.mark.parametrize(("kw", "word"), [({"n": 0, "seed": 1}, "n must"), ({"n": 5, "seed": -1}, "seed must"),
                                          ({"n": 2.5, "seed": 1}, "n must")])  # fmt: skip
def test_lhs_rejects_bad_arguments(kw, word):
    with pytest.raises(ValueError, match=word):
        lhs_designs(**kw)


# ---------------------------------------------------------------------------------------------
# the sample file


def test_sample_file_columns_values_and_metadata(tmp_path):
    out = tmp_path / "s.csv"
    res = sample_designs(out, 12, 0, chunk=5)
    assert res.evaluated_rows == 12 and res.resumed_rows == 0
    rows = read_rows(out)
    assert rows[0] == list(SAMPLE_COLUMNS)
    assert [r[0] for r in rows[1:]] == [str(i) for i in range(12)]
    X = np.array([[float(v) for v in r[1:6]] for r in rows[1:]])
    np.testing.assert_array_equal(X, lhs_designs(12, 0))
    ref = compute_indices(X[:5])  # the first chunk, evaluated as one batch
    np.testing.assert_array_equal([float(r[6]) for r in rows[1:6]], ref.wsi_deg)
    np.testing.assert_array_equal([float(r[8]) for r in rows[1:6]], ref.gli)
    assert not partial_dir(out).exists()
    info = json.loads(run_info_path(out).read_text())
    assert info["seed"] == 0 and info["config"]["n"] == 12 and info["config"]["chunk"] == 5
    assert "numpy" in info["versions"]


def test_same_seed_same_file_and_jobs_do_not_matter(tmp_path):
    sample_designs(tmp_path / "a.csv", 20, 3, chunk=4)
    sample_designs(tmp_path / "b.csv", 20, 3, chunk=4, jobs=2)
    assert (tmp_path / "a.csv").read_bytes() == (tmp_path / "b.csv").read_bytes()


class Stop(Exception):
    pass


def test_injected_failure_then_resume_equals_uninterrupted(tmp_path):
    ref = tmp_path / "ref.csv"
    sample_designs(ref, 30, 7, chunk=4)
    out = tmp_path / "out.csv"
    seen = []

    def fail_after_three(k):
        seen.append(k)
        if len(seen) == 3:
            raise Stop

    with pytest.raises(Stop):
        sample_designs(out, 30, 7, chunk=4, on_progress=fail_after_three)
    assert not out.exists()
    run = SamplingRun.open(out, 30, 7)
    assert run.done == 12 and run.chunk == 4
    res = run.run()
    assert res.resumed_rows == 12 and res.evaluated_rows == 18
    assert out.read_bytes() == ref.read_bytes()


def test_torn_line_and_incomplete_chunk_are_dropped_and_redone(tmp_path):
    ref = tmp_path / "ref.csv"
    sample_designs(ref, 16, 5, chunk=4)
    out = tmp_path / "out.csv"
    with pytest.raises(Stop):
        sample_designs(out, 16, 5, chunk=4, on_progress=lambda k: (_ for _ in ()).throw(Stop))
    rows_file = partial_dir(out) / "rows.csv"
    lines = rows_file.read_text().splitlines(keepends=True)
    assert len(lines) == 1 + 4
    # a complete row of the next chunk and a torn one, as a kill during a write would leave
    ref_lines = ref.read_text().splitlines(keepends=True)
    rows_file.write_text("".join(lines) + ref_lines[5] + ref_lines[6][:17])
    run = SamplingRun.open(out, 16, 5)
    assert run.done == 4 and run.dropped == 2
    run.run()
    assert out.read_bytes() == ref.read_bytes()


def test_corrupt_row_is_refused(tmp_path):
    out = tmp_path / "out.csv"
    with pytest.raises(Stop):
        sample_designs(out, 8, 5, chunk=4, on_progress=lambda k: (_ for _ in ()).throw(Stop))
    rows_file = partial_dir(out) / "rows.csv"
    text = rows_file.read_text().splitlines(keepends=True)
    fields = text[2].split(",")
    fields[1] = "301.5"
    text[2] = ",".join(fields)
    rows_file.write_text("".join(text))
    with pytest.raises(ValueError, match=r"line 3: the genes differ"):
        SamplingRun.open(out, 8, 5)


def test_resume_with_other_settings_is_refused(tmp_path):
    from hexaload.model import Rig

    out = tmp_path / "out.csv"
    with pytest.raises(Stop):
        sample_designs(out, 8, 5, chunk=4, on_progress=lambda k: (_ for _ in ()).throw(Stop))
    with pytest.raises(ValueError, match=r"different seed .*5 -> 6"):
        SamplingRun.open(out, 8, 6)
    with pytest.raises(ValueError, match=r"different n"):
        SamplingRun.open(out, 9, 5)
    with pytest.raises(ValueError, match=r"different rig .*base_radius"):
        SamplingRun.open(out, 8, 5, rig=Rig(base_radius=500))
    with pytest.raises(ValueError, match=r"chunk=4, not 2"):
        SamplingRun.open(out, 8, 5, chunk=2)
    # --overwrite starts again
    res = sample_designs(out, 8, 6, overwrite=True)
    assert res.resumed_rows == 0 and out.exists()


def test_finished_output_is_kept_or_refused(tmp_path):
    out = tmp_path / "out.csv"
    sample_designs(out, 6, 0)
    again = sample_designs(out, 6, 0)
    assert again.already_complete and again.evaluated_rows == 0
    with pytest.raises(ValueError, match="exists and was not made by this request"):
        SamplingRun.open(out, 6, 1)


def test_a_running_sample_is_locked(tmp_path):
    out = tmp_path / "out.csv"
    run = SamplingRun.open(out, 6, 0)
    try:
        with pytest.raises(ValueError, match="another hexaload process"):
            SamplingRun.open(out, 6, 0)
    finally:
        run.close()


# ---------------------------------------------------------------------------------------------
# the command, killed with SIGKILL and resumed


def test_cli_killed_mid_run_resumes_row_for_row(tmp_path):
    n, chunk, seed = 240, 4, 11
    ref = tmp_path / "ref.csv"
    sample_designs(ref, n, seed, chunk=chunk)
    rows_file = partial_dir(tmp_path / "out.csv") / "rows.csv"
    cmd = [sys.executable, "-m", "hexaload.cli", "sample", "--n", n, "--seed", seed, "--out", "out.csv",
           "--chunk", chunk, "--jobs", 2, "-q"]  # fmt: skip
    proc = subprocess.Popen(list(map(str, cmd)), cwd=tmp_path, start_new_session=True,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)  # fmt: skip
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline:
            if rows_file.exists() and rows_file.read_bytes().count(b"\n") > 1 + 3 * chunk:
                break
            if proc.poll() is not None:
                break
            time.sleep(0.005)
        assert proc.poll() is None, "the run ended before it could be killed"
        os.killpg(proc.pid, signal.SIGKILL)  # the command and its workers
    finally:
        proc.wait(timeout=60)
    assert not (tmp_path / "out.csv").exists()
    done_before = rows_file.read_bytes().count(b"\n") - 1
    assert 0 < done_before < n
    res = cli("sample", "--n", n, "--seed", seed, "--out", "out.csv", "--jobs", 2, "-q", cwd=tmp_path)
    assert "resuming out.csv" in res.stderr
    assert (tmp_path / "out.csv").read_bytes() == ref.read_bytes()
    assert not partial_dir(tmp_path / "out.csv").exists()


def test_cli_writes_the_file_and_reports_errors(tmp_path):
    cli("sample", "--n", 5, "--seed", 0, "--out", "h.csv", "-q", cwd=tmp_path)
    rows = read_rows(tmp_path / "h.csv")
    assert rows[0][1:6] == list(GENE_NAMES) and len(rows) == 6
    assert (tmp_path / "h.csv.run.json").exists()
    bad = cli("sample", "--n", 0, "--seed", 0, "--out", "x.csv", cwd=tmp_path, check=False)
    assert bad.returncode == 2 and "n must be an integer >= 1, got 0" in bad.stderr
    bad = cli("sample", "--n", 5, "--seed", 1, "--out", "h.csv", cwd=tmp_path, check=False)
    assert bad.returncode == 2 and "--overwrite" in bad.stderr
    (tmp_path / "rig.toml").write_text("[rig]\nbase_radius = -1\n")
    bad = cli("sample", "--n", 5, "--seed", 0, "--out", "y.csv", "--rig", "rig.toml", cwd=tmp_path, check=False)
    assert bad.returncode == 2 and "base_radius" in bad.stderr
    assert not (tmp_path / "y.csv").exists() and not partial_dir(tmp_path / "y.csv").exists()
