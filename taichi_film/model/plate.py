r"""Plate theory's closed forms for a straight blister on a rigid substrate (Hutchinson and
Suo, Adv. Appl. Mech. 29, 63 (1992)): what the lattice studies (taichi_film.studies.plate)
and a film in physical units (taichi_film.materials) both hold the model to.

A straight blister of width 2b clamped at its edges, in a film under the equibiaxial
stress sigma (strain eps), buckles above the clamped plate's Euler stress
``sigma_c = pi^2 E h^2 / (12 (1 - nu^2) b^2)``.  With ``x = sigma_c / sigma`` (eps_c / eps)
and ``G0 = (1 - nu^2) h sigma^2 / (2 E)`` the energy per area the flat film stores:

* the tunnel front's steady-state release rate ``G_ss / G0 = (1 - x)^2``;
* the straight sides' ``G_side / G0 = (1 - x)(1 + 3 x)``, whose largest value, 4/3 at
  x = 1/3, bounds the toughness any blister can overcome on a rigid substrate;
* with a mode-independent toughness Gamma (g = Gamma / G0): a front runs where g < (1 - x)^2,
  i.e. x < 1 - sqrt(g); the sides stop, for 1 < g < 4/3, at ``x_a = (1 - sqrt(4 - 3 g)) / 3``;
* the sides' phase angle psi (their Sec. 4).

On the lattice (model units) G0 is ``(1 + nu) B d eps^2 / 2`` with the biaxial stiffness
``B d`` of eq. 2 (docs/cohesive.md derives it).  Pure functions of numbers: no Taichi.
"""
import math

__all__ = ["G0", "g0_of_stress", "tunnel_release", "side_release", "tunnel_x", "arrest_x", "side_mixity",
           "euler_half_width", "SIDES_MOST"]

#: the most G_side / G0 a straight blister's sides release (at x = 1/3)
SIDES_MOST = 4.0 / 3.0


def G0(params) -> float:
    """(1 + nu) B d eps^2 / 2: the energy per area of the flat, compressed film of ``params``
    (a taichi_film.Params; units of k_s)."""
    return 0.5 * (1.0 + params.poisson_ratio) * params.biaxial_modulus * params.eps ** 2


def g0_of_stress(young_modulus: float, thickness: float, poisson_ratio: float, stress: float) -> float:
    """(1 - nu^2) h sigma^2 / (2 E): G0 of a film in physical units (J/m^2 from SI)."""
    return (1.0 - poisson_ratio ** 2) * thickness * stress ** 2 / (2.0 * young_modulus)


def tunnel_release(x: float) -> float:
    """G_ss / G0 of the tunnel front at x = eps_c / eps (0 at and below the threshold)."""
    return (1.0 - x) ** 2 if x < 1 else 0.0


def side_release(x: float) -> float:
    """G_side / G0 of the straight sides at x = eps_c / eps (0 at and below the threshold)."""
    return (1.0 - x) * (1.0 + 3.0 * x) if x < 1 else 0.0


def tunnel_x(g: float) -> float:
    """The x at which the tunnel front releases Gamma / G0 = g < 1: 1 - sqrt(g)."""
    if not 0.0 <= g < 1.0:
        raise ValueError(f"g={g!r} is out of range: a tunnel front runs only for Gamma/G0 < 1")
    return 1.0 - math.sqrt(g)


def arrest_x(g: float) -> float:
    """x at which the sides arrest for Gamma / G0 = g in (1, 4/3)."""
    if not 1.0 < g < SIDES_MOST:
        raise ValueError(f"g={g!r} is out of range: the sides arrest only for 1 < Gamma/G0 < 4/3")
    return (1.0 - math.sqrt(4.0 - 3.0 * g)) / 3.0


def euler_half_width(sigma_c: float, young_modulus: float, thickness: float, poisson_ratio: float) -> float:
    """The half width b of the clamped strip whose Euler stress is ``sigma_c``:
    b = pi h sqrt(E / (12 (1 - nu^2) sigma_c))."""
    return math.pi * thickness * math.sqrt(young_modulus / (12.0 * (1.0 - poisson_ratio ** 2) * sigma_c))


def side_mixity(x: float, omega: float = 52.07) -> float:
    """Hutchinson and Suo's phase angle psi (degrees) of the straight sides' edge at x =
    sigma_c / sigma: tan psi = (4 cos w + sqrt(3) xi sin w) / (-4 sin w + sqrt(3) xi cos w),
    xi = delta / h = sqrt((4/3)(1/x - 1)); omega = 52.07 degrees is the homogeneous
    bimaterial's (their Sec. 4; it moves by a few degrees with a stiff substrate)."""
    w = math.radians(omega)
    xi = math.sqrt(max(4.0 / 3.0 * (1.0 / x - 1.0), 0.0))
    return math.degrees(math.atan2(4 * math.cos(w) + math.sqrt(3) * xi * math.sin(w),
                                   -4 * math.sin(w) + math.sqrt(3) * xi * math.cos(w)) - math.pi)
