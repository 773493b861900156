"""The overdamped step as a formula (paper eq. 4), tested where a wrong step differs.

Every test here uses k_s != 1 and l0 != 1 where that matters, so a step that used
``dtau`` for ``dtau/k_s`` or a bond that forgot ``l0`` fails; each docstring names the
defect it catches (each was put into the code once and seen to fail the test).
"""
import math

import numpy as np
import pytest

import taichi_film as tf
from helpers import seed_blister

FILM = ["stretching", "bending", "poisson"]


def mixed_state(sim, rng, lift=0.5):
    """Random displacements; every third node detached and lifted clear of the wall."""
    detached = np.arange(sim.nodes) % 3 == 0
    sim.detach(detached)
    l0 = sim.params.l0
    u = rng.normal(0.0, 0.02 * l0, (sim.nodes, 3))
    u[detached, 2] = lift * l0 + np.abs(u[detached, 2])
    u[~detached, 2] = 0.0
    sim.set_displacements(u)
    return detached


@pytest.mark.parametrize("scheme", ["semi-implicit", "explicit"])
def test_one_step_is_eq_4_with_h_equal_dtau_over_k_s(make_sim, rng, scheme):
    """Defects caught: h = dtau instead of dtau/k_s (k_s = 2.5 here); the explicit and
    the semi-implicit substrate update swapped or confused (the two predictions differ
    by 0.023 of the step here, the step matches its own to 1e-17); a sign error."""
    params = tf.Params(k_s=2.5, l0=0.7, k_b=0.05 * 2.5 * 0.49, k_nu=0.03 * 2.5 * 0.49, k_h=0.3 * 2.5, eps=0.02,
                       f_max=math.inf, dtau=0.1)
    sim = make_sim(params, tf.PeriodicBox(12, 12), scheme=scheme)
    detached = mixed_state(sim, rng)
    u0 = sim.displacements()
    film = sim.forces(terms=FILM)
    h = params.dtau / params.k_s
    semi, explicit = u0 + h * film, u0 + h * film
    att = ~detached
    semi[att, :2] = (u0[att, :2] + h * film[att, :2]) / (1 + h * params.k_h)
    explicit[att, :2] = u0[att, :2] + h * (film[att, :2] - params.k_h * u0[att, :2])
    semi[att, 2] = explicit[att, 2] = 0.0
    gap = np.abs(semi - explicit).max() / np.abs(semi - u0).max()
    assert gap > 1e-3  # the test can tell the schemes apart (measured 0.023)
    sim.step(1)
    expected = semi if scheme == "semi-implicit" else explicit
    np.testing.assert_allclose(sim.displacements(), expected, rtol=0, atol=1e-13 * np.abs(u0).max())


def test_hard_wall_stops_a_detached_node_at_the_substrate(make_sim):
    """Defect caught: the wall z >= 0 removed from the overdamped step.  A free film
    (eps = 0) with a ring of nodes lifted at distance 2 from a centre node that sits on
    the substrate: bending of the straight triples through the centre's neighbours pushes
    the centre down (its film force is checked to be downward, and large enough that
    the unwalled step would go below zero); the step must stop it at z = 0."""
    params = tf.Params(k_s=2.0, l0=0.8, k_b=0.05 * 2.0 * 0.64, eps=0.0, k_h=0.0, dtau=0.2)
    sim = make_sim(params, tf.PeriodicBox(12, 12, attached=False))
    xy = sim.anchors()
    centre = int(np.argmin(np.hypot(*(xy - np.array(sim.box) / 2).T)))
    r = np.hypot(*(xy - xy[centre]).T) / params.substrate_spacing
    u = np.zeros((sim.nodes, 3))
    u[(r > 1.5) & (r < 2.5), 2] = 0.3 * params.l0
    sim.set_displacements(u)
    fz = sim.forces()[centre, 2]
    h = params.dtau / params.k_s
    assert fz < 0 and h * fz < -1e-3 * params.l0, fz  # without the wall it would sink by 1e-3 l0 or more
    sim.step(1)
    z = sim.displacements()[:, 2]
    assert z[centre] == 0.0 and z.min() >= 0.0


