"""The ``taichi-film`` command (also ``python -m taichi_film``).

    taichi-film list                          every scene, its figure, what it shows
    taichi-film run NAME [flags]              run a scene; `taichi-film run NAME --help` lists its flags
    taichi-film measure RUN_DIR_OR_NPZ ...    measure finished runs (fraction, skeleton, cord, class)
    taichi-film export RUN_DIR_OR_NPZ ...     write finished runs as VTK (final_state.vtu) for ParaView
    taichi-film material [NAME_OR_FILE ...]   the shipped materials, or what the model makes of a film
    taichi-film material NAME --run           ... and beside plate theory's verdict, what quick runs grow
    taichi-film reproduce [--quick]           the paper's statements, each measured, in one report
    taichi-film --version

A scene writes into ``./renders/<name>/`` of the folder it is run in unless ``--out``
is given.
"""
from __future__ import annotations

import argparse
import sys

from . import __version__
from .presets import PRESETS, get
from .runs import flags

#: the adhesion laws ``taichi-film material --run`` runs
LAW_CHOICES = ("threshold", "cohesive")

__all__ = ["main", "build_parser", "command_parsers"]


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="taichi-film", formatter_class=argparse.RawDescriptionHelpFormatter,
        description="Buckling and delamination of compressed thin films: the model of E. A. Jagla, "
                    "Phys. Rev. B 75, 085405 (2007), on Taichi.",
        epilog="Scenes: " + ", ".join(PRESETS) + ".\nExample: taichi-film run telephone_cord --quick")
    parser.add_argument("--version", action="version", version=f"taichi-film {__version__}")
    commands = parser.add_subparsers(dest="command", metavar="COMMAND")
    commands.add_parser("list", help="list the scenes: name, figure of the paper, what it shows",
                        description="List the scenes: name, figure of the paper, kind, what it shows.")
    run = commands.add_parser(
        "run", help="run a scene (taichi-film run NAME --help: its flags)",
        description="Run a scene of the paper.  Every flag after NAME goes to the scene; "
                    "`taichi-film run NAME --help` lists them.  Outputs go to ./renders/NAME/ unless --out is given.")
    run.add_argument("name", choices=list(PRESETS), metavar="NAME", help="one of: " + ", ".join(PRESETS))
    run.add_argument("flags", nargs=argparse.REMAINDER, help="the scene's flags")
    measure = commands.add_parser(
        "measure", help="measure finished runs",
        description="Measure finished delamination runs: fraction, clusters, islands, skeleton, cord shape "
                    "and morphology class.")
    measure.add_argument("runs", nargs="+", metavar="RUN", help="run folders or their final_state.npz files")
    export = commands.add_parser(
        "export", help="write finished runs as VTK for ParaView",
        description="Write each run's final state as final_state.vtu beside it: the film's triangles in 3D with "
                    "height, attached, k_h, f_max and node energy (taichi_film.io).")
    export.add_argument("runs", nargs="+", metavar="RUN", help="run folders or their final_state.npz files")
    material = commands.add_parser(
        "material", help="the shipped materials, or what the model makes of a film",
        description="Without a name, list the shipped materials.  With names or TOML files: each film's inputs, "
                    "Hutchinson and Suo's plate estimates, the model's parameters and units, and the lattice and "
                    "time scale that a scene (--scene) runs it on: what --material will do, before a run.")
    reproduce = commands.add_parser(
        "reproduce", help="the paper's statements, each measured, in one report (taichi-film reproduce --help)",
        description="Measure the paper's statements of Secs. II-III and write a report with a verdict each; "
                    "`taichi-film reproduce --help` lists its flags.", add_help=False)
    reproduce.add_argument("flags", nargs=argparse.REMAINDER, help="its flags")
    material.add_argument("materials", nargs="*", metavar="NAME_OR_FILE", help="shipped names or TOML files")
    scenes = [name for name, p in PRESETS.items() if p.kind == "delamination"]
    material.add_argument("--scene", default="telephone_cord", choices=scenes, metavar="SCENE",
                          help="the delamination scene whose lattice to show (and --run runs): " + ", ".join(scenes)
                          + " (default telephone_cord)")
    material.add_argument("--run", nargs="*", choices=LAW_CHOICES, default=None, metavar="LAW",
                          help="also run the scene's --quick with each film, under each LAW (threshold, cohesive; "
                               "default both), and print what it grew beside plate theory's verdict")
    material.add_argument("--shear-ratio", type=float, default=None,
                          help="--run: the cohesive law's shear strength over its peak force (default 1; it sets "
                               "the interface's tangential stiffness, k_n ratio^2 Gamma_I / Gamma_II)")
    material.add_argument("--size", type=int, default=None, help="--run: nodes per side (default the scene's --quick)")
    material.add_argument("--tau", type=float, default=None,
                          help="--run: end time (default the scene's --quick, scaled to the film)")
    flags.add_out(material, None, "renders/material/<NAME>; --run: the runs go to OUT/<law>/")
    return parser


