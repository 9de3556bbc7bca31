"""The execution layer: scheduler specifications, the warm local pool, Dask (a LocalCluster on
127.0.0.1 and a ``dask scheduler`` + ``dask worker`` pair started as subprocesses), identical
results whatever the scheduler, workers that die, and worker processes that die with their parent.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
import warnings
from pathlib import Path

import numpy as np
import pytest

from hexaload.execution import (
    Scheduler,
    SchedulerError,
    TaskFailed,
    balanced_chunks,
    in_worker,
    map_tasks,
    parse_scheduler,
    scheduler,
)
from hexaload.model.evaluate import evaluate_designs
from tests.conftest import random_designs, run_cli
from tests.folders import assert_same_folder

psutil = pytest.importorskip("psutil")
distributed = pytest.importorskip("distributed")

LINUX = sys.platform.startswith("linux")


# ---------------------------------------------------------------------------------------------
# helpers run in the workers (module level: sent by reference)


def _square(x):
    return x * x


def _worker_facts(_):
    from threadpoolctl import threadpool_info

    from hexaload.execution import in_worker as iw
    from hexaload.execution import map_tasks as mt

    inner = mt(_pid, range(3), jobs=2)
    return {"pid": os.getpid(), "in_worker": iw(), "blas": sorted({d["num_threads"] for d in threadpool_info()}),
            "inner_pids": inner}  # fmt: skip


def _pid(_):
    return os.getpid()


def _slow_pid(seconds):
    time.sleep(seconds)
    return os.getpid()


def _die(_):
    os._exit(3)


def _fail(x):
    if x == 2:
        raise ValueError("task two is broken")
    return x


def _open_files(pid: int) -> list[str]:
    fd_dir = Path(f"/proc/{pid}/fd")
    out = []
    for fd in fd_dir.iterdir():
        try:
            out.append(os.readlink(fd))
        except OSError:
            pass
    return out


# ---------------------------------------------------------------------------------------------
# specifications


@pytest.mark.parametrize(
    "text, kind, workers, address",
    [("local:1", "local", 1, None), ("local:8", "local", 8, None), ("dask-local:2", "dask-local", 2, None),
     ("tcp://127.0.0.1:8786", "dask", None, "tcp://127.0.0.1:8786"), ("tcp://node-3.cluster:9000", "dask", None,
                                                                      "tcp://node-3.cluster:9000")],
)  # fmt: skip
def test_specifications_parse(text, kind, workers, address):
    spec = parse_scheduler(text)
    assert (spec.kind, spec.workers, spec.address) == (kind, workers, address)
    assert str(spec) == text


@pytest.mark.parametrize("bad", ["local", "local:0", "local:-2", "local:two", "dask:2", "tcp://host", "127.0.0.1:8786",
                                 "tcp://127.0.0.1:70000", "", 3])  # fmt: skip
def test_bad_specifications_name_the_parameter_and_the_forms(bad):
    with pytest.raises(ValueError, match=r"scheduler") as info:
        parse_scheduler(bad)
    assert isinstance(info.value, SchedulerError) and info.value.parameter == "scheduler"


def test_jobs_and_scheduler_files_are_checked(tmp_path):
    assert parse_scheduler(None, jobs=3) == parse_scheduler("local:3")
    assert parse_scheduler(None).is_serial
    with pytest.raises(SchedulerError, match="jobs must be an integer >= 1, got 0"):
        parse_scheduler(None, jobs=0)
    with pytest.raises(SchedulerError, match="scheduler_file must be the JSON file") as info:
        parse_scheduler(scheduler_file=tmp_path / "nope.json")
    assert info.value.parameter == "scheduler_file"
    (tmp_path / "s.json").write_text("{}")
    with pytest.raises(SchedulerError, match="either scheduler or scheduler_file"):
        parse_scheduler("local:2", scheduler_file=tmp_path / "s.json")
    with pytest.raises(SchedulerError, match="either jobs or scheduler"):
        map_tasks(_square, [1, 2], jobs=2, scheduler="local:2")


def test_a_missing_dask_names_the_extra(monkeypatch):
    monkeypatch.setitem(sys.modules, "distributed", None)  # `import distributed` fails
    for spec in ("dask-local:2", "tcp://127.0.0.1:8786"):
        with pytest.raises(SchedulerError, match=r'pip install "hexaload\[cluster\]"'):
            Scheduler(spec)
    assert Scheduler("local:2").spec.kind == "local"  # the local pool needs no Dask


def test_cli_bad_scheduler_exits_2_without_traceback(tmp_path):
    proc = run_cli("sample", "--n", 10, "--seed", 1, "--out", "a.csv", "--scheduler", "lokal:2", "-q", cwd=tmp_path)
    assert proc.returncode == 2
    assert "--scheduler must be local:N" in proc.stderr and "Traceback" not in proc.stderr
    assert not list(tmp_path.iterdir())  # refused before anything was written
    proc = run_cli("sample", "--n", 10, "--seed", 1, "--out", "a.csv", "--scheduler", "local:2", "--jobs", 3, "-q",
                   cwd=tmp_path)  # fmt: skip
    assert proc.returncode == 2 and "either --jobs or --scheduler" in proc.stderr


def test_cli_unreachable_cluster_exits_2(tmp_path):
    import socket

    with socket.socket() as s:  # a port nothing listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    env = {**os.environ, "HEXALOAD_CONNECT_TIMEOUT": "2"}
    proc = subprocess.run(
        [sys.executable, "-m", "hexaload.cli", "evaluate", "--designs", "x.csv", "--out", "y.csv", "--scheduler",
         f"tcp://127.0.0.1:{port}"],
        cwd=tmp_path, capture_output=True, text=True, timeout=120, env=env,
    )  # fmt: skip
    assert proc.returncode == 2, proc.stderr
    assert f"--scheduler: cannot reach the Dask scheduler at tcp://127.0.0.1:{port}" in proc.stderr
    assert "Traceback" not in proc.stderr


def test_balanced_chunks_cover_the_population_and_shrink_towards_the_end():
    for n in (1, 7, 50, 199, 200, 1000):
        for w in (1, 2, 3, 16):
            sl = balanced_chunks(n, w)
            assert sl[0][0] == 0 and sl[-1][1] == n
            assert all(a[1] == b[0] for a, b in zip(sl, sl[1:]))
            sizes = [b - a for a, b in sl]
            assert max(sizes) <= 50
            if w > 1:
                assert sizes == sorted(sizes, reverse=True) or sizes[-1] < 10  # non-increasing but the remainder
    assert [b - a for a, b in balanced_chunks(200, 2)] == [50, 38, 28, 21, 16, 12, 10, 10, 10, 5]


# ---------------------------------------------------------------------------------------------
# the local pool


def test_local_pool_keeps_order_and_is_warm():
    with scheduler("local:2") as s:
        seen = []
        assert s.map(_square, range(9), on_done=lambda t, r: seen.append(t)) == [x * x for x in range(9)]
        assert seen == list(range(9))
        first = sorted(set(s.map(_slow_pid, [0.05] * 6)))
        second = sorted(set(s.map(_slow_pid, [0.05] * 6)))
        assert len(first) == 2 and first == second == sorted(s.worker_pids())  # the same two processes
        arrived = []
        out = s.map(_slow_pid, [1.5, 0.0, 0.0], on_done=lambda t, r: arrived.append(t), ordered=False)
        assert len(out) == 3 and arrived[-1] == 1.5  # as they finish; the list is in task order


def test_workers_use_one_blas_thread_and_never_nest_pools():
    assert not in_worker()
    with scheduler("local:2") as s:
        facts = s.map(_worker_facts, range(2))
    for f in facts:
        assert f["in_worker"] and f["blas"] == [1]
        assert f["inner_pids"] == [f["pid"]] * 3  # the nested map ran in the worker itself


def test_a_task_error_is_raised_with_its_name():
    with scheduler("local:2") as s:
        with pytest.raises(ValueError, match="task two is broken") as info:
            s.map(_fail, range(5), names=[f"item {i}" for i in range(5)])
        assert any("item 2" in n for n in getattr(info.value, "__notes__", []))
        assert s.map(_square, [3, 4]) == [9, 16]  # the pool is usable afterwards


def test_worker_count_is_capped_at_the_cpus_with_a_warning():
    from hexaload.execution.local import available_cpus

    cpus = available_cpus()
    with pytest.warns(RuntimeWarning, match=f"more workers than the {cpus} CPUs"):
        s = Scheduler(f"local:{cpus + 3}")
        s.start()
        s.map(_square, range(2))
    assert s.workers == cpus
    assert len(s.worker_pids()) <= min(2, cpus)  # no more processes than tasks
    s.close()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with scheduler(f"local:{cpus}") as ok:
            assert ok.map(_square, [2]) == [4]  # one task: in this process, no pool
            assert ok.worker_pids() == []


def test_a_dead_worker_loses_only_its_task(tmp_path):
    killed = []

    def kill_one(task, result):
        if not killed:
            victim = [p for p in s.worker_pids() if p != result][0]
            os.kill(victim, signal.SIGKILL)
            killed.append(victim)

    with scheduler("local:2") as s:
        out = s.map(_slow_pid, [0.3] * 8, on_done=kill_one)
        assert len(out) == 8 and killed
        assert killed[0] not in s.worker_pids()  # replaced
        # two tasks that always kill their worker (one task would run in this process)
        with pytest.raises(TaskFailed, match=r"task 'poison-[ab]': its worker process died \(exit code 3\) 3 times"):
            s.map(_die, [0, 1], names=["poison-a", "poison-b"])
        assert s.map(_square, [5, 6]) == [25, 36]


@pytest.mark.skipif(not LINUX, reason="reads /proc")
def test_workers_do_not_hold_the_parents_locks(tmp_path):
    from hexaload.runs.lock import OutputLock

    lock = OutputLock(tmp_path / "work" / "lock", what="out.csv")
    try:
        with scheduler("local:2") as s:
            pids = set(s.map(_slow_pid, [0.1] * 4))
            for pid in pids:
                assert str(tmp_path / "work" / "lock") not in _open_files(pid)
    finally:
        lock.release()


def test_forced_spawn_start_method_gives_the_same_results(tmp_path):
    X = random_designs(np.random.default_rng(5), 40)
    serial = evaluate_designs(X)
    with Scheduler("local:2", start_method="spawn") as s:
        spawned = evaluate_designs(X, scheduler=s)
        assert s._backend.start_method == "spawn"
        facts = s.map(_worker_facts, range(2))
    for k in serial:
        assert np.array_equal(serial[k], spawned[k])
    assert all(f["in_worker"] and f["blas"] == [1] for f in facts)
    # the command line, forced by the environment variable
    env = {**os.environ, "HEXALOAD_START_METHOD": "spawn"}
    for name, extra in (("spawn.csv", ["--jobs", "2"]), ("serial.csv", [])):
        proc = subprocess.run([sys.executable, "-m", "hexaload.cli", "sample", "--n", "70", "--seed", "3", "--out", name,
                               "-q", *extra], cwd=tmp_path, capture_output=True, text=True, timeout=300,
                              env=env)  # fmt: skip
        assert proc.returncode == 0, proc.stderr
    assert (tmp_path / "spawn.csv").read_bytes() == (tmp_path / "serial.csv").read_bytes()


def test_full_model_problem_keeps_one_warm_pool_for_a_run():
    from hexaload.optimisation.problem import FullModelProblem

    X = random_designs(np.random.default_rng(1), 30)
    with scheduler("local:2") as s:
        problem = FullModelProblem(scheduler=s)
        first = problem.objectives(X)
        pids = sorted(s.worker_pids())
        for _ in range(3):
            assert np.array_equal(problem.objectives(X), first)
        assert sorted(s.worker_pids()) == pids and len(pids) == 2
    import pickle

    clone = pickle.loads(pickle.dumps(problem))  # sent to a worker: evaluates in-process there
    assert clone.scheduler is None and clone.jobs == 1
    assert np.array_equal(clone.objectives(X), first)


# ---------------------------------------------------------------------------------------------
# Dask: a LocalCluster, and an external scheduler + worker started as subprocesses


@pytest.fixture(scope="module")
def dask_local():
    with Scheduler("dask-local:2") as s:
        s.start()
        yield s


def _sample(out: Path, sched) -> Path:
    from hexaload.runs.sampling import sample_designs

    done = []
    sample_designs(out, 150, 4, scheduler=sched, on_progress=done.append)
    assert sum(done) == 150  # progress over designs, whatever the scheduler
    return out


def _nsga2(out: Path, sched) -> Path:
    from hexaload.optimisation.problem import FullModelProblem
    from hexaload.optimisation.schemes import load_scheme
    from hexaload.runs.mechanism import run_scheme

    problem = FullModelProblem(scheduler=sched)
    run_scheme(problem, load_scheme("unweighted"), out, seed=3, pop_size=24, n_gen=4, show_progress=False)
    return out


def _table3(out: Path, sched, models: Path) -> Path:
    from hexaload.optimisation.problem import mechanism_problem
    from hexaload.studies.optimisers import run_optimiser_study

    problem, eta, desc = mechanism_problem("surrogate", models=models)
    run_optimiser_study(problem, out, eta=eta, seeds=(0, 1), pop_size=16, n_gen=4,
                        methods=("nsga2-gsi", "nsga3", "spea2", "mopso"), show_progress=False, description=desc,
                        scheduler=sched, figure=False)  # fmt: skip
    return out


@pytest.fixture(scope="module")
def serial_results(tmp_path_factory, small_surrogate_dir):
    root = tmp_path_factory.mktemp("serial")
    return {
        "sample": _sample(root / "train.csv", None).parent,
        "nsga2": _nsga2(root / "nsga2", None),
        "table3": _table3(root / "table3", None, small_surrogate_dir),
    }


def _compare_all(root: Path, sched, serial_results, models) -> None:
    _sample(root / "sample" / "train.csv", sched)
    assert (root / "sample" / "train.csv").read_bytes() == (serial_results["sample"] / "train.csv").read_bytes()
    assert_same_folder(_nsga2(root / "nsga2", sched), serial_results["nsga2"])
    assert_same_folder(_table3(root / "table3", sched, models), serial_results["table3"])


def test_local_pool_results_equal_the_serial_ones(tmp_path, serial_results, small_surrogate_dir):
    with scheduler("local:2") as s:
        _compare_all(tmp_path, s, serial_results, small_surrogate_dir)


def test_dask_local_cluster_results_equal_the_serial_ones(tmp_path, dask_local, serial_results, small_surrogate_dir):
    assert dask_local.workers == 2
    cluster = dask_local._backend.cluster
    assert all(addr.startswith("tcp://127.0.0.1:") for addr in cluster.scheduler_info["workers"])
    assert cluster.scheduler_address.startswith("tcp://127.0.0.1:")
    assert dask_local.dashboard_link() is None  # no dashboard unless asked
    facts = dask_local.map(_worker_facts, range(2))
    assert all(f["in_worker"] and f["blas"] == [1] and f["inner_pids"] == [f["pid"]] * 3 for f in facts)
    _compare_all(tmp_path, dask_local, serial_results, small_surrogate_dir)


def _stamp(_):
    return os.getpid(), time.perf_counter_ns()


def test_random_tasks_are_not_merged_by_dask(dask_local):
    # the same function and argument, twice and in two maps: every task runs (unique keys,
    # pure=False), none is merged with another or served from an earlier result
    first = dask_local.map(_stamp, [7, 7])
    second = dask_local.map(_stamp, [7, 7])
    assert len(set(first + second)) == 4


@pytest.mark.parametrize("spec", ["dask-local:2", "local:2"])
def test_a_worker_killed_mid_study_loses_only_its_run(spec, tmp_path, serial_results, small_surrogate_dir):
    """Dask reschedules the dead worker's run, the local pool runs it again on a new worker: the
    study's folder is the serial one."""
    from hexaload.optimisation.problem import mechanism_problem
    from hexaload.studies.optimisers import run_optimiser_study

    killed = []
    with Scheduler(spec) as s:
        s.start()

        def kill_one(method, seed, record):
            if not killed:
                victim = s.worker_pids()[0]
                os.kill(victim, signal.SIGKILL)
                killed.append(victim)

        problem, eta, desc = mechanism_problem("surrogate", models=small_surrogate_dir)
        run_optimiser_study(problem, tmp_path / "table3", eta=eta, seeds=(0, 1), pop_size=16, n_gen=4,
                            methods=("nsga2-gsi", "nsga3", "spea2", "mopso"), show_progress=False,
                            description=desc, scheduler=s, figure=False, on_run=kill_one)  # fmt: skip
    assert killed
    assert_same_folder(tmp_path / "table3", serial_results["table3"])


