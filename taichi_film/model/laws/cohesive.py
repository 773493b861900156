r"""A cohesive interface: adhesion as an energy, beside the paper's force threshold.

Under the paper's rule an attached node is pinned at z = 0 and held in plane by k_h until
the film pulls it up harder than f_max. Under this law an attached node is held by two
things in series. The first is the substrate's in-plane spring, the paper's k_h, which
is elastic and never damaged. The second is a thin interface: stiff penalty springs
k_t (tangential) and k_n (normal, opening only, above the hard wall z >= 0). The
interface softens with a damage d in [0, 1] that only grows. A node that comes off has
dissipated Gamma(psi) A, with A = sqrt(3)/2 l0^2 its area, whatever path took it there.

Per attached node, with u = (u_x, u_y, z) its displacement from the anchor:

* **Springs.** The substrate spring k_sub = k_h k_t / (k_t - k_h) sits behind the
  interface's (1 - d) k_t. k_sub is chosen so that the intact series is the paper's k_h
  exactly: an attached film feels the paper's substrate until its interface softens. The
  node feels the secant k_eff = k_h k_t w / (k_t w + k_h d) in plane (w = 1 - d) and
  w k_n z+ normal to the substrate. The interface's own separations are
  delta_t = k_h |u_xy| / (k_t w + k_h d) (the interface point between the springs is
  massless: its force balance) and delta_n = z+. Its tractions are T_t = w k_t delta_t =
  k_eff |u_xy| and T_n = w k_n z+. The stored energy is k_eff |u_xy|^2 / 2 + w k_n z+^2 / 2.
  The energy that drives the damage is the interface's undamaged energy,
  phi = k_t delta_t^2 / 2 + k_n delta_n^2 / 2. This is the release per unit d at fixed u:
  the substrate spring's energy is not interface work.
* **Mixity.** psi is the traction phase angle, tan psi = T_t / T_n: the angle that
  Hutchinson and Suo's rule means. B = sin^2 psi is Benzeggagh and Kenane's shear share. It
  is the energy share G_II / G of a crack tip, and the interface's energy share when
  k_t = k_n.
* **Toughness Gamma(psi)**, one of two stated rules. ``"bk"`` (Benzeggagh-Kenane):
  Gamma_I + (Gamma_II - Gamma_I) B^eta. ``"hs"`` (Hutchinson-Suo):
  Gamma_I [1 + tan^2((1 - lambda) psi)], lambda in (0, 1].
* **The damage surface** (work-consistent: Turon et al., Compos. Struct. 92, 1857, 2010, in
  the damage-mechanics form). Damage grows while phi >= Y_c(d, psi) = Gamma(psi) A y(d), with
  y(d) = r / (1 - d (1 - r))^2. On a path of fixed psi this is the bilinear (triangular)
  law. The traction rises linearly to its strength and falls linearly to zero at the
  final separation, and the work along it is Gamma(psi) A. The ratio of onset to fracture
  energy, r = f_max^2 / (2 k_n Gamma_I A), is the same in every mode, which is Turon's
  consistency condition. The strengths follow from it: f_max in pure opening (the paper's
  number keeps its meaning as the peak force), and f_II = shear_ratio f_max in pure shear.
  That takes k_t = k_n shear_ratio^2 Gamma_I / Gamma_II, derived, not free.
* **Dissipation.** Along the surface the energy released per dd is phi = Y_c(d, psi). A
  damage increment from d to d' is booked as Gamma(psi) A times the integral of y from d
  to d'. Summed over any history that ends at d = 1, this is between min Gamma(psi) A and
  max Gamma(psi) A over the mixities the node went through. With a mode-independent Gamma
  it is exactly Gamma A, on every path: slip then open, open then slip, unload and reload.
  The path-dependence of a damage driven by an equivalent separation (PHYSICS.md Sec. 10:
  up to 1.84 Gamma A for "slip, then open") has no place to enter. A step that jumps past
  the surface (a finite step, or psi changing at fixed d) releases more than it books. The
  difference is lost like the viscous loss, so elastic + stored + booked never rises in an
  overdamped run. ``d`` keeps its largest value: it never heals, and a node unloads and
  reloads along its secant.

**Checks.** The law refuses constants that would make it something else. k_n >= 100 f_max /
l0 and k_t >= 100 f_II / l0: an attached node rises or slips by at most 0.01 l0 before it
softens. k_t >= 10 k_h: the interface holds at most a tenth of the attached film's in-plane
energy, so that damaging it cannot spend the substrate's. Both stiffnesses are at most 1e4
k_s, to keep the f32 update's 1 + h k within its digits. r < 1 (Gamma_I A above the
opening onset energy f_max^2 / (2 k_n)), or the law would snap. Only r enters the no-snap
condition, in every mode, so a soft substrate (small k_h) takes any Gamma. The secant
springs are taken implicitly in the step (as k_h is in the paper's), so no stiffness is
unstable.
"""

