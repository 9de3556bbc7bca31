"""The model commands run as a subprocess in tmp_path: evaluate, workspace, rig, calibrate."""

from __future__ import annotations

import csv
import json
import subprocess
import sys

import numpy as np
import pytest

from hexaload.model import Design, compute_indices


def run(*args, cwd, check=True):
    proc = subprocess.run(
        [sys.executable, "-m", "hexaload.cli", *map(str, args)],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=600,
    )
    if check and proc.returncode != 0:
        raise AssertionError(f"exit {proc.returncode}\nstdout:\n{proc.stdout}\nstderr:\n{proc.stderr}")
    return proc


def test_evaluate_json_matches_library(tmp_path):
    proc = run("evaluate", "--design", "300,25,25,0.9,350", "--json", cwd=tmp_path)
    out = json.loads(proc.stdout)
    ref = compute_indices(Design.from_name("baseline"))
    assert out["wsi_deg"] == pytest.approx(float(ref.wsi_deg))
    assert out["gsi_kn_per_um"] == pytest.approx(float(ref.gsi_kn_per_um))
    assert out["gli"] == pytest.approx(float(ref.gli))
    assert out["wsi_limit"]["constraint"] in ("leg_too_short", "leg_too_long", "u_joint", "s_joint", "singular", "psi_search_max")
    assert out["design"]["stroke"] == 350
    assert out["rig"]["base_radius"] > 0


def test_evaluate_rig_override(tmp_path):
    (tmp_path / "rig.toml").write_text("[rig]\npsi_search_max = 5.0\n")
    out = json.loads(run("evaluate", "-d", "baseline", "--rig", "rig.toml", "--json", cwd=tmp_path).stdout)
    assert out["wsi_deg"] == pytest.approx(5.0)
    assert out["wsi_limit"]["constraint"] == "psi_search_max"
    assert out["rig"]["psi_search_max"] == 5.0


def test_evaluate_default_is_the_paper_designs(tmp_path):
    proc = run("evaluate", "--json", cwd=tmp_path)
    out = json.loads(proc.stdout)
    assert [r["label"] for r in out["results"]] == ["baseline", "paper-optimum"]
    assert out["results"][0]["paper_table4"]["wsi_deg"] == 19.8


def write_designs(path, rows, header="rod_length,theta_platform,theta_base,radius_ratio,stroke"):
    path.write_text(header + "\n" + "\n".join(",".join(map(str, r)) for r in rows) + "\n")


