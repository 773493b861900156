"""The Simulation: Taichi fields of one film on its substrate, and its public methods.

What is fixed (geometry, anchors, reference bonds) lives beside what evolves
(displacements, status, per-node k_h and f_max); the overdamped step is the stepping
engine's (:mod:`taichi_film.model.stepping`: the per-node kernels of
:mod:`taichi_film.model.integrators`, the lanes of :mod:`taichi_film.model.lanes`, the
interface law of :mod:`taichi_film.model.laws`).  Positions are stored as displacements
``u`` from the substrate anchors, so that f32 keeps strains of 1e-4 accurate and no
periodic wrap-around enters the bond vectors.
"""
from __future__ import annotations

import math
import weakref
from typing import Callable

import numpy as np

from . import backend, fields, state_io
from .arguments import checked_arguments, first_bad, node_mask, per_node, terms_mask
from .film import ALL_TERMS, BEND, POISSON, TERM_NAMES, constants, kernels
from .integrators import check_time_step, fire_kernels
from .laws import law_of
from .lattice import ATTACHED, CLAMPED, DETACHED, PeriodicBox, Stripe
from .params import Params
from .stepping import Engine, choose_layout
from .substrate import substrate_of

__all__ = ["Simulation", "SimulationDiverged"]


class SimulationDiverged(RuntimeError):
    """A step produced a non-finite or runaway displacement."""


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
        substrate springs (elastic-constant measurements), or on a Winkler foundation, where
        it strains the substrate's lattice too: an anisotropic mismatch (uniaxial wrinkling).
    check_every : int
        Steps between checks for non-finite or runaway displacements (default 100).
    layout : "auto" (default), "lanes", "tiles" or "nodes"
        How the step walks the lattice: ``"lanes"`` packs L nodes of a row into one
        SIMD vector (:mod:`taichi_film.model.lanes`; the CPU only, nx a multiple of a lane
        count of :data:`taichi_film.model.lanes.LANE_WIDTHS`), strided across the row (nodes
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
    cohesive : taichi_film.model.laws.CohesiveLaw, optional
        The cohesive interface law instead of the paper's force threshold.
    substrate : taichi_film.model.substrate substrate, optional
        The paper's rigid substrate (default), a ``WinklerSubstrate(k_z)`` (a normal spring
        under every attached node, whose height then moves) or a ``HalfSpaceSubstrate(e_s,
        nu_s)`` (an elastic half-space whose surface is solved every ``every`` steps); the
        threshold law only.

    Use it as a context manager, or call :meth:`close`, to free its fields at once.
    """

    #: A displacement larger than this many box sizes counts as a runaway.
    RUNAWAY = 10.0

    def __init__(self, params: Params, geometry: PeriodicBox | Stripe, *, precision: str | None = None,
                 scheme: str = "semi-implicit", box_strain=None, check_every: int = 100,
                 layout: str = "auto", rest_delta: float | None = None, cohesive=None, substrate=None):
        strain, status = checked_arguments(params, geometry, precision, scheme, box_strain, check_every, layout,
                                           rest_delta, substrate_of(substrate).normal == "winkler")
        check_time_step(params, scheme)
        #: the interface law (taichi_film.model.laws): the threshold's, or the cohesive law given
        self.law = law_of(cohesive)
        if cohesive is not None:
            if scheme != "semi-implicit":
                raise ValueError("the cohesive law's springs are taken implicitly: use scheme='semi-implicit'")
            if math.isfinite(params.f_max):
                cohesive.check(params.f_max, params.k_h, params.l0)
        #: the cohesive law (taichi_film.model.laws.CohesiveLaw), or None: the paper's threshold
        self.cohesive = cohesive
        #: the substrate (taichi_film.model.substrate): the paper's rigid one by default
        self.substrate = substrate_of(substrate)
        if cohesive is not None and self.substrate.normal is not None:
            raise ValueError(f"substrate={self.substrate.describe()}: the cohesive law holds to the rigid substrate "
                             "only (its normal spring is the interface's); use the threshold law (cohesive=None)")
        #: the half-space's surface (taichi_film.model.substrate.SurfaceSolver), or None: a local substrate
        self._surface = self.substrate.solver(geometry.nx, geometry.ny) if self.substrate.nonlocal_ else None
        self._since_solve = None  # steps since the surface was last solved (None: solve before the next)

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
        self._constants_of = None  # the Params that _film_constants' struct was made of
        # terms whose constant is zero are left out of the step at compile time
        self._step_terms = ALL_TERMS & ~(POISSON if params.k_nu == 0 else 0) & ~(BEND if params.k_b == 0 else 0)

        ny, nx = geometry.ny, geometry.nx
        self.nx, self.ny = nx, ny
        self.rest_delta = None if rest_delta is None else float(rest_delta)
        #: how the film steps (taichi_film.model.stepping.Layout)
        self.layout = choose_layout(layout, nx, ny, self.precision, cfg.arch, self.rest_delta)
        #: the lane count of the step, or None: node by node
        self.lanes = self.layout.lanes
        #: whether the lanes are consecutive nodes (layout "tiles", or "auto" where rows at
        #: rest are skipped: then tiles of a row at rest are skipped too) rather than strided
        self.tiled = self.layout.tiled
        #: whether the film at rest is skipped (rest_delta given and a lane layout in use)
        self.skipping = self.layout.skipping
        self._fill_fields(status, strain)

    def _fill_fields(self, status: np.ndarray, strain: np.ndarray) -> None:
        """Take a set of Taichi fields and put the flat film on its anchors into them."""
        params, nx, ny = self.params, self.nx, self.ny
        self._fields = f = fields.acquire(ny, nx, self.precision)
        self._release = weakref.finalize(self, fields.release, self._fields)
        self._engine = Engine(f, self.law, self.layout, self.precision, self._step_terms,
                              self.scheme == "semi-implicit", self.substrate)
        self.substrate.write(f)
        self.box, self._anchors = self.substrate.place(f, nx, ny, params.substrate_spacing, strain, self._np_real)
        f.u.fill(0)
        f.status.from_numpy(status.reshape(ny, nx))
        k_h = np.where(status == ATTACHED, params.k_h, 0.0)
        f.k_h.from_numpy(k_h.reshape(ny, nx).astype(self._np_real))
        if self.cohesive is not None:
            state = self._engine.state
            state.damage.fill(0)
            state.dissipated.fill(0)
            state.scale.fill(1)
            state.k_h0.from_numpy(k_h.reshape(ny, nx).astype(self._np_real))
            state.constants.write(self.law.constant_values(params))
        self.set_f_max(params.f_max)
        f.detached[None] = 0
        #: the work the substrate's changes of eps did on the film (set_eps): H - load_work never rises
        self.load_work = 0.0
        self._steps = 0
        self._tau0 = 0.0
        self._last_good_step = 0
        self._movable = int(np.count_nonzero(status != CLAMPED))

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
        self.box, self._anchors = self.substrate.place(self._fields, self.nx, self.ny, params.substrate_spacing,
                                                       self.box_strain, self._np_real)
        self._changed()  # every row feels the new substrate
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
        self._fields.detached[None] = 0
        limit = self.RUNAWAY * max(self.box)
        if self._surface is None:
            self._engine.step(n, self._film_constants(), self, limit, self.rest_delta)
        else:  # the half-space's surface is solved at least every `every` steps, counted across calls,
            # and early rather than in the middle of a launch (a launch costs ~3 ms at 256^2)
            done, every = 0, self._surface.every(self.params.dtau / self.params.k_s, self.params.substrate_spacing)
            while done < n:
                chunk = min(every, n - done)
                if self._since_solve is None or self._since_solve + chunk > every:
                    self._solve_surface()
                    self._since_solve = 0
                self._engine.step(chunk, self._film_constants(), self, limit, self.rest_delta)
                self._since_solve += chunk
                done += chunk
        return int(self._fields.detached[None])

    def _changed(self) -> None:
        """The state changed outside a step: the rest flags and the half-space's last solve
        no longer describe it."""
        self._engine.forget_rest()
        self._since_solve = None

    def _surface_inputs(self) -> tuple[np.ndarray, np.ndarray, float]:
        """(heights (ny, nx), status (ny, nx), the substrate's spacing) for the surface solver."""
        z = self._fields.u.to_numpy()[..., 2].astype(np.float64)
        return z, self._fields.status.to_numpy(), self.params.substrate_spacing

    def _solve_surface(self) -> None:
        """The half-space's surface under the film now, and the fields the next launch reads."""
        force, height = self._surface.solve(*self._surface_inputs())
        state = self._engine.state
        state.sub_force.from_numpy(force.astype(self._np_real))
        state.sub_height.from_numpy(height.astype(self._np_real))
        self._fields.k_z[None] = self._surface.K0

    # ----------------------------------------------------------------- the cohesive law's state
    def damage(self) -> np.ndarray:
        """The cohesive law's damage d per node, shape (nodes,): 0 intact, 1 detached (all
        zeros but the detached under the threshold law)."""
        self._alive()
        if self.cohesive is None:
            return self.detached().astype(np.float64)
        return self._engine.state.damage.to_numpy().reshape(-1).astype(np.float64)

    def dissipated(self) -> float:
        """The energy the cohesive interface has dissipated since the start (the damage
        surface's work booked over every node's history, Gamma A for each node a
        mode-independent law separated; float64, fixed order); 0 under the threshold law."""
        self._alive()
        if self.cohesive is None:
            return 0.0
        return float(np.sum(self._engine.state.dissipated.to_numpy().astype(np.float64)))

    def gamma(self) -> np.ndarray:
        """Each node's Gamma_I under the cohesive law, shape (nodes,) (Gamma_II and the mixed
        modes scale with it); ValueError under the threshold law, which has no Gamma."""
        self._alive()
        if self.cohesive is None:
            raise ValueError("gamma: the threshold law has no Gamma; give cohesive=CohesiveLaw(...)")
        return self.cohesive.gamma * self._engine.state.scale.to_numpy().reshape(-1).astype(np.float64)

    def set_gamma(self, value) -> None:
        """Set each node's Gamma_I (a scalar or an array (nodes,), finite and > 0): the work
        of separation per area in pure opening, the other modes in the law's proportion.  A
        node whose Gamma would snap at its f_max and k_h is refused, naming the smallest
        Gamma that does not (CohesiveLaw.check)."""
        self._alive()
        if self.cohesive is None:
            raise ValueError("set_gamma: the threshold law has no Gamma; give cohesive=CohesiveLaw(...)")
        values = per_node(value, self.nodes, "gamma")
        bad = ~np.isfinite(values) | (values <= 0)
        if bad.any():
            raise ValueError(f"gamma={first_bad(value, values, bad)} is out of range: finite and > 0")
        scale = values / self.cohesive.gamma
        self._check_snap(scale, self.f_max(), self._engine.state.k_h0.to_numpy().reshape(-1).astype(np.float64))
        self._engine.state.scale.from_numpy(scale.reshape(self.ny, self.nx).astype(self._np_real))

    def _check_snap(self, scale: np.ndarray, f_max: np.ndarray, k_h: np.ndarray) -> None:
        """Refuse per-node toughness, f_max and k_h with which an attached node's law would snap."""
        self.cohesive.check_nodes(scale, f_max, k_h, self.attached(), self.params.l0)

    def _cohesive_opening(self) -> tuple[np.ndarray, np.ndarray]:
        """(the normal spring's force, its stored energy) per node (CohesiveLaw.opening)."""
        return self.cohesive.opening(self.displacements()[:, 2], self.damage(), self.attached())

    def _film_constants(self):
        """The kernels' struct of eq. 1's constants and the step h = dtau / k_s, made again only
        when the parameters change (a struct costs ~130 us to build: a fifth of a small step)."""
        if self._constants_of is not self.params:
            p = self.params
            self._constants, self._constants_of = constants(self._real, p, p.dtau / p.k_s), p
        return self._constants

    def _chunk(self, left: int) -> int:
        """Steps until the next finiteness check, at most ``left``."""
        return min(left, self.check_every - (self._steps - self._last_good_step))

    def _advance(self, chunk: int, last: bool, lanes) -> None:
        """After ``chunk`` steps (the stepping engine's call; ``lanes``: the lane fields that
        stepped, or None), the step count and, when due, the divergence check."""
        self._steps += chunk
        if self._steps - self._last_good_step >= self.check_every or last:
            self._check_finite(lanes)

    def active_fraction(self) -> float:
        """The share of the lattice (its cells: rows, or tiles of rows) updated per step
        since the last call (1 without skipping; 1 before any step), and a fresh count
        from now."""
        return self._engine.active_fraction()

    def relax(self, ftol: float = 1e-6, max_steps: int = 500_000, dt: float = 0.1, dt_max: float = 0.5,
              check_every: int = 1000) -> tuple[int, float]:
        """Minimise the energy at fixed attachment with FIRE (Bitzek et al. 2006) until
        the largest force on a free degree of freedom is below ``ftol``.

        Nothing detaches and tau does not advance (FIRE's time is fictitious).
        Constraints as in the dynamics: clamped nodes fixed, attached nodes at z = 0 (on
        their Winkler spring on such a substrate), the wall z >= 0.
        Returns (iterations, largest remaining force); FIRE runs on
        one thread, with its sums in a fixed order, so it is deterministic.
        """
        self._alive()
        if self.cohesive is not None:
            raise ValueError("relax: FIRE holds attached nodes at z = 0, the threshold law's constraint; under the "
                             "cohesive law relax with step() (the overdamped dynamics)")
        if self._surface is not None:
            raise ValueError(f"relax: FIRE runs in one kernel launch, and the {self.substrate.describe()} is solved "
                             "between launches; relax with step() (the overdamped dynamics)")
        for name, value in (("ftol", ftol), ("dt", dt), ("dt_max", dt_max)):
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ValueError(f"{name}={value!r} is out of range: a positive number")
        if isinstance(max_steps, bool) or not isinstance(max_steps, int) or max_steps < 1:
            raise ValueError(f"max_steps={max_steps!r} is out of range: a positive integer")
        f = self._fields
        self._changed()
        f.velocity.fill(0)
        f.fire.from_numpy(np.array([dt, 0.1, 0.0, np.inf], dtype=self._np_real))
        steps = 0
        while steps < max_steps:
            n = min(check_every, max_steps - steps)
            done = fire_kernels(self._real).fire_serial(n, f, self._film_constants(), ftol, dt_max,
                                                        self._step_terms, self.substrate.normal == "winkler")
            steps += int(done)
            u = f.u.to_numpy()
            if not np.all(np.isfinite(u)):
                raise SimulationDiverged(f"FIRE diverged: non-finite displacement after {steps} iterations; "
                                         f"reduce dt_max (now {dt_max:g})")
            if done < n:
                break
        return steps, float(f.fire[3])

    def _check_finite(self, lanes) -> None:
        limit = self.RUNAWAY * max(self.box)
        if lanes is not None:  # the lane fields: counted by the step's launches, read only to report
            if lanes.bad[None] == 0:
                self._last_good_step = self._steps
                return
            lanes.bad[None] = 0
        u = (self._fields.u if lanes is None else lanes.u).to_numpy()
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
        return self._fields.u.to_numpy().reshape(-1, 3).astype(np.float64)

    def set_displacements(self, u, lift_attached: bool = False) -> None:
        """Set the displacements from the anchors, shape (nodes, 3).

        Attached nodes sit on the rigid substrate: a z other than 0 on one is refused, unless
        ``lift_attached`` (to probe the energy and forces of such a state; a step puts
        them back to z = 0), or the substrate's surface moves with them (Winkler).
        Detached nodes may be anywhere (the hard wall z >= 0
        acts in the step), so that the energy can be probed on both sides of it."""
        self._alive()
        u = np.asarray(u, dtype=np.float64)
        if u.shape != (self.nodes, 3):
            raise ValueError(f"displacements of shape {u.shape} do not fit: expected ({self.nodes}, 3)")
        if not np.all(np.isfinite(u)):
            raise ValueError("displacements must be finite")
        if not lift_attached and self.cohesive is None and self.substrate.normal is None:
            status = self.status()
            lifted = np.count_nonzero(u[status == ATTACHED, 2])
            if lifted:
                raise ValueError(f"displacements lift {lifted} attached nodes off the substrate (z != 0); "
                                 "detach them first, or pass lift_attached=True to probe such a state")
        self._fields.u.from_numpy(u.reshape(self.ny, self.nx, 3).astype(self._np_real))
        self._changed()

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
        """Status per node: 0 detached, 1 attached, 2 clamped (see taichi_film.model.lattice)."""
        self._alive()
        return self._fields.status.to_numpy().reshape(-1)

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
        mask = node_mask(mask, self.nodes)
        status = self.status()
        if np.any(mask & (status == CLAMPED)):
            raise ValueError("detach: the mask selects clamped nodes, which never detach")
        newly = mask & (status == ATTACHED)
        status[newly] = DETACHED
        k_h = self._fields.k_h.to_numpy().reshape(-1)
        k_h[newly] = 0
        self._fields.status.from_numpy(status.reshape(self.ny, self.nx))
        self._fields.k_h.from_numpy(k_h.reshape(self.ny, self.nx))
        if self.cohesive is not None:
            for field, value in ((self._engine.state.damage, 1.0), (self._engine.state.k_h0, 0.0)):
                a = field.to_numpy().reshape(-1)
                a[newly] = value
                field.from_numpy(a.reshape(self.ny, self.nx))
        self._changed()
        return int(np.count_nonzero(newly))

    def clamp(self, mask) -> int:
        """Hold the nodes where ``mask`` is true rigidly where they are now, for good
        (a clamped boundary, k_h -> infinity).  Returns how many were clamped."""
        self._alive()
        mask = node_mask(mask, self.nodes)
        status = self.status()
        newly = mask & (status != CLAMPED)
        status[newly] = CLAMPED
        k_h = np.where(status == ATTACHED, self.k_h(), 0.0)
        self._fields.status.from_numpy(status.reshape(self.ny, self.nx))
        self._fields.k_h.from_numpy(k_h.reshape(self.ny, self.nx).astype(self._np_real))
        self._movable = int(np.count_nonzero(status != CLAMPED))
        self._changed()
        return int(np.count_nonzero(newly))

    def k_h(self) -> np.ndarray:
        """Per-node substrate spring k_h (0 where detached or clamped), shape (nodes,)."""
        self._alive()
        return self._fields.k_h.to_numpy().reshape(-1).astype(np.float64)

    def set_k_h(self, value) -> None:
        """Set k_h of the attached nodes: a scalar or an array of shape (nodes,), >= 0."""
        self._alive()
        values = per_node(value, self.nodes, "k_h")
        bad = ~np.isfinite(values) | (values < 0)
        if bad.any():
            raise ValueError(f"k_h={first_bad(value, values, bad)} is out of range: finite and >= 0")
        check_time_step(self.params.replace(k_h=float(values.max(initial=0.0))), self.scheme)
        values = np.where(self.attached(), values, 0.0)
        if self.cohesive is not None:  # the intact spring; the step's field holds the secant one
            self._check_snap(self._engine.state.scale.to_numpy().reshape(-1).astype(np.float64), self.f_max(), values)
            self._engine.state.k_h0.from_numpy(values.reshape(self.ny, self.nx).astype(self._np_real))
            values = self.cohesive.secant(values, self.damage())
        self._fields.k_h.from_numpy(values.reshape(self.ny, self.nx).astype(self._np_real))
        self._changed()

    def f_max(self) -> np.ndarray:
        """Per-node detachment threshold f_max, shape (nodes,)."""
        self._alive()
        return self._fields.f_max.to_numpy().reshape(-1).astype(np.float64)

    def set_f_max(self, value) -> None:
        """Set the detachment threshold: a scalar or an array (nodes,), >= 0; math.inf
        never detaches (stage 1 of the protocol)."""
        self._alive()
        values = per_node(value, self.nodes, "f_max")
        bad = np.isnan(values) | (values < 0)
        if bad.any():
            raise ValueError(f"f_max={first_bad(value, values, bad)} is out of range: f_max >= 0 (inf allowed)")
        if self.cohesive is not None:
            self._check_snap(self._engine.state.scale.to_numpy().reshape(-1).astype(np.float64), values,
                             self._engine.state.k_h0.to_numpy().reshape(-1).astype(np.float64))
        big = float(np.finfo(self._np_real).max)
        self._fields.f_max.from_numpy(np.minimum(values, big).reshape(self.ny, self.nx).astype(self._np_real))
        self._changed()

    # ----------------------------------------------------------------- checkpoints
    def state_arrays(self) -> dict[str, np.ndarray]:
        """Everything that evolves, in the fields' own precision (for checkpoints;
        taichi_film.model.state_io): displacements, status, k_h, f_max, the step counter,
        the substrate's eps and the work its changes did, the interface law's fields and,
        when skipping the film at rest, the rest flags and the count of :meth:`active_fraction`."""
        self._alive()
        return state_io.state_arrays(self)

    def load_state_arrays(self, arrays: dict) -> None:
        """Restore :meth:`state_arrays` exactly (bitwise); ValueError naming what no run of
        this lattice could have written (state_io.check_state_arrays)."""
        self._alive()
        state_io.load_state_arrays(self, arrays)

    # ----------------------------------------------------------------- energy
    def _bond_gradients(self, mask: int) -> None:
        self._k.bond_gradients(self._fields, self._film_constants(), mask)

    def forces(self, terms=None) -> np.ndarray:
        """Minus the gradient of the energy, shape (nodes, 3), before any constraint
        (the z force on attached nodes is what the substrate must hold).

        ``terms``: a subset of "stretching", "bending", "poisson", "substrate"
        (default all).
        """
        self._alive()
        mask = terms_mask(terms)
        self._bond_gradients(mask)
        self._k.total_force(self._fields, mask)
        forces = self._fields.vec_scratch.to_numpy().reshape(-1, 3).astype(np.float64)
        if self.cohesive is not None and mask & TERM_NAMES["substrate"]:
            forces[:, 2] += self._cohesive_opening()[0]  # the normal spring (k_h's in-plane part is the kernel's)
        if self.substrate.normal is not None and mask & TERM_NAMES["substrate"]:
            if self._surface is None:
                forces[:, 2] += self.substrate.force(self._heights_flat(), self.attached())
            else:
                forces[:, 2] += self._surface.force(*self._surface_inputs()).ravel()
        return forces

    def node_energies(self, terms=None) -> np.ndarray:
        """H_i per node (eq. 1 plus the substrate spring), shape (nodes,), float64."""
        self._alive()
        mask = terms_mask(terms)
        self._k.node_energy(self._fields, self._film_constants(), mask)
        energies = self._fields.scratch.to_numpy().reshape(-1).astype(np.float64)
        if self.cohesive is not None and mask & TERM_NAMES["substrate"]:
            energies += self._cohesive_opening()[1]  # the cohesive law's stored energy is the substrate term
        if self.substrate.normal is not None and mask & TERM_NAMES["substrate"]:
            if self._surface is None:
                energies += self.substrate.energy(self._heights_flat(), self.attached())
            else:
                energies += self._surface.energy(*self._surface_inputs()).ravel()
        return energies

    def _heights_flat(self) -> np.ndarray:
        return self.displacements()[:, 2]

    def energy(self, terms=None) -> float:
        """The total energy H (eq. 1 summed over nodes, plus the substrate springs),
        summed in float64 in a fixed order (NumPy's pairwise sum: independent of the
        thread count; 0.05 ms at 300^2 where math.fsum took 5)."""
        return float(np.sum(self.node_energies(terms)))

    def energy_terms(self) -> dict[str, float]:
        """The energy split by term: stretching, bending, poisson, substrate."""
        return {name: self.energy(name) for name in TERM_NAMES}