import functools
import math
from dataclasses import asdict, dataclass

import numpy as np

from ..backend import ti
from ..lanes.algebra import HUGE, lane_algebra
from ..lattice import ATTACHED, CLAMPED, DETACHED

__all__ = ["CohesiveLaw", "RULES", "node_area", "MIN_KN_PER_F_MAX", "MAX_KN", "MIN_KT_PER_K_H", "NODE_FIELDS"]

#: the rules for Gamma(psi) (module docstring)
RULES = ("bk", "hs")
#: k_n >= this x f_max / l0 (and k_t >= this x f_II / l0): an attached node rises (slips) by
#: at most 0.01 l0 before it softens
MIN_KN_PER_F_MAX = 100.0
#: k_n, k_t <= this x k_s (as k_h: runs.checks.MAX_K_H)
MAX_KN = 1e4
#: k_t >= this x k_h: the interface holds at most a tenth of the attached film's in-plane energy
MIN_KT_PER_K_H = 10.0
#: the law's per-node fields: damage d, the paper's k_h (the intact series of substrate and
#: interface), the energy dissipated, and the node's Gamma over the law's (a substrate map's
#: per-node toughness, 1 elsewhere)
NODE_FIELDS = ("damage", "k_h0", "dissipated", "scale")
#: the indices of NODE_FIELDS that a step changes (damage, dissipated)
STEPPED = (0, 2)
#: the law's constants as its kernels read them, by name (0-D fields of its state, written
#: once: CohesiveLaw.constant_values): k_n, k_t, Gamma_I, Gamma_II, eta, lambda, the node's
#: area A, 1 / (2 k_n Gamma_I) (the onset energy is f_max^2 Gamma(psi) times it) and the
#: least Gamma over the mixities.  Loaded from memory where the update uses them: as kernel
#: arguments LLVM's reassociation regrouped the products they enter (an ulp in the damage)
CONSTANTS = ("k_n", "k_t", "gamma_i", "gamma_ii", "eta", "lam", "area", "onset", "gamma_min")


def node_area(l0: float = 1.0) -> float:
    """The area a node of the triangular lattice stands for, sqrt(3)/2 l0^2."""
    return math.sqrt(3.0) / 2.0 * l0 * l0


def _number(name, value, low=None, high=None, low_open=True, what=""):
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ValueError(f"{name}={value!r} must be a finite number{what}")
    if low is not None and (value <= low if low_open else value < low):
        raise ValueError(f"{name}={value!r} is out of range: {name} {'>' if low_open else '>='} {low:g}{what}")
    if high is not None and value > high:
        raise ValueError(f"{name}={value!r} is out of range: {name} <= {high:g}{what}")
    return float(value)


