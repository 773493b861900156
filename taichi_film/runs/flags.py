"""The flags that several commands share, each declared here once: its name, type, default
and the help's common part.  A command adds the groups it takes; where its meaning differs
(what --quick previews, where --out defaults to) the command says that part."""
import argparse
from pathlib import Path

from .checkpoints import out_folder

__all__ = ["add_out", "add_quick", "add_progress", "add_sweep", "exit_if_points_failed", "add_backend", "add_folder",
           "SCHEDULER_HELP"]

#: what --scheduler takes
SCHEDULER_HELP = "Dask scheduler address, e.g. tcp://host:8786"


def add_out(parser, default: Path | None, where: str | None = None) -> None:
    """--out: the output folder (``default``, or None: the command decides, saying ``where``)."""
    text = where if where is not None else str(default)
    parser.add_argument("--out", type=out_folder, default=default, help=f"output folder (default {text})")


def add_quick(parser, what: str) -> None:
    """--quick: a preview, ``what`` says of what."""
    parser.add_argument("--quick", action="store_true", help=f"a preview: {what}")


def add_progress(parser) -> None:
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")


def add_sweep(parser, workers: str = "local processes (default: all cores)", scheduler: str = SCHEDULER_HELP,
              group: argparse._ArgumentGroup | None = None, default_workers: int | None = None) -> None:
    """--workers and --scheduler: where a sweep's points (or an ensemble's runs) go, ``workers``
    and ``scheduler`` their help; --point-timeout: how long one may run (checks.sweep)."""
    target = group or parser
    target.add_argument("--workers", type=int, default=default_workers, help=workers)
    target.add_argument("--scheduler", default=None, help=scheduler)
    target.add_argument("--point-timeout", type=float, default=None, metavar="SECONDS",
                        help="stop a point that runs longer than this (its worker is killed and replaced) and report it in "
                             "failed/, not retried (default: no limit)")


def exit_if_points_failed(parser, out: Path, keys) -> None:
    """Exit 1 with one line if any of the sweep's points (``keys``) in ``out`` failed: what
    finished is written by then, and a rerun runs the failed points again."""
    from ..studies.sweep import failures

    keys = list(keys)
    failed = failures(out, keys)
    if failed:
        parser.exit(1, f"{parser.prog}: {len(failed)} of {len(keys)} points failed (each one's report is in "
                       f"{Path(out) / 'failed'}/); the others are written; rerun the same command to run the "
                       "failed ones again\n")


def add_backend(parser, precision: str = "f32", arch: bool = True) -> None:
    """--arch (optional), --precision and --threads: Taichi's backend (imported here, not with
    this module: a command that only lists or measures starts no Taichi)."""
    from ..model import backend

    if arch:
        parser.add_argument("--arch", default="cpu", choices=sorted(backend.ARCHS), help="Taichi backend (default cpu)")
    parser.add_argument("--precision", default=precision, choices=sorted(backend.PRECISIONS),
                        help=f"float precision (default {precision})")
    parser.add_argument("--threads", type=int, default=None, help="CPU threads (default: all available)")


def add_folder(parser, resume: bool = True) -> None:
    """--overwrite and (optional) --resume: what happens to an output folder that exists."""
    parser.add_argument("--overwrite", action="store_true", help="replace an existing output folder")
    if resume:
        parser.add_argument("--resume", action="store_true",
                            help="continue the run in the output folder from its last checkpoint")