@pytest.mark.parametrize("jobs", [1, 2])
def test_evaluate_csv(tmp_path, rng, jobs):
    from tests.conftest import random_designs

    X = random_designs(rng, 40)
    write_designs(tmp_path / "in.csv", X.tolist())
    run("evaluate", "--designs", "in.csv", "--out", "out.csv", "--jobs", jobs, "-q", cwd=tmp_path)
    with open(tmp_path / "out.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 40
    assert {"wsi_deg", "gsi_kn_per_um", "gli", "wsi_limit"} <= set(rows[0])
    ref = compute_indices(X[[0, 39]])
    assert float(rows[0]["wsi_deg"]) == pytest.approx(ref.wsi_deg[0])
    assert float(rows[39]["gli"]) == pytest.approx(ref.gli[1])
    assert float(rows[5]["stroke"]) == X[5, 4]


# ---------------------------------------------------------------------------------------------
# bad input: non-zero exit, a message naming the parameter/line, range and value; nothing written


@pytest.mark.parametrize(
    ("design", "words"),
    [
        ("300,25,25,0.9,-600", ["stroke", "> 0 mm", "-600.0"]),
        ("300,25,25,0,350", ["radius_ratio", "> 0", "0.0"]),
        ("-100,25,25,0.9,350", ["rod_length", "> 0 mm", "-100.0"]),
        ("300,130,25,0.9,350", ["theta_platform", "(0, 120) deg", "130.0"]),
        ("300,25,25,0.9", ["5", "comma-separated"]),
        ("300,25,abc,0.9,350", ["theta_base", "number", "abc"]),
        ("nonsense", ["baseline", "paper-optimum"]),
    ],
)
def test_evaluate_bad_design(tmp_path, design, words):
    proc = run("evaluate", "--design", design, cwd=tmp_path, check=False)
    assert proc.returncode == 2
    for w in words:
        assert w in proc.stderr, (w, proc.stderr)


@pytest.mark.parametrize(
    ("toml", "words"),
    [
        ("[rig\nbase_radius = 3\n", ["malformed TOML", "line 1"]),
        ("[rig]\nbase_radius = -3\n", ["base_radius", "(0, 10000]", "-3"]),
        ("[rig]\nbase_radious = 300\n", ["unknown", "base_radious"]),
        ("[rig]\nloading_side = 'sideways'\n", ["loading_side", "outboard", "sideways"]),
        ("[other]\nx = 1\n", ["no [rig] table"]),
    ],
)
def test_bad_rig_file(tmp_path, toml, words):
    (tmp_path / "rig.toml").write_text(toml)
    proc = run("evaluate", "-d", "baseline", "--rig", "rig.toml", cwd=tmp_path, check=False)
    assert proc.returncode == 2
    for w in words:
        assert w in proc.stderr, (w, proc.stderr)


def test_bad_designs_csv_missing_column(tmp_path):
    write_designs(tmp_path / "in.csv", [[300, 25, 25, 0.9]], header="rod_length,theta_platform,theta_base,radius_ratio")
    proc = run("evaluate", "--designs", "in.csv", "--out", "out.csv", cwd=tmp_path, check=False)
    assert proc.returncode == 2
    assert "stroke" in proc.stderr and "line 1" in proc.stderr
    assert not (tmp_path / "out.csv").exists()


def test_bad_designs_csv_non_number_on_line_17(tmp_path):
    rows = [[300, 25, 25, 0.9, 350]] * 20
    rows = [list(r) for r in rows]
    rows[15][3] = "x0.9"  # data row 16 is line 17 (the header is line 1)
    write_designs(tmp_path / "in.csv", rows)
    proc = run("evaluate", "--designs", "in.csv", "--out", "out.csv", cwd=tmp_path, check=False)
    assert proc.returncode == 2
    assert "line 17" in proc.stderr and "radius_ratio" in proc.stderr and "x0.9" in proc.stderr
    assert not (tmp_path / "out.csv").exists()


def test_bad_designs_csv_out_of_range_row(tmp_path):
    rows = [[300, 25, 25, 0.9, 350]] * 5
    rows = [list(r) for r in rows]
    rows[2][0] = -900  # physically invalid (a design outside the paper's box is valid)
    write_designs(tmp_path / "in.csv", rows)
    proc = run("evaluate", "--designs", "in.csv", "--out", "out.csv", cwd=tmp_path, check=False)
    assert proc.returncode == 2
    assert "line 4" in proc.stderr and "rod_length must be a finite number > 0 mm, got -900.0" in proc.stderr
    assert not (tmp_path / "out.csv").exists()


def test_existing_output_is_not_clobbered_by_a_failed_run(tmp_path):
    (tmp_path / "out.csv").write_text("keep me\n")
    write_designs(tmp_path / "in.csv", [[300, 25, 25, 0.9, "oops"]])
    proc = run("evaluate", "--designs", "in.csv", "--out", "out.csv", cwd=tmp_path, check=False)
    assert proc.returncode == 2
    assert (tmp_path / "out.csv").read_text() == "keep me\n"


# ---------------------------------------------------------------------------------------------


def test_rig_show_round_trips(tmp_path):
    text = run("rig", "show", cwd=tmp_path).stdout
    (tmp_path / "rig.toml").write_text(text)
    again = run("rig", "show", "--rig", "rig.toml", cwd=tmp_path).stdout
    assert again == text
    assert "[rig]" in text and "base_radius" in text


def test_workspace_writes_figures(tmp_path):
    run("workspace", "-d", "baseline", "-d", "paper-optimum", "--out", "ws", "--phi-step", "10", "--n-psi", "10", cwd=tmp_path)
    for name in ("figure2_workspace.png", "figure10_workspace.png", "boundary.csv", "run.json"):
        assert (tmp_path / "ws" / name).stat().st_size > 0
    info = json.loads((tmp_path / "ws" / "run.json").read_text())
    assert info["versions"]["numpy"] == np.__version__
    assert len(info["config"]["designs"]) == 2


def test_calibrate_small_run(tmp_path):
    run("calibrate", "--samples", "3", "--refine", "1", "--refine-iter", "5", "--out", "cal", "-q", cwd=tmp_path)
    report = (tmp_path / "cal" / "report.md").read_text()
    assert "Closest rig to Table 4" in report and "19.8" in report
    assert "[rig]" in (tmp_path / "cal" / "best_rig.toml").read_text()
    with open(tmp_path / "cal" / "samples.csv") as fh:
        rows = list(csv.DictReader(fh))
    stages = [r["stage"] for r in rows]
    assert stages.count("lhs") == 3 * 2  # 3 samples per loading side
    assert 1 <= stages.count("refine") <= 5 + 1  # Nelder-Mead may overshoot maxfev by one simplex step
    assert {"rms", "wsi_init", "gli_opt", "loading_side"} <= set(rows[0])
