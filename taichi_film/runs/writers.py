"""What a delamination run writes while it runs, one small object per output.

Each writer has a ``name`` (its counter in the checkpoint), ``times`` (the taus it
fires at: its trigger, turned into steps by :func:`taichi_film.studies.protocol.run_schedule`),
``open(counters)`` (a fresh start, or cut back to what the checkpoint kept, so a
resumed run writes nothing twice), ``__call__(sim)`` (write once) and
``close(finished)``.  :class:`Checkpoints` is the exception: it is asked after every
batch of steps (``due``) and writes when the wall-clock or tau interval has passed.
"""
from __future__ import annotations

import csv
import math
import os
import time
from pathlib import Path

from ..analysis.metrics import state_metrics
from ..render import figures  # figures.write_png looked up per call (tests replace it)
from .checkpoints import save_checkpoint

__all__ = ["Picture", "FramesAndMovie", "Loading", "MetricsCsv", "Snapshots", "VtkFrames", "Checkpoints", "check_energy", "ENERGY_RISE",
           "every"]

#: relative energy rise between metrics rows that counts as a runaway (the overdamped
#: energy never rises; f32 rounding stays far below this, but for the floor of energy_floor)
ENERGY_RISE = 1e-4

INT_COLUMNS = ("detached_clusters", "attached_islands")


def every(interval: float, end_tau: float) -> list[float]:
    """0, interval, 2 interval, ... up to end_tau (a writer's times)."""
    return [k * interval for k in range(int(math.floor(end_tau / interval + 1e-9)) + 1)]


def energy_floor(sim) -> float:
    """The rounding floor of the energy of ``sim``'s lattice in its precision: each of a node's
    three opposite pairs of bonds costs ``k_b (cos + 1)``, and on a flat film cos + 1 cancels to
    a few float epsilons, whatever the strain (measured in f32 at 64^2, eps = 0.005, a relaxed
    seed: rises of 5e-5 over 33 steps of motions of 3e-7 l0, 3.6e-4 of the energy; none in
    f64).  16 k_b epsilon per node: 3.9e-4 at 64^2 in f32."""
    import numpy as np

    return 16.0 * sim.nx * sim.ny * sim.params.k_b * float(np.finfo(np.float32 if sim.precision == "f32"
                                                                     else np.float64).eps)


def check_energy(previous: float, now: float, sim) -> None:
    """Stop a run whose energy rose, by more than ENERGY_RISE of it and its rounding floor
    (:func:`energy_floor`): the step is unstable or the state is corrupt."""
    from ..model.simulation import SimulationDiverged

    if not now <= previous + ENERGY_RISE * abs(previous) + energy_floor(sim):
        raise SimulationDiverged(
            f"the energy rose from {previous:.8g} to {now:.8g} by step {sim.steps} (tau = {sim.tau:g}): "
            f"the overdamped energy cannot rise; reduce dtau (now {sim.params.dtau:g})")


class Picture:
    """The coloured height map of a state (frames and snapshots share it); a substrate
    map, as ``backdrop``, shows in faint greys on the attached film; on a compliant
    substrate the attached film's wrinkles show as a grey relief (heights in ``relief``)."""

    def __init__(self, nx: int, ny: int, z_range, cmap: str, backdrop=None, relief=None):
        from ..render import LatticeRaster

        self.raster = LatticeRaster(nx, ny, pixels_per_node=2)
        self.z_range, self.cmap, self.backdrop, self.relief = z_range, cmap, backdrop, relief

    def __call__(self, sim):
        from ..render import colourise

        return colourise(self.raster, sim.heights(), sim.attached(), self.z_range, self.cmap, shade=0.3,
                         backdrop=self.backdrop, relief=self.relief)


