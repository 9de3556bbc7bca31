"""fit (Table 1, Figure 5, hold-out) and sensitivity (Figure 6, eta.json, Sobol') on small data sets."""

from __future__ import annotations

import csv
import json
import subprocess
import sys

import numpy as np
import pytest

from hexaload.model import GENE_NAMES
from hexaload.model.vocabulary import OBJECTIVES
from hexaload.runs.sampling import sample_designs
from hexaload.studies.fit import cross_validate, fold_indices, holdout_metrics, read_samples
from hexaload.surrogate.eta import read_eta_file
from hexaload.surrogate.surrogates import SurrogateSet


def cli(*args, cwd, check=True):
    proc = subprocess.run(
        [sys.executable, "-m", "hexaload.cli", *map(str, args)], cwd=cwd, capture_output=True, text=True, timeout=300
    )
    if check and proc.returncode != 0:
        raise AssertionError(f"exit {proc.returncode}\nstdout:\n{proc.stdout}\nstderr:\n{proc.stderr}")
    return proc


@pytest.fixture(scope="module")
def data(tmp_path_factory):
    d = tmp_path_factory.mktemp("surrogate")
    sample_designs(d / "train.csv", 150, 1, jobs=2)
    sample_designs(d / "holdout.csv", 60, 2, jobs=2)
    return d


@pytest.fixture(scope="module")
def fitted(data):
    proc = cli("fit", "--train", "train.csv", "--holdout", "holdout.csv", "--out", "models", "-q", "--jobs", 2, cwd=data)
    return data / "models", proc


def read_dicts(path):
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


# ---------------------------------------------------------------------------------------------
# library


def test_fold_split_is_seeded_and_a_partition():
    a, b = fold_indices(23, 10, 0), fold_indices(23, 10, 0)
    assert all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))
    assert sorted(np.concatenate(a).tolist()) == list(range(23))
    assert {len(x) for x in a} == {2, 3}
    assert not all(np.array_equal(x, y) for x, y in zip(a, fold_indices(23, 10, 1), strict=True))
    with pytest.raises(ValueError, match="at least 10 rows"):
        fold_indices(9, 10, 0)
    with pytest.raises(ValueError, match="folds must be"):
        fold_indices(20, 1, 0)


def test_cross_validation_metrics_by_hand(rng):
    X = 300 + rng.random((120, 5)) * [500, 25, 25, 0.5, 200]
    Y = np.column_stack([0.1 * X[:, 0], np.maximum(X[:, 4] - 400, 0) * 0.01, X[:, 3] * 3 + rng.normal(0, 0.05, 120)])
    cv = cross_validate(X, Y, folds=5, seed=3)
    for j, o in enumerate(OBJECTIVES):
        e = Y[:, j] - cv.predictions[:, j]
        met = cv.metrics[o]
        assert met["mse"] == pytest.approx(np.mean(e**2))
        assert met["r2"] == pytest.approx(1 - np.sum(e**2) / np.sum((Y[:, j] - Y[:, j].mean()) ** 2))
        assert met["nrmse"] == pytest.approx(np.sqrt(met["mse"]) / np.ptp(Y[:, j]))
        folds = [r for r in cv.folds if r["objective"] == o]
        assert met["gcv"] == pytest.approx(np.mean([r["gcv"] for r in folds]))
        assert sum(r["n_test"] for r in folds) == 120
    assert cv.metrics["wsi_deg"]["r2"] > 0.999  # linear: recovered exactly
    assert cv.metrics["gsi_kn_per_um"]["r2"] > 0.999  # one hinge
    again = cross_validate(X, Y, folds=5, seed=3, jobs=2)
    np.testing.assert_array_equal(again.predictions, cv.predictions)


def test_holdout_metrics_by_hand(fitted, data):
    models = SurrogateSet.load(fitted[0])
    ho = read_samples(data / "holdout.csv")
    met, pred = holdout_metrics(models, ho.X, ho.Y)
    r = ho.Y[:, 0] - pred[:, 0]
    mu, sd = r.mean(), r.std(ddof=1)
    assert met["wsi_deg"]["mean_residual"] == pytest.approx(mu)
    assert met["wsi_deg"]["rmse"] == pytest.approx(np.sqrt(np.mean(r**2)))
    assert met["wsi_deg"]["inside_1.96sigma"] == pytest.approx(np.mean(np.abs(r - mu) <= 1.96 * sd))


# ---------------------------------------------------------------------------------------------
# fit


