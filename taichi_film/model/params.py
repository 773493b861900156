r"""Model parameters in the paper's units, and the macroscopic relations of eqs. 2-3.

Jagla, Phys. Rev. B 75, 085405 (2007).  The energy of node i (eq. 1) is

.. math::

    H_i = \sum_{j=1}^6 \tfrac14 k_s (|u_{ij}| - l_0)^2
        + \sum_{j=1}^3 k_b (\cos(u_{ij}, u_{ij'}) + 1)
        + \sum_{j=1}^6 \tfrac12 k_\nu (\cos(u_{ij}, u_{ij''}) - \tfrac12)^2

plus, for a node attached to the substrate, :math:`\tfrac12 k_h |u_{xy} - x_0|^2`
with its height held at zero.  The substrate's lattice constant is
:math:`l_0^s = l_0 (1 - \varepsilon)`.  Time is :math:`\tau = \lambda k_s t`.

The relations (eq. 2 and Sec. III, all checked numerically by the tests)::

    B d  = sqrt(3) k_s                                biaxial modulus Y/(1-nu)
    D    = 3 sqrt(3)/4 k_b                            bending rigidity
    nu   = (2 l0^2 k_s - 9 k_nu) / (6 l0^2 k_s + 9 k_nu)
    E_s  = 2 k_h / (sqrt(3) l0^2)                     substrate stiffness per area
    eps1 = 4 pi^2 k_b / (n^2 l0^2 k_s)                Euler threshold of n rows
    L1   ~ sqrt(eps) k_b / f_max,  L2 ~ l0 sqrt(k_s / k_h),  T_max = f_max sqrt(3)/2
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from numbers import Real

__all__ = ["Params", "k_nu_from_poisson_ratio", "poisson_ratio_from_k_nu", "PAPER_F_MAX",
           "DETACHMENT_CALIBRATION", "CALIBRATED_F_MAX", "CALIBRATION_REASON"]

SQRT3 = math.sqrt(3.0)

#: f_max as printed in the paper for every run of Sec. III (Figs. 6-10)
PAPER_F_MAX = 0.03
#: c, the detachment factor: f_max = c x 0.03 reproduces the paper's six statements of
#: Sec. III at its own eps and k_h (docs/reproduction.md); the scenes' default
DETACHMENT_CALIBRATION = SQRT3
#: the detachment force the delamination scenes run by default, c x PAPER_F_MAX = 0.05196
CALIBRATED_F_MAX = DETACHMENT_CALIBRATION * PAPER_F_MAX
#: why the scenes do not run f_max = 0.03 as printed (recorded in params.json, --help)
CALIBRATION_REASON = (
    "f_max = sqrt(3) x 0.03 = 0.05196, not the printed 0.03: with the printed value every regime boundary of "
    "this model (eq. 1 read literally) sits at 0.55-0.7 times the paper's eps, and with this one factor all six "
    "of the paper's Sec. III statements hold at its own eps and k_h (measured: they all hold for factors "
    "1.7-1.75 on 120 x 120 lattices; docs/reproduction.md, \"The window of the factor\"). The paper states no such factor; "
    "its T_max = f_max sqrt(3)/2 and its dtau = 0.3 "
    "(unstable for the literal stiffness at k_h = k_s) say its code's conventions differ from a literal reading "
    "of eq. 1. --literal runs f_max = 0.03.")


def k_nu_from_poisson_ratio(nu: float, k_s: float = 1.0, l0: float = 1.0) -> float:
    """Invert eq. 2: ``k_nu = 2 (1 - 3 nu) l0^2 k_s / (9 (1 + nu))``; nu in (-1, 1)."""
    if not isinstance(nu, Real) or isinstance(nu, bool) or not -1.0 < nu < 1.0:
        raise ValueError(f"nu={nu!r} is out of range: the lattice allows -1 < nu < 1")
    return 2.0 * (1.0 - 3.0 * nu) * l0 ** 2 * k_s / (9.0 * (1.0 + nu))


def poisson_ratio_from_k_nu(k_nu: float, k_s: float = 1.0, l0: float = 1.0) -> float:
    """Eq. 2: ``nu = (2 l0^2 k_s - 9 k_nu) / (6 l0^2 k_s + 9 k_nu)``."""
    return (2.0 * l0 ** 2 * k_s - 9.0 * k_nu) / (6.0 * l0 ** 2 * k_s + 9.0 * k_nu)


def _number(name: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, Real):
        raise ValueError(f"{name}={value!r} must be a real number")
    value = float(value)
    if math.isnan(value):
        raise ValueError(f"{name}=nan must be a real number")
    return value


@dataclass(frozen=True)
class Params:
    """Parameters of the film, the substrate and the time step (paper's units).

    Make variants with :func:`dataclasses.replace` (``replace(p, eps=0.07)``); every
    instance is validated on construction and a value out of range raises
    ``ValueError`` naming the field, its value and what is allowed.
    """

    #: k_s, stretching spring constant (eq. 1, first term). Sets the unit of energy/l0^2.
    k_s: float = 1.0
    #: k_b, bending constant of opposite bond pairs (eq. 1, second term).
    k_b: float = 0.05
    #: k_nu, Poisson-correction constant of adjacent bond pairs (eq. 1, third term);
    #: 0 gives nu = 1/3.
    k_nu: float = 0.0
    #: k_h, in-plane spring of an attached node to its substrate anchor (Sec. I).
    k_h: float = 1.0
    #: f_max, the upward force above which an attached node detaches for good;
    #: ``math.inf`` never detaches.
    f_max: float = 0.03
    #: l0, the film's rest lattice constant (unit of length).
    l0: float = 1.0
    #: epsilon = 1 - l0^s/l0, the film/substrate mismatch strain (compressive > 0).
    eps: float = 0.0
    #: delta tau, the step of the overdamped dynamics (eq. 4) in tau = lambda k_s t.
    dtau: float = 0.3

    def __post_init__(self):
        for f in fields(self):
            object.__setattr__(self, f.name, _number(f.name, getattr(self, f.name)))
        for name in ("k_s", "k_b", "k_nu", "k_h", "l0", "eps", "dtau"):
            if math.isinf(getattr(self, name)):
                raise ValueError(f"{name}={getattr(self, name)!r} must be finite")
        if self.k_s <= 0:
            raise ValueError(f"k_s={self.k_s!r} is out of range: k_s > 0")
        if self.l0 <= 0:
            raise ValueError(f"l0={self.l0!r} is out of range: l0 > 0")
        for name in ("k_b", "k_h", "f_max"):
            if getattr(self, name) < 0:
                raise ValueError(f"{name}={getattr(self, name)!r} is out of range: {name} >= 0")
        k_nu_min = -2.0 / 9.0 * self.l0 * self.l0 * self.k_s  # (not l0 ** 2: that raises OverflowError)
        if self.k_nu <= k_nu_min:
            raise ValueError(
                f"k_nu={self.k_nu!r} is out of range: k_nu > -2/9 l0^2 k_s = {k_nu_min:g} "
                f"(below it the shear modulus is negative, nu >= 1)")
        if not 0.0 <= self.eps < 1.0:
            raise ValueError(f"eps={self.eps!r} is out of range: 0 <= eps < 1")
        if self.dtau <= 0:
            raise ValueError(f"dtau={self.dtau!r} is out of range: dtau > 0")

    # ----------------------------------------------------------------- constructors
    @classmethod
    def from_dimensionless(cls, *, k_b: float = 0.05, k_nu: float = 0.0, f_max: float = 0.03,
                           k_h: float = 1.0, eps: float = 0.0, dtau: float = 0.3,
                           k_s: float = 1.0, l0: float = 1.0) -> "Params":
        """From the paper's non-dimensional numbers k_b/(l0^2 k_s), k_nu/(l0^2 k_s),
        f_max/(k_s l0) and k_h/k_s, scaled by the given k_s and l0."""
        return cls(k_s=k_s, l0=l0, k_b=k_b * l0 ** 2 * k_s, k_nu=k_nu * l0 ** 2 * k_s,
                   f_max=f_max * k_s * l0, k_h=k_h * k_s, eps=eps, dtau=dtau)

    @classmethod
    def from_poisson_ratio(cls, nu: float, **kwargs) -> "Params":
        """Parameters with k_nu chosen from eq. 2 so that the film's Poisson ratio is ``nu``."""
        k_s = kwargs.get("k_s", cls.k_s)
        l0 = kwargs.get("l0", cls.l0)
        if "k_nu" in kwargs:
            raise ValueError("from_poisson_ratio: give nu or k_nu, not both")
        return cls(k_nu=k_nu_from_poisson_ratio(nu, k_s, l0), **kwargs)

    def replace(self, **changes) -> "Params":
        """``dataclasses.replace`` as a method: a validated copy with some fields changed."""
        return replace(self, **changes)

    # ------------------------------------------------------------- derived quantities
    @property
    def substrate_spacing(self) -> float:
        """l0^s = l0 (1 - eps), the lattice constant of the anchors."""
        return self.l0 * (1.0 - self.eps)

    @property
    def biaxial_modulus(self) -> float:
        """B d = sqrt(3) k_s (eq. 2), the 2D biaxial modulus Y_2D/(1 - nu)."""
        return SQRT3 * self.k_s

    @property
    def bending_rigidity(self) -> float:
        """D = 3 sqrt(3)/4 k_b (eq. 2)."""
        return 3.0 * SQRT3 / 4.0 * self.k_b

    @property
    def poisson_ratio(self) -> float:
        """nu of eq. 2."""
        return poisson_ratio_from_k_nu(self.k_nu, self.k_s, self.l0)

    @property
    def substrate_stiffness(self) -> float:
        """E_s = 2 k_h / (sqrt(3) l0^2) (eq. 3), horizontal force per area per displacement."""
        return 2.0 * self.k_h / (SQRT3 * self.l0 ** 2)

    def euler_strain(self, rows: int) -> float:
        """eps1 = 4 pi^2 k_b / (n^2 l0^2 k_s), the paper's Euler threshold of n rows
        (width w = sqrt(3)/2 l0 n)."""
        if not isinstance(rows, int) or rows < 1:
            raise ValueError(f"rows={rows!r} is out of range: a positive integer")
        return 4.0 * math.pi ** 2 * self.k_b / (rows ** 2 * self.l0 ** 2 * self.k_s)

    @property
    def max_torque(self) -> float:
        """T_max = f_max sqrt(3)/2, the torque per length the attachment sustains."""
        return self.f_max * SQRT3 / 2.0

    @property
    def blister_size(self) -> float:
        """L1 ~ sqrt(eps) k_b / f_max, the size of a blister in equilibrium (Sec. III)."""
        return math.sqrt(self.eps) * self.k_b / self.f_max if self.f_max > 0 else math.inf

    @property
    def relaxation_length(self) -> float:
        """L2 ~ l0 sqrt(k_s / k_h), the in-plane relaxation length of the attached film."""
        return self.l0 * math.sqrt(self.k_s / self.k_h) if self.k_h > 0 else math.inf
