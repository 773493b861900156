"""Skipping the film at rest (Simulation(rest_delta=...), taichi_film/model/lanes/).

A row is updated only if a row within two of it changed in the step before.  With
rest_delta = 0 that skips only rows that would come out of the step unchanged, so the
run is bitwise the full-lattice run; these tests check that on a film with a lifted,
detaching seed, across calls of odd length, checkpoints and every way of changing the
state from Python, and that the skipping really skipped (or the equality says nothing).
"""

import numpy as np
import pytest

import taichi_film as tf
from taichi_film.model.lanes import band_edges
from taichi_film.model.lattice import ATTACHED

# f32 (the scenes' precision: in f64 a disturbance reaches every row of a small lattice
# above rounding, so no row ever comes to rest bitwise), nx = 28: L = 4 lanes of W = 7
# cells (the rows at rest do not depend on the lane count, and L = 4 compiles in a third of
# the time of L = 8: 4-6 s against 14-16 s per kernel on a cold cache); 60 rows, two bands.
# A stiff substrate (k_h = 1, L2 = 1 l0) keeps the rows far from the seed (row 20) still:
# rows 45-55 are at rest after 50 steps.
NX, NY = 28, 60
FAR = 50 * NX + 5  # a node in row 50


def film(make_sim, rest_delta, layout="lanes"):
    """A compressed attached film with a lifted seed that detaches nodes as it grows.  In
    the "tiles" layout a row's W = 7 cells are 7 tiles of 4 consecutive nodes."""
    params = tf.Params(eps=0.07, k_h=1.0, k_b=0.05, k_nu=0.0, f_max=0.02, dtau=0.3)
    sim = make_sim(params, tf.PeriodicBox(NX, NY), precision="f32", layout=layout, rest_delta=rest_delta)
    x, y = sim.anchors().T
    xc, yc = sim.anchors()[20 * NX + 12]
    r = np.hypot(x - xc, y - yc)
    seed = r < 3.5
    sim.detach(seed)
    u = np.zeros((sim.nodes, 3))
    u[:, 2] = np.where(seed, 0.4 * np.cos(np.pi * r / 7.0) ** 2, 0.0)
    sim.set_displacements(u)
    return sim


def advance(sim, calls=(100, 37, 163)):
    """Steps in calls of odd and even length (a launch's flags end in either buffer)."""
    detached = sum(sim.step(n) for n in calls)
    return detached, sim.active_fraction()


def state(sim):
    return sim.displacements(), sim.status()


def assert_same(a, b):
    np.testing.assert_array_equal(a[0], b[0])
    np.testing.assert_array_equal(a[1], b[1])


@pytest.mark.parametrize("layout", [pytest.param("lanes", marks=pytest.mark.slow), "tiles"])
def test_skipping_with_delta_zero_is_bitwise_the_full_lattice(make_sim, layout):
    # one after the other, each closed before the next: they share one set of fields, so the
    # step is compiled once for it (a kernel is compiled for every set of fields it is given)
    if layout == "tiles":  # the compiled full-lattice step differs by an ulp: every tile counted as moving
        full = film(make_sim, 0.0, layout)
        full.rest_delta = -1.0
    else:
        full = film(make_sim, None, layout)
    full_detached, full_fraction = advance(full)
    full_state = state(full)
    full.close()
    skip = film(make_sim, 0.0, layout)
    assert skip.skipping and skip.tiled == (layout == "tiles")
    skip_detached, skip_fraction = advance(skip)
    assert full_fraction == 1.0
    assert skip_fraction < 0.9, "the case must skip rows, or the equality tests nothing"
    assert skip_detached == full_detached > 0, "the case must detach nodes while rows are skipped"
    assert_same(state(skip), full_state)


