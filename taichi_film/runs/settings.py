"""Flags and parameter files into one checked :class:`Settings`, before anything starts.

Everything a delamination run is asked to do is read and checked here: the scene's
flags (:func:`build_parser`), a ``--params`` file (:func:`read_param_file`) and the
rules between them (:func:`settings_from_args`).  A bad value raises
:class:`UsageError` with the parameter, its value and what is allowed; nothing on
disk has been touched by then.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..model import backend
from ..model.lattice import PeriodicBox
from ..model.params import CALIBRATED_F_MAX, CALIBRATION_REASON, PAPER_F_MAX, Params
from ..model.stepping import REST_DELTA
from ..studies.disorder import Disorder
from ..studies.loading import Schedule
from ..studies.protocol import Seed, Stage1
from . import checks
from .checks import UsageError
from .checkpoints import out_folder

__all__ = ["DelaminationScene", "Settings", "UsageError", "build_parser", "read_param_file", "rest_setting",
           "settings_from_args", "FULL_LATTICE_REASON", "OUTPUTS"]

#: What a delamination run holds per node and besides (measured: taichi_film.model.resources)
SCENE_BYTES_PER_NODE = {"f32": 1500, "f64": 1650}
SCENE_BASE_BYTES = 260 * 2**20

#: The largest --params file read (a parameter file is a few hundred bytes).
MAX_PARAM_FILE_BYTES = 1 << 16

OUTPUTS = ("params.json", "frames", "movie.mp4", "metrics.csv", "metrics.png", "panels.png", "final_state.npz")


PARAM_KEYS = tuple(f.name for f in dataclasses.fields(Params))
SEED_KEYS = ("length", "width", "angle", "centre", "height", "noise")
STAGE1_KEYS = ("check_steps", "tolerance", "max_steps")
MAP_KEYS = ("file", "f_max", "k_h", "resample", "gamma")
#: the [cohesive] table of --params: the fields of taichi_film.model.laws.cohesive.CohesiveLaw
COHESIVE_KEYS = ("gamma", "gamma_ii", "rule", "eta", "lam", "k_n", "shear_ratio")
#: [disorder] of --params (taichi_film.studies.disorder.Disorder) and the flags that give them
DISORDER_FLAGS = {"spread": "--disorder-spread", "length": "--disorder-length", "on": "--disorder-on",
                  "distribution": "--disorder-distribution", "defects": "--defects", "defect_size": "--defect-size"}
DISORDER_DESTS = {k: v[2:].replace("-", "_") for k, v in DISORDER_FLAGS.items()}
#: the flags of the cohesive law, by field
COHESIVE_FLAGS = {"gamma": "--gamma", "gamma_ii": "--gamma-ii", "rule": "--rule", "eta": "--eta", "lam": "--lam",
                  "k_n": "--k-n", "shear_ratio": "--shear-ratio"}


@dataclass(frozen=True)
class DelaminationScene:
    """What a delamination scene is: the paper's case and how to draw it."""

    name: str
    figure: str
    description: str
    #: the paper's values, with the calibrated f_max (params.CALIBRATED_F_MAX)
    params: Params
    snapshots: tuple            # the paper's snapshot times (tau)
    z_max: float                # top of the colour scale (l0)
    size: int = 300
    quick_size: int = 120
    quick_tau: float = 3000.0
    seed: Seed = field(default_factory=Seed)
    stage1: Stage1 = field(default_factory=Stage1)
    cmap: str = "viridis"
    #: skip the film at rest by default (--full-lattice / --rest-delta override it)
    skip_rest: bool = True
    #: a patterned substrate by default ({"file", "f_max", "k_h", "resample"}; --params and flags win)
    substrate_map: dict | None = None
    #: the cohesive law by default (a [cohesive] table: --params and flags win; --adhesion
    #: threshold runs the paper's law instead); None: the paper's threshold
    cohesive: dict | None = None
    #: a disordered interface by default (a [disorder] table: --params and flags win)
    disorder: dict | None = None
    #: eps(tau) by default (a [loading] table: --params and flags win)
    loading: dict | None = None

    @property
    def end_tau(self) -> float:
        return float(self.snapshots[-1])

    @property
    def literal_params(self) -> Params:
        """The paper's values as printed: ``params`` with f_max = 0.03 (``--literal``)."""
        return self.params.replace(f_max=PAPER_F_MAX)


