"""The lane-packed step against the per-node step, per lane count L: M node-steps/s.

    python benchmarks/lanes.py --sizes 300 2048 --lanes 4 8 10 12 16 --threads 2

For each lattice and precision it times the per-node step (``layout="nodes"``) and the
lane step with each L that divides nx (``layout="lanes"``, ``taichi_film.model.lanes.LANE_WIDTHS``
overridden for the run), on the same buckled-seed state as benchmarks/throughput.py, and
checks that each lane step's displacements after 20 steps equal the per-node step's
(relative 1e-12 in f64, 1e-5 in f32).
``--advanced-optimization`` measures with Taichi's own IR optimisations on (taichi_film
turns them off: they cost minutes of compile time on the lane kernels).
"""
import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from throughput import delamination_state, time_steps  # noqa: E402

import taichi_film as tf  # noqa: E402
from taichi_film.model import backend  # noqa: E402
from taichi_film.model import lanes as lanes_module  # noqa: E402


def build(n, precision, layout, rng_seed=7):
    sim = tf.Simulation(tf.Params(eps=0.07, k_h=0.01), tf.PeriodicBox(n, n), precision=precision, layout=layout)
    delamination_state(sim, np.random.default_rng(rng_seed))
    return sim


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--sizes", type=int, nargs="+", default=[300])
    parser.add_argument("--precisions", nargs="+", default=["f32", "f64"])
    parser.add_argument("--lanes", type=int, nargs="+", default=[4, 8, 10, 12, 16])
    parser.add_argument("--threads", type=int, default=None)
    parser.add_argument("--seconds", type=float, default=3.0)
    parser.add_argument("--advanced-optimization", action="store_true",
                        help="turn Taichi's IR optimisations on, as taichi_film did before the lanes")
    args = parser.parse_args(argv)
    if args.advanced_optimization:
        real_init = backend.ti.init
        backend.ti.init = lambda **kw: real_init(**{**kw, "advanced_optimization": True})
    tf.init(precision="f64", threads=args.threads)
    print(f"{'lattice':>9} {'prec':>5} {'layout':>8} {'compile s':>10} {'M node-steps/s':>15} {'x nodes':>8} {'rel. diff':>10}")
    for n in args.sizes:
        for precision in args.precisions:
            base = None
            for L in [None] + [L for L in args.lanes if n % L == 0]:
                if L is not None:
                    lanes_module.LANE_WIDTHS[precision] = (L,)
                layout = "nodes" if L is None else "lanes"
                with build(n, precision, layout) as sim:
                    t0 = time.perf_counter()
                    sim.step(20)
                    compile_s = time.perf_counter() - t0
                    u20 = sim.displacements()
                    rate = time_steps(sim.step, sim.nodes, args.seconds, batch=sim.check_every)
                if base is None:
                    base, u_ref, diff = rate, u20, 0.0
                else:
                    diff = float(np.max(np.abs(u20 - u_ref)) / np.max(np.abs(u_ref)))
                    if not diff < (1e-12 if precision == "f64" else 1e-5):
                        sys.exit(f"L = {L}: displacements after 20 steps differ from the per-node step by {diff:.1e}")
                print(f"{f'{n}^2':>9} {precision:>5} {layout if L is None else f'L={L}':>8} {compile_s:>10.1f} "
                      f"{rate:>15.2f} {rate / base:>8.2f} {diff:>10.1e}", flush=True)


if __name__ == "__main__":
    main()
