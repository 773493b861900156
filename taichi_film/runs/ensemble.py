"""``--seeds``: one delamination scene run per random seed, and what the seed changes.

The random seed draws the seed blister's height noise (``Seed.noise``, uniform per node):
everything else of a run is the same for every seed.  Each member is an ordinary run in
``OUT/seed_<k>/`` (its own params.json, checkpoints, movie and final state), run through
the sweep (:func:`taichi_film.studies.sweep.run_sweep`: a local process pool, or a Dask
cluster with ``--scheduler``); a member is measured when it ends and its measures kept in
``OUT/ensemble/points/``, so a rerun of the same command runs only what is missing and
resumes an interrupted member from its checkpoint.  Then, in OUT:

    members.csv     one row per seed: class and every measure
    ensemble.csv    per measure: n, mean, std, the 95 % interval of the mean; per class: its share
    ensemble.png    the measures seed by seed with their mean and interval, and the class shares
    ensemble.json   what was run: the scene, the seeds, the settings every member shares
"""
from __future__ import annotations

import copy
import csv
import json
import math
import sys
from pathlib import Path

import numpy as np

from . import checks
from .settings import UsageError, scene_bytes, settings_from_args

__all__ = ["MEASURES", "seeds_of", "run_ensemble", "member", "measure_member", "summary_rows"]

#: the most seeds of one ensemble
MAX_SEEDS = 1000
#: what is measured on every member (taichi-film measure's, and the attached islands')
MEASURES = ("fraction", "detached_clusters", "attached_islands", "tips", "junctions", "skeleton_length",
            "mean_width", "cord_wavelength", "cord_amplitude", "island_count", "island_median_area", "cell_size",
            "first_growth_eps", "seeds_grown", "seed_density")
#: the record entries every member must share (all but its seed and folder)
SHARED = ("scene", "params", "size", "end_tau", "snapshots", "seed", "stage1", "precision", "frame_every",
          "metrics_every", "rest", "material", "substrate_map", "adhesion")


def seeds_of(values) -> list[int]:
    """--seeds: one number N is the seeds 1..N, several are those seeds (UsageError otherwise)."""
    if len(values) == 1:
        n = values[0]
        if not 1 <= n <= MAX_SEEDS:
            raise UsageError(f"--seeds={n!r} is out of range: 1 to {MAX_SEEDS} seeds")
        return list(range(1, n + 1))
    for v in values:
        checks.seed("--seeds", v)
    if len(set(values)) != len(values):
        raise UsageError(f"--seeds {' '.join(map(str, values))}: a seed is repeated")
    if len(values) > MAX_SEEDS:
        raise UsageError(f"--seeds: {len(values)} seeds is out of range: at most {MAX_SEEDS}")
    return list(values)


def _member_args(args, seed: int, folder: Path, threads: int | None):
    a = copy.copy(args)
    a.seeds, a.workers, a.scheduler = None, None, None
    a.seed, a.out, a.no_progress, a.threads = seed, folder, True, threads
    return a


def _shared(settings) -> dict:
    from .folder import make_record

    record = make_record(settings)
    return json.loads(json.dumps({k: record.get(k) for k in SHARED}, default=str))


def _check(scene, args, seeds, out: Path, threads) -> dict:
    """Everything checked before a member starts: the flags (as the first member's),
    --workers and --scheduler, and OUT (not a single run's folder, not another ensemble's).
    Returns the settings every member shares and the memory of one member."""
    if args.resume:
        raise UsageError("--resume is implied by --seeds: rerun the same command to go on")
    if args.workers is not None:
        checks.positive("--workers", args.workers)
        checks.at_most("--workers", args.workers, 4 * checks.max_threads(), "processes beyond the cores only wait")
    checks.sweep(args)
    for folder in (out, *out.parents):
        if folder.exists() and not folder.is_dir():
            raise UsageError(f"--out={str(out)!r} is out of range: {str(folder)!r} is a file, not a folder")
    if (out / "params.json").exists():
        raise UsageError(f"--out={str(out)!r} holds a single run (params.json): an ensemble needs a folder of its own")
    settings = settings_from_args(scene, _member_args(args, seeds[0], out / f"seed_{seeds[0]}", threads))
    shared = _shared(settings)
    known = out / "ensemble.json"
    if known.exists() and not args.overwrite:
        before = json.loads(known.read_text()).get("shared", {})
        differ = [k for k in SHARED if before.get(k) != shared.get(k)]
        if differ:
            raise UsageError(f"--out={str(out)!r} holds an ensemble of other settings (they differ in "
                             f"{', '.join(differ)}): give another --out, or --overwrite to replace its runs")
    return shared, scene_bytes(settings.geometry.nx, settings.precision)


