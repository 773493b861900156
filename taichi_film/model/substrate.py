"""The substrate: where the film's nodes are anchored, and how it responds.

:class:`RigidSubstrate` is the paper's (Sec. I): a triangular lattice of constant
``l0 (1 - eps)`` (the mismatch strain eps), rigid out of plane and in plane; its in-plane
elasticity is the per-node spring k_h between a node and its anchor, which the interface
law holds (taichi_film.model.laws).  A substrate owns the anchors, the periodic box and the
film's reference bonds (which follow the box), and changes of eps in a run.

:class:`WinklerSubstrate` adds a normal spring k_z under every attached node (a local
foundation, the substrate's surface moving with the node): an attached node's height is no
longer held at 0 but relaxes under ``F_z - k_z z``, taken implicitly in the step,
``z <- (z + h F_z) / (1 + h k_z)`` (the exact proximal step of the spring, stable for any
k_z, as k_h's is).  A detached node's surface is free and back at z = 0 (a Winkler
foundation has no reach), so the wall z >= 0 of the detached stays.  The threshold law
still compares the film's pull F_z with f_max (the spring's force k_z z is F_z at rest).

How a substrate reaches the step: its ``normal`` is a compile-time key of the laws'
updates (None: rigid, the paper's code unchanged), its constants are 0-D fields of the
simulation's FieldSet (``k_z``, written by :meth:`write`), and what it adds to the energy
and to the forces outside the step (``energy``, ``force``) is computed in NumPy beside
the kernels' terms, as the cohesive law's normal spring is.
"""
import math
from dataclasses import dataclass

import numpy as np

from .lattice import DETACHED, bond_directions, box_size, reference_positions

__all__ = ["RigidSubstrate", "WinklerSubstrate", "HalfSpaceSubstrate", "SurfaceSolver", "RIGID", "substrate_of",
           "lattice_transform", "lattice_wavenumbers"]


#: the shortest wavelength a compliant substrate's film may wrinkle at (l0): the lattice's
#: threshold is within 0.6 % of the continuum's down to 9.3 l0 (docs/physics.md)
MIN_WAVELENGTH = 8.0


def _resolved(wavelength: float, what: str, softer: str) -> None:
    """Refuse wrinkles shorter than MIN_WAVELENGTH (l0), naming the parameter."""
    if wavelength < MIN_WAVELENGTH:
        raise ValueError(f"{what}: the film would wrinkle at {wavelength:.3g} l0, shorter than the "
                         f"{MIN_WAVELENGTH:g} l0 the lattice resolves (its threshold is off the continuum's by over "
                         f"1 % there); give a softer {softer}")


@dataclass(frozen=True)
class RigidSubstrate:
    """The paper's rigid substrate (module docstring)."""

    #: the compile-time key of the laws' updates: how an attached node's height moves
    normal = None
    #: per-node fields the step reads beside the law's (a non-local substrate's), and
    #: whether its surface is a field of its own, solved between launches (:meth:`solver`)
    node_fields = ()
    nonlocal_ = False

    def place(self, fields, nx: int, ny: int, spacing: float, strain: np.ndarray, np_real) -> tuple:
        """Anchor a film of nx x ny nodes on the substrate of lattice constant ``spacing``
        under the box strain: writes the anchors and the reference bond vectors (the step
        reads only the latter) into ``fields``; returns (box, anchors (nodes, 2))."""
        box = tuple(np.array(box_size(nx, ny, spacing)) * (1 + np.diag(strain)))
        anchors = reference_positions(nx, ny, spacing)
        ref = np.zeros((6, 3))
        ref[:, :2] = spacing * bond_directions() @ (np.eye(2) + strain).T
        fields.ref.from_numpy(ref.astype(np_real))
        fields.anchor.from_numpy(anchors.reshape(ny, nx, 2).astype(np_real))
        return box, anchors

    def write(self, fields) -> None:
        """Write the substrate's constants into the kernels' 0-D fields."""
        fields.k_z[None] = 0.0

    def force(self, z: np.ndarray, attached: np.ndarray) -> np.ndarray:
        """The substrate's normal force on each node at heights ``z`` (nodes,): none."""
        return np.zeros_like(z)

    def energy(self, z: np.ndarray, attached: np.ndarray) -> np.ndarray:
        """The substrate's stored energy per node: none."""
        return np.zeros_like(z)

    def record(self) -> dict:
        """What a run's record and a checkpoint keep of the substrate."""
        return {"kind": "rigid"}

    def describe(self) -> str:
        return "rigid"

    def check(self, params, nx: int, ny: int) -> None:
        """Refuse a substrate this film cannot resolve (ValueError naming the parameter)."""


