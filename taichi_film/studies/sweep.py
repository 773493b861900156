"""Sweeps of independent simulations: a local process pool, or a Dask cluster.

    results = run_sweep("taichi_film.stripe:classify_point", points, out, workers=2)
    results = run_sweep(..., scheduler="tcp://host:8786")     # on a Dask cluster

Each point is a dict of keyword arguments of the task, a function named as
``"module:function"`` (so that any worker can import it).  A point's result (a dict)
is written to ``out/points/<key>.json`` when it finishes (atomically: temporary file,
then rename); a rerun skips the points already there; a point that raises is
reported in ``out/failed/<key>.txt`` and does not stop the others.  A task may return
NumPy arrays under the key ``"_arrays"`` (a dict of name -> array): they are written
to ``out/arrays/<key>.npz`` (:func:`load_arrays`), not into the JSON.

The local pool is a Dask ``LocalCluster`` of single-threaded worker processes (spawned:
with fork, workers hang when the parent has initialised Taichi), each under a nanny. A
worker that dies (any signal, an out-of-memory kill, a segfault in a kernel) costs only
its own point: the nanny starts a fresh worker and the point runs again, up to
``retries`` more times, after which it is reported in ``out/failed/<key>.txt``
(``KilledWorker``: the attempts) while every other point goes on. A
``ProcessPoolExecutor`` would instead break on the first death and fail every pending
point (measured: a 2-worker map, one worker SIGKILLed, lost all its points), and it cannot
say which point killed its worker. Every worker initialises Taichi once (``init`` keyword
arguments, one thread per worker by default).
"""
from __future__ import annotations

import contextlib
import importlib
import json
import logging
import os
import re
import traceback
from pathlib import Path
from typing import Iterable

__all__ = ["run_sweep", "point_key", "load_results", "load_arrays", "write_rows", "RETRIES"]

#: how many more times a point runs after the worker running it died (a fresh worker each time)
RETRIES = 2


def point_key(point: dict) -> str:
    """A file name for a point: its items, sorted, as key=value joined by '_'."""
    text = "_".join(f"{k}={point[k]:.6g}" if isinstance(point[k], float) else f"{k}={point[k]}"
                    for k in sorted(point))
    return re.sub(r"[^A-Za-z0-9=._+-]", "-", text)


def _resolve(task: str):
    module, _, name = task.partition(":")
    if not name:
        raise ValueError(f"task={task!r} must be named as 'module:function'")
    return getattr(importlib.import_module(module), name)


def run_point(task: str, point: dict, init: dict, out: str | None = None, key: str | None = None) -> dict:
    """Run one point in a worker (initialising Taichi there once).  With ``out`` and
    ``key`` the worker writes the point's result (and arrays) itself, and a point already
    written is read back, not run: a result lost with a worker that died after finishing it
    (Dask then recomputes it) costs a file read, not a run."""
    path = None if out is None else Path(out) / "points" / f"{key}.json"
    if path is not None and path.exists():
        return json.loads(path.read_text())
    from ..model import backend

    backend.init(**init)
    result = _resolve(task)(**point)
    if path is not None:
        _store(Path(out), key, result)
    return result


def _store(out: Path, key: str, result) -> None:
    """Write a point's result: its arrays (``"_arrays"``, taken out of it) and its JSON."""
    arrays = result.pop("_arrays", None) if isinstance(result, dict) else None
    if arrays:
        _write_arrays(out / "arrays" / f"{key}.npz", arrays)
    _write(out / "points" / f"{key}.json", json.dumps(result, indent=1, default=float))


def _write(path: Path, text: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(path.suffix + ".tmp")
    with open(tmp, "w") as f:
        f.write(text)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def _write_arrays(path: Path, arrays: dict) -> None:
    import numpy as np

    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.stem + ".tmp.npz")
    with open(tmp, "wb") as f:
        np.savez_compressed(f, **arrays)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def load_arrays(out: Path, key: str) -> dict:
    """The arrays a point's task returned under ``"_arrays"`` (empty if none)."""
    import numpy as np

    path = Path(out) / "arrays" / f"{key}.npz"
    if not path.exists():
        return {}
    with np.load(path) as data:
        return {k: data[k] for k in data.files}


