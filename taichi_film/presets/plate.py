"""The plate study: both adhesion laws against plate fracture mechanics on straight blisters
(taichi_film.studies.plate; docs/cohesive.md, "The validation").

    python -m taichi_film.presets.plate renders/plate             # both laws, both experiments
    python -m taichi_film.presets.plate renders/plate --quick     # one point of each, ~3 min

Resumable: finished points are kept in OUT/sweep.  Writes OUT/plate.csv, plate.md (the
table) and plate.png.
"""
import argparse
import csv
import sys
from pathlib import Path

from taichi_film.runs import flags


def build_parser(prog: str | None = None) -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog=prog or "python -m taichi_film.presets.plate",
                                     description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    parser.add_argument("out", type=Path, help="output folder")
    flags.add_quick(parser, "one width and one point of each side experiment")
    flags.add_sweep(parser, "local processes (default 2)", default_workers=2)
    return parser


def main(argv=None, prog: str | None = None) -> Path:
    from taichi_film.render.plots import plate_figure
    from taichi_film.studies.plate import figure_data, points, table
    from taichi_film.studies.sweep import run_sweep

    parser = build_parser(prog)
    args = parser.parse_args(argv)
    from taichi_film.runs import checks

    if args.workers < 1:
        parser.error(f"--workers={args.workers} is out of range: a positive integer")
    try:
        checks.sweep(args)
    except checks.UsageError as exc:
        parser.error(str(exc))
    results = run_sweep("taichi_film.studies.plate:point", points(args.quick), args.out / "sweep",
                        workers=args.workers, scheduler=args.scheduler, timeout=args.point_timeout)
    rows = [{k: v for k, v in r.items() if k != "runs"} for r in results.values()]
    keys = sorted({k for r in rows for k in r})
    with open(args.out / "plate.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=keys)
        writer.writeheader()
        writer.writerows(rows)
    text = table(results)
    (args.out / "plate.md").write_text(text)
    plate_figure(figure_data(results), args.out / "plate.png")
    print(text)
    print(f"wrote {args.out / 'plate.csv'}, {args.out / 'plate.md'} and {args.out / 'plate.png'}", file=sys.stderr)
    from taichi_film.studies.sweep import point_key

    flags.exit_if_points_failed(parser, args.out / "sweep", [point_key(p) for p in points(args.quick)])
    return args.out


if __name__ == "__main__":
    main()
