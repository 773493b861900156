"""The run folder: what is in it, what --overwrite may remove, when --resume may go on.

A run folder is ours once a scene wrote its ``params.json`` (the record: parameters,
flags, versions, command line).  :func:`open_folder` makes the one decision a start
needs (a fresh folder, a checkpoint to resume from, or a run already complete),
after every check and before any file is written.
"""
from __future__ import annotations

import dataclasses
import json
import os
import shlex
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..model.params import CALIBRATED_F_MAX, CALIBRATION_REASON, DETACHMENT_CALIBRATION, PAPER_F_MAX
from .checkpoints import CheckpointError, latest_checkpoint
from .lock import LOCK_NAME, RunLock
from .settings import Settings, UsageError

__all__ = ["WORKFILES", "FINAL_FILES", "RunStart", "open_folder", "make_record", "is_our_run",
           "remove_run_files", "prepare_output", "versions", "check_resumable", "resume_command", "write_final_state"]

#: what a run leaves besides its outputs (removed by --overwrite)
WORKFILES = (".snapshots", "movie.partial.mp4", "DIVERGED.txt")
#: written at a run's very end: all four there (and its checkpoints valid) is a complete run
FINAL_FILES = ("final_state.npz", "movie.mp4", "panels.png", "metrics.png")
#: every file a delamination run writes, as patterns in its folder (recorded in params.json
#: as "writes": what --overwrite may remove)
RUN_FILES = ("params.json", "movie.mp4", "movie.partial.mp4", "metrics.csv", "metrics.png", "panels.png",
             "final_state.npz", ".final_state.tmp.npz", "DIVERGED.txt", "checkpoint-*.npz", ".checkpoint-*.npz.tmp",
             "frames/frame_*.png", ".snapshots/panel_*.png", "vtk/frame_*.vtu", "vtk/run.pvd",
             "final_state.vtu")
#: the record's entries a resumed run must share with the folder's
RESUME_KEYS = ("scene", "params", "size", "end_tau", "snapshots", "seed", "stage1", "random_seed", "precision",
               "frame_every", "metrics_every", "rest", "material", "vtk", "substrate_map", "adhesion", "disorder", "loading")


def versions() -> dict:
    """The versions a run records (and by which --overwrite knows a folder as ours)."""
    import taichi

    from .. import __version__

    return {"taichi_film": __version__, "taichi": ".".join(map(str, taichi.__version__)),
            "numpy": np.__version__, "python": sys.version.split()[0]}


def make_record(settings: Settings) -> dict:
    """params.json: everything needed to repeat the run."""
    s, p, options = settings, settings.params, settings.options
    return {
        "scene": s.scene.name, "figure": s.scene.figure, "params": dataclasses.asdict(p),
        "detachment": {"f_max": p.f_max, "f_max_printed": PAPER_F_MAX,
                       "factor": p.f_max / PAPER_F_MAX, "calibrated_factor": DETACHMENT_CALIBRATION,
                       "literal": options.literal, "calibrated": p.f_max == CALIBRATED_F_MAX,
                       "reason": CALIBRATION_REASON},
        "size": s.geometry.nx, "end_tau": s.end_tau,
        "snapshots": list(s.snapshots), "seed": dataclasses.asdict(s.scene.seed), "random_seed": options.seed,
        "stage1": dataclasses.asdict(s.scene.stage1), "arch": options.arch, "precision": s.precision,
        "frame_every": s.frame_every, "metrics_every": s.metrics_every, "fps": options.fps,
        "vtk": True if options.vtk else None, "z_range": list(s.z_range),
        "substrate_map": None if s.substrate is None else s.substrate.record(),
        "versions": versions(),
        "command": " ".join(shlex.quote(a) for a in sys.argv),
        "params_file": None if options.params_file is None else str(options.params_file),
        "rest": s.rest,
        "material": None if s.material is None else s.material.to_dict(),
        "units": None if s.units is None else s.units.to_dict(),
        # None: the paper's threshold (as every run before the cohesive law recorded it, by omission)
        "adhesion": None if s.cohesive is None else s.cohesive.record(),
        # None: a uniform interface (as every run before the disorder recorded it, by omission)
        "disorder": None if s.disorder is None else {**s.disorder.record(), "defects_drawn": len(s.defects)},
        "loading": None if s.loading is None else s.loading.record(),
        # None: the paper's rigid substrate (as every run before compliant ones recorded it, by omission)
        "substrate_model": None if s.compliance is None else {**s.compliance.record(), "roughness": s.roughness},
        "writes": list(RUN_FILES),
    }


