"""f32 against f64 on a delamination run: the delaminated-fraction curves must agree.

    python benchmarks/precision_check.py [--size 150] [--steps 5000] [--arch cuda]

A seed in a 150 x 150 film (k_h = 0.01, eps = 0.07), stage 1, then a few thousand
steps of stage 2 in each precision; prints both curves and their largest relative
difference (the tolerance asked for: 2 %).
"""
import argparse

import numpy as np

import taichi_film as tf
from taichi_film.studies.protocol import Seed, Stage1, relax_seed, seed_film, start_stage2


def curve(precision, size, steps, every):
    params = tf.Params(eps=0.07, k_h=0.01, k_b=0.05, f_max=0.03)
    with tf.Simulation(params, tf.PeriodicBox(size, size), precision=precision) as sim:
        seed_film(sim, Seed(), np.random.default_rng(1))
        relax_seed(sim, Stage1())
        start_stage2(sim, params.f_max)
        out = []
        for _ in range(steps // every):
            sim.step(every)
            out.append((sim.tau, sim.delaminated_fraction()))
    return np.array(out)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--size", type=int, default=150)
    parser.add_argument("--steps", type=int, default=5000)
    parser.add_argument("--every", type=int, default=500)
    parser.add_argument("--threads", type=int, default=None)
    parser.add_argument("--arch", default="cpu", help="Taichi backend (cpu, cuda, vulkan, gpu, ...)")
    args = parser.parse_args(argv)
    tf.init(arch=args.arch, precision="f64", threads=args.threads)
    a = curve("f32", args.size, args.steps, args.every)
    b = curve("f64", args.size, args.steps, args.every)
    print(f"{'tau':>8} {'f32':>8} {'f64':>8}")
    for (t, x), (_, y) in zip(a, b):
        print(f"{t:8.0f} {x:8.4f} {y:8.4f}")
    rel = np.abs(a[:, 1] - b[:, 1]) / b[:, 1]
    print(f"largest relative difference {rel.max():.4f} (tolerance 0.02): {'ok' if rel.max() < 0.02 else 'FAILED'}")


if __name__ == "__main__":
    main()
