"""The flags of a delamination scene (``python scenes/<name>.py --help`` lists them): the
run's size and time, the film, the backend, the outputs, the substrate map, the adhesion
law, skipping the film at rest, ensembles, disorder and loading."""
import argparse
from pathlib import Path

from ..model.params import CALIBRATED_F_MAX, CALIBRATION_REASON, PAPER_F_MAX
from ..model.stepping import REST_DELTA
from . import flags
from .paramfile import PARAM_KEYS, SEED_KEYS, STAGE1_KEYS
from .scene_def import FULL_LATTICE_REASON, OUTPUTS, SKIP_BY, DelaminationScene

__all__ = ["build_parser"]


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
    flags.add_out(parser, None, f"renders/{scene.name}")
    parser.add_argument("--size", type=int, default=None, help=f"nodes per side (even; default {scene.size})")
    parser.add_argument("--tau", type=float, default=None,
                        help=f"end time of stage 2 (default {scene.end_tau:g}); snapshots scale with it")
    flags.add_quick(parser, f"{scene.quick_size} x {scene.quick_size} nodes to tau = {scene.quick_tau:g} "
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
    flags.add_backend(parser)
    parser.add_argument("--fps", type=float, default=12.0, help="movie frames per second (default 12)")
    parser.add_argument("--frame-every", type=float, default=None,
                        help="tau between frames (default: end time / 150)")
    parser.add_argument("--metrics-every", type=float, default=None,
                        help="tau between metrics rows (default: end time / 300)")
    parser.add_argument("--seed", type=int, default=1, help="random seed of the seed's perturbation (default 1)")
    flags.add_folder(parser)
    parser.add_argument("--checkpoint-minutes", type=float, default=5.0,
                        help="wall time between checkpoints (default 5 minutes)")
    parser.add_argument("--checkpoint-every", type=float, default=None,
                        help="also checkpoint every this much tau")
    flags.add_progress(parser)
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
                             "pulled up harder than f_max; the default without --material) or 'cohesive' (an "
                             "energy: the paper's k_h in series with a stiff interface that softens with damage, so "
                             "that separating a node dissipates Gamma times its area on any path; f_max is its peak "
                             "opening force; taichi_film.model.laws.cohesive; the default with --material); also "
                             "[cohesive] in --params.")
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
                        help="cohesive: the interface's normal penalty stiffness (default 1000 k_s; at least 100 "
                             "f_max / l0; its tangential one is k_n shear_ratio^2 Gamma_I / Gamma_II, at least 10 k_h)")
    parser.add_argument("--shear-ratio", type=float, default=None, metavar="R",
                        help="cohesive: the interface's shear strength over f_max (default 1)")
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
    _add_compliance_flags(parser, scene)


def _add_compliance_flags(parser, scene) -> None:
    own = scene.substrate_model or {}
    group = parser.add_argument_group(
        "compliant substrate", "a substrate that deforms under the film (taichi_film.model.substrate): the attached "
        "film's height is no longer held at 0, so the film wrinkles before it delaminates where the substrate is "
        "soft enough; the in-plane spring k_h stays the paper's. Once stage 1 has relaxed the seed, the attached "
        "film is given random heights of --roughness l0 for the wrinkles to grow from. The threshold law only (--adhesion threshold)."
        + (f" This scene's own: {', '.join(f'{k} {v}' for k, v in own.items())}." if own else ""))
    group.add_argument("--substrate-model", choices=("rigid", "winkler", "half-space"), default=None,
                       help="'rigid' (the paper's, default), 'winkler' (a normal spring --k-z under every attached "
                            "node) or 'half-space' (an elastic half-space of E_f'/E_s' = --modulus-ratio, its "
                            "surface solved by FFT between launches of the step)")
    group.add_argument("--k-z", type=float, default=None, metavar="K",
                       help="winkler: the normal spring per node (units of k_s, as k_h); the film wrinkles at "
                            "eps_c = sqrt(2 k_b k_z) / (k_s l0) with the wavelength 2 pi (D / K)^(1/4), "
                            "K = 2 k_z / (sqrt3 l0^2), which must be at least 8 l0 (k_z <= ~0.02)")
    group.add_argument("--modulus-ratio", type=float, default=None, metavar="R",
                       help="half-space: E_f'/E_s', the film's plane-strain modulus (eq. 2's) over the substrate's "
                            "(default: the scene's, else 300; a polystyrene film on PDMS is ~2e3); the film wrinkles "
                            "at lambda = 2 pi h (R / 3)^(1/3), which must be at least 8 l0 (R >= ~14)")
    group.add_argument("--nu-s", type=float, default=None, metavar="NU",
                       help="half-space: its Poisson ratio in [0, 0.5] (default 0.5, a rubber)")
    group.add_argument("--roughness", type=float, default=None, metavar="Z",
                       help="on a compliant substrate: the rms of the random heights the film starts with, l0 "
                            "(default 1e-3)")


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
    flags.add_sweep(parser, "--seeds: runs at once on this machine (default: as many as cores, at most one per seed; "
                            "the threads are shared among them)",
                    f"--seeds: a {flags.SCHEDULER_HELP}, instead of local processes", group=ensemble)