def build_parser(scene: DelaminationScene, prog: str | None = None) -> argparse.ArgumentParser:
    """The scene's flags; ``prog`` is how the user called it (default ``python scenes/<name>.py``)."""
    p = scene.params
    calibration = ("\n\nDetachment force: " + CALIBRATION_REASON if p.f_max == CALIBRATED_F_MAX
                   else f"\n\nDetachment force: f_max = {p.f_max:g}.")
    parser = argparse.ArgumentParser(
        prog=prog or f"python scenes/{scene.name}.py",
        description=f"{scene.figure} of Jagla, PRB 75, 085405 (2007): {scene.description}\n\n"
                    f"Parameters (the paper's): eps = {p.eps:g}, k_h = {p.k_h:g}, k_b = {p.k_b:g}, "
                    f"nu = 1/3, {scene.size} x {scene.size} nodes, periodic; "
                    f"snapshots at tau = {', '.join(f'{t:g}' for t in scene.snapshots)}." + calibration,
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="Outputs in the output folder: " + ", ".join(OUTPUTS) + ".")
    parser.add_argument("--out", type=out_folder, default=None, help=f"output folder (default renders/{scene.name})")
    parser.add_argument("--size", type=int, default=None, help=f"nodes per side (even; default {scene.size})")
    parser.add_argument("--tau", type=float, default=None,
                        help=f"end time of stage 2 (default {scene.end_tau:g}); snapshots scale with it")
    parser.add_argument("--quick", action="store_true",
                        help=f"a preview: {scene.quick_size} x {scene.quick_size} nodes to tau = {scene.quick_tau:g} "
                             "(1-2 minutes on two cores)")
    parser.add_argument("--literal", "--paper", dest="literal", action="store_true",
                        help=f"the paper's f_max as printed, {PAPER_F_MAX:g}, instead of the calibrated "
                             f"{CALIBRATED_F_MAX:.5g} (--paper is the old name)")
    parser.add_argument("--params", type=Path, default=None, metavar="FILE",
                        help="a TOML or JSON file of parameters: any of " + ", ".join(PARAM_KEYS)
                             + " at the top level, and optional tables [seed] (" + ", ".join(SEED_KEYS)
                             + ") and [stage1] (" + ", ".join(STAGE1_KEYS) + "); flags given as well win")
    parser.add_argument("--eps", type=float, default=None, help=f"mismatch strain (default {p.eps:g})")
    parser.add_argument("--k-h", type=float, default=None, help=f"substrate spring k_h (default {p.k_h:g})")
    parser.add_argument("--f-max", type=float, default=None, help=f"detachment force (default {p.f_max:g})")
    parser.add_argument("--material", default=None, metavar="NAME_OR_FILE",
                        help="a film in physical units (taichi_film.materials: a shipped name, or a TOML file of "
                             "thickness, young_modulus, poisson_ratio, strain or stress, substrate_stiffness or "
                             "relaxation_length, adhesion_energy); sets eps, k_h, k_b, k_nu, f_max and draws in "
                             "micrometres; excludes --eps, --k-h, --f-max, --literal")
    parser.add_argument("--arch", default="cpu", choices=sorted(backend.ARCHS), help="Taichi backend (default cpu)")
    parser.add_argument("--precision", default="f32", choices=sorted(backend.PRECISIONS),
                        help="float precision (default f32)")
    parser.add_argument("--threads", type=int, default=None, help="CPU threads (default: all available)")
    parser.add_argument("--fps", type=float, default=12.0, help="movie frames per second (default 12)")
    parser.add_argument("--frame-every", type=float, default=None,
                        help="tau between frames (default: end time / 150)")
    parser.add_argument("--metrics-every", type=float, default=None,
                        help="tau between metrics rows (default: end time / 300)")
    parser.add_argument("--seed", type=int, default=1, help="random seed of the seed's perturbation (default 1)")
    parser.add_argument("--overwrite", action="store_true", help="replace an existing output folder")
    parser.add_argument("--resume", action="store_true",
                        help="continue the run in the output folder from its last checkpoint")
    parser.add_argument("--checkpoint-minutes", type=float, default=5.0,
                        help="wall time between checkpoints (default 5 minutes)")
    parser.add_argument("--checkpoint-every", type=float, default=None,
                        help="also checkpoint every this much tau")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    _add_rest_flags(parser, scene)
    return parser


def _add_skipping_flags(parser, scene: DelaminationScene) -> None:
    """The flags of skipping the film at rest."""
    default = (f"this scene's default: the film at rest is skipped (--rest-delta {REST_DELTA:g})"
               if scene.skip_rest else "this scene's default: the full lattice (" + FULL_LATTICE_REASON + ")")
    parser.add_argument("--full-lattice", action="store_true",
                        help="update every row of the lattice every step; " + default)
    parser.add_argument("--rest-delta", type=float, default=None, metavar="DELTA",
                        help=f"skip the film at rest: a tile of a row is at rest, and skipped until a tile "
                             f"within two rows and one tile moves, once no displacement in it changes by more "
                             f"than DELTA l0 in a step ({REST_DELTA:g} where the scene skips by default; 0: only "
                             f"tiles that would not change at all)")
    parser.add_argument("--skip-by", choices=SKIP_BY, default=None,
                        help="what is skipped at rest: 'tiles' (default) of L consecutive nodes of a row (L = 12 "
                             "at 300 nodes across), or whole 'rows' (the strided lanes' step, which skips only "
                             "rows none of whose nodes move: about 10 %% faster where everything moves, slower where a blister or network "
                             "leaves most of the rows it crosses at rest; docs/speed.md)")


def _add_rest_flags(parser, scene: DelaminationScene) -> None:
    """The flags of the substrate map, the adhesion law, the outputs' form, skipping the film at rest,
    ensembles, disorder and loading."""
    parser.add_argument("--substrate-map", default=None, metavar="FILE",
                        help="a greyscale PNG or a 2D .npy of values in [0, 1] over the periodic box, drawn onto "
                             "the lattice as per-node f_max (--map-f-max) and k_h (--map-k-h); also [substrate_map] "
                             "in --params (file, f_max, k_h, resample)")
    parser.add_argument("--map-f-max", type=float, nargs=2, default=None, metavar=("LO", "HI"),
                        help="f_max where the map is 0 and where it is 1 (set when stage 2 starts)")
    parser.add_argument("--map-k-h", type=float, nargs=2, default=None, metavar=("LO", "HI"),
                        help="k_h where the map is 0 and where it is 1")
    parser.add_argument("--map-gamma", type=float, nargs=2, default=None, metavar=("LO", "HI"),
                        help="Gamma_I where the map is 0 and where it is 1 (--adhesion cohesive: a toughness per "
                             "node, units of k_s as --gamma's; the other modes keep the law's proportion)")
    parser.add_argument("--map-resample", choices=("nearest", "bilinear"), default=None,
                        help="how the map is read at each node's anchor (default bilinear)")
    parser.add_argument("--adhesion", choices=("threshold", "cohesive"), default=None,
                        help="how the film holds to the substrate: 'threshold' (the paper's: a node detaches once "
                             "pulled up harder than f_max; the default) or 'cohesive' (an energy: springs k_h and "
                             "k_n that soften with damage so that separating a node takes Gamma times its area; "
                             "f_max is its peak opening force; taichi_film.model.laws.cohesive); also [cohesive] in "
                             "--params.")
    parser.add_argument("--gamma", type=float, default=None, metavar="G",
                        help="cohesive: Gamma_I, the work of separation per area in pure opening (units of k_s)")
    parser.add_argument("--gamma-ii", type=float, default=None, metavar="G",
                        help="cohesive: Gamma_II in pure shear (default --gamma: mode-independent; rule bk)")
    parser.add_argument("--rule", choices=("bk", "hs"), default=None,
                        help="cohesive: Gamma of the mode mixity, Benzeggagh-Kenane (bk, default; --eta) or "
                             "Hutchinson-Suo (hs; --lam)")
    parser.add_argument("--eta", type=float, default=None, help="cohesive, rule bk: the exponent (default 2)")
    parser.add_argument("--lam", type=float, default=None,
                        help="cohesive, rule hs: lambda in (0, 1] of Gamma_I [1 + tan^2((1 - lambda) psi)]")
    parser.add_argument("--k-n", type=float, default=None, metavar="K",
                        help="cohesive: the normal spring (default 10 k_s; at least 100 f_max / l0)")
    parser.add_argument("--shear-ratio", type=float, default=None, metavar="R",
                        help="cohesive: the shear strength over f_max (default 1)")
    parser.add_argument("--vtk", action="store_true",
                        help="also write each frame as vtk/frame_NNNNN.vtu (the film's triangles in 3D with height, "
                             "attached, k_h, f_max, node energy) and vtk/run.pvd (tau as time) for ParaView, and "
                             "final_state.vtu")
    parser.add_argument("--writers", choices=("auto", "process", "inline"), default="auto",
                        help="where the frames, metrics rows and snapshots are drawn and written: 'process' in a "
                             "worker process beside the step (the same files, byte for byte; the step does not wait "
                             "for them, but the worker needs a core of its own), 'inline' between steps, 'auto' "
                             "(default) a process where --threads leaves a core idle and the film has 200 x 200 "
                             "nodes or more, else inline")
    parser.add_argument("--z-max", type=float, default=None, metavar="Z",
                        help=f"top of the colour scale of height, l0 (default {scene.z_max:g})")
    _add_skipping_flags(parser, scene)
    _add_ensemble_flags(parser, scene)
    _add_disorder_flags(parser, scene)
    _add_loading_flags(parser, scene)


