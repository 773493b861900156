"""The stability estimate of the step against the Hessian's spectrum."""
import numpy as np
import pytest

import taichi_film as tf
from taichi_film.model.integrators import max_rate, stable_dtau


def hessian(sim, h=1e-6):
    """Dense Hessian of the energy at the current state, by central differences of forces."""
    u0 = sim.displacements().ravel()
    H = np.zeros((u0.size, u0.size))
    for a in range(u0.size):
        for sign in (1, -1):
            u = u0.copy()
            u[a] += sign * h
            sim.set_displacements(u.reshape(-1, 3), lift_attached=True)
            H[:, a] -= sign * sim.forces().ravel() / (2 * h)
    sim.set_displacements(u0.reshape(-1, 3), lift_attached=True)
    return 0.5 * (H + H.T)


# (k_b, k_nu, how far the estimate may sit above the largest eigenvalue): exact cases
# measured to 4e-11 (bound 1e-6), the bounds 6.0 % (k_nu = 1), 2.1 % (0.3, 0.3), 3.3 %
# (0.4, 0.5) and 0 (1.0, 0.3: bending out of plane dominates).  (0.3, 0.3) is where the
# additive estimate fell 0.56 % short of the spectrum; (1.0, 0.0) tells 32 k_b from
# 33 k_b, and (0.4, 0.5) the branch 2 k_s + 24 k_b' from 1 k_s + 24 k_b'.
@pytest.mark.parametrize("k_b, k_nu, above", [(0.05, 0.0, 1e-6), (0.05, 2 / 9, 1e-6), (0.2, 0.1, 1e-6),
                                              (1.0, 0.0, 1e-6), (0.05, -0.1, 1e-6), (0.05, 1.0, 0.07),
                                              (0.3, 0.3, 0.03), (0.4, 0.5, 0.05), (1.0, 0.3, 1e-6)])
def test_rate_estimate_bounds_the_flat_film_spectrum_tightly(make_sim, k_b, k_nu, above):
    params = tf.Params(k_b=k_b, k_nu=k_nu, k_h=0.0)
    params = params.replace(dtau=0.5 * stable_dtau(params))
    sim = make_sim(params, tf.PeriodicBox(8, 8, attached=False))
    lam = np.linalg.eigvalsh(hessian(sim)).max()
    estimate = max_rate(params)
    assert estimate >= lam * (1 - 1e-9)
    assert estimate <= lam * (1 + above)


def test_explicit_rate_adds_the_substrate_spring(make_sim):
    """Attached nodes hold z = 0: in-plane, the explicit step sees the film's rate plus k_h."""
    params = tf.Params(k_h=1.0, dtau=0.1)
    sim = make_sim(params, tf.PeriodicBox(8, 8))
    H = hessian(sim).reshape(sim.nodes, 3, sim.nodes, 3)[:, :2, :, :2].reshape(2 * sim.nodes, -1)
    lam = np.linalg.eigvalsh(H).max()
    assert max_rate(params, "explicit") == pytest.approx(lam, rel=1e-6)
    assert max_rate(params, "semi-implicit") == pytest.approx(lam - 1.0, rel=1e-6)


def test_the_papers_step_needs_the_implicit_spring_for_k_h_equal_k_s():
    paper = tf.Params(k_h=1.0, dtau=0.3)
    assert stable_dtau(paper, "explicit") == pytest.approx(2 / 7.4)  # 0.270 < 0.3
    assert stable_dtau(paper, "semi-implicit") == pytest.approx(2 / 6.4)
    assert stable_dtau(paper.replace(k_h=0.01), "explicit") > 0.3
    with pytest.raises(ValueError, match=r"dtau=0.3 is out of range.*explicit.*semi-implicit"):
        tf.Simulation(paper, tf.PeriodicBox(8, 8), scheme="explicit")


def test_semi_implicit_step_is_stable_at_the_papers_step_for_k_h_equal_k_s(make_sim, rng):
    """The semi-implicit step at dtau = 0.3 and k_h = k_s relaxes a noisy attached film."""
    sim = make_sim(tf.Params(k_h=1.0, eps=0.0, dtau=0.3), tf.PeriodicBox(16, 16))
    u = np.zeros((sim.nodes, 3))
    u[:, :2] = rng.normal(0, 0.01, (sim.nodes, 2))
    sim.set_displacements(u, lift_attached=True)
    e0 = sim.energy()
    sim.step(200)
    assert sim.energy() < 1e-10 * e0


