"""taichi-film reproduce: the paper's statements of Secs. II and III, each measured, with a
verdict, and its figures (Figs. 2-10 and the eps = 0.06 case below Fig. 10) beside their
captions, in one report.

    taichi-film reproduce --quick                  # 120 x 120 delamination lattices, a coarse Fig. 2 grid; minutes
    taichi-film reproduce                          # the paper's 300 x 300 to its end times, Fig. 2's grid, L1 and L2
    taichi-film reproduce --only "Fig. 7" sec2.nu_c   # those statements alone (report in OUT/only/...)
    taichi-film reproduce --compare DIR_A DIR_B    # two reports side by side

Every statement is a run of the project's own protocols (the stripe's FIRE relaxation,
taichi_film.studies.stripe; the regime map's point, taichi_film.studies.regimes; the length
scales' series, scenes/length_scales.py), through the sweep (a local process pool, or Dask
with --scheduler; saved as they finish, so a rerun resumes).  The report goes to OUT:
report.md, report.html (one page, its images embedded), report.json, report.png (a
screenshot of the page in headless Chromium, where one is installed), the figures, and the
runs in sweep/.  A statement that does not hold makes the command exit 1, so the report is
an acceptance test; one the measurement cannot decide (an exponent whose interval holds 0)
is marked "undecided" and does not fail it.  --compare writes OUT/compare.md and exits 1
where a verdict differs.

The statements (the paper's words are in the report):

    sec2.eps1          eps1 ~ 0.0032 for 24 rows at k_b/(k_s l0^2) = 0.05        within 15 %
    sec2.eps1_formula  eps1 = 4 pi^2 k_b/(n^2 k_s l0^2) over n = 12, 24, 48 and k_b = 0.05, 0.1
    sec2.nu_c          the column's first instability symmetric below nu_c ~ 0.25, undulating above
    sec2.wedge         the symmetric pattern only in a narrow wedge above nu = 0.05; undulating at large eps
    sec2.deep_spacing  the deep valleys (nu <= 0) closer together as eps rises
    sec2.eps2          nu = 1/3: the column at eps/eps1 = 6.25, the undulated wrinkle at 7.5
    sec2.symmetric     nu = 0.075: the column at 4.0 turns symmetric (varicose) at 4.7
    sec2.wrinkle       nu = 0.075: the undulated wrinkle at 6.9 (Fig. 4e)
    sec2.deep          nu = 0: deep valleys at 4.37 (Fig. 5c)
    Fig. 6 .. below    the six delamination statements at the calibrated f_max (docs/reproduction.md)
    sec3.L1, sec3.L2   the stripes' width with L1, the sectors' size with L2 (full report only)
"""
import argparse
import os
import platform
import re
import sys
import time
from pathlib import Path

from taichi_film.runs import flags
from taichi_film.studies.catalogue import CAPTIONS, QUICK_NETWORK, STRIPE, WORDS

#: the grid of stripe points for nu_c, the wedge and Fig. 2: --quick's (nu, ratios), and the
#: full report's, phase_diagram.py's grid with the points around nu_c and eps2 added
QUICK_GRID = ((0.0, 0.075, 0.15, 0.22, 0.24, 0.3), (4.0, 4.7, 5.0, 5.3, 5.6, 6.0, 6.5, 7.5))
EXTRA_NU, EXTRA_RATIOS = (0.22, 0.24), (4.7, 5.3, 6.0, 6.5, 7.5)

STRIPE_TASK = "taichi_film.studies.stripe:classify_point"
SEC3_TASK = "taichi_film.studies.regimes:delamination_point"
SCALES_TASK = "taichi_film.studies.scales:scale_point"


