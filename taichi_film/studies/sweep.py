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

The pool runs no more points at once than fit in the memory available when the sweep
starts: each point's estimate is its task's ``nodes`` (a function of the task's arguments,
as ``delamination_point.nodes``) through :func:`taichi_film.model.resources.point_bytes`,
or ``memory``; a point that would not fit alone is refused before any worker starts.
"""
from __future__ import annotations

import contextlib
import importlib
import json
import logging
import os
import re
import sys
import time
import traceback
import warnings
from pathlib import Path
from typing import Iterable

__all__ = ["run_sweep", "point_key", "load_results", "load_arrays", "failures", "write_rows", "RETRIES"]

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
    if out is not None:  # who ran it: a death is told by its pid (_death_line)
        attempts = Path(out) / "attempts" / f"{key}.txt"
        attempts.parent.mkdir(parents=True, exist_ok=True)
        with open(attempts, "a") as f:
            f.write(f"{os.getpid()}\n")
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


class _Deaths(logging.Handler):
    """What the nannies of a local pool (in this process) say of their workers' deaths, by
    pid: "was killed by signal 9", "exited with status 1"."""

    LINE = re.compile(r"Worker process (\d+) (.*)")

    def __init__(self):
        super().__init__(logging.INFO)
        self.by_pid: dict[int, str] = {}

    def emit(self, record) -> None:
        import signal

        found = self.LINE.match(record.getMessage())
        if found:
            said = found.group(2)
            number = re.search(r"signal (\d+)", said)
            if number:
                with contextlib.suppress(ValueError):
                    said += f" ({signal.Signals(int(number.group(1))).name})"
            self.by_pid[int(found.group(1))] = said


def _death_line(out: Path, key: str, deaths: _Deaths | None) -> str:
    """The attempts of a point whose workers died, each with its worker's pid and death."""
    path = out / "attempts" / f"{key}.txt"
    pids = [int(p) for p in path.read_text().split()] if path.exists() else []
    if not pids:
        return "its attempts are not known here (a scheduler's workers)"
    told = {} if deaths is None else deaths.by_pid
    return f"{len(pids)} attempts: " + "; ".join(f"pid {p} {told.get(p, 'no word from its nanny')}" for p in pids)


def _ignore_interrupts_plugin():
    from distributed.diagnostics.plugin import WorkerPlugin

    class IgnoreInterrupts(WorkerPlugin):
        """Ctrl-C in a terminal reaches every process of the command: the local pool's
        workers leave it to this one (which closes the pool and says what finished), rather
        than each dying with a traceback.  Set in every worker, restarted ones too."""

        name = "taichi-film-ignore-sigint"

        def setup(self, worker):
            import signal
            import threading

            if threading.current_thread() is threading.main_thread():
                signal.signal(signal.SIGINT, signal.SIG_IGN)

    return IgnoreInterrupts()


def failures(out: Path, keys: Iterable[str]) -> dict[str, str]:
    """The points among ``keys`` that failed in their last run in ``out`` (``failed/``: a
    point's report is removed when it finishes), each with the last line of its report."""
    folder = Path(out) / "failed"
    found = {}
    for key in keys:
        path = folder / f"{key}.txt"
        if path.exists():
            lines = path.read_text().strip().splitlines()
            found[key] = lines[-1] if lines else ""
    return found


@contextlib.contextmanager
def _local_client(n: int, retries: int):
    """A Dask client on a LocalCluster of ``n`` single-threaded workers under nannies (module
    docstring), and what the nannies said of their workers' deaths (:class:`_Deaths`)."""
    import dask
    from distributed import Client, LocalCluster

    # a worker holds only the point it runs (saturation 1), so that a death is charged to that
    # point; no memory limit of Dask's own (a point's memory is the model's, checked before a run)
    with warnings.catch_warnings(), dask.config.set({"distributed.scheduler.allowed-failures": int(retries),
                                                     "distributed.scheduler.worker-saturation": 1.0,
                                                     "distributed.worker.multiprocessing-method": "spawn"}):
        # the scheduler's HTTP server (health checks; no dashboard here) takes another port
        # when 8787 is taken, as by a second sweep, and warns: no concern of the user's
        warnings.filterwarnings("ignore", message="Port 8787 is already in use")
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None,
                               memory_limit=0, silence_logs=logging.CRITICAL)
    with cluster, Client(cluster) as client:
        client.register_plugin(_ignore_interrupts_plugin())
        nanny = logging.getLogger("distributed.nanny")
        level, propagate, deaths = nanny.level, nanny.propagate, _Deaths()
        nanny.setLevel(logging.INFO)
        nanny.propagate = False
        nanny.addHandler(deaths)
        try:
            yield client, deaths
        finally:
            nanny.removeHandler(deaths)
            nanny.setLevel(level)
            nanny.propagate = propagate