@dataclass(frozen=True)
class WinklerSubstrate(RigidSubstrate):
    """A Winkler foundation: the normal spring ``k_z`` (energy / length^2, per node) under
    every attached node (module docstring).  Its closed forms are in
    :mod:`taichi_film.model.wrinkling` (``winkler_strain``, ``winkler_wavelength``)."""

    k_z: float
    normal = "winkler"

    def __post_init__(self):
        k_z = self.k_z
        if isinstance(k_z, bool) or not isinstance(k_z, (int, float)) or not math.isfinite(k_z) or k_z <= 0:
            raise ValueError(f"k_z={k_z!r} is out of range: the Winkler foundation's normal spring is a positive "
                             "finite number (energy / length^2 per node)")
        object.__setattr__(self, "k_z", float(k_z))

    def write(self, fields) -> None:
        fields.k_z[None] = self.k_z

    def check(self, params, nx: int, ny: int) -> None:
        from .wrinkling import winkler_wavelength

        _resolved(winkler_wavelength(params, self.k_z) / params.l0, f"k_z={self.k_z:g}", "foundation")

    def force(self, z, attached):
        return np.where(attached, -self.k_z * z, 0.0)

    def energy(self, z, attached):
        return np.where(attached, 0.5 * self.k_z * z * z, 0.0)

    def record(self) -> dict:
        return {"kind": "winkler", "k_z": self.k_z}

    def describe(self) -> str:
        return f"Winkler foundation k_z = {self.k_z:g}"


@dataclass(frozen=True)
class HalfSpaceSubstrate(RigidSubstrate):
    """An elastic half-space of Young's modulus ``e_s`` (units k_s / l0: a stress in the
    model's units, docs/physics.md) and Poisson ratio ``nu_s`` under the film, its surface a
    field of its own (module docstring, :class:`SurfaceSolver`): the surface's normal
    displacement w costs ``(1/2) sum_k (E_s' |k| / 2) |w_k|^2`` per area (Boussinesq's
    solution in Fourier space, E_s' = e_s / (1 - nu_s^2)), the film's attached nodes carry it
    with them and under a detached node it is free.  In plane the paper's k_h stays what it
    is (taichi_film.model.laws): the interface transmits no shear to the half-space, so the
    normal response is Boussinesq's exactly; with a bonded interface the two couple through
    (1 - 2 nu_s) / (2 (1 - nu_s)), which vanishes at nu_s = 1/2 (rubbers, PDMS).
    ``every``: steps between two solves of the non-local force (the self-stiffness K_0 is
    taken implicitly each step, the rest R = K - K_0 explicitly at the last solve); None
    (default) takes the most steps with ``every h max|R| <= LAG`` (:meth:`SurfaceSolver.every`),
    at most 200."""

    e_s: float
    nu_s: float = 0.5
    every: int | None = None
    normal = "half_space"
    node_fields = ("sub_force", "sub_height")
    nonlocal_ = True

    def __post_init__(self):
        e_s, nu_s, every = self.e_s, self.nu_s, self.every
        if isinstance(e_s, bool) or not isinstance(e_s, (int, float)) or not math.isfinite(e_s) or e_s <= 0:
            raise ValueError(f"e_s={e_s!r} is out of range: the half-space's Young's modulus is a positive finite "
                             "number (units of k_s / l0)")
        if isinstance(nu_s, bool) or not isinstance(nu_s, (int, float)) or not 0 <= nu_s <= 0.5:
            raise ValueError(f"nu_s={nu_s!r} is out of range: the half-space's Poisson ratio is in [0, 0.5]")
        if every is not None and (isinstance(every, bool) or not isinstance(every, int) or not 1 <= every <= 1000):
            raise ValueError(f"every={every!r} is out of range: steps between solves of the surface, 1 to 1000")
        object.__setattr__(self, "e_s", float(e_s))
        object.__setattr__(self, "nu_s", float(nu_s))

    @property
    def plane_strain_modulus(self) -> float:
        """E_s' = E_s / (1 - nu_s^2)."""
        return self.e_s / (1.0 - self.nu_s ** 2)

    def check(self, params, nx: int, ny: int) -> None:
        from .wrinkling import half_space_wavelength

        _resolved(half_space_wavelength(params, self.plane_strain_modulus) / params.l0, f"e_s={self.e_s:g}",
                  "half-space")

    def write(self, fields) -> None:
        fields.k_z[None] = 0.0  # the solver writes K_0 (it depends on the lattice)

    def solver(self, nx: int, ny: int) -> "SurfaceSolver":
        return SurfaceSolver(self, nx, ny)

    def record(self) -> dict:
        return {"kind": "half_space", "e_s": self.e_s, "nu_s": self.nu_s, "every": self.every}

    def describe(self) -> str:
        return f"elastic half-space E_s = {self.e_s:g}, nu_s = {self.nu_s:g}"


