"""The delamination protocol, the event schedule, and the region measures."""
import math

import numpy as np
import pytest

import taichi_film as tf
from taichi_film.analysis import label_regions, region_sizes, state_metrics
from taichi_film.model.lattice import reference_positions
from taichi_film.studies.protocol import Seed, Stage1, relax_seed, run_schedule, seed_film, start_stage2


def test_seed_is_a_rotated_rectangle_of_the_requested_area():
    nx = ny = 60
    xy = reference_positions(nx, ny, 1.0)
    box = (nx, ny * math.sqrt(3) / 2)
    seed = Seed(length=20, width=8, angle=0.35)
    mask = seed.mask(xy, box)
    node_area = math.sqrt(3) / 2
    assert mask.sum() * node_area == pytest.approx(20 * 8, rel=0.08)
    # rotated: the long principal axis of the nodes points at the seed's angle
    w, v = np.linalg.eigh(np.cov(xy[mask].T))
    axis = v[:, np.argmax(w)]
    assert math.atan2(axis[1], axis[0]) % math.pi == pytest.approx(0.35, abs=0.03)


def test_seed_wraps_around_the_periodic_box():
    nx = ny = 40
    xy = reference_positions(nx, ny, 1.0)
    box = (nx, ny * math.sqrt(3) / 2)
    centred = Seed(length=12, width=4, angle=0.0).mask(xy, box).sum()
    at_corner = Seed(length=12, width=4, angle=0.0, centre=(0.0, 0.0)).mask(xy, box)
    assert at_corner.sum() == pytest.approx(centred, abs=4)
    assert region_sizes(at_corner, nx, ny).size == 1  # one region across the corner


def test_seed_perturbation_is_reproducible_and_positive():
    xy = reference_positions(40, 40, 1.0)
    box = (40, 40 * math.sqrt(3) / 2)
    seed = Seed(length=12, width=6)
    a = seed.heights(xy, box, np.random.default_rng(3))
    b = seed.heights(xy, box, np.random.default_rng(3))
    c = seed.heights(xy, box, np.random.default_rng(4))
    np.testing.assert_array_equal(a, b)
    assert np.any(a != c) and a.min() >= 0 and a.max() <= seed.height + seed.noise
    assert np.all(a[~seed.mask(xy, box)] == 0)


@pytest.mark.parametrize("kwargs, message", [
    (dict(length=0), "seed length=0 is out of range"), (dict(width=-1), "seed width=-1 is out of range"),
    (dict(centre=(1.5, 0.5)), "seed centre"), (dict(noise=-0.1), "seed noise"),
])
def test_bad_seeds(kwargs, message):
    with pytest.raises(ValueError, match=message):
        Seed(**kwargs)


def test_stage1_ends_stationary_without_detachment_and_stage2_starts_at_tau_zero(make_sim):
    params = tf.Params(eps=0.09, k_h=0.01, f_max=0.03)
    sim = make_sim(params, tf.PeriodicBox(40, 40))
    mask = seed_film(sim, Seed(length=12, width=5), np.random.default_rng(1))
    steps, settled = relax_seed(sim, Stage1(check_steps=500, tolerance=1e-5, max_steps=50_000))
    assert settled and steps < 50_000
    np.testing.assert_array_equal(sim.detached(), mask)  # f_max = infinity: nothing detached
    assert sim.heights().max() > 0.5  # the seed buckled
    h = sim.heights()
    sim.step(500)
    assert np.abs(sim.heights() - h).max() < 1e-5  # stationary by the documented criterion
    assert sim.tau > 0
    start_stage2(sim, params.f_max)
    assert sim.tau == 0.0 and sim.steps == 0
    assert np.all(sim.f_max() == params.f_max)


def test_schedule_fires_each_handler_at_its_times(make_sim):
    sim = make_sim(tf.Params(eps=0.05, k_h=0.01), tf.PeriodicBox(8, 8))
    seen = {"a": [], "b": []}
    run_schedule(sim, 9.0, [([0, 3, 6, 9], lambda s: seen["a"].append(s.tau)),
                            ([1.0, 100.0], lambda s: seen["b"].append(s.tau))])
    assert seen["a"] == pytest.approx([0, 3, 6, 9])
    assert seen["b"] == pytest.approx([1.2])  # the first step past tau = 1; 100 is beyond the end
    assert sim.tau == pytest.approx(9.0)


