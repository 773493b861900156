"""A short delamination run on a lattice large enough for the parallel kernels (the lane
step by default, the per-node step with ``nodes``), on the rigid substrate or, with a fourth
argument ``half_space``, on an elastic half-space (its surface solved by FFT, on the same
threads); prints a hash of the final state.  Used by test_dynamics.py in subprocesses
(the thread count is fixed at taichi_film.init)."""
import hashlib
import sys

import taichi_film as tf
from taichi_film.model import integrators
from taichi_film.model.substrate import HalfSpaceSubstrate
from helpers import delamination_params, seed_blister


def main():
    threads, precision, layout = int(sys.argv[1]), sys.argv[2], sys.argv[3]
    substrate = HalfSpaceSubstrate(0.005, every=7) if sys.argv[4:] == ["half_space"] else None
    tf.init(precision=precision, threads=threads)
    with tf.Simulation(delamination_params(), tf.PeriodicBox(96, 96), layout=layout, substrate=substrate) as sim:
        assert sim.nodes > integrators.SERIAL_NODES
        assert (sim.lanes is not None) == (layout != "nodes")
        seed_blister(sim, radius=8.0, stage1_steps=100)
        sim.step(400)
        digest = hashlib.sha256(sim._fields.u.to_numpy().tobytes() + sim.status().tobytes())
        if substrate is not None:
            digest.update(sim._surface.w.tobytes())
        print(digest.hexdigest())


if __name__ == "__main__":
    main()