def _pool(task: str, workers: int | None, todo: list, memory) -> tuple[int, str]:
    """The local pool's size for the points ``todo`` ((key, point) pairs) and the line that
    says why it is smaller than ``workers`` (:func:`taichi_film.model.resources.pool_size`)."""
    from ..model.backend import available_cores
    from ..model.resources import pool_size

    if workers is not None and workers < 1:
        raise ValueError(f"workers={workers} is out of range: a positive integer")
    needs = [n for n in (_need(task, p, memory) for _, p in todo) if n is not None]
    if not needs:
        return min(workers or available_cores(), len(todo)), ""
    return pool_size(workers, len(todo), max(needs), "a point of this sweep")


def _need(task: str, point: dict, memory) -> int | None:
    """The bytes ``point`` needs in its worker: ``memory`` (a number or a function of the
    point), else from the task's ``nodes`` attribute (a function of the task's arguments,
    defaults included, giving the point's node count: ``point_bytes`` of it), else None."""
    import inspect

    from ..model.resources import point_bytes

    if memory is not None:
        return int(memory(point) if callable(memory) else memory)
    function = _resolve(task)
    nodes = getattr(function, "nodes", None)
    if nodes is None:
        return None
    bound = inspect.signature(function).bind(**point)
    bound.apply_defaults()
    return point_bytes(nodes(**bound.arguments))


def run_sweep(task: str, points: Iterable[dict], out: Path, workers: int | None = None,
              scheduler: str | None = None, init: dict | None = None, progress: bool = True,
              key_of=None, retries: int = RETRIES, memory=None, timeout: float | None = None) -> dict[str, dict]:
    """Run ``task`` at every point not yet finished in ``out``; return all results by key.

    ``workers``: local processes (default: the available cores); ``scheduler``: the
    address of a Dask scheduler, which replaces the local pool.  ``key_of``: the key of a
    point (default :func:`point_key`), for points whose items are not all plain values.
    ``retries``: how many more times a point whose worker died runs, on a fresh worker
    (the local pool's; a scheduler's own setting holds there).  ``memory``: the bytes one
    point needs in its worker (a number, or a function of the point; default: from the
    task's ``nodes`` attribute, :func:`_need`): the local pool then runs no more
    points at once than fit in the memory available, says so where that is fewer than
    ``workers``, and refuses (ValueError) before any worker starts if one alone does not fit.
    ``timeout``: the seconds a point may run; one that runs longer is stopped (its worker
    killed and replaced) and reported in ``out/failed/`` (PointTimeout), not retried.

    A line at the end says how many points finished and which failed, why (to stderr; with
    ``progress`` or a failure).  Interrupted (SIGINT, Ctrl-C), the pool is closed and a line
    says how many points are finished, which a rerun skips: SystemExit(130).
    """
    from tqdm import tqdm

    _resolve(task)  # fail early on a bad task name
    if timeout is not None and not (isinstance(timeout, (int, float)) and 0 < timeout < float("inf")):
        raise ValueError(f"timeout={timeout!r} is out of range: a positive number of seconds")
    out = Path(out)
    init = {"arch": "cpu", "precision": "f64", "threads": 1, **(init or {})}
    points = list(points)
    keys = [(key_of or point_key)(p) for p in points]
    if len(set(keys)) != len(keys):
        raise ValueError("the sweep has repeated points")
    done = load_results(out)
    todo = [(k, p) for k, p in zip(keys, points) if k not in done]
    pool, note = _pool(task, workers, todo, memory) if todo and not scheduler else (0, "")
    bar = tqdm(total=len(points), initial=len(points) - len(todo), unit="point", disable=not progress)
    if note:
        bar.write(note)

    sweep = _Sweep(task, init, out, done, bar, timeout)
    try:
        if todo and scheduler:
            from distributed import Client

            with Client(scheduler) as client:
                sweep.run(client, todo, local=False)
        elif todo:
            with _local_client(pool, retries) as (client, sweep.deaths):
                sweep.run(client, todo, local=True)
    except KeyboardInterrupt:
        bar.close()
        have = sum((out / "points" / f"{k}.json").exists() for k in keys)  # the pool is closed: all it wrote
        print(f"interrupted: {have} of {len(keys)} points are finished in {out / 'points'}; run the same command "
              f"again to run the other {len(keys) - have}", file=sys.stderr)
        raise SystemExit(130) from None
    bar.close()
    if progress or sweep.failed or (sweep.deaths and sweep.deaths.by_pid):
        print(sweep.summary(keys, todo), file=sys.stderr)
    return {k: done[k] for k in keys if k in done}