@dataclass(frozen=True)
class RunStart:
    """How a run starts: from a checkpoint (path, header, arrays) or fresh (None)."""

    checkpoint: tuple | None
    complete: bool = False


def open_folder(settings: Settings, record: dict, lock: RunLock | None = None) -> RunStart:
    """Check the output folder against the flags, take its ``lock`` (refused if a live run
    holds it) and prepare it; UsageError if it cannot be used.  Nothing is removed or
    written before the lock is held."""
    out = settings.out
    if not settings.options.resume:
        check_target(out, settings.options.overwrite)
        if lock is not None:
            lock.acquire()
        prepare_output(out, settings.options.overwrite)
        (out / "params.json").write_text(json.dumps(record, indent=2, default=str))
        (out / ".snapshots").mkdir(exist_ok=True)
        return RunStart(None)
    if not (out / "params.json").exists():
        raise UsageError(f"cannot resume: there is no run in {str(out)!r} (no params.json); drop --resume")
    if lock is not None:
        lock.acquire()
    start = _resume_point(settings, record)
    if not start.complete:
        (out / ".snapshots").mkdir(exist_ok=True)
    return start


def _resume_point(settings: Settings, record: dict) -> RunStart:
    out = settings.out
    check_resumable(out, record)
    try:
        path, header, arrays, warnings = latest_checkpoint(out, check=lambda *c: _usable(settings, *c))
    except CheckpointError as exc:
        hint = "" if "--overwrite" in str(exc) else "; start again with --overwrite"
        raise UsageError(f"cannot resume: {exc}{hint}") from None
    for w in warnings:
        print(f"warning: {w}", file=sys.stderr)
    geometry = settings.geometry
    saved = dict(header["params"])
    if settings.loading is not None:  # the substrate's eps follows the schedule: the state's own is in it
        saved["eps"] = settings.params.eps
    if header["nx"] != geometry.nx or header["ny"] != geometry.ny or header["precision"] != settings.precision \
            or saved != dataclasses.asdict(settings.params):
        raise UsageError(f"cannot resume: {path.name} belongs to another run (lattice {header['nx']} x "
                         f"{header['ny']}, {header['precision']}); start again with --overwrite")
    complete = all((out / name).exists() for name in FINAL_FILES)
    return RunStart((path, header, arrays), complete=complete)


def _contents(out: Path) -> list[Path]:
    """What is in a folder, less the run's own lock."""
    return [p for p in out.iterdir() if p.name != LOCK_NAME] if out.is_dir() else []


def check_target(out: Path, overwrite: bool) -> None:
    """The checks of prepare_output that need no lock (they read only)."""
    if out.exists() and not out.is_dir():
        raise UsageError(f"--out={str(out)!r} is a file, not a folder")
    if _contents(out):
        if not overwrite:
            raise UsageError(f"the output folder {str(out)!r} exists and is not empty; "
                             "pass --overwrite to replace it or --out to choose another")
        if not is_our_run(out):
            raise UsageError(f"--overwrite: {str(out)!r} holds no run of taichi_film (no params.json written by "
                             "one), so nothing in it is removed; choose another --out, or empty it yourself")


def files_on_disk(out: Path) -> dict:
    """What the writers' counters count, as found in the folder: frames, metrics rows, snapshots."""
    rows = 0
    try:
        with open(out / "metrics.csv", newline="") as f:
            rows = max(sum(1 for line in f if line.strip()) - 1, 0)  # less the header
    except OSError:
        pass
    return {"frames": len(list((out / "frames").glob("frame_*.png"))), "rows": rows,
            "snapshots": len(list((out / ".snapshots").glob("panel_*.png")))}


WHAT = {"frames": "frames in frames/", "rows": "rows in metrics.csv", "snapshots": "snapshots in .snapshots/"}


def _usable(settings: Settings, path: Path, header: dict, arrays: dict) -> None:
    """A checkpoint this run may go on from: a state a run could have written, and no
    more frames, rows or snapshots counted than the folder still holds (those before a
    checkpoint cannot be made again from it; an older checkpoint may still do)."""
    from ..model.state_io import check_state_arrays

    try:
        check_state_arrays(arrays, header["nx"], header["ny"], header["precision"],
                           cohesive=settings.cohesive is not None,
                           compliant=None if settings.compliance is None else settings.compliance.normal)
    except ValueError as exc:
        raise CheckpointError(f"checkpoint {path.name}: {exc}") from None
    found = files_on_disk(settings.out)
    short = [f"counts {n} {WHAT[k]}, the folder holds {found[k]}"
             for k, n in header["extra"]["counters"].items() if k in found and n > found[k]]
    if short:
        raise CheckpointError(f"checkpoint {path.name} {'; '.join(short)}, and what came before a "
                              "checkpoint cannot be made again from it")


