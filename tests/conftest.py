"""Test fixtures: one Taichi initialisation per session (f64, two CPU threads), and a
factory of simulations that frees every simulation's fields when its test ends.

``TAICHI_FILM_TEST_ARCH=cuda python -m pytest tests/test_forces.py ...`` runs the
physics tests on another backend (benchmarks/gpu_check.sh does; CI is CPU only)."""
import os

import numpy as np
import pytest

import taichi_film as tf


#: Field sets kept for reuse across the whole session (the package keeps 4): a test that
#: builds a lattice of a shape an earlier test used takes its fields, and with them its
#: compiled kernels (Taichi compiles a kernel anew for every new field it is given, 1-15 s
#: for the step kernels on a cold cache).  The suite uses some 45 shapes.
TEST_POOL_SIZE = 64


@pytest.fixture(scope="session", autouse=True)
def backend():
    from taichi_film.model import fields

    fields.POOL_SIZE = TEST_POOL_SIZE
    return tf.init(arch=os.environ.get("TAICHI_FILM_TEST_ARCH", "cpu"), precision="f64", threads=2)


def pytest_terminal_summary(terminalreporter):
    """The count of generated hostile inputs, when tests/test_every_flag.py ran (in this
    process, or in a worker of pytest-xdist: then it is imported here to count them)."""
    ran = any("test_every_flag.py" in getattr(r, "nodeid", "")
              for reports in terminalreporter.stats.values() for r in reports if hasattr(r, "nodeid"))
    if ran:
        import importlib

        terminalreporter.write_line(importlib.import_module("test_every_flag").summary())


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
