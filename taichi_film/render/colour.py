"""Height maps of the film as RGB images of the rectangular periodic box.

Heights live on the nodes of the triangular lattice; every pixel takes the linear
interpolation over the lattice triangle that contains it, so there are no gaps or
stripes between the offset rows.  Between rows j and j+1 the coordinate
``xi = x/a - s_j - t (s_{j+1} - s_j)`` (``s_j = (j % 2)/2`` the row's offset, ``t``
the fraction of the way up) maps the strip to a row of unit squares with the
nodes at their corners; even strips split the squares along the anti-diagonal,
odd strips along the diagonal, which are exactly the lattice's triangles.

Colours: a perceptually uniform colour map of height in l0 over a fixed range;
attached nodes are drawn white, as in the paper (a pixel is white where the nearest
node of its triangle is attached); optional hill-shading.
"""
from __future__ import annotations

import functools
import math

import numpy as np

__all__ = ["LatticeRaster", "colourise", "WHITE"]

WHITE = np.array([255, 255, 255], dtype=np.uint8)
#: the grey of an attached node where a backdrop (a substrate map) is 0
BACKDROP_GREY = 205
#: the grey of the lowest point of the attached film's relief (colourise's ``relief``)
RELIEF_GREY = 70
SQRT3_2 = math.sqrt(3.0) / 2.0


class LatticeRaster:
    """Precomputed pixel -> (three nodes, three weights) of an nx x ny periodic lattice.

    The image is ``width = nx * pixels_per_node`` pixels wide and as tall as the box's
    aspect ratio gives, both rounded to even numbers (H.264 needs even sizes).  Row 0
    of the image is the top of the box (y = Ly).
    """

    def __init__(self, nx: int, ny: int, pixels_per_node: float = 2.0):
        if not pixels_per_node >= 2:
            raise ValueError(f"pixels_per_node={pixels_per_node!r} is out of range: at least 2")
        self.nx, self.ny = nx, ny
        width = int(round(nx * pixels_per_node))
        height = int(round(ny * SQRT3_2 * pixels_per_node))
        self.width, self.height = width + width % 2, height + height % 2
        # pixel centres in lattice units (a = 1): x in [0, nx), v = y / row spacing in [0, ny)
        x = (np.arange(self.width) + 0.5) * nx / self.width
        v = (np.arange(self.height)[::-1] + 0.5) * ny / self.height
        X, V = np.meshgrid(x, v)
        j = np.floor(V).astype(np.int64)
        t = V - j
        s0 = 0.5 * (j % 2)
        s1 = 0.5 * ((j + 1) % 2)
        xi = X - s0 - t * (s1 - s0)
        i = np.floor(xi).astype(np.int64)
        f = xi - i
        j0, j1 = j % ny, (j + 1) % ny
        i0, i1 = i % nx, (i + 1) % nx
        n00, n10, n01, n11 = j0 * nx + i0, j0 * nx + i1, j1 * nx + i0, j1 * nx + i1
        even = (j % 2) == 0
        lower = np.where(even, f + t <= 1.0, f >= t)
        # even strips: triangles (00, 10, 01) and (10, 11, 01); odd: (00, 10, 11) and (00, 11, 01)
        nodes = np.empty((3,) + X.shape, dtype=np.int64)
        weights = np.empty((3,) + X.shape)
        for mask, (a, b, c), (wa, wb, wc) in [
            (even & lower, (n00, n10, n01), (1 - f - t, f, t)),
            (even & ~lower, (n10, n11, n01), (1 - t, f + t - 1, 1 - f)),
            (~even & lower, (n00, n10, n11), (1 - f, f - t, t)),
            (~even & ~lower, (n00, n11, n01), (1 - t, f, t - f)),
        ]:
            for k, (node, w) in enumerate([(a, wa), (b, wb), (c, wc)]):
                nodes[k][mask] = node[mask]
                weights[k][mask] = w[mask]
        self.nodes = nodes.reshape(3, -1)
        self.weights = weights.reshape(3, -1)
        # the vertex of largest weight: where a pixel takes a node's discrete state
        self.nearest = np.take_along_axis(self.nodes, np.argmax(self.weights, axis=0)[None], axis=0)[0]

    @property
    def shape(self) -> tuple[int, int]:
        return self.height, self.width

    def interpolate(self, values: np.ndarray) -> np.ndarray:
        """Node values (ny*nx,) to a (height, width) image, linear over the triangles."""
        values = np.asarray(values, dtype=np.float64).ravel()
        if values.size != self.nx * self.ny:
            raise ValueError(f"{values.size} values do not fit a {self.nx} x {self.ny} lattice")
        w, n = self.weights, self.nodes
        image = w[0] * values[n[0]] + w[1] * values[n[1]] + w[2] * values[n[2]]
        return image.reshape(self.shape)


