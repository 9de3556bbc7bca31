"""Hostile artefacts: every file hexaload reads is validated, and a bad one is refused naming it.

Each case tampers one artefact class (surrogate model, manifest, eta.json, checkpoint state and
population, run front, CSV tables, TOML and JSON text) and checks the refusal with
:func:`tests.hostile.assert_refused`: exit 2, one line naming the file, no traceback.
"""

from __future__ import annotations

import hashlib
import json
import shutil
from pathlib import Path

import pytest

from tests.hostile import assert_refused, cli, snapshot, strict_json_loads

GENES = "rod_length,theta_platform,theta_base,radius_ratio,stroke"


@pytest.fixture
def models(small_surrogate_dir, tmp_path):
    """A private copy of the surrogate folder, to tamper with."""
    return Path(shutil.copytree(small_surrogate_dir, tmp_path / "models"))


def _optimize(models: Path, out: Path, *extra):
    return cli("optimize", "--models", models, "--seed", "1", "--pop", "8", "--gen", "2", "--out", out, "-q", *extra)


def _edit_json(path: Path, edit) -> None:
    doc = json.loads(path.read_text(encoding="utf-8"))
    edit(doc)
    path.write_text(json.dumps(doc), encoding="utf-8")


@pytest.mark.parametrize(
    ("file", "edit", "needle"),
    [
        ("wsi_deg.json", lambda d: d["coef"].__setitem__(0, "NaN"), "coefficient"),
        ("gli.json", lambda d: d["forward_dirs"][1].__setitem__(0, 3), "hinge directions"),
        ("gsi_kn_per_um.json", lambda d: d.__setitem__("format", "something-else"), "format"),
        ("gsi_kn_per_um.json", lambda d: d.pop("coef"), "incomplete"),
        ("surrogates.json", lambda d: d.__setitem__("format", "hexaload-surrogates-9"), "hexaload-surrogates-9"),
        ("surrogates.json", lambda d: d["objectives"].__setitem__("gli", "../../etc/passwd"), "file name"),
        ("eta.json", lambda d: d.__setitem__("format", "hexaload-eta-9"), "hexaload-eta-9"),
        ("eta.json", lambda d: d["eta"].__setitem__("gsi", [1, 2]), "eta of scheme"),
    ],
)
def test_tampered_surrogate_files_are_refused_naming_the_file(models, tmp_path, file, edit, needle):
    _edit_json(models / file, edit)
    out = tmp_path / "run"
    assert_refused(_optimize(models, out), str(models / file), needle)
    assert not out.exists()


@pytest.mark.parametrize("file", ["wsi_deg.json", "surrogates.json", "eta.json"])
def test_non_utf8_json_is_refused_naming_the_file(models, tmp_path, file):
    (models / file).write_bytes(b'{"format": "\xff\xfe"}')
    assert_refused(_optimize(models, tmp_path / "run"), str(models / file), "UTF-8")


def test_models_that_is_a_file_or_missing(tmp_path):
    f = tmp_path / "models.json"
    f.write_text("{}", encoding="utf-8")
    assert_refused(_optimize(f, tmp_path / "run", "--scheme", "unweighted"), str(f), "is a file")
    assert_refused(_optimize(tmp_path / "nope", tmp_path / "run", "--scheme", "unweighted"), "not a surrogate folder")


@pytest.fixture
def finished_run(small_surrogate_dir, tmp_path):
    out = tmp_path / "run"
    res = _optimize(small_surrogate_dir, out)
    assert res.code == 0, res.err
    return out


@pytest.mark.parametrize(
    ("edit", "needle"),
    [
        (lambda d: d.__setitem__("generation", -1), "generation must be an integer >= 1, got -1"),
        (lambda d: d.__setitem__("n_eval", "12"), "n_eval"),
        (lambda d: d.__setitem__("population_file", "../../x.npz"), "population_file"),
        (lambda d: d.__setitem__("format", "hexaload.nsga2-checkpoint-x"), "not a hexaload.nsga2-checkpoint"),
        (lambda d: d.__setitem__("version", 2), "v1"),
    ],
)
def test_tampered_checkpoint_state_is_refused(finished_run, small_surrogate_dir, edit, needle):
    state = finished_run / "checkpoint" / "state.json"
    _edit_json(state, edit)
    before = snapshot(finished_run)
    res = _optimize(small_surrogate_dir, finished_run, "--resume", "--gen", "3")
    assert_refused(res, str(state), needle)
    assert snapshot(finished_run) == before


