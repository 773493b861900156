"""The lane-packed step (taichi_film/model/lanes/) against the per-node step it replaces on the CPU.

Lane l of cell (j, b) is node (j, l W + b) (layout "lanes") or (j, b L + l) ("tiles"); the
lattices below put W = 1 (one cell per row: both x-neighbours are the same cell, rotated,
or its own lanes shifted), odd W and W > 2 under test, with rows of
both parities, clamped nodes, per-node k_h and f_max, Poisson and bending on, and nodes
detaching during the steps.
"""
import numpy as np
import pytest

import taichi_film as tf
from taichi_film.model import backend, lanes
from taichi_film.model.film import constants as film_constants

# measured largest relative difference of the displacements after 30 steps, lanes against
# nodes: f64 8e-16, f32 1.6e-7 (the bounds asked of the lane step: 1e-13 and 1e-6, about 100x and 6x)
TOLERANCE = {"f64": 1e-13, "f32": 1e-6}


def run(make_sim, layout, nx, ny, precision, scheme, k_nu, steps=30):
    params = tf.Params(k_b=0.05, k_nu=k_nu, k_h=0.05, eps=0.09, f_max=0.03, dtau=0.2)
    sim = make_sim(params, tf.PeriodicBox(nx, ny), precision=precision, scheme=scheme, layout=layout)
    rng = np.random.default_rng(11)
    u = rng.normal(0, 0.05, (sim.nodes, 3))
    u[:, 2] = np.abs(u[:, 2])
    sim.set_displacements(u, lift_attached=True)
    sim.detach(rng.random(sim.nodes) < 0.3)
    sim.clamp(rng.random(sim.nodes) < 0.05)
    sim.set_k_h(rng.uniform(0.01, 0.1, sim.nodes))
    sim.set_f_max(rng.uniform(0.002, 0.04, sim.nodes))
    attached = sim.attached()
    detached = sim.step(steps)
    assert detached == np.count_nonzero(attached & sim.detached())  # step counts what it detached
    return sim, detached


# k_nu = 0 (the paper's nu = 1/3) leaves the Poisson term out of the compiled step, which
# cut the lane tests' compile time from ~125 s to ~57 s on a cold cache; the two W = 3
# cases in f64 keep it in
@pytest.mark.parametrize("layout, precision, nx, ny, scheme, k_nu", [
    ("lanes", "f64", 4, 6, "semi-implicit", 0.0),    # L = 4, W = 1
    ("tiles", "f64", 4, 6, "semi-implicit", 0.0),
    pytest.param("lanes", "f64", 12, 8, "semi-implicit", 0.1, marks=pytest.mark.slow),   # W = 3
    pytest.param("tiles", "f64", 12, 8, "semi-implicit", 0.1, marks=pytest.mark.slow),
    pytest.param("lanes", "f64", 12, 8, "explicit", 0.1, marks=pytest.mark.slow),
    pytest.param("lanes", "f32", 24, 8, "semi-implicit", 0.0, marks=pytest.mark.slow),   # L = 8, W = 3
], ids=["f64-W1", "tiles-f64-W1", "f64-W3", "tiles-f64-W3", "f64-W3-explicit", "f32-W3"])
def test_the_lane_step_is_the_per_node_step(make_sim, layout, precision, nx, ny, scheme, k_nu):
    """Defects this catches (each put in once): the block-edge rotation the wrong way,
    the odd-row shift dropped in the interior cells, a lane that detaches without its
    k_h set to zero, the explicit and implicit updates swapped; and in either step, a
    detachment counted 0 or 2 times.  In the tiles layout, a diagonal neighbour's shift
    taken for the wrong parity of row, or the lanes shifted the wrong way."""
    lanes_sim, lanes_detached = run(make_sim, layout, nx, ny, precision, scheme, k_nu)
    nodes_sim, nodes_detached = run(make_sim, "nodes", nx, ny, precision, scheme, k_nu)
    assert lanes_sim.lanes == lanes.lane_width(nx, precision) and nodes_sim.lanes is None
    assert lanes_sim.tiled == (layout == "tiles")
    assert nodes_detached > 0, "the case must detach nodes during the steps"
    assert lanes_detached == nodes_detached
    np.testing.assert_array_equal(lanes_sim.status(), nodes_sim.status())
    np.testing.assert_array_equal(lanes_sim.k_h() == 0, nodes_sim.k_h() == 0)
    a, b = lanes_sim.displacements(), nodes_sim.displacements()
    assert np.max(np.abs(a - b)) / np.max(np.abs(b)) < TOLERANCE[precision]
    assert np.all(a[lanes_sim.clamped()] == b[nodes_sim.clamped()])


def test_auto_takes_lanes_above_the_serial_size_only(make_sim):
    assert make_sim(tf.Params(), tf.PeriodicBox(96, 96)).lanes == 4  # f64: 96 = 24 x 4
    assert make_sim(tf.Params(), tf.PeriodicBox(8, 8)).lanes is None  # serial per-node kernel
    assert make_sim(tf.Params(), tf.PeriodicBox(98, 98)).lanes is None  # no lane count divides 98 in f64


def test_auto_takes_tiles_where_the_film_at_rest_is_skipped(make_sim):
    assert not make_sim(tf.Params(), tf.PeriodicBox(96, 96)).tiled
    assert make_sim(tf.Params(), tf.PeriodicBox(96, 96), rest_delta=0.0).tiled
    assert not make_sim(tf.Params(), tf.PeriodicBox(96, 96), rest_delta=0.0, layout="lanes").tiled
    assert not make_sim(tf.Params(), tf.PeriodicBox(98, 98), rest_delta=0.0).tiled  # by node: neither


