"""The shared runner of the delamination scenes (Figs. 6-10): flags, outputs, progress.

A scene script only states its parameters (a :class:`DelaminationScene`) and calls
:func:`main`.  With no arguments a scene runs the paper's full case (300 x 300 on
the CPU) and writes to ``renders/<scene>/``::

    params.json       everything needed to repeat the run (parameters, seed, flags,
                      versions, command line)
    frames/           one PNG per frame (height map with colour bar and tau)
    movie.mp4         the frames as H.264 video
    metrics.csv       delaminated fraction, energy, clusters, islands, every interval
    metrics.png       the same, plotted
    panels.png        the four snapshots at the paper's times, laid out like its figure
    final_state.npz   positions, attached flags, heights, tau, parameters
"""
from __future__ import annotations

import argparse
import csv
import dataclasses
import json
import math
import shlex
import shutil
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import backend
from .analysis import state_metrics
from .lattice import PeriodicBox
from .params import Params
from .protocol import Seed, Stage1, relax_seed, run_schedule, seed_film, start_stage2

__all__ = ["DelaminationScene", "main", "build_parser"]

OUTPUTS = ("params.json", "frames", "movie.mp4", "metrics.csv", "metrics.png", "panels.png", "final_state.npz")


@dataclass(frozen=True)
class DelaminationScene:
    """What a delamination scene is: the paper's case and how to draw it."""

    name: str
    figure: str
    description: str
    params: Params
    snapshots: tuple            # the paper's snapshot times (tau)
    z_max: float                # top of the colour scale (l0)
    size: int = 300
    quick_size: int = 120
    quick_tau: float = 3000.0
    seed: Seed = field(default_factory=Seed)
    stage1: Stage1 = field(default_factory=Stage1)
    cmap: str = "viridis"

    @property
    def end_tau(self) -> float:
        return float(self.snapshots[-1])