def build_parser(prog: str | None = None):
    parser = argparse.ArgumentParser(prog=prog or "taichi-film reproduce", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    flags.add_out(parser, None, "renders/reproduce; --quick: renders/reproduce_quick; the report goes there")
    flags.add_quick(parser, "120 x 120 delamination lattices to the statements' shorter end times, a 6 x 8 "
                            "stripe grid, no L1/L2 series (default: 300 x 300 to the paper's end times)")
    parser.add_argument("--only", nargs="+", default=None, metavar="ID",
                        help="these statements alone (ids as in the report, e.g. \"Fig. 7\" sec2.nu_c); the report "
                             "goes to OUT/only/<ids>, the runs are OUT/sweep's")
    flags.add_sweep(parser)
    parser.add_argument("--compare", nargs=2, type=Path, default=None, metavar=("DIR_A", "DIR_B"),
                        help="put two reports side by side instead (writes OUT/compare.md)")
    flags.add_progress(parser)
    return parser


def statement_ids(quick: bool) -> list[str]:
    """Every statement's id, in the report's order."""
    from taichi_film.studies.catalogue import SEC3_STATEMENTS

    return (["sec2.eps1", "sec2.eps1_formula", "sec2.nu_c", "sec2.wedge", "sec2.deep_spacing", *STRIPE, *SEC3_STATEMENTS]
            + ([] if quick else ["sec3.L1", "sec3.L2"]))


def check(args, parser) -> None:
    from taichi_film.runs import checks
    from taichi_film.studies.regimes import check_sweep

    def fail(message):
        parser.exit(2, f"{parser.prog}: error: {message}\n")

    args.out = args.out or Path("renders/reproduce_quick" if args.quick else "renders/reproduce")
    for folder in (args.out, *args.out.parents):
        if folder.exists() and not folder.is_dir():
            fail(f"--out={str(args.out)!r} is out of range: {str(folder)!r} is a file, not a folder")
    known = statement_ids(args.quick)
    for i in args.only or ():
        if i not in known:
            fail(f"--only={i!r} is out of range: one of {', '.join(known)}"
                 + (" (sec3.L1 and sec3.L2 are in the full report only)" if i.startswith("sec3.L") else ""))
    try:
        checks.sweep(args)
        check_sweep(120 if args.quick else 300, args.workers)
    except ValueError as exc:
        fail(str(exc))


def stripe_grid(quick: bool) -> list[tuple[float, float]]:
    """The (nu, eps/eps1) grid of nu_c, the wedge and Fig. 2."""
    from taichi_film.presets.phase_diagram import NU, RATIOS

    nus, ratios = QUICK_GRID if quick else (sorted({*NU, *EXTRA_NU}), sorted({*RATIOS, *EXTRA_RATIOS}))
    return [(nu, r) for nu in nus for r in ratios]


def stripe_scenes():
    from taichi_film.presets.stripe import STRIPE_NU_0, STRIPE_NU_0075, STRIPE_NU_THIRD

    return (STRIPE_NU_THIRD, STRIPE_NU_0075, STRIPE_NU_0)


def delamination_scenes() -> dict:
    """Statement -> the scene whose snapshot times and colour scale its figure takes."""
    from taichi_film.presets.delamination import BRAIN_LIKE, BRANCHING, HALTED_BLISTER, POLYGONAL, TELEPHONE_CORD

    return {"Fig. 6": BRAIN_LIKE, "Fig. 7": HALTED_BLISTER, "Fig. 8": POLYGONAL, "Fig. 9": BRANCHING,
            "Fig. 10": TELEPHONE_CORD, "below": TELEPHONE_CORD}


def end_tau(name: str, quick: bool) -> float:
    """A statement's end time: the window scan's (--quick), else the paper's figure's."""
    from taichi_film.studies.catalogue import PAPER_CASES, SEC3_STATEMENTS

    short = SEC3_STATEMENTS[name].end_tau
    return short if quick or name not in PAPER_CASES else max(short, PAPER_CASES[name][3])


def stripe_points(quick: bool, eps1: float, only) -> list:
    """(label, task, point) of the stripe's runs: the grid's and Figs. 3-5's, each once."""
    wanted = set()
    if only is None or {"sec2.nu_c", "sec2.wedge", "sec2.deep_spacing"} & set(only):
        wanted |= set(stripe_grid(quick))
    if only is None:
        wanted |= {(s.nu, r) for s in stripe_scenes() for r in s.ratios}
    for key, pts in STRIPE.items():
        if only is None or key in only:
            wanted |= {(nu, r) for nu, r, _ in pts}
    return [(("stripe", nu, r), STRIPE_TASK, {"nu": nu, "ratio": r, "eps1": eps1, "keep_heights": True})
            for nu, r in sorted(wanted)]


def points(quick: bool, eps1: float, only=None) -> list:
    """(label, task, point) of every run the report (or ``only`` those statements) needs."""
    from taichi_film.model.params import CALIBRATED_F_MAX
    from taichi_film.studies.catalogue import SEC3_STATEMENTS

    out = stripe_points(quick, eps1, only)
    size = 120 if quick else 300
    for name, s in SEC3_STATEMENTS.items():
        if only is None or name in only:
            end = end_tau(name, quick)
            snaps = sorted({t for t in delamination_scenes()[name].snapshots if t < end} | {end})
            out.append((("sec3", name), SEC3_TASK, {"eps": s.eps, "k_h": s.k_h, "f_max": CALIBRATED_F_MAX,
                                                    "size": size, "end_tau": end, "snapshots": snaps}))
    if not quick and (only is None or {"sec3.L1", "sec3.L2"} & set(only)):
        from taichi_film.presets import length_scales

        series = argparse.Namespace(series=None, seeds=[1, 2, 3], size=None, end_tau=None)
        out += [(("scales", k), SCALES_TASK, p) for k, p in enumerate(length_scales.points(series))]
    return out


def grid_results(results: dict, quick: bool) -> list[dict] | None:
    """The results of the whole stripe grid (nu_c, the wedge, Fig. 2), or None if a point is missing."""
    grid = [results.get(("stripe", nu, r)) for nu, r in stripe_grid(quick)]
    return None if any(g is None for g in grid) else grid


def scale_results(results: dict) -> list[dict]:
    """The length-scale series' runs, their scalar entries (the fits' and the figure's rows)."""
    return [{k: v for k, v in r.items() if not isinstance(v, (list, dict))}
            for (kind, *_), r in results.items() if kind == "scales"]


def stripe_rows(eps1: float, results: dict, thresholds: dict | None = None, quick: bool = True) -> list[dict]:
    """The Sec. II rows: eps1 and its formula (from ``thresholds``, (rows, k_b) -> eps1; by
    default eps1 alone), nu_c and the wedge from the grid, and the stripe's classes."""
    from taichi_film.studies.paper import deep_spacing_row, eps1_rows, nu_c_boundary, nu_c_row, wedge_row
    from taichi_film.studies.catalogue import NU_C_PAPER

    rows = eps1_rows(thresholds or {(24, 0.05): eps1})
    if thresholds is None:
        rows = rows[:1]
    grid = grid_results(results, quick)
    if grid is not None:  # the whole grid, or not these rows
        boundary = nu_c_boundary(grid)
        rows += [nu_c_row(grid), wedge_row(grid, 0.5 * sum(boundary) if boundary else NU_C_PAPER),
                 deep_spacing_row([r for (kind, *_), r in results.items() if kind == "stripe"])]
    for key, pts in STRIPE.items():
        found = [(nu, ratio, want, results.get(("stripe", nu, ratio), {}).get("pattern", "not run"))
                 for nu, ratio, want in pts]
        rows.append({"id": key, "section": "II", "statement": WORDS[key],
                     "measured": "; ".join(f"nu = {nu:.3g}, eps/eps1 = {r:g}: {got}" for nu, r, _, got in found)
                                 + (eps2_bracket(grid or []) if key == "sec2.eps2" else ""),
                     "holds": all(got == want for *_, want, got in found),
                     "tolerance": "; ".join(f"{want} at {r:g}" for _, r, want, _ in found),
                     "command": f"python scenes/stripe_nu_{'third' if pts[0][0] > 0.3 else '0075' if pts[0][0] else '0'}.py"})
    return rows


def eps2_bracket(grid) -> str:
    """'; on the grid eps2/eps1 lies in (a, b]' at nu = 1/3: the last Euler column and the
    first undulating strain above it (empty where the grid has no such line)."""
    line = sorted((p for p in grid if abs(p["nu"] - 1 / 3) < 1e-9), key=lambda p: p["ratio"])
    first = next((k for k, p in enumerate(line) if p["pattern"] == "undulating"), None)
    if not first or line[first - 1]["pattern"] != "euler":
        return ""
    return f"; on the grid eps2/eps1 lies in ({line[first - 1]['ratio']:g}, {line[first]['ratio']:g}] at nu = 1/3"


def delamination_rows(results: dict, quick: bool) -> list[dict]:
    """The Sec. III rows: each statement's class at the calibrated f_max."""
    from taichi_film.studies.regimes import statement_holds
    from taichi_film.studies.catalogue import SEC3_STATEMENTS

    rows = []
    for name, s in SEC3_STATEMENTS.items():
        r = results.get(("sec3", name))
        got = "not run" if r is None else (f"{r['morphology']}, fraction {r['fraction']:.3f} at tau = {r['tau']:g} "
                                           f"({r['growth_ratio']:.2f}x the seed, {r['attached_islands']} attached "
                                           f"islands; stopped: {r['stopped']})")
        holds = r is not None and statement_holds(name, r)
        loose = quick and name in QUICK_NETWORK  # a 120^2 box holds too few polygons to tell them from branches
        if loose and r is not None:
            holds = holds or (r["morphology"] == "branching_network" and r["fraction"] >= QUICK_NETWORK[name])
        rows.append({"id": name, "section": "III", "statement": f"eps = {s.eps:g}, k_h = {s.k_h:g}: {s.words}",
                     "measured": got, "holds": holds,
                     "tolerance": f"class {s.wanted.replace('_', ' ')}"
                                  + (f", or (--quick) a branching network over {QUICK_NETWORK[name]:.0%} of the film"
                                     if loose else "") + f" ({120 if quick else 300}^2, to tau = {end_tau(name, quick):g})",
                     "command": f"taichi-film reproduce{' --quick' if quick else ''} --only \"{name}\""})
    return rows


def length_rows(results: dict) -> list[dict]:
    """sec3.L1 and sec3.L2 from the length-scale series' fits."""
    from taichi_film.presets.length_scales import fits
    from taichi_film.studies.paper import length_rows as rows_of

    rows = scale_results(results)
    return rows_of(fits(rows) if rows else [])


def _figure(name: str, path: Path, title: str | None = None) -> dict:
    return {"title": title or name, "path": path, "caption": CAPTIONS.get(name, "")}


def phase_figure(results: dict, quick: bool, eps1: float, out: Path) -> list[dict]:
    """Fig. 2 from the grid's points."""
    from taichi_film.presets.phase_diagram import plot

    grid = grid_results(results, quick)
    if grid is None:
        return []
    plot(grid, out / "fig2_phase_diagram.png", eps1)
    return [_figure("Fig. 2", out / "fig2_phase_diagram.png", "Fig. 2: the stripe's phase diagram")]


def stripe_figures(results: dict, out: Path) -> list[dict]:
    """Figs. 3-5: the stripe's heights at the paper's strains, stacked (a) to (e)."""
    import numpy as np

    from taichi_film.render import LatticeRaster, colourise
    from taichi_film.render.figures import stripe_figure

    figures = []
    for scene in stripe_scenes():
        found = [(r, results.get(("stripe", scene.nu, r))) for r in scene.ratios]
        if any(f is None or "_arrays" not in f for _, f in found):
            continue
        images, labels = [], []
        for k, (ratio, f) in enumerate(found):
            band = f["_arrays"]["heights"]
            raster = LatticeRaster(band.shape[1], band.shape[0], pixels_per_node=3)
            images.append(colourise(raster, band.ravel(), np.zeros(band.size, bool), (0.0, scene.z_max), "viridis",
                                    shade=0.3))
            labels.append(f"({chr(97 + k)}) $\\varepsilon/\\varepsilon_1$ = {ratio:g}: {f['pattern'].replace('_', ' ')}")
        path = out / f"{scene.figure.replace('. ', '')}_{scene.name}.png".lower()
        stripe_figure(images, labels, (0.0, scene.z_max), "viridis", path,
                      f"{scene.figure}: the detached stripe, 24 rows, $\\nu$ = {scene.nu:.3g}")
        figures.append(_figure(scene.figure, path, f"{scene.figure}: the stripe at nu = {scene.nu:.3g}"))
    return figures


def delamination_figures(results: dict, out: Path) -> list[dict]:
    """Figs. 6-10 and the case below: each statement's run at its snapshot times (a)-(d),
    the film white where attached, as the paper draws them."""
    from taichi_film.render import LatticeRaster, colourise
    from taichi_film.render.figures import panel_figure

    figures = []
    for name, scene in delamination_scenes().items():
        r = results.get(("sec3", name))
        arrays = (r or {}).get("_arrays", {})
        if "snap_heights" not in arrays:
            continue
        n = int(r["size"])
        raster = LatticeRaster(n, n, pixels_per_node=2)
        images = [colourise(raster, h, a, (0.0, scene.z_max), "viridis", shade=0.3)
                  for h, a in zip(arrays["snap_heights"], arrays["snap_attached"])]
        taus = r["snapshot_tau"]
        path = out / f"{name.replace('. ', '').replace(' ', '_').lower()}_panels.png"
        panel_figure(images, taus, (0.0, scene.z_max), "viridis", path,
                     f"{name}: eps = {r['eps']:g}, k_h = {r['k_h']:g}, {n} x {n}: {r['morphology'].replace('_', ' ')}")
        settled = (f" (it stopped at tau = {r['tau']:,.0f}, {r['stopped']}: the panels after that show that state)"
                   if r["stopped"] != "end_time" else "")
        figures.append(_figure(name, path, f"{name}: the run at its snapshot times{settled}"))
    return figures


def length_figure(results: dict, out: Path) -> list[dict]:
    from taichi_film.presets.length_scales import figure, fits

    rows = scale_results(results)
    if not rows:
        return []
    figure(rows, fits(rows), out / "length_scales.png")
    return [{"title": "L1 and L2: the stripes' width and the sectors' size", "path": out / "length_scales.png",
             "caption": "the typical size of these sectors is roughly determined by L2, whereas the typical width of "
                        "the delaminated stripes between sectors is order L1"}]


def shown(page: Path, rows: int, screenshot: Path) -> None:
    """Where a Chromium is at hand: the page opened in it, a screenshot (report.png), and
    a warning if an image did not load or a row is missing."""
    from taichi_film.studies.report import browser, open_in_browser

    if browser() is None:
        print("no Chromium here: report.html was not opened in a browser (Debian: apt-get install chromium)",
              file=sys.stderr)
        return
    try:
        seen = open_in_browser(page, screenshot=screenshot)
    except (RuntimeError, OSError, ValueError) as exc:
        print(f"warning: {exc}", file=sys.stderr)
        return
    if seen["images"] != seen["images_loaded"] or seen["rows"] != rows:
        print(f"warning: in Chromium report.html showed {seen['images_loaded']} of {seen['images']} images and "
              f"{seen['rows']} of {rows} rows", file=sys.stderr)


def run_points(args, labelled) -> tuple[dict, dict]:
    """Every point through the sweep, one task after another (the delamination runs first:
    they are the longest); returns (label -> result with its arrays, task -> (wall seconds,
    points run now, points, worker seconds of its finished points))."""
    from taichi_film.studies.sweep import load_arrays, point_key, run_sweep

    results, walls = {}, {}
    for task in (SEC3_TASK, STRIPE_TASK, SCALES_TASK):
        mine = [(label, p) for label, t, p in labelled if t == task]
        if not mine:
            continue
        sweep = args.out / "sweep" / task.split(":")[1]
        before = sum((sweep / "points" / f"{point_key(p)}.json").exists() for _, p in mine)
        start = time.perf_counter()
        done = run_sweep(task, [p for _, p in mine], sweep, workers=args.workers, scheduler=args.scheduler,
                         init={"precision": "f64" if task == STRIPE_TASK else "f32", "threads": 1},
                         progress=not args.no_progress, timeout=args.point_timeout)
        wall = time.perf_counter() - start
        for label, p in mine:
            key = point_key(p)
            if key in done:
                arrays = load_arrays(sweep, key)
                results[label] = {**done[key], **({"_arrays": arrays} if arrays else {})}
        worker = sum(done[point_key(p)].get("seconds", 0.0) for _, p in mine if point_key(p) in done)
        walls[task.split(":")[1]] = (wall, len(mine) - before, len(mine), worker)
    return results, walls


def thresholds() -> dict:
    """(rows, k_b) -> the lattice's eps1, for the formula's row."""
    from taichi_film.model.params import Params
    from taichi_film.studies.catalogue import FORMULA_K_B, FORMULA_ROWS
    from taichi_film.studies.stripe import euler_threshold

    return {(n, k_b): euler_threshold(Params(k_b=k_b), n) for n in FORMULA_ROWS for k_b in FORMULA_K_B}


def record(args, results: dict, walls: dict, start: float) -> dict:
    """The run's versions, parameters, wall times and machine, for the report."""
    import numpy
    import taichi

    import taichi_film
    from taichi_film.model.backend import available_cores
    from taichi_film.model.params import CALIBRATED_F_MAX

    cpu = platform.processor() or platform.machine()
    if os.path.exists("/proc/cpuinfo"):
        cpu = next((line.split(":", 1)[1].strip() for line in open("/proc/cpuinfo") if line.startswith("model name")),
                   cpu)
    return {"title": "Jagla, Phys. Rev. B 75, 085405 (2007): which statements hold" + (" (--quick)" if args.quick else ""),
            "taichi_film": taichi_film.__version__, "taichi": taichi.__version__, "numpy": numpy.__version__,
            "python": platform.python_version(), "machine": f"{cpu}, {available_cores()} cores, {platform.system()}",
            "command": "taichi-film reproduce" + (" --quick" if args.quick else "")
                       + (" --only " + " ".join(f'"{i}"' for i in args.only) if args.only else ""),
            "delamination runs": f"{120 if args.quick else 300}^2, f32, f_max = {CALIBRATED_F_MAX:.5f} (calibrated), "
                                 "end times in the tolerance column",
            "stripe runs": "24 rows x 200 sites, k_b = 0.05, FIRE to 1e-7, f64",
            **{f"{task}": f"{wall:.0f} s for the {ran} of {n} points run now ({n - ran} resumed from sweep/); "
                          f"{worker:.0f} s of worker time in all" for task, (wall, ran, n, worker) in walls.items()},
            "wall time": f"{time.perf_counter() - start:.0f} s"}


def report(args, results: dict, threshold: dict, out: Path) -> tuple[list, list]:
    """The rows and the figures (``threshold``: (rows, k_b) -> the lattice's eps1)."""
    eps1 = threshold[(24, 0.05)]
    rows = stripe_rows(eps1, results, threshold, args.quick)
    rows += delamination_rows(results, args.quick)
    if not args.quick:
        rows += length_rows(results)
    if args.only:
        rows = [r for r in rows if r["id"] in args.only]
        return rows, []
    figures = phase_figure(results, args.quick, eps1, out) + stripe_figures(results, out)
    figures += delamination_figures(results, out) + length_figure(results, out)
    return rows, figures


def compare_reports(args, parser) -> int:
    from taichi_film.studies.report import compare, load_report, write_comparison

    try:
        a, b = (load_report(d) for d in args.compare)
    except ValueError as exc:
        parser.exit(2, f"{parser.prog}: error: --compare: {exc}\n")
    rows = compare(a, b)
    path = write_comparison(args.out, rows, str(args.compare[0]), str(args.compare[1]))
    changed = [r["id"] for r in rows if r["differs"]]
    print(f"{len(changed)} of {len(rows)} verdicts differ{': ' + ', '.join(changed) if changed else ''}; wrote {path}")
    return 1 if changed else 0


def main(argv=None, prog: str | None = None):
    parser = build_parser(prog)
    args = parser.parse_args(argv)
    check(args, parser)
    if args.compare:
        return compare_reports(args, parser)
    from taichi_film.model import backend
    from taichi_film.studies.report import summary, write_report

    start = time.perf_counter()
    backend.init(precision="f64", threads=1)
    threshold = thresholds()  # the stripe's ratios refer to the lattice's eps1 of 24 rows
    labelled = points(args.quick, threshold[(24, 0.05)], args.only)
    results, walls = run_points(args, labelled)
    out = args.out / "only" / re.sub(r"[^A-Za-z0-9.]+", "_", "+".join(args.only)) if args.only else args.out
    out.mkdir(parents=True, exist_ok=True)
    rows, figures = report(args, results, threshold, out)
    page = write_report(out, rows, record(args, results, walls, start), figures)
    shown(page, len(rows), out / "report.png")
    print(summary(rows) + f"; wrote {page}", file=sys.stderr)
    from taichi_film.studies.sweep import failures, point_key

    failed = sum(len(failures(args.out / "sweep" / task.split(":")[1], [point_key(p) for _, t, p in labelled if t == task]))
                 for task in {t for _, t, _ in labelled})
    if failed:
        print(f"{failed} of {len(labelled)} points failed (their reports are in {args.out / 'sweep'}/*/failed/); "
              "rerun the same command to run them again", file=sys.stderr)
    return 1 if failed or any(r["holds"] is False for r in rows) else 0
