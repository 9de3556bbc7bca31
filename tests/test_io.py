"""Shared infrastructure: atomic writes, staged folders, CSV reading, run metadata, map_tasks."""

from __future__ import annotations

import json
import os
import stat
import time

import hypothesis.extra.numpy as hnp
import hypothesis.strategies as st
import numpy as np
import pytest
from hypothesis import given, settings

from hexaload.execution import map_tasks
from hexaload.io import (
    atomic_write_text,
    read_numeric_csv,
    staged_dir,
    table_to_markdown,
    write_csv,
)
from hexaload.runs.metadata import read_run_info, write_run_info, write_sidecar_info


def test_atomic_write_leaves_old_file_on_error(tmp_path):
    path = tmp_path / "a.txt"
    atomic_write_text(path, "old")
    from hexaload.io import atomic_path

    with pytest.raises(RuntimeError):
        with atomic_path(path) as tmp:
            tmp.write_text("half")
            raise RuntimeError("boom")
    assert path.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["a.txt"]  # no temporary left behind
    mode = stat.S_IMODE(os.stat(path).st_mode)
    umask = os.umask(0)
    os.umask(umask)
    assert mode == 0o666 & ~umask


def test_staged_dir_is_all_or_nothing(tmp_path):
    out = tmp_path / "out"
    with pytest.raises(KeyError):
        with staged_dir(out) as d:
            (d / "x.csv").write_text("1")
            raise KeyError("fail")
    assert not out.exists()
    with staged_dir(out) as d:
        (d / "x.csv").write_text("1")
    assert (out / "x.csv").read_text() == "1"


def test_csv_round_trip_and_line_numbers(tmp_path):
    write_csv(tmp_path / "t.csv", {"a": [1.0, 0.1 + 0.2], "b": [3, 4], "c": ["x", "y"]})
    cols = read_numeric_csv(tmp_path / "t.csv", ["a", "b"])
    assert cols["a"][1] == 0.1 + 0.2  # exact float round trip
    (tmp_path / "bad.csv").write_text("a,b\n1,2\n\n\n3,oops\n")
    with pytest.raises(ValueError, match=r"line 5, column b: not a number: 'oops'"):
        read_numeric_csv(tmp_path / "bad.csv", ["a", "b"])
    (tmp_path / "nan.csv").write_text("a,b\n1,nan\n")
    with pytest.raises(ValueError, match="line 2, column b: value must be finite"):
        read_numeric_csv(tmp_path / "nan.csv", ["a", "b"])
    (tmp_path / "short.csv").write_text("a,b\n1\n")
    with pytest.raises(ValueError, match="line 2: 1 fields"):
        read_numeric_csv(tmp_path / "short.csv", ["a", "b"])


def test_markdown_table():
    md = table_to_markdown(["x", "y"], [[1, 2.5]])
    assert md.splitlines() == ["| x | y |", "|---|---|", "| 1 | 2.5 |"]


def test_run_info_records_config_seed_versions(tmp_path):
    write_run_info(tmp_path, command="demo", config={"a": np.arange(3)}, seed=0)
    info = read_run_info(tmp_path)
    assert info["seed"] == 0 and info["config"] == {"a": [0, 1, 2]}
    assert info["versions"]["numpy"] == np.__version__
    side = write_sidecar_info(tmp_path / "plan.csv", command="plan", config={}, seed=None)
    assert side.name == "plan.csv.run.json" and json.loads(side.read_text())["command"] == "plan"


def _square(x):
    return x * x


def _slow(x):
    time.sleep(0.2)
    return x


def test_map_tasks_in_order_in_and_out_of_process():
    assert map_tasks(_square, range(7), jobs=1) == [x * x for x in range(7)]
    seen = []
    assert map_tasks(_square, range(7), jobs=2, on_done=lambda t, r: seen.append(t)) == [x * x for x in range(7)]
    assert seen == list(range(7))
    with pytest.raises(ValueError, match="jobs"):
        map_tasks(_square, [1], jobs=0)


def test_map_tasks_stops_early_when_on_done_fails():
    def fail(task, result):
        raise RuntimeError("stop")

    t0 = time.perf_counter()
    with pytest.raises(RuntimeError, match="stop"):
        map_tasks(_slow, range(40), jobs=2, on_done=fail)
    # 40 tasks of 0.2 s on 2 workers would take 4 s; the queue is cancelled after the first
    assert time.perf_counter() - t0 < 2.5


@settings(max_examples=200, deadline=None)
@given(
    hnp.arrays(
        dtype=st.sampled_from([np.float64, np.float32, np.int64, np.uint8, np.bool_]),
        shape=st.integers(0, 40),
        elements=None,
    ),
    st.sampled_from([6, 17]),
)
def test_csv_columns_are_written_as_the_cell_by_cell_format(tmp_path_factory, values, digits):
    """The column-wise conversion of numeric arrays writes exactly what format_number writes
    cell by cell (NaN, infinities, signed zeros, subnormals, integers, booleans)."""
    from hexaload.io.tables import format_number

    path = tmp_path_factory.mktemp("csv") / "t.csv"
    write_csv(path, {"a": values, "b": list(values.tolist())}, digits=digits)
    lines = path.read_text(encoding="utf-8").splitlines()
    expected = [format_number(v, digits) for v in values.tolist()]
    assert lines[0] == "a,b"
    assert lines[1:] == [f"{e},{e}" for e in expected]
