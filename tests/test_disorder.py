"""The disordered interface: the random field's statistics against its stated
covariance, the factors' mean and spread, the defects' Poisson count and sizes, what the
run's seed reproduces, and the flags in a scene."""
import json
import math

import numpy as np
import pytest

from taichi_film.model.lattice import box_size, reference_positions
from taichi_film.studies.disorder import Disorder, defect_seeds, factors, gaussian_field, rng_of


def test_the_field_has_unit_variance_and_the_stated_gaussian_covariance():
    """40 fields on a 64 x 64 lattice with xi = 4: variance 1 within 5 %, and the mean of
    g(x) g(x + k l0) along the rows exp(-k^2 / (2 xi^2)) within 0.03 (k = 1, 4) and 0.04 (k = 8)."""
    n, xi = 64, 4.0
    anchors, box = reference_positions(n, n, 1.0), box_size(n, n, 1.0)
    fields = np.array([gaussian_field(anchors, box, xi, rng_of(s)).reshape(n, n) for s in range(40)])
    assert abs(fields.mean()) < 0.05 and fields.var() == pytest.approx(1.0, rel=0.05)
    for k, tol in ((1, 0.03), (4, 0.03), (8, 0.04)):
        measured = np.mean(fields * np.roll(fields, -k, axis=2))
        assert measured == pytest.approx(math.exp(-k * k / (2 * xi * xi)), abs=tol)


def test_the_field_is_periodic_and_reproduced_by_the_seed():
    """Anchors shifted by a whole box read the same values; the same seed gives the same
    field, another seed another one, and the defects' stream is apart from the field's."""
    n = 32
    anchors, box = reference_positions(n, n, 1.0), box_size(n, n, 1.0)
    a = gaussian_field(anchors, box, 3.0, rng_of(5))
    shifted = anchors + np.array(box)
    assert np.allclose(gaussian_field(shifted, box, 3.0, rng_of(5)), a, atol=1e-12)
    assert np.array_equal(gaussian_field(anchors, box, 3.0, rng_of(5)), a)
    assert not np.allclose(gaussian_field(anchors, box, 3.0, rng_of(6)), a)
    assert rng_of(5, stream=1).random() != rng_of(5).random()


@pytest.mark.parametrize("spread", [0.1, 0.5])
def test_lognormal_factors_have_mean_one_and_the_relative_spread(spread):
    g = np.random.default_rng(1).standard_normal(400_000)
    f = factors(g, spread)
    assert f.min() > 0 and f.mean() == pytest.approx(1.0, abs=3e-3)
    assert f.std() / f.mean() == pytest.approx(spread, rel=0.02)
    n = factors(g, spread, "normal")
    assert n.min() >= 0 and n.mean() == pytest.approx(1.0, abs=0.01 if spread > 0.3 else 3e-3)


def test_defects_are_a_poisson_number_of_seeds_in_the_size_range():
    """Density 0.002 on a box of 100 x 86.6: mean count 17.3 over 400 draws (within 3
    standard errors), lengths in [4, 10], widths a third, centres in the box."""
    d = Disorder(defects=0.002, defect_size=(4.0, 10.0))
    box = (100.0, 100.0 * math.sqrt(3) / 2)
    rng = rng_of(3, stream=1)
    counts = [len(defect_seeds(d, box, rng)) for _ in range(400)]
    mean = 0.002 * box[0] * box[1]
    assert abs(np.mean(counts) - mean) < 3 * math.sqrt(mean / 400)
    seeds = defect_seeds(d, box, rng_of(4, stream=1))
    assert all(4 <= s.length <= 10 and s.width == pytest.approx(s.length / 3) for s in seeds)
    assert all(0 <= c <= 1 for s in seeds for c in s.centre)


@pytest.mark.parametrize("change, message", [
    ({"spread": -0.1}, "spread=-0.1 is out of range"), ({"length": 0}, "length=0 is out of range"),
    ({"length": 0.5}, "length=0.5 is out of range: 1 <= length"),
    ({"on": ("f_max", "nu")}, "on=.* is out of range: some of f_max, k_h, gamma"),
    ({"distribution": "uniform"}, "distribution='uniform' is out of range"),
    ({"defects": 0.5}, "defects=0.5 is out of range"), ({"defect_size": (8, 4)}, "MIN <= MAX"),
])
def test_bad_disorders_are_refused_naming_the_key(change, message):
    with pytest.raises(ValueError, match=message):
        Disorder(**change)


def settings_of(*flags):
    from taichi_film.presets import scene
    from taichi_film.runs.settings import settings_from_args
    from taichi_film.runs.scene_flags import build_parser

    cord = scene("telephone_cord")
    return settings_from_args(cord, build_parser(cord).parse_args(["--size", "120", "--tau", "3", *flags]))


