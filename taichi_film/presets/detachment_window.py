"""The detachment window: over which factor c (f_max = c x 0.03) do the paper's six
statements of Sec. III hold at the paper's own eps and k_h?

The six statements (taichi_film.studies.catalogue.SEC3_STATEMENTS), each a point of the regime
map's protocol (rotated 24 x 8 seed, stage 1, stage 2 from tau = 0, the settle rule)
and the class it must come out as:

    Fig. 6   eps 0.09,  k_h 1     the film keeps delaminating (almost complete)
    Fig. 7   eps 0.085, k_h 1     a small blister grows, then stops
    Fig. 8   eps 0.09,  k_h 0.01  a polygonal network
    Fig. 9   eps 0.07,  k_h 0.01  a branching network (fewer branches)
    Fig. 10  eps 0.065, k_h 0.01  a single cord
    below    eps 0.06,  k_h 0.01  the seed does not grow

For each c and statement one run (a local process pool, or Dask with --scheduler; each
point saved as it finishes, a rerun resumes).  The window is the range of c over which
all six hold.  The points nearest c = sqrt(3) run first, so an interrupted scan has
the middle of the window.

    python scenes/detachment_window.py                       # c = 1.6 1.7 sqrt(3) 1.8 1.9, 120 x 120
    python scenes/detachment_window.py --c 1.7 1.75 --size 200
    python scenes/detachment_window.py --plot-only           # redraw from finished points

A candidate convention that scales more than f_max is run with --k-h-factor and
--tau-factor: e.g. film springs sqrt(3) softer than printed against the substrate's k_h
and f_max (in units of the film's k_s: f_max and k_h times sqrt(3), tau / sqrt(3)):

    python scenes/detachment_window.py --c 1.7320508075688772 --k-h-factor 1.7320508075688772 \
        --tau-factor 0.5773502691896258 --out renders/detachment_window_soft_film

Writes renders/detachment_window/: window.png, window.csv, sweep/ (and with --seeds
window_spread.csv, each seed's window, and window_edges.csv, the edges' spread).
"""
import argparse
import csv
import math
import sys
import time
from pathlib import Path

from taichi_film.runs import flags

C_GRID = (1.6, 1.7, math.sqrt(3.0), 1.8, 1.9)