@dataclass(frozen=True)
class CohesiveLaw:
    """The cohesive interface's constants, in the paper's units (k_s, l0 = 1 by default).

    ``gamma`` is Gamma_I, the work per area to separate the interface in pure opening
    (units of k_s: energy per l0^2). ``gamma_ii`` is Gamma_II in pure shear (default
    ``gamma``: mode-independent). ``rule`` is "bk" with exponent ``eta``, or "hs" with
    ``lam`` (which then sets Gamma_II; leave ``gamma_ii`` out). ``k_n`` is the interface's
    normal penalty stiffness. ``shear_ratio`` is the shear strength f_II over f_max; the
    tangential stiffness ``k_t`` follows from it (module docstring).
    """

    gamma: float
    k_n: float = 1000.0
    gamma_ii: float | None = None
    rule: str = "bk"
    eta: float = 2.0
    lam: float | None = None
    shear_ratio: float = 1.0

    def __post_init__(self):
        _number("gamma", self.gamma, 0.0, what=" (Gamma_I, the work of separation per area, units of k_s)")
        _number("k_n", self.k_n, 0.0, MAX_KN, what=" (the interface's normal stiffness, units of k_s)")
        _number("shear_ratio", self.shear_ratio, 0.0, 100.0, what=" (f_II / f_max)")
        if self.rule not in RULES:
            raise ValueError(f"rule={self.rule!r} is not known: 'bk' (Benzeggagh-Kenane, with eta) or 'hs' "
                             "(Hutchinson-Suo, with lam)")
        if self.rule == "bk":
            if self.lam is not None:
                raise ValueError("lam is the Hutchinson-Suo rule's: give rule='hs' with it, or eta for 'bk'")
            _number("eta", self.eta, 0.0, 20.0, what=" (the Benzeggagh-Kenane exponent)")
            if self.gamma_ii is not None:
                _number("gamma_ii", self.gamma_ii, 0.0, what=" (Gamma_II, units of k_s)")
        else:
            if self.gamma_ii is not None:
                raise ValueError(f"gamma_ii={self.gamma_ii!r} is set by lam under the Hutchinson-Suo rule: give one "
                                 "of them")
            if not (isinstance(self.eta, (int, float)) and self.eta == 2.0):
                raise ValueError(f"eta={self.eta!r} is the Benzeggagh-Kenane rule's exponent: give rule='bk' with it "
                                 "(the Hutchinson-Suo rule takes lam)")
            if self.lam is None:
                raise ValueError("rule='hs' needs lam in (0, 1]: Gamma(psi) = Gamma_I [1 + tan^2((1 - lam) psi)]")
            _number("lam", self.lam, 0.0, 1.0, what=" (lam = 1: mode-independent; lam -> 0: no shear separation)")
        if self.k_t > MAX_KN:
            raise ValueError(f"shear_ratio={self.shear_ratio!r} is out of range with k_n={self.k_n!r}: the "
                             f"interface's tangential stiffness k_t = k_n shear_ratio^2 Gamma_I / Gamma_II = "
                             f"{self.k_t:.4g} would exceed {MAX_KN:g}; use a smaller k_n or shear_ratio")

    # --------------------------------------------------------------- the law
    @property
    def gamma_shear(self) -> float:
        """Gamma_II: the toughness in pure shear (B = 1)."""
        return float(self.toughness(1.0))

    @property
    def k_t(self) -> float:
        """The interface's tangential stiffness, k_n shear_ratio^2 Gamma_I / Gamma_II: the
        one with which the shear strength is shear_ratio f_max (Turon's consistency)."""
        return self.k_n * self.shear_ratio ** 2 * self.gamma / self.gamma_shear

    def toughness(self, B):
        """Gamma(B) per area, B = sin^2 psi: BK or HS (module docstring)."""
        B = np.clip(np.asarray(B, dtype=float), 0.0, 1.0)
        if self.rule == "bk":
            g2 = self.gamma if self.gamma_ii is None else self.gamma_ii
            return self.gamma + (g2 - self.gamma) * B ** self.eta
        psi = np.arcsin(np.sqrt(B))
        return self.gamma * (1.0 + np.tan((1.0 - self.lam) * psi) ** 2)

    def onset(self, B, f_max):
        """The interface's energy phi at which damage starts at mixity B: r Gamma(B) A, i.e.
        f_max^2 Gamma(B) / (2 k_n Gamma_I) (f_max^2 / (2 k_n) in opening, f_II^2 / (2 k_t) in shear)."""
        return np.asarray(f_max, dtype=float) ** 2 * self.toughness(B) / (2.0 * self.k_n * self.gamma)

    def secant(self, k_h, d):
        """The in-plane stiffness a node feels, substrate and interface in series:
        k_h k_t w / (k_t w + k_h d), w = 1 - d (k_h intact, 0 at d = 1)."""
        k_h, d = np.asarray(k_h, dtype=float), np.asarray(d, dtype=float)
        w = 1.0 - d
        den = self.k_t * w + k_h * d
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(den > 0, k_h * self.k_t * w / np.where(den > 0, den, 1.0), 0.0)

    def interface(self, u, d, k_h):
        """(phi, B): the interface's undamaged energy and mixity sin^2 psi at displacement(s)
        ``u`` (..., 3) from the anchor, damage ``d`` and the paper's ``k_h``."""
        u, d = np.asarray(u, dtype=float), np.asarray(d, dtype=float)
        w = 1.0 - d
        den = self.k_t * w + np.asarray(k_h, dtype=float) * d
        with np.errstate(invalid="ignore", divide="ignore"):
            a = np.where(den > 0, k_h / np.where(den > 0, den, 1.0), 0.0)   # delta_t / |u_xy|
            s2 = u[..., 0] ** 2 + u[..., 1] ** 2
            z = np.maximum(u[..., 2], 0.0)
            phi = 0.5 * (self.k_t * a * a * s2 + self.k_n * z * z)
            t2, n2 = (self.k_t * a) ** 2 * s2, (self.k_n * z) ** 2
            B = np.where(t2 + n2 > 0, t2 / np.where(t2 + n2 > 0, t2 + n2, 1.0), 0.0)
        return phi, B

    def advance(self, u, d, k_h, f_max, scale=1.0, l0: float = 1.0):
        """One history step of the damage: (d', booked) at displacement(s) ``u`` from damage
        ``d``: d' = max(d, the surface's d at u) and the energy booked as dissipated,
        Gamma(psi) A scale times the integral of y from d to d' (module docstring).  The
        NumPy twin of the step's update, for path integrations."""
        d = np.asarray(d, dtype=float)
        phi, B = self.interface(u, d, k_h)
        f_max = np.asarray(f_max, dtype=float)
        y0 = self.onset(B, f_max)                                       # r Gamma(B) A scale
        r = f_max ** 2 / (2.0 * self.k_n * self.gamma * node_area(l0) * np.asarray(scale, dtype=float))
        with np.errstate(invalid="ignore", divide="ignore"):
            root = np.minimum(np.sqrt(np.where(y0 > 0, phi / y0, 0.0)), 1.0 / r)   # 1 / (1 - d' (1 - r))
            target = np.where(root * r >= 1.0, 1.0, (1.0 - 1.0 / np.maximum(root, 1.0)) / (1.0 - r))
            grows = target > d
            booked = np.where(grows, y0 / (1.0 - r) * (root - 1.0 / (1.0 - d * (1.0 - r))), 0.0)
        return np.where(grows, np.minimum(target, 1.0), d), booked

    def stored(self, u, d, k_h):
        """The energy substrate and damaged interface store at ``u``:
        k_eff |u_xy|^2 / 2 + (1 - d) k_n z+^2 / 2."""
        u = np.asarray(u, dtype=float)
        z = np.maximum(u[..., 2], 0.0)
        return 0.5 * (self.secant(k_h, d) * (u[..., 0] ** 2 + u[..., 1] ** 2)
                      + (1.0 - np.asarray(d)) * self.k_n * z * z)

    def forces(self, u, d, k_h):
        """-(k_eff u_x, k_eff u_y, (1 - d) k_n z+): the force of substrate and interface on a node at ``u``."""
        u = np.asarray(u, dtype=float)
        k = self.secant(k_h, d)
        return -np.stack([k * u[..., 0], k * u[..., 1], (1.0 - np.asarray(d)) * self.k_n * np.maximum(u[..., 2], 0.0)],
                         axis=-1)

    # --------------------------------------------------------------- checks
    def snap_ratio(self, f_max, l0: float = 1.0) -> np.ndarray:
        """r = f_max^2 / (2 k_n Gamma_I A) per node: the onset energy over the fracture energy,
        the same in every mode; the law snaps where it is 1 or more."""
        return np.asarray(f_max, dtype=float) ** 2 / (2.0 * self.k_n * self.gamma * node_area(l0))

    def check(self, f_max: float, k_h: float, l0: float = 1.0) -> None:
        """Refuse constants that would not make the law of the module docstring: a k_n or
        k_t that lets the attached film float or slip, a k_t that holds more than a tenth of
        the in-plane energy at the largest ``k_h``, or a Gamma below the onset energy."""
        if not (isinstance(f_max, (int, float)) and math.isfinite(f_max) and f_max > 0):
            raise ValueError(f"the cohesive law needs a finite f_max > 0 (its peak opening force), not {f_max!r}")
        if self.k_n < MIN_KN_PER_F_MAX * f_max / l0:
            raise ValueError(f"k_n={self.k_n!r} is out of range: an attached node would rise by f_max/k_n = "
                             f"{f_max / self.k_n:.3g} l0 before it softens; use k_n >= "
                             f"{MIN_KN_PER_F_MAX * f_max / l0:.4g} ({MIN_KN_PER_F_MAX:g} f_max / l0: 0.01 l0)")
        f_ii = self.shear_ratio * f_max
        if self.k_t < MIN_KN_PER_F_MAX * f_ii / l0:
            raise ValueError(f"shear_ratio={self.shear_ratio!r} is out of range: the interface's k_t = "
                             f"{self.k_t:.4g} would let an attached node slip by f_II/k_t = {f_ii / self.k_t:.3g} l0 "
                             f"before it softens; raise k_n (k_t = k_n shear_ratio^2 Gamma_I / Gamma_II)")
        self._check_k_h(k_h)
        r = float(self.snap_ratio(f_max, l0))
        if r >= 1.0:
            raise ValueError(f"gamma={self.gamma!r} is out of range: the law would snap (Gamma A below the onset "
                             f"energy f_max^2/(2 k_n) of a node); use gamma >= {self.gamma * r * 1.0001:.4g}, a "
                             f"stiffer k_n (>= {self.k_n * r * 1.0001:.4g}), or a smaller f_max")

    def _check_k_h(self, k_h) -> None:
        k_h = float(np.max(k_h, initial=0.0))
        if k_h * MIN_KT_PER_K_H > self.k_t:
            raise ValueError(f"k_h={k_h:.4g} is out of range for the cohesive law: its interface's k_t = "
                             f"{self.k_t:.4g} must be >= {MIN_KT_PER_K_H:g} k_h, so that it holds at most a tenth "
                             f"of the attached film's in-plane energy; use k_n >= "
                             f"{self.k_n * MIN_KT_PER_K_H * k_h / self.k_t * 1.0001:.4g} "
                             "(k_t = k_n shear_ratio^2 Gamma_I / Gamma_II)")

    def check_nodes(self, scale, f_max, k_h, attached, l0: float = 1.0) -> None:
        """Refuse per-node toughness (``scale``: each node's Gamma over the law's), f_max and
        k_h with which an ``attached`` node's law would snap or spend the substrate's energy,
        naming the node and the least Gamma that holds there."""
        self._check_k_h(np.where(attached, k_h, 0.0))
        live = attached & np.isfinite(f_max)
        if not live.any():
            return
        if (f_max[live] <= 0).any():
            node = int(np.flatnonzero(live & (f_max <= 0))[0])
            raise ValueError(f"f_max={f_max[node]!r} at node {node} is out of range for the cohesive law: its peak "
                             "opening force must be > 0 on an attached node")
        need = self.snap_ratio(f_max[live], l0) / scale[live]
        worst = int(np.argmax(need))
        if need[worst] >= 1.0:
            node = int(np.flatnonzero(live)[worst])
            raise ValueError(f"gamma={self.gamma * scale[node]:.4g} at node {node} is out of range: with "
                             f"its f_max = {f_max[node]:.4g} the law would snap; use gamma "
                             f">= {self.gamma * scale[node] * need[worst] * 1.0001:.4g} there, or a smaller "
                             "f_max")

    def opening(self, z, d, attached) -> tuple:
        """(the normal spring's force, its stored energy) per node at heights ``z`` and damage
        ``d``: -(1 - d) k_n z and (1 - d) k_n z^2 / 2 on ``attached`` nodes (z > 0), 0 elsewhere."""
        z = np.maximum(z, 0.0)
        w = np.where(attached, 1.0 - d, 0.0)
        return -w * self.k_n * z, 0.5 * w * self.k_n * z * z

    def record(self) -> dict:
        return {"adhesion": "cohesive", "law": "work-consistent", **asdict(self), "gamma_shear": self.gamma_shear,
                "k_t": self.k_t}

    # --------------------------------------------------------------- the kernels' side
    node_fields = NODE_FIELDS
    stepped = STEPPED
    constants = CONSTANTS

    @property
    def _rule_code(self) -> int:
        """What the compiled update depends on: the rule (0 BK, 1 Hutchinson-Suo, 2 BK with
        eta = 2: B * B instead of pow, a call per lane that took most of the cohesive lane
        step's time), not the constants' values."""
        return 2 if self.rule == "bk" and self.eta == 2.0 else {"bk": 0, "hs": 1}[self.rule]

    def constant_values(self, params) -> dict:
        """The values of CONSTANTS for a simulation of ``params`` (written into the law's fields
        once: the kernels read them from there, by name)."""
        return {"k_n": self.k_n, "k_t": self.k_t, "gamma_i": self.gamma, "gamma_ii": self.gamma_shear,
                "eta": self.eta, "lam": 0.0 if self.lam is None else self.lam,
                "area": params.l0 ** 2 * math.sqrt(3.0) / 2.0, "onset": 1.0 / (2.0 * self.k_n * self.gamma),
                "gamma_min": min(self.gamma, self.gamma_shear)}

    def node_update(self, real, implicit: bool, normal=None):
        _implicit_only(implicit, normal)
        return node_update(real, self._rule_code)

    def lane_update(self, real, lanes: int, implicit: bool, normal=None):
        _implicit_only(implicit, normal)
        return lane_update(real, lanes, self._rule_code)


