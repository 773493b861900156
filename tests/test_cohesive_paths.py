"""The cohesive law's dissipation on every path (taichi_film/model/laws/cohesive.py).

A node of the interface is driven along a prescribed displacement from its anchor:
proportional pulls at five traction angles, "slip, then open" and "open, then slip" at four
amplitudes, and an unload-reload cycle. The work the driver does up to separation, W, is
integrated with the law's own NumPy forces (trapezoids). A mode-independent Gamma gives
W = Gamma A within 2 % on every path, and the booked dissipation gives it to round-off. A
mode-dependent Gamma gives Gamma(psi) A where psi stays fixed, and a value inside
[Gamma_I, Gamma_II] A otherwise. The same paths through the Taichi step (both layouts, f32
and f64) book what the NumPy twin books on the displacements the step reached, and every
step's energy ledger (elastic + stored + dissipated) never rises.
"""
import math

import numpy as np
import pytest

import taichi_film as tf
from taichi_film.model.laws.cohesive import CohesiveLaw, node_area

A = node_area()
F_MAX, K_H, K_N = 0.05, 1.0, 20.0
#: k_t = k_n shear_ratio^2 Gamma_I / Gamma_II = 20 = 20 k_h in each (10 k_h is the least the law allows)
LAWS = {"independent": CohesiveLaw(gamma=0.01, k_n=K_N),
        "bk": CohesiveLaw(gamma=0.01, gamma_ii=0.03, k_n=K_N, shear_ratio=math.sqrt(3.0)),
        "hs": CohesiveLaw(gamma=0.01, k_n=K_N, rule="hs", lam=0.3,
                          shear_ratio=math.sqrt(1.0 + math.tan(0.7 * math.pi / 2) ** 2))}


def opening_reach(law):
    """A separation beyond the final one in every mode (2 Gamma A / strength, the triangle's base)."""
    return 2.5 * law.gamma_shear * A / min(F_MAX, law.shear_ratio * F_MAX) * (1.0 + K_N / law.k_t)


def drive(law, paths):
    """Along each of ``paths`` (P, n, 3) of displacements from the anchor, at once: (W,
    booked, d, the least and largest mixity B = sin^2 psi where it damaged), each (P,).  W
    is the driver's work with the law's forces (trapezoids, each increment at the damage it
    starts from, then the damage advanced at its end point), up to separation."""
    P = len(paths)
    d, booked, work = np.zeros(P), np.zeros(P), np.zeros(P)
    b_lo, b_hi = np.full(P, np.inf), np.full(P, -np.inf)
    for a, b in zip(paths[:, :-1].transpose(1, 0, 2), paths[:, 1:].transpose(1, 0, 2)):
        live = d < 1.0
        f_a, f_b = law.forces(a, d, K_H), law.forces(b, d, K_H)
        work += np.where(live, -0.5 * np.sum((f_a + f_b) * (b - a), axis=1), 0.0)
        B = law.interface(b, d, K_H)[1]            # the mixity the advance sees
        d_new, step = law.advance(b, d, K_H, F_MAX)
        grew = live & (step > 0)
        b_lo, b_hi = np.where(grew, np.minimum(b_lo, B), b_lo), np.where(grew, np.maximum(b_hi, B), b_hi)
        booked += np.where(live, step, 0.0)
        d = np.where(live, d_new, d)
        if not live.any():
            break
    return work, booked, d, b_lo, b_hi


def stack(paths):
    """Paths of different lengths as one (P, n, 3) array, each held at its last point."""
    n = max(len(p) for p in paths)
    return np.stack([np.vstack([p, np.repeat(p[-1:], n - len(p), axis=0)]) for p in paths])


def line(a, b, n):
    return np.asarray(a, float) + np.linspace(0.0, 1.0, n)[:, None] * (np.asarray(b, float) - np.asarray(a, float))