def _wait_for(predicate, timeout: float, what: str) -> None:
    t0 = time.monotonic()
    while not predicate():
        if time.monotonic() - t0 > timeout:
            raise AssertionError(f"timed out after {timeout:g} s waiting for {what}")
        time.sleep(0.2)


def _end(procs: list[subprocess.Popen]) -> None:
    """End the processes we started (and their children), by their process ids."""
    family = []
    for p in procs:
        try:
            family += psutil.Process(p.pid).children(recursive=True)
        except psutil.Error:
            pass
    for p in procs:
        if p.poll() is None:
            p.terminate()
    for p in procs:
        try:
            p.wait(15)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait(5)
    for c in family:
        try:
            c.kill()
        except psutil.Error:
            pass


@pytest.mark.slow
def test_an_external_dask_cluster_gives_the_serial_results(tmp_path, serial_results, small_surrogate_dir):
    dask = shutil.which("dask", path=str(Path(sys.executable).parent)) or shutil.which("dask")
    if dask is None:
        pytest.skip("the dask command is not installed")
    sfile = tmp_path / "scheduler.json"
    procs = []
    logs = tmp_path / "logs"
    logs.mkdir()
    try:
        procs.append(subprocess.Popen(
            [dask, "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard", "--scheduler-file", str(sfile)],
            stdout=open(logs / "scheduler.log", "w"), stderr=subprocess.STDOUT, cwd=tmp_path,
        ))  # fmt: skip
        _wait_for(sfile.exists, 60, "the scheduler file")
        procs.append(subprocess.Popen(
            [dask, "worker", "--scheduler-file", str(sfile), "--nworkers", "2", "--nthreads", "1", "--host",
             "127.0.0.1", "--no-dashboard"],
            stdout=open(logs / "worker.log", "w"), stderr=subprocess.STDOUT, cwd=tmp_path,
        ))  # fmt: skip
        address = json.loads(sfile.read_text())["address"]
        assert address.startswith("tcp://127.0.0.1:")
        with Scheduler(address) as s:
            s._get_backend().client.wait_for_workers(2, timeout=90)
            assert s.workers == 2
            _compare_all(tmp_path / "by_address", s, serial_results, small_surrogate_dir)
        # the command line, through the scheduler file
        proc = run_cli("sample", "--n", 150, "--seed", 4, "--out", "train.csv", "--scheduler-file", sfile, "-q",
                       cwd=tmp_path)  # fmt: skip
        assert proc.returncode == 0, proc.stderr
        assert (tmp_path / "train.csv").read_bytes() == (serial_results["sample"] / "train.csv").read_bytes()
    finally:
        _end(procs)
    for p in procs:
        assert p.poll() is not None


