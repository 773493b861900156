"""taichi-film reproduce: the paper's statements of Secs. II and III, each measured, with a
verdict, in one report (a first version: the stripe's threshold and patterns, and the six
delamination statements).

    taichi-film reproduce --quick                  # 120 x 120 delamination lattices; a few minutes on two cores
    taichi-film reproduce                          # the paper's 300 x 300
    taichi-film reproduce --compare DIR_A DIR_B    # two reports side by side

Every statement is a run of the project's own protocols (the stripe's FIRE relaxation,
taichi_film.studies.stripe; the regime map's point, taichi_film.studies.regimes), through the
sweep (a local process pool, or Dask with --scheduler; saved as they finish, so a rerun
resumes).  The report goes to OUT: report.md, report.html (one page, its images embedded),
report.json, report.png (a screenshot of the page in headless Chromium, where one is
installed), and the runs in sweep/.  A statement that does not hold makes the command exit
1, so the report is an acceptance test.  --compare writes OUT/compare.md and exits 1 where
a verdict differs.

The statements (the paper's words in the report):

    sec2.eps1        eps1 ~ 0.0032 for 24 rows at k_b/(k_s l0^2) = 0.05        within 15 %
    sec2.eps2        nu = 1/3: the column at eps/eps1 = 6.25, the undulated wrinkle at 7.5 (eps2/eps1 ~ 6.5)
    sec2.symmetric   nu = 0.075 < nu_c: the column at 4.0 turns symmetric (varicose) at 4.7
    sec2.wrinkle     nu = 0.075: at large eps the undulated wrinkle (6.9, Fig. 4e)
    sec2.deep        nu = 0: deep valleys at 4.37 (Fig. 5c)
    Fig. 6 .. below  the six delamination statements at the calibrated f_max (docs/reproduction.md)

Not yet: nu_c and the phase diagram's wedge as numbers (the stripe study measures them:
docs/stripe.md), the L1 and L2 statements (scenes/length_scales.py).
"""
import argparse
import platform
import sys
import time
from pathlib import Path

from taichi_film.runs import out_folder

#: the stripe's points: (id, nu, eps/eps1) -> the classes the statement wants
STRIPE = {
    "sec2.eps2": ((1 / 3, 6.25, "euler"), (1 / 3, 7.5, "undulating")),
    "sec2.symmetric": ((0.075, 4.0, "euler"), (0.075, 4.7, "varicose")),
    "sec2.wrinkle": ((0.075, 6.9, "undulating"),),
    "sec2.deep": ((0.0, 4.37, "varicose_deep"),),
}
WORDS = {
    "sec2.eps1": "the value of the critical strain eps1 is in this case eps1 ~ 0.0032 (24 rows, k_b/(k_s l0^2) = 0.05)",
    "sec2.eps2": "the instability of the Euler column corresponds to a non-symmetric pattern for nu > nu_c ~ 0.25 "
                 "(nu = 1/3; eps2/eps1 ~ 6.5)",
    "sec2.symmetric": "... whereas it corresponds to a symmetric one for nu < nu_c (nu = 0.075)",
    "sec2.wrinkle": "for sufficiently large values of eps the undulated wrinkle pattern is observed always to be the "
                    "stable one (Fig. 4e)",
    "sec2.deep": "deep valleys interrupting the normal sequence of small hills and shallow valleys (Fig. 5c, nu = 0)",
}
#: --quick's tolerance for Fig. 8: on 120 x 120 the network closes one or two attached islands,
#: and the classifier's polygonal/branching boundary moves with the seed there (docs/ensembles.md:
#: 4 of 5 seeds polygonal at eps = 0.09), so a branching network over this share of the film holds
QUICK_NETWORK = {"Fig. 8": 0.5}
EPS1_PAPER = 0.0032
EPS1_TOLERANCE = 0.15


