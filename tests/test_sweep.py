"""The sweep runner: local spawn pool and Dask LocalCluster give the same results;
finished points are skipped on a rerun; a failing point does not stop the others."""
import json
import time

import pytest

from taichi_film.studies.sweep import load_results, point_key, run_sweep

TASK = "taichi_film.studies.stripe:classify_point"
POINTS = [dict(nu=nu, ratio=ratio, eps1=0.0195, rows=8, length=16, ftol=1e-7)
          for nu in (0.0, 1 / 3) for ratio in (0.5, 3.0)]


def test_point_keys_are_unique_file_names():
    keys = {point_key(p) for p in POINTS}
    assert len(keys) == len(POINTS) and all("/" not in k for k in keys)


@pytest.mark.slow
def test_local_pool_and_dask_agree_and_reruns_skip(tmp_path):
    distributed = pytest.importorskip("distributed")
    local = run_sweep(TASK, POINTS, tmp_path / "local", workers=2, progress=False)
    assert len(local) == 4
    assert {r["pattern"] for r in local.values()} == {"flat", "euler"}
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        remote = run_sweep(TASK, POINTS, tmp_path / "dask", scheduler=cluster.scheduler_address, progress=False)
    assert remote.keys() == local.keys()
    for key in local:
        for field in ("pattern", "amplitude", "asymmetry", "iterations"):
            assert remote[key][field] == local[key][field], (key, field)
    # a rerun finds every point done and runs nothing (a bad worker setting would fail)
    again = run_sweep(TASK, POINTS, tmp_path / "local", workers=1, init={"arch": "cuda"}, progress=False)
    assert again == local


@pytest.mark.slow
def test_a_failing_point_is_reported_and_the_others_finish(tmp_path):
    points = POINTS[:2] + [dict(nu=5.0, ratio=1.0, eps1=0.0195, rows=8, length=16)]  # nu out of range
    results = run_sweep(TASK, points, tmp_path, workers=2, progress=False)
    assert len(results) == 2
    failed = list((tmp_path / "failed").glob("*.txt"))
    assert len(failed) == 1 and "nu=5.0 is out of range" in failed[0].read_text()
    assert len(load_results(tmp_path)) == 2
    assert json.loads(next((tmp_path / "points").glob("*.json")).read_text())["pattern"]


@pytest.mark.slow
def test_a_killed_worker_costs_only_its_own_point(tmp_path):
    """Workers SIGKILLed mid-point (the out-of-memory killer's way) on a 2-worker local
    sweep: a point whose worker died once runs again on a fresh worker and finishes; one
    whose worker always dies is reported in failed/ (KilledWorker) after at most
    1 + retries attempts; every other point finishes, each run once; a rerun runs only the
    failed point again.  (Dask charges a death to the points its worker held; with one
    point a worker that is the point it ran, but a death has been seen charged to a point
    just assigned, so the always-dying point's attempts are bounded, not exact.)"""
    markers = tmp_path / "attempts"
    markers.mkdir()
    deaths = {0: 0, 1: 1, 2: 99, 3: 0, 4: 0}
    points = [dict(value=v, marker_dir=str(markers), deaths=d) for v, d in deaths.items()]
    out = tmp_path / "sweep"
    results = run_sweep("helpers:dying_point", points, out, workers=2, progress=False, retries=4)
    attempts = {v: len(list(markers.glob(f"{v}-*"))) for v in deaths}
    assert sorted(r["value"] for r in results.values()) == [0, 1, 3, 4]
    assert {v: attempts[v] for v in (0, 1, 3, 4)} == {0: 1, 1: 2, 3: 1, 4: 1}
    assert 1 <= attempts[2] <= 5
    failed = list((out / "failed").glob("*.txt"))
    assert len(failed) == 1 and "value=2" in failed[0].name and "KilledWorker" in failed[0].read_text()
    again = run_sweep("helpers:dying_point", points, out, workers=2, progress=False, retries=0)
    assert again == results
    after = {v: len(list(markers.glob(f"{v}-*"))) for v in deaths}
    assert {v: after[v] for v in (0, 1, 3, 4)} == {0: 1, 1: 2, 3: 1, 4: 1} and after[2] == attempts[2] + 1


# ----------------------------------------------------------------------------- faults, both executors
FAULTS = "helpers:dying_point"
#: a point's whole run: a worker's first point also starts Taichi there (about 2 s)
POINT_TIMEOUT = 12.0


def by_value(point):
    return f"value={point['value']}"


def fault_points(markers, faults=None, seconds=0.3):
    """Six points; ``faults``: value -> its fault (deaths, or "raise", "hang")."""
    points = []
    for v in range(6):
        f = (faults or {}).get(v, "")
        points.append(dict(value=v, marker_dir=str(markers), seconds=seconds,
                           deaths=f if isinstance(f, int) else 0, fault=f if isinstance(f, str) else ""))
    return points


