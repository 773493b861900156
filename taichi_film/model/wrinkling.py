r"""Wrinkling of the compressed film on a Winkler foundation (a normal spring k_z per node) or
an elastic half-space (to leading order, a foundation e_s k / 2 per area for each mode k):
the continuum's closed forms, and the lattice's own linear stability that a compliant
substrate's step is held to.  Pure functions of numbers: no Taichi.

A height mode ``z = A cos(k . r)`` of the flat film, compressed by the mismatch eps
(equibiaxial: bonds of length ``L = l0 (1 - eps)``), changes the energy per node, to second
order in A, by (docs/physics.md derives it)

    e(k) / A^2 = (k_b / L^2) S2 - k_s (l0 - L) / (2 L) S1 + k_z / 4,
    S1 = sum_j (1 - cos q_j),  S2 = sum_j (1 - cos q_j)^2,  q_j = k . e_j L,

over the three bond directions e_j: bending (eq. 1's opposite pairs, cos + 1 =
(z+ + z- - 2 z)^2 / (2 L^2) to this order), the compressed bonds lengthened by
Delta z^2 / (2 L) against their tension, and the foundation's (1/2) k_z z^2.  The Poisson
term adds nothing at this order (adjacent bonds stay at 60 degrees to first order).  For
small k L, S1 = (3/4) (k L)^2 and S2 = (9/32) (k L)^4, which is the continuum plate with
``D = (3 sqrt3 / 4) k_b`` (eq. 2), the membrane force ``N = sqrt3 k_s (l0 - L) / L`` and
the foundation ``K = k_z / (sqrt3 L^2 / 2)`` per area: it wrinkles at ``N_c = 2 sqrt(K D)``
with the wavenumber ``(K / D)^(1/4)``, i.e. (L cancels) at

    eps_c = sqrt(2 k_b k_z) / (k_s l0),   lambda = 2 pi L (9 k_b / (8 k_z L^2))^(1/4).
"""
import math

import numpy as np

__all__ = ["film_thickness", "film_modulus", "winkler_modulus", "winkler_strain", "winkler_wavelength", "half_space_strain", "half_space_wavelength",
           "half_space_foundation", "mode_energy", "mode_strain", "step_factor", "lattice_threshold"]

#: the lattice's three bond directions (angles), as in taichi_film.model.lattice
_ANGLES = np.array([0.0, np.pi / 3, 2 * np.pi / 3])


def film_thickness(params) -> float:
    """h = 3 sqrt((1 + nu) k_b / k_s), the film's thickness of eq. 2 (D = E_f h^3 / (12 (1 - nu^2))
    with E_f h = sqrt3 k_s (1 - nu))."""
    return 3.0 * math.sqrt((1.0 + params.poisson_ratio) * params.k_b / params.k_s)


def film_modulus(params) -> float:
    """E_f' = E_f / (1 - nu^2), the film's plane-strain modulus of eq. 2 (units k_s / l0)."""
    nu = params.poisson_ratio
    return math.sqrt(3.0) * params.k_s * (1.0 - nu) / film_thickness(params) / (1.0 - nu * nu)


def winkler_modulus(params, k_z: float, eps: float | None = None) -> float:
    """K = k_z / (sqrt3 L^2 / 2): the foundation's stiffness per area at bonds of length
    L = l0 (1 - eps) (default: params.eps)."""
    L = params.l0 * (1.0 - (params.eps if eps is None else eps))
    return 2.0 * k_z / (math.sqrt(3.0) * L * L)


def winkler_strain(params, k_z: float) -> float:
    """The continuum's wrinkling strain eps_c = sqrt(2 k_b k_z) / (k_s l0) (module docstring)."""
    return math.sqrt(2.0 * params.k_b * k_z) / (params.k_s * params.l0)


def winkler_wavelength(params, k_z: float, eps: float | None = None) -> float:
    """The continuum's wrinkle wavelength 2 pi (D / K)^(1/4), at eps (default: its eps_c)."""
    eps = winkler_strain(params, k_z) if eps is None else eps
    return 2.0 * math.pi * (params.bending_rigidity / winkler_modulus(params, k_z, eps)) ** 0.25


def half_space_strain(params, e_s: float) -> float:
    """The eps_c at which the film wrinkles on an elastic half-space of plane-strain modulus
    ``e_s`` = E_s / (1 - nu_s^2) (units of k_s / l0), to leading order in E_s / E_f with the
    half-space's normal response p = e_s k w / 2 (no shear at the interface): the membrane
    force D k^2 + e_s / (2 k) is least at k_c = (e_s / (4 D))^(1/3), N_c = 3 D k_c^2, and the
    film's prestress sqrt3 k_s eps / (1 - eps) reaches it at eps_c.  (In plate terms
    sigma_c = (E_f'/4)(3 E_s'/E_f')^(2/3); the mismatch is equibiaxial, so eps_c =
    sigma_c / (E_f' (1 + nu)), not the uniaxial sigma_c / E_f'.)"""
    _positive("e_s", e_s)
    D = params.bending_rigidity
    n_c = 3.0 * D * (e_s / (4.0 * D)) ** (2.0 / 3.0)
    x = n_c / (math.sqrt(3.0) * params.k_s)
    return x / (1.0 + x)


def half_space_wavelength(params, e_s: float) -> float:
    """2 pi / k_c, k_c = (e_s / (4 D))^(1/3) (:func:`half_space_strain`)."""
    _positive("e_s", e_s)
    return 2.0 * math.pi * (4.0 * params.bending_rigidity / e_s) ** (1.0 / 3.0)


