"""The paper's length scales with error bars: the stripes' width against
L1 = sqrt(eps) k_b / f_max, and the sectors' size against L2 = l0 sqrt(k_s / k_h).

Four series of the regime map's protocol (taichi_film.studies.scales), each over several
random seeds, each point a run of its own (a local process pool, or Dask with --scheduler;
saved as it finishes, a rerun resumes):

    f_max   eps 0.08, k_b 0.05, k_h 0.01; f_max 0.042 .. 0.065      (L1 x 1.5)
    k_b     eps 0.08, f_max 0.052, k_h 0.01; k_b 0.025 .. 0.14       (L1 x 5.6; the seed's sides
            scaled as sqrt(k_b / 0.05), so that it buckles alike)
    eps     k_b 0.05, f_max 0.052, k_h 0.01; eps 0.07 .. 0.10        (L1 x 1.2)
    k_h     eps 0.09 (Fig. 8), k_b 0.05, f_max 0.052; k_h 0.0025 .. 0.04   (L2 x 4)

The stripes' width is the detached area over its centre lines' length; the sectors' size
the square root of the attached islands' median area.  The fits: the width against eps,
k_b and f_max at once (log-log least squares, each exponent with its 95 % interval, beside
the paper's 1/2, 1 and -1), the width against L1, and the sectors' size against L2 (the
paper's -1/2 in k_h).  End times 1.8e4 (those of Figs. 8 and 10).

    python scenes/length_scales.py                      # 150 x 150 (k_h series 200 x 200), 3 seeds
    python scenes/length_scales.py --quick              # a preview: 100 x 100, 1 seed, to tau = 4000
    python scenes/length_scales.py --series k_h --seeds 5
    python scenes/length_scales.py --plot-only

Writes renders/length_scales/: scales.csv (every run), means.csv (each point's mean and spread
over its seeds, which the fits use), fits.csv, length_scales.png, sweep/.
"""
import argparse
import math
import sys
import time
from pathlib import Path

from taichi_film.runs import flags
from taichi_film.studies.sweep import write_rows as write_csv

#: (name, the varied key, its values, the fixed keys, lattice size)
SERIES = {
    "f_max": ("f_max", (0.042, 0.047, 0.052, 0.058, 0.065), {"eps": 0.08, "k_b": 0.05, "k_h": 0.01}, 150),
    "k_b": ("k_b", (0.025, 0.035, 0.05, 0.07, 0.1, 0.14), {"eps": 0.08, "f_max": 0.052, "k_h": 0.01}, 150),
    "eps": ("eps", (0.07, 0.08, 0.09, 0.10), {"k_b": 0.05, "f_max": 0.052, "k_h": 0.01}, 150),
    "k_h": ("k_h", (0.0025, 0.005, 0.01, 0.02, 0.04), {"eps": 0.09, "k_b": 0.05, "f_max": 0.052}, 200),
}
END_TAU = 18000.0