def fixed_angle(law, psi, n=8000):
    """A path that holds the traction angle psi fixed while the node softens: the
    interface's separation grows evenly along the direction tan alpha = (k_n / k_t) tan psi,
    and the node's slip that gives it is taken from the damage reached so far (the slip
    splits between k_h and the softening interface: a straight pull of the node turns)."""
    alpha = math.atan(K_N / law.k_t * math.tan(psi))
    out, d = [], 0.0
    for m in np.linspace(0.0, 1.2 * opening_reach(law), n):
        slip = m * math.sin(alpha) * (law.k_t * (1.0 - d) + K_H * d) / K_H   # delta_t = k_h |u| / (k_t w + k_h d)
        u = np.array([slip, 0.0, m * math.cos(alpha)])
        out.append(u)
        d = float(law.advance(u, d, K_H, F_MAX)[0])
        if d >= 1.0:
            break
    return np.array(out)


def paths(law):
    """name -> path: the issue's families of loading."""
    reach = opening_reach(law)
    f_ii = law.shear_ratio * F_MAX
    slip_reach = 2.5 * law.gamma_shear * A / f_ii + 2.0 * f_ii / K_H
    out = {}
    for s in (0.01, 0.03, 0.06, 0.1):
        out[f"slip {s}, then open"] = np.vstack([line([0, 0, 0], [s, 0, 0], 1000),
                                                 line([s, 0, 0], [s, 0, reach], 8000)])
        out[f"open {s}, then slip"] = np.vstack([line([0, 0, 0], [0, 0, s], 1000),
                                                 line([0, 0, s], [slip_reach, 0, s], 8000)])
    cycle = [line([0, 0, 0], [0.02, 0, 0.1], 1000), line([0.02, 0, 0.1], [0, 0, 0], 1000),
             line([0, 0, 0], [0.04, 0, 0.2], 1000), line([0.04, 0, 0.2], [0.01, 0, 0.05], 1000),
             line([0.01, 0, 0.05], [0.3, 0, 1.5 * reach], 8000)]
    out["unload-reload cycles"] = np.vstack(cycle)
    return out


ANGLES = (0.0, 30.0, 60.0, 80.0, 89.0)


@pytest.mark.parametrize("name", list(LAWS))
def test_a_pull_at_a_fixed_traction_angle_costs_gamma_of_that_angle(name):
    """Proportional in the traction angle, at psi = 0, 30, 60, 80, 89 degrees: W and the
    booked dissipation are Gamma(psi) A (measured: W within 0.1 %, booked to 1e-12), and
    the mixity the node saw while it damaged is sin^2 psi."""
    law = LAWS[name]
    psi = np.radians(ANGLES)
    work, booked, d, b_lo, b_hi = drive(law, stack([fixed_angle(law, p) for p in psi]))
    expected = law.toughness(np.sin(psi) ** 2) * A
    assert (d == 1.0).all()
    np.testing.assert_allclose(booked, expected, rtol=1e-9)
    np.testing.assert_allclose(work, expected, rtol=0.02)
    np.testing.assert_allclose(b_lo, np.sin(psi) ** 2, atol=1e-9)
    np.testing.assert_allclose(b_hi, np.sin(psi) ** 2, atol=1e-9)


@pytest.mark.parametrize("name", list(LAWS))
def test_mixed_paths_cost_gamma_a_node_or_stay_inside_the_modes(name):
    """Slip then open, open then slip (four amplitudes each), unload-reload cycles: a
    mode-independent Gamma costs Gamma A within 2 % on every one (the old law: up to
    1.84 Gamma A); a mode-dependent one lies within [Gamma_I, Gamma_II] A; damage never
    heals (the cycles' reloads start where the unload left it)."""
    law = LAWS[name]
    lo, hi = law.gamma * A, law.gamma_shear * A
    labels, family = zip(*paths(law).items())
    work, booked, d, b_lo, b_hi = drive(law, stack(family))
    assert (d == 1.0).all(), labels
    if name == "independent":
        np.testing.assert_allclose(booked, lo, rtol=1e-9)
        np.testing.assert_allclose(work, lo, rtol=0.02)
    else:
        assert (booked >= lo * (1 - 1e-9)).all() and (booked <= hi * (1 + 1e-9)).all(), booked / lo
        assert (work >= lo * 0.98).all() and (work <= hi * 1.02).all(), work / lo
        assert b_lo.min() < 0.01 and b_hi.max() > 0.99 and (b_hi - b_lo).max() > 0.9  # opening to shear, and across


