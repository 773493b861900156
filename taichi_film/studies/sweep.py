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

The local pool uses the *spawn* start method: with fork, workers hang when the
parent has initialised Taichi.  Every worker initialises Taichi once (``init``
keyword arguments, one thread per worker by default).  Dask is an optional extra
(``pip install -e .[distributed]``).
"""
from __future__ import annotations

import importlib
import json
import multiprocessing
import os
import re
import traceback
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import Iterable

__all__ = ["run_sweep", "point_key", "load_results", "load_arrays", "write_rows"]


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


def run_point(task: str, point: dict, init: dict) -> dict:
    """Run one point in a worker (initialising Taichi there once)."""
    from ..model import backend

    backend.init(**init)
    return _resolve(task)(**point)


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


def run_sweep(task: str, points: Iterable[dict], out: Path, workers: int | None = None,
              scheduler: str | None = None, init: dict | None = None, progress: bool = True,
              key_of=None) -> dict[str, dict]:
    """Run ``task`` at every point not yet finished in ``out``; return all results by key.

    ``workers``: local processes (default: the available cores); ``scheduler``: the
    address of a Dask scheduler, which replaces the local pool.  ``key_of``: the key of a
    point (default :func:`point_key`), for points whose items are not all plain values.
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
            arrays = result.pop("_arrays", None) if isinstance(result, dict) else None
            if arrays:
                _write_arrays(out / "arrays" / f"{key}.npz", arrays)
            _write(out / "points" / f"{key}.json", json.dumps(result, indent=1, default=float))
            (out / "failed" / f"{key}.txt").unlink(missing_ok=True)
            done[key] = result
        bar.update()

    if todo and scheduler:
        from distributed import Client, as_completed as dask_completed

        with Client(scheduler) as client:
            futures = {client.submit(run_point, task, p, init, pure=False, key=f"{key}-{os.getpid()}"): key
                       for key, p in todo}
            for future in dask_completed(futures):
                finished(futures[future], future)
    elif todo:
        from ..model.backend import available_cores

        context = multiprocessing.get_context("spawn")
        with ProcessPoolExecutor(max_workers=workers or available_cores(), mp_context=context) as pool:
            futures = {pool.submit(run_point, task, p, init): key for key, p in todo}
            for future in as_completed(futures):
                finished(futures[future], future)
    bar.close()
    return {k: done[k] for k in keys if k in done}