def _other_hexaload(_):
    from hexaload.execution import worker

    return worker.package_versions()


def test_versions_are_checked_between_client_and_workers(dask_local, monkeypatch):
    from hexaload.execution import worker
    from hexaload.execution.worker import VersionMismatch, run_task

    theirs = {**worker.package_versions(), "hexaload": "0.0.1"}
    with pytest.raises(VersionMismatch, match=r"hexaload .* here, 0\.0\.1 on the client"):
        run_task(_square, 3, theirs)
    # the cluster's check at connection: a worker that reports another version is refused
    backend = dask_local._backend
    real = worker.package_versions
    monkeypatch.setattr("hexaload.execution.cluster.package_versions", lambda: {**real(), "numpy": "0.0"})
    with pytest.raises(SchedulerError, match=r"runs other versions than this client \(numpy .* on the worker, 0\.0 here"):
        backend._check_versions()


def test_hexaload_parallel_is_a_thin_alias_no_module_uses():
    import hexaload.execution
    import hexaload.parallel

    assert hexaload.parallel.map_tasks is hexaload.execution.map_tasks
    assert hexaload.parallel.map_tasks(_square, [1, 2, 3], jobs=1) == [1, 4, 9]
    src = Path(hexaload.execution.__file__).parents[1]
    users = [p for p in src.rglob("*.py") if p.name != "parallel.py" and "hexaload.parallel" in p.read_text("utf-8")]
    assert users == []


