"""One delamination run from its first step to its summary line.

:func:`execute` joins the parts: a :class:`StopOnSignals` that only records SIGINT
or SIGTERM, the film's start (stage 1, or the checkpoint), the writers of
:mod:`taichi_film.runs.writers` on their schedule, a checkpoint when one is due or a
stop was asked for, and the end of a run (final state, movie).  :func:`finish` then
draws the figures and classifies the run.  Errors leave as exceptions
(:class:`Stopped`, ``OSError``, ``SimulationDiverged``, :class:`FiguresFailed`);
:func:`taichi_film.runs.scene.main` turns each into its message and exit code.
"""
from __future__ import annotations

import math
import signal
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..studies.protocol import relax_seed, run_schedule, seed_defects, seed_film, start_stage2
from .folder import write_final_state
from .settings import Settings
from .writers import Checkpoints, default_writers

__all__ = ["Stopped", "FiguresFailed", "StopOnSignals", "Outcome", "preflight", "execute", "finish",
           "default_writers"]

#: the most steps between two looks at the signals, the progress bar and the checkpoint clock
CHUNK = 2000


class Stopped(Exception):
    """SIGINT or SIGTERM arrived; ``in_stage1``: before stage 2's first checkpoint."""

    def __init__(self, signum: int, tau: float, in_stage1: bool = False):
        super().__init__(signum, tau, in_stage1)
        self.signum, self.tau, self.in_stage1 = signum, tau, in_stage1

    @property
    def exit_code(self) -> int:
        return 130 if self.signum == signal.SIGINT else 143


class FiguresFailed(OSError):
    """The run finished but panels.png or metrics.png could not be written."""


class StopOnSignals:
    """``with StopOnSignals() as stop``: SIGINT and SIGTERM only set ``stop.signum``;
    the run looks at it between batches of steps.  The old handlers come back on exit.
    Off the main thread (a run that is a sweep's point, in a Dask worker's thread) it
    installs nothing: Python takes signals on the main thread only, and the sweep's parent
    stops its workers."""

    SIGNALS = (signal.SIGINT, signal.SIGTERM)

    def __init__(self):
        self.signum, self._previous = None, {}

    def __enter__(self):
        import threading

        if threading.current_thread() is threading.main_thread():
            self._previous = {s: signal.signal(s, self._record) for s in self.SIGNALS}
        return self

    def _record(self, signum, frame):
        self.signum = signum

    def __exit__(self, *exc):
        for s, handler in self._previous.items():
            signal.signal(s, handler)

    @property
    def exit_code(self) -> int:
        return 130 if self.signum == signal.SIGINT else 143

    def check_stage1(self, sim) -> None:
        if self.signum is not None:
            raise Stopped(self.signum, sim.tau, in_stage1=True)


@dataclass
class Outcome:
    """What the summary line reports."""

    fraction: float
    stage1_steps: int
    frames: int
    rows: list
    wall: float
    pattern: tuple | None = None     # (share of the detached area on the weak pattern, the pattern's share)
    wrinkles: tuple | None = None    # on a compliant substrate: (their wavelength, the closed form's, rms height)


def _progress(total: float, disable: bool):
    from tqdm import tqdm

    return tqdm(total=total, unit="tau", unit_scale=True, dynamic_ncols=True, disable=disable, mininterval=1.0,
                bar_format="{l_bar}{bar}| tau {n:,.0f}/{total:,.0f} [{elapsed}<{remaining}] {postfix}")


def _stage1(sim, settings: Settings, stop: StopOnSignals) -> tuple[int, bool]:
    """Stage 1 with a progress bar: the steps so far and the height's last change against
    the tolerance that ends it (the number of steps is not known before)."""
    from tqdm import tqdm

    stage1 = settings.scene.stage1
    with tqdm(unit="step", unit_scale=True, dynamic_ncols=True, disable=not settings.options.progress, mininterval=1.0,
              desc="stage 1 (the seed relaxes at f_max = inf)") as bar:
        def progress(steps, change):
            bar.set_postfix_str(f"height change {change:.2g} l0 per {stage1.check_steps} steps, ends below "
                                f"{stage1.tolerance:g}", refresh=False)
            bar.update(steps - bar.n)

        return relax_seed(sim, stage1, between=lambda: stop.check_stage1(sim), progress=progress)


