"""The model's invariants, step by step, on both step paths (the per-node kernel and the
lane-packed step) in both precisions, under the paper's threshold law:

- an attached node the film presses into the substrate harder than f_max stays attached
  and at z = 0; a detached node never goes below the substrate;
- an attached node the film pulls up harder than its f_max (F_z > f_max, this step's
  forces) detaches on that step, and one pulled less does not;
- a detached node never reattaches;
- the energy never rises;
- the step moves a free node by h times minus the gradient of the energy (finite
  differences of ``energy()``), h = dtau / k_s.

tests/README.md maps each invariant to the tests that guard it.
"""
import numpy as np
import pytest

import taichi_film as tf
from taichi_film.model.lattice import ATTACHED, DETACHED

PATHS = [("nodes", "f64"), ("nodes", "f32"), ("lanes", "f64"), ("lanes", "f32")]
IDS = [f"{layout}-{precision}" for layout, precision in PATHS]
#: 8 x 6 nodes: the lane step with W = 2 cells of L = 4 lanes per row in f64, W = 1 of 8 in f32
SHAPE = (8, 6)

# measured: the step's force, (u' - u) / h, and forces() differ by at most 1.2e-14 (f64) and
# 6.4e-6 (f32) of the largest force; a pull that close to f_max may go either way between the
# two kernels' roundings, so the rule is checked outside about 10x that (the closest pull
# of the 40 steps is 5.8e-3 of the largest force from its f_max)
FORCE_ROUNDING = {"f64": 1e-12, "f32": 1e-4}
# measured: the energy never rose, it fell by at least 1.4e-4 (relative) every step in both
# precisions; tolerances 10x the rounding of the energy of a state (f64 1e-16 per node,
# f32 6e-8, summed in f64)
ENERGY_ROUNDING = {"f64": 1e-15, "f32": 6e-7}


def random_film(make_sim, layout, precision, seed=5):
    """A compressed film (eps 0.06, all three terms) with 40 % of its nodes detached, 70 % of them lifted at
    random by 0.1 to 0.4 l0 and the rest on the wall,
    per-node f_max from 0.002 to 0.04 and k_h from 0.01 to 0.1: in the first steps the film
    pulls some attached nodes up harder than their f_max and presses others down harder
    (the same constants as the gradient test below: one compiled step serves both)."""
    params = tf.Params(k_b=0.05, k_nu=0.05, k_h=0.05, eps=0.06, f_max=0.03, dtau=0.2)
    sim = make_sim(params, tf.PeriodicBox(*SHAPE), precision=precision, layout=layout)
    assert (sim.lanes is None) == (layout == "nodes")
    rng = np.random.default_rng(seed)
    sim.detach(rng.random(sim.nodes) < 0.4)
    u = rng.normal(0, 0.05, (sim.nodes, 3))
    lift = rng.uniform(0.1, 0.4, sim.nodes) * (rng.random(sim.nodes) < 0.7)  # some on the wall
    u[:, 2] = np.where(sim.detached(), lift, 0.0)
    sim.set_displacements(u)
    sim.set_f_max(rng.uniform(0.002, 0.04, sim.nodes))
    sim.set_k_h(rng.uniform(0.01, 0.1, sim.nodes))
    return sim