def test_other_studies_give_the_serial_results_on_a_pool(tmp_path, small_surrogate_dir):
    from hexaload.model.design import Design
    from hexaload.optimisation.problem import mechanism_problem
    from hexaload.studies.calibration import calibrate
    from hexaload.studies.single_objective import single_objective_study
    from hexaload.studies.tolerance import tolerance_study

    problem, eta, _ = mechanism_problem("surrogate", models=small_surrogate_dir)
    sizes = {"gli": (8, 3), "gsi": (8, 3), "wsi": (8, 3)}
    design = Design.from_name("baseline")
    serial = (
        single_objective_study(problem, eta=eta, seeds=(0, 1), settings=sizes, store=tmp_path / "a", show_progress=False),
        tolerance_study(design, n_samples=40, seed=2),
        calibrate(n_samples=24, refine=2, refine_iter=12, seed=1),
    )
    with scheduler("local:2") as s:
        pooled = (
            single_objective_study(problem, eta=eta, seeds=(0, 1), settings=sizes, store=tmp_path / "b",
                                   show_progress=False, scheduler=s),  # fmt: skip
            tolerance_study(design, n_samples=40, seed=2, scheduler=s),
            calibrate(n_samples=24, refine=2, refine_iter=12, seed=1, scheduler=s),
        )
    so_a, so_b = serial[0], pooled[0]
    assert json.dumps(so_a.summary) == json.dumps(so_b.summary)
    for t in so_a.tasks:
        for v in so_a.variants:
            assert np.array_equal(so_a.histories[t][v], so_b.histories[t][v], equal_nan=True)
    assert_same_folder(tmp_path / "a", tmp_path / "b")
    for k in ("wsi_deg", "gsi_kn_per_um", "gli", "limit"):
        assert np.array_equal(getattr(serial[1], k), getattr(pooled[1], k))
    for k, col in serial[2].samples.items():
        a, b = np.asarray(col), np.asarray(pooled[2].samples[k])
        assert np.array_equal(a, b, equal_nan=a.dtype.kind == "f"), k
    assert "refine" in set(serial[2].samples["stage"])