def _implicit_only(implicit: bool, normal=None) -> None:
    if not implicit:
        raise ValueError("the cohesive law's springs are taken implicitly: use scheme='semi-implicit'")
    if normal is not None:
        raise ValueError(f"the cohesive law's step holds to the rigid substrate only, not to a {normal!r} one")


@ti.func
def toughness(B, c: ti.template(), rule: ti.template()):
    """Gamma(B) for a mixity B = sin^2 psi (a number, or a vector of lanes): BK (rule 0),
    Hutchinson-Suo (rule 1), BK with eta = 2 (rule 2); ``c`` the law's constants (0-D fields by name)."""
    g = B * 0
    if ti.static(rule == 0):
        g = c.gamma_i[None] + (c.gamma_ii[None] - c.gamma_i[None]) * ti.pow(B, c.eta[None])
    elif ti.static(rule == 2):
        g = c.gamma_i[None] + (c.gamma_ii[None] - c.gamma_i[None]) * (B * B)
    else:
        psi = (1 - c.lam[None]) * ti.asin(ti.sqrt(B))
        t = ti.sin(psi) / ti.cos(psi)
        g = c.gamma_i[None] * (1 + t * t)
    return g


@ti.func
def interface_energy(half, kh, kt, kn, inv, x, y, z):
    """(phi, T_t^2, T_n^2) undamaged, element by element (a node, or a vector of lanes): the
    interface's energy and tractions at displacement (x, y, z), with ``inv`` = 1 / (k_t w +
    k_h d) (its slip is k_h |u_xy| inv: the series' force balance) and ``half`` 1/2 in the
    step's float type."""
    a = kh * inv                                      # the interface's slip over |u_xy|
    phi_t = kt * a * a * (x * x + y * y)              # 2 x its tangential energy, k_t delta_t^2
    phi_n = kn * z * z
    return half * (phi_t + phi_n), kt * phi_t, kn * phi_n


