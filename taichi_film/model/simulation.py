"""The Simulation: Taichi fields of one film on its substrate, and its public methods.

What is fixed (geometry, anchors, reference bonds) lives beside what evolves
(displacements, status, per-node k_h and f_max); the integrator is the overdamped
step of :mod:`taichi_film.integrators`.  Positions are stored as displacements ``u``
from the substrate anchors, so that f32 keeps strains of 1e-4 accurate and no
periodic wrap-around enters the bond vectors.
"""
from __future__ import annotations

import math
import time
import weakref
from typing import Callable

import numpy as np

from . import backend

from . import fields
from .film import ALL_TERMS, BEND, POISSON, TERM_NAMES, kernels
from .integrators import SCHEMES, SERIAL_NODES, check_time_step, step_kernels
from .lanes import BANDS, LANE_WIDTHS, lane_kernels, lane_width, tiling
from .lattice import ATTACHED, CLAMPED, DETACHED, PeriodicBox, Stripe, bond_directions, box_size, reference_positions
from .params import Params

_RULE_INDEX = {"bk": 0, "hs": 1}


def _rule_code(law) -> int:
    """The compiled variant of the law's toughness: 0 BK, 1 Hutchinson-Suo, 2 BK with eta = 2
    (B * B instead of pow: a call per lane that took most of the cohesive lane step's time)."""
    return 2 if law.rule == "bk" and law.eta == 2.0 else _RULE_INDEX[law.rule]

__all__ = ["Simulation", "SimulationDiverged"]


def check_state_arrays(arrays: dict, nx: int, ny: int, precision: str, cohesive: bool = False) -> None:
    """Refuse state arrays (:meth:`Simulation.state_arrays`) that no run of an nx x ny
    lattice in ``precision`` could have written: a ValueError naming the array and what
    is wrong (shape, type, a non-finite value, a status that is none of DETACHED,
    ATTACHED, CLAMPED, an attached node off z = 0, a detached one below the wall)."""
    np_real = np.float32 if precision == "f32" else np.float64
    expected = {"u": (ny, nx, 3), "status": (ny, nx), "k_h": (ny, nx), "f_max": (ny, nx), "clock": (2,)}
    for name, shape in expected.items():
        a = arrays.get(name)
        if a is None or np.shape(a) != shape:
            got = None if a is None else np.shape(a)
            raise ValueError(f"state {name} of shape {got} does not fit a {nx} x {ny} lattice")
        if name in ("u", "k_h", "f_max") and a.dtype != np_real:
            raise ValueError(f"state {name} is {a.dtype}, this simulation is {precision}")
    u, status, clock = arrays["u"], arrays["status"], arrays["clock"]
    if not np.issubdtype(status.dtype, np.integer) or not np.isin(status, (DETACHED, ATTACHED, CLAMPED)).all():
        raise ValueError(f"state status holds values other than {DETACHED}, {ATTACHED}, {CLAMPED} "
                         "(detached, attached, clamped)")
    for name, a in (("u", u), ("k_h", arrays["k_h"]), ("clock", clock)):
        if not np.isfinite(a).all():
            raise ValueError(f"state {name} holds {np.count_nonzero(~np.isfinite(a))} non-finite values")
    if (arrays["k_h"] < 0).any() or np.isnan(arrays["f_max"]).any() or (arrays["f_max"] < 0).any():
        raise ValueError("state k_h or f_max holds negative or NaN values")
    if cohesive:
        for name in ("damage", "k_h0", "dissipated"):
            a = arrays.get(name)
            if a is None or np.shape(a) != (ny, nx) or a.dtype != np_real or not np.isfinite(a).all():
                raise ValueError(f"state {name} is missing, of another shape or type, or not finite: a run of the "
                                 "cohesive law keeps it")
        if ((arrays["damage"] < 0) | (arrays["damage"] > 1)).any():
            raise ValueError("state damage holds values outside [0, 1]")
        scale = arrays.get("gamma_scale")
        if scale is not None and (np.shape(scale) != (ny, nx) or scale.dtype != np_real
                                  or not np.isfinite(scale).all() or (scale <= 0).any()):
            raise ValueError("state gamma_scale (each node's Gamma over the law's) must be finite and > 0, "
                             f"{nx} x {ny} in {precision}")
        if (u[..., 2][status == ATTACHED] < 0).any():
            raise ValueError("state u puts attached nodes below the substrate (z < 0)")
    elif (u[..., 2][status == ATTACHED] != 0).any():
        raise ValueError("state u lifts attached nodes off the substrate (their z must be 0)")
    if (u[..., 2][status == DETACHED] < 0).any():
        raise ValueError("state u puts detached nodes below the substrate (z < 0)")
    if clock[0] < 0 or clock[0] != int(clock[0]):
        raise ValueError(f"state clock has {clock[0]!r} steps: a whole number >= 0")


def _checked_arguments(params, geometry, precision, scheme, box_strain, check_every, layout, rest_delta):
    """Refuse what Simulation cannot run, naming the argument; (box strain, initial status)."""
    if not isinstance(params, Params):
        raise TypeError(f"params must be a taichi_film.Params, not {type(params).__name__}")
    if not isinstance(geometry, (PeriodicBox, Stripe)):
        raise TypeError(f"geometry must be a PeriodicBox or a Stripe, not {type(geometry).__name__}")
    if scheme not in SCHEMES:
        raise ValueError(f"scheme={scheme!r} is not known; allowed: {', '.join(SCHEMES)}")
    if precision is not None:
        backend.check_precision(precision)
    if isinstance(check_every, bool) or not isinstance(check_every, int) or check_every < 1:
        raise ValueError(f"check_every={check_every!r} is out of range: a positive integer")
    status = geometry.initial_status()
    strain = np.zeros((2, 2)) if box_strain is None else np.asarray(box_strain, dtype=float)
    if strain.shape != (2, 2) or not np.all(np.isfinite(strain)):
        raise ValueError(f"box_strain={box_strain!r} must be a finite 2x2 matrix")
    if np.any(strain) and np.any(status == ATTACHED):
        raise ValueError("box_strain is only allowed for geometries with no attached nodes "
                         "(the anchors would not follow the strained box)")
    if layout not in LAYOUTS:
        raise ValueError(f"layout={layout!r} is not known; allowed: {', '.join(LAYOUTS)}")
    if rest_delta is not None and (isinstance(rest_delta, bool) or not isinstance(rest_delta, (int, float))
                                   or not math.isfinite(rest_delta) or rest_delta < 0):
        raise ValueError(f"rest_delta={rest_delta!r} is out of range: None or a finite number >= 0 (l0)")
    return strain, status