def test_fit_writes_the_surrogate_folder_and_reports(fitted, data):
    out, proc = fitted
    for name in ("surrogates.json", "wsi_deg.json", "gsi_kn_per_um.json", "gli.json", "table1.csv", "table1.md",
                 "cv_folds.csv", "cv_predictions.csv", "holdout_metrics.csv", "holdout_metrics.md",
                 "holdout_residuals.csv", "figure5_residuals.png", "run.json", "wsi_deg.summary.txt",
                 "gsi_kn_per_um.summary.txt", "gli.summary.txt"):  # fmt: skip
        assert (out / name).exists(), name
    assert not (out / "excluded_rows.csv").exists()
    table = {r["metric"]: r for r in read_dicts(out / "table1.csv")}
    assert list(table)[:4] == ["mse", "r2", "gcv", "nrmse"]
    assert float(table["r2"]["gsi_kn_per_um"]) > 0.8
    assert float(table["mse"]["paper_wsi_deg"]) == 0.202
    assert table["rows"]["gli"] == "150"
    assert "paper" in (out / "table1.md").read_text()
    models = SurrogateSet.load(out)
    ho = read_samples(data / "holdout.csv")
    assert models.predict(ho.X).shape == (60, 3)
    assert models.models["gli"].degree == 2
    res = read_dicts(out / "holdout_residuals.csv")
    assert len(res) == 60 and float(res[0]["gli_residual"]) == pytest.approx(
        float(res[0]["gli"]) - float(res[0]["gli_pred"])
    )
    info = json.loads((out / "run.json").read_text())
    assert info["config"]["folds"] == 10 and info["seed"] == 0
    assert info["config"]["sample_files"]["train"]["seed"] == 1
    assert "Selected" in (out / "gli.summary.txt").read_text()
    assert "R²" in proc.stdout


def write_modified(src, dst, edit):
    rows = read_dicts(src)
    edit(rows)
    with open(dst, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)


def test_fit_nan_objective_is_an_error_or_dropped_and_reported(data):
    def nan_row(rows):
        rows[4]["gsi_kn_per_um"] = "nan"
        rows[4]["gli"] = "nan"

    write_modified(data / "train.csv", data / "train_nan.csv", nan_row)
    bad = cli("fit", "--train", "train_nan.csv", "--holdout", "holdout.csv", "--out", "nan1", cwd=data, check=False)
    assert bad.returncode == 2
    assert "1 row(s) with a NaN objective" in bad.stderr and "line 6 (gsi_kn_per_um/gli)" in bad.stderr
    assert "--drop-nan" in bad.stderr and not (data / "nan1").exists()
    ok = cli("fit", "--train", "train_nan.csv", "--holdout", "holdout.csv", "--out", "nan2", "--drop-nan", "-q",
             "--folds", 5, cwd=data)  # fmt: skip
    assert "left out 1 row(s)" in ok.stderr
    ex = read_dicts(data / "nan2" / "excluded_rows.csv")
    assert ex == [{"file": "train", "line": "6", "sample": "4", "nan_columns": "gsi_kn_per_um gli"}]
    info = json.loads((data / "nan2" / "run.json").read_text())
    assert info["config"]["train_rows"] == 149 and info["config"]["excluded_rows"][0]["line"] == 6


def test_fit_error_paths(data):
    def drop_gli(rows):
        for r in rows:
            del r["gli"]

    write_modified(data / "train.csv", data / "train_nogli.csv", drop_gli)
    bad = cli("fit", "--train", "train_nogli.csv", "--holdout", "holdout.csv", "--out", "e1", cwd=data, check=False)
    assert bad.returncode == 2 and "line 1: missing column(s) gli" in bad.stderr

    def out_of_box(rows):
        rows[2]["stroke"] = "650"

    write_modified(data / "train.csv", data / "train_box.csv", out_of_box)
    bad = cli("fit", "--train", "train_box.csv", "--holdout", "holdout.csv", "--out", "e2", cwd=data, check=False)
    assert bad.returncode == 2 and "line 4: stroke must lie in [300, 500] mm, got 650" in bad.stderr
    bad = cli("fit", "--train", "train.csv", "--holdout", "train.csv", "--out", "e3", cwd=data, check=False)
    assert bad.returncode == 2 and "150 design(s) also in the training set" in bad.stderr
    bad = cli("fit", "--train", "train.csv", "--holdout", "holdout.csv", "--out", "e4", "--degree", 0, cwd=data,
              check=False)  # fmt: skip
    assert bad.returncode == 2 and "degree must be an integer in [1, 5], got 0" in bad.stderr
    bad = cli("fit", "--train", "missing.csv", "--holdout", "holdout.csv", "--out", "e5", cwd=data, check=False)
    assert bad.returncode == 2 and "missing.csv" in bad.stderr
    assert not any((data / f"e{k}").exists() for k in range(1, 6))


