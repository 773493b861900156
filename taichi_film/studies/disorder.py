r"""A disordered interface: a random adhesion field and random pre-existing defects.

**The field.**  g(x) is a stationary Gaussian random field on the periodic box, of zero
mean, unit variance and covariance

    <g(x) g(x + r)> = exp(-|r|^2 / (2 xi^2))          (xi: the correlation length, in l0)

made by filtering white noise on a periodic rectangular grid of half a lattice constant
(FFT, spectrum proportional to exp(-k^2 xi^2 / 2), normalised by its own discrete
variance, so one realisation is not forced to unit variance) and read at the anchors by
periodic bilinear interpolation.  Each disordered quantity q (f_max, k_h, Gamma; one field
for all of them: a weak spot is weak in every way) becomes q x factor(g), with

    lognormal (default):  factor = exp(s_ln g - s_ln^2 / 2),  s_ln^2 = ln(1 + s^2)
    normal:               factor = 1 + s g      (a run refuses a spread that makes it negative)

so that the factor's mean is 1 and its relative standard deviation is the ``spread`` s.

**Defects.**  Detached seeds like the scene's (``Seed``: a rectangle with a bump), a
Poisson number of mean ``defects`` x the box's area, centred uniformly, with lengths
uniform in ``defect_size`` (l0), widths a third of the length, angles uniform.

Both are drawn from the run's random seed (a stream apart from the seed blister's noise),
so a run is reproduced by its seed.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

__all__ = ["Disorder", "gaussian_field", "factors", "defect_seeds", "disorder_arrays", "rng_of", "QUANTITIES"]

#: the quantities a disorder may act on
QUANTITIES = ("f_max", "k_h", "gamma")
#: the largest relative spread, the largest density of defects (per l0^2), defect lengths (l0)
MAX_SPREAD = 2.0
MAX_DENSITY = 0.01
DEFECT_LENGTHS = (2.0, 100.0)


def _number(name, value, lo, hi, lo_open=False) -> float:
    ok = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value) \
        and (value > lo if lo_open else value >= lo) and value <= hi
    if not ok:
        raise ValueError(f"{name}={value!r} is out of range: {lo:g} {'<' if lo_open else '<='} {name} <= {hi:g}")
    return float(value)


@dataclass(frozen=True)
class Disorder:
    """The disorder of a run (the module docstring): ``spread`` the relative standard
    deviation of each quantity in ``on``, ``length`` the correlation length xi (l0),
    ``distribution`` lognormal or normal; ``defects`` their density (per l0^2) and
    ``defect_size`` the range of their lengths (l0)."""

    spread: float = 0.0
    length: float = 5.0
    on: tuple = ("f_max",)
    distribution: str = "lognormal"
    defects: float = 0.0
    defect_size: tuple = (4.0, 10.0)

    def __post_init__(self):
        _number("spread", self.spread, 0.0, MAX_SPREAD)
        _number("length", self.length, 1.0, 1e4)  # below l0 the lattice cannot hold the field's variations
        on = self.on
        if isinstance(on, str) or not isinstance(on, (list, tuple)) or not on \
                or any(q not in QUANTITIES for q in on) or len(set(on)) != len(on):
            raise ValueError(f"on={on!r} is out of range: some of {', '.join(QUANTITIES)}, each once")
        object.__setattr__(self, "on", tuple(on))
        if self.distribution not in ("lognormal", "normal"):
            raise ValueError(f"distribution={self.distribution!r} is out of range: lognormal or normal")
        _number("defects", self.defects, 0.0, MAX_DENSITY)
        size = self.defect_size
        if isinstance(size, (str, bytes)) or not hasattr(size, "__len__") or len(size) != 2:
            raise ValueError(f"defect_size={size!r} is out of range: two lengths MIN MAX (l0)")
        lo = _number("defect_size MIN", size[0], *DEFECT_LENGTHS)
        hi = _number("defect_size MAX", size[1], *DEFECT_LENGTHS)
        if lo > hi:
            raise ValueError(f"defect_size={list(size)!r} is out of range: MIN <= MAX")
        object.__setattr__(self, "defect_size", (lo, hi))

    @property
    def active(self) -> bool:
        return self.spread > 0 or self.defects > 0

    def record(self) -> dict:
        return {**asdict(self), "on": list(self.on), "defect_size": list(self.defect_size)}


def rng_of(random_seed: int, stream: int = 0) -> np.random.Generator:
    """The disorder's generators (stream 0: the field, 1: the defects): the run's seed, in
    streams apart from the seed blister's noise."""
    return np.random.default_rng(np.random.SeedSequence([int(random_seed), 0xD150, int(stream)]))