@functools.lru_cache(maxsize=16)
def _lut(cmap) -> np.ndarray:
    """256 RGB entries of a colour map (a name or a matplotlib Colormap)."""
    import matplotlib

    cmap = matplotlib.colormaps[cmap] if isinstance(cmap, str) else cmap
    return cmap(np.linspace(0.0, 1.0, 256), bytes=True)[:, :3]


def colourise(raster: LatticeRaster, heights: np.ndarray, attached: np.ndarray | None,
              z_range: tuple[float, float], cmap="viridis", shade: float = 0.0,
              backdrop: np.ndarray | None = None, relief: tuple[float, float] | None = None) -> np.ndarray:
    """RGB image (height, width, 3) uint8 of node heights, white where attached.

    ``z_range`` fixes the colour scale (heights in l0; outside it the end colours);
    ``shade`` in [0, 1] mixes in a hill-shading from the north-west; ``backdrop`` (per
    node, in [0, 1], e.g. a substrate map) draws the attached film in faint greys
    instead of white: 1 is white, 0 is ``BACKDROP_GREY``; ``relief`` (lo, hi), on a
    compliant substrate, draws the attached film in greys of its own height instead (its
    wrinkles: lo is ``RELIEF_GREY``, hi white), shaded as the rest.
    """
    lo, hi = map(float, z_range)
    if not hi > lo:
        raise ValueError(f"z_range={z_range!r} is out of range: needs low < high")
    if not 0.0 <= shade <= 1.0:
        raise ValueError(f"shade={shade!r} is out of range: 0 <= shade <= 1")
    z = raster.interpolate(heights)
    index = np.clip((z - lo) * (255.0 / (hi - lo)), 0, 255).astype(np.uint8)
    rgb = np.take(_lut(cmap if isinstance(cmap, str) else cmap), index, axis=0)  # 1 ms; lut[index] took 3.6
    if shade > 0:
        # Lambertian light from the north-west, 45 degrees up; slopes per lattice unit
        gy, gx = np.gradient(z.astype(np.float32) * np.float32(raster.width / raster.nx))
        light = (gx - gy + np.float32(1.0)) / np.sqrt(np.float32(3.0) * (1 + gx * gx + gy * gy))
        factor = np.float32(1.0 - shade) + np.float32(1.25 * shade) * np.clip(light, 0.0, 1.0)
        rgb = np.minimum(rgb * factor[..., None], 255).astype(np.uint8)
    if attached is not None:
        # each pixel shows the state of its nearest node
        white = np.asarray(attached, dtype=bool).ravel()[raster.nearest].reshape(raster.shape)
        if relief is not None:
            r_lo, r_hi = map(float, relief)
            if not r_hi > r_lo:
                raise ValueError(f"relief={relief!r} is out of range: needs low < high")
            level = RELIEF_GREY + (255 - RELIEF_GREY) * np.clip((z[white] - r_lo) / (r_hi - r_lo), 0, 1)
            if shade > 0:
                level = level * factor[white]
            rgb[white] = np.minimum(np.rint(level), 255).astype(np.uint8)[:, None]
        elif backdrop is None:
            np.copyto(rgb, WHITE, where=white[..., None])  # 3.7 ms at 520 x 600; rgb[white] = WHITE took 6.3
        else:
            b = np.clip(np.asarray(backdrop, dtype=np.float32).ravel()[raster.nearest].reshape(raster.shape), 0, 1)
            grey = np.rint(BACKDROP_GREY + (255 - BACKDROP_GREY) * b[white]).astype(np.uint8)
            rgb[white] = grey[:, None]
    return rgb
