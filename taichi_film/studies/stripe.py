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
from dataclasses import dataclass

import numpy as np

from ..model.integrators import stable_dtau
from ..model.lattice import Stripe
from ..model.params import Params

__all__ = ["deep_valleys", "stripe_params", "resolve_eps1", "euler_threshold", "effective_width", "euler_amplitude", "PATTERNS", "PatternMeasures",
           "PatternThresholds", "pattern_measures", "classify_pattern", "stripe_band", "relax_stripe"]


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
    from ..model.simulation import Simulation  # late import: simulation imports this package's core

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


# ----------------------------------------------------------------------------- patterns
#: The classes of Fig. 2, in the order of the paper's description.
PATTERNS = ("flat", "euler", "undulating", "varicose", "varicose_deep")


@dataclass(frozen=True)
class PatternMeasures:
    """Measures of a relaxed stripe's height field h(row, column) over its detached rows.

    amplitude     the highest point (l0)
    asymmetry     rms over the columns of the height centroid's offset from the stripe
                  axis, in units of the stripe width: 0 for a mirror-symmetric pattern
                  (Euler column, varicose), large for the undulating wrinkle
    modulation    (highest - lowest) / highest of the crest height along the stripe
    valley_ratio  lowest crest / highest crest: near 0 where the crest nearly touches
                  the substrate (deep valleys)
    """

    amplitude: float
    asymmetry: float
    modulation: float
    valley_ratio: float


@dataclass(frozen=True)
class PatternThresholds:
    """Where the classifier draws its lines (documented defaults)."""

    flat: float = 0.05          # amplitude below this (l0): flat
    asymmetric: float = 0.02    # asymmetry above this: undulating
    modulated: float = 0.05     # modulation below this: Euler column
    deep: float = 0.3           # valley_ratio below this: varicose with deep valleys


def pattern_measures(heights: np.ndarray) -> PatternMeasures:
    """Measures of the detached band's heights, shape (rows, length)."""
    h = np.clip(np.asarray(heights, dtype=np.float64), 0.0, None)
    rows = h.shape[0]
    y = (np.arange(rows) - (rows - 1) / 2)[:, None]
    amplitude = float(h.max()) if h.size else 0.0
    if amplitude <= 0:
        return PatternMeasures(0.0, 0.0, 0.0, 1.0)
    weight = h.sum(axis=0)
    centroid = (y * h).sum(axis=0) / np.where(weight > 0, weight, 1.0)
    asymmetry = float(np.sqrt(np.mean(centroid ** 2)) / rows)
    crest = h.max(axis=0)
    return PatternMeasures(amplitude=amplitude, asymmetry=asymmetry,
                           modulation=float((crest.max() - crest.min()) / crest.max()),
                           valley_ratio=float(crest.min() / crest.max()))


def deep_valleys(heights: np.ndarray, deep: float = PatternThresholds.deep) -> int:
    """The number of deep valleys along a stripe: runs of columns (periodic along the
    stripe) whose crest is below ``deep`` of the highest crest, as the classifier's
    varicose_deep (heights of the detached band, shape (rows, length))."""
    crest = np.clip(np.asarray(heights, dtype=np.float64), 0.0, None).max(axis=0)
    if crest.size == 0 or crest.max() <= 0:
        return 0
    low = crest < deep * crest.max()
    if low.all():
        return 1
    return int(np.count_nonzero(low & ~np.roll(low, 1)))  # the first column of each run


def classify_pattern(measures: PatternMeasures, thresholds: PatternThresholds = PatternThresholds()) -> str:
    """One of PATTERNS for the measures of a relaxed stripe."""
    t = thresholds
    if measures.amplitude < t.flat:
        return "flat"
    if measures.asymmetry > t.asymmetric:
        return "undulating"
    if measures.modulation < t.modulated:
        return "euler"
    if measures.valley_ratio < t.deep:
        return "varicose_deep"
    return "varicose"


def stripe_params(nu: float, eps: float, k_b: float = 0.05) -> Params:
    """Parameters of the stripe study: k_nu from nu (eq. 2), a stable step."""
    p = Params.from_poisson_ratio(nu, k_b=k_b, f_max=float("inf"), k_h=0.0, eps=eps, dtau=0.1)
    return p.replace(dtau=0.9 * stable_dtau(p))


