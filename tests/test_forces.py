"""Tier 1-2: the rest state, and force = -grad(energy) by central differences."""
import numpy as np
import pytest

import taichi_film as tf

TERMS = ["stretching", "bending", "poisson", "substrate"]


def random_state(sim, rng, amplitude=0.15):
    """A random configuration: in-plane jitter, positive heights, half the nodes detached."""
    u = np.zeros((sim.nodes, 3))
    u[:, :2] = rng.uniform(-amplitude, amplitude, (sim.nodes, 2))
    u[:, 2] = rng.uniform(0.0, 2 * amplitude, sim.nodes)
    sim.set_displacements(u)
    sim.detach(rng.random(sim.nodes) < 0.5)
    return u


def numerical_forces(sim, terms, h=1e-5):
    """-dE/du by central differences of the energy, all 3 x nodes coordinates."""
    u0 = sim.displacements()
    grad = np.zeros_like(u0)
    for n in range(sim.nodes):
        for d in range(3):
            up = u0.copy(); up[n, d] += h
            um = u0.copy(); um[n, d] -= h
            sim.set_displacements(up); ep = sim.energy(terms)
            sim.set_displacements(um); em = sim.energy(terms)
            grad[n, d] = (ep - em) / (2 * h)
    sim.set_displacements(u0)
    return -grad


@pytest.mark.parametrize("terms", TERMS + [None], ids=TERMS + ["all"])
def test_force_is_minus_gradient_of_energy(make_sim, rng, terms):
    params = tf.Params(k_b=0.2, k_nu=0.16, k_h=0.3, eps=0.05, dtau=0.1)
    sim = make_sim(params, tf.PeriodicBox(6, 6))
    random_state(sim, rng)
    assert 0 < np.count_nonzero(sim.attached()) < sim.nodes
    analytic = sim.forces(terms)
    numeric = numerical_forces(sim, terms)
    assert np.linalg.norm(analytic) > 1e-3  # the term is exercised
    err = np.linalg.norm(analytic - numeric) / np.linalg.norm(analytic)
    assert err < 1e-6, f"{terms}: relative error {err:.2e}"


def test_terms_add_up(make_sim, rng):
    sim = make_sim(tf.Params(k_b=0.2, k_nu=-0.05, k_h=0.3, eps=0.05, dtau=0.1), tf.PeriodicBox(6, 6))
    random_state(sim, rng)
    parts = sim.energy_terms()
    assert sum(parts.values()) == pytest.approx(sim.energy(), rel=1e-12)
    total = sum(sim.forces(t) for t in TERMS)
    np.testing.assert_allclose(total, sim.forces(), rtol=0, atol=1e-12)


def test_flat_reference_state_has_no_force_and_no_energy(make_sim):
    sim = make_sim(tf.Params(k_b=0.05, k_nu=0.1, k_h=1.0, eps=0.0, dtau=0.1), tf.PeriodicBox(8, 8))
    assert abs(sim.energy()) < 1e-12
    assert np.abs(sim.forces()).max() < 1e-12


@pytest.mark.parametrize("eps", [0.0, 0.05])
def test_rigid_translation_changes_neither_energy_nor_force(make_sim, rng, eps):
    params = tf.Params(k_b=0.1, k_nu=0.1, eps=eps, dtau=0.1)
    sim = make_sim(params, tf.PeriodicBox(8, 8, attached=False))
    film = ["stretching", "bending", "poisson"]
    u = rng.normal(0, 0.05, (sim.nodes, 3))
    sim.set_displacements(u)
    e0, f0 = sim.energy(film), sim.forces(film)
    sim.set_displacements(u + np.array([0.37, -1.21, 0.55]))
    assert sim.energy(film) == pytest.approx(e0, rel=1e-12, abs=1e-14)
    np.testing.assert_allclose(sim.forces(film), f0, atol=1e-12)


def test_uniformly_compressed_flat_film_is_in_equilibrium(make_sim):
    """On the anchors at eps > 0 every in-plane force cancels by symmetry; the energy
    is three compressed bonds per node."""
    eps = 0.04
    sim = make_sim(tf.Params(eps=eps, k_b=0.05, k_nu=0.1, dtau=0.1), tf.PeriodicBox(8, 8))
    assert np.abs(sim.forces()).max() < 1e-12
    assert sim.energy() == pytest.approx(sim.nodes * 3 * 0.5 * (eps * 1.0) ** 2, rel=1e-10)


def test_f32_forces_agree_with_f64(make_sim, rng):
    params = tf.Params(k_b=0.2, k_nu=0.16, k_h=0.3, eps=0.05, dtau=0.1)
    s64 = make_sim(params, tf.PeriodicBox(8, 8))
    s32 = make_sim(params, tf.PeriodicBox(8, 8), precision="f32")
    u = random_state(s64, rng)
    s32.set_displacements(u)
    s32.detach(s64.detached())
    f64, f32 = s64.forces(), s32.forces()
    assert np.linalg.norm(f32 - f64) / np.linalg.norm(f64) < 1e-5
    assert s32.energy() == pytest.approx(s64.energy(), rel=1e-5)
