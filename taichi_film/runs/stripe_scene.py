"""The shared runner of the stripe scenes (Figs. 3-5): a detached stripe relaxed at
several mismatch strains, classified, and drawn as a five-panel figure.

Writes to ``renders/<scene>/``: ``panels.png`` (one height map per strain, stacked as
in the paper), ``results.csv`` (strain, class and measures per panel), ``states.npz``
(the relaxed displacements) and ``params.json``.
"""
from __future__ import annotations

import argparse
import csv
import dataclasses
import json
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..model import backend
from ..studies.stripe import resolve_eps1, stripe_params  # re-exported (old path)
from . import checks
from . import flags
from .folder import check_target, prepare_output, versions
from .lock import RunLock

#: what a stripe run writes in its folder (recorded in params.json: what --overwrite removes)
STRIPE_FILES = ("params.json", "results.csv", "states.npz", "panels.png")

__all__ = ["StripeScene", "main", "stripe_params", "resolve_eps1"]


@dataclass(frozen=True)
class StripeScene:
    name: str
    figure: str
    nu: float
    ratios: tuple       # eps / eps1 of the panels
    z_max: float = 5.0


def build_parser(scene: StripeScene, prog: str | None = None) -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog=prog or f"python scenes/{scene.name}.py",
        description=f"{scene.figure} of Jagla, PRB 75, 085405 (2007): the relaxed stripe at nu = {scene.nu:g} "
                    f"for eps/eps1 = {', '.join(f'{r:g}' for r in scene.ratios)} (24 rows, 200 sites, "
                    "clamped sides, k_b = 0.05), relaxed with FIRE and classified.",
        epilog="Outputs: panels.png, results.csv, states.npz, params.json.")
    flags.add_out(parser, None, f"renders/{scene.name}")
    parser.add_argument("--rows", type=int, default=24, help="detached rows (default 24)")
    parser.add_argument("--length", type=int, default=200, help="sites along the stripe (default 200)")
    parser.add_argument("--eps1", default="lattice",
                        help="eps1 that the ratios refer to: 'lattice' (measured threshold of the discrete "
                             "stripe, default), 'paper' (4 pi^2 k_b/n^2) or a number")
    parser.add_argument("--path", choices=("independent", "ramp"), default="independent",
                        help="each strain from a perturbed column (default), or a quasi-static ramp "
                             "that starts each strain from the previous one's state")
    parser.add_argument("--seed", type=int, default=0, help="random seed of the perturbation (default 0)")
    parser.add_argument("--ftol", type=float, default=1e-7, help="FIRE force tolerance (default 1e-7)")
    flags.add_backend(parser, "f64", arch=False)
    flags.add_folder(parser, resume=False)
    return parser


def check_stripe_flags(args) -> None:
    """The flags a stripe run and the phase diagram share: the stripe's size (and that it
    fits in memory), --eps1, --ftol, --seed, --threads; UsageError naming the flag."""
    from ..model.lattice import Stripe
    from ..model.resources import SIMULATION_BYTES_PER_NODE, check_fits

    try:
        stripe = Stripe(length=args.length, rows=args.rows)
        check_fits(f"--rows={args.rows} --length={args.length}", stripe.nx * stripe.ny,
                   SIMULATION_BYTES_PER_NODE["f64"], hint="choose a smaller stripe")
    except (ValueError, OverflowError) as exc:
        raise checks.UsageError(str(exc)) from None
    checks.positive("--ftol", args.ftol)
    checks.at_most("--ftol", args.ftol, 1.0, "a force tolerance of the order of k_s l0 relaxes nothing")
    if args.eps1 not in ("lattice", "paper"):
        try:
            resolve_eps1(args.eps1, args.rows)
        except ValueError:
            raise checks.UsageError(f"--eps1={args.eps1!r} is out of range: 'lattice', 'paper' or a number in "
                                    "(0, 1)") from None
    if hasattr(args, "seed"):
        checks.seed("--seed", args.seed)
    if hasattr(args, "threads"):
        checks.threads("--threads", args.threads)


def main(scene: StripeScene, argv=None, prog: str | None = None) -> Path:
    """Relax the scene's stripe at each of its strains; returns the output folder.  The
    folder is locked for the run (one run per folder) and --overwrite removes only what
    a stripe run wrote (``STRIPE_FILES``)."""
    parser = build_parser(scene, prog)
    args = parser.parse_args(argv)
    lock = None
    try:
        check_stripe_flags(args)
        out = args.out if args.out is not None else Path("renders") / scene.name
        check_target(out, args.overwrite)
        lock = RunLock(out, "--overwrite" if args.overwrite else "this run").acquire()
        # nothing is removed or written before the lock is held
        prepare_output(out, args.overwrite, folders=())
    except ValueError as exc:  # UsageError included
        if lock is not None:
            lock.release()
        parser.exit(2, f"{parser.prog}: error: {exc}\n")
    with lock:
        return _run(scene, args, out)


def _run(scene: StripeScene, args, out: Path) -> Path:
    from ..render import LatticeRaster, colourise
    from ..render.figures import stripe_figure
    from ..studies.stripe import relax_stripe

    backend.init(precision=args.precision, threads=args.threads)
    eps1 = resolve_eps1(args.eps1, args.rows)
    record = {"scene": scene.name, "figure": scene.figure, "nu": scene.nu, "ratios": list(scene.ratios),
              "eps1": eps1, "eps1_choice": args.eps1, "rows": args.rows, "length": args.length,
              "path": args.path, "seed": args.seed, "ftol": args.ftol, "command": " ".join(sys.argv),
              "versions": versions(), "writes": list(STRIPE_FILES)}
    (out / "params.json").write_text(json.dumps(record, indent=2))

    rows, images, states, start = [], [], {}, None
    raster = None
    for k, ratio in enumerate(scene.ratios):
        t0 = time.perf_counter()
        params = stripe_params(scene.nu, ratio * eps1)
        u, band, measures, pattern, steps, fmax = relax_stripe(
            params, rows=args.rows, length=args.length, start=start, seed=args.seed + k, ftol=args.ftol,
            precision=args.precision)
        if args.path == "ramp":
            start = u
        ny = u.shape[0] // args.length
        raster = raster or LatticeRaster(args.length, ny, pixels_per_node=3)
        free = np.zeros((ny, args.length), bool)
        first = (ny - args.rows) // 2
        free[first:first + args.rows] = True
        images.append(colourise(raster, u[:, 2], ~free.ravel(), (0.0, scene.z_max), "viridis", shade=0.3))
        states[f"ratio_{ratio:g}"] = u
        row = {"ratio": ratio, "eps": params.eps, "pattern": pattern, **dataclasses.asdict(measures),
               "iterations": steps, "max_force": fmax, "seconds": round(time.perf_counter() - t0, 2)}
        rows.append(row)
        print(f"{scene.figure} eps/eps1 = {ratio:g}: {pattern} (amplitude {measures.amplitude:.2f}, "
              f"asymmetry {measures.asymmetry:.3f}, modulation {measures.modulation:.2f}, "
              f"{steps} FIRE iterations)", file=sys.stderr)
    with open(out / "results.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    np.savez_compressed(out / "states.npz", **states)
    labels = [f"({chr(97 + k)}) $\\varepsilon/\\varepsilon_1$ = {r['ratio']:g}: {r['pattern']}" for k, r in enumerate(rows)]
    stripe_figure(images, labels, (0.0, scene.z_max), "viridis", out / "panels.png",
                  f"{scene.figure}: stripe of {args.rows} rows, $\\nu$ = {scene.nu:g}")
    return out