def build_parser(prog: str | None = None):
    parser = argparse.ArgumentParser(prog=prog or "taichi-film reproduce", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", type=out_folder, default=None,
                        help="the report's folder (default renders/reproduce; --quick: renders/reproduce_quick)")
    parser.add_argument("--quick", action="store_true", help="120 x 120 delamination lattices (default 300 x 300)")
    parser.add_argument("--workers", type=int, default=None, help="local processes (default: all cores)")
    parser.add_argument("--scheduler", default=None, help="Dask scheduler address, e.g. tcp://host:8786")
    parser.add_argument("--compare", nargs=2, type=Path, default=None, metavar=("DIR_A", "DIR_B"),
                        help="put two reports side by side instead (writes OUT/compare.md)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    return parser


def check(args, parser) -> None:
    from taichi_film.runs import checks
    from taichi_film.studies.regimes import check_sweep

    def fail(message):
        parser.exit(2, f"{parser.prog}: error: {message}\n")

    args.out = args.out or Path("renders/reproduce_quick" if args.quick else "renders/reproduce")
    for folder in (args.out, *args.out.parents):
        if folder.exists() and not folder.is_dir():
            fail(f"--out={str(args.out)!r} is out of range: {str(folder)!r} is a file, not a folder")
    try:
        checks.scheduler("--scheduler", args.scheduler)
        check_sweep(120 if args.quick else 300, args.workers)
    except ValueError as exc:
        fail(str(exc))


def points(quick: bool, eps1: float):
    """(label, task, point) of every run: the stripe's points (their ratios to ``eps1``, the
    lattice's measured threshold, as docs/stripe.md's) and the six statements'."""
    from taichi_film.model.params import CALIBRATED_F_MAX
    from taichi_film.studies.regimes import SEC3_STATEMENTS

    out = [(("stripe", nu, ratio), "taichi_film.studies.stripe:classify_point",
            {"nu": nu, "ratio": ratio, "eps1": eps1}) for pts in STRIPE.values() for nu, ratio, _ in pts]
    size = 120 if quick else 300
    out += [(("sec3", name), "taichi_film.studies.regimes:delamination_point",
             {"eps": s.eps, "k_h": s.k_h, "f_max": CALIBRATED_F_MAX, "size": size, "end_tau": s.end_tau})
            for name, s in SEC3_STATEMENTS.items()]
    return out


def stripe_rows(eps1: float, results: dict) -> list[dict]:
    """The Sec. II rows from the measured eps1 and the stripe's classes."""
    rel = eps1 / EPS1_PAPER - 1.0
    rows = [{"id": "sec2.eps1", "section": "II", "statement": WORDS["sec2.eps1"],
             "measured": f"eps1 = {eps1:.5g} (the discrete stripe's linear threshold; {rel:+.1%})",
             "holds": abs(rel) <= EPS1_TOLERANCE, "tolerance": f"within {EPS1_TOLERANCE:.0%} of 0.0032",
             "command": "python -c \"from taichi_film.studies.stripe import euler_threshold; "
                        "from taichi_film import Params; print(euler_threshold(Params(k_b=0.05), 24))\""}]
    for key, pts in STRIPE.items():
        found = [(nu, ratio, want, results.get(("stripe", nu, ratio), {}).get("pattern", "not run"))
                 for nu, ratio, want in pts]
        rows.append({"id": key, "section": "II", "statement": WORDS[key],
                     "measured": "; ".join(f"nu = {nu:.3g}, eps/eps1 = {r:g}: {got}" for nu, r, _, got in found),
                     "holds": all(got == want for *_, want, got in found),
                     "tolerance": "; ".join(f"{want} at {r:g}" for _, r, want, _ in found),
                     "command": f"python scenes/stripe_nu_{'third' if pts[0][0] > 0.3 else '0075' if pts[0][0] else '0'}.py"})
    return rows


def delamination_rows(results: dict, quick: bool) -> list[dict]:
    """The Sec. III rows: each statement's class at the calibrated f_max."""
    from taichi_film.studies.regimes import SEC3_STATEMENTS, statement_holds

    rows = []
    for name, s in SEC3_STATEMENTS.items():
        r = results.get(("sec3", name))
        got = "not run" if r is None else (f"{r['morphology']}, fraction {r['fraction']:.3f} at tau = {r['tau']:g} "
                                           f"({r['growth_ratio']:.2f}x the seed, {r['attached_islands']} attached "
                                           "islands)")
        holds = r is not None and statement_holds(name, r)
        loose = quick and name in QUICK_NETWORK  # a 120^2 box holds too few polygons to tell them from branches
        if loose and r is not None:
            holds = holds or (r["morphology"] == "branching_network" and r["fraction"] >= QUICK_NETWORK[name])
        rows.append({"id": name, "section": "III", "statement": f"eps = {s.eps:g}, k_h = {s.k_h:g}: {s.words}",
                     "measured": got, "holds": holds,
                     "tolerance": f"class {s.wanted.replace('_', ' ')}"
                                  + (f", or (--quick) a branching network over {QUICK_NETWORK[name]:.0%} of the film"
                                     if loose else "") + f" ({120 if quick else 300}^2, to tau = {s.end_tau:g})",
                     "command": f"python scenes/detachment_window.py --c 1.7320508075688772 --cases \"{name}\""
                                + ("" if quick else " --size 300")})
    return rows


def figure(results: dict, path: Path) -> dict | None:
    """The six statements' final states in one picture (attached white, height 0-8 l0)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from taichi_film.render import LatticeRaster, colourise
    from taichi_film.studies.regimes import SEC3_STATEMENTS

    shown = [(n, results[("sec3", n)]) for n in SEC3_STATEMENTS if ("sec3", n) in results and "_arrays" in results[("sec3", n)]]
    if not shown:
        return None
    fig, axes = plt.subplots(1, len(shown), figsize=(2.2 * len(shown), 2.6), squeeze=False)
    for ax, (name, r) in zip(axes[0], shown):
        n = int(r["size"])
        ax.imshow(colourise(LatticeRaster(n, n, pixels_per_node=2), r["_arrays"]["heights"], r["_arrays"]["attached"],
                            (0.0, 8.0), "viridis", shade=0.3), interpolation="nearest")
        ax.set_title(f"{name}: {r['morphology'].replace('_', ' ')}", fontsize=7)
        ax.set_xticks([])
        ax.set_yticks([])
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return {"title": "Figs. 6-10 and below: the final states", "path": path,
            "caption": "Fig. 6 eps 0.09, k_h = k_s; Fig. 7 eps 0.085, k_h = k_s, a stable configuration in which the "
                       "film does not delaminate further; Figs. 8, 9, 10 eps 0.09, 0.07, 0.065, k_h = k_s/100; below: "
                       "eps 0.06, the original blister is not able to grow at all"}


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


def run_points(args, eps1: float) -> dict:
    from taichi_film.studies.sweep import load_arrays, point_key, run_sweep

    labelled = points(args.quick, eps1)
    results = {}
    for task in sorted({t for _, t, _ in labelled}):
        mine = [(label, p) for label, t, p in labelled if t == task]
        sweep = args.out / "sweep" / task.split(":")[1]
        done = run_sweep(task, [p for _, p in mine], sweep, workers=args.workers, scheduler=args.scheduler,
                         init={"precision": "f32" if "regimes" in task else "f64", "threads": 1},
                         progress=not args.no_progress)
        for label, p in mine:
            key = point_key(p)
            if key in done:
                arrays = load_arrays(sweep, key)
                results[label] = {**done[key], **({"_arrays": arrays} if arrays else {})}
    return results


def main(argv=None, prog: str | None = None):
    parser = build_parser(prog)
    args = parser.parse_args(argv)
    check(args, parser)
    from taichi_film.studies.report import compare, load_report, write_comparison, write_report

    if args.compare:
        try:
            a, b = (load_report(d) for d in args.compare)
        except ValueError as exc:
            parser.exit(2, f"{parser.prog}: error: --compare: {exc}\n")
        rows = compare(a, b)
        path = write_comparison(args.out, rows, str(args.compare[0]), str(args.compare[1]))
        changed = [r["id"] for r in rows if r["differs"]]
        print(f"{len(changed)} of {len(rows)} verdicts differ{': ' + ', '.join(changed) if changed else ''}; wrote {path}")
        return 1 if changed else 0
    start = time.perf_counter()
    from taichi_film.model import backend
    from taichi_film.studies.stripe import euler_threshold
    from taichi_film.model.params import Params

    backend.init(precision="f64", threads=1)
    eps1 = euler_threshold(Params(k_b=0.05), 24)
    results = run_points(args, eps1)
    rows = stripe_rows(eps1, results) + delamination_rows(results, args.quick)
    fig = figure(results, args.out / "sec3_final_states.png")
    import taichi_film

    meta = {"title": "Jagla, Phys. Rev. B 75, 085405 (2007): which statements hold"
                     + (" (--quick)" if args.quick else ""),
            "taichi_film": taichi_film.__version__, "machine": f"{platform.machine()}, {platform.system()}",
            "python": platform.python_version(), "wall time": f"{time.perf_counter() - start:.0f} s",
            "worker time": f"{sum(r.get('seconds', 0.0) for r in results.values()):.0f} s"}
    page = write_report(args.out, rows, meta, [fig] if fig else [])
    shown(page, len(rows), args.out / "report.png")
    failed = [r["id"] for r in rows if not r["holds"]]
    print(f"{len(rows) - len(failed)} of {len(rows)} statements hold" + (f"; differ: {', '.join(failed)}" if failed
                                                                         else "") + f"; wrote {page}", file=sys.stderr)
    return 1 if failed else 0