def half_space_foundation(e_s: float):
    """The half-space as a foundation of each mode: k_z(k, L) = (e_s k / 2) (sqrt3 L^2 / 2) per
    node, for :func:`mode_energy` and :func:`lattice_threshold`."""
    _positive("e_s", e_s)
    return lambda k, L: e_s * k / 2.0 * (math.sqrt(3.0) * L * L / 2.0)


def _positive(name: str, value) -> None:
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
        raise ValueError(f"{name}={value!r} is out of range: a positive finite number")


def _foundation(k_z, k, L):
    """A node's foundation stiffness for the mode k: k_z, or k_z(k, L) if it is a function."""
    return k_z(k, L) if callable(k_z) else k_z


def _sums(q: np.ndarray, angle: float) -> tuple[np.ndarray, np.ndarray]:
    c = 1.0 - np.cos(np.multiply.outer(q, np.cos(_ANGLES - angle)))
    return c.sum(axis=-1), (c * c).sum(axis=-1)


def mode_energy(params, k_z, k, angle: float = 0.0, eps: float | None = None):
    """e(k) / A^2 per node (module docstring) of the mode of wavenumber ``k`` (1 / length,
    an array or a number) along ``angle`` (radians from x), at eps (default params.eps).
    ``k_z``: the foundation per node, a number or a function of (k, L)
    (:func:`half_space_foundation`)."""
    eps = params.eps if eps is None else eps
    L = params.l0 * (1.0 - eps)
    k = np.asarray(k, float)
    s1, s2 = _sums(k * L, angle)
    return (params.k_b / L ** 2 * s2 - params.k_s * (params.l0 - L) / (2.0 * L) * s1
            + _foundation(k_z, k, L) / 4.0)


def mode_strain(params, k_z: float, q, angle: float = 0.0):
    """The eps at which the lattice's mode of phase ``q = k L`` per bond length along ``angle``
    has zero energy on a Winkler foundation ``k_z`` (a box's own modes have fixed q: 2 pi m / nx
    along x); inf where it never wrinkles (:func:`lattice_threshold`'s root)."""
    _positive("k_z", k_z)
    l0 = params.l0
    s1, s2 = _sums(np.asarray(q, float), angle)
    a = 2.0 * params.k_b * s2 / (params.k_s * l0 * s1)
    c = k_z / (2.0 * params.k_s * l0 * s1) + 1.0 / l0
    disc = 1.0 - 4.0 * a * c
    L = (1.0 + np.sqrt(np.abs(disc))) / (2.0 * c)
    return np.where(disc >= 0, 1.0 - L / l0, np.inf)


def step_factor(params, k_z: float, k, angle: float = 0.0, eps: float | None = None):
    """How much one step of the threshold law on a Winkler foundation multiplies the
    amplitude of a small height mode of wavenumber ``k``: the film's part of the mode's
    stiffness, ``4 e(k) - k_z`` per node (:func:`mode_energy`: H = e A^2 per node, and
    sum cos^2 = nodes / 2), explicitly and the spring implicitly,
    ``(1 - h (4 e - k_z)) / (1 + h k_z)`` with ``h = dtau / k_s``."""
    h = params.dtau / params.k_s
    film = 4.0 * mode_energy(params, k_z, k, angle, eps) - k_z
    return (1.0 - h * film) / (1.0 + h * k_z)


def lattice_threshold(params, k_z, angle: float = 0.0, points: int = 4001) -> tuple[float, float]:
    """(eps_c, wavelength) of the lattice: the least eps at which some mode along ``angle``
    has e(k) <= 0, and that mode's wavelength 2 pi / k.  ``k_z``: a number (Winkler) or a
    function of (k, L) (:func:`half_space_foundation`).  With q = k L, e = 0 where
    eps = (k_b S2 / L + k_z L / 4) 2 / (k_s l0 S1), L = l0 (1 - eps): for a number, the root
    L near l0 of (c + 1 / l0) L^2 - L + a = 0 (a = 2 k_b S2 / (k_s l0 S1),
    c = k_z / (2 k_s l0 S1); none: that mode never wrinkles), else the fixed point from
    L = l0.  Minimised over q in (0, pi] on a grid of ``points``, refined twice."""
    if not callable(k_z):
        _positive("k_z", k_z)
    l0 = params.l0
    lo, hi = 1e-4, math.pi
    for _ in range(3):
        q = np.linspace(lo, hi, points)
        s1, s2 = _sums(q, angle)
        if callable(k_z):
            L = np.full_like(q, l0)
            for _ in range(100):
                eps = (params.k_b * s2 / L + _foundation(k_z, q / L, L) * L / 4.0) * 2.0 / (params.k_s * l0 * s1)
                L = l0 * (1.0 - np.minimum(eps, 0.5))
            eps = np.where(eps < 0.5, eps, np.inf)
        else:
            a = 2.0 * params.k_b * s2 / (params.k_s * l0 * s1)
            c = k_z / (2.0 * params.k_s * l0 * s1) + 1.0 / l0
            disc = 1.0 - 4.0 * a * c
            L = np.where(disc >= 0, (1.0 + np.sqrt(np.abs(disc))) / (2.0 * c), np.nan)
            eps = np.where(disc >= 0, 1.0 - L / l0, np.inf)
        best = int(np.argmin(eps))
        if not math.isfinite(eps[best]):
            raise ValueError(f"k_z={k_z!r}: no mode along this direction wrinkles at any strain below "
                             f"{0.5 if callable(k_z) else 1}")
        step = q[1] - q[0]
        lo, hi = max(q[best] - 2 * step, 1e-6), min(q[best] + 2 * step, math.pi)
    return float(eps[best]), float(2.0 * math.pi * L[best] / q[best])