@functools.cache
def surface(real, rule: int):
    """``grow(c, phi, t2, n2, fm2, scale, d) -> (d', booked)``: the damage surface, element by
    element (a node, or a vector of lanes).  From the interface's energy ``phi``, its
    undamaged tractions squared ``t2`` (tangential) and ``n2`` (normal), f_max^2 ``fm2``,
    the node's toughness ``scale`` and damage ``d``: d' is the larger of d and the
    surface's d at phi (1 from the final separation on), booked the energy dissipated from d
    to d', Gamma(psi) A scale times the integral of y (module docstring)."""
    @ti.func
    def grow(c: ti.template(), phi, t2, n2, fm2, scale, d):
        one, zero, tiny = ti.cast(1, real), ti.cast(0, real), ti.cast(1e-30, real)
        B = t2 / ti.max(t2 + n2, tiny)                                  # sin^2 psi
        y0 = fm2 * toughness(B, c, rule) * c.onset[None]                # r Gamma(psi) A scale
        r = fm2 * c.onset[None] / (c.area[None] * scale)                # f_max^2 / (2 k_n Gamma_I A scale)
        root = ti.min(ti.sqrt(phi / ti.max(y0, tiny)), one / r)         # 1 / (1 - d' (1 - r))
        target = ti.select(root * r >= one, one, (one - one / ti.max(root, one)) / (one - r))
        up = target > d
        booked = ti.select(up, y0 / (one - r) * (root - one / (one - d * (one - r))), zero)
        return ti.select(up, ti.min(target, one), d), booked

    return grow


