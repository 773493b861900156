"""The plate fracture mechanics of taichi_film/model/plate.py and studies/plate.py: Hutchinson
and Suo's closed forms as written, the lattice's own release rates against them, and the
tunnel front of the cohesive law on either side of its threshold."""
import math

import pytest

from taichi_film.model import plate as closed
from taichi_film.studies import plate


def test_the_closed_forms_are_hutchinson_and_suos():
    # the sides release at most 4/3 G0, at sigma = 3 sigma_c; the front at most G0
    xs = [i / 1000 for i in range(1, 1000)]
    best = max(xs, key=closed.side_release)
    assert best == pytest.approx(1 / 3, abs=1e-3) and closed.side_release(best) == pytest.approx(4 / 3, rel=1e-5)
    assert all(closed.tunnel_release(x) < closed.side_release(x) for x in xs)  # the sides always release more
    assert closed.tunnel_release(1.2) == closed.side_release(1.2) == 0.0       # below the Euler threshold
    for g in (1.01, 1.1, 1.25, 1.33):
        x = closed.arrest_x(g)
        assert 0 < x < 1 / 3 and closed.side_release(x) == pytest.approx(g, rel=1e-12)
    for g in (0.9, 4 / 3):
        with pytest.raises(ValueError, match="arrest only for 1 < Gamma/G0 < 4/3"):
            closed.arrest_x(g)
    # the mixity of the sides: omega - 90 degrees at the threshold, towards -90 as the blister rises
    assert closed.side_mixity(1.0) == pytest.approx(52.07 - 90.0, abs=1e-9)
    assert closed.side_mixity(0.99) > closed.side_mixity(0.38) > closed.side_mixity(0.2) > -90.0


def test_g0_is_the_flat_films_energy_across_a_blister():
    p = plate._params()
    nu, bd = p.poisson_ratio, p.biaxial_modulus
    assert closed.G0(p) == pytest.approx(0.5 * (1 + nu) * bd * p.eps ** 2, rel=1e-15)
    # (1 - nu^2) h sigma^2 / (2 E) with E h = B d (1 - nu), sigma h = B d eps
    assert closed.G0(p) == pytest.approx((1 - nu ** 2) * (bd * p.eps) ** 2 / (2 * bd * (1 - nu)), rel=1e-12)


def test_the_lattices_tunnel_release_is_plate_theorys_to_seven_percent():
    """The energy per area between the flat channel and its relaxed buckle, 14 rows at
    eps = 0.02, k_b = 0.05: measured 0.404 G0 against (1 - x)^2 = 0.380 (+6.3 %: slopes of 0.2)."""
    p = plate._params()
    x = plate._euler(p, 14) / p.eps
    lattice = plate.lattice_tunnel_release(p, 14)
    assert lattice == pytest.approx(closed.tunnel_release(x), rel=0.07)
    assert lattice > closed.tunnel_release(x)


def test_the_speed_extrapolates_to_where_it_vanishes():
    runs = [{"value": v, "advanced": 3.0 * (0.5 - v) / 0.1} for v in (0.3, 0.35, 0.4, 0.45)]
    assert plate.extrapolated(runs) == pytest.approx(0.5)
    # runs that did not move or ran into the other front are left out
    assert plate.extrapolated(runs + [{"value": 0.6, "advanced": 0.0}, {"value": 0.1, "advanced": 30.0},
                                      {"value": 0.8, "advanced": 0.5}]) == pytest.approx(0.5)
    assert math.isnan(plate.extrapolated(runs[:1]))


@pytest.mark.slow
def test_the_cohesive_tunnel_front_runs_below_g_ss_and_stops_above():
    """14 rows, tau = 20,000: the front moves at Gamma = 0.8 G_ss and stays at 1.25 G_ss, by
    the study's criterion (advancing: 2 columns or more between tau/4 and tau; measured 7.5
    and 1 under the work-consistent law)."""
    p = plate._params()
    g = closed.tunnel_release(plate._euler(p, 14) / p.eps)
    start = plate._tunnel_start(p, 14, 6 * 12, 24)
    weak = plate.tunnel_front(14, "cohesive", 0.8 * g, 20_000.0, start=start, nx=72)
    strong = plate.tunnel_front(14, "cohesive", 1.25 * g, 20_000.0, start=start, nx=72)
    assert weak.advanced >= 2.0 and strong.advanced < 2.0
    assert 0 < weak.zone  # a process zone ahead of the front