def _add_loading_flags(parser, scene) -> None:
    own = ("" if not scene.loading else " This scene's own: "
           + " ".join(f"{t:g}:{e:g}" for t, e in scene.loading["points"]) + ".")
    group = parser.add_argument_group(
        "loading", "a mismatch strain that changes in time (taichi_film.studies.loading; also [loading] in --params, "
                   "points = [[tau, eps], ...] and every): the substrate's lattice constant and the periodic box "
                   "follow eps(tau), the film is carried with them, and the energy check counts the load's work." + own)
    group.add_argument("--eps-schedule", nargs="+", default=None, metavar="TAU:EPS",
                       help="eps(tau) through these points, straight between them, constant after the last; the "
                            "first at tau 0 (the strain of stage 1); two at one tau: a jump. A ramp: 0:0.04 2e4:0.08; "
                            "a step: 0:0.05 5e3:0.05 5e3:0.06; a cycle: 0:0.04 1e4:0.07 2e4:0.04")
    group.add_argument("--eps-every", type=float, default=None, metavar="DT",
                       help="tau between the substrate's updates while eps changes (default 10)")


def _add_disorder_flags(parser, scene) -> None:
    from ..studies.disorder import DEFECT_LENGTHS, MAX_DENSITY, MAX_SPREAD, QUANTITIES

    own = scene.disorder or {}

    group = parser.add_argument_group(
        "disorder", "a random interface (taichi_film.studies.disorder), drawn from --seed; also [disorder] in "
                    "--params: a Gaussian random field of correlation length XI multiplies the quantities of "
                    "--disorder-on by factors of mean 1 and relative spread S; defects are detached seeds "
                    "scattered at random")
    group.add_argument("--disorder-spread", type=float, default=None, metavar="S",
                       help=f"the relative standard deviation of each disordered quantity (0 to {MAX_SPREAD:g}; "
                            f"default {own.get('spread', 0):g}" + ("" if own.get("spread") else ": none") + ")")
    group.add_argument("--disorder-length", type=float, default=None, metavar="XI",
                       help="the field's correlation length, l0: <g(x) g(x + r)> = exp(-r^2 / (2 XI^2)) (default 5)")
    group.add_argument("--disorder-on", nargs="+", choices=QUANTITIES, default=None, metavar="Q",
                       help="what the field acts on: " + ", ".join(QUANTITIES) + " (default f_max; gamma needs "
                            "--adhesion cohesive)")
    group.add_argument("--disorder-distribution", choices=("lognormal", "normal"), default=None,
                       help="the factors' distribution: lognormal (default, always positive) or normal "
                            "(1 + S g; a spread that would make it negative somewhere is refused)")
    group.add_argument("--defects", type=float, default=None, metavar="DENSITY",
                       help=f"pre-existing defects per l0^2 (a Poisson number; at most {MAX_DENSITY:g}; default "
                            f"{own.get('defects', 0):g}): detached rectangles a third as wide as long, at random places "
                            "and angles")
    group.add_argument("--defect-size", type=float, nargs=2, default=None, metavar=("MIN", "MAX"),
                       help=f"the defects' lengths, uniform from MIN to MAX l0 ({DEFECT_LENGTHS[0]:g} to "
                            f"{DEFECT_LENGTHS[1]:g}; default 4 10)")


def _add_ensemble_flags(parser, scene) -> None:
    ensemble = parser.add_argument_group(
        "ensembles", "the same run for several random seeds (taichi_film.runs.ensemble): the seed draws the seed "
                     "blister's height noise (Seed.noise); each run in OUT/seed_<k>/, resumable, and the mean, "
                     "spread and 95 % interval of every measure in OUT/ensemble.csv and ensemble.png")
    ensemble.add_argument("--seeds", type=int, nargs="+", default=None, metavar="N",
                          help="one number N: the seeds 1..N; several: those seeds (--out default "
                               f"renders/{scene.name}_seeds)")
    ensemble.add_argument("--workers", type=int, default=None,
                          help="--seeds: runs at once on this machine (default: as many as cores, at most one "
                               "per seed; the threads are shared among them)")
    ensemble.add_argument("--scheduler", default=None, help="--seeds: a Dask scheduler's address, e.g. "
                                                            "tcp://host:8786, instead of local processes")


