"""Shared helpers of the test suite (not fixtures)."""
import math

import numpy as np

import taichi_film as tf


def seed_blister(sim, radius, height=0.5, stage1_steps=1500):
    """Detach a disc at the centre of the box, lift it with a smooth bump and let it
    buckle with f_max = infinity; then restore the uniform f_max of the parameters."""
    xy = sim.anchors()
    centre = np.array(sim.box) / 2
    r = np.hypot(*(xy - centre).T)
    disc = r < radius
    sim.detach(disc)
    u = sim.displacements()
    u[disc, 2] = height * (1 - (r[disc] / radius) ** 2)
    sim.set_displacements(u)
    sim.set_f_max(math.inf)
    sim.step(stage1_steps)
    sim.set_f_max(sim.params.f_max)
    sim.reset_time()
    return disc


def delamination_params(**changes):
    base = dict(eps=0.09, k_h=0.01, k_b=0.05, f_max=0.03)
    base.update(changes)
    return tf.Params(**base)
