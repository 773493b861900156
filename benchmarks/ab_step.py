"""Two versions of the lane step in one process, launch by launch: a speed change smaller
than the machine's drift.

    python benchmarks/ab_step.py d07e936                    # that commit's step against this tree's
    python benchmarks/ab_step.py d07e936 HEAD~3 --threads 2 # several revisions, two threads
    python benchmarks/ab_step.py d07e936 --state renders/brain_like/checkpoint-0000450000.npz
    python benchmarks/ab_step.py my_lanes.py --restore      # a single-file lanes.py, not a revision
    python benchmarks/ab_step.py /tmp/variant/model         # a model package's folder

Runs (and processes) of the same code on this 2-vCPU virtual machine differ in speed by up
to 2x, so a 5 % change in the step cannot be seen by timing two runs, nor two processes
one after the other.  Here the step kernel of each git revision (its
``taichi_film/model/lanes.py`` where the lane step was one file, its whole
``taichi_film/model`` where it is the stepping engine's; read with ``git show``, loaded
beside this tree's as a module of its own) and this tree's are compiled in one process
and launched in turn on the same lane fields: each round times ``--launches`` launches of 100 steps of each
version, the versions' order rotating from round to round, so that the drift falls on
all of them alike.  Printed: each version's median M node-steps/s and its speed over this
tree's in the same round (median and quartiles over the rounds).

The state is a run's checkpoint (``--state``: its film, f_max and params), or by
default a 300 x 300 film (``--size``) with the delamination scenes' seed, relaxed 2,000
steps.  The full-lattice step (the default: the kernel of Figs. 6 and 8) or the step that
tracks the film at rest with every tile counted as moving (``--tracking``).  The versions
step the same state in turn, so they advance it together (``--restore``: each block of
launches from the same state); each launch is 100 steps of the overdamped dynamics, the
same work for all of them.
A revision whose step takes arguments this script does not know is refused by name.
"""
import argparse
import importlib.util
import inspect
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import taichi_film as tf  # noqa: E402
from taichi_film import model as this_model  # noqa: E402

LANES = "taichi_film/model/lanes.py"
MODEL = "taichi_film/model"


def git_show(rev: str, path: str) -> str | None:
    done = subprocess.run(["git", "-C", str(ROOT), "show", f"{rev}:{path}"], capture_output=True, text=True)
    return done.stdout if done.returncode == 0 else None


def load_module(name: str, path: Path, package: bool = False):
    spec = importlib.util.spec_from_file_location(name, path, submodule_search_locations=[str(path.parent)]
                                                  if package else None)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


def load_revision(rev: str, folder: Path):
    """("package", model) for a folder holding a model package (loaded as
    taichi_film.model_ab<n>); ("file", module) for a lanes.py file or a revision with a single-file lanes.py (loaded as
    taichi_film.model.lanes_ab<n>, its relative imports reading this tree's package, its
    ``toughness`` from that revision's integrators.py); ("package", model) for a revision
    whose model has the stepping engine (its whole taichi_film/model, loaded as the package
    taichi_film.model_ab<n>)."""
    tag = f"ab{len(sys.modules)}"
    if Path(rev).is_dir():  # a model package's folder (benchmarks/shared_bonds.py writes one)
        return "package", load_module(f"taichi_film.model_{tag}", Path(rev) / "__init__.py", package=True)
    if rev.endswith(".py"):
        try:
            text = Path(rev).read_text()
        except OSError as exc:
            raise SystemExit(f"version {rev!r}: {exc}") from None
    else:
        text = git_show(rev, LANES)
        if text is None:
            if git_show(rev, f"{MODEL}/stepping.py") is None:
                raise SystemExit(f"revision {rev!r}: it has neither {LANES} nor {MODEL}/stepping.py")
            return "package", load_package(rev, folder / f"model_{tag}", f"taichi_film.model_{tag}")
    if "from .integrators import toughness" in text:
        old = git_show(rev, f"{MODEL}/integrators.py") if not rev.endswith(".py") else None
        if old is None:
            raise SystemExit(f"version {rev!r}: its lanes.py takes toughness from an integrators.py this script "
                             "cannot find")
        (folder / f"integrators_{tag}.py").write_text(old)
        load_module(f"taichi_film.model.integrators_{tag}", folder / f"integrators_{tag}.py")
        text = text.replace("from .integrators import toughness", f"from .integrators_{tag} import toughness")
    path = folder / f"lanes_{tag}.py"
    path.write_text(text)
    return "file", load_module(f"taichi_film.model.lanes_{tag}", path)