#: Why Figs. 6 and 8 run the full lattice by default (measured at 300^2, docs/speed.md "Skipping
#: the film at rest").
FULL_LATTICE_REASON = ("the network soon covers every row, so skipping saves nothing, and it changes "
                       "the network's details: at 300^2 the final detached masks had an intersection "
                       "over union of 0.73-0.81 with the full lattice's")


#: Values of --skip-by: the Simulation layout each selects.
SKIP_BY = ("tiles", "rows")


def rest_setting(scene: DelaminationScene, args) -> dict:
    """What params.json records of skipping the film at rest: whether, the tolerance and
    what is skipped (``skip_by``: tiles, or rows as before the tiles)."""
    by = args.skip_by or "tiles"
    if args.rest_delta is not None:
        return {"skipping": True, "rest_delta": args.rest_delta, "skip_by": by}
    if args.full_lattice or not scene.skip_rest:
        return {"skipping": False, "rest_delta": None}
    return {"skipping": True, "rest_delta": REST_DELTA, "skip_by": by}



def read_param_file(path: Path) -> tuple[dict, dict, dict]:
    """(parameter, seed and stage-1 changes) of a TOML or JSON parameter file (its
    [substrate_map] table: :func:`read_param_tables`)."""
    found = read_param_tables(path)
    return found["params"], found["seed"], found["stage1"]


def _read_text(path: Path) -> str:
    """The text of a regular file of sane size (a FIFO or a device would block or never end)."""
    try:
        if not path.is_file():
            raise OSError("not a regular file" if path.exists() else "no such file")
        if path.stat().st_size > MAX_PARAM_FILE_BYTES:
            raise OSError(f"{path.stat().st_size} bytes; a parameter file has at most {MAX_PARAM_FILE_BYTES}")
        return path.read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise ValueError(f"--params {str(path)!r}: cannot read it ({exc})") from None


def _tuples(value):
    """TOML's lists as tuples, nested ones too (a schedule's points)."""
    return tuple(_tuples(v) for v in value) if isinstance(value, list) else value


def read_param_tables(path: Path) -> dict:
    """{"params", "seed", "stage1", "substrate_map", "cohesive", "disorder"} changes of a TOML or JSON parameter file
    (a substrate map's file relative to the parameter file's folder).

    Raises ValueError naming the file and the offending key for an unreadable file,
    an unknown key, a table that is not a table, or a value of the wrong type or out
    of range (the last two checked by building the objects).
    """
    path = Path(path)
    text = _read_text(path)
    try:
        if path.suffix.lower() == ".json":
            data = json.loads(text)
        else:
            import tomllib
            data = tomllib.loads(text)
    except ValueError as exc:  # JSONDecodeError and TOMLDecodeError
        kind = "JSON" if path.suffix.lower() == ".json" else "TOML"
        raise ValueError(f"--params {str(path)!r} is not valid {kind}: {exc}") from None
    if not isinstance(data, dict):
        raise ValueError(f"--params {str(path)!r} must hold a table of keys, not {type(data).__name__}")
    tables = {"seed": SEED_KEYS, "stage1": STAGE1_KEYS, "substrate_map": MAP_KEYS, "cohesive": COHESIVE_KEYS,
              "disorder": tuple(DISORDER_FLAGS), "loading": ("points", "every")}
    found = {"params": {}, "seed": {}, "stage1": {}, "substrate_map": {}, "cohesive": {}, "disorder": {},
             "loading": {}}
    for key, value in data.items():
        if key in tables:
            if not isinstance(value, dict):
                raise ValueError(f"--params {str(path)!r}: {key} must be a table ([{key}]), not {value!r}")
            for sub, v in value.items():
                if sub not in tables[key]:
                    raise ValueError(f"--params {str(path)!r}: unknown key {key}.{sub}; "
                                     f"allowed in [{key}]: {', '.join(tables[key])}")
                found[key][sub] = _tuples(v)
        elif key in PARAM_KEYS:
            found["params"][key] = value
        else:
            raise ValueError(f"--params {str(path)!r}: unknown key {key!r}; allowed: {', '.join(PARAM_KEYS)}, "
                             "[seed], [stage1], [substrate_map], [cohesive], [disorder], [loading]")
    if "file" in found["substrate_map"]:
        found["substrate_map"]["file"] = str(path.parent / str(found["substrate_map"]["file"]))
    try:
        Params().replace(**found["params"])
        Seed(**found["seed"])
        Stage1(**found["stage1"])
        Disorder(**found["disorder"])
        if found["loading"]:
            Schedule(**found["loading"])
    except (ValueError, TypeError) as exc:
        raise ValueError(f"--params {str(path)!r}: {exc}") from None
    return found