class _Sweep:
    """The pending points of one :func:`run_sweep` on a Dask client: their futures as they
    finish (written, or reported in ``failed/``), the timeout's watch, the summary."""

    def __init__(self, task: str, init: dict, out: Path, done: dict, bar, timeout: float | None):
        self.task, self.init, self.out, self.done, self.bar, self.timeout = task, init, out, done, bar, timeout
        self.failed: dict[str, str] = {}     # key -> why
        self.overdue: dict[str, float] = {}  # key -> how long it had run when the timeout stopped it
        self.deaths: _Deaths | None = None   # the local pool's nannies' word on their workers

    def run(self, client, todo: list, local: bool) -> None:
        from distributed import as_completed

        where = str(self.out.resolve()) if local else None  # a remote worker's disk is not ours
        futures = {client.submit(run_point, self.task, p, self.init, where, key, pure=False,
                                 key=f"{key}-{os.getpid()}"): key for key, p in todo}
        by_task = {f.key: f for f in futures}
        running: dict[tuple, float] = {}  # (task, worker) -> when it was first seen running
        queue = as_completed(futures)
        while not queue.is_empty():
            for future in queue.next_batch(block=False):
                self.finished(futures.pop(future), future)
                by_task.pop(future.key, None)
                # forgotten by the cluster: a result kept on a worker that is then lost
                # (killed, or restarted after a timeout) would be computed again
                future.release()
            if self.timeout is not None:
                _stop_overdue(client, by_task, futures, running, self.timeout, self.overdue, local)
            time.sleep(0.2)

    def finished(self, key: str, future) -> None:
        reason = self._outcome(key, future)
        if reason is None:
            (self.out / "failed" / f"{key}.txt").unlink(missing_ok=True)
            (self.out / "attempts" / f"{key}.txt").unlink(missing_ok=True)
        else:
            self.failed[key] = reason
            self.bar.write(f"point {key} failed: {reason}")
        self.bar.update()

    def _outcome(self, key: str, future) -> str | None:
        """Store a finished point's result (None), or report why it failed (the reason)."""
        path = self.out / "points" / f"{key}.json"
        if key in self.overdue:
            if path.exists():  # it finished as it was stopped
                self.done[key] = json.loads(path.read_text())
                return None
            reason = (f"PointTimeout: it ran past the point timeout (--point-timeout) of {self.timeout:g} s, "
                      f"for {self.overdue[key]:.0f} s; its worker was stopped and replaced")
            _write(self.out / "failed" / f"{key}.txt", reason + "\n")
            return reason
        try:
            result = future.result()
        except Exception as exc:  # a failed point is reported, the others go on
            reason = f"{type(exc).__name__}: {exc}"
            text = "".join(traceback.format_exception(type(exc), exc, exc.__traceback__))
            if type(exc).__name__ == "KilledWorker":
                reason = f"KilledWorker: {_death_line(self.out, key, self.deaths)}"
                text += reason + "\n"
            _write(self.out / "failed" / f"{key}.txt", text)
            return reason
        if not path.exists():  # a scheduler's worker: it did not write it
            _store(self.out, key, result)
        self.done[key] = result
        return None

    def summary(self, keys: list, todo: list) -> str:
        """How many points finished (now, before), and each that failed with why."""
        line = (f"{sum(k in self.done for k in keys)} of {len(keys)} points finished "
                f"({sum(k in self.done for k, _ in todo)} run now, {len(keys) - len(todo)} found finished in "
                f"{self.out / 'points'})")
        if self.failed:
            kinds: dict[str, list] = {}
            for key, reason in self.failed.items():
                kinds.setdefault(reason.split(":")[0], []).append(key)
            line += (f"; {len(self.failed)} failed (each one's report is in {self.out / 'failed'}/): "
                     + "; ".join(f"{kind}: {', '.join(ks)}" for kind, ks in kinds.items()))
        died = self.deaths.by_pid if self.deaths else {}
        if died:
            line += (f"; workers lost and replaced by fresh ones: {len(died)} ("
                     + ", ".join(f"pid {p} {w}" for p, w in died.items()) + ")")
        return line


def _stop_overdue(client, by_task: dict, futures: dict, running: dict, timeout: float, overdue: dict,
                  local: bool) -> None:
    """Cancel the points that have run past ``timeout`` seconds and stop their workers, which
    their nannies replace: a local worker is SIGKILLed (so a point stuck inside a kernel,
    holding the interpreter, stops too), a scheduler's is restarted through its nanny.  A
    point's time counts from when this first saw it running (every 0.2 s): the scheduler
    runs one point per worker at a time, so a point it says is processing is running."""
    import signal

    now = time.monotonic()
    seen, stop = set(), []
    for worker, tasks in client.processing().items():
        for task in tasks:
            seen.add((task, worker))
            start = running.setdefault((task, worker), now)
            future = by_task.get(task)
            if future is None or now - start <= timeout or futures[future] in overdue:
                continue
            overdue[futures[future]] = now - start
            future.cancel()
            stop.append(worker)
    for gone in set(running) - seen:
        del running[gone]
    if stop and local:
        pids = {w: info.get("pid") for w, info in client.scheduler_info()["workers"].items()}
        for worker in stop:
            with contextlib.suppress(OSError, TypeError):
                os.kill(pids.get(worker), signal.SIGKILL)
    elif stop:
        try:
            client.restart_workers(stop, raise_for_error=False)
        except Exception as exc:  # a worker gone meanwhile: its point is cancelled all the same
            print(f"restarting the workers of the points past the timeout: {type(exc).__name__}: {exc}",
                  file=sys.stderr)