class SimulationDiverged(RuntimeError):
    """A step produced a non-finite or runaway displacement."""


def _terms_mask(terms) -> int:
    if terms is None:
        return ALL_TERMS
    if isinstance(terms, str):
        terms = (terms,)
    mask = 0
    for name in terms:
        if name not in TERM_NAMES:
            raise ValueError(f"terms={name!r} is not a term of the energy; allowed: {', '.join(TERM_NAMES)}")
        mask |= TERM_NAMES[name]
    return mask


#: Values of Simulation's ``layout``.
LAYOUTS = ("auto", "lanes", "tiles", "nodes")

#: Node-steps per launch of the lane step at most (~0.3 s on 2 cores), so that Ctrl-C
#: is heard between launches on a large lattice.
LAUNCH_NODE_STEPS = 1 << 25

#: The rest tolerance of the delamination runs (scenes, the regime map; l0 per step, see
#: Simulation's rest_delta): measured by ``python benchmarks/active_tiles.py compare``
#: (docs/speed.md, "Skipping the film at rest").
REST_DELTA = 3e-7


def _choose_lanes(layout: str, nx: int, ny: int, precision: str, arch: str) -> int | None:
    """The lane count of the step, or None for the per-node step.  ``"auto"`` keeps lattices
    of up to SERIAL_NODES nodes on the per-node serial kernel: there a launch costs more
    than the arithmetic, and the lane kernels' compile (3-20 s) more than the run."""
    if layout == "nodes" or (layout == "auto" and nx * ny <= SERIAL_NODES):
        return None
    lanes = lane_width(nx, precision) if arch == "cpu" else None
    if layout in ("lanes", "tiles") and lanes is None:
        why = (f"the {arch} backend steps node by node (lanes are for the CPU)" if arch != "cpu" else
               f"no lane count of {LANE_WIDTHS[precision]} divides nx={nx}")
        raise ValueError(f"layout={layout!r} is not possible here: {why}; use layout='auto' or 'nodes'")
    return lanes


def _node_mask(mask, nodes: int, name: str = "mask") -> np.ndarray:
    """``mask`` as a boolean array (nodes,): booleans, or integers 0 and 1 only."""
    a = np.asarray(mask)
    if a.shape != (nodes,):
        raise ValueError(f"{name} of shape {a.shape} does not fit: expected ({nodes},)")
    if a.dtype == bool:
        return a
    if np.issubdtype(a.dtype, np.integer) and np.all((a == 0) | (a == 1)):
        return a.astype(bool)
    raise ValueError(f"{name} must be boolean (or integers 0 and 1), not {a.dtype} values such as {a.ravel()[0]!r}")


def _per_node(value, nodes: int, name: str) -> np.ndarray:
    """A scalar or an array (nodes,) of real numbers, as float64 (nodes,)."""
    a = np.asarray(value)
    if a.dtype == bool or not (np.issubdtype(a.dtype, np.integer) or np.issubdtype(a.dtype, np.floating)):
        raise ValueError(f"{name} must be a real number or an array of them, not {a.dtype}")
    if a.shape not in ((), (nodes,)):
        raise ValueError(f"{name} of shape {a.shape} does not fit: a scalar or shape ({nodes},)")
    return np.broadcast_to(a.astype(np.float64), (nodes,))


def _first_bad(value, values: np.ndarray, bad: np.ndarray) -> str:
    """The offending value as the user gave it: the scalar, or an array's first bad node."""
    if np.ndim(value) == 0:
        return repr(value)
    i = int(np.flatnonzero(bad)[0])
    return f"{float(values[i])!r} at node {i} ({int(np.count_nonzero(bad))} such nodes)"


