"""Tier 4: the macroscopic relations of eqs. 2-3, measured on the lattice.

Energies of homogeneous states give the elastic constants; a relaxed point
displacement gives the in-plane relaxation length of the attached film."""
import math

import numpy as np
import pytest

import taichi_film as tf

SQRT3 = math.sqrt(3.0)
FILM = ["stretching", "bending", "poisson"]


def energy_density(make_sim, params, strain, nx=8, ny=8):
    """Film energy per reference area of a free film under a homogeneous box strain."""
    sim = make_sim(params, tf.PeriodicBox(nx, ny, attached=False), box_strain=strain)
    area = sim.nodes * SQRT3 / 2 * params.l0 ** 2
    e = sim.energy(FILM) / area
    sim.close()
    return e


def test_biaxial_modulus_from_isotropic_strain(make_sim):
    params = tf.Params(k_s=1.7, k_b=0.05, dtau=0.1)
    s = 1e-3
    w = [energy_density(make_sim, params, np.eye(2) * x) for x in (s, -s)]
    # W = (B d) s^2 for an isotropic strain s (B d = 2 (lambda + mu))
    Bd = 0.5 * (w[0] + w[1]) / s ** 2
    # measured relative error 6.6e-12 (the strain's second order is exact for springs)
    assert Bd == pytest.approx(params.biaxial_modulus, rel=1e-10)
    assert Bd == pytest.approx(SQRT3 * 1.7, rel=1e-10)


@pytest.mark.parametrize("k_nu, nu_paper", [(0.0, 1 / 3), (0.0416, 0.255), (0.1602, 0.075), (2 / 9, 0.0)])
def test_poisson_ratio_from_uniaxial_stretch(make_sim, k_nu, nu_paper):
    """nu = -t*/s where t* minimises W(s, t) over the transverse strain t."""
    params = tf.Params(k_nu=k_nu, dtau=0.1)
    h = 1e-3

    def W(s, t):
        return energy_density(make_sim, params, np.diag([s, t]))

    W_tt = (W(0, h) - 2 * W(0, 0) + W(0, -h)) / h ** 2
    W_st = (W(h, h) - W(h, -h) - W(-h, h) + W(-h, -h)) / (4 * h ** 2)
    nu = W_st / W_tt
    # measured: within 9.4e-8 of eq. 2 (the finite-difference step); the paper prints
    # three decimals (0.255, 0.075), hence 5e-4 against its numbers
    assert nu == pytest.approx(params.poisson_ratio, abs=1e-6)
    assert nu == pytest.approx(nu_paper, abs=5e-4)


def test_poisson_ratio_is_isotropic(make_sim):
    """Stretching along y gives the same nu as along x (eq. 2 describes an isotropic film)."""
    params = tf.Params(k_nu=0.1, dtau=0.1)
    h = 1e-3
    W = lambda s, t: energy_density(make_sim, params, np.diag([s, t]))
    nu_x = (W(h, h) - W(h, -h) - W(-h, h) + W(-h, -h)) / (4 * h ** 2) / ((W(0, h) - 2 * W(0, 0) + W(0, -h)) / h ** 2)
    nu_y = (W(h, h) - W(h, -h) - W(-h, h) + W(-h, -h)) / (4 * h ** 2) / ((W(h, 0) - 2 * W(0, 0) + W(-h, 0)) / h ** 2)
    assert nu_x == pytest.approx(nu_y, rel=1.5e-6)  # measured 1.5e-7


@pytest.mark.parametrize("axis", ["x", "y"])
def test_bending_rigidity_from_a_cylindrical_mode(make_sim, axis):
    """z = A cos(q x): the energy per area is (1/2) D <z''^2> = D A^2 q^4 / 4."""
    params = tf.Params(k_b=0.05, dtau=0.1)
    nx, ny = (96, 4) if axis == "x" else (4, 96)
    sim = make_sim(params, tf.PeriodicBox(nx, ny, attached=False))
    xy = sim.anchors()
    L = sim.box[0] if axis == "x" else sim.box[1]
    q = 2 * math.pi / L
    A = 1e-3
    u = np.zeros((sim.nodes, 3))
    u[:, 2] = A * np.cos(q * xy[:, 0 if axis == "x" else 1])
    sim.set_displacements(u)
    area = sim.box[0] * sim.box[1]
    D = 4 * sim.energy(FILM) / (A ** 2 * q ** 4 * area)
    # measured -7.1e-4 (x) and -7.4e-4 (y): the lattice's dispersion at 96 sites per
    # wavelength and the rounding of cos + 1 near zero; tolerance 10x
    assert D == pytest.approx(params.bending_rigidity, rel=7.5e-3)
    assert D == pytest.approx(3 * SQRT3 / 4 * 0.05, rel=7.5e-3)


