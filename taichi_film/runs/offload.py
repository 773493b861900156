"""Frames, metrics rows and snapshots written by a worker process beside the step.

Taichi holds Python's GIL while a kernel runs (``benchmarks/gil.py``), so a thread could
draw and label only between the step's launches.  Instead the run's main process copies
what those writers read of the simulation at each of their times (:class:`StateCopy`: the
heights and node states, and for a metrics row the energy and the share of rows updated)
and puts it on a bounded queue; a worker process (spawned: Taichi is not fork-safe) holds
the writers themselves (:class:`~taichi_film.runs.writers.FramesAndMovie`,
:class:`~taichi_film.runs.writers.MetricsCsv`, :class:`~taichi_film.runs.writers.Snapshots`)
and calls them with the copies, in order: the files are byte for byte those the writers
write in the main process.

The main process keeps one :class:`Offloaded` stand-in per writer, with its name, times and
count (the checkpoints' counters); before a checkpoint is written the queue is drained
(:meth:`Channel.sync`), so that every file a checkpoint counts is on disk.  An error in the
worker (a rise of the energy: ``SimulationDiverged``; a full disk) stops the run at the
main process's next event, with the worker's message; nothing is written after it.
"""
from __future__ import annotations

import contextlib
import multiprocessing
import queue
import sys
import traceback
from types import SimpleNamespace

__all__ = ["OFFLOADED", "AUTO_NODES", "StateCopy", "Channel", "Offloaded", "WritersFailed", "offload", "use_worker"]


class WritersFailed(RuntimeError):
    """The writers' process stopped or failed (its message, or its traceback)."""

#: the writers the worker takes (by name); the others (the loading, VTK frames) stay in the main process
OFFLOADED = ("frames", "rows", "snapshots")
#: ``--writers auto`` uses a worker from this many nodes up (and only with a core to spare):
#: below it the worker's start (spawning Python, importing NumPy, SciPy and matplotlib: about
#: a second) costs more than the writing it takes off the step
AUTO_NODES = 200 * 200
#: copies waiting for the worker at most; the main process waits beyond it
QUEUE_SIZE = 4
#: seconds the main process waits for the worker to finish what it was given
TIMEOUT = 600.0


def use_worker(choice: str, nodes: int, threads: int, cores: int) -> bool:
    """``--writers``: "process", "inline", or "auto": a process where the step leaves a core
    idle (``threads`` of the step below the ``cores`` this process may use) and the lattice
    has AUTO_NODES nodes or more.  On two cores with the step on both (the default), a worker
    takes the second band's core: Fig. 10 took 45.5 s against 35.6 s inline (docs/speed.md),
    so auto is inline there.  A daemonic process (a Dask or multiprocessing pool's worker)
    may not start one: inline."""
    if multiprocessing.current_process().daemon:
        return False
    return choice == "process" or (choice == "auto" and nodes >= AUTO_NODES and cores > threads)


class StateCopy:
    """What the offloaded writers read of a Simulation at one step, copied (picklable).
    ``row``: also the energy and the share of rows updated since the last row (a metrics
    row; taking the share resets the simulation's count, so only a row takes it)."""

    def __init__(self, sim, row: bool):
        self.tau, self.steps, self.nx, self.ny = sim.tau, sim.steps, sim.nx, sim.ny
        self._status, self._heights = sim.status(), sim.heights()
        self._energy = sim.energy() if row else None
        self._active = sim.active_fraction() if row else None
        self.params = SimpleNamespace(eps=sim.params.eps, dtau=sim.params.dtau, k_b=sim.params.k_b)
        self.precision = sim.precision
        self.load_work = sim.load_work

    def heights(self):
        return self._heights

    def attached(self):
        from ..model.lattice import ATTACHED

        return self._status == ATTACHED

    def detached(self):
        from ..model.lattice import DETACHED

        return self._status == DETACHED

    def energy(self) -> float:
        return self._energy

    def active_fraction(self) -> float:
        return self._active


def _serve(settings, nx: int, ny: int, inbox, outbox) -> None:
    """The worker: build the writers, then take messages until "close" (or until the main
    process is gone: a run killed outright leaves no worker behind).  Ctrl-C and SIGTERM
    are the main process's to handle: it checkpoints, then closes the worker."""
    import os
    import signal

    from .writers import default_writers

    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, signal.SIG_IGN)
    parent = os.getppid()
    writers, failed = {}, None
    try:
        writers = {w.name: w for w in default_writers(settings, nx, ny) if w.name in OFFLOADED}
    except BaseException:  # noqa: BLE001 - reported to the main process, which raises
        failed = traceback.format_exc()
        outbox.put(("error", failed))
    while True:
        try:
            kind, *body = inbox.get(timeout=1.0)
        except queue.Empty:
            if os.getppid() != parent:
                return
            continue
        try:
            if failed is not None and kind not in ("sync", "close"):
                continue  # nothing is written after an error
            if kind == "open":
                for w in writers.values():
                    w.open(body[0])
            elif kind == "event":
                writers[body[0]](body[1])
            elif kind == "sync":
                outbox.put(("synced", body[0]))
            elif kind == "close":
                for w in writers.values():
                    w.close(finished=body[0] and failed is None)
                outbox.put(("closed", writers["rows"].rows if "rows" in writers else []))
                return
        except BaseException as exc:  # noqa: BLE001
            failed = traceback.format_exc()
            outbox.put(("error", failed, exc if _picklable(exc) else None))


