"""Flags and parameter files into one checked :class:`Settings`, before anything starts.

Everything a delamination run is asked to do is read and checked here: the scene's flags
(:func:`taichi_film.runs.scene_flags.build_parser`), a ``--params`` file
(:mod:`taichi_film.runs.paramfile`) and the rules between them (:func:`settings_from_args`,
with :mod:`taichi_film.runs.resolve`).  A bad value raises :class:`UsageError` with the
parameter, its value and what is allowed; nothing on disk has been touched by then.
:class:`Settings` holds the result as typed fields, the Simulation layout included.
"""
import math
from dataclasses import dataclass, field
from pathlib import Path

from ..model.lattice import PeriodicBox, box_size, reference_positions
from ..model.params import Params
from ..model.stepping import REST_DELTA, run_layout
from . import checks, resolve
from .checks import UsageError
from .scene_def import DelaminationScene

__all__ = ["Settings", "RunOptions", "UsageError", "rest_setting", "settings_from_args"]

#: What a delamination run holds per node and besides (measured: taichi_film.model.resources)
SCENE_BYTES_PER_NODE = {"f32": 1500, "f64": 1650}
SCENE_BASE_BYTES = 260 * 2**20


def rest_setting(scene: DelaminationScene, args) -> dict:
    """What params.json records of skipping the film at rest: whether, the tolerance and
    what is skipped (``skip_by``: tiles, or rows as before the tiles)."""
    by = args.skip_by or "tiles"
    if args.rest_delta is not None:
        return {"skipping": True, "rest_delta": args.rest_delta, "skip_by": by}
    if args.full_lattice or not scene.skip_rest:
        return {"skipping": False, "rest_delta": None}
    return {"skipping": True, "rest_delta": REST_DELTA, "skip_by": by}




@dataclass(frozen=True)
class RunOptions:
    """How a run goes, beside what it computes: the flags the runner, the folder and the
    writers read (the parsed flags stay with the command line that gave them)."""

    arch: str = "cpu"
    threads: int | None = None
    seed: int = 1                     # --seed: the random seed of the seed's perturbation (and the disorder)
    fps: float = 12.0
    vtk: bool = False
    writers: str = "auto"             # where frames, rows and snapshots are written: auto, process, inline
    progress: bool = True
    resume: bool = False
    overwrite: bool = False
    checkpoint_minutes: float = 5.0
    checkpoint_every: float | None = None
    literal: bool = False             # --literal: the paper's f_max as printed
    params_file: Path | None = None   # --params
    z_max: float | None = None        # --z-max: the top of the colour scale

    @classmethod
    def of(cls, args) -> "RunOptions":
        """The options of a delamination scene's parsed flags (scene_flags.build_parser)."""
        return cls(arch=args.arch, threads=args.threads, seed=args.seed, fps=args.fps, vtk=bool(args.vtk),
                   writers=args.writers, progress=not args.no_progress, resume=bool(args.resume),
                   overwrite=bool(args.overwrite), checkpoint_minutes=args.checkpoint_minutes,
                   checkpoint_every=args.checkpoint_every, literal=bool(args.literal), params_file=args.params,
                   z_max=args.z_max)


@dataclass(frozen=True)
class Settings:
    """A delamination run as asked for, checked: what every other part of a run reads."""

    scene: DelaminationScene
    options: RunOptions               # how the run goes: backend, outputs' form, folder, checkpoints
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
    #: skipping the film at rest, as params.json records it: {"skipping", "rest_delta", "skip_by"}
    rest: dict = field(default_factory=lambda: {"skipping": False, "rest_delta": None})
    #: the Simulation layout the stepping engine chose for the run (taichi_film.model.stepping.run_layout)
    layout: str = "auto"
    #: the substrate of the model (taichi_film.model.substrate) of --substrate-model: None, the rigid one
    compliance: object = None
    #: the rms of the random heights a compliant substrate's film starts with (l0)
    roughness: float = 0.0

    @property
    def relief(self) -> tuple | None:
        """On a compliant substrate, the heights the attached film's grey relief spans (l0)."""
        if self.compliance is None:
            return None
        return (-self.scene.relief, self.scene.relief)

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
    def z_range(self) -> tuple:
        if self.options.z_max is not None:
            return (0.0, self.options.z_max)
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
    def law_note(self) -> str | None:
        """Which interface law a run given a film runs, and why (None without --material):
        the cohesive law at the film's measured Gamma_I, or the threshold with how uncertain
        the Gamma it stands for is."""
        if self.material is None:
            return None
        m = self.material
        if self.cohesive is not None:
            return (f"adhesion: the cohesive law at the film's measured Gamma_I = {m.adhesion_energy:.4g} J/m^2 "
                    f"({self.cohesive.gamma:.4g} in units of k_s), peak opening force f_max = {self.params.f_max:.4g} "
                    "(--adhesion threshold: the paper's law)")
        return (f"adhesion: the paper's threshold at f_max = {self.params.f_max:.4g}, calibrated from Gamma = "
                f"{m.adhesion_energy:.4g} J/m^2; that mapping varies about 2.5x with the blister's shape "
                "(docs/units.md), so the Gamma this run stands for is uncertain by that factor (leave out "
                "--adhesion threshold to run the cohesive law at the measured Gamma)")

    @property
    def title(self) -> str:
        grey = "" if self.substrate is None else f"; grey: {Path(self.substrate.file).name}"
        if self.material is not None:
            m = self.material
            return (f"{self.scene.figure}: {m.name}, {m.thickness * 1e9:.3g} nm, "
                    f"{m.biaxial_stress / 1e9:.3g} GPa, {m.adhesion_energy:.3g} J/m2{grey}")
        law = "" if self.cohesive is None else f", cohesive Gamma={self.cohesive.gamma:g}"
        if self.compliance is not None:
            law += f", {self._compliance_words()}"
        eps = (f"eps={self.params.eps:g}" if self.loading is None else
               "eps(tau): " + " -> ".join(f"{e:g}" for _, e in self.loading.points) + f" by tau={self.loading.points[-1][0]:g}")
        rough = "" if self.disorder is None or not self.disorder.active else (
            f", disorder {self.disorder.spread:g}" + (f" + {len(self.defects)} defects" if self.defects else ""))
        return f"{self.scene.figure}: {eps}, k_h={self.params.k_h:g}{law}{rough}{grey}"


    def _compliance_words(self) -> str:
        """The compliant substrate in the title: the half-space by its modulus ratio; the greys."""
        from ..model import wrinkling
        from ..model.substrate import HalfSpaceSubstrate

        c = self.compliance
        what = (f"half-space E_f'/E_s'={wrinkling.film_modulus(self.params) / c.plane_strain_modulus:.3g}"
                if isinstance(c, HalfSpaceSubstrate) else f"Winkler k_z={c.k_z:g}")
        return f"{what}; greys: attached, z = +-{self.relief[1]:g}"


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