def load_package(rev: str, folder: Path, name: str):
    """Revision ``rev``'s taichi_film/model as the package ``name`` (files in ``folder``)."""
    listing = subprocess.run(["git", "-C", str(ROOT), "ls-tree", "-r", "--name-only", rev, MODEL + "/"],
                             check=True, capture_output=True, text=True).stdout.split()
    for path in listing:
        if path.endswith(".py"):
            target = folder / Path(path).relative_to(MODEL)
            target.parent.mkdir(parents=True, exist_ok=True)
            target.write_text(git_show(rev, path))
    return load_module(name, folder / "__init__.py", package=True)


def package_launcher(model, sim, tracking: bool, bands: int):
    """A call that launches the lane step of the model package ``model`` (this tree's or a
    revision's: the stepping engine's kernels) for 100 steps on ``sim``'s lane fields."""
    import importlib

    lanes, film, laws = (importlib.import_module(f"{model.__name__}.{m}") for m in ("lanes", "film", "laws"))
    f, p, real = sim._fields, sim.params, sim._real
    lf = f.lanes(sim.lanes)
    law = laws.THRESHOLD
    steps = lanes.lane_step(real, sim.lanes, sim.tiled, law.lane_update(real, sim.lanes, sim.scheme == "semi-implicit"),
                            film.constants_type(real), sim._step_terms, tracking)
    tiles, tile_cells = lanes.tiling(lf.width, sim.tiled)
    fc = film.constants(real, p, p.dtau)
    run = lanes.run_type(real)(delta=-1.0, limit=1e30, n=100, bands=bands, tiles=tiles, tile_cells=tile_cells,
                               zero=0)

    def launch():
        if tracking:
            lf.changed.fill((1 << tiles) - 1)
        lf.barrier[None] = 0
        lf.work[None] = 0
        steps(lf, f, lf, fc, run)
    return launch


def launcher(name: str, version, sim, tracking: bool, bands: int):
    """A call that launches ``version``'s step kernel for 100 steps on ``sim``'s lane fields,
    with the arguments its signature names."""
    kind, module = version
    if kind == "package":
        return package_launcher(module, sim, tracking, bands)
    f, p = sim._fields, sim.params
    lf = f.lanes(sim.lanes)
    made = module.lane_kernels
    kernels = made(sim._real, sim.lanes, sim.tiled) if sim.tiled else made(sim._real, sim.lanes)
    tiles, tile_cells = module.tiling(lf.width, sim.tiled) if hasattr(module, "tiling") else (1, lf.width)
    values = dict(u=lf.u, ref=f.ref, grad=lf.grad, status=lf.status, k_h=lf.k_h, f_max=lf.f_max,
                  detached=f.detached, barrier=lf.barrier, changed=lf.changed, edges=lf.edges, work=lf.work,
                  moved=lf.moved, touched=lf.touched, bad=lf.bad, limit=1e30, k_s=p.k_s, k_b=p.k_b,
                  k_nu=p.k_nu, l0=p.l0, h=p.dtau, delta=-1.0, n=100, bands=bands, tiles=tiles,
                  tile_cells=tile_cells, zero=0, terms=sim._step_terms, implicit=sim.scheme == "semi-implicit",
                  track=tracking, damage=lf.k_h, k_h0=lf.k_h, dissipated=lf.k_h, scale=lf.k_h, law=f.fire,
                  cohesive=False, rule=0)
    names = list(inspect.signature(kernels.steps).parameters)
    unknown = [n for n in names if n not in values]
    if unknown:
        raise SystemExit(f"{name}: its step takes {unknown}, which this script does not know")
    args = [values[n] for n in names]

    def launch():
        if tracking:  # every tile counts as moving: the tracking step's whole cost, nothing skipped
            lf.changed.fill((1 << tiles) - 1)
        lf.barrier[None] = 0
        lf.work[None] = 0
        kernels.steps(*args)
    return launch


def film(args):
    """The state the versions step: a checkpoint's, or a seeded film relaxed 2,000 steps."""
    layout = "tiles" if args.tracking else "lanes"
    if args.state:
        from taichi_film.runs.checkpoints import CheckpointError, load_checkpoint

        try:
            header, arrays = load_checkpoint(Path(args.state))
        except CheckpointError as exc:
            raise SystemExit(f"--state: {exc}") from None
        sim = tf.Simulation(tf.Params(**header["params"]), tf.PeriodicBox(header["nx"], header["ny"]),
                            precision=args.precision, layout=layout)
        real = np.float32 if args.precision == "f32" else np.float64
        sim.load_state_arrays({k: v.astype(real) if v.dtype.kind == "f" and k != "row_updates" else v
                               for k, v in arrays.items()})
        return sim
    from taichi_film.studies.protocol import Seed, seed_film

    sim = tf.Simulation(tf.Params(eps=0.09, k_h=1.0), tf.PeriodicBox(args.size, args.size),
                        precision=args.precision, layout=layout)
    seed_film(sim, Seed(), np.random.default_rng(1))
    sim.step(2000)
    return sim


