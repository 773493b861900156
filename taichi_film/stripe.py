r"""The stripe of the paper's Sec. II: its Euler threshold on the lattice.

A detached stripe of n rows, clamped on both sides and periodic along its length,
stays flat under the mismatch strain eps until the Euler threshold

.. math:: \varepsilon_1 = \frac{4\pi^2 D}{w^2 B d} = \frac{3\pi^2 k_b}{k_s w^2},

which with ``w = (sqrt3/2) n l0`` is the paper's ``4 pi^2 k_b / (n^2 l0^2 k_s)``.
:func:`euler_threshold` finds the threshold of the *discrete* stripe exactly, by
linear stability of the flat state: with all bonds of length ``L = l0 (1 - eps)``
the height modes decouple from the in-plane ones, and the height Hessian is

    K(eps) = K_bend (l0/L)^2  -  k_s (l0/L - 1) K_graph

(the bending term's angles scale as z/L; a bond under tension T = k_s (L - l0)
stiffens heights by T/L; the Poisson term is quartic in z).  Both matrices are
measured once from the forces of the film, restricted to modes uniform along the
stripe, and eps1 is the strain at which the lowest eigenvalue of K crosses zero.
"""
from __future__ import annotations

import math

import numpy as np

from .integrators import stable_dtau
from .lattice import Stripe
from .params import Params

__all__ = ["euler_threshold", "effective_width", "euler_amplitude"]


def _row_hessian(sim, rows: range, terms: str, delta: float = 1e-4) -> np.ndarray:
    """Height Hessian per column, restricted to modes uniform along the stripe."""
    n = len(rows)
    K = np.zeros((n, n))
    nx = sim.nx
    base = np.zeros((sim.nodes, 3))
    for col, r in enumerate(rows):
        f = []
        for sign in (1.0, -1.0):
            u = base.copy()
            u[r * nx:(r + 1) * nx, 2] = sign * delta
            sim.set_displacements(u)
            f.append(sim.forces(terms)[:, 2].reshape(sim.ny, nx)[list(rows)].mean(axis=1))
        K[:, col] = -(f[0] - f[1]) / (2 * delta)
    sim.set_displacements(base)
    return 0.5 * (K + K.T)


def euler_threshold(params: Params, rows: int) -> float:
    """The Euler threshold eps1 of a clamped stripe of ``rows`` rows on the lattice
    (linear stability of the flat state; only k_s, k_b and l0 enter)."""
    from .simulation import Simulation  # late import: simulation imports this package's core

    probe = 0.01
    p = Params(k_s=params.k_s, k_b=params.k_b, l0=params.l0, eps=probe)
    p = p.replace(dtau=0.5 * stable_dtau(p))
    # clamped rows beyond the first two change nothing; rounding the box up to a
    # multiple of 16 rows lets thresholds of several widths share compiled kernels
    geometry = Stripe(length=4, rows=rows, ny=16 * math.ceil((rows + 4) / 16))
    band = range(geometry.first_row, geometry.first_row + rows)
    with Simulation(p, geometry, precision="f64") as sim:
        K_bend = _row_hessian(sim, band, "bending")
        K_stretch = _row_hessian(sim, band, "stretching")
    # scale the probe's matrices to another strain: bending ~ 1/L^2, stretching ~ (l0/L - 1)
    tension0 = 1.0 / (1.0 - probe) - 1.0

    def lowest(eps: float) -> float:
        K = K_bend * ((1.0 - probe) / (1.0 - eps)) ** 2 + K_stretch * ((1.0 / (1.0 - eps) - 1.0) / tension0)
        return float(np.linalg.eigvalsh(K)[0])

    lo, hi = 0.0, 0.5
    if lowest(hi) > 0:
        raise ValueError(f"rows={rows}: no Euler threshold below eps = {hi}")
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if lowest(mid) > 0 else (lo, mid)
    return 0.5 * (lo + hi)


def effective_width(params: Params, eps1: float) -> float:
    """The width w that makes the continuum formula eps1 = 3 pi^2 k_b/(k_s w^2) exact."""
    return math.sqrt(3.0 * math.pi ** 2 * params.k_b / (params.k_s * eps1))


def euler_amplitude(params: Params, width: float, eps1: float) -> float:
    """Height of the Euler column just above threshold, small slopes, equibiaxial load:
    ``A = (2 w / pi) sqrt((1 + nu)(eps - eps1))`` (0 below threshold)."""
    excess = max(params.eps - eps1, 0.0)
    return 2.0 * width / math.pi * math.sqrt((1.0 + params.poisson_ratio) * excess)
