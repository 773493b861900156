"""Tier 3: invariants of the overdamped dynamics with detachment."""
import dataclasses
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

import taichi_film as tf
from taichi_film.model.integrators import SERIAL_NODES
from helpers import delamination_params, seed_blister


@pytest.mark.parametrize("k_h, scheme", [(0.01, "semi-implicit"), (1.0, "semi-implicit"), (0.01, "explicit")])
def test_energy_never_rises_during_delamination(make_sim, k_h, scheme):
    sim = make_sim(delamination_params(k_h=k_h), tf.PeriodicBox(40, 40), scheme=scheme)
    seed_blister(sim, radius=8.0)
    fraction0 = sim.delaminated_fraction()
    energies = [sim.energy()]
    for _ in range(1500):
        sim.step(1)
        energies.append(sim.energy())
    energies = np.array(energies)
    assert sim.delaminated_fraction() > fraction0  # detachment did happen
    rises = np.diff(energies)
    assert rises.max() <= 1e-12 * abs(energies).max(), f"energy rose by {rises.max():.3e}"


def test_detachment_happens_above_f_max_and_not_below(make_sim, rng):
    sim = make_sim(delamination_params(), tf.PeriodicBox(40, 40))
    seed_blister(sim, radius=8.0)
    attached = sim.attached()
    fz = sim.forces()[:, 2]
    pulled = attached & (fz > 1e-4)
    assert pulled.sum() > 10
    # half of the pulled nodes get a threshold just below their force, half just above
    below = pulled & (rng.random(sim.nodes) < 0.5)
    f_max = np.full(sim.nodes, 1e3)
    f_max[below] = fz[below] * (1 - 1e-6)
    f_max[pulled & ~below] = fz[pulled & ~below] * (1 + 1e-6)
    sim.set_f_max(f_max)
    sim.step(1)
    newly = attached & sim.detached()
    np.testing.assert_array_equal(newly, below)


def test_serial_batches_and_the_two_parallel_passes_agree(make_sim):
    """Small lattices step in one serial launch per batch on the CPU; on a GPU (and
    above SERIAL_NODES) the two parallel passes are used.  Both give the same run,
    detachment included."""
    runs = []
    for serial in (True, False):
        sim = make_sim(delamination_params(), tf.PeriodicBox(40, 40))
        assert sim.nodes <= SERIAL_NODES and sim.layout.serial
        engine = sim._engine
        engine.layout = dataclasses.replace(engine.layout, serial=serial)  # what a GPU backend takes (False)
        if not serial:  # and the serial kernel must then not be used at all
            def refuse(*args):
                raise AssertionError("the serial kernel ran off the CPU")
            engine.nodes = SimpleNamespace(**{**vars(engine.nodes), "serial": refuse})
        seed_blister(sim, radius=8.0, stage1_steps=200)
        before = sim.delaminated_fraction()
        sim.step(400)
        assert sim.delaminated_fraction() > before
        runs.append((sim.displacements(), sim.status()))
    np.testing.assert_array_equal(runs[0][1], runs[1][1])
    np.testing.assert_allclose(runs[0][0], runs[1][0], rtol=0, atol=1e-12)


def test_detachment_is_irreversible_zeroes_k_h_and_keeps_z_non_negative(make_sim):
    sim = make_sim(delamination_params(), tf.PeriodicBox(40, 40))
    seed_blister(sim, radius=8.0)
    detached = sim.detached()
    for _ in range(600):
        sim.step(1)
        now = sim.detached()
        assert np.all(now[detached])  # never re-attaches
        detached = now
        u = sim.displacements()
        assert u[:, 2].min() >= 0.0
        assert np.all(u[sim.attached(), 2] == 0.0)
    assert detached.sum() > 0
    assert np.all(sim.k_h()[detached] == 0.0)
    assert np.all(sim.k_h()[sim.attached()] == sim.params.k_h)


def test_clamped_nodes_never_move(make_sim):
    params = tf.Params(eps=0.02, k_b=0.05)
    sim = make_sim(params, tf.Stripe(length=16, rows=8))
    u = np.zeros((sim.nodes, 3))
    u[sim.detached(), 2] = 0.1
    sim.set_displacements(u)
    sim.step(500)
    u = sim.displacements()
    assert np.all(u[sim.clamped()] == 0.0)
    assert u[sim.detached(), 2].max() > 0.1  # the stripe did move (above its threshold)


def test_detach_and_clamp_by_mask(make_sim):
    sim = make_sim(tf.Params(), tf.PeriodicBox(8, 8))
    mask = np.zeros(sim.nodes, bool)
    mask[:5] = True
    assert sim.detach(mask) == 5
    assert sim.detach(mask) == 0
    assert sim.delaminated_fraction() == pytest.approx(5 / 64)
    assert np.all(sim.k_h()[:5] == 0)
    assert sim.clamp(~mask) == 59
    with pytest.raises(ValueError, match="clamped"):
        sim.detach(~mask)


def test_run_stops_at_the_requested_time_and_calls_back(make_sim):
    sim = make_sim(delamination_params(), tf.PeriodicBox(8, 8))
    seen = []
    sim.run(30.0, callback=lambda s: seen.append(s.tau), every=6.0)
    assert sim.tau == pytest.approx(30.0)
    assert seen == pytest.approx([6.0, 12.0, 18.0, 24.0, 30.0])
    sim.run(31.0)
    assert sim.tau == pytest.approx(31.2)  # whole steps: the first step past the target


def test_runaway_stops_with_the_step_and_tau(make_sim):
    """The stability estimate holds for compressed films; a film under 50 % tension
    is stiffer than it, and its run must stop with a message, not carry NaN on."""
    sim = make_sim(tf.Params(dtau=0.3), tf.PeriodicBox(8, 8, attached=False), box_strain=np.eye(2) * 0.5)
    sim.set_displacements(np.random.default_rng(1).normal(0, 1e-6, (sim.nodes, 3)))
    with pytest.raises(tf.SimulationDiverged, match=r"at step \d+ \(tau = [\d.]+\)"):
        sim.step(5000)


DETERMINISM_SCRIPT = Path(__file__).with_name("determinism_run.py")


def run_hash(threads, precision, layout, *substrate):
    out = subprocess.run([sys.executable, str(DETERMINISM_SCRIPT), str(threads), precision, layout, *substrate],
                         capture_output=True, text=True, check=True, timeout=600)
    return out.stdout.strip().splitlines()[-1]


@pytest.mark.parametrize("precision, layout, substrate", [
    pytest.param("f32", "auto", (), marks=pytest.mark.slow),
    pytest.param("f64", "auto", (), marks=pytest.mark.slow),
    pytest.param("f64", "nodes", (), marks=pytest.mark.slow),
    pytest.param("f32", "auto", ("half_space",), marks=pytest.mark.slow, id="f32-auto-half_space")])
@pytest.mark.cores
def test_runs_are_bitwise_identical_for_any_thread_count(precision, layout, substrate):
    """``auto`` is the lane step on this 96 x 96 lattice, ``nodes`` the per-node step; on a
    half-space the FFTs run on as many threads as the step (scipy.fft's ``workers``)."""
    hashes = {run_hash(t, precision, layout, *substrate) for t in (2, 2, 1)}
    assert len(hashes) == 1, hashes