def start_film(sim, settings: Settings, checkpoint, stop: StopOnSignals) -> tuple[int, int, dict]:
    """Put the film where stage 2 goes on from: (stage-1 steps, the last step whose
    events are done, the writers' counters)."""
    if checkpoint is None:
        rng = np.random.default_rng(settings.options.seed)
        if settings.scene.detach_seed:
            seed_film(sim, settings.scene.seed, rng)
        if settings.defects:  # the disorder's defects: detached and lifted as the seed is
            seed_defects(sim, settings.defects, rng)
        patterned = settings.substrate_arrays or {}
        if "k_h" in patterned:
            sim.set_k_h(patterned["k_h"])  # on the attached nodes: the seed's stay at 0
        if "gamma" in patterned:
            sim.set_gamma(patterned["gamma"])  # the cohesive law's toughness per node
        steps, settled = _stage1(sim, settings, stop) if settings.scene.detach_seed else (0, True)  # no seed to relax
        if not settled:
            print(f"warning: stage 1 did not become stationary in {steps} steps", file=sys.stderr)
        if settings.compliance is not None:  # the roughness the wrinkles grow from, once the seed has relaxed
            u = sim.displacements()
            attached = sim.attached()
            u[attached, 2] += settings.roughness * rng.standard_normal(int(attached.sum()))
            sim.set_displacements(u)
        start_stage2(sim, settings.params.f_max)
        if "f_max" in patterned:
            sim.set_f_max(patterned["f_max"])
        return steps, -1, {}
    path, header, arrays = checkpoint
    sim.load_state_arrays(arrays)
    extra = header["extra"]
    print(f"resuming from {path.name} at tau = {sim.tau:g}", file=sys.stderr)
    # the events of the checkpoint's own step are done, except in the one written at
    # the start of stage 2, before any event fired
    return extra["stage1_steps"], extra.get("events_done_to", sim.steps), extra["counters"]


def _run_stage2(sim, settings: Settings, writers, checkpoints: Checkpoints, after: int, stop) -> None:
    bar = _progress(settings.end_tau, not settings.options.progress)
    bar.update(min(sim.tau, settings.end_tau))

    def between(s):
        bar.set_postfix_str(f"delaminated {s.delaminated_fraction():.3f}", refresh=False)
        bar.update(min(s.tau, settings.end_tau) - bar.n)
        if stop.signum is not None or checkpoints.due(s):
            checkpoints.write(s)
        if stop.signum is not None:
            raise Stopped(stop.signum, s.tau)

    try:
        run_schedule(sim, settings.end_tau, [(w.times, w) for w in writers], on_step=between, after_step=after)
    finally:
        bar.close()


def preflight(settings: Settings, make_writers=default_writers) -> None:
    """Build what writes the run's files and draw one blank frame, before the folder is
    touched: a renderer or movie writer that cannot work fails here (UsageError)."""
    import imageio_ffmpeg

    from .settings import UsageError

    try:
        imageio_ffmpeg.get_ffmpeg_exe()
    except RuntimeError as exc:
        raise UsageError(f"no ffmpeg for the movie ({exc}); reinstall imageio-ffmpeg") from None
    n = settings.geometry.nx
    frames = next((w for w in make_writers(settings, n, n) if w.name == "frames"), None)
    if frames is not None:
        blank = np.zeros(frames.picture.raster.shape + (3,), np.uint8)
        shape = frames.still.render(blank, 0.0).shape
        if shape[0] % 2 or shape[1] % 2:
            raise UsageError(f"frames of {shape[1]} x {shape[0]} pixels cannot be a movie (even sizes only)")


