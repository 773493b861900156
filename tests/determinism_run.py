"""A short delamination run on a lattice large enough for the parallel kernels;
prints a hash of the final state.  Used by test_dynamics.py in subprocesses
(the thread count is fixed at taichi_film.init)."""
import hashlib
import sys

import taichi_film as tf
from helpers import delamination_params, seed_blister


def main():
    threads, precision = int(sys.argv[1]), sys.argv[2]
    tf.init(precision=precision, threads=threads)
    with tf.Simulation(delamination_params(), tf.PeriodicBox(96, 96)) as sim:
        assert sim.nodes > tf.integrators.SERIAL_NODES
        seed_blister(sim, radius=8.0, stage1_steps=100)
        sim.step(400)
        digest = hashlib.sha256(sim._fields.u.to_numpy().tobytes() + sim.status().tobytes())
        print(digest.hexdigest())


if __name__ == "__main__":
    main()