def test_a_non_zip_population_file_is_refused(finished_run, small_surrogate_dir):
    state = finished_run / "checkpoint" / "state.json"
    doc = json.loads(state.read_text(encoding="utf-8"))
    npz = finished_run / "checkpoint" / doc["population_file"]
    npz.write_bytes(b"not a zip file at all")
    doc["population_sha256"] = hashlib.sha256(npz.read_bytes()).hexdigest()
    state.write_text(json.dumps(doc), encoding="utf-8")
    assert_refused(_optimize(small_surrogate_dir, finished_run, "--resume", "--gen", "3"), str(npz), "npz")


def test_select_refuses_the_stale_front_of_an_interrupted_extension(finished_run, small_surrogate_dir, tmp_path):
    """A run finished at generation 2, extended to 4 and interrupted at 3: its front.csv is stale."""
    from hexaload.optimisation.problem import load_surrogates, make_problem
    from hexaload.optimisation.schemes import load_scheme
    from hexaload.runs.mechanism import run_scheme

    stale = (finished_run / "front.csv").read_bytes()

    def stop(report):
        if report.generation == 3:
            raise KeyboardInterrupt

    problem = make_problem("surrogate", surrogates=load_surrogates(small_surrogate_dir))
    with pytest.raises(KeyboardInterrupt):
        run_scheme(problem, load_scheme("gsi", small_surrogate_dir / "eta.json"), finished_run, seed=1, pop_size=8,
                   n_gen=4, resume=True, callback=stop, show_progress=False)  # fmt: skip
    assert not (finished_run / "front.csv").exists()  # removed when the extension started
    sel = tmp_path / "sel"
    assert_refused(cli("select", "--run", finished_run, "--out", sel), "no front.csv")
    (finished_run / "front.csv").write_bytes(stale)  # as a 0.1 run folder would have kept it
    assert_refused(cli("select", "--run", finished_run, "--out", sel), str(finished_run), "unfinished", "generation 3 of 4")
    assert not sel.exists()


def test_an_edited_front_is_refused(finished_run, tmp_path):
    front = finished_run / "front.csv"
    lines = front.read_text(encoding="utf-8").splitlines()
    cells = lines[1].split(",")
    cells[1] = repr(float(cells[1]) + 1.0)
    front.write_text("\n".join([lines[0], ",".join(cells), *lines[2:]]) + "\n", encoding="utf-8")
    assert_refused(cli("select", "--run", finished_run, "--out", tmp_path / "sel"), str(front), "final population")


def _designs(tmp_path: Path, text: str | bytes) -> Path:
    path = tmp_path / "designs.csv"
    path.write_bytes(text if isinstance(text, bytes) else text.encode("utf-8"))
    return path


def test_duplicate_csv_columns_are_refused(tmp_path):
    src = _designs(tmp_path, f"rod_length,{GENES}\n400,300,25,25,0.9,350\n")
    assert_refused(cli("evaluate", "--designs", src, "--out", tmp_path / "o.csv", "-q"), str(src), "rod_length", "more than once")
    assert not (tmp_path / "o.csv").exists()


def test_a_csv_with_a_byte_order_mark_is_read(tmp_path):
    src = _designs(tmp_path, b"\xef\xbb\xbf" + f"{GENES}\r\n300,25,25,0.9,350\r\n".encode())
    res = cli("evaluate", "--designs", src, "--out", tmp_path / "o.csv", "-q")
    assert res.code == 0, res.err
    assert (tmp_path / "o.csv").read_text(encoding="utf-8").startswith(GENES)


