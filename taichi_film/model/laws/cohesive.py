r"""A cohesive interface: adhesion as an energy, beside the paper's force threshold.

Under the paper's rule an attached node is pinned at z = 0 until the film pulls it up
harder than f_max; the energy it takes to detach it depends on the shape of the front.
Under this law an attached node is held by springs that soften with a damage variable
``d`` in [0, 1] that only grows, and the work to take a node from intact to detached is
Gamma times its area A = sqrt(3)/2 l0^2, exactly, for every proportional path.

The law, per attached node, with its displacement from the anchor (u_x, u_y, z):

* springs: k_h in plane (the paper's), k_n normal to the substrate (opening only: the hard
  wall z >= 0 stays below); the undamaged energy is
  ``phi = phi_s + phi_n = k_h |u_xy|^2 / 2 + k_n z^2 / 2``, the stored energy
  ``(1 - d) phi``, the forces ``-(1 - d) (k_h u_xy, k_n z)``.
* mode mixity: the shear share of the energy, ``B = phi_s / phi`` (0: pure opening,
  1: pure shear). With k_h = k_n it is ``sin^2 psi`` of the traction phase angle
  ``tan psi = T_s / T_n``, and this module uses ``psi_B = asin(sqrt(B))`` as that angle.
* onset (the quadratic traction criterion): damage starts where
  ``(T_n / f_max)^2 + (T_s / f_II)^2 = 1`` with ``T_n = k_n z``, ``T_s = k_h |u_xy|``;
  in energies, ``phi_0(B) = 1 / ((1 - B) / phi_0I + B / phi_0II)`` with
  ``phi_0I = f_max^2 / (2 k_n)``, ``phi_0II = f_II^2 / (2 k_h)``, ``f_II = shear_ratio f_max``.
  So in pure opening the node holds exactly the paper's f_max before it softens.
* toughness Gamma(B), one of two stated rules:
  ``"bk"`` (Benzeggagh-Kenane): ``Gamma_I + (Gamma_II - Gamma_I) B^eta``;
  ``"hs"`` (Hutchinson-Suo): ``Gamma_I [1 + tan^2((1 - lambda) psi_B)]``, lambda in (0, 1].
* the bilinear (triangular) law in e = sqrt(phi): with ``e0 = sqrt(phi_0)`` and
  ``e_f = Gamma(B) A / e0``, ``d = e_f (e - e0) / (e (e_f - e0))`` between them (0 below,
  1 beyond). The generalised traction ``2 (1 - d) e`` then rises linearly to e0 and falls
  linearly to zero at e_f, and the work along any proportional path is
  ``integral 2 (1 - d) e de = e0 e_f = Gamma(B) A``: the law's definition.
  ``d`` keeps its largest value (``max`` with the last step's): it never heals, and a node
  unloads and reloads along the secant ``(1 - d) k``.
* dissipation: at fixed displacement a damage increment dd releases ``phi dd``; summed
  over a node's history it is what the interface took (``Simulation.dissipated``), so that
  elastic + cohesive stored energy + dissipated work never rises in an overdamped run.

Why bilinear: its intact stiffness is the attachment itself (k_h as in the paper), its
strength is f_max (the paper's number keeps its meaning as the peak force), and its area is
set independently by Gamma, so the process zone (where d is between 0 and 1) can be made
several nodes long by the choice of f_max for a given Gamma (PHYSICS.md Sec. 9: otherwise a
cohesive law on a lattice acts as a threshold again). Why these checks on k_n: an attached
node rises by f_max / k_n before it softens, so k_n >= 100 f_max / l0 keeps that rise under
0.01 l0 (the film does not visibly float); the secant spring is treated implicitly in the
step (as k_h is), so no k_n is unstable, and k_n at most 1e4 k_s keeps the f32 update's
1 + h k_n within its digits. Gamma A must exceed the onset energy phi_0 at every mixity,
or the law would snap (e_f < e0): that is refused, saying the smallest Gamma that does.
"""

import functools
import math
from dataclasses import asdict, dataclass

import numpy as np

from ..backend import ti
from ..lanes.algebra import HUGE, lane_algebra
from ..lattice import ATTACHED, CLAMPED, DETACHED

__all__ = ["CohesiveLaw", "RULES", "node_area", "MIN_KN_PER_F_MAX", "MAX_KN", "NODE_FIELDS"]