def test_cli_evaluate_designs_on_a_scheduler(tmp_path):
    X = random_designs(np.random.default_rng(9), 60)
    lines = ["rod_length,theta_platform,theta_base,radius_ratio,stroke"] + [",".join(map(repr, r)) for r in X.tolist()]
    (tmp_path / "in.csv").write_text("\n".join(lines) + "\n")
    for name, extra in (("serial.csv", []), ("pool.csv", ["--scheduler", "local:2"])):
        proc = run_cli("evaluate", "--designs", "in.csv", "--out", name, "-q", *extra, cwd=tmp_path)
        assert proc.returncode == 0, proc.stderr
    assert (tmp_path / "serial.csv").read_bytes() == (tmp_path / "pool.csv").read_bytes()


@pytest.mark.skipif(not hasattr(signal, "SIGTERM"), reason="POSIX signals")
def test_a_signal_while_a_worker_starts_is_delivered_once_the_worker_is_known():
    """A SIGTERM that arrives while a worker process is being started must not interrupt the
    start (the half-started worker would outlive its parent): it is held and handed to the
    command's handler right after the block, once."""
    from hexaload.execution.local import _interrupts_deferred

    class Stop(Exception):
        pass

    calls = []

    def handler(signum, _frame):
        calls.append(signum)
        raise Stop()

    previous = signal.signal(signal.SIGTERM, handler)
    try:
        finished_inside = False
        with pytest.raises(Stop):
            with _interrupts_deferred():
                os.kill(os.getpid(), signal.SIGTERM)
                os.kill(os.getpid(), signal.SIGTERM)
                time.sleep(0.05)  # the handler would run here without the deferral
                finished_inside = True
        assert finished_inside
        assert calls == [signal.SIGTERM]
        assert signal.getsignal(signal.SIGTERM) is handler
    finally:
        signal.signal(signal.SIGTERM, previous)


@pytest.mark.slow
def test_cli_fit_and_select_on_a_scheduler_give_the_serial_files(tmp_path, quick_study):
    """``fit`` (its cross-validation folds and fits as tasks) and ``select`` (the full-model
    verification of the front in chunks) write the same files on a pool as serially."""
    samples, run = quick_study / "04_samples", quick_study / "06_optimisation" / "gsi"
    for name, extra in (("serial", []), ("pool", ["--scheduler", "local:2"])):
        proc = run_cli("fit", "--train", samples / "train.csv", "--holdout", samples / "holdout.csv",
                       "--out", f"{name}/models", "-q", *extra, cwd=tmp_path)  # fmt: skip
        assert proc.returncode == 0, proc.stderr
        proc = run_cli("select", "--run", run, "--out", f"{name}/select", *extra, cwd=tmp_path)
        assert proc.returncode == 0, proc.stderr
    assert_same_folder(tmp_path / "serial", tmp_path / "pool")
