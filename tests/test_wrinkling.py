"""The wrinkling closed forms of a film on a Winkler foundation (taichi_film/model/wrinkling.py),
which the compliant substrates' step is held to (tests/test_compliant.py): the lattice's mode energy against the
model's own energy(), and the lattice's threshold against the continuum's."""
import math

import numpy as np
import pytest

import taichi_film as tf
from taichi_film.model import wrinkling


@pytest.mark.parametrize("k_nu", [0.0, 0.05], ids=["nu=1/3", "k_nu=0.05"])
def test_a_height_mode_costs_the_energy_the_lattice_formula_says(make_sim, k_nu):
    """Defect caught: a term of e(k) wrong (bending's L^2, the tension's sign or l0 - L, a bond
    direction), or the Poisson term mattering at second order.  A detached film of 8 x 6
    nodes at eps = 0.05, heights A cos(k . r) with A = 1e-4 l0 along x (one and two
    wavelengths in the box) and along y: energy() - energy(flat) per node / A^2 against
    mode_energy (measured: 1e-8 along x and 2.5e-6 along y relative, both from the quartic
    terms: 100x larger at A = 1e-3; tolerance 2e-5)."""
    params = tf.Params(k_b=0.05, k_nu=k_nu, eps=0.05, dtau=0.2)
    sim = make_sim(params, tf.PeriodicBox(8, 6, attached=False))
    xy, L = sim.anchors(), params.substrate_spacing
    flat = sim.energy()
    amplitude = 1e-4 * params.l0
    for angle, k in [(0.0, 2 * np.pi / (8 * L)), (0.0, 4 * np.pi / (8 * L)),
                     (np.pi / 2, 2 * np.pi / (6 * L * np.sqrt(3) / 2))]:
        u = np.zeros((sim.nodes, 3))
        u[:, 2] = amplitude * np.cos(k * (xy @ np.array([np.cos(angle), np.sin(angle)])))
        sim.set_displacements(u)
        measured = (sim.energy() - flat) / (sim.nodes * amplitude ** 2)
        assert measured == pytest.approx(wrinkling.mode_energy(params, 0.0, k, angle), rel=2e-5), (angle, k)


def test_the_lattice_wrinkles_where_the_continuum_does_for_long_wrinkles():
    """eps_c = sqrt(2 k_b k_z) / (k_s l0) and lambda = 2 pi (D / K)^(1/4): the lattice's
    threshold along x falls short of the continuum's by the lattice's dispersion (at order
    (k L)^2): measured 0.02 % at lambda = 54 l0, 0.26 % at 14 l0, 0.6 % at 9.3 l0, the wavelength
    0.06, 0.85 and 1.9 %; along 30 degrees the threshold is the continuum's exactly
    (there S2 = S1^2 / 2, so the least of a S1 + b / S1 is 2 sqrt(a b) whatever the
    dispersion).  At the threshold the mode's energy is zero, and no mode's is negative just
    below it."""
    params = tf.Params(k_b=0.05, eps=0.05)
    for k_z, threshold, wavelength in [(1e-5, 3e-4, 1e-3), (0.002, 3e-3, 1e-2), (0.01, 7e-3, 2.2e-2)]:
        eps, lam = wrinkling.lattice_threshold(params, k_z)
        assert eps == pytest.approx(wrinkling.winkler_strain(params, k_z), rel=threshold)
        assert eps < wrinkling.winkler_strain(params, k_z)
        assert lam == pytest.approx(wrinkling.winkler_wavelength(params, k_z), rel=wavelength)
        assert wrinkling.lattice_threshold(params, k_z, np.pi / 6)[0] == pytest.approx(
            wrinkling.winkler_strain(params, k_z), rel=1e-12)
        assert abs(wrinkling.mode_energy(params, k_z, 2 * np.pi / lam, 0.0, eps)) < 1e-9 * k_z
        k = np.linspace(1e-3, np.pi / params.l0, 20001)
        assert wrinkling.mode_energy(params, k_z, k, 0.0, eps * (1 - 1e-4)).min() > 0


def test_the_continuum_forms_are_the_plate_on_a_foundation():
    """N_c = 2 sqrt(K D) with N = sqrt3 k_s (l0 - L) / L, K = k_z / (sqrt3 L^2 / 2),
    D = (3 sqrt3 / 4) k_b (eq. 2): the strain is independent of L; a bad k_z is refused."""
    params = tf.Params(k_b=0.03, k_s=2.0, l0=1.3, eps=0.02)
    k_z = 0.004
    eps = wrinkling.winkler_strain(params, k_z)
    L = params.l0 * (1 - eps)
    N = math.sqrt(3) * params.k_s * (params.l0 - L) / L
    K = wrinkling.winkler_modulus(params, k_z, eps)
    assert N == pytest.approx(2 * math.sqrt(K * params.bending_rigidity), rel=1e-12)
    assert wrinkling.winkler_wavelength(params, k_z) == pytest.approx(
        2 * math.pi * (params.bending_rigidity / K) ** 0.25, rel=1e-12)
    for bad in (0.0, -1.0, math.nan, math.inf):
        with pytest.raises(ValueError, match=f"k_z={bad!r} is out of range"):
            wrinkling.lattice_threshold(params, bad)


@pytest.mark.parametrize("ratio", [30, 300, 3000])
def test_on_a_half_space_the_lattice_wrinkles_where_plate_theory_says(ratio):
    """E_f'/E_s' from 30 to 3000, the film's E_f and h from eq. 2 (E_f h = sqrt3 k_s (1 - nu),
    h = 3 sqrt((1 + nu) k_b / k_s)): half_space_strain is Chen and Hutchinson's
    sigma_c = (E_f'/4)(3 E_s'/E_f')^(2/3) as an equibiaxial strain, sigma_c / (E_f' (1 + nu)),
    up to the prestress's l0 / L (0.2 % at 3000), and the wavelength is
    2 pi h (E_f' / (3 E_s'))^(1/3) exactly; the lattice's own threshold (the half-space as the
    foundation e_s k / 2 of each mode) is within 0.4 % of it and its wavelength within 1.4 %
    (measured: 0.38, 0.09, 0.02 % and 1.3, 0.3, 0.07 %, the lattice's dispersion)."""
    params = tf.Params(k_b=0.05, eps=0.05)
    nu = params.poisson_ratio
    h = 3 * math.sqrt((1 + nu) * params.k_b / params.k_s)
    e_f = math.sqrt(3) * params.k_s * (1 - nu) / h / (1 - nu ** 2)  # plane strain, E_f'
    e_s = e_f / ratio
    eps_c = wrinkling.half_space_strain(params, e_s)
    plate = e_f / 4 * (3 * e_s / e_f) ** (2 / 3) / (e_f * (1 + nu))
    assert eps_c == pytest.approx(plate / (1 + plate), rel=1e-12)
    assert wrinkling.half_space_wavelength(params, e_s) == pytest.approx(
        2 * math.pi * h * (e_f / (3 * e_s)) ** (1 / 3), rel=1e-12)
    eps, lam = wrinkling.lattice_threshold(params, wrinkling.half_space_foundation(e_s))
    assert eps == pytest.approx(eps_c, rel=4e-3) and eps > eps_c
    assert lam == pytest.approx(wrinkling.half_space_wavelength(params, e_s), rel=1.4e-2)
    assert abs(wrinkling.mode_energy(params, wrinkling.half_space_foundation(e_s), 2 * np.pi / lam, 0.0, eps)) < 1e-12
