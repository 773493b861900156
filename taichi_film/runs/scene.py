"""The delamination scenes (Figs. 6-10) from the command line: :func:`main`.

A scene (a :class:`DelaminationScene`, the presets in :mod:`taichi_film.presets`)
only states its parameters.  With no flags it runs the paper's full case (300 x 300
on the CPU) and writes to ``renders/<scene>/``::

    params.json       everything needed to repeat the run (parameters, seed, flags,
                      versions, command line)
    frames/           one PNG per frame (height map with colour bar and tau)
    movie.mp4         the frames as H.264 video
    metrics.csv       delaminated fraction, energy, clusters, islands, every interval
    metrics.png       the same, plotted
    panels.png        the four snapshots at the paper's times, laid out like its figure
    final_state.npz   positions, attached flags, heights, tau, parameters

:func:`main` is the whole run in its parts: the settings (:mod:`.settings`), the folder
(:mod:`.folder`), the run (:mod:`.run`, with the writers of :mod:`.writers`), and one
place that turns what went wrong into a message and an exit code.
"""
from __future__ import annotations

import sys
from pathlib import Path

from ..model import backend
from .folder import FINAL_FILES, make_record, open_folder, resume_command
from .lock import RunLock
from .run import FiguresFailed, StopOnSignals, Stopped, execute, finish, preflight
from .scene_def import DelaminationScene
from .scene_flags import build_parser
from .settings import UsageError, settings_from_args

__all__ = ["main", "run_parsed"]


def main(scene: DelaminationScene, argv=None, prog: str | None = None) -> Path:
    """Run a delamination scene from the command line; returns the output folder.

    ``prog`` is how the user called it, for --help and the hints (default
    ``python scenes/<name>.py``).  Exits 2 on a bad flag or folder, 3 on a diverged
    run, 130/143 on SIGINT/SIGTERM (with a checkpoint to resume from).
    """
    parser = build_parser(scene, prog)
    args = parser.parse_args(argv)
    argv = sys.argv[1:] if argv is None else list(argv)
    if args.seeds is not None:
        from .ensemble import run_ensemble

        return run_ensemble(scene, parser, args, argv, run_parsed)
    given = [(f, v) for f, v in (("--workers", args.workers), ("--scheduler", args.scheduler),
                                  ("--point-timeout", args.point_timeout)) if v is not None]
    if given:
        flag, value = given[0]
        parser.exit(2, f"{parser.prog}: error: {flag}={value!r} is --seeds': give --seeds with it\n")
    return run_parsed(scene, parser, args, argv)


def run_parsed(scene: DelaminationScene, parser, args, argv) -> Path:
    """:func:`main` after the flags are parsed (an ensemble's member runs here)."""
    lock = None
    try:
        settings = settings_from_args(scene, args, argv, parser.prog)
        record = make_record(settings)
        # the backend first: a missing one must not cost the user an existing folder (--overwrite)
        backend.init(arch=args.arch, precision=settings.precision, threads=args.threads)
        preflight(settings)
        lock = RunLock(settings.out, "--resume" if args.resume else "--overwrite" if args.overwrite else "this run")
        start = open_folder(settings, record, lock)
        for note in (settings.material_note, settings.law_note):
            if note:
                print(note, file=sys.stderr)
    except (UsageError, RuntimeError, ValueError) as exc:
        if lock is not None:
            lock.release()
        parser.exit(2, f"{parser.prog}: error: {exc}\n")
    # the lock is held from open_folder on; both are left on every way out
    with lock, StopOnSignals() as stop:
        if start.complete:
            print(f"{scene.figure}: the run in {settings.out}/ is complete ({', '.join(FINAL_FILES)} are there); "
                  "nothing to do", file=sys.stderr)
            return settings.out
        try:
            print(finish(settings, execute(settings, start.checkpoint, stop=stop)))
        except BaseException as exc:
            code = exit_code(exc, settings)
            if code is None:
                raise
            raise SystemExit(code) from None
        if stop.signum is not None:  # it came while the final files were written: they were finished first
            name = "SIGINT" if stop.exit_code == 130 else "SIGTERM"
            print(f"\n{name} arrived as the run was finishing; it finished first: every file in {settings.out}/ "
                  "is complete", file=sys.stderr)
            raise SystemExit(stop.exit_code)
    return settings.out


def exit_code(exc: BaseException, settings) -> int | None:
    """Say what went wrong and return the exit code; None for what is not ours to handle."""
    from ..model.simulation import SimulationDiverged
    from .offload import WritersFailed

    out, prog = settings.out, settings.prog
    if isinstance(exc, Stopped):
        name = "SIGINT" if exc.exit_code == 130 else "SIGTERM"
        if exc.in_stage1:  # before stage 2's first checkpoint: nothing to resume from
            print(f"\n{name}: stopped in stage 1 (the seed's relaxation), before the run's first checkpoint; "
                  f"start it again with --overwrite", file=sys.stderr)
        else:
            print(f"\n{name}: stopped at tau = {exc.tau:g} with a checkpoint; resume with: "
                  f"{resume_command(settings)}", file=sys.stderr)
        return exc.exit_code
    if isinstance(exc, FiguresFailed):
        print(f"{prog}: error: the run finished (final_state.npz, movie.mp4) but its figures could not "
              f"be written in {out}: {exc.strerror or exc}", file=sys.stderr)
        return 2
    if isinstance(exc, OSError):
        print(f"{prog}: error: cannot write the run's files in {out}: {exc.strerror or exc}"
              f"{f' ({exc.filename})' if exc.filename else ''}; free space or fix the folder, then resume with: "
              f"{resume_command(settings)}", file=sys.stderr)
        return 2
    if isinstance(exc, WritersFailed):
        print(f"{prog}: error: {exc}; resume with: {resume_command(settings)}", file=sys.stderr)
        return 2
    if isinstance(exc, SimulationDiverged):
        kept = ("The last good checkpoint is kept in this folder." if any(out.glob("checkpoint-*.npz"))
                else "It diverged before stage 2 began: there is no checkpoint to resume from.")
        (out / "DIVERGED.txt").write_text(f"{exc}\n{kept}\n")
        print(f"{prog}: {exc}", file=sys.stderr)
        return 3
    return None
