"""Where the time of one overdamped step goes: each pass, and each term of pass 1.

    python benchmarks/profile_step.py [--size 300] [--precision f32] [--threads 1] [--layout lanes]

Times, on a delamination state (a buckled seed in an attached film), the first pass
(bond gradients, ``film.kernels(real).bond_gradients``) with no term (only the writes
of the 6 gradients per node), stretching alone, bending alone, Poisson alone, the
step's own selection of terms (the paper's nu = 1/3 has k_nu = 0, so no Poisson), and
the second pass (gather, detachment, update), each as ms per call.

``--layout lanes`` profiles the lane step instead (``taichi_film.model.lanes``: one kernel for
many steps, both passes fused in a sweep), by the terms it is compiled with: none (the
sweep, the gather, the update and the barriers alone), each term alone, the paper's
stretching + bending, all three; ns per node-step over ``--steps`` steps per launch.
"""
import argparse
import time

import numpy as np

import taichi_film as tf
from taichi_film.model import backend
from taichi_film.model.film import constants as film_constants
from taichi_film.model.film import constants_type as film_constants_type
from taichi_film.model.film import BEND, POISSON, STRETCH
from taichi_film.studies.protocol import Seed, seed_film


def timed(fn, reps):
    fn()
    backend.ti.sync()
    start = time.perf_counter()
    for _ in range(reps):
        fn()
    backend.ti.sync()
    return (time.perf_counter() - start) / reps * 1e3


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--size", type=int, default=300)
    parser.add_argument("--precision", default="f32", choices=["f32", "f64"])
    parser.add_argument("--threads", type=int, default=None)
    parser.add_argument("--arch", default="cpu")
    parser.add_argument("--reps", type=int, default=200)
    parser.add_argument("--layout", choices=["nodes", "lanes"], default="nodes")
    parser.add_argument("--steps", type=int, default=50, help="steps per launch of the lane step")
    args = parser.parse_args(argv)
    tf.init(arch=args.arch, precision=args.precision, threads=args.threads)
    params = tf.Params(k_h=1.0, eps=0.09, f_max=0.03, k_nu=0.1, dtau=0.2)  # k_nu > 0: Poisson timed too
    if args.layout == "lanes":
        return profile_lanes(args, params)
    with tf.Simulation(params, tf.PeriodicBox(args.size, args.size), layout="nodes") as sim:
        seed_film(sim, Seed(length=24, width=8), np.random.default_rng(1))
        sim.step(5)
        p, engine = sim.params, sim._engine
        fc = film_constants(sim._real, p, p.dtau / p.k_s)

        def pass1(terms):
            return lambda: sim._k.bond_gradients(sim._fields, fc, terms)

        def pass2():
            engine.nodes.update(sim._fields, engine.state, fc)

        rows = [("pass 1, no term (writes only)", pass1(0)),
                ("pass 1, stretching", pass1(STRETCH)),
                ("pass 1, bending", pass1(BEND)),
                ("pass 1, Poisson", pass1(POISSON)),
                ("pass 1, stretching + bending (nu = 1/3)", pass1(STRETCH | BEND)),
                ("pass 1, all three", pass1(STRETCH | BEND | POISSON)),
                ("pass 2, gather + detachment + update", pass2)]
        n = sim.nodes
        print(f"{args.size}^2, {args.precision}, {args.arch}, threads {backend.config().threads or 'all'}")
        for label, fn in rows:
            ms = timed(fn, args.reps)
            print(f"  {label:42s} {ms:7.3f} ms  {ms * 1e6 / n:6.1f} ns/node")


def profile_lanes(args, params):
    from taichi_film.model.lanes import band_count, lane_step, run_type

    with tf.Simulation(params, tf.PeriodicBox(args.size, args.size), layout="lanes") as sim:
        seed_film(sim, Seed(length=24, width=8), np.random.default_rng(1))
        sim.step(5)
        f, p, engine, real = sim._fields, sim.params, sim._engine, sim._real
        lf = f.lanes(sim.lanes)
        engine.transfer.pack(f, lf)
        bands = min(band_count(sim.ny, backend.config().threads or backend.available_cores()), lf.bands)
        lf.edges.from_numpy(engine.band_edges(bands))
        fc = film_constants(real, p, p.dtau / p.k_s)
        run_args = run_type(real)(delta=0.0, limit=1e6, n=args.steps, bands=bands, tiles=1, tile_cells=lf.width, zero=0)
        update = sim.law.lane_update(real, sim.lanes, True)

        def launch(terms):
            steps = lane_step(real, sim.lanes, False, update, film_constants_type(real), terms, False)

            def run():
                lf.barrier[None] = 0
                steps(lf, f, lf, fc, run_args)
            return run

        rows = [("no term (sweep, gather, update, barriers)", 0), ("stretching", STRETCH), ("bending", BEND),
                ("Poisson", POISSON), ("stretching + bending (nu = 1/3)", STRETCH | BEND),
                ("all three", STRETCH | BEND | POISSON)]
        print(f"{args.size}^2, {args.precision}, lanes L = {sim.lanes}, {bands} band(s), "
              f"threads {backend.config().threads or 'all'}, {args.steps} steps per launch")
        for label, terms in rows:
            ms = timed(launch(terms), max(2, args.reps // args.steps))
            ns = ms * 1e6 / (sim.nodes * args.steps)
            print(f"  {label:42s} {ns:6.2f} ns/node-step  {1e3 / ns:7.1f} M node-steps/s")


if __name__ == "__main__":
    main()