def test_substrate_stiffness_from_a_uniform_horizontal_displacement(make_sim):
    """E_s = force per area / displacement = 2 k_h / (sqrt3 l0^2) (eq. 3)."""
    params = tf.Params(k_h=0.37, l0=1.3, k_b=0.05 * 1.3 ** 2, dtau=0.1)
    sim = make_sim(params, tf.PeriodicBox(8, 8))
    d = np.array([0.02, -0.01, 0.0])
    sim.set_displacements(np.tile(d, (sim.nodes, 1)))
    force = sim.forces().sum(axis=0)
    area = sim.box[0] * sim.box[1]
    E_s = -force[:2] / area / d[:2]
    np.testing.assert_allclose(E_s, params.substrate_stiffness, rtol=1e-14)  # measured 8.9e-16
    assert params.substrate_stiffness == pytest.approx(2 * 0.37 / (SQRT3 * 1.3 ** 2))


def wave_energy(make_sim, params, component, n):
    """Energy per area over A^2/4 of the attached film displaced by u_c = A cos(q x),
    q = 2 pi / L_x (c = 0: longitudinal, 1: transverse), and q^2."""
    sim = make_sim(params, tf.PeriodicBox(n, 4))
    q = 2 * math.pi / sim.box[0]
    A = 1e-4
    u = np.zeros((sim.nodes, 3))
    u[:, component] = A * np.cos(q * sim.anchors()[:, 0])
    sim.set_displacements(u)
    w = sim.energy() / (sim.box[0] * sim.box[1]) / (A ** 2 / 4)
    sim.close()
    return q ** 2, w


@pytest.mark.parametrize("k_h", [0.04, 0.01])
def test_relaxation_lengths_from_plane_waves(make_sim, k_h):
    """W(q) / (A^2/4) = M q^2 + E_s for a wave A cos(q x) on the attached film, M =
    lambda + 2 mu (longitudinal) or mu (transverse); the relaxation lengths are
    l = sqrt(M / E_s): l_L = sqrt(9/8) l0 sqrt(k_s/k_h), l_T = sqrt(3/8) l0 sqrt(k_s/k_h)
    (lambda = mu = sqrt3/4 k_s).  Measured within 2.1e-4 (l_L) and 3.2e-4 (l_T) from two
    wavelengths (96 and 192 l0; the q^4 of the lattice's dispersion); tolerance 10x,
    which tells l_L from the L2 = sqrt(k_s/k_h) of the paper's estimate (6 % apart)."""
    params = tf.Params(k_h=k_h, eps=0.0, dtau=0.1)
    for component, factor in ((0, 9 / 8), (1, 3 / 8)):
        (x1, y1), (x2, y2) = (wave_energy(make_sim, params, component, n) for n in (96, 192))
        modulus = (y2 - y1) / (x2 - x1)
        e_s = y1 - modulus * x1
        assert e_s == pytest.approx(params.substrate_stiffness, rel=4e-4)  # measured 3.7e-5
        assert math.sqrt(modulus / e_s) == pytest.approx(math.sqrt(factor / k_h), rel=3.2e-3)
    assert math.sqrt(9 / 8 / k_h) / params.relaxation_length - 1 > 10 * 3.2e-3


def relaxed_point_displacement(make_sim, k_h, n):
    """Hold one node displaced by d along x, relax the attached film (FIRE), return u_x
    along the row through it as a function of the distance r (in l0)."""
    params = tf.Params(k_h=k_h, eps=0.0)
    sim = make_sim(params, tf.PeriodicBox(n, n))
    j0, i0 = n // 2, n // 2
    centre = j0 * n + i0
    u = np.zeros((sim.nodes, 3))
    u[centre, 0] = 0.1
    sim.set_displacements(u)
    mask = np.zeros(sim.nodes, bool)
    mask[centre] = True
    sim.clamp(mask)
    steps, fmax = sim.relax(ftol=1e-12)
    assert fmax < 1e-12
    now = sim.displacements()
    row = now[j0 * n:(j0 + 1) * n, 0]
    r = np.arange(n) - i0
    return r[i0:], row[i0:]


def test_relaxation_length_grows_as_sqrt_of_ks_over_kh(make_sim):
    """The far field of a point displacement decays as exp(-r/l)/sqrt(r); the fitted l
    scales as sqrt(k_s/k_h) (L2 of Sec. III): measured ratio 2.008 for k_h = 0.04 -> 0.01
    (tolerance 10x the 0.4 %), lengths 5.02 and 10.09 l0 = 0.947 and 0.951 l_L (the fit
    window still sees the sub-leading terms; tolerance 10x the 0.3 % spread about 0.95;
    l_L itself is tested with plane waves above)."""
    lengths = {}
    for k_h, n in [(0.04, 64), (0.01, 120)]:
        r, ux = relaxed_point_displacement(make_sim, k_h, n)
        l_pred = math.sqrt(9 / 8 / k_h)
        window = (r >= 1.5 * l_pred) & (r <= 4.0 * l_pred)
        slope = np.polyfit(r[window], np.log(ux[window] * np.sqrt(r[window])), 1)[0]
        lengths[k_h] = -1 / slope
        assert lengths[k_h] == pytest.approx(0.95 * l_pred, rel=0.03)
    assert lengths[0.01] / lengths[0.04] == pytest.approx(2.0, rel=0.04)