def gaussian_field(anchors: np.ndarray, box, length: float, rng: np.random.Generator,
                   spacing: float = 1.0) -> np.ndarray:
    """g at each anchor (shape (n,)): the periodic Gaussian field of the module docstring."""
    lx, ly = (float(b) for b in box)
    h = 0.5 * spacing
    mx, my = max(8, int(math.ceil(lx / h))), max(8, int(math.ceil(ly / h)))
    kx = 2.0 * math.pi * np.fft.fftfreq(mx, d=lx / mx)
    ky = 2.0 * math.pi * np.fft.fftfreq(my, d=ly / my)
    spectrum = np.exp(-(kx[None, :] ** 2 + ky[:, None] ** 2) * length ** 2 / 2.0)
    noise = rng.standard_normal((my, mx))
    grid = np.fft.ifft2(np.fft.fft2(noise) * np.sqrt(spectrum)).real / math.sqrt(spectrum.mean())
    # periodic bilinear interpolation at the anchors
    fx = (np.asarray(anchors[:, 0]) / lx % 1.0) * mx
    fy = (np.asarray(anchors[:, 1]) / ly % 1.0) * my
    x0, y0 = np.floor(fx).astype(int), np.floor(fy).astype(int)
    tx, ty = fx - x0, fy - y0
    x0, y0 = x0 % mx, y0 % my
    x1, y1 = (x0 + 1) % mx, (y0 + 1) % my
    return ((1 - tx) * (1 - ty) * grid[y0, x0] + tx * (1 - ty) * grid[y0, x1]
            + (1 - tx) * ty * grid[y1, x0] + tx * ty * grid[y1, x1])


def factors(field: np.ndarray, spread: float, distribution: str = "lognormal") -> np.ndarray:
    """The factor each quantity is multiplied by (mean 1, relative spread ``spread``)."""
    if distribution == "lognormal":
        s2 = math.log1p(spread ** 2)
        return np.exp(math.sqrt(s2) * field - s2 / 2.0)
    return np.maximum(0.0, 1.0 + spread * field)


def defect_seeds(disorder: Disorder, box, rng: np.random.Generator, template=None) -> list:
    """The defects: a Poisson number of :class:`~taichi_film.studies.protocol.Seed` (its
    height and noise those of ``template``, the scene's seed, where given)."""
    from .protocol import Seed

    if disorder.defects <= 0:
        return []
    area = float(box[0]) * float(box[1])
    count = int(rng.poisson(disorder.defects * area))
    lo, hi = disorder.defect_size
    extra = {} if template is None else {"height": template.height, "noise": template.noise}
    out = []
    for _ in range(count):
        length = float(rng.uniform(lo, hi))
        out.append(Seed(length=length, width=length / 3.0, angle=float(rng.uniform(0.0, math.pi)),
                        centre=(float(rng.random()), float(rng.random())), **extra))
    return out


def disorder_arrays(disorder: Disorder, anchors: np.ndarray, box, base: dict, rng: np.random.Generator,
                    spacing: float = 1.0) -> dict:
    """Each quantity of ``disorder.on`` per node: ``base[q]`` (a number or an array per
    node) times the factor field; {} without a spread."""
    if disorder.spread <= 0:
        return {}
    f = factors(gaussian_field(anchors, box, disorder.length, rng, spacing), disorder.spread, disorder.distribution)
    return {q: np.asarray(base[q], dtype=float) * f for q in disorder.on}