@pytest.mark.parametrize("nx, ny", [(4, 4), (12, 10), (30, 8), (10, 2)])
def test_regions_are_those_of_a_walk_along_the_bonds(nx, ny):
    """label_regions (the lattice sheared onto a grid and joined across its edges) against
    a breadth-first walk along neighbour_table's bonds, numbered by first node, on random
    masks near the percolation threshold (where regions wind across both seams)."""
    from collections import deque

    from taichi_film.model.lattice import neighbour_table

    table = neighbour_table(nx, ny)
    rng = np.random.default_rng(7)
    for p in (0.3, 0.5, 0.7, 1.0):
        mask = rng.random(nx * ny) < p
        walk = np.full(nx * ny, -1)
        count = 0
        for start in np.flatnonzero(mask):
            if walk[start] >= 0:
                continue
            walk[start] = count
            queue = deque([start])
            while queue:
                node = queue.popleft()
                for other in table[node]:
                    if mask[other] and walk[other] < 0:
                        walk[other] = count
                        queue.append(other)
            count += 1
        found, labels = label_regions(mask, nx, ny)
        assert found == count
        np.testing.assert_array_equal(labels, walk)


def test_regions_respect_the_periodic_boundaries():
    nx = ny = 12
    mask = np.zeros((ny, nx), bool)
    mask[:, 0] = mask[:, nx - 1] = True      # a band across the x seam: one region
    mask[5, 4:7] = True                      # a separate blob
    count, labels = label_regions(mask.ravel(), nx, ny)
    assert count == 2
    assert sorted(region_sizes(mask.ravel(), nx, ny)) == [3, 24]
    # two full stripes across the box cut the attached film into two islands
    stripes = np.zeros((ny, nx), bool)
    stripes[2] = stripes[8] = True
    metrics = state_metrics(0.0, 1.0, stripes.ravel(), np.zeros((ny, nx)), nx, ny)
    assert metrics.detached_clusters == 2 and metrics.attached_islands == 2
    assert metrics.delaminated_fraction == pytest.approx(2 / 12)
    assert metrics.largest_cluster_fraction == pytest.approx(1 / 12)


def _mask_from(fn, nx, ny):
    xy = reference_positions(nx, ny, 1.0)
    return fn(xy[:, 0], xy[:, 1])


def test_skeleton_of_a_band_across_the_box_has_no_tips():
    from taichi_film.analysis import skeleton_stats
    nx, ny = 40, 40
    band = _mask_from(lambda x, y: np.abs(y - 17) < 3, nx, ny)
    stats = skeleton_stats(band, nx, ny)
    assert stats.tips == 0 and stats.junctions == 0
    assert stats.length == pytest.approx(nx, rel=0.05)  # one line across the periodic box
    assert stats.mean_width == pytest.approx(6, rel=0.15)


def test_skeleton_of_a_three_armed_star_has_three_tips_and_one_junction():
    from taichi_film.analysis import skeleton_stats
    nx, ny = 60, 60
    cx, cy = 30, 26

    def star(x, y):
        d = np.zeros_like(x, bool)
        for angle in (0.3, 0.3 + 2 * np.pi / 3, 0.3 + 4 * np.pi / 3):
            along = (x - cx) * np.cos(angle) + (y - cy) * np.sin(angle)
            across = -(x - cx) * np.sin(angle) + (y - cy) * np.cos(angle)
            d |= (along > -1) & (along < 18) & (np.abs(across) < 2.5)
        return d

    stats = skeleton_stats(_mask_from(star, nx, ny), nx, ny)
    assert (stats.tips, stats.junctions) == (3, 1)


def test_cord_stats_of_a_synthetic_undulating_cord():
    from taichi_film.analysis import cord_stats
    nx, ny = 200, 60
    xy = reference_positions(nx, ny, 1.0)
    x, y = xy[:, 0], xy[:, 1]
    centre = 26 + 3 * np.sin(2 * np.pi * x / 25)
    inside = (np.abs(y - centre) < 5) & (x > 20) & (x < 180)
    heights = np.where(inside, 4 * np.cos(np.pi * (y - centre) / 10) ** 2, 0)
    c = cord_stats(inside, heights, nx, ny)
    assert c.length == pytest.approx(160, abs=2)
    assert c.wavelength == pytest.approx(25, rel=0.1)
    assert c.lateral_amplitude == pytest.approx(3, rel=0.2)
    assert c.crest == pytest.approx(4, rel=0.05)
    assert not c.capped
    # a wave of 100 l0 on the same cord: under three periods, so only a lower bound is reported
    centre = 26 + 3 * np.sin(2 * np.pi * x / 100)
    inside = (np.abs(y - centre) < 5) & (x > 20) & (x < 180)
    heights = np.where(inside, 4 * np.cos(np.pi * (y - centre) / 10) ** 2, 0)
    long_wave = cord_stats(inside, heights, nx, ny)
    assert long_wave.capped and long_wave.wavelength < 100