#: the rules for Gamma(B) (module docstring)
RULES = ("bk", "hs")
#: k_n >= this x f_max / l0: an attached node rises by at most 0.01 l0 before it softens
MIN_KN_PER_F_MAX = 100.0
#: k_n <= this x k_s (as k_h: runs.checks.MAX_K_H)
MAX_KN = 1e4
#: the law's per-node fields: damage d, the intact k_h, the energy released, and the node's
#: Gamma over the law's (a substrate map's per-node toughness, 1 elsewhere)
NODE_FIELDS = ("damage", "k_h0", "dissipated", "scale")
#: the indices of NODE_FIELDS that a step changes (damage, dissipated)
STEPPED = (0, 2)
#: the law's constants as its kernels read them, by name (0-D fields of its state, written
#: once: CohesiveLaw.constant_values): k_n, Gamma_I, Gamma_II, eta, lambda, the node's area A
#: and (f_max / f_II)^2.  Loaded from memory where the update uses them, as every step
#: before: as kernel arguments LLVM's reassociation regrouped the products they enter (an
#: ulp in the damage at some nodes of some runs)
CONSTANTS = ("k_n", "gamma_i", "gamma_ii", "eta", "lam", "area", "inv_shear2")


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
    (units of k_s: energy per l0^2); ``gamma_ii`` Gamma_II in pure shear (default
    ``gamma``: mode-independent); ``rule`` "bk" with exponent ``eta`` or "hs" with
    ``lam`` (which then sets Gamma_II; ``gamma_ii`` must be left out); ``k_n`` the
    normal spring; ``shear_ratio`` the shear strength f_II over f_max.
    """

    gamma: float
    k_n: float = 10.0
    gamma_ii: float | None = None
    rule: str = "bk"
    eta: float = 2.0
    lam: float | None = None
    shear_ratio: float = 1.0

    def __post_init__(self):
        _number("gamma", self.gamma, 0.0, what=" (Gamma_I, the work of separation per area, units of k_s)")
        _number("k_n", self.k_n, 0.0, MAX_KN, what=" (the normal spring, units of k_s)")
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

    # --------------------------------------------------------------- the law
    @property
    def gamma_shear(self) -> float:
        """Gamma_II: the toughness in pure shear (B = 1)."""
        return float(self.toughness(1.0))

    def toughness(self, B):
        """Gamma(B) per area: BK or HS (module docstring); B the shear share of the energy."""
        B = np.clip(np.asarray(B, dtype=float), 0.0, 1.0)
        if self.rule == "bk":
            g2 = self.gamma if self.gamma_ii is None else self.gamma_ii
            return self.gamma + (g2 - self.gamma) * B ** self.eta
        psi = np.arcsin(np.sqrt(B))
        return self.gamma * (1.0 + np.tan((1.0 - self.lam) * psi) ** 2)

    def onset(self, B, f_max: float, k_h: float):
        """phi_0(B): the undamaged energy at which damage starts (quadratic traction criterion)."""
        B = np.clip(np.asarray(B, dtype=float), 0.0, 1.0)
        phi_1 = f_max ** 2 / (2.0 * self.k_n)
        phi_2 = (self.shear_ratio * f_max) ** 2 / (2.0 * k_h) if k_h > 0 else math.inf
        return 1.0 / ((1.0 - B) / phi_1 + B / phi_2)

    def damage(self, u, f_max: float, k_h: float, l0: float = 1.0):
        """d of the law at displacement(s) ``u`` (..., 3) from a node's anchor, from intact
        (the history's max is the caller's: ``max(d_old, damage(u))``)."""
        u = np.asarray(u, dtype=float)
        phi_s = 0.5 * k_h * (u[..., 0] ** 2 + u[..., 1] ** 2)
        phi_n = 0.5 * self.k_n * np.maximum(u[..., 2], 0.0) ** 2
        phi = phi_s + phi_n
        with np.errstate(invalid="ignore", divide="ignore"):
            B = np.where(phi > 0, phi_s / phi, 0.0)
            e, e0 = np.sqrt(phi), np.sqrt(self.onset(B, f_max, k_h))
            ef = self.toughness(B) * node_area(l0) / e0
            d = np.where(e > e0, ef * (e - e0) / (e * (ef - e0)), 0.0)
        return np.clip(d, 0.0, 1.0)

    def stored(self, u, d, k_h: float):
        """(1 - d) phi: the energy the damaged interface stores at ``u``."""
        u = np.asarray(u, dtype=float)
        return (1.0 - np.asarray(d)) * 0.5 * (k_h * (u[..., 0] ** 2 + u[..., 1] ** 2)
                                              + self.k_n * np.maximum(u[..., 2], 0.0) ** 2)

    def forces(self, u, d, k_h: float):
        """-(1 - d) (k_h u_x, k_h u_y, k_n z+): the interface's force on a node at ``u``."""
        u = np.asarray(u, dtype=float)
        w = (1.0 - np.asarray(d))[..., None]
        return -w * np.stack([k_h * u[..., 0], k_h * u[..., 1], self.k_n * np.maximum(u[..., 2], 0.0)], axis=-1)

    # --------------------------------------------------------------- checks
    def snap_ratio(self, f_max, k_h, l0: float = 1.0) -> np.ndarray:
        """max over the mixity B of phi_0(B) / (Gamma(B) A) per node, for arrays of f_max and
        k_h: the law snaps (e_f < e0) where this is 1 or more (in chunks: nodes x 201 B)."""
        f_max, k_h = np.broadcast_arrays(np.asarray(f_max, dtype=float), np.asarray(k_h, dtype=float))
        B = np.linspace(0.0, 1.0, 201)
        tough = self.toughness(B) * node_area(l0)
        out = np.empty(f_max.shape)
        flat_f, flat_k, flat_o = f_max.reshape(-1), k_h.reshape(-1), out.reshape(-1)
        for a in range(0, flat_f.size, 20_000):
            f, k = flat_f[a:a + 20_000, None], flat_k[a:a + 20_000, None]
            with np.errstate(divide="ignore"):
                inv = (1.0 - B) * 2.0 * self.k_n / f ** 2 + np.where(k > 0, B * 2.0 * k / (self.shear_ratio * f) ** 2,
                                                                      0.0)
                flat_o[a:a + 20_000] = np.max(1.0 / (inv * tough), axis=1)
        return out

    def check(self, f_max: float, k_h: float, l0: float = 1.0) -> None:
        """Refuse constants that would not make the law of the module docstring: a k_n that
        lets the attached film float, or a Gamma below the onset energy at some mixity."""
        if not (isinstance(f_max, (int, float)) and math.isfinite(f_max) and f_max > 0):
            raise ValueError(f"the cohesive law needs a finite f_max > 0 (its peak opening force), not {f_max!r}")
        if self.k_n < MIN_KN_PER_F_MAX * f_max / l0:
            raise ValueError(f"k_n={self.k_n!r} is out of range: an attached node would rise by f_max/k_n = "
                             f"{f_max / self.k_n:.3g} l0 before it softens; use k_n >= "
                             f"{MIN_KN_PER_F_MAX * f_max / l0:.4g} ({MIN_KN_PER_F_MAX:g} f_max / l0: 0.01 l0)")
        B = np.linspace(0.0, 1.0, 201)
        need = self.onset(B, f_max, k_h) / (self.toughness(B) * node_area(l0))
        worst = int(np.argmax(need))
        if need[worst] >= 1.0:
            least = self.gamma * need[worst] * 1.0001
            other = self._shear_ratio_that_holds(f_max, k_h, l0) if B[worst] > 0.5 else "a stiffer k_n"
            raise ValueError(f"gamma={self.gamma!r} is out of range: at mixity B = {B[worst]:.2f} the law would snap "
                             f"(Gamma A below the energy at onset, f^2/(2 k) of a node); use gamma >= "
                             f"{least:.4g}, {other}, or a smaller f_max")

    def check_nodes(self, scale, f_max, k_h, attached, l0: float = 1.0) -> None:
        """Refuse per-node toughness (``scale``: each node's Gamma over the law's), f_max and
        k_h with which an ``attached`` node's law would snap, naming the node and the least
        Gamma that holds there."""
        live = attached & np.isfinite(f_max) & (f_max > 0)
        if not live.any():
            return
        need = self.snap_ratio(f_max[live], k_h[live], l0) / scale[live]
        worst = int(np.argmax(need))
        if need[worst] >= 1.0:
            node = int(np.flatnonzero(live)[worst])
            raise ValueError(f"gamma={self.gamma * scale[node]:.4g} at node {node} is out of range: with "
                             f"its f_max = {f_max[node]:.4g} and k_h = {k_h[node]:.4g} the law would snap; use gamma "
                             f">= {self.gamma * scale[node] * need[worst] * 1.0001:.4g} there, or a smaller "
                             "f_max")

    def opening(self, z, d, attached) -> tuple:
        """(the normal spring's force, its stored energy) per node at heights ``z`` and damage
        ``d``: -(1 - d) k_n z and (1 - d) k_n z^2 / 2 on ``attached`` nodes (z > 0), 0 elsewhere."""
        z = np.maximum(z, 0.0)
        w = np.where(attached, 1.0 - d, 0.0)
        return -w * self.k_n * z, 0.5 * w * self.k_n * z * z

    def _shear_ratio_that_holds(self, f_max, k_h, l0) -> str:
        """The advice of a law that snaps in shear: the largest shear_ratio that would not
        (bisected; the onset energy grows as its square)."""
        from dataclasses import replace

        B = np.linspace(0.0, 1.0, 201)
        tough = self.toughness(B) * node_area(l0)
        holds = lambda ratio: np.max(replace(self, shear_ratio=ratio).onset(B, f_max, k_h) / tough) < 1.0  # noqa: E731
        lo, hi = 0.0, self.shear_ratio
        if not holds(hi * 1e-6):
            return "a smaller shear_ratio (f_II / f_max)"
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if holds(mid) else (lo, mid)
        return f"a shear_ratio (f_II / f_max) below {lo:.3g}"

    def record(self) -> dict:
        return {"adhesion": "cohesive", **asdict(self), "gamma_shear": self.gamma_shear}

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
        return {"k_n": self.k_n, "gamma_i": self.gamma, "gamma_ii": self.gamma if self.gamma_ii is None else self.gamma_ii,
                "eta": self.eta, "lam": 0.0 if self.lam is None else self.lam,
                "area": params.l0 ** 2 * math.sqrt(3.0) / 2.0, "inv_shear2": 1.0 / self.shear_ratio ** 2}

    def node_update(self, real, implicit: bool):
        _implicit_only(implicit)
        return node_update(real, self._rule_code)

    def lane_update(self, real, lanes: int, implicit: bool):
        _implicit_only(implicit)
        return lane_update(real, lanes, self._rule_code)


