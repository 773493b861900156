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