@dataclass(frozen=True)
class Settings:
    """A delamination run as asked for, checked: what every other part of a run reads."""

    scene: DelaminationScene
    args: argparse.Namespace          # the parsed flags (threads, fps, checkpoint timing, ...)
    argv: tuple                       # the command line after the program name
    prog: str
    params: Params
    geometry: PeriodicBox
    end_tau: float
    snapshots: tuple
    frame_every: float
    metrics_every: float
    precision: str
    out: Path
    material: object = None           # taichi_film.materials.Material, when --material was given
    units: object = None              # its taichi_film.materials.Units
    substrate: object = None          # taichi_film.studies.substrate.SubstrateMap of --substrate-map
    substrate_arrays: dict = None     # its per-node f_max and k_h
    cohesive: object = None           # taichi_film.model.laws.cohesive.CohesiveLaw of --adhesion cohesive, or None
    disorder: object = None           # taichi_film.studies.disorder.Disorder, or None
    defects: tuple = ()               # its pre-existing defects (Seeds), detached with the scene's seed
    loading: object = None            # taichi_film.studies.loading.Schedule of eps(tau), or None

    @property
    def scale(self):
        """The maps' physical scale (render.PhysicalScale), or None in the model's units."""
        if self.units is None:
            return None
        from ..model.lattice import box_size
        from ..render.figures import PhysicalScale

        n = self.geometry.nx
        return PhysicalScale(self.units.length, tuple(box_size(n, n, self.params.substrate_spacing)))

    @property
    def rest(self) -> dict:
        return rest_setting(self.scene, self.args)

    @property
    def z_range(self) -> tuple:
        if self.args.z_max is not None:
            return (0.0, self.args.z_max)
        # heights in l0 go as sqrt(eps) times the width, sqrt(k_b / eps): as sqrt(k_b)
        return (0.0, self.scene.z_max * math.sqrt(self.params.k_b / self.scene.params.k_b))

    @property
    def material_note(self) -> str | None:
        """What --material made of the scene: the lattice, the time scale, the plate estimates."""
        if self.material is None:
            return None
        m = self.material
        return (f"--material {m.name}: l0 = {self.units.length * 1e9:.4g} nm (k_b/(k_s l0^2) = {m.kb_ratio:.3g}), "
                f"eps = {m.mismatch_strain:.3g}, times x{m.time_scale(self.scene.params):.3g} of {self.scene.figure}'s; "
                f"plate estimates: {m.plate_summary()}")

    @property
    def title(self) -> str:
        grey = "" if self.substrate is None else f"; grey: {Path(self.substrate.file).name}"
        if self.material is not None:
            m = self.material
            return (f"{self.scene.figure}: {m.name}, {m.thickness * 1e9:.3g} nm, "
                    f"{m.biaxial_stress / 1e9:.3g} GPa, {m.adhesion_energy:.3g} J/m2{grey}")
        law = "" if self.cohesive is None else f", cohesive Gamma={self.cohesive.gamma:g}"
        eps = (f"eps={self.params.eps:g}" if self.loading is None else
               "eps(tau): " + " -> ".join(f"{e:g}" for _, e in self.loading.points) + f" by tau={self.loading.points[-1][0]:g}")
        rough = "" if self.disorder is None or not self.disorder.active else (
            f", disorder {self.disorder.spread:g}" + (f" + {len(self.defects)} defects" if self.defects else ""))
        return f"{self.scene.figure}: {eps}, k_h={self.params.k_h:g}{law}{rough}{grey}"


def _check_flags(args) -> None:
    """The rules between flags that need no parameters."""
    if args.resume and args.overwrite:
        raise UsageError("--resume and --overwrite exclude each other")
    if not args.checkpoint_minutes > 0:
        raise UsageError(f"--checkpoint-minutes={args.checkpoint_minutes!r} is out of range: a positive number")
    if args.checkpoint_every is not None and not args.checkpoint_every > 0:
        raise UsageError(f"--checkpoint-every={args.checkpoint_every!r} is out of range: a positive number")
    checks.threads("--threads", args.threads)
    if args.z_max is not None and not (math.isfinite(args.z_max) and args.z_max > 0):
        raise UsageError(f"--z-max={args.z_max!r} is out of range: a positive number (l0)")
    checks.seed("--seed", args.seed)
    if args.rest_delta is not None:
        if args.full_lattice:
            raise UsageError("--rest-delta and --full-lattice exclude each other")
        if not (math.isfinite(args.rest_delta) and args.rest_delta >= 0):
            raise UsageError(f"--rest-delta={args.rest_delta!r} is out of range: a finite number >= 0 (l0)")
        checks.at_most("--rest-delta", args.rest_delta, 1.0, "no step moves a node by a lattice constant: "
                       "above it every row would count as at rest from the first step")
    if args.skip_by is not None and args.full_lattice:
        raise UsageError("--skip-by and --full-lattice exclude each other: --skip-by says what is skipped at rest")
    checks.at_most("--fps", args.fps, checks.MAX_FPS, "no player shows more")


def _with_param_file(scene: DelaminationScene, args) -> tuple[DelaminationScene, dict, dict, dict]:
    """The scene with the seed and stage-1 changes of ``--params``, its parameter changes,
    its [substrate_map], [cohesive] and [disorder] tables (and [loading] in file_changes'
    key "_loading")."""
    if args.params is None:
        return scene, {}, {}, {}, {}
    try:
        found = read_param_tables(args.params)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    return (dataclasses.replace(scene, seed=dataclasses.replace(scene.seed, **found["seed"]),
                                stage1=dataclasses.replace(scene.stage1, **found["stage1"])),
            {**found["params"], **({"_loading": found["loading"]} if found["loading"] else {})},
            found["substrate_map"], found["cohesive"], found["disorder"])


def _substrate(args, table: dict, params: Params, size: int, scene_map: dict | None = None):
    """(the substrate map, its per-node arrays) of the flags and the [substrate_map]
    table (flags win), read and resampled here, before anything is written."""
    given = {"file": args.substrate_map, "f_max": args.map_f_max, "k_h": args.map_k_h,
             "resample": args.map_resample, "gamma": args.map_gamma}
    spec = {**(scene_map or {}), **table, **{k: v for k, v in given.items() if v is not None}}
    if not spec:
        return None, {}
    if "file" not in spec:
        raise UsageError("--map-f-max, --map-k-h, --map-gamma and --map-resample need --substrate-map FILE")
    from ..model.lattice import box_size, reference_positions
    from ..studies.substrate import SubstrateMap

    for key, flag in (("f_max", "--map-f-max"), ("k_h", "--map-k-h"), ("gamma", "--map-gamma"),
                      ("resample", "--map-resample")):
        if key in spec:  # name what gave the value: the flag, or the [substrate_map] table of --params
            where = flag if given[key] is not None else f"[substrate_map] {key}"
            try:
                alone = SubstrateMap(file=spec["file"], **{"f_max": (0.0, 0.0), key: spec[key]})
            except (ValueError, TypeError) as exc:
                raise UsageError(f"{where}: {exc}") from None
            if key == "k_h":
                for end in alone.k_h:
                    checks.k_h(where, end, params.k_s)
    try:
        substrate = SubstrateMap(**spec)
        spacing = params.substrate_spacing
        anchors, box = reference_positions(size, size, spacing), box_size(size, size, spacing)
        arrays = {**substrate.arrays(anchors, box), "map": substrate.values(anchors, box)}
    except (ValueError, TypeError) as exc:
        raise UsageError(str(exc)) from None
    return substrate, arrays  # "map": the map's values, drawn in greys on the attached film


