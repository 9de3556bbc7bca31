"""Hostile run folders: a folder never disagrees with itself.

* a ``run.json`` edited by hand (another seed or population than the checkpoint and the command)
  is refused on resume, naming the differing keys, and nothing is written;
* a resume of a folder whose ``run.json`` was deleted writes it again from the checkpoint, so
  every reader (``select``, ``report``) accepts the folder;
* the hidden temporaries of atomic writes that a SIGKILL leaves are removed by the next command
  that takes the same output's lock, and only those (:func:`hexaload.runs.guard.remove_stale_temporaries`).
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from hexaload.io.atomic import atomic_path, staged_dir, temporary_target
from hexaload.runs.guard import lock_path, output_guard, remove_stale_temporaries
from hexaload.runs.lock import OutputLock
from tests.hostile import assert_refused, cli, killed_at_write, snapshot, temporaries


def _optimize(models: Path, out: Path, *extra):
    return cli("optimize", "--models", models, "--seed", "1", "--pop", "8", "--gen", "2", "--out", out, "-q", *extra)


@pytest.fixture
def finished_run(small_surrogate_dir, tmp_path):
    out = tmp_path / "run"
    res = _optimize(small_surrogate_dir, out)
    assert res.code == 0, res.err
    return out


def _edit_json(path: Path, edit) -> None:
    doc = json.loads(path.read_text(encoding="utf-8"))
    edit(doc)
    path.write_text(json.dumps(doc), encoding="utf-8")


# ---------------------------------------------------------------------------------------------
# run.json edited or deleted


@pytest.mark.parametrize(
    ("edit", "needles"),
    [
        (lambda d: d.__setitem__("seed", 2), ["seed: 2 -> 1"]),
        (lambda d: d["config"].__setitem__("pop_size", 16), ["config.pop_size: 16 -> 8"]),
        (lambda d: (d.__setitem__("seed", 5), d["config"].__setitem__("seed", 5)),
         ["config.seed: 5 -> 1", "seed: 5 -> 1"]),
    ],
)
def test_resume_refuses_a_hand_edited_run_json_naming_the_keys(finished_run, small_surrogate_dir, edit, needles):
    info = finished_run / "run.json"
    _edit_json(info, edit)
    before = snapshot(finished_run)
    for extra in (["--resume"], ["--resume", "--gen", "3"]):  # finished, and extended
        res = _optimize(small_surrogate_dir, finished_run, *extra)
        assert_refused(res, str(info), "other settings than the checkpoint", *needles, "delete it")
        assert snapshot(finished_run) == before


def test_resume_with_n_gen_edited_in_run_json_records_what_ran(finished_run, small_surrogate_dir, tmp_path):
    """``n_gen`` is what a resume may change: every resume records the n_gen it ran to."""
    _edit_json(finished_run / "run.json", lambda d: d["config"].__setitem__("n_gen", 7))
    assert _optimize(small_surrogate_dir, finished_run, "--resume", "--gen", "3").code == 0
    info = json.loads((finished_run / "run.json").read_text(encoding="utf-8"))
    assert info["config"]["n_gen"] == 3
    assert cli("select", "--run", finished_run, "--out", tmp_path / "sel").code == 0


@pytest.mark.parametrize("gen", ["2", "3"])
def test_resume_without_run_json_writes_it_again_and_select_accepts_the_folder(finished_run, small_surrogate_dir,
                                                                               tmp_path, gen):
    state = json.loads((finished_run / "checkpoint" / "state.json").read_text(encoding="utf-8"))
    (finished_run / "run.json").unlink()
    assert_refused(cli("select", "--run", finished_run, "--out", tmp_path / "sel0"), "no run metadata")
    res = _optimize(small_surrogate_dir, finished_run, "--resume", "--gen", gen)
    assert res.code == 0, res.err
    info = json.loads((finished_run / "run.json").read_text(encoding="utf-8"))
    assert info["command"] == "optimize" and info["seed"] == 1
    assert {k: v for k, v in info["config"].items() if k != "n_gen"} == state["config"]
    assert info["config"]["n_gen"] == int(gen)
    assert "written again from the checkpoint" in info["resumed"][-1]["run_info"]
    sel = cli("select", "--run", finished_run, "--out", tmp_path / "sel")
    assert sel.code == 0, sel.err
    assert cli("report", finished_run).code == 0
    # and the next resume finds a consistent folder
    assert _optimize(small_surrogate_dir, finished_run, "--resume", "--gen", gen).code == 0


def test_a_study_writes_its_run_json_again_from_what_ran(tmp_path):
    """``reproduce`` (and ``design``) write ``run.json`` from the settings checked against
    ``stages.json`` on every run: a deleted or edited one is written again."""
    out = tmp_path / "study"
    assert cli("reproduce", "--quick", "--only", "indices", "--out", out, "-q").code == 0
    (out / "run.json").unlink()
    assert cli("reproduce", "--quick", "--only", "indices", "--out", out, "-q").code == 0
    assert json.loads((out / "run.json").read_text(encoding="utf-8"))["seed"] == 1
    _edit_json(out / "run.json", lambda d: d.__setitem__("seed", 9))
    assert cli("reproduce", "--quick", "--only", "indices", "--out", out, "-q").code == 0
    assert json.loads((out / "run.json").read_text(encoding="utf-8"))["seed"] == 1


# ---------------------------------------------------------------------------------------------
# temporaries a SIGKILL leaves

@pytest.mark.parametrize(
    ("case", "target"),
    [
        ("optimize", "state.json"),  # a file inside a run folder (checkpoint/state.json)
        ("sample", "train.csv"),  # a file output, beside it
        ("tolerance", "summary.json"),  # a staged folder beside the output folder
    ],
)
def test_temporaries_of_a_killed_writer_are_removed_by_the_next_one(case, target, small_surrogate_dir, tmp_path):
    args = {
        "optimize": ["optimize", "--models", small_surrogate_dir, "--seed", "1", "--pop", "8", "--gen", "2",
                     "--out", tmp_path / "out", "-q", "--resume"],
        "sample": ["sample", "--n", "4", "--seed", "1", "--out", tmp_path / "out" / "train.csv", "-q"],
        "tolerance": ["tolerance", "--design", "baseline", "--n", "2", "--out", tmp_path / "out", "-q"],
    }[case]
    killed_at_write(target, ".hexaload.staging" if case == "tolerance" else ".hexaload.tmp", args, cwd=tmp_path)
    left = temporaries(tmp_path)
    assert left and all(temporary_target(p.name) == (target if case != "tolerance" else "out") for p in left), left
    res = cli(*args)  # the same command again: it takes the same output's lock
    assert res.code == 0, res.err
    assert temporaries(tmp_path) == []
    assert not any(p.name.endswith(".lock") for p in tmp_path.rglob(".*"))


def test_only_our_stale_temporaries_are_removed(tmp_path):
    """Foreign names stay; so do the temporaries of an output inside with a lock of its own."""
    out = tmp_path / "run"
    with atomic_path(out / "a.csv") as tmp:  # the name of a temporary of hexaload
        tmp.write_text("x", encoding="utf-8")
        kept_name = tmp.name
    (out / kept_name).write_text("x", encoding="utf-8")  # as a SIGKILL during the block leaves it
    foreign = [out / ".a.csv.abcdefgh.tmp", out / ".a.csv.swp", out / "b.hexaload.tmp", out / ".a.csv.abc.hexaload.tmp"]
    for p in foreign:
        p.write_text("not ours", encoding="utf-8")
    sub = out / "sub"
    (out / ".sub.lock").write_text("", encoding="utf-8")  # an output with its own (held or dead) lock
    sub.mkdir()
    (sub / ".x.csv.abcdefgh.hexaload.tmp").write_text("x", encoding="utf-8")
    (out / ".sub.run.json.abcdefgh.hexaload.tmp").write_text("x", encoding="utf-8")
    nested = out / "deep" / "er"
    nested.mkdir(parents=True)
    (nested / ".f.npz.abcdefgh.hexaload.tmp").write_text("x", encoding="utf-8")
    hidden = out / ".git"  # a hidden folder of a folder given as an output is not entered
    hidden.mkdir()
    (hidden / ".f.npz.abcdefgh.hexaload.tmp").write_text("x", encoding="utf-8")
    with staged_dir(tmp_path / "other") as stage:  # a staging folder of another output beside
        other_stage = stage.name
    (tmp_path / other_stage).mkdir()  # as a SIGKILL during the block leaves it
    (tmp_path / ".run.abcdefgh.hexaload.staging").mkdir()  # out's own staging folder
    (tmp_path / ".runx.abcdefgh.hexaload.tmp").write_text("x", encoding="utf-8")  # another output's
    removed = remove_stale_temporaries(out, folder=True)
    assert sorted(p.name for p in removed) == sorted(
        [kept_name, ".f.npz.abcdefgh.hexaload.tmp", ".run.abcdefgh.hexaload.staging"])
    assert all(p.exists() for p in foreign) and (hidden / ".f.npz.abcdefgh.hexaload.tmp").exists()
    assert (sub / ".x.csv.abcdefgh.hexaload.tmp").exists() and (out / ".sub.run.json.abcdefgh.hexaload.tmp").exists()
    assert (tmp_path / other_stage).exists() and (tmp_path / ".runx.abcdefgh.hexaload.tmp").exists()


def test_a_file_output_removes_its_own_and_its_side_cars_temporaries(tmp_path):
    out = tmp_path / "plan.csv"
    names = [".plan.csv.abcdefgh.hexaload.tmp", ".plan.csv.run.json.abcdefgh.hexaload.tmp",
             ".plan.csv.bak.abcdefgh.hexaload.tmp", ".plan.abcdefgh.hexaload.tmp"]
    for n in names:
        (tmp_path / n).write_text("x", encoding="utf-8")
    (tmp_path / ".plan.csv.bak.lock").write_text("", encoding="utf-8")  # plan.csv.bak: an output of its own
    with output_guard(out, kind="campaign plan", folder=False) as guard:
        assert sorted(p.name for p in guard.removed_temporaries) == sorted(names[:2])
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([".plan.csv.bak.lock", *names[2:]])


def test_temporaries_under_another_writers_lock_are_never_touched(tmp_path):
    """A second writer is refused before it looks at anything: the running one's temporaries stay."""
    out = tmp_path / "run"
    out.mkdir()
    live = out / ".front.csv.abcdefgh.hexaload.tmp"
    live.write_text("being written", encoding="utf-8")
    running = OutputLock(lock_path(out), what=str(out))
    try:
        with pytest.raises(ValueError, match="another hexaload process"):
            output_guard(out, kind="optimize").__enter__()
        assert live.read_text(encoding="utf-8") == "being written"
    finally:
        running.release()