@pytest.mark.parametrize("layout, precision", PATHS, ids=IDS)
def test_detachment_the_wall_and_the_energy_step_by_step(make_sim, layout, precision):
    """Defects this catches (each put in once): detachment on |F_z| > f_max (a node pressed
    into the substrate detached; it passed the README's command in both step paths before
    this test), in the per-node and in the lane step; a threshold of 2 f_max; the wall
    z >= 0 dropped from the lane step's detached nodes.  It also fails a detached node given
    back its status, an attached node off z = 0, and a step that raises the energy."""
    sim = random_film(make_sim, layout, precision)
    h = sim.params.dtau / sim.params.k_s
    seen = dict(pulled=0, kept=0, pressed=0, walled=0)
    for _ in range(40):
        status, u, f_max = sim.status(), sim.displacements(), sim.f_max()
        force, energy = sim.forces(), sim.energy()
        attached, detached = status == ATTACHED, status == DETACHED
        fz = force[:, 2]
        decided = np.abs(fz - f_max) > FORCE_ROUNDING[precision] * np.abs(force).max()
        pulled = attached & (fz > f_max)
        pressed = attached & (fz < -f_max)
        walled = detached & (u[:, 2] + h * fz < 0)  # would sink below z = 0 without the wall

        newly = sim.step(1)

        after = sim.status()
        z = sim.displacements()[:, 2]
        now = attached & (after == DETACHED)
        np.testing.assert_array_equal(now[decided], pulled[decided], err_msg="detached other than F_z > f_max")
        assert newly == np.count_nonzero(now)
        assert np.all(after[detached] == DETACHED), "a detached node reattached"
        assert np.all(after[pressed] == ATTACHED) and np.all(z[pressed] == 0.0)
        assert np.all(z[after == ATTACHED] == 0.0) and z.min() >= 0.0
        assert np.all(z[walled] == 0.0)
        rise = (sim.energy() - energy) / abs(energy)
        assert rise <= ENERGY_ROUNDING[precision], f"the energy rose by {rise:.3e} (relative)"
        seen["pulled"] += np.count_nonzero(pulled & decided)
        seen["kept"] += np.count_nonzero(attached & (fz > 0) & ~pulled & decided)
        seen["pressed"] += np.count_nonzero(pressed)
        seen["walled"] += np.count_nonzero(walled)
    # the case must exercise every rule above (measured: 22, 192, 13 and 5 in every path)
    assert seen["pulled"] >= 5 and seen["kept"] >= 50 and seen["pressed"] >= 5 and seen["walled"] >= 2, seen


# measured largest difference of the step's force and the central difference of energy(),
# relative to the largest force: f64 3.1e-11 (delta 1e-5 l0), f32 2.3e-5 (delta 1e-2 l0)
GRADIENT = {"f64": (1e-5, 3e-10), "f32": (1e-2, 2e-4)}


@pytest.mark.parametrize("layout, precision", PATHS, ids=IDS)
def test_the_step_moves_a_free_node_down_the_gradient_of_the_energy(make_sim, layout, precision):
    """Defect caught: a force of the step that is not minus the gradient of the energy the
    film has (a term's sign, a neighbour's index, a factor).  A detached film lifted by 1 l0
    (no node near the wall), compressed and sheared at random, one step: (u' - u) / h is the
    step's force, compared with central differences of ``energy()`` on 12 components."""
    delta, tolerance = GRADIENT[precision]
    params = tf.Params(k_b=0.05, k_nu=0.05, k_h=0.05, eps=0.06, dtau=0.02)
    sim = make_sim(params, tf.PeriodicBox(*SHAPE, attached=False), precision=precision, layout=layout)
    rng = np.random.default_rng(8)
    u = rng.normal(0, 0.05, (sim.nodes, 3))
    u[:, 2] += params.l0
    sim.set_displacements(u)
    u = sim.displacements()  # as stored, in the sim's precision
    h = params.dtau / params.k_s
    sim.step(1)
    stepped = (sim.displacements() - u) / h
    for index in rng.choice(sim.nodes * 3, 12, replace=False):
        node, axis = divmod(int(index), 3)
        energies = []
        for sign in (1, -1):
            v = u.copy()
            v[node, axis] += sign * delta
            sim.set_displacements(v)
            energies.append(sim.energy())
        gradient = (energies[0] - energies[1]) / (2 * delta)
        error = abs(stepped[node, axis] + gradient) / np.abs(stepped).max()
        assert error < tolerance, (node, axis, stepped[node, axis], -gradient)


@pytest.mark.parametrize("k_b, k_nu", [(1.0, 0.05), (0.05, 1.0)])
def test_a_term_is_left_out_of_the_step_only_where_its_constant_is_zero(make_sim, k_b, k_nu):
    """The step leaves a term out at compile time where its constant is zero: with k_b or
    k_nu exactly 1 the step's force is still forces() (which test_forces.py holds to the
    gradient): a mutation run found ``k_b == 0`` taken for ``k_b == 1``, unseen (0.063 l0
    off after 5 steps).  Measured agreement 1e-14 of the largest force; tolerance 1e-11."""
    params = tf.Params(k_b=k_b, k_nu=k_nu, k_h=0.05, eps=0.06, dtau=0.002)
    sim = make_sim(params, tf.PeriodicBox(*SHAPE, attached=False), layout="nodes")
    rng = np.random.default_rng(8)
    u = rng.normal(0, 0.05, (sim.nodes, 3))
    u[:, 2] += params.l0
    sim.set_displacements(u)
    force = sim.forces()
    sim.step(1)
    stepped = (sim.displacements() - u) / (params.dtau / params.k_s)
    assert np.abs(stepped - force).max() < 1e-11 * np.abs(force).max()