def _implicit_only(implicit: bool) -> None:
    if not implicit:
        raise ValueError("the cohesive law's springs are taken implicitly: use scheme='semi-implicit'")


@ti.func
def toughness(B, c: ti.template(), rule: ti.template()):
    """Gamma(B) for a mixity B (a number, or a vector of lanes): BK (rule 0), Hutchinson-Suo
    (rule 1), BK with eta = 2 (rule 2); ``c`` the law's constants (0-D fields by name)."""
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


@functools.cache
def node_update(real, rule: int):
    """``attached(film, state, j, i, f, h) -> free`` (always 0: the node moves under the
    law): an attached node moves with its secant springs (1 - d) k_h, (1 - d) k_n taken
    implicitly, above the wall; then its damage follows the bilinear law from the new
    state, never decreasing, and the energy it releases (phi dd) is added to
    ``dissipated``; at d = 1 it detaches (counted atomically).  ``film.k_h`` holds the
    secant spring (1 - d) k_h0, so that the film kernels' forces and energies see it;
    ``state`` holds NODE_FIELDS and the law's ``constants``."""

    @ti.func
    def attached(film: ti.template(), state: ti.template(), j, i, f, h):
        un = film.u[j, i]
        one = ti.cast(1, real)
        zero = ti.cast(0, real)
        half = ti.cast(0.5, real)
        d = state.damage[j, i]
        kh, kn = state.k_h0[j, i], state.constants.k_n[None]
        w = one - d
        un.x = (un.x + h * f.x) / (one + h * w * kh)
        un.y = (un.y + h * f.y) / (one + h * w * kh)
        un.z = ti.max((un.z + h * f.z) / (one + h * w * kn), zero)
        s2 = un.x * un.x + un.y * un.y
        phi_s = half * kh * s2
        phi = phi_s + half * kn * un.z * un.z
        # the quadratic traction criterion, q = (T_n / f_max)^2 + (T_s / f_II)^2 = phi / phi_0:
        # past the onset where q > 1 (no square root or B needed to know)
        fm = film.f_max[j, i]
        q = (kn * kn * un.z * un.z + kh * kh * s2 * state.constants.inv_shear2[None]) / (fm * fm)
        if q > one:
            B = phi_s / phi
            e = ti.sqrt(phi)
            e0 = ti.sqrt(phi / q)
            ef = state.scale[j, i] * toughness(B, state.constants, rule) * state.constants.area[None] / e0
            dn = ti.min(ef * (e - e0) / (e * (ef - e0)), one)
            if dn > d:
                state.dissipated[j, i] += phi * (dn - d)
                d = dn
        if d >= one:
            film.status[j, i] = ti.cast(DETACHED, ti.i8)
            film.k_h[j, i] = zero
            state.damage[j, i] = one
            ti.atomic_add(film.detached[None], 1)
        else:
            state.damage[j, i] = d
            film.k_h[j, i] = (one - d) * kh
        film.u[j, i] = un
        return 0

    return attached


