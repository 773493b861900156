"""The sweep runner: local spawn pool and Dask LocalCluster give the same results;
finished points are skipped on a rerun; a failing point does not stop the others."""
import json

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