def write_rows(path, rows) -> None:
    """A sweep's table as CSV: a column for every key any row has, in the order they first come."""
    import csv

    fields = list(dict.fromkeys(k for r in rows for k in r))
    with open(path, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=fields)
        writer.writeheader()
        writer.writerows(rows)


def load_results(out: Path) -> dict[str, dict]:
    """The finished points of a sweep folder, by key."""
    folder = Path(out) / "points"
    return {p.stem: json.loads(p.read_text()) for p in sorted(folder.glob("*.json"))} if folder.exists() else {}


@contextlib.contextmanager
def _local_client(workers: int | None, points: int, retries: int):
    """A Dask client on a LocalCluster of single-threaded workers under nannies (module
    docstring): at most ``workers`` (default: the available cores) and no more than ``points``."""
    import dask
    from distributed import Client, LocalCluster

    from ..model.backend import available_cores

    n = min(workers or available_cores(), points)
    # a worker holds only the point it runs (saturation 1), so that a death is charged to that
    # point; no memory limit of Dask's own (a point's memory is the model's, checked before a run)
    with dask.config.set({"distributed.scheduler.allowed-failures": int(retries),
                          "distributed.scheduler.worker-saturation": 1.0,
                          "distributed.worker.multiprocessing-method": "spawn"}), \
            LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None,
                         memory_limit=0, silence_logs=logging.CRITICAL) as cluster, Client(cluster) as client:
        yield client


def run_sweep(task: str, points: Iterable[dict], out: Path, workers: int | None = None,
              scheduler: str | None = None, init: dict | None = None, progress: bool = True,
              key_of=None, retries: int = RETRIES) -> dict[str, dict]:
    """Run ``task`` at every point not yet finished in ``out``; return all results by key.

    ``workers``: local processes (default: the available cores); ``scheduler``: the
    address of a Dask scheduler, which replaces the local pool.  ``key_of``: the key of a
    point (default :func:`point_key`), for points whose items are not all plain values.
    ``retries``: how many more times a point whose worker died runs, on a fresh worker
    (the local pool's; a scheduler's own setting holds there).
    """
    from tqdm import tqdm

    _resolve(task)  # fail early on a bad task name
    out = Path(out)
    init = {"arch": "cpu", "precision": "f64", "threads": 1, **(init or {})}
    points = list(points)
    keys = [(key_of or point_key)(p) for p in points]
    if len(set(keys)) != len(keys):
        raise ValueError("the sweep has repeated points")
    done = load_results(out)
    todo = [(k, p) for k, p in zip(keys, points) if k not in done]
    bar = tqdm(total=len(points), initial=len(points) - len(todo), unit="point", disable=not progress)

    def finished(key, future):
        try:
            result = future.result()
        except Exception as exc:  # a failed point is reported, the others go on
            text = "".join(traceback.format_exception(type(exc), exc, exc.__traceback__))
            _write(out / "failed" / f"{key}.txt", text)
            bar.write(f"point {key} failed: {type(exc).__name__}: {exc}")
        else:
            if not (out / "points" / f"{key}.json").exists():  # a scheduler's worker: it did not write it
                _store(out, key, result)
            (out / "failed" / f"{key}.txt").unlink(missing_ok=True)
            done[key] = result
        bar.update()

    def on(client, local: bool) -> None:
        from distributed import as_completed as dask_completed

        where = str(out.resolve()) if local else None  # a remote worker's disk is not ours
        futures = {client.submit(run_point, task, p, init, where, key, pure=False, key=f"{key}-{os.getpid()}"): key
                   for key, p in todo}
        for future in dask_completed(futures):
            finished(futures[future], future)

    if todo and scheduler:
        from distributed import Client

        with Client(scheduler) as client:
            on(client, local=False)
    elif todo:
        with _local_client(workers, len(todo), retries) as client:
            on(client, local=True)
    bar.close()
    return {k: done[k] for k in keys if k in done}