class FramesAndMovie:
    """frames/frame_NNNNN.png and movie.partial.mp4 (renamed movie.mp4 at the end)."""

    name = "frames"

    def __init__(self, out: Path, picture: Picture, title: str, fps: float, times, scale=None):
        from ..render import StillRenderer

        self.folder, self.partial, self.final = out / "frames", out / "movie.partial.mp4", out / "movie.mp4"
        self.picture, self.fps, self.times = picture, fps, times
        self.still = StillRenderer(picture.raster.shape, picture.z_range, picture.cmap, title, scale=scale)
        self.count, self.movie = 0, None

    def open(self, counters: dict) -> None:
        import imageio.v2 as imageio

        from ..render import MovieWriter

        self.count = counters.get(self.name, 0)
        for png in sorted(self.folder.glob("frame_*.png"))[self.count:]:
            png.unlink()  # drawn after the checkpoint: drawn again
        self.movie = MovieWriter(self.partial, self.fps)
        for png in sorted(self.folder.glob("frame_*.png")):
            self.movie.append(imageio.imread(png))

    def __call__(self, sim) -> None:
        rgb = self.still.render(self.picture(sim), sim.tau)
        figures.write_png(self.folder / f"frame_{self.count:05d}.png", rgb)
        self.movie.append(rgb)
        self.count += 1

    def close(self, finished: bool) -> None:
        if self.movie is not None:
            self.movie.close()
        if finished:
            os.replace(self.partial, self.final)


class Loading:
    """The substrate following eps(tau) (a :class:`~taichi_film.studies.loading.Schedule`):
    at each of its update times ``Simulation.set_eps(eps(tau))``; an event like the writers'
    (first in their list, so a row or frame of the same step sees the new substrate)."""

    name = "loading"

    def __init__(self, schedule, end_tau: float):
        self.schedule, self.times, self.count = schedule, schedule.times(end_tau), 0

    def open(self, counters: dict) -> None:
        self.count = counters.get(self.name, 0)

    def __call__(self, sim) -> None:
        sim.set_eps(self.schedule.eps_at(sim.tau))
        self.count += 1

    def close(self, finished: bool) -> None:
        pass


class MetricsCsv:
    """metrics.csv: a row of :class:`~taichi_film.analysis.metrics.StateMetrics` and the
    active fraction at each time; a rise of the energy stops the run (:func:`check_energy`)."""

    name = "rows"

    def __init__(self, out: Path, times, loading: bool = False):
        self.path, self.times, self.loading = out / "metrics.csv", times, loading
        self.rows, self.count, self._file, self._csv = [], 0, None, None
        self._regions = {}  # the last row's labelled regions, reused while the mask is the same

    def open(self, counters: dict) -> None:
        self.count = counters.get(self.name, 0)
        if self.count and self.path.exists():
            with open(self.path, newline="") as f:
                self.rows = [{k: float(v) for k, v in r.items()} for r in csv.DictReader(f)][:self.count]
        self._file = open(self.path, "w", newline="")
        for row in self.rows:
            self._write({k: (int(v) if k in INT_COLUMNS else v) for k, v in row.items()})

    def _write(self, row: dict) -> None:
        if self._csv is None:
            self._csv = csv.DictWriter(self._file, fieldnames=list(row))
            self._csv.writeheader()
        self._csv.writerow(row)
        self._file.flush()

    def __call__(self, sim) -> None:
        row = state_metrics(sim.tau, sim.energy(), sim.detached(), sim.heights(), sim.nx, sim.ny,
                            cache=self._regions).as_row()
        row["active_fraction"] = sim.active_fraction()  # of the lattice, since the row before
        if self.loading:  # the substrate's strain, and the work its changes did: H - load_work never rises
            row["eps"], row["load_work"] = sim.params.eps, sim.load_work
        if self.rows:  # without a schedule there is no load_work: H itself never rises
            before = self.rows[-1]
            check_energy(before["energy"] - before.get("load_work", 0.0), row["energy"] - row.get("load_work", 0.0), sim)
        self.rows.append(row)
        self._write(row)
        self.count += 1

    def close(self, finished: bool) -> None:
        if self._file is not None:
            self._file.close()


class Snapshots:
    """.snapshots/panel_<k>_<tau>.png: the pictures of panels.png, at the paper's times."""

    name = "snapshots"

    def __init__(self, out: Path, picture: Picture, times):
        self.folder, self.picture, self.times, self.count = out / ".snapshots", picture, times, 0

    def open(self, counters: dict) -> None:
        self.count = counters.get(self.name, 0)

    def __call__(self, sim) -> None:
        figures.write_png(self.folder / f"panel_{self.count}_{sim.tau:.6f}.png", self.picture(sim))
        self.count += 1

    def close(self, finished: bool) -> None:
        pass


