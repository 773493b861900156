"""Skipping the film at rest: speed against the moving share, and what it changes.

    python benchmarks/active_tiles.py speed                  # speed-up against active fraction
    python benchmarks/active_tiles.py compare                # Figs. 7, 9, 10 at 200^2, full vs skipping
    python benchmarks/active_tiles.py compare --deltas 0 1e-6 1e-5 --scenes telephone_cord
    python benchmarks/active_tiles.py compare --size 300 --deltas 3e-7   # the scenes' default, tiles and rows
    python benchmarks/active_tiles.py tracking               # what measuring the change costs
    python benchmarks/active_tiles.py shares renders/telephone_cord renders/branching   # what tiles could skip

``speed``: a 300^2 f32 film, attached and compressed, with a detached band of rows
across it, buckled and relaxing (f_max = infinity, so nothing detaches): the band's
width sets how many rows move.  Each case is timed on the full lattice and with
skipping (rest_delta = REST_DELTA by default), after a warm-up in which the attached film comes to
rest; prints M node-steps/s (all nodes counted, whether updated or not), the measured
active fraction (rows updated per step) and the speed-up beside its ideal 1/fraction.

``tracking``: the cost of measuring which rows moved, on a delamination state (an
attached film with a buckled seed): in one process, alternately, the step that tracks
the change with every row counted as moving (``rest_delta`` < 0 set behind the
constructor's back, so that nothing is skipped) and the untracked step of
``--full-lattice``; prints M node-steps/s of each repetition and the ratio of medians.

``shares``: from the final states of runs (their folders), the share of the film within
--reach l0 of a detached node, counted in what a step can skip: whole rows; the cells of
the strided lanes (cell b of a row holds nodes b, b + W, ..., so a cell is at rest only if
all its L nodes are) and tiles of them; tiles of consecutive lanes (one cell of L nodes,
rows in groups of --rows); 10 x 10 squares.  For each lane count L of --lanes that divides nx.

``compare``: runs each scene at --size (default 200) to its paper's end time, once on
the full lattice and once per rest tolerance and per --skip-by (tiles of a row, or whole
rows), through the scene's own command line
(so what is compared is what a user runs), and prints, for each tolerance: the largest
relative difference of the delaminated-fraction curve from the full run's over the
metrics rows (rows where the full fraction is above twice the seed's), the morphology
classes, the intersection over union of the final detached masks, the mean active
fraction and the wall times.  The bar: fraction within 1 %, same class,
IoU >= 98 %.  Runs go to --out (default renders/active_tiles/), are kept, and are
reused when their folder is complete (delete it to rerun).
"""
import argparse
import csv
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import taichi_film as tf  # noqa: E402
from taichi_film.model.stepping import REST_DELTA  # noqa: E402

COMPARED = {"halted_blister": "Fig. 7", "branching": "Fig. 9", "telephone_cord": "Fig. 10",
            "cohesive_cord": "the cohesive law"}


def band_film(sim, width: int) -> None:
    """Detach rows [ny/2 - width/2, ny/2 + width/2) and buckle them (one sine across)."""
    ny, nx = sim.ny, sim.nx
    rows = np.arange(ny)
    lo = ny // 2 - width // 2
    band = (rows >= lo) & (rows < lo + width)
    mask = np.repeat(band, nx)
    sim.detach(mask)
    u = sim.displacements()
    phase = np.repeat((rows - lo + 0.5) / width, nx)
    x = sim.anchors()[:, 0]
    u[:, 2] = np.where(mask, 0.5 * np.sin(np.pi * phase) * (1 + 0.1 * np.sin(2 * np.pi * x / nx)), 0.0)
    sim.set_displacements(u)
    sim.set_f_max(math.inf)