def resolve_eps1(choice: str, rows: int, k_b: float = 0.05) -> float:
    """eps1 of ``rows`` rows: "lattice" (the discrete stripe's threshold, measured),
    "paper" (4 pi^2 k_b / n^2), or a number."""
    if choice == "lattice":
        return euler_threshold(Params(k_b=k_b), rows)
    if choice == "paper":
        return Params(k_b=k_b).euler_strain(rows)
    value = float(choice)
    if not 0 < value < 1:
        raise ValueError(f"--eps1={choice!r} is out of range: 'lattice', 'paper' or a number in (0, 1)")
    return value


def stripe_band(sim) -> np.ndarray:
    """Heights of a stripe simulation's detached rows, shape (rows, length)."""
    g = sim.geometry
    return sim.heights()[g.first_row:g.first_row + g.rows]


def _perturbed_column(sim, geometry, bump, noise, rng):
    """An Euler-like column of height ``bump``, shifted sideways and modulated in
    height along the stripe by random long waves (eight wavelengths, relative size
    ``noise``), so that both the symmetric and the antisymmetric secondary modes are
    seeded."""
    length, rows = geometry.length, geometry.rows
    index = np.arange(sim.nodes)
    x = (index % length) / length
    r = (index // length - geometry.first_row + 0.5) / rows
    waves = np.arange(1, 9)
    shift = noise * (rng.standard_normal(8) @ np.sin(2 * np.pi * np.outer(waves, x) + rng.uniform(0, 2 * np.pi, (8, 1))))
    swell = noise * (rng.standard_normal(8) @ np.cos(2 * np.pi * np.outer(waves, x) + rng.uniform(0, 2 * np.pi, (8, 1))))
    profile = np.sin(np.pi * np.clip(r + shift, 0, 1)) ** 2 * (1 + swell)
    u = np.zeros((sim.nodes, 3))
    free = sim.detached()
    u[free, 2] = np.maximum(bump * profile[free], 0)
    return u


def relax_stripe(params: Params, rows: int = 24, length: int = 200, start=None, seed: int = 0,
                 bump: float = 0.5, noise: float = 0.05, ftol: float = 1e-7, max_steps: int = 400_000,
                 precision: str = "f64"):
    """Relax a stripe with FIRE from ``start`` (displacements) or from an Euler-like bump
    of ``bump`` l0 with a seeded random long-wave perturbation of relative size
    ``noise`` (see :func:`_perturbed_column`).

    Returns (displacements, heights of the band, measures, class, iterations, largest force).
    """
    from ..model.simulation import Simulation

    geometry = Stripe(length=length, rows=rows)
    with Simulation(params, geometry, precision=precision) as sim:
        if start is None:
            u = _perturbed_column(sim, geometry, bump, noise, np.random.default_rng(seed))
        else:
            u = np.asarray(start, dtype=float)
        sim.set_displacements(u)
        steps, fmax = sim.relax(ftol=ftol, max_steps=max_steps)
        band = stripe_band(sim)
        measures = pattern_measures(band)
        return sim.displacements(), band, measures, classify_pattern(measures), steps, fmax


def classify_point(nu: float, ratio: float, eps1: float, rows: int = 24, length: int = 200, seed: int = 0,
                   ftol: float = 1e-7, precision: str = "f64", keep_heights: bool = False) -> dict:
    """One point of the phase diagram: relax the stripe at (nu, eps/eps1) and classify it
    (the task of the sweep runner; returns a JSON-able dict).  ``keep_heights``: also the
    band's heights, shape (rows, length), under ``"_arrays"`` (the sweep saves them apart)."""
    import time
    from dataclasses import asdict

    start = time.perf_counter()
    params = stripe_params(nu, ratio * eps1)
    _, band, measures, pattern, steps, fmax = relax_stripe(params, rows=rows, length=length, seed=seed, ftol=ftol,
                                                           precision=precision)
    return {"nu": nu, "ratio": ratio, "eps": params.eps, "pattern": pattern, **asdict(measures),
            "iterations": steps, "max_force": fmax, "seconds": time.perf_counter() - start,
            **({"_arrays": {"heights": band.astype(np.float32)}} if keep_heights else {})}


#: a point's node count, from its arguments (the sweep sizes its pool by it: run_sweep's memory):
#: the stripe and its clamped rows, ``rows + 4`` rows (``Stripe``'s default box)
classify_point.nodes = lambda rows, length, **_: (rows + 5) * length