def execute(settings: Settings, checkpoint=None, make_writers=default_writers,
            stop: StopOnSignals | None = None) -> Outcome:
    """Run stage 1 (or load ``checkpoint``) and stage 2 with the writers; write the final
    state.  ``stop``: the signal guard of the caller (default: one for this call)."""
    import contextlib

    from ..model import backend
    from ..model.backend import available_cores, kernel_cache
    from ..model.simulation import Simulation
    from .offload import offload, use_worker

    wall = time.perf_counter()
    options = settings.options
    empty, folder = kernel_cache()
    if empty and checkpoint is None:
        print(f"compiling Taichi's kernels for the first time on this machine: about a minute before stage 1 "
              f"starts (later runs reuse them from {folder})", file=sys.stderr)
    guard = contextlib.nullcontext(stop) if stop is not None else StopOnSignals()
    with guard as stop, Simulation(settings.params, settings.geometry, precision=settings.precision,
                                   rest_delta=settings.rest["rest_delta"], cohesive=settings.cohesive,
                                   layout=settings.layout, substrate=settings.compliance) as sim:
        stage1_steps, after, counters = start_film(sim, settings, checkpoint, stop)
        writers = make_writers(settings, sim.nx, sim.ny)
        cores = available_cores()
        if make_writers is default_writers and use_worker(options.writers, sim.nx * sim.ny,
                                                          backend.ensure_initialized().threads or cores, cores):
            writers = offload(settings, writers, sim.nx, sim.ny)  # frames and rows beside the step
        try:
            for w in writers:
                w.open(counters)
            checkpoints = Checkpoints(settings.out, writers, stage1_steps, sim.tau, options.checkpoint_minutes,
                                      options.checkpoint_every)
            if checkpoint is None:
                checkpoints.write(sim, events_done_to=-1)  # nothing has fired yet
            _run_stage2(sim, settings, writers, checkpoints, after, stop)
        except BaseException:
            for w in writers:
                try:
                    w.close(finished=False)
                except Exception:  # noqa: BLE001 - the first error is the one to report
                    pass
            raise
        write_final_state(settings.out / "final_state.npz", sim, sim.params)  # eps: the substrate's at the end
        if options.vtk:
            from ..io import to_vtk

            to_vtk(settings.out / "final_state.npz")
        for w in writers:
            w.close(finished=True)  # the movie is movie.mp4 only once the final state is written
        rows = next((w.rows for w in writers if w.name == "rows"), [])
        frames = next((w.count for w in writers if w.name == "frames"), 0)
        return Outcome(sim.delaminated_fraction(), stage1_steps, frames, rows, wall,
                       on_pattern(settings, sim.detached()), wrinkles_of(settings, sim))


def wrinkles_of(settings: Settings, sim) -> tuple | None:
    """On a compliant substrate: the attached film's wrinkle wavelength (studies.wrinkles), the
    closed form's at the run's final eps, and the attached film's rms height."""
    if settings.compliance is None:
        return None
    from ..studies.wrinkles import closed_form_wavelength, dominant_wavelength

    attached = sim.attached()
    z = sim.heights()
    rms = float(np.sqrt(np.mean(z.ravel()[attached] ** 2))) if attached.any() else float("nan")
    return (dominant_wavelength(z, sim.params.substrate_spacing, attached),
            closed_form_wavelength(sim.params, settings.compliance), rms)


def on_pattern(settings: Settings, detached: np.ndarray) -> tuple | None:
    """With a substrate map of f_max: the share of the detached nodes where f_max is below
    the middle of its range (the weak pattern), and the pattern's share of the film."""
    arrays = settings.substrate_arrays or {}
    if settings.substrate is None or settings.substrate.f_max is None or "f_max" not in arrays \
            or not detached.any():
        return None
    lo, hi = settings.substrate.f_max
    weak = arrays["f_max"] < 0.5 * (lo + hi) if hi > lo else arrays["f_max"] > 0.5 * (lo + hi)
    return float(np.count_nonzero(detached & weak) / np.count_nonzero(detached)), float(weak.mean())


def draw_figures(out: Path, z_range, cmap, title, rows, scale=None) -> None:
    """panels.png from the snapshots and metrics.png from the rows (``scale``: in micrometres)."""
    import imageio.v2 as imageio

    from ..render import metrics_figure, panel_figure

    panel_files = sorted((out / ".snapshots").glob("panel_*.png"), key=lambda p: int(p.name.split("_")[1]))
    panel_figure([imageio.imread(p) for p in panel_files], [float(p.stem.split("_")[2]) for p in panel_files],
                 z_range, cmap, out / "panels.png", title, scale=scale)
    metrics_figure(rows, out / "metrics.png", title)


def finish(settings: Settings, outcome: Outcome) -> str:
    """Draw the figures and classify the run; returns the summary line."""
    from ..studies.regimes import classify_run

    out = settings.out
    try:
        draw_figures(out, settings.z_range, settings.scene.cmap, settings.title, outcome.rows, settings.scale)
    except OSError as exc:
        for name in ("panels.png", "metrics.png"):  # no half-written figure left looking complete
            (out / name).unlink(missing_ok=True)
        raise FiguresFailed(exc.errno, exc.strerror or str(exc)) from exc
    morphology, _ = classify_run(out)
    pattern = ("" if outcome.pattern is None else
               f"; {outcome.pattern[0]:.1%} of the detached area on the weak pattern ({outcome.pattern[1]:.1%} of the film)")
    return (f"{settings.scene.figure}: delaminated fraction {outcome.fraction:.3f} at tau = {settings.end_tau:g}, "
            f"class {morphology} (stage 1: {outcome.stage1_steps} steps){pattern}{_physical(settings)}"
            f"{_growth(settings, outcome.rows)}{_wrinkles(outcome)}; "
            f"{outcome.frames} frames; {time.perf_counter() - outcome.wall:.0f} s; wrote {out}/")


