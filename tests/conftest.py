"""Test fixtures: one Taichi initialisation per session (f64, two CPU threads), and a
factory of simulations that frees every simulation's fields when its test ends.

``TAICHI_FILM_TEST_ARCH=cuda python -m pytest tests/test_forces.py ...`` runs the
physics tests on another backend (benchmarks/gpu_check.sh does; CI is CPU only)."""
import os

import numpy as np
import pytest

import taichi_film as tf


@pytest.fixture(scope="session", autouse=True)
def backend():
    return tf.init(arch=os.environ.get("TAICHI_FILM_TEST_ARCH", "cpu"), precision="f64", threads=2)


@pytest.fixture
def make_sim():
    built = []

    def make(params=None, geometry=None, **kwargs):
        sim = tf.Simulation(params or tf.Params(), geometry or tf.PeriodicBox(8, 8), **kwargs)
        built.append(sim)
        return sim

    yield make
    for sim in built:
        sim.close()


@pytest.fixture
def rng():
    return np.random.default_rng(20070213)