def _picklable(exc) -> bool:
    import pickle

    try:
        pickle.loads(pickle.dumps(exc))
        return True
    except Exception:  # noqa: BLE001
        return False


@contextlib.contextmanager
def _main_not_imported():
    """Spawn runs the parent's main script again in the child unless it is guarded by
    ``if __name__ == "__main__"``; the worker needs nothing of it (its target and arguments
    are the package's), so while it starts, the script's path is hidden from spawn (which
    reads ``__main__.__file__`` when the script was not run with -m)."""
    main = sys.modules.get("__main__")
    path = getattr(main, "__file__", None)
    if path is None or getattr(main, "__spec__", None) is not None:
        yield
        return
    del main.__file__
    try:
        yield
    finally:
        main.__file__ = path


class Channel:
    """The main process's end: the worker, its two queues, and what came back."""

    def __init__(self, settings, nx: int, ny: int):
        ctx = multiprocessing.get_context("spawn")
        self.inbox, self.outbox = ctx.Queue(QUEUE_SIZE), ctx.Queue()
        self.process = ctx.Process(target=_serve, args=(settings, nx, ny, self.inbox, self.outbox), daemon=True,
                                   name="taichi-film writers")
        with _main_not_imported():
            self.process.start()
        self.closed, self.opened, self.pending, self.rows, self._token = False, False, False, [], 0

    def open(self, counters: dict) -> None:
        """The worker's writers open with the checkpoint's counters (once)."""
        if not self.opened:
            self.opened = True
            self.send("open", counters)

    def _raise_if_failed(self, message) -> None:
        if message[0] != "error":
            return
        exc = message[2] if len(message) > 2 else None
        self.close(False, wait=False)
        if exc is not None:
            raise exc
        raise WritersFailed(f"the writers' process failed:\n{message[1]}")

    def poll(self) -> None:
        """Raise the worker's error, if it sent one."""
        while True:
            try:
                message = self.outbox.get_nowait()
            except queue.Empty:
                return
            self._raise_if_failed(message)

    def send(self, *message) -> None:
        self.poll()
        waited = 0.0
        while True:  # a full queue waits for the worker, as long as it lives
            try:
                self.inbox.put(message, timeout=1.0)
                break
            except queue.Full:
                waited += 1.0
                self._check_alive()
                if waited >= TIMEOUT:
                    raise WritersFailed(f"the writers' process took no copy for {TIMEOUT:.0f} s") from None
        self.pending = self.pending or message[0] == "event"

    def _check_alive(self) -> None:
        if not self.process.is_alive() and self.outbox.empty():
            self.closed = True
            raise WritersFailed(f"the writers' process stopped (exit code {self.process.exitcode}); "
                                "--writers inline writes between the steps instead")

    def _wait_for(self, kind: str):
        while True:
            self._check_alive()
            try:
                message = self.outbox.get(timeout=1.0)
            except queue.Empty:
                continue
            self._raise_if_failed(message)
            if message[0] == kind:
                return message

    def sync(self) -> None:
        """Wait until the worker has written everything sent so far."""
        if self.closed or not self.pending:
            return
        self._token += 1
        self.send("sync", self._token)
        self._wait_for("synced")
        self.pending = False

    def close(self, finished: bool, wait: bool = True) -> None:
        if self.closed:
            return
        self.closed = True
        try:
            self.inbox.put(("close", finished), timeout=TIMEOUT)
            if wait:
                _, self.rows = self._wait_for("closed")
        finally:
            self.process.join(timeout=TIMEOUT if wait else 5.0)
            if self.process.is_alive():
                self.process.terminate()


class Offloaded:
    """A writer's stand-in in the main process: its name, times and count; its events go
    to the worker as copies."""

    def __init__(self, name: str, times, channel: Channel):
        self.name, self.times, self.channel, self.count = name, times, channel, 0

    @property
    def rows(self) -> list:
        return self.channel.rows

    def open(self, counters: dict) -> None:
        self.count = counters.get(self.name, 0)
        self.channel.open(counters)

    def __call__(self, sim) -> None:
        self.channel.send("event", self.name, StateCopy(sim, row=self.name == "rows"))
        self.count += 1

    def sync(self) -> None:
        self.channel.sync()

    def close(self, finished: bool) -> None:
        self.channel.close(finished)


def offload(settings, writers, nx: int, ny: int) -> list:
    """The writers with the offloaded ones replaced by stand-ins on one worker (the first
    stand-in's ``open(counters)`` opens the worker's writers)."""
    channel = Channel(settings, nx, ny)
    return [Offloaded(w.name, w.times, channel) if w.name in OFFLOADED else w for w in writers]