def _check_seed(seed, lattice: tuple, size: int) -> None:
    """The seed must detach some nodes and not all: built here on the lattice's anchors
    (``lattice``: anchors, box), as stage 1 will build it."""
    mask = seed.mask(*lattice)
    where = f"(length {seed.length:g}, width {seed.width:g}, centre {tuple(seed.centre)})"
    if not mask.any():
        raise UsageError(f"the seed covers no node of the {size} x {size} lattice {where}: make it larger")
    if mask.all():
        raise UsageError(f"the seed covers the whole {size} x {size} lattice {where}: make it smaller")


def scene_bytes(size: int, precision: str) -> int:
    """The memory of one delamination scene of ``size`` x ``size`` nodes (its process's peak)."""
    return int(SCENE_BASE_BYTES + size * size * SCENE_BYTES_PER_NODE[precision])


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
    scene, file_changes, map_table, cohesive_table, disorder_table = resolve.with_param_file(scene, args)
    loading = resolve.loading(args, {**(scene.loading or {}), **file_changes.pop("_loading", {})}, file_changes)
    size = args.size if args.size is not None else (scene.quick_size if args.quick else scene.size)
    material, params, units = resolve.material(args, file_changes, scene)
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
    params = resolve.loaded_params(scene, args, file_changes, params, loading, material, end_tau)
    checks.steps_of("--tau", end_tau, params.dtau)
    if args.z_max is not None:
        checks.at_most("--z-max", args.z_max, size, "a film of --size nodes never rises higher than its side")
    _check_memory(size, args.precision)
    spacing = params.substrate_spacing  # the lattice's anchors, built once for every check below
    lattice = (reference_positions(size, size, spacing), box_size(size, size, spacing))
    _check_seed(scene.seed, lattice, size)
    substrate, substrate_arrays = resolve.substrate(args, map_table, params, lattice, scene.substrate_map)
    cohesive, disorder, defects, substrate_arrays = resolve.interface(args, scene, params, lattice, cohesive_table,
                                                                      disorder_table, substrate_arrays, material,
                                                                      units)
    compliance, roughness = resolve.compliance(args, scene, params, cohesive, lattice[1])
    # "is None", not "or": --frame-every 0 is refused below rather than read as the default
    frame_every = args.frame_every if args.frame_every is not None else end_tau / 150
    metrics_every = args.metrics_every if args.metrics_every is not None else end_tau / 300
    for name, value in (("--frame-every", frame_every), ("--metrics-every", metrics_every), ("--fps", args.fps)):
        checks.positive(name, value)
    _check_outputs(size, end_tau, frame_every, metrics_every)
    scale = end_tau / scene.end_tau
    rest = rest_setting(scene, args)
    layout = run_layout(rest.get("skip_by"), size, size, args.precision, args.arch)
    return Settings(scene=scene, options=RunOptions.of(args), argv=tuple(argv), prog=prog or f"python scenes/{scene.name}.py",
                    params=params, geometry=geometry, end_tau=end_tau,
                    snapshots=tuple(t * scale for t in scene.snapshots), frame_every=frame_every,
                    metrics_every=metrics_every, precision=args.precision,
                    out=args.out if args.out is not None else Path("renders") / scene.name,
                    material=material, units=units, substrate=substrate, substrate_arrays=substrate_arrays,
                    cohesive=cohesive, disorder=disorder, defects=defects, loading=loading, rest=rest,
                    layout=layout, compliance=compliance, roughness=roughness)