def command_parsers() -> dict[str, argparse.ArgumentParser]:
    """The parser of every command, by its words after ``taichi-film``: ``"run NAME"`` for
    each scene (the flags `taichi-film run NAME --help` lists), ``"list"``, ``"measure"``,
    ``"export"``, ``"material"``.  What tests/test_every_flag.py walks: a new flag or a
    new scene is covered there without anyone listing it."""
    parser = build_parser()
    commands = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    found = {f"run {name}": preset.parser() for name, preset in PRESETS.items()}
    found.update({name: sub for name, sub in commands.choices.items() if name not in ("run", "reproduce")})
    from .presets.reproduce import build_parser as reproduce_parser

    found["reproduce"] = reproduce_parser("taichi-film reproduce")
    return found


def _run_flags(args) -> tuple[list[str], list[str]]:
    """The quick runs' flags from ``taichi-film material``'s, checked (UsageError naming one):
    those of every run, and those of the cohesive run only."""
    from .runs import checks
    from .runs.settings import UsageError

    given = [(f, v) for f, v in (("--shear-ratio", args.shear_ratio), ("--size", args.size), ("--tau", args.tau),
                                 ("--out", args.out)) if v is not None]
    if args.run is None and given:
        flag, value = given[0]
        raise UsageError(f"{flag}={str(value) if flag == '--out' else value!r} is --run's: give --run with it")
    if args.run is not None and not args.materials:
        raise UsageError("--run needs a material: taichi-film material NAME_OR_FILE --run")
    extra, cohesive = [], []
    if args.shear_ratio is not None:
        checks.positive("--shear-ratio", args.shear_ratio)
        checks.at_most("--shear-ratio", args.shear_ratio, 100.0, "a shear strength a hundred times the opening one")
        cohesive = ["--shear-ratio", repr(args.shear_ratio)]
    if args.size is not None:
        checks.positive("--size", args.size)
        extra += ["--size", str(args.size)]
    if args.tau is not None:
        checks.positive("--tau", args.tau)
        extra += ["--tau", repr(args.tau)]
    return extra, cohesive


def show_materials(args) -> int:
    """``taichi-film material``: the list, or each film described (and with --run, quick
    runs beside plate theory's verdict); 2 on a bad one."""
    from pathlib import Path

    from .materials import available, describe, load
    from .runs.settings import UsageError

    names, scene_name = args.materials, args.scene
    try:
        extra, cohesive = _run_flags(args)
    except UsageError as exc:
        print(f"taichi-film material: error: {exc}", file=sys.stderr)
        return 2
    if not names:
        for name in available():
            print(f"{name}: {load(name).source}")
        return 0
    scene = get(scene_name).load()
    for name in names:
        try:
            material = load(name)
            print(describe(material, scene.params, f"{scene.figure} ({scene_name})"))
        except ValueError as exc:
            print(f"taichi-film material: error: {exc}", file=sys.stderr)
            return 2
        if args.run is not None:
            from .runs.material_runs import check_runs, report, run_quick

            laws = args.run or LAW_CHOICES
            out = args.out or Path("renders") / "material" / (material.name or Path(name).stem)
            try:
                check_runs(name, scene, laws, out, extra, cohesive)
            except UsageError as exc:
                print(f"taichi-film material: error: {exc}", file=sys.stderr)
                return 2
            results = [run_quick(name, scene_name, law, out / law, extra + (cohesive if law == "cohesive" else []))
                       for law in laws]
            print(report(material, results, scene_name))
    return 0


def list_scenes(out=None) -> None:
    out = out or sys.stdout
    width = max(len(name) for name in PRESETS)
    print(f"{'scene':<{width}}  {'figure':<8}  {'kind':<12}  what it shows", file=out)
    for p in PRESETS.values():
        print(f"{p.name:<{width}}  {p.figure:<8}  {p.kind:<12}  {p.summary}", file=out)


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    parser = build_parser()
    if len(argv) >= 2 and argv[0] == "run" and not argv[1].startswith("-"):
        try:
            preset = get(argv[1])
        except ValueError as exc:
            parser.exit(2, f"taichi-film run: error: {exc}\n")
        result = preset.run(argv[2:], prog=f"taichi-film run {preset.name}")
        return result if isinstance(result, int) else 0  # a study's exit code (reproduce: 1 if a statement fails)
    if argv[:1] == ["reproduce"]:
        from .presets.reproduce import main as reproduce

        return reproduce(argv[1:], prog="taichi-film reproduce")
    args = parser.parse_args(argv)
    if args.command == "list":
        list_scenes()
        return 0
    if args.command == "measure":
        from .runs import measure

        return measure.main(args.runs, prog="taichi-film measure")
    if args.command == "export":
        from .io import to_vtk

        for run in args.runs:
            try:
                print(f"wrote {to_vtk(run)}")
            except ValueError as exc:
                print(exc, file=sys.stderr)
                return 2
        return 0
    if args.command == "material":
        return show_materials(args)
    if args.command == "run":  # reached only as `run --flag ...` with no name before it
        parser.exit(2, "taichi-film run: error: give a scene name first: taichi-film run NAME [flags]\n")
    parser.print_help()
    return 0