def test_the_toughness_rules_and_the_derived_stiffness_are_the_stated_formulas():
    bk, hs = LAWS["bk"], LAWS["hs"]
    assert bk.toughness(0.0) == 0.01 and bk.toughness(1.0) == pytest.approx(0.03)
    assert bk.toughness(0.5) == pytest.approx(0.01 + 0.02 * 0.25)
    assert hs.toughness(0.5) == pytest.approx(0.01 * (1 + math.tan(0.7 * math.radians(45.0)) ** 2))
    for law in LAWS.values():  # Turon's consistency: k_t = k_n (f_II / f_max)^2 Gamma_I / Gamma_II
        assert law.k_t == pytest.approx(K_N * law.shear_ratio ** 2 * law.gamma / law.gamma_shear, rel=1e-12)
        assert law.k_t == pytest.approx(K_N, rel=1e-12)
    # the peak tractions of pure opening and pure shear are f_max and shear_ratio f_max (measured
    # 1e-5 and 0.44 % over at 10,000 increments: in shear the damage, taken from the slip at the
    # damage before, lags the interface's share of a slip that grows as it softens)
    for law in LAWS.values():
        strengths = np.array([F_MAX, law.shear_ratio * F_MAX])
        s = np.linspace(0.0, 3 * strengths.max() * (1 / K_H + 1 / law.k_t + 1 / K_N), 10_001)
        u = s[None, :, None] * np.array([[0, 0, 1.0], [1.0, 0, 0]])[:, None, :]
        d, peak = np.zeros(2), np.zeros(2)
        for x in u.transpose(1, 0, 2):
            d = law.advance(x, d, K_H, F_MAX)[0]
            peak = np.maximum(peak, np.abs(law.forces(x, d, K_H)).max(axis=1))
        np.testing.assert_allclose(peak, strengths, rtol=1e-2)
    # an intact attached node feels the paper's k_h; a damaged one less; a separated one none
    assert law.secant(K_H, 0.0) == pytest.approx(K_H, rel=1e-15)
    assert 0 < law.secant(K_H, 0.5) < K_H and law.secant(K_H, 1.0) == 0.0


# ------------------------------------------------------------------ through the Taichi step
def step_paths(law):
    reach = opening_reach(law)
    return {"slip, then open": np.vstack([line([0, 0, 0], [0.06, 0, 0], 50), line([0.06, 0, 0], [0.06, 0, reach],
                                                                                   300)]),
            "open, then slip": np.vstack([line([0, 0, 0], [0, 0, 0.06], 50), line([0, 0, 0.06], [2.0, 0, 0.06],
                                                                                   300)]),
            "cycle": np.vstack([line([0, 0, 0], [0.03, 0, 0.15], 80), line([0.03, 0, 0.15], [0, 0, 0], 50),
                                line([0, 0, 0], [0.2, 0, 1.2 * reach], 300)])}


def pull_through_the_step(make_sim, law, path, layout, precision):
    """A periodic 8 x 8 film at eps = 0 held at the path's displacement (the same at every
    node: no film force) and stepped once per point; after each step the NumPy twin
    advances from the displacement the step reached.  Returns (booked per node by the
    step, by the twin, the largest rise of the ledger over the total, detached)."""
    params = tf.Params(eps=0.0, k_h=K_H, f_max=F_MAX, dtau=1e-3)
    sim = make_sim(params, tf.PeriodicBox(8, 8), cohesive=law, layout=layout, precision=precision)
    d, twin, rise, scale = 0.0, 0.0, 0.0, 0.0
    for u in path:
        sim.set_displacements(np.broadcast_to(u, (sim.nodes, 3)).copy())
        before = sim.energy() + sim.dissipated()
        sim.step(1)
        after = sim.energy() + sim.dissipated()
        rise, scale = max(rise, after - before), max(scale, abs(before))
        reached = sim.displacements()[0]
        d, step = law.advance(reached, d, K_H, F_MAX)
        twin += float(step)
        if sim.detached().all():
            break
    return sim.dissipated() / sim.nodes, twin, rise / scale, bool(sim.detached().all())