def build_parser(scene: DelaminationScene) -> argparse.ArgumentParser:
    p = scene.params
    parser = argparse.ArgumentParser(
        prog=f"python scenes/{scene.name}.py",
        description=f"{scene.figure} of Jagla, PRB 75, 085405 (2007): {scene.description}\n\n"
                    f"Paper's parameters: eps = {p.eps:g}, k_h = {p.k_h:g}, k_b = {p.k_b:g}, "
                    f"f_max = {p.f_max:g}, nu = 1/3, {scene.size} x {scene.size} nodes, periodic; "
                    f"snapshots at tau = {', '.join(f'{t:g}' for t in scene.snapshots)}.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="Outputs in the output folder: " + ", ".join(OUTPUTS) + ".")
    parser.add_argument("--out", type=Path, default=None, help=f"output folder (default renders/{scene.name})")
    parser.add_argument("--size", type=int, default=None, help=f"nodes per side (even; default {scene.size})")
    parser.add_argument("--tau", type=float, default=None,
                        help=f"end time of stage 2 (default {scene.end_tau:g}); snapshots scale with it")
    parser.add_argument("--quick", action="store_true",
                        help=f"a preview: {scene.quick_size} x {scene.quick_size} nodes to tau = {scene.quick_tau:g} "
                             "(under a minute on two cores)")
    parser.add_argument("--eps", type=float, default=None, help=f"mismatch strain (default {p.eps:g})")
    parser.add_argument("--k-h", type=float, default=None, help=f"substrate spring k_h (default {p.k_h:g})")
    parser.add_argument("--f-max", type=float, default=None, help=f"detachment force (default {p.f_max:g})")
    parser.add_argument("--arch", default="cpu", choices=sorted(backend.ARCHS), help="Taichi backend (default cpu)")
    parser.add_argument("--precision", default="f32", choices=sorted(backend.PRECISIONS),
                        help="float precision (default f32)")
    parser.add_argument("--threads", type=int, default=None, help="CPU threads (default: all available)")
    parser.add_argument("--fps", type=float, default=12.0, help="movie frames per second (default 12)")
    parser.add_argument("--frame-every", type=float, default=None,
                        help="tau between frames (default: end time / 150)")
    parser.add_argument("--metrics-every", type=float, default=None,
                        help="tau between metrics rows (default: end time / 300)")
    parser.add_argument("--seed", type=int, default=1, help="random seed of the seed's perturbation (default 1)")
    parser.add_argument("--overwrite", action="store_true", help="replace an existing output folder")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    return parser


def _fail(parser, message):
    parser.exit(2, f"{parser.prog}: error: {message}\n")


def _settings(scene: DelaminationScene, args, parser):
    """Validate every flag before anything expensive starts."""
    size = args.size if args.size is not None else (scene.quick_size if args.quick else scene.size)
    end_tau = args.tau if args.tau is not None else (scene.quick_tau if args.quick else scene.end_tau)
    if not (isinstance(end_tau, float) and math.isfinite(end_tau) and end_tau > 0):
        _fail(parser, f"--tau={end_tau!r} is out of range: a positive number")
    changes = {k: v for k, v in (("eps", args.eps), ("k_h", args.k_h), ("f_max", args.f_max)) if v is not None}
    try:
        params = scene.params.replace(**changes)
        geometry = PeriodicBox(size, size)
        from .integrators import check_time_step
        check_time_step(params)
    except ValueError as exc:
        _fail(parser, str(exc))
    if max(scene.seed.length, scene.seed.width) > 0.5 * size:
        _fail(parser, f"--size={size} is too small for the seed ({scene.seed.length:g} x {scene.seed.width:g} l0): "
                      f"use at least {int(2 * max(scene.seed.length, scene.seed.width)) + 2}")
    frame_every = args.frame_every or end_tau / 150
    metrics_every = args.metrics_every or end_tau / 300
    for name, value in (("--frame-every", frame_every), ("--metrics-every", metrics_every), ("--fps", args.fps)):
        if not value > 0:
            _fail(parser, f"{name}={value!r} is out of range: a positive number")
    if args.threads is not None and args.threads < 1:
        _fail(parser, f"--threads={args.threads!r} is out of range: a positive integer")
    precision = args.precision
    scale = end_tau / scene.end_tau
    snapshots = tuple(t * scale for t in scene.snapshots)
    out = args.out if args.out is not None else Path("renders") / scene.name
    return params, geometry, end_tau, snapshots, frame_every, metrics_every, precision, out


def _prepare_output(out: Path, overwrite: bool, parser) -> None:
    if out.exists() and not out.is_dir():
        _fail(parser, f"--out={str(out)!r} is a file, not a folder")
    if out.exists() and any(out.iterdir()):
        if not overwrite:
            _fail(parser, f"the output folder {str(out)!r} exists and is not empty; "
                          "pass --overwrite to replace it or --out to choose another")
        for name in OUTPUTS:
            target = out / name
            if target.is_dir():
                shutil.rmtree(target)
            elif target.exists():
                target.unlink()
    try:
        (out / "frames").mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        _fail(parser, f"cannot create the output folder {str(out)!r}: {exc.strerror}")


def _progress(total: float, disable: bool):
    from tqdm import tqdm

    return tqdm(total=total, unit="tau", unit_scale=True, dynamic_ncols=True, disable=disable, mininterval=1.0,
                bar_format="{l_bar}{bar}| tau {n:,.0f}/{total:,.0f} [{elapsed}<{remaining}] {postfix}")


def main(scene: DelaminationScene, argv=None) -> Path:
    """Run a delamination scene from the command line; returns the output folder."""
    import imageio.v3 as iio

    from .render import LatticeRaster, MovieWriter, StillRenderer, colourise, metrics_figure, panel_figure
    from .render.figures import write_png
    from .simulation import Simulation

    parser = build_parser(scene)
    args = parser.parse_args(argv)
    params, geometry, end_tau, snapshots, frame_every, metrics_every, precision, out = _settings(scene, args, parser)
    _prepare_output(out, args.overwrite, parser)
    try:
        backend.init(arch=args.arch, precision=precision, threads=args.threads)
    except (RuntimeError, ValueError) as exc:
        _fail(parser, str(exc))

    import taichi

    from . import __version__
    record = {
        "scene": scene.name, "figure": scene.figure, "params": dataclasses.asdict(params),
        "paper_params": dataclasses.asdict(scene.params), "size": geometry.nx, "end_tau": end_tau,
        "snapshots": list(snapshots), "seed": dataclasses.asdict(scene.seed), "random_seed": args.seed,
        "stage1": dataclasses.asdict(scene.stage1), "arch": args.arch, "precision": precision,
        "frame_every": frame_every, "metrics_every": metrics_every, "fps": args.fps,
        "versions": {"taichi_film": __version__, "taichi": ".".join(map(str, taichi.__version__)),
                     "numpy": np.__version__, "python": sys.version.split()[0]},
        "command": " ".join(shlex.quote(a) for a in sys.argv),
    }
    (out / "params.json").write_text(json.dumps(record, indent=2, default=str))

    z_range = (0.0, scene.z_max)
    title = f"{scene.figure}: eps={params.eps:g}, k_h={params.k_h:g}"
    wall = time.perf_counter()
    with Simulation(params, geometry, precision=precision) as sim:
        rng = np.random.default_rng(args.seed)
        seed_film(sim, scene.seed, rng)
        stage1_steps, settled = relax_seed(sim, scene.stage1)
        if not settled:
            print(f"warning: stage 1 did not become stationary in {stage1_steps} steps", file=sys.stderr)
        start_stage2(sim, params.f_max)

        raster = LatticeRaster(sim.nx, sim.ny, pixels_per_node=2)
        still = StillRenderer(raster.shape, z_range, scene.cmap, title)
        panels, rows = [], []
        frame_index = [0]
        csv_file = open(out / "metrics.csv", "w", newline="")
        writer = None

        def picture(s):
            return colourise(raster, s.heights(), s.attached(), z_range, scene.cmap, shade=0.3)

        def frame(s):
            rgb = still.render(picture(s), s.tau)
            write_png(out / "frames" / f"frame_{frame_index[0]:05d}.png", rgb)
            movie.append(rgb)
            frame_index[0] += 1

        def metrics(s):
            nonlocal writer
            row = state_metrics(s.tau, s.energy(), s.detached(), s.heights(), s.nx, s.ny).as_row()
            rows.append(row)
            if writer is None:
                writer = csv.DictWriter(csv_file, fieldnames=list(row))
                writer.writeheader()
            writer.writerow(row)
            csv_file.flush()

        def snapshot(s):
            panels.append((picture(s), s.tau))

        bar = _progress(end_tau, args.no_progress)

        def progress(s):
            bar.set_postfix_str(f"delaminated {s.delaminated_fraction():.3f}", refresh=False)
            bar.update(min(s.tau, end_tau) - bar.n)

        n_frames = int(math.floor(end_tau / frame_every + 1e-9))
        n_rows = int(math.floor(end_tau / metrics_every + 1e-9))
        with MovieWriter(out / "movie.mp4", args.fps) as movie, csv_file:
            run_schedule(sim, end_tau, [
                ([k * frame_every for k in range(n_frames + 1)], frame),
                ([k * metrics_every for k in range(n_rows + 1)], metrics),
                (snapshots, snapshot),
            ], on_step=progress)
            bar.close()
        pos = sim.positions()
        np.savez_compressed(out / "final_state.npz", positions=pos, attached=sim.attached(),
                            detached=sim.detached(), heights=sim.heights(), tau=sim.tau,
                            nx=sim.nx, ny=sim.ny, params=json.dumps(dataclasses.asdict(params)))
        fraction = sim.delaminated_fraction()

    panel_figure([p[0] for p in panels], [p[1] for p in panels], z_range, scene.cmap, out / "panels.png", title)
    metrics_figure(rows, out / "metrics.png", title)
    elapsed = time.perf_counter() - wall
    print(f"{scene.figure}: delaminated fraction {fraction:.3f} at tau = {end_tau:g} "
          f"(stage 1: {stage1_steps} steps); {frame_index[0]} frames; {elapsed:.0f} s; wrote {out}/")
    return out