class SurfaceSolver:
    """The surface of a :class:`HalfSpaceSubstrate` under one film of nx x ny nodes.

    The normal displacement w of the surface at every node: the attached nodes' heights,
    and under detached nodes a field of its own that relaxes (a few conjugate-gradient steps
    on its energy per solve, each of which lowers it) and never rises above the film over
    it.  ``K w`` is the half-space's force, a convolution on the lattice taken by FFT
    (:func:`lattice_transform`, :func:`lattice_wavenumbers`; docs/physics.md).
    K(k) = (E_s' |k| / 2) A with A = sqrt3 L^2 / 2 the node's area, so that
    (1/2) sum_i w_i (K w)_i is the half-space's energy."""

    #: the lag of the explicit part: ``every h max|R|`` at most this (see ``every``)
    LAG = 0.2
    #: conjugate-gradient steps of the free surface per solve
    CG_STEPS = 3

    def __init__(self, substrate: HalfSpaceSubstrate, nx: int, ny: int):
        self.substrate, self.nx, self.ny = substrate, nx, ny
        self.w = np.zeros((ny, nx))
        self._spacing = None

    def _kernel(self, spacing: float) -> None:
        if self._spacing == spacing:
            return
        k = lattice_wavenumbers(self.nx, self.ny, spacing)
        self.K = self.substrate.plane_strain_modulus * k / 2 * (math.sqrt(3.0) * spacing * spacing / 2)
        self.K0 = float(self.K.mean())
        self.K_max = float(self.K.max())
        self.R_max = float(np.abs(self.K - self.K0).max())
        self._spacing = spacing

    def self_stiffness(self, spacing: float) -> float:
        """K_0, the diagonal of the real-space operator (the step takes it implicitly)."""
        self._kernel(spacing)
        return self.K0

    def every(self, h: float, spacing: float) -> int:
        """Steps between solves: the substrate's ``every``, or the most with
        ``every h max|R| <= LAG`` (h = dtau / k_s), 1 to 200."""
        if self.substrate.every is not None:
            return self.substrate.every
        self._kernel(spacing)
        return int(min(200, max(1, self.LAG // (h * self.R_max))))

    def apply(self, w: np.ndarray, spacing: float) -> np.ndarray:
        """K w: the half-space's restoring force per node (minus the force on the film)."""
        self._kernel(spacing)
        spectrum = lattice_transform(w)
        spectrum *= self.K
        return lattice_transform(spectrum, inverse=True)

    def surface(self, z: np.ndarray, status: np.ndarray) -> np.ndarray:
        """w with the attached (and clamped) nodes' heights ``z`` (ny, nx) in place."""
        w = self.w.copy()
        held = status != DETACHED
        w[held] = z[held]
        return w

    def solve(self, z: np.ndarray, status: np.ndarray, spacing: float) -> tuple[np.ndarray, np.ndarray]:
        """Relax the free surface and return the step's fields: (the explicit part of the
        half-space's force on attached nodes, ``-(K w) + K_0 w``; the surface's height under
        detached nodes, their floor).  The free surface takes ``CG_STEPS`` conjugate-gradient
        steps on its energy at the attached film's heights, from where it was, and is then
        put back under the film where it rose above it."""
        w = self.surface(z, status)
        free = status == DETACHED
        if free.any():
            self._relax_free(w, free, spacing)
            w[free] = np.minimum(w[free], z[free])
        self.w = w
        Kw = self.apply(w, spacing)
        force = np.where(free, 0.0, self.K0 * w - Kw)
        return force, np.where(free, w, 0.0)

    def _relax_free(self, w: np.ndarray, free: np.ndarray, spacing: float) -> None:
        """CG_STEPS steps of conjugate gradients on (1/2) w K w over the free nodes' w, in place
        (the energy's Hessian there is K restricted to them: positive, so each step lowers it)."""
        r = -self.apply(w, spacing)[free]
        p = r.copy()
        rr = float(r @ r)
        scale = self.K_max * max(float(np.abs(w).max()), 1e-30)
        for _ in range(self.CG_STEPS):
            if rr <= (1e-12 * scale) ** 2:
                break
            full = np.zeros_like(w)
            full[free] = p
            Ap = self.apply(full, spacing)[free]
            alpha = rr / float(p @ Ap)
            w[free] += alpha * p
            r -= alpha * Ap
            rr, previous = float(r @ r), rr
            p = r + (rr / previous) * p

    def force(self, z, status, spacing) -> np.ndarray:
        """The half-space's force on the film's nodes (0 on detached nodes: the surface under
        them is free)."""
        return np.where(status == DETACHED, 0.0, -self.apply(self.surface(z, status), spacing))

    def energy(self, z, status, spacing) -> np.ndarray:
        """(1/2) w_i (K w)_i per node: the half-space's stored energy, node by node."""
        w = self.surface(z, status)
        return 0.5 * w * self.apply(w, spacing)


def lattice_transform(a: np.ndarray, inverse: bool = False) -> np.ndarray:
    """The discrete Fourier transform of node values ``a`` (ny, nx) of the triangular
    lattice (odd rows half a spacing to the right): the row transforms of odd rows are
    turned by exp(-i pi m / nx) (m the signed row frequency) before the column transform,
    so that entry (n, m) is the amplitude of the box's wavevector (2 pi m / Lx, 2 pi n / Ly)
    (:func:`lattice_wavenumbers`).  ``inverse``: back to real node values.  On the
    threads the step uses (scipy.fft's ``workers``): each 1D transform is one thread's,
    so the result is the same for any thread count."""
    from scipy import fft

    from . import backend

    workers = backend.config().threads or backend.available_cores()
    nx = a.shape[1]
    turn = np.exp(-1j * np.pi * np.fft.fftfreq(nx, 1.0 / nx) / nx)
    if not inverse:
        rows = fft.fft(a, axis=1, workers=workers)
        rows[1::2] *= turn
        return fft.fft(rows, axis=0, workers=workers, overwrite_x=True)
    rows = fft.ifft(a, axis=0, workers=workers)
    rows[1::2] *= turn.conj()
    return fft.ifft(rows, axis=1, workers=workers, overwrite_x=True).real


def lattice_wavenumbers(nx: int, ny: int, spacing: float) -> np.ndarray:
    """|k| (ny, nx) of each entry of :func:`lattice_transform`: the box's wavevector
    (2 pi m / Lx, 2 pi n / Ly), m and n signed, at its shortest image in the lattice's
    reciprocal lattice (b1 = (2 pi / L)(1, -1/sqrt3), b2 = (2 pi / L)(0, 2/sqrt3))."""
    L = spacing
    m = np.fft.fftfreq(nx, 1.0 / nx)[None, :]
    n = np.fft.fftfreq(ny, 1.0 / ny)[:, None]
    kx, ky = 2 * np.pi * m / (nx * L), 2 * np.pi * n / (ny * L * math.sqrt(3.0) / 2)
    b1 = 2 * np.pi / L * np.array([1.0, -1.0 / math.sqrt(3.0)])
    b2 = 2 * np.pi / L * np.array([0.0, 2.0 / math.sqrt(3.0)])
    best = np.full((ny, nx), np.inf)
    for a in range(-2, 3):
        for b in range(-2, 3):
            g = a * b1 + b * b2
            best = np.minimum(best, np.hypot(kx - g[0], ky - g[1]))
    return best


#: the rigid substrate (it has no constants: one value serves every simulation)
RIGID = RigidSubstrate()


def substrate_of(substrate) -> RigidSubstrate:
    """The substrate of Simulation's ``substrate`` argument: None is the paper's rigid one."""
    if substrate is None:
        return RIGID
    if not isinstance(substrate, RigidSubstrate):
        raise TypeError(f"substrate must be a taichi_film.model.substrate substrate (RigidSubstrate, "
                        f"WinklerSubstrate, HalfSpaceSubstrate), not {type(substrate).__name__}")
    return substrate
