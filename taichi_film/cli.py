"""The ``taichi-film`` command (also ``python -m taichi_film``).

    taichi-film list                          every scene, its figure, what it shows
    taichi-film run NAME [flags]              run a scene; `taichi-film run NAME --help` lists its flags
    taichi-film measure RUN_DIR_OR_NPZ ...    measure finished runs (fraction, skeleton, cord, class)
    taichi-film export RUN_DIR_OR_NPZ ...     write finished runs as VTK (final_state.vtu) for ParaView
    taichi-film material [NAME_OR_FILE ...]   the shipped materials, or what the model makes of a film
    taichi-film --version

A scene writes into ``./renders/<name>/`` of the folder it is run in unless ``--out``
is given.
"""
from __future__ import annotations

import argparse
import sys

from . import __version__
from .presets import PRESETS, get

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
    material.add_argument("materials", nargs="*", metavar="NAME_OR_FILE", help="shipped names or TOML files")
    scenes = [name for name, p in PRESETS.items() if p.kind == "delamination"]
    material.add_argument("--scene", default="telephone_cord", choices=scenes, metavar="SCENE",
                          help="the delamination scene whose lattice to show: " + ", ".join(scenes)
                          + " (default telephone_cord)")
    return parser


def command_parsers() -> dict[str, argparse.ArgumentParser]:
    """The parser of every command, by its words after ``taichi-film``: ``"run NAME"`` for
    each scene (the flags `taichi-film run NAME --help` lists), ``"list"``, ``"measure"``,
    ``"export"``, ``"material"``.  What tests/test_every_flag.py walks: a new flag or a
    new scene is covered there without anyone listing it."""
    parser = build_parser()
    commands = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    found = {f"run {name}": preset.parser() for name, preset in PRESETS.items()}
    found.update({name: sub for name, sub in commands.choices.items() if name != "run"})
    return found


def show_materials(names, scene_name: str) -> int:
    """``taichi-film material``: the list, or each film described; 2 on a bad one."""
    from .materials import available, describe, load

    if not names:
        for name in available():
            print(f"{name}: {load(name).source}")
        return 0
    scene = get(scene_name).load()
    for name in names:
        try:
            print(describe(load(name), scene.params, f"{scene.figure} ({scene_name})"))
        except ValueError as exc:
            print(f"taichi-film material: error: {exc}", file=sys.stderr)
            return 2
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
        preset.run(argv[2:], prog=f"taichi-film run {preset.name}")
        return 0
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
        return show_materials(args.materials, args.scene)
    if args.command == "run":  # reached only as `run --flag ...` with no name before it
        parser.exit(2, "taichi-film run: error: give a scene name first: taichi-film run NAME [flags]\n")
    parser.print_help()
    return 0