def test_uniform_compression_energy_is_the_closed_form_with_l0(make_sim):
    """Defect caught: a bond length that forgot l0 ((|b| - 1) for (|b| - l0)).  The flat
    film on anchors l0 (1 - eps) has H = 6 x (1/4) k_s (eps l0)^2 per node, and no force;
    at eps = 0 nothing at all."""
    for l0, k_s, eps in [(0.7, 2.5, 0.01), (1.3, 0.8, 0.03), (0.7, 2.5, 0.0)]:
        params = tf.Params(k_s=k_s, l0=l0, k_b=0.05 * k_s * l0 ** 2, k_h=0.1 * k_s, eps=eps)
        sim = make_sim(params, tf.PeriodicBox(8, 8))
        assert sim.energy() == pytest.approx(sim.nodes * 1.5 * k_s * (eps * l0) ** 2, rel=1e-12, abs=1e-300)
        assert np.abs(sim.forces()).max() < 1e-13 * k_s * l0


@pytest.mark.parametrize("precision, tolerance", [
    # measured: no rise at all; the energy falls by at least 2.4e-4 (relative) every 4
    # steps in both precisions.  Tolerances: 10x the rounding of the energy of a state
    # (f64 1e-16 per node, f32 6e-8, summed in f64), far below the fall
    ("f64", 1e-15), ("f32", 6e-7)])
@pytest.mark.parametrize("k_h", [0.01, 1.0])
def test_energy_never_rises_in_either_precision(make_sim, precision, tolerance, k_h):
    """Defect caught: an unstable or non-descending step in the scenes' own precision (f32)."""
    params = tf.Params(eps=0.09, k_h=k_h, k_b=0.05, f_max=0.03)
    sim = make_sim(params, tf.PeriodicBox(40, 40), precision=precision)
    seed_blister(sim, radius=8.0, stage1_steps=500)
    fraction0 = sim.delaminated_fraction()
    energies = []
    for _ in range(150):
        sim.step(4)
        energies.append(sim.energy())
    energies = np.array(energies)
    assert sim.delaminated_fraction() > fraction0
    rises = np.diff(energies) / np.abs(energies[1:])
    assert rises.max() <= tolerance, f"energy rose by {rises.max():.3e} (relative)"


@pytest.mark.parametrize("precision, tolerance", [
    # measured largest difference of u/l0: f64 2.7e-15, f32 2.2e-6 (different rounding
    # of the scaled numbers); tolerances 10x that, and the detached masks equal
    ("f64", 3e-14), pytest.param("f32", 2e-5, marks=pytest.mark.slow)])
def test_the_run_is_scale_invariant_in_k_s_and_l0(make_sim, precision, tolerance):
    """Paper's parametrisation: the same dimensionless run with k_s = 2.5, l0 = 0.7 (k_b,
    k_nu scaled by k_s l0^2, f_max by k_s l0, k_h by k_s) gives the same positions in
    units of l0 at the same tau.  Defects caught: dtau for dtau/k_s, a missing l0 in a
    bond length or in a cosine term's lever, f_max or k_h compared unscaled."""
    runs = []
    for k_s, l0 in [(1.0, 1.0), (2.5, 0.7)]:
        params = tf.Params.from_dimensionless(k_b=0.05, k_nu=0.04, f_max=0.03, k_h=0.05, eps=0.08, dtau=0.25,
                                              k_s=k_s, l0=l0)
        sim = make_sim(params, tf.PeriodicBox(32, 32), precision=precision)
        seed_blister(sim, radius=6.0 * l0, height=0.5 * l0, stage1_steps=300)
        sim.step(600)
        runs.append((sim.displacements() / l0, sim.detached(), sim.tau))
    (u1, d1, t1), (u2, d2, t2) = runs
    assert t1 == t2 and d2.sum() > d1.size // 20
    np.testing.assert_array_equal(d1, d2)
    assert np.abs(u1 - u2).max() <= tolerance
