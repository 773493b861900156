"""Fig. 2 of Jagla, PRB 75, 085405 (2007): the nu - eps/eps1 phase diagram of the stripe.

Every point relaxes a detached stripe (24 rows, 200 sites, clamped sides, k_b = 0.05)
with FIRE from a perturbed Euler column and classifies it (flat, Euler column,
undulating, varicose, varicose with deep valleys).  Points run in parallel: on a
local process pool by default, or on a Dask cluster with --scheduler.  Each point is
saved when it finishes; a rerun skips finished points.

    python scenes/phase_diagram.py                          # 10 x 15 points, local pool
    python scenes/phase_diagram.py --scheduler tcp://host:8786
    python scenes/phase_diagram.py --nu -0.2 0 0.3 --ratios 2 5 10   # a custom grid

Writes renders/phase_diagram/: phase_diagram.png, phase_diagram.csv, points/.
"""
import argparse
import csv
import sys
import time
from pathlib import Path

from taichi_film.runs import flags


NU = (-0.2, -0.1, 0.0, 0.05, 0.075, 0.15, 0.2, 0.255, 0.3, 1 / 3)
RATIOS = (1.2, 2.0, 2.5, 3.0, 3.5, 4.0, 4.5, 5.0, 5.6, 6.25, 7.0, 8.0, 10.0, 15.0, 25.0)
def plot(rows, path, eps1):
    """Fig. 2 (render.plots.phase_diagram_figure) of the grid's points."""
    from taichi_film.render.plots import phase_diagram_figure
    from taichi_film.studies.stripe import PATTERNS

    phase_diagram_figure(rows, PATTERNS, path, eps1)


def build_parser(prog: str | None = None):
    parser = argparse.ArgumentParser(prog=prog or "python scenes/phase_diagram.py", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    flags.add_out(parser, Path("renders/phase_diagram"))
    parser.add_argument("--nu", type=float, nargs="+", default=list(NU), help="Poisson ratios")
    parser.add_argument("--ratios", type=float, nargs="+", default=list(RATIOS), help="values of eps/eps1")
    parser.add_argument("--rows", type=int, default=24)
    parser.add_argument("--length", type=int, default=200)
    parser.add_argument("--eps1", default="lattice", help="'lattice' (default), 'paper' or a number")
    flags.add_sweep(parser)
    parser.add_argument("--ftol", type=float, default=1e-7)
    return parser


def check(args, parser) -> None:
    """Every flag, before anything is made: exits 2 with one line naming the bad one."""
    from taichi_film.runs import checks
    from taichi_film.runs.stripe_scene import check_stripe_flags
    from taichi_film.studies.regimes import check_workers

    try:
        for nu in args.nu:
            if not -1 < nu < 1:
                raise checks.UsageError(f"--nu {nu!r} is out of range: -1 < nu < 1")
        for ratio in args.ratios:
            checks.positive("--ratios", ratio)
            checks.at_most("--ratios", ratio, 1000.0, "eps = ratio x eps1 stays below 1 up to there for 24 rows")
        check_stripe_flags(args)
        check_workers(args.workers, args.rows * args.length, f"--rows={args.rows} --length={args.length}",
                      "give fewer --rows or a shorter --length")
        checks.sweep(args)
        if args.out.exists() and not args.out.is_dir():
            raise checks.UsageError(f"--out={str(args.out)!r} is a file, not a folder")
        if any(p.exists() and not p.is_dir() for p in args.out.parents):
            raise checks.UsageError(f"--out={str(args.out)!r}: cannot create the output folder under a file")
    except ValueError as exc:
        parser.exit(2, f"{parser.prog}: error: {exc}\n")


def main(argv=None, prog: str | None = None):
    parser = build_parser(prog)
    args = parser.parse_args(argv)
    check(args, parser)

    import taichi_film as tf
    from taichi_film.studies.stripe import resolve_eps1
    from taichi_film.studies.sweep import run_sweep

    tf.init(precision="f64")
    eps1 = resolve_eps1(args.eps1, args.rows)
    points = [dict(nu=float(nu), ratio=float(r), eps1=eps1, rows=args.rows, length=args.length, ftol=args.ftol)
              for nu in args.nu for r in args.ratios]
    start = time.perf_counter()
    results = run_sweep("taichi_film.studies.stripe:classify_point", points, args.out, workers=args.workers,
                        scheduler=args.scheduler, timeout=args.point_timeout)
    rows = list(results.values())
    if not rows:
        sys.exit("no point finished")
    with open(args.out / "phase_diagram.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(sorted(rows, key=lambda r: (r["nu"], r["ratio"])))
    plot(rows, args.out / "phase_diagram.png", eps1)
    print(f"{len(rows)} of {len(points)} points in {time.perf_counter() - start:.0f} s; wrote {args.out}/")
    from taichi_film.studies.sweep import point_key

    flags.exit_if_points_failed(parser, args.out, [point_key(p) for p in points])