def _wrinkles(outcome: Outcome) -> str:
    if outcome.wrinkles is None:
        return ""
    lam, closed, rms = outcome.wrinkles
    if not np.isfinite(lam) or rms < 1e-2:
        return f"; no wrinkles (rms height of the attached film {rms:.2g} l0)"
    return (f"; wrinkles of wavelength {lam:.3g} l0 (closed form {closed:.3g}, {100 * (lam / closed - 1):+.1f} %), "
            f"rms height {rms:.3g} l0")


def start_mask(settings: Settings) -> np.ndarray:
    """The nodes the run detached before stage 1: the scene's seed and the disorder's defects."""
    from ..model.lattice import box_size, reference_positions

    n, spacing = settings.geometry.nx, settings.params.substrate_spacing
    anchors, box = reference_positions(n, n, spacing), box_size(n, n, spacing)
    mask = settings.scene.seed.mask(anchors, box) if settings.scene.detach_seed else np.zeros(n * n, bool)
    for d in settings.defects:
        mask |= d.mask(anchors, box)
    return mask


def growth_measures(settings: Settings, rows) -> dict:
    """Under a schedule, the strain and time of the first growth (5 % above the start:
    ``first_growth_eps``, ``first_growth_tau``, NaN if none); with defects, how many of the
    seeds grew to 3 times their size (``seeds_grown`` of ``seeds``) and their density
    per 1e4 l0^2 (``seed_density``).  {} for a run with neither."""
    from ..analysis.metrics import first_growth, grown_seeds

    out = {}
    if settings.loading is not None and rows:
        tau, eps = first_growth([r["tau"] for r in rows], [r["delaminated_fraction"] for r in rows],
                                [r["eps"] for r in rows])
        out.update(first_growth_tau=math.nan if tau is None else tau, first_growth_eps=math.nan if eps is None else eps)
    if settings.defects:
        with np.load(settings.out / "final_state.npz") as d:
            detached = d["detached"].astype(bool)
        n = settings.geometry.nx
        grew, of = grown_seeds(start_mask(settings), detached, n, n)
        area = n * n * math.sqrt(3.0) / 2.0 * settings.params.substrate_spacing ** 2
        out.update(seeds_grown=grew, seeds=of, seed_density=1e4 * grew / area)
    return out


def _growth(settings: Settings, rows) -> str:
    """:func:`growth_measures` in words, for the summary line."""
    m = growth_measures(settings, rows)
    parts = []
    if "first_growth_eps" in m:
        parts.append("no growth under the schedule" if math.isnan(m["first_growth_tau"]) else
                     f"first growth at eps = {m['first_growth_eps']:.4g} (tau = {m['first_growth_tau']:g})")
    if "seeds" in m:
        parts.append(f"{m['seeds_grown']} of {m['seeds']} seeds grew ({m['seed_density']:.3g} per 1e4 l0^2)")
    return "".join(f"; {p}" for p in parts)


def _physical(settings: Settings) -> str:
    """The law and the detached region's width and, for a single cord, period in
    micrometres (a run given a material), next to the material's measured ones."""
    if settings.material is None:
        return ""
    law = ("; threshold law (Gamma uncertain ~2.5x)" if settings.cohesive is None else
           f"; cohesive law at the measured Gamma_I = {settings.material.adhesion_energy:.4g} J/m^2")
    from ..analysis.metrics import state_metrics
    from .measure import in_micrometres, shape

    with np.load(settings.out / "final_state.npz") as d:
        detached, heights = d["detached"], d["heights"]
    nx, ny = settings.geometry.nx, settings.geometry.ny
    clusters = state_metrics(settings.end_tau, float("nan"), detached, heights, nx, ny).detached_clusters
    s, c = shape(detached, heights, nx, ny, clusters)
    return law + in_micrometres(settings.out, s.mean_width, c)