def prepare_output(out: Path, overwrite: bool, folders=("frames",)) -> None:
    """An empty output folder, or (``overwrite``) one of ours with the last run's files
    removed; with the sub-folders ``folders`` made."""
    check_target(out, overwrite)
    if _contents(out):
        remove_run_files(out)
        kept = sorted(p.name + ("/" if p.is_dir() else "") for p in _contents(out))
        if kept:
            print(f"--overwrite: kept what the run did not write: {', '.join(kept)}", file=sys.stderr)
    try:
        out.mkdir(parents=True, exist_ok=True)
        for folder in folders:
            (out / folder).mkdir(exist_ok=True)
    except OSError as exc:
        raise UsageError(f"cannot create the output folder {str(out)!r}: {exc.strerror}") from None


def is_our_run(out: Path) -> bool:
    """Whether ``out/params.json`` was written by a delamination scene of this package."""
    try:
        record = json.loads((out / "params.json").read_text())
    except (OSError, ValueError):
        return False
    return isinstance(record, dict) and "scene" in record and "taichi_film" in record.get("versions", {})


def remove_run_files(out: Path) -> None:
    """Remove what the run's params.json lists as written by it (``writes``: file
    patterns; a record without the list: :data:`RUN_FILES`), then its folders
    ``frames/`` and ``.snapshots/`` if nothing else is left in them; nothing else."""
    try:
        listed = json.loads((out / "params.json").read_text()).get("writes")
    except (OSError, ValueError, AttributeError):
        listed = None
    patterns = listed if isinstance(listed, list) and all(isinstance(x, str) for x in listed) else RUN_FILES
    for pattern in patterns:
        if ".." in Path(pattern).parts or Path(pattern).is_absolute():
            continue  # a record that points outside its folder is not followed
        for target in out.glob(pattern):
            if target.is_file() or target.is_symlink():
                target.unlink()
    for folder in ("frames", ".snapshots"):
        if (out / folder).is_dir() and not any((out / folder).iterdir()):
            (out / folder).rmdir()


def check_resumable(out: Path, record: dict) -> None:
    """A run folder that --resume may continue: same scene, parameters and flags."""
    try:
        old = json.loads((out / "params.json").read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise UsageError(f"cannot resume: {out}/params.json is missing or unreadable ({exc}); "
                         "start again with --overwrite")
    for key in RESUME_KEYS:
        new = json.loads(json.dumps(record[key], default=str))
        if old.get(key) != new:
            if isinstance(new, dict) and isinstance(old.get(key), dict):  # name the fields that differ
                diff = ", ".join(f"{key}.{k} = {old[key].get(k)!r} there, {new.get(k)!r} here"
                                 for k in sorted(set(new) | set(old[key])) if old[key].get(k) != new.get(k))
            else:
                diff = f"{key} = {old.get(key)!r} there, {new!r} here"
            raise UsageError(f"cannot resume: the run in {out} differs from these flags ({diff}); "
                             "repeat the original flags or start again with --overwrite")


def resume_command(settings: Settings) -> str:
    """The command line that resumes this run: the same flags, with --resume."""
    kept, skip = [], False
    for a in settings.argv:
        if skip:
            skip = False
        elif a in ("--out",):
            skip = True
        elif a not in ("--overwrite", "--resume") and not a.startswith("--out="):
            kept.append(a)
    return " ".join([settings.prog, "--resume", "--out", shlex.quote(str(settings.out))]
                    + [shlex.quote(a) for a in kept])


def write_final_state(path: Path, sim, params) -> None:
    """final_state.npz, written to a temporary file and renamed: never half a file."""
    tmp = path.with_name(".final_state.tmp.npz")
    try:
        with open(tmp, "wb") as f:
            np.savez_compressed(f, positions=sim.positions(), attached=sim.attached(), detached=sim.detached(),
                                heights=sim.heights(), tau=sim.tau, nx=sim.nx, ny=sim.ny,
                                params=json.dumps(dataclasses.asdict(params)), k_h=sim.k_h(), f_max=sim.f_max(),
                                node_energy=sim.node_energies(), damage=sim.damage(),
                                dissipated=sim.dissipated(),
                                **({"gamma": sim.gamma()} if sim.cohesive is not None else {}))
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