@functools.cache
def node_update(real, rule: int):
    """``attached(film, state, j, i, f, h) -> free`` (always 0: the node moves under the
    law): an attached node moves with its secant springs (k_eff in plane, (1 - d) k_n
    normal) taken implicitly, above the wall; then its damage follows the surface from the
    new state, never decreasing, and the energy booked is added to ``dissipated``; at d = 1
    it detaches (counted atomically).  ``film.k_h`` holds the secant k_eff, so that the film
    kernels' forces and energies see it; ``state`` holds NODE_FIELDS and the law's ``constants``."""
    grow = surface(real, rule)

    @ti.func
    def attached(film: ti.template(), state: ti.template(), j, i, f, h):
        un = film.u[j, i]
        one, zero, half = ti.cast(1, real), ti.cast(0, real), ti.cast(0.5, real)
        d = state.damage[j, i]
        kh, kn, kt = state.k_h0[j, i], state.constants.k_n[None], state.constants.k_t[None]
        w = one - d
        inv = one / (kt * w + kh * d)                 # > 0: an attached node has d < 1
        keff = kh * kt * w * inv
        un.x = (un.x + h * f.x) / (one + h * keff)
        un.y = (un.y + h * f.y) / (one + h * keff)
        un.z = ti.max((un.z + h * f.z) / (one + h * w * kn), zero)
        phi, t2, n2 = interface_energy(half, kh, kt, kn, inv, un.x, un.y, un.z)
        fm2 = film.f_max[j, i] * film.f_max[j, i]
        # past the least onset over the mixities (f_max^2 Gamma_min / (2 k_n Gamma_I))?
        if phi > fm2 * state.constants.gamma_min[None] * state.constants.onset[None]:
            dn, booked = grow(state.constants, phi, t2, n2, fm2, state.scale[j, i], d)
            if dn > d:
                state.dissipated[j, i] += booked
                d = dn
                w = one - d
                keff = kh * kt * w / (kt * w + kh * d)
        if d >= one:
            film.status[j, i] = ti.cast(DETACHED, ti.i8)
            film.k_h[j, i] = zero
            state.damage[j, i] = one
            ti.atomic_add(film.detached[None], 1)
        else:
            state.damage[j, i] = d
            film.k_h[j, i] = keff
        film.u[j, i] = un
        return 0

    return attached