def test_a_row_is_cut_into_at_most_30_tiles():
    """Tiles of the fewest cells that keep a row within 30 tiles, for every width (a
    mutation run found ``-(-w // 30)`` taken for ``~w // 30``, tiles twice as coarse at
    widths that are multiples of 30, unseen by the widths tested before)."""
    assert lanes.tiling(25, False) == (1, 25)  # strided: a cell spans the row
    assert lanes.tiling(25, True) == (25, 1)
    assert lanes.tiling(256, True) == (29, 9)  # the last tile 4 cells
    assert lanes.tiling(1, True) == (1, 1)
    for width in range(1, 200):
        tiles, cells = lanes.tiling(width, True)
        assert cells == -(-width // 30) and tiles == -(-width // cells) and tiles <= 30, width


@pytest.mark.parametrize("layout, message", [("rows", "layout='rows' is not known"),
                                             ("lanes", "no lane count of .* divides nx=14")])
def test_a_layout_that_cannot_be_had_is_refused(make_sim, layout, message):
    with pytest.raises(ValueError, match=message):
        make_sim(tf.Params(), tf.PeriodicBox(14, 8), layout=layout)


def test_a_diverging_lane_step_stops_and_leaves_the_state_readable(make_sim):
    """The lanes are unpacked into the per-node fields even when the step raises."""
    sim = make_sim(tf.Params(), tf.PeriodicBox(4, 6), layout="lanes")  # the W = 1 case's kernels
    u = np.zeros((sim.nodes, 3))
    sim.detach(np.ones(sim.nodes, bool))
    u[5, 2] = 1.0
    sim.set_displacements(u, lift_attached=True)
    sim.step(10)
    moved = sim.displacements()
    assert np.all(np.isfinite(moved)) and moved[5, 2] < 1.0
    sim._fields.u[0, 3] = [np.nan, 0.0, 0.0]
    with pytest.raises(tf.SimulationDiverged, match="non-finite"):
        sim.step(100)
    assert np.isnan(sim.displacements()).any()


def packed(sim):
    """The lane fields of ``sim`` with its per-node state packed into them."""
    f = sim._fields
    lf = f.lanes(sim.lanes)
    sim._engine.transfer.pack(f, lf)
    return f, lf


@pytest.mark.slow
@pytest.mark.cores
@pytest.mark.skipif(backend.available_cores() < 2, reason="two bands need two cores")
def test_the_step_is_bitwise_the_same_in_one_band_and_in_two(make_sim):
    """The bands split 10 rows 5 + 5 (the second band starts on an odd row; the wrap across the last row
    in the other band); a band that read a neighbour band's rows before the barrier, or a
    ghost column filled from the wrong row, changes the result."""
    results = []
    for bands in (1, 2):
        sim, _ = run(make_sim, "lanes", 12, 10, "f64", "semi-implicit", 0.1, steps=0)
        f, lf = packed(sim)
        p = sim.params
        lf.barrier[None] = 0
        lf.edges.from_numpy(np.array([0, 5, 10] if bands == 2 else [0, 10, 10], np.int32)[:lf.bands + 1])
        lf.changed.fill(1)
        engine = sim._engine
        run_t = lanes.run_type(sim._real)
        engine.steps(lf, f, engine.lane_state, film_constants(sim._real, p, p.dtau / p.k_s),
                     run_t(delta=0.0, limit=1e6, n=30, bands=bands, tiles=1, tile_cells=lf.width, zero=0))
        assert lf.barrier[None] == bands * 61  # the ghost fill's barrier and two per step
        results.append((lf.u.to_numpy(), lf.status.to_numpy()))
    np.testing.assert_array_equal(results[0][0], results[1][0])
    np.testing.assert_array_equal(results[0][1], results[1][1])


@pytest.mark.parametrize("bad, count", [(np.nan, 1), (np.inf, 1), (-np.inf, 1), (50.0, 1), (2.0, 0)])
def test_the_lane_check_counts_non_finite_and_runaway_components(make_sim, bad, count):
    sim = make_sim(tf.Params(), tf.PeriodicBox(12, 8), layout="lanes")
    sim._fields.u[3, 1] = [0.0, bad, 0.0]  # node 37 (set_displacements refuses non-finite values)
    f, lf = packed(sim)
    assert sim._engine.transfer.unsound(lf, 10.0) == count


@pytest.mark.skipif(backend.available_cores() < 2, reason="two bands need two cores")
def test_bands_fall_back_to_one_while_they_do_not_get_a_core_each():
    """A launch of two bands that got one core's worth of CPU time (another run sharing
    the cores) sends the next ``backoff`` launches to one band; launches too short to
    tell, and launches that used both cores, change nothing."""
    policy = lanes.BandPolicy(backoff=3)
    assert policy.bands(100, 2) == 2
    policy.record(2, wall=0.005, cpu=0.005)   # too short to say
    policy.record(2, wall=0.10, cpu=0.19)     # both cores busy
    assert policy.bands(100, 2) == 2
    policy.record(2, wall=0.10, cpu=0.11)     # the bands took turns
    assert [policy.bands(100, 2) for _ in range(4)] == [1, 1, 1, 2]
    policy.record(1, wall=0.10, cpu=0.10)     # one band is never contended
    assert policy.bands(100, 2) == 2
    assert policy.bands(6, 2) == 1            # at least 4 rows a band