@pytest.mark.parametrize("layout, share", [pytest.param("lanes", 1.0, marks=pytest.mark.slow), ("tiles", 3 / 7)])
def test_a_film_wholly_at_rest_skips_every_band_and_clears_the_flags_it_would_write(make_sim, layout, share):
    """The step's quiet path: with no row flagged in the step before, a band skips its sweep
    whole.  Flags set in the other buffer (a step two steps back) must be cleared by the
    quiet step, as a sweep would clear them; left, the next step would update those rows.
    A flag is a mask of a row's tiles: 1 is the whole row (lanes), or its first tile
    (tiles), which with its neighbours either side (the last tile: the periodic wrap) is
    3 of the row's 7."""
    sim = film(make_sim, 0.0, layout)
    sim.step(1)
    lf = sim._fields.lanes(sim.lanes)
    before = state(sim)
    sim.active_fraction()
    stale = np.zeros((2, NY), np.int32)
    stale[1, 10:14] = 1  # buffer 1 is read by the launch's second step
    lf.changed.from_numpy(stale)
    sim.step(2)
    assert sim.active_fraction() == 0.0
    assert not lf.changed.to_numpy().any()
    assert_same(state(sim), before)  # the seed has forces on it: only a skipped sweep leaves it so
    stale[0, 10] = 1  # one row flagged in the step before: the sweeps run again
    lf.changed.from_numpy(stale)
    sim.step(1)
    assert sim.active_fraction() == pytest.approx(5 / NY * share)  # rows 8 .. 12


@pytest.mark.parametrize("change", ["set_displacements", "set_positions", "detach", "clamp", "set_k_h",
                                    "set_f_max", "load_state_arrays"])
def test_a_state_changed_from_python_wakes_the_rows_at_rest(make_sim, change):
    """A far row, asleep, is changed between calls of step: it must move again (a run
    that kept its flags would leave the changed row where it was put)."""
    runs = []
    for rest_delta in (None, 0.0):
        sim = film(make_sim, rest_delta)
        advance(sim, (200,))
        assert sim.state_arrays()["moving"][50] == 0 if rest_delta == 0.0 else True  # asleep
        far = np.zeros(sim.nodes, bool)
        far[FAR] = True
        if change == "set_displacements":
            u = sim.displacements()
            u[far, 0] += 0.05
            sim.set_displacements(u)
        elif change == "set_positions":
            p = sim.positions()
            p[far, 1] += 0.05
            sim.set_positions(p)
        elif change == "detach":
            sim.detach(far)
        elif change == "clamp":
            u = sim.displacements()
            u[far, 0] += 0.05
            sim.set_displacements(u)
            sim.step(1)
            sim.clamp(far)
        elif change == "set_k_h":
            sim.set_k_h(np.where(far, 0.3, sim.params.k_h))
        elif change == "set_f_max":
            sim.set_f_max(np.where(far | (sim.status() == ATTACHED), 0.0, 1.0))  # everything attached detaches
        else:
            arrays = sim.state_arrays()
            arrays["u"] = arrays["u"].copy()
            arrays["u"][50, 5, 0] += 0.05
            arrays.pop("moving", None)
            sim.load_state_arrays(arrays)
        if rest_delta is not None:  # every row counts as moving again
            assert sim.state_arrays()["moving"].all()
        advance(sim, (50,))
        runs.append(state(sim))
        sim.close()  # the next takes its fields, and their compiled kernels
    assert_same(runs[1], runs[0])


@pytest.mark.slow
def test_a_checkpoint_carries_the_rows_at_rest(make_sim):
    """With delta > 0 what is skipped depends on the flags: a run stopped and resumed
    from state_arrays is bitwise the straight run (and reports the same active
    fraction, metrics.csv's column), and one resumed without the flags is not (so the
    flags matter, and the checkpoint must hold them)."""
    straight = film(make_sim, 1e-4)
    straight.step(150)
    straight.step(150)
    first = film(make_sim, 1e-4)
    first.step(150)
    arrays = first.state_arrays()
    assert arrays["moving"].shape == (NY,) and 0 < arrays["moving"].sum() < NY
    resumed = film(make_sim, 1e-4)
    resumed.load_state_arrays(arrays)
    resumed.step(150)
    assert_same(state(resumed), state(straight))
    assert resumed.active_fraction() == straight.active_fraction() < 1
    forgetful = film(make_sim, 1e-4)
    forgetful.load_state_arrays({k: v for k, v in arrays.items() if k != "moving"})
    forgetful.step(150)
    assert not np.array_equal(forgetful.displacements(), straight.displacements())