def runs_of(markers, value):
    """(attempts, finishes) of a point, from its markers."""
    return len(list(markers.glob(f"{value}-*"))), len(list(markers.glob(f"done-{value}-*")))


@pytest.fixture(scope="module")
def clean_table(tmp_path_factory):
    """The table of the six points run without a fault."""
    folder = tmp_path_factory.mktemp("clean")
    (folder / "m").mkdir()
    return run_sweep(FAULTS, fault_points(folder / "m"), folder / "out", workers=2, progress=False, key_of=by_value)


@pytest.fixture(scope="module")
def dask_cluster(tmp_path_factory):
    """A real Dask scheduler and two single-threaded workers under nannies on loopback, as
    a user starts them (``dask scheduler``, ``dask worker``), stopped when the tests end."""
    import os
    import subprocess
    import sys
    from pathlib import Path

    distributed = pytest.importorskip("distributed")
    folder = tmp_path_factory.mktemp("dask")
    info = folder / "scheduler.json"
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(Path(__file__).parent), os.environ.get("PYTHONPATH", "")])}
    common = ["--no-dashboard", "--scheduler-file", str(info)]
    scheduler = subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1",
                                  "--port", "0", *common], env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    workers = None
    try:
        for _ in range(300):
            if info.exists() and info.stat().st_size:
                break
            time.sleep(0.1)
        workers = subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_worker", "--nworkers", "2",
                                    "--nthreads", "1", "--host", "127.0.0.1", *common], env=env,
                                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        with distributed.Client(scheduler_file=str(info), timeout=30) as client:
            client.wait_for_workers(2, timeout=60)
            address = client.scheduler.address
        yield address
    finally:
        for process in (workers, scheduler):
            if process is not None:
                process.terminate()
                try:
                    process.wait(timeout=30)
                except subprocess.TimeoutExpired:
                    process.kill()


@pytest.mark.slow
@pytest.mark.parametrize("executor", ["local", "dask"])
def test_killed_raising_and_hanging_points_cost_only_themselves(tmp_path, capsys, request, executor, clean_table):
    """On a 2-worker local pool and on a Dask cluster on loopback: a point whose worker is
    SIGKILLed once runs again and finishes; a point that raises and one that hangs past
    --point-timeout are reported in failed/ (ValueError with its traceback; PointTimeout),
    each run once; every other point finishes once; the summary line says exactly that.
    Rerun with the faults gone, only the failed points run, and the table is the clean
    sweep's."""
    where = dict(scheduler=request.getfixturevalue("dask_cluster")) if executor == "dask" else dict(workers=2)
    markers, out = tmp_path / "m", tmp_path / "out"
    markers.mkdir()
    faulty = fault_points(markers, {1: 1, 2: "raise", 3: "hang"})
    start = time.monotonic()
    results = run_sweep(FAULTS, faulty, out, progress=False, key_of=by_value, timeout=POINT_TIMEOUT, **where)
    took = time.monotonic() - start
    assert took < POINT_TIMEOUT + 40, took
    assert sorted(results) == ["value=0", "value=1", "value=4", "value=5"]
    assert all(results[k] == clean_table[k] for k in results)
    runs = {v: runs_of(markers, v) for v in range(6)}
    assert runs[1] == (2, 1) and runs[2] == (1, 0) and runs[3] == (1, 0), runs
    assert all(runs[v][1] == 1 for v in (0, 4, 5)), runs  # each finished once
    if executor == "local":  # a remote pool's worker holds up to two points: one may be charged the death
        assert all(runs[v] == (1, 1) for v in (0, 4, 5)), runs
    failed = {p.stem: p.read_text() for p in (out / "failed").glob("*.txt")}
    assert sorted(failed) == ["value=2", "value=3"]
    assert "ValueError: value=2 is out of range" in failed["value=2"] and "Traceback" in failed["value=2"]
    assert failed["value=3"].startswith(f"PointTimeout: it ran past the point timeout (--point-timeout) of "
                                        f"{POINT_TIMEOUT:g} s")
    err = capsys.readouterr().err
    assert "4 of 6 points finished (4 run now, 0 found finished" in err
    assert "2 failed (each one's report is in" in err and "ValueError: value=2" in err and "PointTimeout: value=3" in err
    again = run_sweep(FAULTS, fault_points(markers), out, progress=True, key_of=by_value, **where)
    assert again == clean_table
    after = {v: runs_of(markers, v) for v in range(6)}
    assert all(after[v] == runs[v] for v in (0, 1, 4, 5)) and after[2] == (2, 1) and after[3] == (2, 1), after
    assert not (out / "failed").exists() or not list((out / "failed").glob("*.txt"))
    assert "6 of 6 points finished (2 run now, 4 found finished" in capsys.readouterr().err