def build_parser(prog: str | None = None):
    parser = argparse.ArgumentParser(prog=prog or "python scenes/length_scales.py", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    flags.add_out(parser, None, "renders/length_scales; --quick: renders/length_scales_quick")
    parser.add_argument("--series", nargs="+", choices=list(SERIES), default=None, metavar="S",
                        help="which series: " + ", ".join(SERIES) + " (default all)")
    parser.add_argument("--seeds", type=int, nargs="+", default=None, metavar="N",
                        help="random seeds: N is 1..N, several numbers those seeds (default 3)")
    parser.add_argument("--size", type=int, default=None,
                        help="nodes per side of every point (default 150, the k_h series 200)")
    parser.add_argument("--end-tau", type=float, default=None, help=f"end time of every point (default {END_TAU:g})")
    flags.add_quick(parser, "100 x 100, seed 1, to tau = 4000")
    flags.add_sweep(parser)
    parser.add_argument("--plot-only", action="store_true", help="fit and draw from the finished points only")
    flags.add_progress(parser)
    return parser


def check(args, parser) -> None:
    from taichi_film.runs import checks
    from taichi_film.runs.ensemble import seeds_of
    from taichi_film.studies.regimes import check_sweep

    def fail(message):
        parser.exit(2, f"{parser.prog}: error: {message}\n")

    if args.quick:
        args.size, args.end_tau, args.seeds = args.size or 100, args.end_tau or 4000.0, args.seeds or [1]
    args.out = args.out or Path("renders/length_scales_quick" if args.quick else "renders/length_scales")
    try:
        args.seeds = seeds_of(args.seeds or [3])
        if args.size is not None:
            checks.positive("--size", args.size)
            if args.size < 50:
                raise checks.UsageError(f"--size={args.size!r} is out of range: at least 50 (the seed is 24 x 8)")
        if args.end_tau is not None:
            checks.steps_of("--end-tau", args.end_tau, 0.3)
        checks.sweep(args)
        check_sweep(args.size or 200, args.workers)
    except ValueError as exc:
        fail(str(exc))
    for folder in (args.out, *args.out.parents):
        if folder.exists() and not folder.is_dir():
            fail(f"--out={str(args.out)!r} is out of range: {str(folder)!r} is a file, not a folder")


def points(args) -> list[dict]:
    """Every run: each value of each series for each seed (seed 1 left out of the keys)."""
    out = []
    for name in args.series or list(SERIES):
        key, values, fixed, size = SERIES[name]
        for seed in args.seeds:
            for v in values:
                p = {**fixed, key: v, "size": args.size or size, "end_tau": args.end_tau or END_TAU}
                if p["k_b"] != 0.05:
                    p["seed_scale"] = round(math.sqrt(p["k_b"] / 0.05), 6)
                if seed != 1:
                    p["random_seed"] = seed
                if p not in out:  # the base point is in several series: run once
                    out.append(p)
    return out


def series_of(row, size: int | None = None) -> list[str]:
    """The series a run belongs to (the base point belongs to several), on the series' own
    lattice (or ``size``, that of --size)."""
    return [name for name, (key, values, fixed, n) in SERIES.items()
            if all(row[k] == v for k, v in fixed.items()) and row[key] in values and row["size"] == (size or n)]


def stripes(row) -> bool:
    """Whether a run left stripes to measure: it grew (not no_growth: its 'stripe' is the
    seed) and did not come off almost whole."""
    return row["morphology"] != "no_growth" and row["fraction"] < 0.85


def seed_means(rows) -> list[dict]:
    """One row per parameter point: the mean over its seeds of the stripes' width, the
    sectors' size and the fraction, and their spread (``*_std``, ddof 1) and ``seeds``.  The
    fits use these, so that seeds that came out alike do not count as independent points."""
    import numpy as np

    groups: dict = {}
    for r in rows:
        groups.setdefault(tuple(r[k] for k in ("eps", "k_b", "f_max", "k_h", "size")), []).append(r)
    out = []
    for members in groups.values():
        m = dict(members[0])
        m["morphology"] = max({x["morphology"] for x in members}, key=[x["morphology"] for x in members].count)
        m["seeds"] = len(members)
        for k in ("stripe_width", "cell_size", "fraction"):
            v = np.array([x[k] for x in members], float)
            v = v[np.isfinite(v)]
            m[k] = float(v.mean()) if v.size else float("nan")
            m[f"{k}_std"] = float(v.std(ddof=1)) if v.size > 1 else float("nan")
        out.append(m)
    return out


def fits(rows, size: int | None = None) -> list[dict]:
    """fits.csv: the width against (eps, k_b, f_max) at once and against L1; the sectors'
    size against L2; each exponent with its 95 % interval and the paper's, fitted to the
    seeds' means of each parameter point (:func:`seed_means`)."""
    from taichi_film.studies.scales import PAPER_EXPONENTS, exponents, power_fit

    rows = seed_means(rows)
    l1 = [r for r in rows if set(series_of(r, size)) & {"f_max", "k_b", "eps"} and stripes(r)]
    l2 = [r for r in rows if "k_h" in series_of(r, size)]
    found = []
    if len(l1) >= 5:
        varied = [k for k in ("eps", "k_b", "f_max") if len({r[k] for r in l1}) > 1]  # the others are constants
        fit = exponents({k: [r[k] for r in l1] for k in varied}, [r["stripe_width"] for r in l1])
        for k in varied:
            found.append({"fit": "stripe width ~ " + " ".join(f"{v}^b" for v in varied), "variable": k, **fit[k],
                          "paper": PAPER_EXPONENTS[k], "n": fit["n"], "r2": fit["r2"]})
        found.append({"fit": "stripe width ~ L1^b", "variable": "L1",
                      **power_fit([r["L1"] for r in l1], [r["stripe_width"] for r in l1]), "paper": 1.0})
    if len(l2) >= 3:
        found.append({"fit": "sector size ~ L2^b", "variable": "L2",
                      **power_fit([r["L2"] for r in l2], [r["cell_size"] for r in l2]), "paper": 1.0})
        found.append({"fit": "stripe width ~ L2^b (the paper: order L1, not L2)", "variable": "L2",
                      **power_fit([r["L2"] for r in l2], [r["stripe_width"] for r in l2]), "paper": 0.0})
    return found


def figure(rows, found, path, size: int | None = None) -> None:
    """Two log-log panels (render.plots.length_scales_figure): the stripes' width against L1
    (a colour per series), the sectors' size against L2; each with its fit."""
    import numpy as np

    from taichi_film.render.plots import length_scales_figure

    panels = []
    for x, y, names, fit_name, xlabel, ylabel in (
            ("L1", "stripe_width", [s for s in SERIES if s != "k_h"], "stripe width ~ L1^b",
             r"$L_1 = \sqrt{\varepsilon}\,k_b / f_{max}$ ($l_0$)", "width of the delaminated stripes ($l_0$)"),
            ("L2", "cell_size", ["k_h"], "sector size ~ L2^b", r"$L_2 = l_0\sqrt{k_s/k_h}$ ($l_0$)",
             "sector size: sqrt(median island area) ($l_0$)")):
        series, shown = [], []
        for name in names:
            pts = [r for r in rows if name in series_of(r, size) and np.isfinite(r[y]) and (x == "L2" or stripes(r))]
            series.append((f"{name} varied", [r[x] for r in pts], [r[y] for r in pts]))
            shown += pts
        fit = next((f for f in found if f["fit"] == fit_name), None)
        xs = np.array(sorted(r[x] for r in shown))
        line = None if fit is None or not xs.size else (
            xs, fit["prefactor"] * xs ** fit["exponent"],
            f"fit: slope {fit['exponent']:.2f} [{fit['lo']:.2f}, {fit['hi']:.2f}]")
        panels.append((series, line, xlabel, ylabel))
    length_scales_figure(panels, path)


def main(argv=None, prog: str | None = None):
    parser = build_parser(prog)
    args = parser.parse_args(argv)
    check(args, parser)
    from taichi_film.studies.sweep import load_results, point_key, run_sweep

    (args.out / "sweep").mkdir(parents=True, exist_ok=True)
    todo = points(args)
    start = time.perf_counter()
    if args.plot_only:
        done = load_results(args.out / "sweep")
    else:
        done = run_sweep("taichi_film.studies.scales:scale_point", todo, args.out / "sweep", workers=args.workers,
                         scheduler=args.scheduler, init={"precision": "f32", "threads": 1},
                         progress=not args.no_progress, timeout=args.point_timeout)
    rows = [{k: v for k, v in done[point_key(p)].items() if not isinstance(v, (list, dict))}
            for p in todo if point_key(p) in done]
    if not rows:
        parser.exit(1, f"{parser.prog}: no point has finished in {args.out}/sweep\n")
    write_csv(args.out / "scales.csv", rows)
    found = fits(rows, args.size)
    write_csv(args.out / "means.csv", seed_means(rows))
    if found:
        write_csv(args.out / "fits.csv", found)
    figure(rows, found, args.out / "length_scales.png", args.size)
    for f in found:
        print(f"{f['fit']}: {f['variable']} exponent {f['exponent']:.3f} (95 % {f['lo']:.3f} .. {f['hi']:.3f}; "
              f"paper {f['paper']:g}), n = {f['n']}")
    print(f"{len(rows)} of {len(todo)} points ({sum(r['seconds'] for r in rows):.0f} s of worker time, "
          f"{time.perf_counter() - start:.0f} s here); wrote {args.out}/", file=sys.stderr)
    if not args.plot_only:
        flags.exit_if_points_failed(parser, args.out / "sweep", [point_key(p) for p in todo])
    return args.out