def race(sim, names, modules, args) -> np.ndarray:
    """M node-steps/s of each version in each round: (versions, rounds)."""
    lf = sim._fields.lanes(sim.lanes)
    bands = min(args.threads, lf.bands)
    sim._engine.transfer.pack(sim._fields, lf)
    edges = np.full(lf.bands + 1, sim.ny, np.int32)
    edges[:bands + 1] = np.linspace(0, sim.ny, bands + 1).astype(np.int32)
    lf.edges.from_numpy(edges)
    launches = [launcher(n, m, sim, args.tracking, bands) for n, m in zip(names, modules)]
    for launch in launches:  # compile (or load from the cache) and warm
        launch()
        launch()
    print(f"{sim.nx} x {sim.ny} {sim.precision}, L = {sim.lanes} ({'tiles' if sim.tiled else 'strided'}), "
          f"{'tracking' if args.tracking else 'full-lattice'} step, {bands} band(s); "
          f"{args.rounds} rounds of {args.launches} launches x 100 steps each", flush=True)
    saved = [(x, x.to_numpy()) for x in (lf.u, lf.status, lf.k_h, lf.f_max, sim._fields.detached)]
    rates = np.zeros((len(modules), args.rounds))
    for r in range(args.rounds):
        order = list(range(len(modules)))
        for i in order[r % len(order):] + order[:r % len(order)]:
            if args.restore:  # each version's block from the same state
                for x, a in saved:
                    x.from_numpy(a)
            start = time.perf_counter()
            for _ in range(args.launches):
                launches[i]()
            rates[i, r] = args.launches * 100 * sim.nodes / (time.perf_counter() - start) / 1e6
    return rates


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    parser.add_argument("revisions", nargs="+", metavar="VERSION",
                        help="git revisions (or lanes.py files, paths ending .py) whose step to time against "
                             "this tree's")
    parser.add_argument("--restore", action="store_true",
                        help="restart each version's block of launches from the same state (for a stand-in "
                             "whose physics is wrong, as benchmarks/shared_bonds.py makes)")
    parser.add_argument("--state", help="a run's checkpoint-*.npz to step (default: a seeded film)")
    parser.add_argument("--size", type=int, default=300, help="the seeded film's side (default 300)")
    parser.add_argument("--precision", choices=("f32", "f64"), default="f32",
                        help="the step's precision (default f32; an f32 checkpoint is widened for f64)")
    parser.add_argument("--threads", type=int, default=1, help="threads, one band each (default 1)")
    parser.add_argument("--rounds", type=int, default=60, help="rounds (default 60)")
    parser.add_argument("--launches", type=int, default=2, help="launches of 100 steps per version a round")
    parser.add_argument("--tracking", action="store_true",
                        help="the tracking step on tiles, every tile moving (default: the full-lattice step)")
    args = parser.parse_args(argv)
    for name in ("threads", "rounds", "launches", "size"):
        if getattr(args, name) < 1:
            parser.error(f"--{name}={getattr(args, name)} must be at least 1")
    names = ["this tree"] + [Path(r).name if r.endswith(".py") or Path(r).is_dir() else r for r in args.revisions]
    with tempfile.TemporaryDirectory() as tmp:  # kept to the end: Taichi reads a kernel's source at its first launch
        modules = [("package", this_model)] + [load_revision(r, Path(tmp)) for r in args.revisions]
        for name, (kind, module) in zip(names, modules):
            if (args.tracking and kind == "file"
                    and "tiled" not in inspect.signature(module.lane_kernels).parameters):
                parser.error(f"{name}'s step has no tiles to track: time it without --tracking")
        tf.init(precision=args.precision, threads=args.threads)
        sim = film(args)
        rates = race(sim, names, modules, args)
    for name, rate in zip(names, rates):
        ratio = rate / rates[0]
        print(f"{name:>12}: median {np.median(rate):6.1f} M node-steps/s; over this tree's, same round: median "
              f"{np.median(ratio):.3f}, quartiles {np.percentile(ratio, 25):.3f}-{np.percentile(ratio, 75):.3f}")


if __name__ == "__main__":
    main()