@pytest.mark.parametrize("name, precision", [("independent", "f64"), pytest.param("hs", "f64", marks=pytest.mark.slow),
                                             pytest.param("independent", "f32", marks=pytest.mark.slow),
                                             pytest.param("hs", "f32", marks=pytest.mark.slow)])
# the lane step's ledger runs in the slow tier (9 s of compiling on a cold cache): the fast
# tier holds the cohesive lane step to the per-node one (test_cohesive.py, f64-24)
@pytest.mark.parametrize("layout", ["nodes", pytest.param("lanes", marks=pytest.mark.slow)])
def test_the_step_books_what_the_law_books_on_every_path(make_sim, layout, name, precision):
    """Slip then open, open then slip, a cycle, through the step: every node separates,
    having booked Gamma A (mode-independent; 1e-9 in f64, 1e-4 in f32), or a value inside
    [Gamma_I, Gamma_II] A that the NumPy twin books on the same displacements (1e-8, 1e-3);
    elastic + stored + dissipated never rises in a step (1e-12, 1e-6 of the total)."""
    tol = {"f64": 1e-9, "f32": 1e-4}[precision]
    law = LAWS[name]
    for label, path in step_paths(law).items():
        step, twin, rise, gone = pull_through_the_step(make_sim, law, path, layout, precision)
        assert gone, label
        assert step == pytest.approx(twin, rel=10 * tol), label
        if name == "independent":
            assert step == pytest.approx(law.gamma * A, rel=tol), label
        else:
            assert law.gamma * A * (1 - tol) <= step <= law.gamma_shear * A * (1 + tol), label
        assert rise <= {"f64": 1e-12, "f32": 1e-6}[precision], label


# ------------------------------------------------------------------ the ledger in every scene
DELAMINATION_SCENES = ("brain_like", "halted_blister", "polygonal", "branching", "telephone_cord", "guided_cords",
                       "cohesive_cord", "deposition", "random_defects")


@pytest.mark.parametrize("name", DELAMINATION_SCENES)
def test_the_energy_ledger_never_rises_on_every_scenes_film(make_sim, name):
    """Each delamination scene's film (its eps, k_h, k_b, k_nu; f_max as the peak force, at
    most 0.02 so that the seed's edge softens within the run) on 32 x 32 with a buckled
    seed, under the cohesive law at 0.6 G0 (mode-independent; the scene's own law where it
    has one): elastic + stored + dissipated never rises in any of 300 steps (1e-12 of the
    total, f64), while the interface dissipates."""
    from helpers import seed_blister

    from taichi_film.model.plate import G0
    from taichi_film.presets import scene

    s = scene(name)
    params = s.params.replace(eps=s.params.eps if s.params.eps > 0 else 0.05, f_max=min(s.params.f_max, 0.02))
    spec = dict(s.cohesive) if s.cohesive else {"gamma": 0.6 * G0(params)}
    sim = make_sim(params, tf.PeriodicBox(32, 32), precision="f64", cohesive=CohesiveLaw(**spec))
    seed_blister(sim, radius=6.0, stage1_steps=1000)
    total = [sim.energy() + sim.dissipated()]
    for _ in range(300):
        sim.step(1)
        total.append(sim.energy() + sim.dissipated())
    total = np.array(total)
    assert sim.dissipated() > 0, "the case must damage the interface"
    assert np.diff(total).max() <= 1e-12 * np.abs(total).max(), np.diff(total).max() / np.abs(total).max()