def test_fire_and_overdamped_dynamics_reach_the_same_state():
    """A buckled stripe (Euler column, n = 12 at 1.5 eps1) relaxed both ways."""
    from taichi_film.studies.stripe import euler_threshold

    params = tf.Params(k_b=0.05)
    params = params.replace(eps=1.5 * euler_threshold(params, 12))
    states = []
    for method in ("overdamped", "fire"):
        with tf.Simulation(params, tf.Stripe(length=4, rows=12)) as sim:
            u = np.zeros((sim.nodes, 3))
            u[sim.detached(), 2] = 0.01
            sim.set_displacements(u, lift_attached=True)
            if method == "fire":
                steps, fmax = sim.relax(ftol=1e-10)
                assert fmax < 1e-10 and steps < 5000
                assert sim.tau == 0 and not sim.attached().any()
            else:
                sim.step(80_000)
                assert np.abs(sim.forces()[sim.detached()]).max() < 1e-8
            states.append(sim.displacements())
    assert states[1][:, 2].max() > 0.5
    np.testing.assert_allclose(states[1], states[0], atol=1e-7)


def test_fire_respects_the_wall_and_the_attachment(make_sim, rng):
    sim = make_sim(tf.Params(eps=0.05, k_h=0.1, dtau=0.3), tf.PeriodicBox(16, 16))
    mask = np.zeros(sim.nodes, bool)
    mask[100:140] = True
    sim.detach(mask)
    u = np.zeros((sim.nodes, 3))
    u[mask, 2] = rng.uniform(0, 0.3, mask.sum())
    sim.set_displacements(u, lift_attached=True)
    e0 = sim.energy()
    steps, fmax = sim.relax(ftol=1e-8)
    z = sim.heights().ravel()
    assert fmax < 1e-8 and sim.energy() < e0
    assert z.min() >= 0 and np.all(z[sim.attached()] == 0)
    np.testing.assert_array_equal(sim.detached(), mask)  # nothing detaches during a relaxation


def test_fire_minimises_the_constrained_force_and_converges_across_batches(make_sim, rng):
    """FIRE's force is the film force with the constraints applied: nothing on clamped
    nodes, no z on attached ones, no downward z on a detached node resting on the wall.
    Defects: the wall rule applied only below the wall (``z < 0``: a node resting on it
    keeps its downward force and FIRE never converges), and a batch count off by one
    (``relax`` stopping after its first batch as if converged)."""
    sim = make_sim(tf.Params(eps=0.1, k_b=0.002, k_h=0.1, dtau=0.3), tf.PeriodicBox(12, 12))
    sim.detach(np.ones(sim.nodes, bool))  # a free film, all of it raised to a plateau but two nodes
    u = np.zeros((sim.nodes, 3))
    u[:, :2] = rng.normal(0, 0.01, (sim.nodes, 2))
    u[sim.detached(), 2] = 0.3
    holes = [5 * 12 + 3, 8 * 12 + 8]  # detached nodes on the wall inside the raised plateau:
    u[holes, 2] = 0.0                 # their six compressed bonds push them down
    sim.set_displacements(u, lift_attached=True)
    f = sim.forces()
    f[sim.clamped()] = 0
    f[sim.attached(), 2] = 0
    on_wall = sim.detached() & (u[:, 2] <= 0)
    pushed_down = on_wall & (f[:, 2] < 0)
    assert pushed_down.any()
    unconstrained_wall = np.linalg.norm(f, axis=1).max()
    f[pushed_down, 2] = 0
    expected = np.linalg.norm(f, axis=1).max()
    assert unconstrained_wall > 1.02 * expected  # the wall rule decides the largest force (measured 5 %)
    _, first = sim.relax(ftol=1e-12, max_steps=1)  # the largest force of the state it started from
    assert first == pytest.approx(expected, rel=1e-12)
    sim.set_displacements(u, lift_attached=True)
    steps, fmax = sim.relax(ftol=1e-7, check_every=50)
    assert fmax < 1e-7 and steps > 50
    # at most max_steps, also where it is not a multiple of check_every (a mutation run found
    # the last batch run whole: 200 iterations for max_steps=150), and at least one
    sim.set_displacements(u, lift_attached=True)
    assert sim.relax(ftol=1e-14, max_steps=steps - 7, check_every=50)[0] == steps - 7
    with pytest.raises(ValueError, match="max_steps=0 is out of range: a positive integer"):
        sim.relax(max_steps=0)