def run_ensemble(scene, parser, args, argv, run_one) -> Path:
    """The members not yet finished, then the summary; exits 2 on a bad flag.  ``run_one``:
    what runs one member from its parsed flags (scene.run_parsed, handed to the workers)."""
    from ..studies.sweep import run_sweep

    out = args.out if args.out is not None else Path("renders") / f"{scene.name}_seeds"
    try:
        seeds = seeds_of(args.seeds)
        workers = args.workers or min(len(seeds), checks.max_threads())
        threads = args.threads or max(1, checks.max_threads() // workers)
        shared, memory = _check(scene, args, seeds, out, threads)
    except (UsageError, ValueError) as exc:
        parser.exit(2, f"{parser.prog}: error: {exc}\n")
    out.mkdir(parents=True, exist_ok=True)
    if args.overwrite:  # every member again, from its start
        for s in seeds:
            (out / "ensemble" / "points" / f"seed={s}.json").unlink(missing_ok=True)
    (out / "ensemble.json").write_text(json.dumps({"scene": scene.name, "seeds": seeds, "argv": list(argv),
                                                   "random_seed_draws": "the seed blister's height noise "
                                                                        "(Seed.noise, uniform per node)",
                                                   "shared": shared}, indent=1))
    points = [{"scene": scene, "args": _member_args(args, s, out / f"seed_{s}", threads), "prog": parser.prog,
               "seed": s, "run_one": run_one} for s in seeds]
    print(f"{scene.figure}: {len(seeds)} seeds on {'Dask at ' + args.scheduler if args.scheduler else f'{workers} processes'}"
          f" ({threads} threads each) into {out}/", file=sys.stderr)
    results = run_sweep("taichi_film.runs.ensemble:member", points, out / "ensemble", workers=workers,
                        scheduler=args.scheduler, init={"arch": args.arch, "precision": args.precision,
                                                        "threads": threads},
                        progress=not args.no_progress, key_of=lambda p: f"seed={p['seed']}", memory=memory,
                        timeout=args.point_timeout)
    rows = sorted(results.values(), key=lambda r: r["random_seed"])
    if rows:
        write_summary(out, rows, f"{scene.figure} ({scene.name}), {len(rows)} of {len(seeds)} seeds")
        print(summary_text(rows), file=sys.stderr)
    missing = len(seeds) - len(rows)
    if missing:
        parser.exit(1, f"{parser.prog}: {missing} of {len(seeds)} members did not finish (their errors are in "
                       f"{out}/ensemble/failed/); rerun the same command to retry them\n")
    print(f"wrote {out}/ensemble.csv, members.csv, ensemble.png", file=sys.stderr)
    return out


def member(scene, args, prog: str, seed: int, run_one) -> dict:
    """One member (the sweep's task): run, or resume, or reuse the finished run, then measure it."""
    from .folder import FINAL_FILES
    from .scene_flags import build_parser

    folder = Path(args.out)
    args = copy.copy(args)
    if (folder / "params.json").exists() and not args.overwrite \
            and not all((folder / name).exists() for name in FINAL_FILES):
        args.resume = True
    try:
        run_one(scene, build_parser(scene, prog), args, [])
    except SystemExit as exc:
        if exc.code not in (0, None):
            raise RuntimeError(f"seed {seed}: the run in {folder} exited {exc.code}") from None
    return {"random_seed": seed, **measure_member(folder), **_growth_of(scene, args, folder)}


def _growth_of(scene, args, folder: Path) -> dict:
    """A member's first growth under a schedule and its grown seeds (run.growth_measures)."""
    from .run import growth_measures

    settings = settings_from_args(scene, args)
    if settings.loading is None and not settings.defects:
        return {}
    with open(folder / "metrics.csv", newline="") as f:
        rows = [{k: float(v) for k, v in r.items()} for r in csv.DictReader(f)]
    return growth_measures(settings, rows)


def measure_member(folder: Path) -> dict:
    """A finished run's class and :data:`MEASURES` (NaN where a measure does not apply)."""
    from ..analysis.metrics import island_stats, state_metrics
    from ..studies.regimes import classify_run
    from .measure import shape

    klass, measures = classify_run(folder)
    with np.load(Path(folder) / "final_state.npz") as d:
        nx, ny, tau = int(d["nx"]), int(d["ny"]), float(d["tau"])
        detached, heights = d["detached"].astype(bool), d["heights"]
    m = state_metrics(tau, math.nan, detached, heights, nx, ny)
    s, cord = shape(detached, heights, nx, ny, m.detached_clusters)
    islands = island_stats(~detached, nx, ny)
    return {"class": klass, "tau": tau, "fraction": m.delaminated_fraction, "detached_clusters": m.detached_clusters,
            "attached_islands": m.attached_islands, "tips": s.tips, "junctions": s.junctions,
            "skeleton_length": s.length, "mean_width": s.mean_width,
            "cord_wavelength": cord.wavelength if cord is not None else math.nan,
            "cord_amplitude": cord.lateral_amplitude if cord is not None else math.nan,
            # a network's cells need two islands at least: one is the attached film itself
            "island_count": islands.count, "island_median_area": islands.median_area if islands.count > 1 else math.nan,
            "cell_size": islands.cell_size if islands.count > 1 else math.nan, "growth_ratio": float(measures.get("growth_ratio", math.nan))}


def summary_rows(rows) -> list[dict]:
    """ensemble.csv: a row per measure (n, missing, mean, std, lo, hi), then one per class."""
    from ..analysis.ensemble import class_shares, summarise

    out = [{"measure": name, **summarise([r.get(name, math.nan) for r in rows])} for name in MEASURES]
    out += [{"measure": f"class: {k}", "n": len(rows), "mean": share}
            for k, share in class_shares([r["class"] for r in rows]).items()]
    return out


def summary_text(rows) -> str:
    from ..analysis.ensemble import class_shares

    lines = ["classes: " + ", ".join(f"{k} {v:.0%}" for k, v in class_shares([r["class"] for r in rows]).items())]
    for s in summary_rows(rows)[:len(MEASURES)]:
        if s["n"]:
            band = f" (95 % {s['lo']:.4g} .. {s['hi']:.4g})" if s["n"] > 1 else ""
            lines.append(f"  {s['measure']}: {s['mean']:.4g} +- {s['std']:.2g}{band}, n = {s['n']}")
    return "\n".join(lines)


def write_summary(out: Path, rows, title: str) -> None:
    from ..render.figures import ensemble_figure
    from ..studies.sweep import write_rows

    write_rows(out / "members.csv", rows)
    summary = summary_rows(rows)
    write_rows(out / "ensemble.csv", summary)
    ensemble_figure(rows, summary, MEASURES, out / "ensemble.png", title)