@pytest.mark.slow
def test_with_delta_above_zero_the_energy_still_never_rises(make_sim):
    """Freezing rows is descent on the others: the overdamped energy cannot rise."""
    sim = film(make_sim, 1e-4)
    energies = []
    for _ in range(15):
        sim.step(20)
        energies.append(sim.energy())
    assert sim.active_fraction() < 0.9
    assert np.all(np.diff(energies) <= 1e-6 * abs(energies[0]))  # f32 rounding of the sum's terms


def test_bands_share_the_moving_rows():
    """The band edges split the rows that will move (a changed row and two either side)
    equally, each band at least 4 rows; a band's share of rows at rest costs little."""
    changed = np.zeros((2, NY), np.int32)
    changed[0, 30:34] = 1  # moving rows 28 .. 35
    edges = band_edges(2, 2, NY, changed[0])
    assert edges[0] == 0 and edges[2] == NY and 31 <= edges[1] <= 33
    changed[0, :] = 0
    changed[0, 1] = 1  # moving rows 59, 0 .. 3: the first band would be under 4 rows
    assert band_edges(2, 2, NY, changed[0])[1] >= 4
    assert list(band_edges(2, 2, NY, None)) == [0, 30, NY]  # the full lattice: rows alike


@pytest.mark.parametrize("bad", [-1e-6, float("nan"), float("inf"), True, "0"])
def test_a_bad_rest_delta_is_refused_by_name(make_sim, bad):
    with pytest.raises(ValueError, match="rest_delta="):
        make_sim(tf.Params(), tf.PeriodicBox(NX, NY), layout="lanes", rest_delta=bad)


def test_the_per_node_layout_does_not_skip_and_says_so(make_sim):
    sim = make_sim(tf.Params(), tf.PeriodicBox(8, 8), rest_delta=0.0)
    assert sim.lanes is None and not sim.skipping
    sim.step(10)
    assert sim.active_fraction() == 1.0 and "moving" not in sim.state_arrays()


@pytest.mark.slow
def test_the_default_tolerance_keeps_a_growing_blister_within_the_bar(make_sim):
    """The comparison of benchmarks/active_tiles.py on a small lattice: the protocol (a
    lifted seed, stage 1, then detachment) of Fig. 7 on 96^2 in f32 to tau = 3,000 (the
    blister grows 0.034 -> 0.060; 0.39 of the rows updated), with the default rest_delta
    against the full lattice, the delaminated fraction within 1 % (relative) at every
    check and the final detached masks overlapping by >= 98 % (IoU), with rows skipped."""
    from taichi_film.studies.protocol import Seed, Stage1, relax_seed, seed_film, start_stage2
    from taichi_film.model.stepping import REST_DELTA

    runs = []
    for rest_delta in (None, REST_DELTA):
        params = tf.Params(eps=0.085, k_h=1.0, k_b=0.05, k_nu=0.0, f_max=0.03 * 3 ** 0.5, dtau=0.3)  # Fig. 7
        sim = make_sim(params, tf.PeriodicBox(96, 96), precision="f32", rest_delta=rest_delta)
        assert sim.lanes and sim.skipping == (rest_delta is not None)
        seed_film(sim, Seed(), np.random.default_rng(1))
        relax_seed(sim, Stage1(max_steps=3000))
        start_stage2(sim, params.f_max)
        sim.active_fraction()
        fractions = []
        for _ in range(25):
            sim.step(400)
            fractions.append(sim.delaminated_fraction())
        runs.append((np.array(fractions), sim.detached(), sim.active_fraction()))
    (full, full_mask, _), (skip, skip_mask, active) = runs
    assert full[-1] > 1.5 * full[0], "the blister must grow, or the comparison says little"
    assert active < 0.95, "rows must be skipped"
    assert np.max(np.abs(skip - full) / full) <= 0.01
    assert (skip_mask & full_mask).sum() / (skip_mask | full_mask).sum() >= 0.98