def _cohesive(args, table: dict, params: Params, substrate_arrays: dict, material=None, units=None):
    """The cohesive law of --adhesion cohesive, its flags and the [cohesive] table of
    --params (flags win), checked against the run's f_max and k_h; None for the threshold
    law (whose flags and table must then be absent).  With --material, Gamma (and Gamma_II
    or lambda where the film gives them) are the film's, in the model's units (no
    calibration), unless the flags give them."""
    from ..model.laws.cohesive import CohesiveLaw

    given = {k: getattr(args, k) for k in COHESIVE_FLAGS if getattr(args, k) is not None}
    if material is not None and args.adhesion == "cohesive":  # the film's own law, under the flags
        spec = material.cohesive_spec(units)
        shear = ("gamma_ii", "rule", "lam", "eta")
        if any(k in given for k in shear):  # the flags' shear part wins over the film's
            spec = {"gamma": spec["gamma"]}
        elif len(spec) > 1:  # the film's shear part replaces a scene's own
            table = {k: v for k, v in table.items() if k not in shear}
        given = {**spec, **given}
    adhesion = args.adhesion or ("cohesive" if table else "threshold")
    if adhesion == "threshold" and "gamma" in substrate_arrays:
        raise UsageError("--map-gamma (a substrate map's Gamma) is the cohesive law's: give --adhesion cohesive")
    if adhesion == "threshold":
        if given:
            name, value = next(iter(given.items()))
            raise UsageError(f"{COHESIVE_FLAGS[name]}={value!r} is the cohesive law's: give --adhesion cohesive")
        if table:
            raise UsageError("--adhesion threshold excludes the [cohesive] table of --params")
        return None
    spec = {**table, **given}
    if "gamma" not in spec:
        raise UsageError("--adhesion cohesive needs --gamma G (Gamma_I, the work of separation per area, units of "
                         "k_s), gamma in the [cohesive] table of --params, or a --material")
    try:
        law = CohesiveLaw(**spec)
    except (ValueError, TypeError) as exc:
        where = "--params [cohesive]" if table and not given else "--adhesion cohesive"
        raise UsageError(f"{where}: {exc}") from None
    f_max = substrate_arrays.get("f_max")
    k_h = substrate_arrays.get("k_h")
    worst_f = params.f_max if f_max is None else float(np.max(f_max[np.isfinite(f_max)], initial=params.f_max))
    worst_k = params.k_h if k_h is None else float(np.min(k_h[k_h > 0], initial=params.k_h))
    try:
        law.check(worst_f, worst_k, params.l0)
    except ValueError as exc:
        raise UsageError(f"--adhesion cohesive: {exc}") from None
    _check_gamma_map(law, substrate_arrays, params, "--map-gamma")
    return law


def _check_gamma_map(law, substrate_arrays: dict, params: Params, where: str) -> None:
    """Each node's Gamma (a map's, or a disorder's) against the onset energy at its f_max and k_h."""
    gamma = substrate_arrays.get("gamma")
    if gamma is None:
        return
    f_max, k_h = substrate_arrays.get("f_max"), substrate_arrays.get("k_h")
    f = np.full(gamma.shape, params.f_max) if f_max is None else f_max
    k = np.full(gamma.shape, params.k_h) if k_h is None else k_h
    live = np.isfinite(f) & (f > 0)
    need = law.snap_ratio(f[live], k[live], params.l0) * law.gamma / gamma[live]
    if need.size and need.max() >= 1.0:
        worst = int(np.argmax(need))
        raise UsageError(f"{where}: Gamma = {gamma[live][worst]:.4g} on the map would snap at its f_max = "
                         f"{f[live][worst]:.4g} and k_h = {k[live][worst]:.4g}; the map's Gamma must be >= "
                         f"{gamma[live][worst] * need[worst] * 1.0001:.4g} there")


def _loaded_params(scene, args, file_changes: dict, params, loading, material, end_tau: float) -> Params:
    """The run's Params (a material's, or the scene's with the changes; eps: the schedule's
    start), and a schedule's every strain checked against the time step."""
    try:
        params = params or _params(scene, args, {**file_changes, **({"eps": loading.start} if loading else {})})
        if loading is not None:
            from ..model.integrators import check_time_step

            for _, e in loading.points:
                check_time_step(params.replace(eps=e))
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    if loading is not None and material is not None:
        raise UsageError("--eps-schedule changes the mismatch strain that --material fixes: give one of them")
    if loading is not None:
        try:
            loading.times(end_tau)
        except ValueError as exc:
            raise UsageError(f"--eps-every: {exc}") from None
    return params


def _interface(args, scene, params: Params, size: int, cohesive_table: dict, disorder_table: dict,
               substrate_arrays: dict, material, units):
    """(the cohesive law, the disorder, its defects, the per-node arrays with the disorder in
    them): the interface of the run, the scene's own cohesive law under --params' and the flags'."""
    if scene.cohesive and args.adhesion != "threshold":
        base = dict(scene.cohesive)
        rule = args.rule or cohesive_table.get("rule")
        if rule is not None and rule != base.get("rule", "bk"):  # another rule: the scene's own constants go
            for key in ("lam", "eta", "gamma_ii"):
                base.pop(key, None)
        cohesive_table = {**base, **cohesive_table}
    disorder, field = _disorder(args, {**(scene.disorder or {}), **disorder_table}, params, size)
    substrate_arrays = _disordered(disorder, field, params, substrate_arrays, ("f_max", "k_h"))
    cohesive = _cohesive(args, cohesive_table, params, substrate_arrays, material, units)
    defects = _defects(disorder, scene, params, size, args.seed)
    if disorder is not None and "gamma" in disorder.on:
        substrate_arrays = _disordered(disorder, field, params, substrate_arrays, ("gamma",), cohesive)
        _check_gamma_map(cohesive, substrate_arrays, params, "--disorder-on gamma")
    return cohesive, disorder, defects, substrate_arrays