def speed(args) -> None:
    tf.init(precision="f32", threads=args.threads)
    params = tf.Params(eps=0.07, k_h=0.01, k_b=0.05, k_nu=0.0)
    n = args.size
    print(f"{n} x {n} f32, {args.threads} threads, rest_delta = {args.delta:g}; "
          f"{args.steps} steps timed after {args.warmup}")
    print(f"{'band rows':>9} {'active':>7} {'full M/s':>9} {'skip M/s':>9} {'speed-up':>8} {'1/active':>8}")
    results = []
    for width in args.widths:
        rates = {}
        for label, delta in (("full", None), ("skip", args.delta)):
            with tf.Simulation(params, tf.PeriodicBox(n, n), precision="f32", rest_delta=delta,
                               layout=args.layout) as sim:
                band_film(sim, width)
                sim.step(args.warmup)
                sim.active_fraction()
                start = time.perf_counter()
                for _ in range(args.steps // 100):
                    sim.step(100)
                wall = time.perf_counter() - start
                rates[label] = (args.steps // 100 * 100) * sim.nodes / wall / 1e6
                if label == "skip":
                    active = sim.active_fraction()
        gain = rates["skip"] / rates["full"]
        results.append({"band_rows": width, "active_fraction": active, **rates, "speed_up": gain})
        print(f"{width:>9} {active:>7.3f} {rates['full']:>9.1f} {rates['skip']:>9.1f} {gain:>8.2f} "
              f"{1 / active:>8.2f}", flush=True)
    if args.json:
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(json.dumps({"size": n, "threads": args.threads, "rest_delta": args.delta,
                                               "results": results}, indent=2))


def tracking(args) -> None:
    from taichi_film.studies.protocol import Seed, seed_film

    tf.init(precision="f32", threads=args.threads)
    print(f"f32, {args.threads} threads, {args.seconds:g} s per measurement, M node-steps/s")
    for n in args.sizes:
        with tf.Simulation(tf.Params(eps=0.07, k_h=0.01), tf.PeriodicBox(n, n), precision="f32",
                           rest_delta=0.0, layout=args.layout) as sim:
            seed_film(sim, Seed(), np.random.default_rng(1))
            rates = {True: [], False: []}
            for _ in range(args.repeats):
                for track in (True, False):
                    sim.skipping, sim.rest_delta = track, (-1.0 if track else None)
                    sim._engine.forget_rest()
                    sim.step(100)
                    steps, start = 0, time.perf_counter()
                    while time.perf_counter() - start < args.seconds:
                        sim.step(100)
                        steps += 100
                    rates[track].append(steps * sim.nodes / (time.perf_counter() - start) / 1e6)
        ratio = np.median(rates[True]) / np.median(rates[False])
        print(f"{n}^2: tracking {' '.join(f'{r:.0f}' for r in rates[True])}; untracked "
              f"{' '.join(f'{r:.0f}' for r in rates[False])}; ratio of medians {ratio:.3f}", flush=True)


def shares(args) -> None:
    from scipy import ndimage

    for folder in args.folders:
        with np.load(Path(folder) / "final_state.npz") as state:
            ny, nx = int(state["ny"]), int(state["nx"])
            detached = state["detached"].reshape(ny, nx).astype(bool)
        r = int(math.ceil(args.reach))
        yy, xx = np.mgrid[-r:r + 1, -r:r + 1]
        disc = xx ** 2 + (yy * math.sqrt(3) / 2) ** 2 <= args.reach ** 2  # rows sqrt(3)/2 l0 apart
        near = ndimage.binary_dilation(np.pad(detached, r, mode="wrap"), structure=disc)[r:-r, r:-r]
        line = [f"{folder}: {nx} x {ny}, detached {detached.mean():.3f}, within {args.reach:g} l0 {near.mean():.3f}, "
                f"rows {near.any(axis=1).mean():.3f}"]
        if nx % 10 == 0 and ny % 10 == 0:
            line.append(f"10 x 10 {near.reshape(ny // 10, 10, nx // 10, 10).any(axis=(1, 3)).mean():.3f}")
        for L in args.lanes:
            if nx % L:
                continue
            W = nx // L
            cells = near.reshape(ny, L, W).any(axis=1)  # strided: cell (j, b) holds nodes b + l W
            line.append(f"L = {L}: strided cells {cells.mean():.3f}")
            if ny % args.rows == 0:
                tiles = near.reshape(ny // args.rows, args.rows, W, L).any(axis=(1, 3))
                line.append(f"consecutive {args.rows} x {L} {tiles.mean():.3f}")
        print("; ".join(line))


def run_scene(name: str, folder: Path, size: int, threads: int, rest: list[str]) -> float:
    """Run scene ``name`` into ``folder`` (unless it finished there before); its wall time."""
    import importlib.util

    from taichi_film.runs.scene import main

    done = folder / "final_state.npz"
    timing = folder / "wall_seconds.txt"
    if done.exists() and timing.exists():
        return float(timing.read_text())
    spec = importlib.util.spec_from_file_location(name, ROOT / "scenes" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    start = time.perf_counter()
    main(module.SCENE, ["--size", str(size), "--threads", str(threads), "--no-progress", "--overwrite",
                        "--out", str(folder)] + rest)
    wall = time.perf_counter() - start
    timing.write_text(f"{wall:.1f}\n")
    return wall


def read_run(folder: Path) -> dict:
    from taichi_film.studies.regimes import classify_run

    with open(folder / "metrics.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    with np.load(folder / "final_state.npz") as state:
        detached = state["detached"].astype(bool)
    morphology, _ = classify_run(folder)
    active = [float(r["active_fraction"]) for r in rows if "active_fraction" in r]
    return {"tau": np.array([float(r["tau"]) for r in rows]),
            "fraction": np.array([float(r["delaminated_fraction"]) for r in rows]),
            "detached": detached, "class": morphology,
            "active": float(np.mean(active[1:])) if len(active) > 1 else 1.0}


def compare(args) -> None:
    out = Path(args.out)
    report = []
    for name in args.scenes:
        full_dir = out / f"{name}_{args.size}_full"
        full_wall = run_scene(name, full_dir, args.size, args.threads, ["--full-lattice"])
        full = read_run(full_dir)
        floor = 2 * full["fraction"][0]  # the seed's fraction: early rows are all seed
        print(f"\n{COMPARED.get(name, name)} ({name}), {args.size}^2: full lattice {full_wall:.0f} s, "
              f"class {full['class']}, final fraction {full['fraction'][-1]:.4f}")
        print(f"{'skip by':>7} {'rest_delta':>10} {'max rel dF':>10} {'class':>18} {'IoU':>7} {'active':>7} "
              f"{'wall s':>7} {'speed-up':>8}")
        for by, delta in [(by, delta) for by in args.skip_by for delta in args.deltas]:
            folder = out / f"{name}_{args.size}_{by}_delta{delta:g}"
            wall = run_scene(name, folder, args.size, args.threads, ["--rest-delta", repr(delta), "--skip-by", by])
            run = read_run(folder)
            if len(run["tau"]) != len(full["tau"]) or not np.allclose(run["tau"], full["tau"]):
                raise SystemExit(f"{folder}: its metrics rows are not the full run's")
            use = full["fraction"] > floor
            rel = np.abs(run["fraction"] - full["fraction"])[use] / full["fraction"][use]
            worst = float(rel.max()) if use.any() else 0.0
            a, b = run["detached"], full["detached"]
            iou = float((a & b).sum() / max((a | b).sum(), 1))
            ok = worst <= 0.01 and run["class"] == full["class"] and iou >= 0.98
            print(f"{by:>7} {delta:>10g} {worst:>10.4f} {run['class']:>18} {iou:>7.4f} {run['active']:>7.3f} "
                  f"{wall:>7.0f} {full_wall / wall:>8.2f}{'' if ok else '  FAILS the bar'}", flush=True)
            report.append({"scene": name, "size": args.size, "skip_by": by, "rest_delta": delta, "max_relative_fraction_diff": worst,
                           "class": run["class"], "full_class": full["class"], "iou": iou,
                           "active_fraction": run["active"], "wall_s": wall, "full_wall_s": full_wall,
                           "passes": ok})
    (out / "compare.json").write_text(json.dumps(report, indent=2))


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="mode", required=True)
    s = sub.add_parser("speed", help="speed-up against the active fraction")
    s.add_argument("--size", type=int, default=300)
    s.add_argument("--widths", type=int, nargs="+", default=[4, 16, 40, 80, 150, 280])
    s.add_argument("--delta", type=float, default=REST_DELTA)
    s.add_argument("--steps", type=int, default=2000)
    s.add_argument("--warmup", type=int, default=600)
    s.add_argument("--threads", type=int, default=2)
    s.add_argument("--json", default=str(ROOT / "benchmarks" / "results" / "active_tiles.json"))
    k = sub.add_parser("tracking", help="the cost of tracking which rows moved")
    k.add_argument("--sizes", type=int, nargs="+", default=[300, 1024])
    k.add_argument("--repeats", type=int, default=4)
    k.add_argument("--seconds", type=float, default=3.0)
    k.add_argument("--threads", type=int, default=2)
    for sub_parser in (s, k):
        sub_parser.add_argument("--layout", choices=["lanes", "tiles"], default="lanes",
                                help="the step's layout: strided lanes (rows at rest skipped) or consecutive "
                                     "lanes (tiles at rest skipped)")
    h = sub.add_parser("shares", help="what rows and tiles could skip, from runs' final states")
    h.add_argument("folders", nargs="+")
    h.add_argument("--reach", type=float, default=10.0, help="l0 from a detached node counted as moving")
    h.add_argument("--lanes", type=int, nargs="+", default=[12, 8])
    h.add_argument("--rows", type=int, default=1, help="rows per consecutive tile")
    c = sub.add_parser("compare", help="Figs. 7, 9, 10: skipping against the full lattice")
    c.add_argument("--scenes", nargs="+", default=list(COMPARED), choices=sorted(COMPARED))
    c.add_argument("--deltas", type=float, nargs="+", default=[0.0, 1e-6, 1e-5])
    c.add_argument("--skip-by", nargs="+", default=["tiles", "rows"], choices=["tiles", "rows"],
                   help="what is skipped at rest: tiles of a row (the default) or whole rows")
    c.add_argument("--size", type=int, default=200)
    c.add_argument("--threads", type=int, default=2)
    c.add_argument("--out", default=str(ROOT / "renders" / "active_tiles"))
    args = parser.parse_args(argv)
    {"speed": speed, "tracking": tracking, "shares": shares, "compare": compare}[args.mode](args)


if __name__ == "__main__":
    main()
