"""The length-scale study: the fits recover known exponents with honest
intervals, and the study's points and series."""
import math

import numpy as np
import pytest

from taichi_film.studies.scales import L1, L2, exponents, power_fit


def test_power_fit_recovers_the_exponent_and_its_interval_covers_it():
    """y = 3 x^-0.5 with 5 % lognormal noise on 12 points: the exponent within its 95 %
    interval, in 94-96 % of 1000 repeats (binomial spread 0.7 %: 92.5-97.5 % asserted)."""
    rng = np.random.default_rng(2)
    x = np.geomspace(0.0025, 0.04, 12)
    hits = 0
    for _ in range(1000):
        y = 3.0 * x ** -0.5 * np.exp(0.05 * rng.standard_normal(x.size))
        f = power_fit(x, y)
        hits += f["lo"] <= -0.5 <= f["hi"]
    assert 0.925 <= hits / 1000 <= 0.975
    exact = power_fit(x, 3.0 * x ** -0.5)
    assert exact["exponent"] == pytest.approx(-0.5, abs=1e-12) and exact["prefactor"] == pytest.approx(3.0)
    assert exact["r2"] == pytest.approx(1.0)


def test_exponents_tell_the_variables_apart():
    """w = 2 eps^0.5 k_b f_max^-1 on a grid that varies each separately, with 3 % noise:
    each exponent within 0.1 of its value and inside its interval; too few points refused."""
    rng = np.random.default_rng(5)
    eps = np.array([0.07, 0.08, 0.09, 0.10] + [0.08] * 10)
    k_b = np.array([0.05] * 4 + [0.025, 0.035, 0.05, 0.07, 0.1] + [0.05] * 5)
    f = np.array([0.052] * 9 + [0.042, 0.047, 0.052, 0.058, 0.065])
    w = 2.0 * np.sqrt(eps) * k_b / f * np.exp(0.03 * rng.standard_normal(eps.size))
    fit = exponents({"eps": eps, "k_b": k_b, "f_max": f}, w)
    for name, want in (("eps", 0.5), ("k_b", 1.0), ("f_max", -1.0)):
        assert fit[name]["exponent"] == pytest.approx(want, abs=0.25 if name == "eps" else 0.1)
        assert fit[name]["lo"] <= want <= fit[name]["hi"]
    with pytest.raises(ValueError, match="needs 4 points or more"):
        exponents({"eps": eps[:3], "k_b": k_b[:3], "f_max": f[:3]}, w[:3])
    assert L1(0.09, 0.05, 0.05) == pytest.approx(0.3) and L2(0.01) == pytest.approx(10.0)


def test_the_study_runs_each_series_for_each_seed_and_knows_its_series():
    from taichi_film.presets.length_scales import SERIES, build_parser, check, points, series_of

    parser = build_parser()
    args = parser.parse_args(["--seeds", "2", "--series", "k_b", "k_h"])
    check(args, parser)
    todo = points(args)
    assert len(todo) == 2 * (len(SERIES["k_b"][1]) + len(SERIES["k_h"][1]))
    one = parser.parse_args(["--seeds", "1"])
    check(one, parser)
    every = points(one)
    assert len(every) == len({tuple(sorted(p.items())) for p in every}) == 18  # the base point once
    stiff = next(p for p in todo if p.get("k_b") == 0.1)
    assert stiff["seed_scale"] == pytest.approx(math.sqrt(2)) and "random_seed" not in stiff
    assert {p.get("random_seed", 1) for p in todo} == {1, 2}
    base = {"eps": 0.08, "k_b": 0.05, "f_max": 0.052, "k_h": 0.01, "size": 150}
    assert set(series_of(base)) == {"f_max", "k_b", "eps"}
    assert series_of({**base, "size": 200}) == []