def _loading(args, table: dict, file_changes: dict):
    """The Schedule of --eps-schedule and --eps-every (or [loading]; flags win), or None."""
    from ..studies.loading import parse_points

    if args.eps_schedule is None and not table:
        if args.eps_every is not None:
            raise UsageError(f"--eps-every={args.eps_every!r} is --eps-schedule's: give --eps-schedule with it")
        return None
    try:
        spec = dict(table)
        if args.eps_schedule is not None:
            spec["points"] = parse_points(args.eps_schedule)
        if args.eps_every is not None:
            spec["every"] = args.eps_every
        if "points" not in spec:
            raise ValueError("[loading] needs points = [[tau, eps], ...]")
        schedule = Schedule(**spec)
    except (ValueError, TypeError) as exc:
        where = "--eps-every" if args.eps_every is not None and "every" in str(exc) else (
            "--eps-schedule" if args.eps_schedule is not None else "--params [loading]")
        raise UsageError(f"{where}: {exc}") from None
    if args.eps is not None or "eps" in file_changes:
        raise UsageError(f"--eps={args.eps!r} and --eps-schedule exclude each other: the schedule's first point "
                         "is the strain" if args.eps is not None else
                         "--params eps and a schedule exclude each other: the schedule's first point is the strain")
    return schedule


def _disorder(args, table: dict, params: Params, size: int):
    """(the Disorder of the flags and the [disorder] table (flags win), its field of factors
    per node or None); (None, None) without one."""
    given = {k: getattr(args, DISORDER_DESTS[k]) for k in DISORDER_FLAGS}
    given = {k: (tuple(v) if isinstance(v, list) else v) for k, v in given.items() if v is not None}
    spec = {**table, **given}
    if not spec:
        return None, None
    try:
        disorder = Disorder(**spec)
    except (ValueError, TypeError) as exc:
        key = str(exc).split("=")[0].split()[0]
        flag = DISORDER_FLAGS.get(key, "[disorder]") if key in given else f"--params [disorder] {key}"
        raise UsageError(f"{flag}: {exc}") from None
    if disorder.spread > 0 and disorder.length > 0.5 * size * params.substrate_spacing:
        raise UsageError(f"{DISORDER_FLAGS['length']}={disorder.length!r} is out of range: at most half the box "
                         f"({0.5 * size * params.substrate_spacing:.4g} l0), or the field is one lump")
    if disorder.spread <= 0:
        return disorder, None
    from ..model.lattice import box_size, reference_positions
    from ..studies.disorder import factors, gaussian_field, rng_of

    spacing = params.substrate_spacing
    g = gaussian_field(reference_positions(size, size, spacing), box_size(size, size, spacing), disorder.length,
                       rng_of(args.seed), spacing)
    if disorder.distribution == "normal" and np.min(1.0 + disorder.spread * g) < 0:
        raise UsageError(f"{DISORDER_FLAGS['spread']}={disorder.spread!r} is out of range with the normal distribution: "
                         f"1 + S g falls to {np.min(1.0 + disorder.spread * g):.3g} on this field, a negative "
                         f"{', '.join(disorder.on)}; use S <= {0.99 / -np.min(g):.3g} or the lognormal distribution")
    return disorder, factors(g, disorder.spread, disorder.distribution)


def _disordered(disorder, field, params: Params, arrays: dict, quantities, law=None) -> dict:
    """The substrate's per-node arrays with the disorder's factors on ``quantities`` (a map's
    values, or the run's own, times the field)."""
    if disorder is None or field is None:
        return arrays
    out = dict(arrays)
    for q in quantities:
        if q not in disorder.on:
            continue
        if q == "gamma" and law is None:
            raise UsageError("--disorder-on gamma is the cohesive law's Gamma: give --adhesion cohesive")
        base = arrays.get(q, law.gamma if q == "gamma" else getattr(params, q))
        out[q] = np.asarray(base, dtype=float) * field
    return out


def _defects(disorder, scene, params: Params, size: int, seed: int) -> tuple:
    """The disorder's defects (Seeds like the scene's), drawn from their own stream of the run's
    seed; each must detach a node and all of them leave the film attached somewhere."""
    if disorder is None or disorder.defects <= 0:
        return ()
    from ..model.lattice import box_size, reference_positions
    from ..studies.disorder import defect_seeds, rng_of

    spacing = params.substrate_spacing
    anchors, box = reference_positions(size, size, spacing), box_size(size, size, spacing)
    found = [d for d in defect_seeds(disorder, box, rng_of(seed, stream=1), scene.seed) if d.mask(anchors, box).any()]
    union = scene.seed.mask(anchors, box)
    for d in found:
        union |= d.mask(anchors, box)
    if union.all():
        raise UsageError(f"--defects={disorder.defects!r}: the defects and the seed cover the whole lattice; "
                         "use fewer or smaller ones")
    return tuple(found)


def _material(args, file_changes: dict, scene: DelaminationScene):
    """(material, its params, its units) of --material, or Nones; UsageError if it cannot be used.
    A material that fixes no lattice constant runs on the lattice of
    ``Material.on_lattice_of(scene.params)``: its blisters as many l0 wide as the scene's."""
    if args.material is None:
        return None, None, None
    from ..materials import load

    given = [flag for flag, v in (("--eps", args.eps), ("--k-h", args.k_h), ("--f-max", args.f_max),
                                  ("--literal", args.literal or None)) if v is not None]
    given += [f"--params {k}" for k in file_changes]
    if given:
        raise UsageError(f"--material sets the film's parameters: it excludes {', '.join(given)}")
    try:
        material = load(args.material)
        if material.lattice_constant is None:
            material = material.on_lattice_of(scene.params)
        params, units = material.to_params()
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    peak = material.cohesive_f_max(units)
    if peak is not None and args.adhesion == "cohesive":  # the law's peak force: the film's strength
        params = params.replace(f_max=peak)
    return material, params, units


def _params(scene: DelaminationScene, args, file_changes: dict) -> Params:
    from ..model.integrators import check_time_step

    changes = dict(file_changes)
    changes.update({k: v for k, v in (("eps", args.eps), ("k_h", args.k_h), ("f_max", args.f_max)) if v is not None})
    params = (scene.literal_params if args.literal else scene.params).replace(**changes)
    if args.k_h is not None:
        checks.k_h("--k-h", args.k_h, params.k_s)
    check_scales(params, "--params " if file_changes else "")
    check_time_step(params)
    return params


