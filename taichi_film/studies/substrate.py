"""Patterned substrates: a greyscale image or a 2D array drawn onto the lattice as
per-node f_max and k_h, and Gamma under the cohesive law.

The map covers the periodic box: pixel (0, 0) is its top-left corner (largest y), and
each node takes the map's value at its anchor, by ``nearest`` pixel or ``bilinear``
interpolation between the four pixel centres around it (clamped at the edges).  A value
v in [0, 1] (a PNG's grey level / 255, or an .npy array's entry) becomes
``lo + v (hi - lo)`` of each range given.  f_max is set when stage 2 starts (stage 1
runs at f_max = infinity, as always); k_h and Gamma (``--adhesion cohesive`` only: the
toughness Gamma_I per node, the other modes in the law's proportion) from the start.
"""
from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

__all__ = ["SubstrateMap", "read_map", "resample", "RESAMPLING"]

RESAMPLING = ("nearest", "bilinear")
#: the largest Gamma a map may give, units of k_s (the law's f32 update keeps its digits)
MAX_GAMMA = 1e6
#: the largest map read, in pixels
MAX_PIXELS = 1 << 24


def read_map(path) -> np.ndarray:
    """The map's values in [0, 1], shape (rows, columns); ValueError naming the file otherwise."""
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"--substrate-map {str(path)!r}: cannot read it (no such file)")
    try:
        if path.suffix.lower() == ".npy":
            values = np.load(path, allow_pickle=False)
            scale = 1.0
        else:
            import imageio.v2 as imageio

            values = imageio.imread(path)
            scale = 255.0 if values.dtype == np.uint8 else 65535.0 if values.dtype == np.uint16 else 1.0
    except (OSError, ValueError, SyntaxError) as exc:
        raise ValueError(f"--substrate-map {str(path)!r}: cannot read it ({type(exc).__name__}: {exc})") from None
    if values.ndim == 3:
        raise ValueError(f"--substrate-map {str(path)!r} is a colour image ({values.shape[2]} channels): "
                         "give a greyscale one")
    if values.ndim != 2 or min(values.shape) < 1:
        raise ValueError(f"--substrate-map {str(path)!r} has shape {values.shape}: a 2D map is needed")
    if values.size > MAX_PIXELS:
        raise ValueError(f"--substrate-map {str(path)!r} has {values.size:,} pixels; at most {MAX_PIXELS:,}")
    if not np.issubdtype(values.dtype, np.number):
        raise ValueError(f"--substrate-map {str(path)!r} holds {values.dtype}, not numbers")
    values = values.astype(np.float64) / scale
    if not np.isfinite(values).all() or values.min() < 0 or values.max() > 1:
        raise ValueError(f"--substrate-map {str(path)!r}: its values must be finite and in [0, 1] "
                         f"(found {np.nanmin(values):g} .. {np.nanmax(values):g})")
    return values


def resample(values: np.ndarray, anchors: np.ndarray, box, method: str = "bilinear") -> np.ndarray:
    """The map at each anchor (nodes, 2) of the periodic ``box``: (nodes,) values."""
    if method not in RESAMPLING:
        raise ValueError(f"resample={method!r} is not known; allowed: {', '.join(RESAMPLING)}")
    rows, cols = values.shape
    u = anchors[:, 0] / box[0] * cols - 0.5             # column coordinate of pixel centres
    v = (1.0 - anchors[:, 1] / box[1]) * rows - 0.5     # row coordinate, row 0 at the top
    if method == "nearest":
        return values[np.clip(np.rint(v), 0, rows - 1).astype(int), np.clip(np.rint(u), 0, cols - 1).astype(int)]
    u, v = np.clip(u, 0, cols - 1), np.clip(v, 0, rows - 1)
    c0, r0 = np.floor(u).astype(int), np.floor(v).astype(int)
    c1, r1 = np.minimum(c0 + 1, cols - 1), np.minimum(r0 + 1, rows - 1)
    fu, fv = u - c0, v - r0
    return ((1 - fv) * ((1 - fu) * values[r0, c0] + fu * values[r0, c1])
            + fv * ((1 - fu) * values[r1, c0] + fu * values[r1, c1]))


def _range(name: str, pair) -> tuple[float, float] | None:
    if pair is None:
        return None
    try:
        if isinstance(pair, str) or any(isinstance(x, (bool, str)) for x in pair):
            raise TypeError
        lo, hi = (float(x) for x in pair)
    except (TypeError, ValueError):
        raise ValueError(f"{name}={pair!r} must be two numbers LO HI") from None
    if name == "gamma":
        if not (math.isfinite(lo) and math.isfinite(hi) and 0 < lo <= MAX_GAMMA and 0 < hi <= MAX_GAMMA):
            raise ValueError(f"gamma={pair!r} is out of range: two numbers in (0, {MAX_GAMMA:g}] "
                             "(Gamma_I, units of k_s)")
        return lo, hi
    if not (math.isfinite(lo) and lo >= 0 and (math.isfinite(hi) or name == "f_max") and hi >= 0):
        raise ValueError(f"{name}={pair!r} is out of range: two numbers >= 0"
                         + (" (f_max may be inf)" if name == "f_max" else ""))
    return lo, hi


def _between(lo: float, hi: float, v: np.ndarray) -> np.ndarray:
    """lo where the map is 0, hi where it is 1, linear between; an infinite end (f_max = inf,
    never detaches) is taken wherever the map is above 0 (lo + v (inf - lo)), lo where it is 0 (0 x inf would be nan)."""
    if math.isinf(hi):
        return np.where(v > 0, math.inf, lo)  # lo is finite (_range)
    return lo + v * (hi - lo)


@dataclass(frozen=True)
class SubstrateMap:
    """A map file and the ranges its values span; ``on(anchors, box)`` gives the per-node arrays."""

    file: str
    f_max: tuple | None = None
    k_h: tuple | None = None
    resample: str = "bilinear"
    gamma: tuple | None = None

    def __post_init__(self):
        for name in ("f_max", "k_h", "gamma"):
            object.__setattr__(self, name, _range(name, getattr(self, name)))
        if self.f_max is None and self.k_h is None and self.gamma is None:
            raise ValueError("a substrate map needs an f_max range, a k_h range or a gamma range")
        if self.resample not in RESAMPLING:
            raise ValueError(f"resample={self.resample!r} is not known; allowed: {', '.join(RESAMPLING)}")

    def values(self, anchors: np.ndarray, box) -> np.ndarray:
        return resample(read_map(self.file), anchors, box, self.resample)

    def arrays(self, anchors: np.ndarray, box) -> dict:
        """{"f_max": (nodes,), "k_h": (nodes,), "gamma": (nodes,)} for the ranges given."""
        v = self.values(anchors, box)
        return {name: _between(lo, hi, v) for name, rng in (("f_max", self.f_max), ("k_h", self.k_h),
                                                            ("gamma", self.gamma))
                if rng is not None for lo, hi in [rng]}

    def record(self) -> dict:
        digest = hashlib.sha256(Path(self.file).read_bytes()).hexdigest()
        return {"file": str(self.file), "sha256": digest, "f_max": self.f_max, "k_h": self.k_h,
                **({"gamma": self.gamma} if self.gamma is not None else {}), "resample": self.resample,
                "shape": list(read_map(self.file).shape)}