# ---------------------------------------------------------------------------------------------
# sensitivity


def test_sensitivity_writes_eta_figure6_and_sobol(fitted, data):
    out = data / "sens"
    proc = cli("sensitivity", "--models", "models", "--out", "sens", "--sobol-n", 256, cwd=data)
    for name in ("eta.json", "importance.csv", "figure6_importance.png", "sobol.csv", "sobol_indices.png",
                 "rankings.md", "ranking_comparison.png", "run.json"):  # fmt: skip
        assert (out / name).exists(), name
    eta = read_eta_file(out / "eta.json")
    for k in ("gsi", "wsi", "gli"):
        assert eta[k].sum() == pytest.approx(20.0)  # the paper's sum rule
    np.testing.assert_allclose(eta["unweighted"], 20.0)
    doc = json.loads((out / "eta.json").read_text())
    assert doc["criterion"] == "gcv" and doc["normalisation"] == "sum"
    models = SurrogateSet.load(data / "models")
    gcv = np.maximum(models.models["wsi_deg"].importance("gcv"), 0)
    np.testing.assert_allclose(doc["sensitivity"]["wsi"], gcv)
    sob = read_dicts(out / "sobol.csv")
    assert len(sob) == 15 and {r["gene"] for r in sob} == set(GENE_NAMES)
    for r in sob:
        assert float(r["ST_conf"]) >= 0 and -0.2 < float(r["S1"]) < 1.2
    assert "### WSI (deg)" in (out / "rankings.md").read_text()
    assert "top 3 MARS" in proc.stdout


def test_sobol_indices_are_seeded_also_with_seed_0(fitted):
    from hexaload.surrogate.sensitivity import sobol_indices

    models = SurrogateSet.load(fitted[0])
    a = sobol_indices(models, n_base=64, seed=0, num_resamples=20)
    np.random.seed(123)  # SALib falls back to the global state when its seed is 0
    b = sobol_indices(models, n_base=64, seed=0, num_resamples=20)
    c = sobol_indices(models, n_base=64, seed=1, num_resamples=20)
    for o in OBJECTIVES:
        for k in ("S1", "S1_conf", "ST", "ST_conf"):
            np.testing.assert_array_equal(a[o][k], b[o][k])
    assert not np.array_equal(a["gli"]["ST"], c["gli"]["ST"])


def test_sensitivity_default_folder_and_options(fitted, data):
    cli("sensitivity", "--models", "models", "--sobol-n", 64, "--normalisation", "max", "--floor", 5, "--c", 10,
        cwd=data)  # fmt: skip
    eta = read_eta_file(data / "models" / "eta.json")
    for k in ("gsi", "wsi", "gli"):
        assert eta[k].max() == pytest.approx(10.0) and eta[k].min() >= 5.0
    assert json.loads((data / "models" / "sensitivity.run.json").read_text())["command"] == "sensitivity"
    assert json.loads((data / "models" / "run.json").read_text())["command"] == "fit"  # the fit's, kept
    assert SurrogateSet.load(data / "models")  # the models are untouched


@pytest.mark.parametrize(
    ("args", "word"),
    [
        (["--normalisation", "median"], "normalisation must be one of sum, mean, max, got 'median'"),
        (["--floor", "-1"], "floor must be a finite number >= 0, got -1"),
        (["--c", "0"], "c must be a finite number > 0, got 0"),
        (["--sobol-n", "100"], "sobol-n must be a power of two >= 16"),
        (["--seed", "-2"], "seed must be an integer >= 0"),
    ],
)
def test_sensitivity_rejects_bad_options(fitted, data, args, word):
    bad = cli("sensitivity", "--models", "models", "--out", "bad", *args, cwd=data, check=False)
    assert bad.returncode == 2 and word in bad.stderr
    assert not (data / "bad").exists()


def test_sensitivity_needs_a_surrogate_folder(data):
    (data / "empty").mkdir(exist_ok=True)
    bad = cli("sensitivity", "--models", "empty", cwd=data, check=False)
    assert bad.returncode == 2 and "not a surrogate folder" in bad.stderr