class Simulation:
    """A film on a rigid substrate (paper Sec. I), evolved by overdamped dynamics (eq. 4).

    Parameters
    ----------
    params : Params
        Film, substrate and time step.
    geometry : PeriodicBox or Stripe
        The lattice and which nodes start attached, detached or clamped.
    precision : "f32" or "f64", optional
        Float type of the fields; defaults to the one given to :func:`taichi_film.init`.
    scheme : "semi-implicit" (default) or "explicit"
        How the substrate spring enters the step: implicitly (stable at the paper's
        dtau = 0.3 for any k_h) or explicitly (the paper's literal first-order step).
    box_strain : 2x2 array, optional
        A homogeneous strain E of the periodic box applied to the film: the reference
        bond vectors become ``(1 + E) l0^s e_k``.  Only for geometries without
        substrate springs (elastic-constant measurements).
    check_every : int
        Steps between checks for non-finite or runaway displacements (default 100).
    layout : "auto" (default), "lanes", "tiles" or "nodes"
        How the step walks the lattice: ``"lanes"`` packs L nodes of a row into one
        SIMD vector (:mod:`taichi_film.lanes`; the CPU only, nx a multiple of a lane
        count of :data:`taichi_film.lanes.LANE_WIDTHS`), strided across the row (nodes
        i, i + W, ...); ``"tiles"`` packs L consecutive nodes, so that skipping the film
        at rest skips tiles of L nodes of a row, not whole rows (about 10 % slower where
        everything moves); ``"nodes"`` steps node by node; ``"auto"`` takes lanes where
        they apply, for lattices of more than ``SERIAL_NODES`` nodes, and tiles where
        ``rest_delta`` is given.  Same physics either way (forces equal to rounding); the
        choice is :attr:`lanes` (None: by node) and :attr:`tiled`.
    rest_delta : float or None
        Skip the film at rest (lane layouts only; :attr:`skipping` says whether it is in
        effect).  A tile of a row (the whole row in the ``"lanes"`` layout) is updated
        in a step only if a tile within two rows and one tile of it moved in the step
        before (a displacement component changed by more than ``rest_delta`` l0, or a
        node detached).  ``0`` skips only tiles that would not change at all: bitwise
        the step that updates every tile (in the ``"lanes"`` layout bitwise the
        full-lattice step; in ``"tiles"`` the compiled full-lattice step differs from the
        tracking one by an ulp at some nodes).  ``None`` (default): every row, every step.
        :meth:`active_fraction` says how much of the lattice was updated.

    Use it as a context manager, or call :meth:`close`, to free its fields at once.
    """

    #: A displacement larger than this many box sizes counts as a runaway.
    RUNAWAY = 10.0

    def __init__(self, params: Params, geometry: PeriodicBox | Stripe, *, precision: str | None = None,
                 scheme: str = "semi-implicit", box_strain=None, check_every: int = 100,
                 layout: str = "auto", rest_delta: float | None = None, cohesive=None):
        strain, status = _checked_arguments(params, geometry, precision, scheme, box_strain, check_every, layout,
                                            rest_delta)
        check_time_step(params, scheme)
        if cohesive is not None:
            from .cohesive import CohesiveLaw

            if not isinstance(cohesive, CohesiveLaw):
                raise TypeError(f"cohesive must be a taichi_film.model.cohesive.CohesiveLaw, not "
                                f"{type(cohesive).__name__}")
            if scheme != "semi-implicit":
                raise ValueError("the cohesive law's springs are taken implicitly: use scheme='semi-implicit'")
            if math.isfinite(params.f_max):
                cohesive.check(params.f_max, params.k_h, params.l0)
        #: the cohesive law (taichi_film.model.cohesive.CohesiveLaw), or None: the paper's threshold
        self.cohesive = cohesive

        cfg = backend.ensure_initialized()
        self.params = params
        self.geometry = geometry
        self.scheme = scheme
        self.precision = precision or cfg.precision
        self.check_every = check_every
        self.box_strain = strain
        self._generation = backend.generation
        self._real = backend.real_type(self.precision)
        self._np_real = np.float32 if self.precision == "f32" else np.float64
        self._k = kernels(self._real)
        self._s = step_kernels(self._real)
        # one serial launch per batch only pays where a launch costs more than the work: the CPU
        self._on_cpu = cfg.arch == "cpu"
        # terms whose constant is zero are left out of the step at compile time
        self._step_terms = ALL_TERMS & ~(POISSON if params.k_nu == 0 else 0) & ~(BEND if params.k_b == 0 else 0)

        ny, nx = geometry.ny, geometry.nx
        self.nx, self.ny = nx, ny
        self.lanes = _choose_lanes(layout, nx, ny, self.precision, cfg.arch)
        #: whether the lanes are consecutive nodes (layout "tiles", or "auto" where rows at
        #: rest are skipped: then tiles of a row at rest are skipped too) rather than strided
        self.tiled = self.lanes is not None and (layout == "tiles" or (layout == "auto" and rest_delta is not None))
        self._l = lane_kernels(self._real, self.lanes, self.tiled) if self.lanes else None
        self._lanes_warm = False
        self.rest_delta = None if rest_delta is None else float(rest_delta)
        #: whether the film at rest is skipped (rest_delta given and a lane layout in use)
        self.skipping = self.rest_delta is not None and self.lanes is not None
        self._rest_known = False  # the lane fields' row flags describe this state
        self._edges_for = None  # the band count the lane fields' edges were set for
        self._launches = 0
        self._row_updates = self._row_steps = 0
        self._fill_fields(status, strain)

    def _fill_fields(self, status: np.ndarray, strain: np.ndarray) -> None:
        """Take a set of Taichi fields and put the flat film on its anchors into them."""
        params, nx, ny = self.params, self.nx, self.ny
        spacing = params.substrate_spacing
        self._fields = fields.acquire(ny, nx, self.precision)
        self._release = weakref.finalize(self, fields.release, self._fields)
        f = self._fields
        self._u, self._grad, self._ref, self._status = f.u, f.grad, f.ref, f.status
        self._k_h, self._f_max, self._anchor, self._detached = f.k_h, f.f_max, f.anchor, f.detached
        self._scratch, self._vec_scratch = f.scratch, f.vec_scratch

        self._place_substrate(spacing, strain)
        self._u.fill(0)
        self._status.from_numpy(status.reshape(ny, nx))
        k_h = np.where(status == ATTACHED, params.k_h, 0.0)
        self._k_h.from_numpy(k_h.reshape(ny, nx).astype(self._np_real))
        if self.cohesive is not None:
            c = self.cohesive
            self._c = cf = f.cohesion()
            cf.damage.fill(0)
            cf.dissipated.fill(0)
            cf.scale.fill(1)
            cf.k_h0.from_numpy(k_h.reshape(ny, nx).astype(self._np_real))
            law = np.array([c.k_n, c.gamma, c.gamma if c.gamma_ii is None else c.gamma_ii, c.eta,
                            0.0 if c.lam is None else c.lam, c.shear_ratio, params.l0 ** 2 * math.sqrt(3.0) / 2.0,
                            1.0 / c.shear_ratio ** 2])
            cf.law.from_numpy(law.astype(self._np_real))
        self.set_f_max(params.f_max)
        self._detached[None] = 0
        #: the work the substrate's changes of eps did on the film (set_eps): H - load_work never rises
        self.load_work = 0.0
        self._steps = 0
        self._tau0 = 0.0
        self._last_good_step = 0
        self._movable = int(np.count_nonzero(status != CLAMPED))

    def _place_substrate(self, spacing: float, strain: np.ndarray) -> None:
        """The substrate of lattice constant ``spacing`` under the box strain: the box, the
        anchors and the reference bond vectors (the step reads only the last)."""
        nx, ny = self.nx, self.ny
        self.box = tuple(np.array(box_size(nx, ny, spacing)) * (1 + np.diag(strain)))
        self._anchors = reference_positions(nx, ny, spacing)
        ref = np.zeros((6, 3))
        ref[:, :2] = spacing * bond_directions() @ (np.eye(2) + strain).T
        self._ref.from_numpy(ref.astype(self._np_real))
        self._anchor.from_numpy(self._anchors.reshape(ny, nx, 2).astype(self._np_real))

    def set_eps(self, eps: float, count_work: bool = True) -> float:
        """Change the mismatch strain: the substrate's lattice constant becomes l0 (1 - eps)
        and the periodic box with it.  The displacements from the anchors are kept, so the
        film is carried with its substrate and does not jump; the energy jumps by the work
        of the load, which is returned and added to :attr:`load_work` (unless not
        ``count_work``: a restored state).  A periodic box without a box strain only."""
        self._alive()
        if not isinstance(self.geometry, PeriodicBox) or np.any(self.box_strain):
            raise ValueError("set_eps needs a periodic box without a box strain")
        params = self.params.replace(eps=float(eps))  # Params checks the range
        if params.eps == self.params.eps:
            return 0.0
        before = self.energy() if count_work else 0.0
        self.params = params
        self._place_substrate(params.substrate_spacing, self.box_strain)
        self._rest_known = False  # every row feels the new substrate
        if not count_work:
            return 0.0
        work = self.energy() - before
        self.load_work += work
        return work

    # ----------------------------------------------------------------- lifecycle
    def close(self) -> None:
        """Free the fields now (they are freed with the process otherwise)."""
        self._release()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def _alive(self) -> None:
        if not self._release.alive:
            raise RuntimeError("this Simulation was closed")
        if self._generation != backend.generation:
            raise RuntimeError("taichi_film.init was called again with other settings; "
                               "this Simulation's fields are gone, build a new one")

    # ----------------------------------------------------------------- time
    @property
    def steps(self) -> int:
        """Steps taken since construction or the last :meth:`reset_time`."""
        return self._steps

    @property
    def tau(self) -> float:
        """The non-dimensional time tau = lambda k_s t."""
        return self._tau0 + self._steps * self.params.dtau

    def reset_time(self) -> None:
        """Set tau (and the step count) to zero, as the protocol does between stages."""
        self._steps = 0
        self._tau0 = 0.0
        self._last_good_step = 0

    def step(self, n: int = 1) -> int:
        """Advance ``n`` overdamped steps; return how many nodes detached in them.

        Raises :class:`SimulationDiverged` naming the step and tau if a displacement
        becomes non-finite or runs away (checked every ``check_every`` steps).
        """
        self._alive()
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 0:
            raise ValueError(f"n={n!r} is out of range: a non-negative integer")
        k, s, p = self._k, self._s, self.params
        h = p.dtau / p.k_s
        implicit = self.scheme == "semi-implicit"
        self._detached[None] = 0
        if self.lanes:
            return self._step_lanes(n, h, implicit)
        if self.cohesive is not None:
            return self._step_cohesive(n, h)
        done = 0
        while done < n:
            chunk = self._chunk(n - done)
            if self.nodes <= SERIAL_NODES and self._on_cpu:
                s.overdamped_steps_serial(chunk, self._u, self._ref, self._grad, self._status, self._k_h,
                                          self._f_max, self._detached, p.k_s, p.k_b, p.k_nu, p.l0,
                                          h, implicit, self._step_terms)
            else:
                for _ in range(chunk):
                    k.bond_gradients(self._u, self._ref, self._grad, p.k_s, p.k_b, p.k_nu, p.l0,
                                     self._step_terms)
                    s.overdamped_update(self._u, self._grad, self._status, self._k_h, self._f_max,
                                        self._detached, h, implicit)
            done += chunk
            self._advance(chunk, done == n, self._u)
        return int(self._detached[None])

    def _step_cohesive(self, n: int, h: float) -> int:
        """:meth:`step` under the cohesive law (integrators.update_cohesive_node)."""
        k, s, p, f, c = self._k, self._s, self.params, self._fields, self._c
        rule = _rule_code(self.cohesive)
        done = 0
        while done < n:
            chunk = self._chunk(n - done)
            if self.nodes <= SERIAL_NODES and self._on_cpu:
                s.cohesive_steps_serial(chunk, f.u, f.ref, f.grad, f.status, f.k_h, f.f_max, f.detached, c.damage,
                                        c.k_h0, c.dissipated, c.scale, c.law, p.k_s, p.k_b, p.k_nu, p.l0, h, rule,
                                        self._step_terms)
            else:
                for _ in range(chunk):
                    k.bond_gradients(f.u, f.ref, f.grad, p.k_s, p.k_b, p.k_nu, p.l0, self._step_terms)
                    s.cohesive_update(f.u, f.grad, f.status, f.k_h, f.f_max, f.detached, c.damage, c.k_h0,
                                      c.dissipated, c.scale, c.law, h, rule)
            done += chunk
            self._advance(chunk, done == n, f.u)
        return int(self._detached[None])

    # ----------------------------------------------------------------- the cohesive law's state
    def damage(self) -> np.ndarray:
        """The cohesive law's damage d per node, shape (nodes,): 0 intact, 1 detached (all
        zeros but the detached under the threshold law)."""
        self._alive()
        if self.cohesive is None:
            return self.detached().astype(np.float64)
        return self._c.damage.to_numpy().reshape(-1).astype(np.float64)

    def dissipated(self) -> float:
        """The energy the cohesive interface has released since the start (phi dd summed over
        every node's history, float64, fixed order); 0 under the threshold law."""
        self._alive()
        if self.cohesive is None:
            return 0.0
        return float(np.sum(self._c.dissipated.to_numpy().astype(np.float64)))

    def gamma(self) -> np.ndarray:
        """Each node's Gamma_I under the cohesive law, shape (nodes,) (Gamma_II and the mixed
        modes scale with it); ValueError under the threshold law, which has no Gamma."""
        self._alive()
        if self.cohesive is None:
            raise ValueError("gamma: the threshold law has no Gamma; give cohesive=CohesiveLaw(...)")
        return self.cohesive.gamma * self._c.scale.to_numpy().reshape(-1).astype(np.float64)

    def set_gamma(self, value) -> None:
        """Set each node's Gamma_I (a scalar or an array (nodes,), finite and > 0): the work
        of separation per area in pure opening, the other modes in the law's proportion.  A
        node whose Gamma would snap at its f_max and k_h is refused, naming the smallest
        Gamma that does not (CohesiveLaw.check)."""
        self._alive()
        if self.cohesive is None:
            raise ValueError("set_gamma: the threshold law has no Gamma; give cohesive=CohesiveLaw(...)")
        values = _per_node(value, self.nodes, "gamma")
        bad = ~np.isfinite(values) | (values <= 0)
        if bad.any():
            raise ValueError(f"gamma={_first_bad(value, values, bad)} is out of range: finite and > 0")
        scale = values / self.cohesive.gamma
        self._check_snap(scale, self.f_max(), self._c.k_h0.to_numpy().reshape(-1).astype(np.float64))
        self._c.scale.from_numpy(scale.reshape(self.ny, self.nx).astype(self._np_real))

    def _check_snap(self, scale: np.ndarray, f_max: np.ndarray, k_h: np.ndarray) -> None:
        """Refuse per-node toughness, f_max and k_h with which an attached node's law would snap."""
        live = self.attached() & np.isfinite(f_max) & (f_max > 0)
        if not live.any():
            return
        need = self.cohesive.snap_ratio(f_max[live], k_h[live], self.params.l0) / scale[live]
        worst = int(np.argmax(need))
        if need[worst] >= 1.0:
            node = int(np.flatnonzero(live)[worst])
            raise ValueError(f"gamma={self.cohesive.gamma * scale[node]:.4g} at node {node} is out of range: with "
                             f"its f_max = {f_max[node]:.4g} and k_h = {k_h[node]:.4g} the law would snap; use gamma "
                             f">= {self.cohesive.gamma * scale[node] * need[worst] * 1.0001:.4g} there, or a smaller "
                             "f_max")

    def _cohesive_opening(self) -> tuple[np.ndarray, np.ndarray]:
        """(the normal spring's force, its stored energy) per node: -(1 - d) k_n z and
        (1 - d) k_n z^2 / 2 on attached nodes, 0 elsewhere."""
        z = np.maximum(self.displacements()[:, 2], 0.0)
        w = np.where(self.attached(), 1.0 - self.damage(), 0.0)
        k_n = self.cohesive.k_n
        return -w * k_n * z, 0.5 * w * k_n * z * z

    def _chunk(self, left: int) -> int:
        """Steps until the next finiteness check, at most ``left``."""
        return min(left, self.check_every - (self._steps - self._last_good_step))

    def _advance(self, chunk: int, last: bool, u_field) -> None:
        self._steps += chunk
        if self._steps - self._last_good_step >= self.check_every or last:
            self._check_finite(u_field)

    def _step_lanes(self, n: int, h: float, implicit: bool) -> int:
        """:meth:`step` on the lane-packed fields: pack, step, unpack (also when it diverges)."""
        lk, p, f = self._l, self.params, self._fields
        lf = f.lanes(self.lanes)
        lk.pack(f.u, f.status, f.k_h, f.f_max, lf.u, lf.status, lf.k_h, lf.f_max)
        if self.cohesive is not None:
            c, lc = self._c, lf.cohesion()
            lk.pack_cohesive(c.damage, c.k_h0, c.dissipated, c.scale, lc.damage, lc.k_h0, lc.dissipated, lc.scale)
            law, rule = (lc.damage, lc.k_h0, lc.dissipated, lc.scale, c.law), _rule_code(self.cohesive)
        else:  # not read: the threshold's step
            law, rule = (lf.k_h, lf.k_h, lf.k_h, lf.k_h, f.fire), 0
        threads = backend.config().threads or backend.available_cores()
        most = max(1, LAUNCH_NODE_STEPS // self.nodes)
        tiles, tile_cells = tiling(lf.width, self.tiled)
        if self.skipping and not self._rest_known:  # a new state: every tile counts as moving
            lf.changed.fill((1 << tiles) - 1)
            self._rest_known = True
            self._edges_for = None
        lf.touched.fill(1)  # what came in from the per-node fields is checked by the first launch
        delta = 0.0 if self.rest_delta is None else self.rest_delta
        limit = self.RUNAWAY * max(self.box)
        done = 0
        try:
            while done < n:
                chunk = min(self._chunk(n - done), most)
                bands = min(BANDS.bands(self.ny, threads), lf.bands)  # lf holds gradient rows for lf.bands
                if bands != self._edges_for or self._launches % self.REBALANCE_LAUNCHES == 0:
                    lf.edges.from_numpy(self._band_edges(bands, lf))
                    self._edges_for = bands
                self._launches += 1
                lf.barrier[None] = 0
                lf.work[None] = 0
                wall, cpu = time.perf_counter(), time.process_time()
                lk.steps(lf.u, f.ref, lf.grad, lf.status, lf.k_h, lf.f_max, f.detached, lf.barrier,
                         lf.changed, lf.edges, lf.work, lf.moved, lf.touched, lf.bad, limit,
                         p.k_s, p.k_b, p.k_nu, p.l0, h, delta, chunk, bands, tiles, tile_cells, 0,
                         self._step_terms, implicit, self.skipping, *law, self.cohesive is not None, rule)
                self._row_updates += int(lf.work[None])
                self._row_steps += chunk * self.ny * lf.width  # cells
                if self._lanes_warm:  # a first launch may have compiled the kernel, on one core
                    BANDS.record(bands, time.perf_counter() - wall, time.process_time() - cpu)
                self._lanes_warm = True
                done += chunk
                self._advance(chunk, done == n, lf.u)
        finally:
            lk.unpack(lf.u, lf.status, lf.k_h, f.u, f.status, f.k_h)
            if self.cohesive is not None:
                lk.unpack_cohesive(lc.damage, lc.dissipated, self._c.damage, self._c.dissipated)
        return int(self._detached[None])

    #: In balancing the bands, a row at rest costs this fraction of a moving row (its flags' test).
    REST_ROW_COST = 0.02
    #: The bands are rebalanced every this many launches (and when their number changes):
    #: reading the flags and writing the edges cost ~0.26 ms, as much as a launch of 100 steps
    #: wholly at rest; where the edges lie changes no result (bitwise the same in any bands).
    REBALANCE_LAUNCHES = 10

    def _band_edges(self, bands: int, lf) -> np.ndarray:
        """The first row of each band and ny: equal shares of the rows that will move
        (a row within two of a changed row), each band at least 4 rows."""
        ny = self.ny
        edges = np.zeros(lf.bands + 1, dtype=np.int32)
        edges[bands:] = ny
        if bands == 1:
            return edges
        if self.skipping:
            changed = lf.changed.to_numpy()[0].astype(bool)
            moving = np.zeros(ny, dtype=bool)
            for d in range(-2, 3):
                moving |= np.roll(changed, d)
            cost = np.where(moving, 1.0, self.REST_ROW_COST)
        else:
            cost = np.ones(ny)
        total = np.concatenate([[0.0], np.cumsum(cost)])
        for t in range(1, bands):
            j = int(np.searchsorted(total, t * total[-1] / bands))
            edges[t] = min(max(j, edges[t - 1] + 4), ny - 4 * (bands - t))
        return edges

    def active_fraction(self) -> float:
        """The share of the lattice (its cells: rows, or tiles of rows) updated per step
        since the last call (1 without skipping; 1 before any step), and a fresh count
        from now."""
        fraction = self._row_updates / self._row_steps if self._row_steps else 1.0
        self._row_updates = self._row_steps = 0
        return fraction

    def relax(self, ftol: float = 1e-6, max_steps: int = 500_000, dt: float = 0.1, dt_max: float = 0.5,
              check_every: int = 1000) -> tuple[int, float]:
        """Minimise the energy at fixed attachment with FIRE (Bitzek et al. 2006) until
        the largest force on a free degree of freedom is below ``ftol``.

        Nothing detaches and tau does not advance (FIRE's time is fictitious).
        Constraints as in the dynamics: clamped nodes fixed, attached nodes at z = 0,
        the wall z >= 0.  Returns (iterations, largest remaining force); FIRE runs on
        one thread, with its sums in a fixed order, so it is deterministic.
        """
        self._alive()
        if self.cohesive is not None:
            raise ValueError("relax: FIRE holds attached nodes at z = 0, the threshold law's constraint; under the "
                             "cohesive law relax with step() (the overdamped dynamics)")
        for name, value in (("ftol", ftol), ("dt", dt), ("dt_max", dt_max)):
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ValueError(f"{name}={value!r} is out of range: a positive number")
        if isinstance(max_steps, bool) or not isinstance(max_steps, int) or max_steps < 1:
            raise ValueError(f"max_steps={max_steps!r} is out of range: a positive integer")
        f, p = self._fields, self.params
        self._rest_known = False
        f.velocity.fill(0)
        f.fire.from_numpy(np.array([dt, 0.1, 0.0, np.inf], dtype=self._np_real))
        steps = 0
        while steps < max_steps:
            n = min(check_every, max_steps - steps)
            done = self._s.fire_serial(n, f.u, f.ref, f.grad, f.status, f.k_h, f.velocity, f.vec_scratch, f.fire,
                                       p.k_s, p.k_b, p.k_nu, p.l0, ftol, dt_max, self._step_terms)
            steps += int(done)
            u = f.u.to_numpy()
            if not np.all(np.isfinite(u)):
                raise SimulationDiverged(f"FIRE diverged: non-finite displacement after {steps} iterations; "
                                         f"reduce dt_max (now {dt_max:g})")
            if done < n:
                break
        return steps, float(f.fire[3])

    def _check_finite(self, u_field) -> None:
        limit = self.RUNAWAY * max(self.box)
        if u_field is not self._u:  # the lane fields: counted by the step's launches, read only to report
            lf = self._fields.lanes(self.lanes)
            if lf.bad[None] == 0:
                self._last_good_step = self._steps
                return
            lf.bad[None] = 0
        u = u_field.to_numpy()
        if not np.all(np.isfinite(u)) or np.max(np.abs(u)) > limit:
            bad = "non-finite" if not np.all(np.isfinite(u)) else f"runaway (|u| > {limit:g})"
            raise SimulationDiverged(
                f"the simulation diverged: {bad} displacement at step {self._steps} "
                f"(tau = {self.tau:g}); the last check that passed was at step {self._last_good_step} "
                f"(tau = {self._tau0 + self._last_good_step * self.params.dtau:g}). "
                f"Reduce dtau (now {self.params.dtau:g})"
                + (" or use scheme='semi-implicit'" if self.scheme == "explicit" else ""))
        self._last_good_step = self._steps

    def run(self, until_tau: float, callback: Callable[["Simulation"], object] | None = None,
            every: float | None = None) -> int:
        """Step until tau >= ``until_tau``; return the number of nodes detached.

        ``callback(sim)`` is called at the first step at or past every multiple of
        ``every`` (in tau, counted from the current tau; default: every
        ``check_every`` steps) and at the end; if it returns ``False`` the run stops.
        """
        self._alive()
        until_tau = float(until_tau)
        if not math.isfinite(until_tau):
            raise ValueError(f"until_tau={until_tau!r} must be finite")
        dtau = self.params.dtau
        if every is None:
            every = self.check_every * dtau
        elif not float(every) > 0:
            raise ValueError(f"every={every!r} is out of range: every > 0")
        start, slack = self.tau, 1e-9 * dtau
        detached, k = 0, 0
        while self.tau < until_tau - slack:
            k += 1
            target = min(start + k * float(every), until_tau)
            if target <= self.tau + slack:
                continue
            detached += self.step(int(math.ceil((target - self.tau) / dtau - 1e-9)))
            if callback is not None and callback(self) is False:
                break
        return detached

    # ----------------------------------------------------------------- state
    @property
    def nodes(self) -> int:
        return self.nx * self.ny

    def anchors(self) -> np.ndarray:
        """Anchor positions on the substrate, shape (nodes, 2) (z = 0)."""
        return self._anchors.copy()

    def displacements(self) -> np.ndarray:
        """Displacements u from the anchors, shape (nodes, 3), float64."""
        self._alive()
        return self._u.to_numpy().reshape(-1, 3).astype(np.float64)

    def set_displacements(self, u, lift_attached: bool = False) -> None:
        """Set the displacements from the anchors, shape (nodes, 3).

        Attached nodes sit on the substrate: a z other than 0 on one is refused, unless
        ``lift_attached`` (to probe the energy and forces of such a state; a step puts
        them back to z = 0).  Detached nodes may be anywhere (the hard wall z >= 0
        acts in the step), so that the energy can be probed on both sides of it."""
        self._alive()
        u = np.asarray(u, dtype=np.float64)
        if u.shape != (self.nodes, 3):
            raise ValueError(f"displacements of shape {u.shape} do not fit: expected ({self.nodes}, 3)")
        if not np.all(np.isfinite(u)):
            raise ValueError("displacements must be finite")
        if not lift_attached and self.cohesive is None:
            status = self.status()
            lifted = np.count_nonzero(u[status == ATTACHED, 2])
            if lifted:
                raise ValueError(f"displacements lift {lifted} attached nodes off the substrate (z != 0); "
                                 "detach them first, or pass lift_attached=True to probe such a state")
        self._u.from_numpy(u.reshape(self.ny, self.nx, 3).astype(self._np_real))
        self._rest_known = False

    def positions(self) -> np.ndarray:
        """Absolute positions in the periodic box, shape (nodes, 3), node j*nx + i.

        x and y are wrapped into [0, Lx) and [0, Ly); a box strain is included.
        """
        u = self.displacements()
        pos = np.empty_like(u)
        pos[:, :2] = self._anchors @ (np.eye(2) + self.box_strain).T + u[:, :2]
        pos[:, 0] %= self.box[0]
        pos[:, 1] %= self.box[1]
        pos[:, 2] = u[:, 2]
        return pos

    def set_positions(self, positions, lift_attached: bool = False) -> None:
        """Set absolute positions (nodes, 3); x and y are taken modulo the box, each
        node at the periodic image nearest its anchor (z: as :meth:`set_displacements`)."""
        p = np.asarray(positions, dtype=np.float64)
        if p.shape != (self.nodes, 3):
            raise ValueError(f"positions of shape {p.shape} do not fit: expected ({self.nodes}, 3)")
        u = p.copy()
        u[:, :2] -= self._anchors @ (np.eye(2) + self.box_strain).T
        for d in range(2):
            L = self.box[d]
            u[:, d] = (u[:, d] + 0.5 * L) % L - 0.5 * L
        self.set_displacements(u, lift_attached)

    def heights(self) -> np.ndarray:
        """Heights z of all nodes, shape (ny, nx)."""
        return self.displacements()[:, 2].reshape(self.ny, self.nx)

    def status(self) -> np.ndarray:
        """Status per node: 0 detached, 1 attached, 2 clamped (see taichi_film.lattice)."""
        self._alive()
        return self._status.to_numpy().reshape(-1)

    def attached(self) -> np.ndarray:
        """True where a node is attached by a k_h spring (clamped nodes excluded)."""
        return self.status() == ATTACHED

    def detached(self) -> np.ndarray:
        return self.status() == DETACHED

    def clamped(self) -> np.ndarray:
        return self.status() == CLAMPED

    def delaminated_fraction(self) -> float:
        """Detached nodes over all nodes that are not clamped."""
        return float(np.count_nonzero(self.detached())) / max(self._movable, 1)

    def detach(self, mask) -> int:
        """Detach the attached nodes where ``mask`` (bool, (nodes,)) is true, for good:
        their k_h becomes 0 and their height free.  Returns how many detached."""
        self._alive()
        mask = _node_mask(mask, self.nodes)
        status = self.status()
        if np.any(mask & (status == CLAMPED)):
            raise ValueError("detach: the mask selects clamped nodes, which never detach")
        newly = mask & (status == ATTACHED)
        status[newly] = DETACHED
        k_h = self._k_h.to_numpy().reshape(-1)
        k_h[newly] = 0
        self._status.from_numpy(status.reshape(self.ny, self.nx))
        self._k_h.from_numpy(k_h.reshape(self.ny, self.nx))
        if self.cohesive is not None:
            for field, value in ((self._c.damage, 1.0), (self._c.k_h0, 0.0)):
                a = field.to_numpy().reshape(-1)
                a[newly] = value
                field.from_numpy(a.reshape(self.ny, self.nx))
        self._rest_known = False
        return int(np.count_nonzero(newly))

    def clamp(self, mask) -> int:
        """Hold the nodes where ``mask`` is true rigidly where they are now, for good
        (a clamped boundary, k_h -> infinity).  Returns how many were clamped."""
        self._alive()
        mask = _node_mask(mask, self.nodes)
        status = self.status()
        newly = mask & (status != CLAMPED)
        status[newly] = CLAMPED
        k_h = np.where(status == ATTACHED, self.k_h(), 0.0)
        self._status.from_numpy(status.reshape(self.ny, self.nx))
        self._k_h.from_numpy(k_h.reshape(self.ny, self.nx).astype(self._np_real))
        self._movable = int(np.count_nonzero(status != CLAMPED))
        self._rest_known = False
        return int(np.count_nonzero(newly))

    def k_h(self) -> np.ndarray:
        """Per-node substrate spring k_h (0 where detached or clamped), shape (nodes,)."""
        self._alive()
        return self._k_h.to_numpy().reshape(-1).astype(np.float64)

    def set_k_h(self, value) -> None:
        """Set k_h of the attached nodes: a scalar or an array of shape (nodes,), >= 0."""
        self._alive()
        values = _per_node(value, self.nodes, "k_h")
        bad = ~np.isfinite(values) | (values < 0)
        if bad.any():
            raise ValueError(f"k_h={_first_bad(value, values, bad)} is out of range: finite and >= 0")
        check_time_step(self.params.replace(k_h=float(values.max(initial=0.0))), self.scheme)
        values = np.where(self.attached(), values, 0.0)
        if self.cohesive is not None:  # the intact spring; the step's field holds the secant one
            self._check_snap(self._c.scale.to_numpy().reshape(-1).astype(np.float64), self.f_max(), values)
            self._c.k_h0.from_numpy(values.reshape(self.ny, self.nx).astype(self._np_real))
            values = values * (1.0 - self.damage())
        self._k_h.from_numpy(values.reshape(self.ny, self.nx).astype(self._np_real))
        self._rest_known = False

    def f_max(self) -> np.ndarray:
        """Per-node detachment threshold f_max, shape (nodes,)."""
        self._alive()
        return self._f_max.to_numpy().reshape(-1).astype(np.float64)

    def set_f_max(self, value) -> None:
        """Set the detachment threshold: a scalar or an array (nodes,), >= 0; math.inf
        never detaches (stage 1 of the protocol)."""
        self._alive()
        values = _per_node(value, self.nodes, "f_max")
        bad = np.isnan(values) | (values < 0)
        if bad.any():
            raise ValueError(f"f_max={_first_bad(value, values, bad)} is out of range: f_max >= 0 (inf allowed)")
        if self.cohesive is not None:
            self._check_snap(self._c.scale.to_numpy().reshape(-1).astype(np.float64), values,
                             self._c.k_h0.to_numpy().reshape(-1).astype(np.float64))
        big = float(np.finfo(self._np_real).max)
        self._f_max.from_numpy(np.minimum(values, big).reshape(self.ny, self.nx).astype(self._np_real))
        self._rest_known = False

    # ----------------------------------------------------------------- checkpoints
    def state_arrays(self) -> dict[str, np.ndarray]:
        """Everything that evolves, in the fields' own precision (for checkpoints):
        displacements, status, k_h, f_max, the step counter, the substrate's eps and the
        work its changes did (``load``: set_eps) and, when skipping rows at
        rest, which tiles of each row moved in the last step (``moving``: a mask per row
        over ``moving_tiles`` tiles, 1 a whole row in the strided layout) and the count of
        :meth:`active_fraction` (``row_updates``)."""
        self._alive()
        f = self._fields
        arrays = {"u": f.u.to_numpy(), "status": f.status.to_numpy(), "k_h": f.k_h.to_numpy(),
                  "f_max": f.f_max.to_numpy(), "clock": np.array([self._steps, self._tau0], dtype=np.float64),
                  "load": np.array([self.params.eps, self.load_work], dtype=np.float64)}
        if self.cohesive is not None:
            c = self._c
            arrays.update(damage=c.damage.to_numpy(), k_h0=c.k_h0.to_numpy(), dissipated=c.dissipated.to_numpy(),
                          gamma_scale=c.scale.to_numpy())
        if self.skipping:
            lf = f.lanes(self.lanes)
            tiles = tiling(lf.width, self.tiled)[0]
            moving = lf.changed.to_numpy()[0] if self._rest_known else np.full(self.ny, (1 << tiles) - 1)
            arrays["moving"] = moving.astype(np.int32)
            arrays["moving_tiles"] = np.array(tiles, dtype=np.int32)
            # the count behind active_fraction, so that a resumed run reports what the straight one does
            arrays["row_updates"] = np.array([self._row_updates, self._row_steps], dtype=np.int64)
        return arrays

    def load_state_arrays(self, arrays: dict) -> None:
        """Restore :meth:`state_arrays` exactly (bitwise)."""
        self._alive()
        f = self._fields
        check_state_arrays(arrays, self.nx, self.ny, self.precision, cohesive=self.cohesive is not None)
        f.u.from_numpy(arrays["u"])
        if self.cohesive is not None:
            for name in ("damage", "k_h0", "dissipated"):
                getattr(self._c, name).from_numpy(arrays[name])
            if "gamma_scale" in arrays:
                self._c.scale.from_numpy(arrays["gamma_scale"])
            else:  # written before Gamma could vary per node
                self._c.scale.fill(1)
        f.status.from_numpy(arrays["status"])
        f.k_h.from_numpy(arrays["k_h"])
        f.f_max.from_numpy(arrays["f_max"])
        steps, tau0 = arrays["clock"]
        self._steps, self._tau0 = int(steps), float(tau0)
        load = arrays.get("load")  # absent in states written before eps could change in a run
        if load is not None and np.shape(load) == (2,) and np.all(np.isfinite(load)):
            self.set_eps(float(load[0]), count_work=False)
            self.load_work = float(load[1])
        self._last_good_step = self._steps
        self._movable = int(np.count_nonzero(self.status() != CLAMPED))
        self._rest_known = False
        moving = arrays.get("moving")
        if self.skipping and moving is not None:
            lf = self._fields.lanes(self.lanes)
            tiles = tiling(lf.width, self.tiled)[0]
            saved = int(arrays.get("moving_tiles", 1))  # states written before the tiles: row flags
            moving = np.asarray(moving).astype(np.int64)
            if moving.shape != (self.ny,) or saved < 1 or np.any((moving < 0) | (moving >= 1 << saved)):
                raise ValueError(f"state moving of shape {moving.shape} must be {self.ny} masks of "
                                 f"{saved} tile(s), 0 .. {(1 << saved) - 1}")
            if saved != tiles:  # written in the other layout: a row that moved moves whole
                moving = np.where(moving != 0, (1 << tiles) - 1, 0)
            lf.changed.from_numpy(np.stack([moving, moving]).astype(np.int32))
            self._rest_known = True
            self._edges_for = None
        counts = arrays.get("row_updates")
        if self.skipping and counts is not None and np.shape(counts) == (2,):
            self._row_updates, self._row_steps = (int(c) for c in counts)

    # ----------------------------------------------------------------- energy
    def _bond_gradients(self, mask: int) -> None:
        p = self.params
        self._k.bond_gradients(self._u, self._ref, self._grad, p.k_s, p.k_b, p.k_nu, p.l0, mask)

    def forces(self, terms=None) -> np.ndarray:
        """Minus the gradient of the energy, shape (nodes, 3), before any constraint
        (the z force on attached nodes is what the substrate must hold).

        ``terms``: a subset of "stretching", "bending", "poisson", "substrate"
        (default all).
        """
        self._alive()
        mask = _terms_mask(terms)
        self._bond_gradients(mask)
        self._k.total_force(self._u, self._grad, self._status, self._k_h, self._vec_scratch, mask)
        forces = self._vec_scratch.to_numpy().reshape(-1, 3).astype(np.float64)
        if self.cohesive is not None and mask & TERM_NAMES["substrate"]:
            forces[:, 2] += self._cohesive_opening()[0]  # the normal spring (k_h's in-plane part is the kernel's)
        return forces

    def node_energies(self, terms=None) -> np.ndarray:
        """H_i per node (eq. 1 plus the substrate spring), shape (nodes,), float64."""
        self._alive()
        p = self.params
        mask = _terms_mask(terms)
        self._k.node_energy(self._u, self._ref, self._status, self._k_h, self._scratch,
                            p.k_s, p.k_b, p.k_nu, p.l0, mask)
        energies = self._scratch.to_numpy().reshape(-1).astype(np.float64)
        if self.cohesive is not None and mask & TERM_NAMES["substrate"]:
            energies += self._cohesive_opening()[1]  # the cohesive law's stored energy is the substrate term
        return energies

    def energy(self, terms=None) -> float:
        """The total energy H (eq. 1 summed over nodes, plus the substrate springs),
        summed in float64 in a fixed order (NumPy's pairwise sum: independent of the
        thread count; 0.05 ms at 300^2 where math.fsum took 5)."""
        return float(np.sum(self.node_energies(terms)))

    def energy_terms(self) -> dict[str, float]:
        """The energy split by term: stretching, bending, poisson, substrate."""
        return {name: self.energy(name) for name in TERM_NAMES}