@functools.cache
def lane_update(real, lanes: int, rule: int):
    """``update(lane, film, state, j, b, f, h, track) -> change``: :func:`node_update`
    lane by lane, in its order of operations (the secant springs implicitly, then the damage
    from the new state, never decreasing; detached at d = 1), clamped and detached lanes
    included; ``state`` the lanes of NODE_FIELDS and the law's ``constants``.  Returns the largest change of a
    displacement component per lane (HUGE where a node detached), zeros without ``track``."""
    A = lane_algebra(real, lanes)
    L, vl, ml, comp = A.L, A.vl, A.ml, A.comp

    @ti.func
    def update(lane: ti.template(), film: ti.template(), state: ti.template(), j, b, f, h, track: ti.template()):
        s = lane.status[j, b]
        uc = lane.u[j, b]
        zero, one, half, two = ti.cast(0, real), ti.cast(1, real), ti.cast(0.5, real), ti.cast(2, real)
        attached = s == ATTACHED
        clamped = s == CLAMPED
        d = state.damage[j, b]
        kh = state.k_h0[j, b]
        kn = state.constants.k_n[None]
        w = one - d
        x, y, z = comp(uc, 0), comp(uc, 1), comp(uc, 2)
        fx, fy, fz = comp(f, 0), comp(f, 1), comp(f, 2)
        xn = ti.select(clamped, x, ti.select(attached, (x + h * fx) / (one + h * w * kh), x + h * fx))
        yn = ti.select(clamped, y, ti.select(attached, (y + h * fy) / (one + h * w * kh), y + h * fy))
        zn = ti.select(clamped, z, ti.select(attached, ti.max((z + h * fz) / (one + h * w * kn), zero),
                                             ti.max(z + h * fz, zero)))
        s2 = xn * xn + yn * yn
        phi_s = half * kh * s2
        phi = phi_s + half * kn * zn * zn
        # the quadratic traction criterion q = phi / phi_0 (node_update): a cell none of whose
        # lanes is past its onset changes no damage, and skips the rest
        fm = lane.f_max[j, b]
        q = (kn * kn * zn * zn + kh * kh * s2 * state.constants.inv_shear2[None]) / (fm * fm)
        grows = attached & (q > one)
        gone = clamped & attached  # no lane: only a lane whose damage grows to 1 below is gone
        if ti.select(grows, 1, 0).sum() > 0:
            phi_l = ti.select(grows, phi, one)
            q_l = ti.select(grows, q, two)
            B = phi_s / phi_l
            e = ti.sqrt(phi_l)
            e0 = ti.sqrt(phi_l / q_l)
            ef = state.scale[j, b] * toughness(B, state.constants, rule) * state.constants.area[None] / e0
            dn = ti.min(ef * (e - e0) / (e * (ef - e0)), one)
            up = grows & (dn > d)
            state.dissipated[j, b] += ti.select(up, phi * (dn - d), zero)
            d = ti.select(up, dn, d)
            gone = attached & (d >= one)
            newly = ti.select(gone, 1, 0).sum()
            if newly > 0:
                lane.status[j, b] = ti.select(gone, DETACHED, s)
                ti.atomic_add(film.detached[None], newly)
            lane.k_h[j, b] = ti.select(gone, zero, ti.select(attached, (one - d) * kh, lane.k_h[j, b]))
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
