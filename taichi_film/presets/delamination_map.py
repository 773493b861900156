"""The delamination regime map of Sec. III: which pattern grows from the seed, over
mismatch strain eps and substrate spring k_h (nu = 1/3, k_b = 0.05, f_max = 0.03).

Every point runs the scenes' protocol (rotated 24 x 8 seed, stage 1, stage 2 from
tau = 0) on a periodic lattice until its class is settled (almost complete, or no
node detached over the second half of the run) or to the paper's end time for its
k_h (2e5 for k_h >= 0.5, else 1e5), and classifies the final state with
taichi_film.analysis.morphology.classify_morphology.  Points run in parallel on a local
process pool (or a Dask cluster with --scheduler); each is saved when it finishes
and a rerun skips finished points, so an interrupted map resumes by running the
same command again.

    python scenes/delamination_map.py                    # eps 0.03..0.10 by 0.005, k_h 1, 0.1, 0.01
    python scenes/delamination_map.py --quick            # a coarse preview in under a minute
    python scenes/delamination_map.py --plot-only        # redraw from the finished points
    python scenes/delamination_map.py --sensitivity 0.065:0.01 0.085:1   # vary seed, f_max, stage 1, size

Besides a row per k_h at its end time, the map has a row for k_h = 0.01 at
tau = 1.8e4 (--also), the end time of Figs. 8 and 10: the soft-substrate networks
keep coarsening, and their class depends on when one looks.

Writes renders/delamination_map/: map.png, thumbnails.png, points.csv,
boundaries.csv, sweep/ (one JSON and one .npz per point), and with --sensitivity
sensitivity.csv.
"""
import argparse
import math
import sys
import time
from pathlib import Path

from taichi_film.runs import flags
from taichi_film.studies.sweep import write_rows as write_csv


K_H = (1.0, 0.1, 0.01)
#: The most eps of one row of the map (a point is minutes of a core)
MAX_GRID = 1000


def eps_grid(lo, hi, step):
    n = int(math.floor((hi - lo) / step + 1e-9))
    return [round(lo + k * step, 6) for k in range(n + 1)]