@pytest.mark.slow
def test_a_point_whose_worker_always_dies_names_its_attempts_and_signals(tmp_path, capsys):
    """The local pool's report of a point that killed every worker it ran on: KilledWorker,
    the attempts (1 + retries) with each worker's pid and signal, as its nanny saw it."""
    markers, out = tmp_path / "m", tmp_path / "out"
    markers.mkdir()
    results = run_sweep(FAULTS, fault_points(markers, {0: 99})[:2], out, workers=2, progress=False,
                        key_of=by_value, retries=1)
    assert list(results) == ["value=1"]
    text = (out / "failed" / "value=0.txt").read_text()
    assert "KilledWorker: 2 attempts: pid " in text and text.count("was killed by signal 9 (SIGKILL)") == 2, text
    assert "1 failed (each one's report is in" in (err := capsys.readouterr().err) and "KilledWorker: value=0" in err


INTERRUPTED = """
import sys
sys.path.insert(0, {tests!r})
from pathlib import Path
from taichi_film.studies.sweep import run_sweep
import test_sweep as T
run_sweep(T.FAULTS, T.fault_points(Path({markers!r}), seconds=2.0), Path({out!r}), progress=False,
          key_of=T.by_value, **{where!r})
"""


@pytest.mark.slow
@pytest.mark.parametrize("executor", ["local", "dask"])
def test_an_interrupted_sweep_says_what_finished_and_a_rerun_runs_only_the_rest(tmp_path, request, executor,
                                                                                 clean_table):
    """Ctrl-C (SIGINT to the command's process group, as a terminal sends it) once two
    points have finished: exit 130 and one line with the count of finished points, which
    is what is on disk; the rerun runs only the others (no finished point runs again),
    and its table is the clean sweep's."""
    import os
    import signal
    import subprocess
    import sys
    from pathlib import Path

    where = dict(scheduler=request.getfixturevalue("dask_cluster")) if executor == "dask" else dict(workers=2)
    markers, out = tmp_path / "m", tmp_path / "out"
    markers.mkdir()
    script = INTERRUPTED.format(tests=str(Path(__file__).parent), markers=str(markers), out=str(out), where=where)
    # SIGINT as a terminal has it: a shell that starts a command in the background (as CI may
    # start this suite) makes it ignore SIGINT, and its children would inherit that
    process = subprocess.Popen([sys.executable, "-c", script], stderr=subprocess.PIPE, text=True,
                               start_new_session=True,
                               preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        deadline = time.monotonic() + 120
        while len(list((out / "points").glob("*.json")) if (out / "points").exists() else []) < 2:
            assert process.poll() is None and time.monotonic() < deadline, "the sweep ended or stalled"
            time.sleep(0.1)
        os.killpg(process.pid, signal.SIGINT)
        _, err = process.communicate(timeout=60)
    finally:
        if process.poll() is None:
            os.killpg(process.pid, signal.SIGKILL)
    finished = sorted(p.stem for p in (out / "points").glob("*.json"))
    assert process.returncode == 130, err
    assert f"interrupted: {len(finished)} of 6 points are finished" in err and "Traceback" not in err, err
    assert 2 <= len(finished) < 6
    before = {v: runs_of(markers, v) for v in range(6)}
    again = run_sweep(FAULTS, fault_points(markers, seconds=2.0), out, progress=False, key_of=by_value, **where)
    assert again == clean_table
    for key in finished:  # not run again
        v = int(key.split("=")[1])
        assert runs_of(markers, v) == before[v], (key, before[v])


def test_a_command_whose_points_failed_exits_1_and_says_how_many(tmp_path, capsys):
    """What the sweep commands end with: exit 1 and one line while any of their points'
    reports is in failed/ (it is removed when the point finishes), nothing otherwise;
    reports of points that are not the command's do not count."""
    import argparse

    from taichi_film.runs.flags import exit_if_points_failed
    from taichi_film.studies.sweep import failures

    parser = argparse.ArgumentParser(prog="sweep")
    (tmp_path / "failed").mkdir()
    (tmp_path / "failed" / "a=1.txt").write_text("Traceback ...\nValueError: a=1 is out of range\n")
    (tmp_path / "failed" / "other.txt").write_text("KilledWorker: 3 attempts\n")
    assert failures(tmp_path, ["a=1", "a=2"]) == {"a=1": "ValueError: a=1 is out of range"}
    exit_if_points_failed(parser, tmp_path, ["a=2", "a=3"])  # none of these failed: no exit
    with pytest.raises(SystemExit) as exit_:
        exit_if_points_failed(parser, tmp_path, ["a=1", "a=2", "a=3"])
    err = capsys.readouterr().err
    assert exit_.value.code == 1 and err.startswith("sweep: 1 of 3 points failed (each one's report is in")
    assert len(err.strip().splitlines()) == 1