def build_parser(prog: str | None = None):
    parser = argparse.ArgumentParser(prog=prog or "python scenes/detachment_window.py", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    flags.add_out(parser, Path("renders/detachment_window"))
    parser.add_argument("--size", type=int, default=120, help="nodes per side of every point (default 120)")
    parser.add_argument("--c", type=float, nargs="+", default=None, metavar="C",
                        help="factors c, f_max = c x 0.03 (default 1.6 1.7 sqrt(3) 1.8 1.9)")
    parser.add_argument("--cases", nargs="+", default=None, metavar="NAME",
                        help="only these statements (e.g. 'Fig. 7' 'below'); default all six")
    parser.add_argument("--k-h-factor", type=float, default=1.0,
                        help="multiply every statement's k_h by this (a candidate convention; default 1)")
    parser.add_argument("--tau-factor", type=float, default=1.0,
                        help="multiply every statement's end time by this (default 1)")
    flags.add_sweep(parser)
    parser.add_argument("--plot-only", action="store_true", help="draw from the finished points only")
    flags.add_progress(parser)
    parser.add_argument("--seeds", type=int, nargs="+", default=None, metavar="N",
                        help="every point for several random seeds (the seed blister's height noise): N is the "
                             "seeds 1..N, several numbers those seeds; the window is then found seed by seed and "
                             "window_spread.csv gives its edges' spread (default: seed 1 alone)")
    return parser


def check(args, parser) -> tuple[list, list]:
    """(factors c, statements) of the flags; exits 2 on a bad one, before anything runs."""
    from taichi_film.studies.catalogue import SEC3_STATEMENTS

    def fail(message):
        parser.exit(2, f"{parser.prog}: error: {message}\n")

    cs = sorted(set(args.c if args.c is not None else C_GRID))
    for c in cs:
        if not (c > 0 and math.isfinite(c)):
            fail(f"--c {c:g} is out of range: a positive number")
    cases = args.cases or list(SEC3_STATEMENTS)
    for name in cases:
        if name not in SEC3_STATEMENTS:
            fail(f"--cases {name!r} is not one of: " + ", ".join(repr(n) for n in SEC3_STATEMENTS))
    for name in ("k_h_factor", "tau_factor"):
        value = getattr(args, name)
        if not (value > 0 and math.isfinite(value)):
            fail(f"--{name.replace('_', '-')}={value:g} is out of range: a positive number")
    from taichi_film.runs import checks
    from taichi_film.studies.regimes import check_sweep
    try:
        for name in cases:
            s = SEC3_STATEMENTS[name]
            checks.k_h(f"--k-h-factor={args.k_h_factor!r}: k_h", s.k_h * args.k_h_factor)
            checks.steps_of(f"--tau-factor={args.tau_factor!r}: end tau", s.end_tau * args.tau_factor, 0.3)
        checks.sweep(args)
        check_sweep(args.size, args.workers)
        if args.seeds is not None:
            from taichi_film.runs.ensemble import seeds_of

            args.seeds = seeds_of(args.seeds)
    except ValueError as exc:
        fail(str(exc))
    try:
        (args.out / "sweep").mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        fail(f"cannot create the output folder {str(args.out)!r}: {exc.strerror}")
    return cs, cases


def f_max_of(c: float) -> float:
    from taichi_film.model.params import CALIBRATED_F_MAX, DETACHMENT_CALIBRATION, PAPER_F_MAX

    return CALIBRATED_F_MAX if c == DETACHMENT_CALIBRATION else round(c * PAPER_F_MAX, 8)


def window_points(args, cs, cases) -> list[tuple]:
    """(case, c, point) of every statement at every c, nearest to sqrt(3) first."""
    from taichi_film.model.params import DETACHMENT_CALIBRATION
    from taichi_film.studies.catalogue import SEC3_STATEMENTS

    labelled = []
    for seed in args.seeds or [1]:  # seed 1, the default, is left out of the stored keys
        for c in sorted(cs, key=lambda c: abs(c - DETACHMENT_CALIBRATION)):
            for name in cases:
                s = SEC3_STATEMENTS[name]
                labelled.append((name, c, {"eps": s.eps, "k_h": round(s.k_h * args.k_h_factor, 10),
                                           "f_max": f_max_of(c), "size": args.size,
                                           "end_tau": round(s.end_tau * args.tau_factor, 6),
                                           **({} if seed == 1 else {"random_seed": seed})}))
    return labelled


def window_rows(args, labelled, done) -> list[dict]:
    """A row per finished point: its class by the current classifier, and whether its statement holds."""
    from taichi_film.studies.regimes import reclassify, statement_holds
    from taichi_film.studies.catalogue import SEC3_STATEMENTS
    from taichi_film.studies.sweep import load_arrays, point_key

    rows = []
    for name, c, p in labelled:
        key = point_key(p)
        if key not in done:
            continue
        arrays = load_arrays(args.out / "sweep", key)
        r = reclassify(done[key], arrays["attached"]) if arrays else done[key]
        rows.append({"case": name, "c": c, "random_seed": p.get("random_seed", 1), "f_max": p["f_max"],
                     "eps": p["eps"], "k_h": p["k_h"],
                     "size": args.size, "end_tau": p["end_tau"], "wanted": SEC3_STATEMENTS[name].wanted,
                     "morphology": r["morphology"], "holds": statement_holds(name, r),
                     "fraction": r["fraction"], "growth_ratio": r["growth_ratio"], "tau": r["tau"],
                     "stopped": r["stopped"], "junctions": r.get("junctions"), "tips": r.get("tips"),
                     "attached_islands": r.get("attached_islands"), "seconds": r["seconds"]})
    return rows


def write_spread(out, windows: dict) -> list[dict]:
    """window_spread.csv: each seed's window (lo, hi); window_edges.csv: each edge's mean,
    std, lowest and highest over the seeds that have a window."""
    import numpy as np

    from taichi_film.studies.sweep import write_rows

    write_rows(out / "window_spread.csv", [{"random_seed": s, "lo": w[0] if w else None, "hi": w[1] if w else None}
                                           for s, w in windows.items()])
    found = [w for w in windows.values() if w]
    edges = []
    for name, k in (("lo", 0), ("hi", 1)):
        e = np.array([w[k] for w in found])
        edges.append({"edge": name, "seeds": len(found), "of": len(windows),
                      "mean": float(e.mean()) if e.size else None, "std": float(e.std(ddof=1)) if e.size > 1 else None,
                      "min": float(e.min()) if e.size else None, "max": float(e.max()) if e.size else None})
    write_rows(out / "window_edges.csv", edges)
    return edges


def report(rows, cases, window) -> None:
    from taichi_film.model.params import DETACHMENT_CALIBRATION

    for r in rows:
        print(f"{r['case']:>8} c={r['c']:.4f}: {r['morphology']:<18} {'holds' if r['holds'] else 'fails':<5} "
              f"fraction {r['fraction']:.4f} ({r['growth_ratio']:.2f}x seed) at tau {r['tau']:g} [{r['stopped']}]")
    if window:
        print(f"all {len(cases)} statements hold for c = {window[0]:.4g} .. {window[1]:.4g} "
              f"(grid points; sqrt(3) = {DETACHMENT_CALIBRATION:.4f})")
    else:
        print("no grid point of c where all statements hold")


def main(argv=None, prog: str | None = None):
    parser = build_parser(prog)
    args = parser.parse_args(argv)
    cs, cases = check(args, parser)

    from taichi_film.render.regimes import window_figure
    from taichi_film.studies.regimes import window_data, window_of
    from taichi_film.studies.sweep import load_results, run_sweep

    labelled = window_points(args, cs, cases)
    start = time.perf_counter()
    sweep = args.out / "sweep"
    if args.plot_only:
        done = load_results(sweep)
    else:
        done = run_sweep("taichi_film.studies.regimes:delamination_point", [p for _, _, p in labelled], sweep,
                         workers=args.workers, scheduler=args.scheduler, init={"precision": "f32", "threads": 1},
                         progress=not args.no_progress, timeout=args.point_timeout)
    rows = window_rows(args, labelled, done)
    if not rows:
        parser.exit(1, f"{parser.prog}: no point has finished in {sweep}\n")
    rows.sort(key=lambda r: (cases.index(r["case"]), r["c"]))
    with open(args.out / "window.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    seeds = args.seeds or [1]
    windows = {s: window_of([r for r in rows if r["random_seed"] == s], cases, cs) for s in seeds}
    window = windows[seeds[0]] if len(seeds) == 1 else window_of(
        [{**r, "holds": all(q["holds"] for q in rows if (q["case"], q["c"]) == (r["case"], r["c"]))}
         for r in rows], cases, cs)  # several seeds: where the statements hold for every one
    if len(seeds) > 1:
        write_spread(args.out, windows)
    window_figure(window_data(rows, cases, window), args.out / "window.png",
                  f"The paper's Sec. III statements against f_max = c x 0.03 ({args.size} x {args.size}"
                  + (f"; k_h x {args.k_h_factor:.4g}, end tau x {args.tau_factor:.4g}"
                     if (args.k_h_factor, args.tau_factor) != (1.0, 1.0) else "") + ")")
    report([r for r in rows if r["random_seed"] == seeds[0]], cases, window)
    if len(seeds) > 1:
        for s, w in windows.items():
            print(f"seed {s}: " + (f"window c = {w[0]:.4g} .. {w[1]:.4g}" if w else "no window"))
        print("the window where every seed holds: " + (f"c = {window[0]:.4g} .. {window[1]:.4g}" if window else
                                                        "none"))
    print(f"{len(rows)} of {len(labelled)} points ({sum(r['seconds'] for r in rows):.0f} s of worker time, "
          f"{time.perf_counter() - start:.0f} s here); wrote {args.out}/", file=sys.stderr)
    if not args.plot_only:
        from taichi_film.studies.sweep import point_key

        flags.exit_if_points_failed(parser, sweep, [point_key(p) for _, _, p in labelled])
    return rows