def sensitivity_variants(eps, k_h, size, f_max):
    """The variants run at one point: one choice changed at a time from the map's."""
    base = {"eps": eps, "k_h": k_h, "f_max": f_max, "size": size}
    return [
        ("map's choices", base),
        ("seed 14 x 5", {**base, "seed_length": 14.0, "seed_width": 5.0}),
        ("seed 36 x 12", {**base, "seed_length": 36.0, "seed_width": 12.0}),
        ("seed angle 0", {**base, "seed_angle": 0.0}),
        ("seed angle 0.6", {**base, "seed_angle": 0.6}),
        (f"f_max {0.8 * f_max:g}", {**base, "f_max": round(0.8 * f_max, 6)}),
        (f"f_max {1.2 * f_max:g}", {**base, "f_max": round(1.2 * f_max, 6)}),
        ("stage 1 tol 1e-4", {**base, "stage1_tolerance": 1e-4}),
        ("stage 1 tol 1e-6", {**base, "stage1_tolerance": 1e-6}),
        ("random seed 2", {**base, "random_seed": 2}),
        (f"lattice {int(size * 5 / 3) // 2 * 2}^2", {**base, "size": int(size * 5 / 3) // 2 * 2}),
    ]


def parse_point(text, parser, flag="--sensitivity", form="EPS:K_H, e.g. 0.065:0.01"):
    try:
        a, b = (float(v) for v in text.split(":"))
        if not (a > 0 and b > 0 and math.isfinite(a) and math.isfinite(b)):
            raise ValueError
    except ValueError:
        parser.exit(2, f"{parser.prog}: error: {flag} {text!r} must be {form} (two positive numbers)\n")
    return a, b


def build_parser(prog: str | None = None):
    parser = argparse.ArgumentParser(prog=prog or "python scenes/delamination_map.py", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    flags.add_out(parser, None, "renders/delamination_map; with --quick renders/delamination_map_quick")
    parser.add_argument("--size", type=int, default=120, help="nodes per side of every point (default 120)")
    parser.add_argument("--eps", type=float, nargs=3, default=(0.03, 0.10, 0.005), metavar=("MIN", "MAX", "STEP"),
                        help="the eps grid (default 0.03 0.10 0.005)")
    parser.add_argument("--k-h", type=float, nargs="+", default=list(K_H),
                        help="substrate springs (default 1 0.1 0.01)")
    parser.add_argument("--f-max", type=float, default=0.03, help="detachment force (default 0.03, the paper's)")
    parser.add_argument("--end-tau", type=float, default=None,
                        help="end time of every point (default: 2e5 for k_h >= 0.5, else 1e5)")
    parser.add_argument("--also", nargs="+", default=None, metavar="K_H:END_TAU",
                        help="extra rows of the map: the same eps grid at this k_h to this end time (default "
                             "0.01:18000, the end time of Figs. 8 and 10, beside the 1e5 of Fig. 9); 'none' for none")
    flags.add_quick(parser, "60 x 60, eps by 0.01, k_h 1 and 0.01, to tau = 4000")
    flags.add_sweep(parser)
    parser.add_argument("--plot-only", action="store_true", help="draw the map from the finished points only")
    parser.add_argument("--sensitivity", nargs="+", default=None, metavar="EPS:K_H",
                        help="instead of the map: at each point, vary the seed's size and angle, f_max, the "
                             "stage-1 tolerance, the random seed and the lattice size, one at a time")
    parser.add_argument("--seeds", type=int, nargs="+", default=None, metavar="N",
                        help="every point for several random seeds (the seed blister's height noise): one number "
                             "N is the seeds 1..N, several are those seeds; the map then draws each point's class "
                             "shares, and boundary_spread.csv says where each boundary lies seed by seed "
                             "(default: seed 1 alone)")
    parser.add_argument("--disorder-spread", type=float, default=None, metavar="S",
                        help="f_max per node from a lognormal random field of relative spread S (0 to 2; "
                             "taichi_film.studies.disorder), drawn from each point's random seed: with --seeds, "
                             "the map's spread over disordered interfaces (default: a uniform interface)")
    parser.add_argument("--disorder-length", type=float, default=None, metavar="XI",
                        help="--disorder-spread: the field's correlation length, l0 (default 5)")
    parser.add_argument("--thumbnail-step", type=float, default=0.01, help="eps between thumbnails (default 0.01)")
    flags.add_progress(parser)
    parser.add_argument("--full-lattice", action="store_true",
                        help="update every row of every point every step (default: skip the rows at rest, "
                             "as the delamination scenes do; the points are stored apart from the default's)")
    parser.add_argument("--adhesion", choices=("threshold", "cohesive"), default="threshold",
                        help="the paper's force threshold (default) or the cohesive law at a fixed Gamma/G0 "
                             "(docs/cohesive.md); the points are stored apart")
    parser.add_argument("--gamma-over-g0", type=float, nargs="+", default=None, metavar="G",
                        help="--adhesion cohesive: Gamma_I over plate theory's G0 = (1 + nu) B d eps^2 / 2 of each "
                             "point's eps (default 0.5); several give a line of the map each, on every k_h; "
                             "--f-max is then the law's peak opening force")
    parser.add_argument("--shear-ratio", type=float, nargs="+", default=None, metavar="R",
                        help="--adhesion cohesive: the shear strength over f_max (default 1), one for all k_h or "
                             "one per --k-h")
    parser.add_argument("--rule", choices=("bk", "hs"), default=None,
                        help="--adhesion cohesive: the mixed-mode rule (default bk, mode-independent)")
    parser.add_argument("--lam", type=float, default=None, help="--adhesion cohesive --rule hs: lambda in (0, 1]")
    return parser


def cohesive_points(args) -> dict:
    """The cohesive law's keys of the points, {(k_h, Gamma/G0): keys} (empty for the
    threshold); a shear ratio of 1, the law's default, is left out of the keys (a point
    is stored by its keys)."""
    if args.adhesion != "cohesive":
        return {}
    ratios = args.shear_ratio or [1.0]
    ratios = ratios * len(args.k_h) if len(ratios) == 1 else ratios
    points = {}
    for g in args.gamma_over_g0 or [0.5]:
        for k, ratio in zip(args.k_h, ratios):
            point = {"gamma_over_g0": g}
            if ratio != 1.0:
                point["shear_ratio"] = ratio
            if args.rule is not None:
                point["rule"] = args.rule
            if args.lam is not None:
                point["lam"] = args.lam
            points[(k, g)] = point
    return points


def check(args, parser):
    def fail(message):
        parser.exit(2, f"{parser.prog}: error: {message}\n")

    if args.quick:
        args.size, args.eps, args.k_h = 60, (0.03, 0.10, 0.01), [1.0, 0.01]
        args.end_tau = args.end_tau or 4000.0
    if args.out is None:
        args.out = Path("renders/delamination_map_quick" if args.quick else "renders/delamination_map")
    lo, hi, step = args.eps
    if not (0 < lo <= hi < 1):
        fail(f"--eps MIN MAX = {lo:g} {hi:g} is out of range: 0 < MIN <= MAX < 1")
    if not (step > 0 and math.isfinite(step)):
        fail(f"--eps STEP = {step:g} is out of range: a finite positive number")
    if hi > lo and step > (hi - lo) * (1 + 1e-9):
        fail(f"--eps STEP = {step:g} is out of range: at most MAX - MIN = {hi - lo:g} (a larger one gives MIN alone)")
    if (hi - lo) / step > MAX_GRID:
        fail(f"--eps STEP = {step:g} is out of range: {(hi - lo) / step:.3g} points from {lo:g} to {hi:g}; at most "
             f"{MAX_GRID} (STEP >= {(hi - lo) / MAX_GRID:.3g})")
    for k in args.k_h:
        if not (k > 0 and math.isfinite(k)):
            fail(f"--k-h {k:g} is out of range: a positive number")
    if not (args.f_max > 0 and math.isfinite(args.f_max)):
        fail(f"--f-max={args.f_max:g} is out of range: a positive number")
    if not (args.thumbnail_step > 0 and math.isfinite(args.thumbnail_step)):
        fail(f"--thumbnail-step={args.thumbnail_step:g} is out of range: a finite positive number")
    from taichi_film.runs import checks
    from taichi_film.studies.regimes import check_sweep
    try:
        for k in args.k_h:
            checks.k_h("--k-h", k)
        if args.end_tau is not None:
            checks.steps_of("--end-tau", args.end_tau, 0.3)
        checks.at_most("--thumbnail-step", args.thumbnail_step, 1.0, "eps < 1")
        checks.sweep(args)
        check_sweep(args.size, args.workers)
        for text in args.sensitivity or []:
            e, k = parse_point(text, parser)
            if not e < 1:
                raise checks.UsageError(f"--sensitivity {text!r}: EPS={e!r} is out of range: 0 < EPS < 1")
            checks.k_h(f"--sensitivity {text!r}: K_H", k)
        also = []
        for text in args.also or []:
            if text != "none":
                k, t = parse_point(text, parser, "--also", "K_H:END_TAU, e.g. 0.01:18000")
                checks.k_h(f"--also {text!r}: K_H", k)
                checks.steps_of(f"--also {text!r}: END_TAU", t, 0.3)
                also.append(k)
    except ValueError as exc:
        fail(str(exc))
    check_cohesive(args, fail, also)
    check_seeds(args, fail)
    check_disorder(args, fail)
    if args.out.exists() and not args.out.is_dir():
        fail(f"--out={str(args.out)!r} is a file, not a folder")


def check_disorder(args, fail) -> None:
    """--disorder-spread and --disorder-length: a Disorder's ranges, the length within half the box."""
    if args.disorder_spread is None:
        if args.disorder_length is not None:
            fail(f"--disorder-length={args.disorder_length!r} is --disorder-spread's: give --disorder-spread with it")
        return
    from taichi_film.studies.disorder import Disorder

    try:
        Disorder(spread=args.disorder_spread, length=5.0 if args.disorder_length is None else args.disorder_length)
    except ValueError as exc:
        fail(f"--disorder-{str(exc).split('=')[0]}: {exc}")
    if args.disorder_length is not None and args.disorder_length > 0.5 * args.size:
        fail(f"--disorder-length={args.disorder_length!r} is out of range: at most half the box ({0.5 * args.size:g})")


def check_seeds(args, fail) -> None:
    """--seeds: N or a list (args.seeds becomes the list), not with --sensitivity."""
    if args.seeds is None:
        return
    from taichi_film.runs.ensemble import seeds_of

    try:
        args.seeds = seeds_of(args.seeds)
    except ValueError as exc:
        fail(str(exc))
    if args.sensitivity:
        fail("--seeds and --sensitivity exclude each other (--sensitivity varies the random seed itself)")


def check_cohesive(args, fail, also=()) -> None:
    """The cohesive law's flags: only with --adhesion cohesive, and every point's law checked
    (CohesiveLaw and its no-snap check) before anything is written (``also``: the k_h of
    the --also rows)."""
    given = [(f, v) for f, v in (("--gamma-over-g0", args.gamma_over_g0), ("--shear-ratio", args.shear_ratio),
                                 ("--rule", args.rule), ("--lam", args.lam)) if v is not None]
    if args.adhesion != "cohesive":
        if given:
            value = given[0][1]
            fail(f"{given[0][0]}={' '.join(map(str, value)) if isinstance(value, list) else repr(value)} is the "
                 "cohesive law's: give --adhesion cohesive")
        return
    from taichi_film.model.laws.cohesive import CohesiveLaw
    from taichi_film.model.params import Params
    from taichi_film.model.plate import G0

    if args.shear_ratio is not None and len(args.shear_ratio) not in (1, len(args.k_h)):
        fail(f"--shear-ratio {' '.join(map(str, args.shear_ratio))}: give one, or one per --k-h "
             f"({len(args.k_h)})")
    for g in args.gamma_over_g0 or []:
        if not (math.isfinite(g) and 0 < g <= 100):
            fail(f"--gamma-over-g0={g!r} is out of range: 0 < Gamma/G0 <= 100")
    laws = cohesive_points(args)
    lines = [(k, law) for k in dict.fromkeys([*args.k_h, *also]) for law in laws_at(args, laws, k)]
    for k, c in lines:
        g = c["gamma_over_g0"]
        for e in eps_grid(*args.eps):
            try:
                params = Params(eps=e, k_h=k, f_max=args.f_max)
                law = CohesiveLaw(gamma=g * G0(params), shear_ratio=c.get("shear_ratio", 1.0),
                                  rule=c.get("rule", "bk"), lam=c.get("lam"))
                law.check(args.f_max, k)
            except ValueError as exc:
                fail(f"--adhesion cohesive at eps = {e:g}, k_h = {k:g}, Gamma/G0 = {g:g}: {exc}")


def run_sensitivity(args, parser):
    from taichi_film.studies.regimes import reclassify, scalar_rows
    from taichi_film.studies.sweep import load_arrays, point_key, run_sweep

    labelled = []
    for text in args.sensitivity:
        e, k = parse_point(text, parser)
        labelled += [(label, {**p, **({"end_tau": args.end_tau} if args.end_tau else {})})
                     for label, p in sensitivity_variants(e, k, args.size, args.f_max)]
    results = run_sweep("taichi_film.studies.regimes:delamination_point", [p for _, p in labelled], args.out / "sweep",
                        workers=args.workers, scheduler=args.scheduler, init={"precision": "f32", "threads": 1},
                        progress=not args.no_progress, timeout=args.point_timeout)
    rows = []
    for label, p in labelled:
        r = results.get(point_key(p))
        arrays = load_arrays(args.out / "sweep", point_key(p))
        if r is not None:
            r = reclassify(r, arrays["attached"]) if arrays else r
            rows.append({"variant": label, **scalar_rows([r])[0]})
    write_csv(args.out / "sensitivity.csv", rows)
    for r in rows:
        print(f"eps={r['eps']:g} k_h={r['k_h']:g} {r['variant']:>18}: {r['morphology']:<18} "
              f"fraction {r['fraction']:.3f}, islands {r['attached_islands']}, junctions {r['junctions']}, "
              f"tips {r['tips']}")
    flags.exit_if_points_failed(parser, args.out / "sweep", [point_key(p) for _, p in labelled])
    return rows


def laws_at(args, laws: dict, k_h: float) -> list[dict]:
    """The laws' keys of a line at ``k_h`` (an --also row): those of --k-h's same k_h, else
    the threshold's, or each Gamma/G0 with the default shear ratio."""
    same = [law for (k, _), law in laws.items() if k == k_h]
    if same:
        return same
    return [{}] if args.adhesion != "cohesive" else [{"gamma_over_g0": g} for g in args.gamma_over_g0 or [0.5]]


def map_points(args, parser) -> list[dict]:
    """The points of the map: each eps of the grid at each k_h, and the --also rows."""
    extra = {"end_tau": args.end_tau} if args.end_tau else {}
    if args.full_lattice:
        extra["rest_delta"] = None
    if args.disorder_spread:
        extra["disorder_spread"] = args.disorder_spread
        if args.disorder_length is not None:
            extra["disorder_length"] = args.disorder_length
    laws = cohesive_points(args) or {(k, None): {} for k in args.k_h}
    points = [{"eps": e, "k_h": k, "f_max": args.f_max, "size": args.size, **extra, **law}
              for (k, _), law in laws.items() for e in eps_grid(*args.eps)]
    also = ["0.01:18000"] if args.also is None and not (args.quick or args.end_tau) else (args.also or [])
    for text in also:
        if text != "none":
            k, t = parse_point(text, parser, "--also", "K_H:END_TAU, e.g. 0.01:18000")
            points += [{"eps": e, "k_h": k, "f_max": args.f_max, "size": args.size, **extra, **law, "end_tau": t}
                       for law in laws_at(args, laws, k) for e in eps_grid(*args.eps)]
    # a seed of its own for each point, seed 1 (the default) left out of the stored keys
    return [{**p, **({} if s == 1 else {"random_seed": s})} for s in (args.seeds or [1]) for p in points]


def map_results(args, points) -> dict:
    """The finished points (run now, or --plot-only: read back), classified again from
    their stored histories and masks by the current classifier."""
    from taichi_film.studies.regimes import reclassify
    from taichi_film.studies.sweep import load_arrays, load_results, point_key, run_sweep

    if args.plot_only:
        done = load_results(args.out / "sweep")
        results = {point_key(p): done[point_key(p)] for p in points if point_key(p) in done}
    else:
        results = run_sweep("taichi_film.studies.regimes:delamination_point", points, args.out / "sweep",
                            workers=args.workers, scheduler=args.scheduler, init={"precision": "f32", "threads": 1},
                            progress=not args.no_progress, timeout=args.point_timeout)
    return {key: reclassify(r, arrays["attached"]) if (arrays := load_arrays(args.out / "sweep", key)) else r
            for key, r in results.items()}


def thumbnails(args, points, results, rows) -> None:
    """thumbnails.png: the final state of every --thumbnail-step in eps (of the first seed)."""
    from taichi_film.render import LatticeRaster, colourise
    from taichi_film.render.regimes import thumbnail_figure
    from taichi_film.studies.regimes import thumbnail_data
    from taichi_film.studies.sweep import load_arrays, point_key

    raster = LatticeRaster(args.size, args.size, pixels_per_node=2)
    lo = args.eps[0]
    images = {}
    first = (args.seeds or [1])[0]  # with --seeds: the first seed's final states
    rows = [r for r in rows if r.get("random_seed", 1) == first]
    for p in points:
        if p.get("random_seed", 1) != first:
            continue
        k = round((p["eps"] - lo) / args.thumbnail_step, 6)
        key = point_key(p)
        arrays = load_arrays(args.out / "sweep", key) if abs(k - round(k)) < 1e-6 and key in results else {}
        if arrays:
            images[(p["eps"], p["k_h"], results[key]["end_tau"], p.get("gamma_over_g0"))] = colourise(
                raster, arrays["heights"], arrays["attached"], (0.0, 8.0), "viridis", shade=0.3)
    if images:
        thumbnail_figure(thumbnail_data(rows, images), args.out / "thumbnails.png",
                         f"Final states ({args.size} x {args.size}; white: attached; height 0-8 l0)")


def main(argv=None, prog: str | None = None):
    parser = build_parser(prog)
    args = parser.parse_args(argv)
    check(args, parser)

    from taichi_film.render.regimes import map_figure
    from taichi_film.studies.regimes import boundaries, boundary_spread, map_data, scalar_rows

    try:
        (args.out / "sweep").mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        parser.exit(2, f"{parser.prog}: error: cannot create the output folder {str(args.out)!r}: {exc.strerror}\n")
    start = time.perf_counter()
    if args.sensitivity:
        run_sensitivity(args, parser)
        return args.out
    points = map_points(args, parser)
    results = map_results(args, points)
    if not results:
        parser.exit(1, f"{parser.prog}: no point of this map has finished in {args.out}/sweep\n")
    rows = scalar_rows(results.values())
    write_csv(args.out / "points.csv", rows)
    found = boundaries(rows)
    if found:
        write_csv(args.out / "boundaries.csv", found)
    spread = boundary_spread(found, len(args.seeds)) if args.seeds and len(args.seeds) > 1 else []
    if spread:
        write_csv(args.out / "boundary_spread.csv", spread)
    gammas = sorted({c["gamma_over_g0"] for c in cohesive_points(args).values()})
    law = (f", cohesive Gamma = {', '.join(f'{g:g}' for g in gammas)} G0" + (f" ({args.rule})" if args.rule else "")
           if gammas else "")
    title = (f"Delamination regimes, {args.size} x {args.size}, f_max = {args.f_max:g}{law}, nu = 1/3, k_b = 0.05 "
             f"({len(rows)} of {len(points)} points); numbers: delaminated fraction")
    map_figure(map_data(rows), args.out / "map.png", title)
    thumbnails(args, points, results, rows)
    for b in spread or found:
        at = f", Gamma = {b['gamma_over_g0']:g} G0" if "gamma_over_g0" in b else ""
        where = (f"at eps = {b['eps_mean']:.4g} +- {b['eps_std']:.2g} ({b['eps_lo']:g} to {b['eps_hi']:g}) in "
                 f"{b['seeds']} of {b['of']} seeds{', sharp' if b['sharp'] else ''}" if spread else
                 f"between eps = {b['eps_below']:g} and {b['eps_above']:g}")
        print(f"k_h = {b['k_h']:g} (to tau {b['end_tau']:g}{at}): {b['below']} -> {b['above']} {where}")
    seconds = sum(r["seconds"] for r in rows)
    print(f"{len(rows)} of {len(points)} points ({seconds:.0f} s of worker time, {time.perf_counter() - start:.0f} s "
          f"here); wrote {args.out}/", file=sys.stderr)
    if not args.plot_only:
        from taichi_film.studies.sweep import point_key

        flags.exit_if_points_failed(parser, args.out / "sweep", [point_key(p) for p in points])
    return args.out