@functools.cache
def lane_update(real, lanes: int, rule: int):
    """``update(lane, film, state, j, b, f, h, track) -> change``: :func:`node_update`
    lane by lane, in its order of operations (the secant springs implicitly, then the damage
    from the new state, never decreasing; detached at d = 1), clamped and detached lanes
    included; ``state`` the lanes of NODE_FIELDS and the law's ``constants``.  Returns the
    largest change of a displacement component per lane (HUGE where a node detached), zeros
    without ``track``."""
    A = lane_algebra(real, lanes)
    L, vl, ml, comp = A.L, A.vl, A.ml, A.comp
    grow = surface(real, rule)

    @ti.func
    def update(lane: ti.template(), film: ti.template(), state: ti.template(), j, b, f, h, track: ti.template()):
        s = lane.status[j, b]
        uc = lane.u[j, b]
        zero, one, half, tiny = ti.cast(0, real), ti.cast(1, real), ti.cast(0.5, real), ti.cast(1e-30, real)
        attached = s == ATTACHED
        clamped = s == CLAMPED
        d = state.damage[j, b]
        kh = state.k_h0[j, b]
        kn, kt = state.constants.k_n[None], state.constants.k_t[None]
        w = one - d
        inv = one / ti.max(kt * w + kh * d, tiny)    # detached lanes: d = 1, k_h = 0
        keff = kh * kt * w * inv
        x, y, z = comp(uc, 0), comp(uc, 1), comp(uc, 2)
        fx, fy, fz = comp(f, 0), comp(f, 1), comp(f, 2)
        xn = ti.select(clamped, x, ti.select(attached, (x + h * fx) / (one + h * keff), x + h * fx))
        yn = ti.select(clamped, y, ti.select(attached, (y + h * fy) / (one + h * keff), y + h * fy))
        zn = ti.select(clamped, z, ti.select(attached, ti.max((z + h * fz) / (one + h * w * kn), zero),
                                             ti.max(z + h * fz, zero)))
        phi, t2, n2 = interface_energy(half, kh, kt, kn, inv, xn, yn, zn)
        fm = lane.f_max[j, b]
        fm2 = fm * fm
        # past the least onset (node_update): a cell none of whose lanes is past it changes
        # no damage, and skips the rest
        past = attached & (phi > fm2 * state.constants.gamma_min[None] * state.constants.onset[None])
        gone = clamped & attached  # no lane: only a lane whose damage grows to 1 below is gone
        if ti.select(past, 1, 0).sum() > 0:
            dn, booked = grow(state.constants, phi, t2, n2, fm2, state.scale[j, b], d)
            up = past & (dn > d)
            state.dissipated[j, b] += ti.select(up, booked, zero)
            d = ti.select(up, dn, d)
            gone = attached & (d >= one)
            newly = ti.select(gone, 1, 0).sum()
            if newly > 0:
                lane.status[j, b] = ti.select(gone, DETACHED, s)
                ti.atomic_add(film.detached[None], newly)
            w = one - d
            keff = kh * kt * w / ti.max(kt * w + kh * d, tiny)
            lane.k_h[j, b] = ti.select(gone, zero, ti.select(attached, keff, lane.k_h[j, b]))
            state.damage[j, b] = ti.select(gone, one, d)
        un = ml(0)
        for l in ti.static(range(L)):
            un[0, l] = xn[l]
            un[1, l] = yn[l]
            un[2, l] = zn[l]
        lane.u[j, b] = un
        change = vl(0)
        if ti.static(track):
            change = ti.max(ti.max(ti.abs(xn - x), ti.abs(yn - y)), ti.abs(zn - z))
            change = ti.select(gone, ti.cast(HUGE, real), change)
        return change

    return update