class VtkFrames:
    """vtk/frame_NNNNN.vtu at the frames' times and vtk/run.pvd listing them with tau,
    for ParaView (taichi_film.io)."""

    name = "vtk"

    def __init__(self, out: Path, times, spacing: float):
        self.folder, self.times, self.spacing, self.count = out / "vtk", times, spacing, 0
        self.entries, self._triangles = [], None

    def open(self, counters: dict) -> None:
        self.count = counters.get(self.name, 0)
        self.folder.mkdir(exist_ok=True)
        for vtu in sorted(self.folder.glob("frame_*.vtu"))[self.count:]:
            vtu.unlink()  # written after the checkpoint: written again
        self.entries = self._listed()[:self.count]

    def _listed(self) -> list:
        import re

        pvd = self.folder / "run.pvd"
        if not pvd.exists():
            return []
        return [(float(t), f) for t, f in re.findall(r'timestep="([^"]+)" part="0" file="([^"]+)"', pvd.read_text())]

    def __call__(self, sim) -> None:
        from ..io import lattice_triangles, state_point_data, unwrapped_points, write_pvd, write_vtu

        if self._triangles is None:
            self._triangles = lattice_triangles(sim.nx, sim.ny)
        name = f"frame_{self.count:05d}.vtu"
        arrays = {"heights": sim.heights(), "attached": sim.attached(), "k_h": sim.k_h(), "f_max": sim.f_max(),
                  "node_energy": sim.node_energies(), "damage": sim.damage(),
                  **({"gamma": sim.gamma()} if sim.cohesive is not None else {})}
        write_vtu(self.folder / name, unwrapped_points(sim.positions(), sim.nx, sim.ny, self.spacing),
                  self._triangles, state_point_data(arrays))
        self.entries.append((sim.tau, name))
        write_pvd(self.folder / "run.pvd", self.entries)
        self.count += 1

    def close(self, finished: bool) -> None:
        pass


def default_writers(settings, nx: int, ny: int) -> list:
    """Frames and movie, metrics rows, snapshots: the outputs of every delamination scene."""
    out, end = settings.out, settings.end_tau
    picture = Picture(nx, ny, settings.z_range, settings.scene.cmap, (settings.substrate_arrays or {}).get("map"),
                      settings.relief)
    writers = [FramesAndMovie(out, picture, settings.title, settings.options.fps, every(settings.frame_every, end),
                              scale=settings.scale),
               MetricsCsv(out, every(settings.metrics_every, end), loading=settings.loading is not None),
               Snapshots(out, picture, settings.snapshots)]
    if settings.options.vtk:
        writers.append(VtkFrames(out, every(settings.frame_every, end), settings.params.substrate_spacing))
    if settings.loading is not None:  # first: the events of a step see the substrate of that step
        writers.insert(0, Loading(settings.loading, end))
    return writers


class Checkpoints:
    """checkpoint-<step>.npz every ``minutes`` of wall time, and every ``every_tau`` if given."""

    def __init__(self, out: Path, writers, stage1_steps: int, tau: float, minutes: float,
                 every_tau: float | None = None):
        self.out, self.writers, self.stage1_steps = out, writers, stage1_steps
        self.minutes, self.every_tau = minutes, every_tau
        self.last_wall, self.last_tau = time.perf_counter(), tau  # the run's start counts as one

    def due(self, sim) -> bool:
        return (time.perf_counter() - self.last_wall >= 60 * self.minutes
                or (self.every_tau is not None and sim.tau - self.last_tau >= self.every_tau))

    def write(self, sim, events_done_to: int | None = None) -> Path:
        """``events_done_to``: the last step whose events fired (default: this one; -1: none yet)."""
        for w in self.writers:  # every file the counters count is on disk (offload.Channel.sync)
            getattr(w, "sync", lambda: None)()
        counters = {w.name: w.count for w in self.writers}
        path = save_checkpoint(sim, self.out, {"counters": counters, "stage1_steps": self.stage1_steps,
                                               "events_done_to": sim.steps if events_done_to is None
                                               else events_done_to})
        self.last_wall, self.last_tau = time.perf_counter(), sim.tau
        return path