#: The range of k_s and l0 (the units of force and length) a run accepts: f32 fields hold
#: forces ~ k_s l0 and energies ~ k_s l0^2, which beyond it overflow or lose their digits.
UNIT_RANGE = (1e-6, 1e6)


def check_scales(params: Params, where: str = "") -> None:
    """k_s and l0 within :data:`UNIT_RANGE`, k_h at most checks.MAX_K_H k_s."""
    lo, hi = UNIT_RANGE
    for name in ("k_s", "l0"):
        value = getattr(params, name)
        if not lo <= value <= hi:
            raise UsageError(f"{where}{name}={value!r} is out of range: {lo:g} to {hi:g} (the unit of "
                             f"{'force' if name == 'k_s' else 'length'}; f32 fields overflow beyond it)")
    checks.k_h(f"{where}k_h", params.k_h, params.k_s)


#: the most frames and metrics rows a run may ask for (a frame is a PNG of tens to
#: hundreds of kB; a row costs a labelling of the lattice)
MAX_FRAMES = 20_000
MAX_ROWS = 200_000


def _check_outputs(size: int, end_tau: float, frame_every: float, metrics_every: float) -> None:
    for flag, every, most, what in (("--frame-every", frame_every, MAX_FRAMES, "frames"),
                                    ("--metrics-every", metrics_every, MAX_ROWS, "metrics rows")):
        checks.at_most(flag, every, end_tau, f"the run's end time: a longer interval gives no {what} after tau = 0")
        count = math.floor(end_tau / every + 1e-9) + 1
        if count > most:
            raise UsageError(f"{flag}={every!r} asks for {count:,} {what} to tau = {end_tau:g}; at most {most:,} "
                             f"(use {flag} {end_tau / (most - 1):.3g} or more)")


def _check_seed(seed, params: Params, size: int) -> None:
    """The seed must detach some nodes and not all: built here on the lattice's anchors,
    as stage 1 will build it."""
    from ..model.lattice import box_size, reference_positions

    spacing = params.substrate_spacing
    mask = seed.mask(reference_positions(size, size, spacing), box_size(size, size, spacing))
    where = f"(length {seed.length:g}, width {seed.width:g}, centre {tuple(seed.centre)})"
    if not mask.any():
        raise UsageError(f"the seed covers no node of the {size} x {size} lattice {where}: make it larger")
    if mask.all():
        raise UsageError(f"the seed covers the whole {size} x {size} lattice {where}: make it smaller")


def _check_memory(size: int, precision: str) -> None:
    from ..model.resources import available_memory, check_fits

    per_node = SCENE_BYTES_PER_NODE[precision]
    largest = int(math.sqrt(max(available_memory() - SCENE_BASE_BYTES, 0) / per_node)) // 2 * 2
    try:
        check_fits(f"--size={size} ({precision})", size * size, per_node, SCENE_BASE_BYTES,
                   hint=f"the largest --size that fits is about {largest}")
    except ValueError as exc:
        raise UsageError(str(exc)) from None


def settings_from_args(scene: DelaminationScene, args, argv=(), prog: str | None = None) -> Settings:
    """Check the parsed flags of ``scene`` and resolve every default; UsageError if any is bad."""
    _check_flags(args)
    scene, file_changes, map_table, cohesive_table, disorder_table = _with_param_file(scene, args)
    loading = _loading(args, {**(scene.loading or {}), **file_changes.pop("_loading", {})}, file_changes)
    size = args.size if args.size is not None else (scene.quick_size if args.quick else scene.size)
    material, params, units = _material(args, file_changes, scene)
    # a material's blisters grow material.time_scale times slower than the scene's: its times scale
    end_tau = args.tau if args.tau is not None else (
        (scene.quick_tau if args.quick else scene.end_tau) * (1.0 if material is None else material.time_scale(scene.params)))
    if not (isinstance(end_tau, float) and math.isfinite(end_tau) and end_tau > 0):
        raise UsageError(f"--tau={end_tau!r} is out of range: a positive number")
    if max(scene.seed.length, scene.seed.width) > 0.5 * size:
        need = int(2 * max(scene.seed.length, scene.seed.width)) + 2
        raise UsageError(f"--size={size} is too small for the seed (length={scene.seed.length:g}, "
                         f"width={scene.seed.width:g} l0): "
                         + (f"use at least {need}" if need <= 100_000 else "make the seed smaller"))
    try:
        geometry = PeriodicBox(size, size)
    except ValueError as exc:
        raise UsageError(f"--size={size}: {exc}") from None
    params = _loaded_params(scene, args, file_changes, params, loading, material, end_tau)
    checks.steps_of("--tau", end_tau, params.dtau)
    if args.z_max is not None:
        checks.at_most("--z-max", args.z_max, size, "a film of --size nodes never rises higher than its side")
    _check_memory(size, args.precision)
    _check_seed(scene.seed, params, size)
    substrate, substrate_arrays = _substrate(args, map_table, params, size, scene.substrate_map)
    cohesive, disorder, defects, substrate_arrays = _interface(args, scene, params, size, cohesive_table,
                                                               disorder_table, substrate_arrays, material, units)
    # "is None", not "or": --frame-every 0 is refused below rather than read as the default
    frame_every = args.frame_every if args.frame_every is not None else end_tau / 150
    metrics_every = args.metrics_every if args.metrics_every is not None else end_tau / 300
    for name, value in (("--frame-every", frame_every), ("--metrics-every", metrics_every), ("--fps", args.fps)):
        checks.positive(name, value)
    _check_outputs(size, end_tau, frame_every, metrics_every)
    scale = end_tau / scene.end_tau
    return Settings(scene=scene, args=args, argv=tuple(argv), prog=prog or f"python scenes/{scene.name}.py",
                    params=params, geometry=geometry, end_tau=end_tau,
                    snapshots=tuple(t * scale for t in scene.snapshots), frame_every=frame_every,
                    metrics_every=metrics_every, precision=args.precision,
                    out=args.out if args.out is not None else Path("renders") / scene.name,
                    material=material, units=units, substrate=substrate, substrate_arrays=substrate_arrays,
                    cohesive=cohesive, disorder=disorder, defects=defects, loading=loading)