def test_a_scene_gets_its_disorder_per_node_and_refuses_what_cannot_be():
    """--disorder-spread 0.3 on f_max and k_h: per-node arrays of mean f_max (k_h) and relative
    spread near 0.3 (one field of xi = 5 on 120^2: within 0.05); gamma needs the cohesive
    law; a correlation length beyond half the box is refused."""
    from taichi_film.runs.settings import UsageError

    s = settings_of("--disorder-spread", "0.3", "--disorder-on", "f_max", "k_h")
    f, k = s.substrate_arrays["f_max"], s.substrate_arrays["k_h"]
    assert f.mean() == pytest.approx(s.params.f_max, rel=0.05) and f.std() / f.mean() == pytest.approx(0.3, abs=0.05)
    assert np.allclose(k / s.params.k_h, f / s.params.f_max)  # one field for both
    assert s.disorder.on == ("f_max", "k_h") and s.defects == ()
    with pytest.raises(UsageError, match="--disorder-on gamma is the cohesive law's"):
        settings_of("--disorder-spread", "0.3", "--disorder-on", "gamma")
    with pytest.raises(UsageError, match="--disorder-length=100.0 is out of range: at most half the box"):
        settings_of("--disorder-spread", "0.3", "--disorder-length", "100")
    with pytest.raises(UsageError, match="--disorder-spread=0.5 is out of range with the normal distribution: .* use "
                                         "S <= .* or the lognormal"):
        settings_of("--disorder-spread", "0.5", "--disorder-distribution", "normal")
    g = settings_of("--disorder-spread", "0.2", "--disorder-on", "gamma", "--adhesion", "cohesive", "--gamma", "0.02",
                    "--shear-ratio", "0.2")
    assert g.substrate_arrays["gamma"].mean() == pytest.approx(0.02, rel=0.05)


@pytest.mark.slow
def test_a_run_detaches_its_defects_and_records_its_disorder(tmp_path):
    """A short run with defects: every defect's nodes are detached at the end, params.json
    records the disorder with the number drawn, and the same seed draws the same defects."""
    from taichi_film.presets import scene
    from taichi_film.runs.scene import main

    # f64 on two threads: the session's backend (conftest), which a run must not change for the tests after it
    flags = ["--size", "60", "--tau", "3", "--no-progress", "--defects", "0.003", "--precision", "f64", "--threads", "2"]
    out = main(scene("telephone_cord"), [*flags, "--out", str(tmp_path / "a")])
    record = json.loads((out / "params.json").read_text())["disorder"]
    s = settings_of("--size", "60", *flags[4:])
    assert record["defects"] == 0.003 and record["defects_drawn"] == len(s.defects) > 0
    anchors, box = reference_positions(60, 60, s.params.substrate_spacing), box_size(60, 60, s.params.substrate_spacing)
    with np.load(out / "final_state.npz") as state:
        detached = state["detached"].astype(bool)
    for d in s.defects:
        assert detached[d.mask(anchors, box)].all()


def test_grown_seeds_counts_the_seeds_whose_region_grew_and_first_growth_finds_the_strain():
    """Three seeds of 4 nodes on a 20 x 20 lattice: one grows into a band of 60 nodes, two
    stay: 1 of 3 grew at factor 3 (and 3 of 3 at factor 1); two seeds that grew into one
    region count twice. first_growth: the first row 5 % above the first, with its eps."""
    from taichi_film.analysis.metrics import first_growth, grown_seeds

    n = 20
    start = np.zeros(n * n, bool)
    for r in (2, 10, 16):
        start[r * n + 3: r * n + 7] = True
    final = start.copy()
    final[10 * n: 13 * n] = True  # the middle seed's rows 10-12: 60 nodes
    assert grown_seeds(start, final, n, n) == (1, 3)
    assert grown_seeds(start, final, n, n, factor=1.0) == (3, 3)
    final[2 * n: 13 * n] = True  # the first seed's band joins it
    assert grown_seeds(start, final, n, n) == (2, 3)
    taus, fractions, eps = [0, 10, 20, 30], [0.10, 0.104, 0.106, 0.2], [0.03, 0.04, 0.05, 0.06]
    assert first_growth(taus, fractions, eps) == (20.0, 0.05)
    assert first_growth(taus, [0.1] * 4, eps) == (None, None)


def test_the_deposition_scene_ramps_its_strain_on_a_disordered_interface():
    from taichi_film.presets import scene
    from taichi_film.runs.settings import UsageError, settings_from_args
    from taichi_film.runs.scene_flags import build_parser

    dep = scene("deposition")
    parser = build_parser(dep)
    s = settings_from_args(dep, parser.parse_args(["--quick", "--tau", "3"]))
    assert s.loading.points == ((0.0, 0.03), (30000.0, 0.09)) and s.params.eps == 0.03
    assert s.disorder.spread == 0.2 and len(s.defects) > 5 and "f_max" in s.substrate_arrays
    faster = settings_from_args(dep, parser.parse_args(["--quick", "--tau", "3", "--eps-schedule", "0:0.04", "1e4:0.08"]))
    assert faster.loading.start == 0.04
    with pytest.raises(UsageError, match="--eps=0.05 and --eps-schedule exclude each other"):
        settings_from_args(dep, parser.parse_args(["--quick", "--eps", "0.05"]))


@pytest.mark.slow
def test_a_map_point_on_a_disordered_interface_draws_its_f_max_from_the_seed():
    """delamination_point with disorder_spread: the run records its disorder, two seeds give
    different states and the same seed the same one (a small, short point)."""
    from taichi_film.studies.regimes import delamination_point

    kw = dict(eps=0.07, k_h=0.01, f_max=0.052, size=50, end_tau=300.0, min_tau=100.0, disorder_spread=0.3,
              disorder_length=4.0)
    a, b = delamination_point(random_seed=1, **kw), delamination_point(random_seed=2, **kw)
    again = delamination_point(random_seed=1, **kw)
    assert a["disorder_spread"] == 0.3 and a["disorder_length"] == 4.0
    assert np.array_equal(a["_arrays"]["heights"], again["_arrays"]["heights"])
    assert not np.array_equal(a["_arrays"]["heights"], b["_arrays"]["heights"])