def test_non_utf8_csv_and_toml_are_refused_naming_the_file(tmp_path):
    src = _designs(tmp_path, f"{GENES}\n300,25,25,0.9,350 \xb5m\n".encode("latin-1"))
    assert_refused(cli("evaluate", "--designs", src, "--out", tmp_path / "o.csv", "-q"), str(src), "UTF-8", "line 2")
    rig = tmp_path / "rig.toml"
    rig.write_bytes("[rig]\n# Durchmesser \xf8\nbase_radius = 600\n".encode("latin-1"))
    assert_refused(cli("rig", "show", "--rig", rig), str(rig), "UTF-8")


@pytest.mark.parametrize(
    ("line", "needle"),
    [
        ('base_radius = "600"', "a number is expected, got the string '600'"),
        ("base_radius = true", "a number is expected, got the boolean true"),
        ('loading_side = 1', "loading_side must be 'outboard' or 'inboard', got 1"),
    ],
)
def test_toml_types_are_strict(tmp_path, line, needle):
    rig = tmp_path / "rig.toml"
    rig.write_text(f"[rig]\n{line}\n", encoding="utf-8")
    assert_refused(cli("rig", "show", "--rig", rig), str(rig), needle)


def test_campaign_config_types_are_strict(tmp_path):
    cfg = tmp_path / "c.toml"
    cfg.write_text('[campaign]\npasses = "2"\n', encoding="utf-8")
    assert_refused(cli("campaign", "plan", "--design", "baseline", "--config", cfg, "--out", tmp_path / "p.csv"),
                   str(cfg), "passes", "string '2'")  # fmt: skip
    assert not (tmp_path / "p.csv").exists()


def test_rig_log_with_a_second_force_column_is_refused(tmp_path):
    log = tmp_path / "log.csv"
    log.write_text("condition,force_cmd_N,Fx_N,Fy_N,Fz_N,Fx_N,phi_deg,psi_deg\n1,2000,0,0,2000,1,0,0\n", encoding="utf-8")
    res = cli("campaign", "analyze", "--measured", log, "--out", tmp_path / "an")
    assert_refused(res, str(log), "Fx_N", "more than once")
    assert not (tmp_path / "an").exists()


def test_json_output_is_strict(tmp_path):
    """A design without a home pose has undefined GSI and GLI: null in JSON, never NaN."""
    rig = tmp_path / "rig.toml"
    rig.write_text("[rig]\nbase_radius = 3000\n", encoding="utf-8")
    res = cli("evaluate", "--design", "baseline", "--rig", rig, "--json")
    assert res.code == 0, res.err
    doc = strict_json_loads(res.out)
    assert doc["gsi_kn_per_um"] is None and doc["wsi_limit"]["constraint"] == "no_home_pose"


def test_written_json_files_are_strict(tmp_path):
    from hexaload.io.jsonio import dumps

    assert strict_json_loads(dumps({"a": float("nan"), "b": [float("inf"), 1.5]})) == {"a": None, "b": [None, 1.5]}


def test_tolerance_on_a_rig_without_a_home_pose_writes_nothing(tmp_path):
    rig = tmp_path / "rig.toml"
    rig.write_text("[rig]\nbase_radius = 3000\n", encoding="utf-8")
    res = cli("tolerance", "--design", "baseline", "--rig", rig, "--n", "2", "--out", tmp_path / "tol", "-q")
    assert_refused(res, "no home pose")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["rig.toml"]


def test_missing_inputs_name_the_file(tmp_path):
    missing = tmp_path / "nope.csv"
    assert_refused(cli("evaluate", "--designs", missing, "--out", tmp_path / "o.csv"), str(missing), "no such file")
    assert_refused(cli("rig", "show", "--rig", tmp_path / "nope.toml"), "nope.toml")
    assert list(tmp_path.iterdir()) == []


def test_rig_built_from_a_mapping_is_strict_too():
    """``Rig.model_validate`` (not through a TOML file) refuses a string number once Rig mixes in
    :class:`hexaload.io.config.StrictTypes` (``class Rig(StrictTypes, _Frozen)``)."""
    from hexaload.model.design import Rig

    with pytest.raises(ValueError, match="a number is expected"):
        Rig.model_validate({"base_radius": "600"})
