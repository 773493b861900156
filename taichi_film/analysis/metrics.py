"""Measures of a delamination state: connected regions on the periodic triangular lattice.

Two nodes are connected when they are lattice neighbours (six per node, periodic in
both directions), so clusters that wrap around the box are counted once.  The
components are found by ``scipy.ndimage.label`` on the lattice sheared onto a square
grid (node (j, i) at column i - floor(j/2) mod nx, where its six bonds are six of the
eight grid neighbours), joined across the grid's edges (the periodic wrap) with
``scipy.sparse.csgraph.connected_components`` on the regions: 1.5 ms instead of 8 ms for
the graph of every bond at 300^2.
"""
from __future__ import annotations

import functools
import math
from dataclasses import asdict, dataclass

import numpy as np
from scipy import ndimage
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from ..model.lattice import neighbour_table

__all__ = ["label_regions", "region_sizes", "island_areas", "IslandStats", "island_stats", "grown_seeds",
           "first_growth", "StateMetrics",
           "state_metrics", "SkeletonStats", "skeleton_stats", "CordStats", "cord_stats"]


@functools.lru_cache(maxsize=8)
@functools.lru_cache(maxsize=8)
def _bonds(nx: int, ny: int) -> tuple[np.ndarray, np.ndarray]:
    """Each lattice bond once: the E, NE and NW neighbour of every node (read-only; kept,
    since a scene labels two masks of the same lattice at every metrics row)."""
    table = neighbour_table(nx, ny)
    src = np.repeat(np.arange(nx * ny), 3)
    dst = table[:, :3].ravel()
    src.flags.writeable = dst.flags.writeable = False
    return src, dst


#: The grid neighbours of the sheared lattice that are its bonds: (0, +-1), (+1, 0),
#: (+1, -1), (-1, 0), (-1, +1) in (row, column).
SHEARED_BONDS = np.array([[0, 1, 1], [1, 1, 1], [1, 1, 0]], dtype=bool)


@functools.lru_cache(maxsize=8)
def _sheared(nx: int, ny: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(each node's flat index on the sheared grid, and the two ends of every bond the grid
    does not join: those across its edges, the periodic wrap)."""
    j, i = np.divmod(np.arange(nx * ny), nx)
    column = (i - j // 2) % nx
    src, dst = _bonds(nx, ny)
    dj, dc = j[dst] - j[src], column[dst] - column[src]
    joined = (np.abs(dj) <= 1) & (np.abs(dc) <= 1) & (dj * dc != 1)
    out = (j * nx + column, src[~joined], dst[~joined])
    for a in out:
        a.flags.writeable = False
    return out


def label_regions(mask: np.ndarray, nx: int, ny: int) -> tuple[int, np.ndarray]:
    """Connected regions of the nodes where ``mask`` (shape (ny*nx,)) is true.

    Returns (count, labels) with labels[i] in 0..count-1 on the mask and -1 elsewhere,
    the regions numbered in the order of their first node.
    """
    mask = np.asarray(mask, dtype=bool).ravel()
    if mask.size != nx * ny:
        raise ValueError(f"mask of {mask.size} nodes does not fit a {nx} x {ny} lattice")
    labels = np.full(mask.size, -1, dtype=np.int64)
    idx = np.flatnonzero(mask)
    if idx.size == 0:
        return 0, labels
    where, src, dst = _sheared(nx, ny)
    grid = np.zeros(mask.size, dtype=bool)
    grid[where] = mask
    pieces, n = ndimage.label(grid.reshape(ny, nx), structure=SHEARED_BONDS)
    piece = pieces.ravel()[where].astype(np.int64) - 1  # -1 off the mask
    keep = mask[src] & mask[dst]
    joins = coo_matrix((np.ones(int(keep.sum()), dtype=np.int8), (piece[src[keep]], piece[dst[keep]])), shape=(n, n))
    count, region = connected_components(joins, directed=False)
    found = region[piece[idx]]
    _, first = np.unique(found, return_index=True)  # idx ascends: each region's first node
    number = np.empty(count, dtype=np.int64)
    number[np.argsort(first)] = np.arange(count)
    labels[idx] = number[found]
    return int(count), labels


def region_sizes(mask: np.ndarray, nx: int, ny: int) -> np.ndarray:
    """Sizes (in nodes) of the connected regions of ``mask``, largest first."""
    count, labels = label_regions(mask, nx, ny)
    if count == 0:
        return np.zeros(0, dtype=np.int64)
    return np.sort(np.bincount(labels[labels >= 0], minlength=count))[::-1]


def island_areas(attached: np.ndarray, nx: int, ny: int, spacing: float = 1.0, min_nodes: int = 1) -> np.ndarray:
    """The areas of the attached islands (the network's cells, the sectors of Fig. 8), in
    units of spacing^2, largest first: each island's nodes times a node's area
    sqrt(3)/2 spacing^2 (periodic, so an island across the box's edge is one).  Islands of
    fewer than ``min_nodes`` nodes are left out (single nodes left in a detached sheet)."""
    sizes = region_sizes(attached, nx, ny)
    return sizes[sizes >= min_nodes] * (math.sqrt(3.0) / 2.0 * spacing ** 2)


@dataclass(frozen=True)
class IslandStats:
    """The attached islands of at least ``min_nodes`` nodes: how many, their median and
    area-weighted mean area, and the cell size sqrt(median area) (lengths in spacing)."""

    count: int
    median_area: float
    weighted_area: float      # sum(a^2) / sum(a): the size of the cell a random attached node is in
    cell_size: float


def island_stats(attached: np.ndarray, nx: int, ny: int, spacing: float = 1.0, min_nodes: int = 10) -> IslandStats:
    """:func:`island_areas` summed up (NaNs where there is no island)."""
    a = island_areas(attached, nx, ny, spacing, min_nodes)
    if a.size == 0:
        return IslandStats(0, math.nan, math.nan, math.nan)
    median = float(np.median(a))
    return IslandStats(int(a.size), median, float(np.sum(a ** 2) / np.sum(a)), math.sqrt(median))


def grown_seeds(start: np.ndarray, final: np.ndarray, nx: int, ny: int, factor: float = 3.0) -> tuple[int, int]:
    """(how many of the detached regions of ``start`` grew, how many there were): a region
    grew when the detached region of ``final`` that holds it is at least ``factor`` times
    its size (two that grew into one count twice: each nucleated)."""
    count, labels = label_regions(start, nx, ny)
    if count == 0:
        return 0, 0
    _, after = label_regions(np.asarray(final, bool) | np.asarray(start, bool), nx, ny)
    sizes_after = np.bincount(after[after >= 0])
    first = np.full(count, -1)
    idx = np.flatnonzero(labels >= 0)
    first[labels[idx[::-1]]] = idx[::-1]  # one node of each start region
    before = np.bincount(labels[labels >= 0], minlength=count)
    return int(np.count_nonzero(sizes_after[after[first]] >= factor * before)), int(count)


def first_growth(taus, fractions, eps=None, rel: float = 0.05):
    """(tau, eps) of the first row whose delaminated fraction is ``rel`` above the first
    row's (the film's first growth; ``eps``: each row's strain, for a run under a
    schedule); (None, None) if it never grows so much."""
    f = np.asarray(fractions, dtype=float)
    above = np.flatnonzero(f >= f[0] * (1.0 + rel)) if f.size else np.zeros(0, int)
    if above.size == 0:
        return None, None
    k = int(above[0])
    return float(taus[k]), (None if eps is None else float(eps[k]))


@dataclass(frozen=True)
class StateMetrics:
    """What ``metrics.csv`` records of a delamination state."""

    tau: float
    delaminated_fraction: float
    energy: float
    detached_clusters: int
    largest_cluster_fraction: float
    attached_islands: int
    max_height: float

    def as_row(self) -> dict:
        return asdict(self)


def state_metrics(tau: float, energy: float, detached: np.ndarray, heights: np.ndarray,
                  nx: int, ny: int, movable: int | None = None, cache: dict | None = None) -> StateMetrics:
    """Metrics of a state: detached clusters, the largest one (as a fraction of the
    nodes), and attached islands (connected attached regions, periodic).

    ``cache``: a dict kept between calls; the regions are labelled again only when the
    detached mask differs from the last call's (most rows of a halted or slowly
    growing run: labelling both masks takes ~4 ms at 300^2, the comparison 20 us)."""
    detached = np.asarray(detached, dtype=bool).ravel()
    movable = movable or detached.size
    if cache is not None and cache.get("key") == (nx, ny) and np.array_equal(cache.get("mask"), detached):
        sizes, islands = cache["sizes"], cache["islands"]
    else:
        sizes = region_sizes(detached, nx, ny)
        islands, _ = label_regions(~detached, nx, ny)
        if cache is not None:
            cache.update(key=(nx, ny), mask=detached.copy(), sizes=sizes, islands=islands)
    return StateMetrics(
        tau=float(tau),
        delaminated_fraction=float(detached.sum()) / movable,
        energy=float(energy),
        detached_clusters=int(sizes.size),
        largest_cluster_fraction=float(sizes[0]) / movable if sizes.size else 0.0,
        attached_islands=int(islands),
        max_height=float(np.max(heights)) if np.size(heights) else 0.0,
    )


@dataclass(frozen=True)
class SkeletonStats:
    """The detached region reduced to its centre lines (a skeleton, in l0)."""

    length: float          # total length of the centre lines
    tips: int              # ends of branches
    junctions: int         # branch points (3 or more branches meet)
    mean_width: float      # detached area / centre-line length


def skeleton_stats(detached: np.ndarray, nx: int, ny: int, pixels_per_node: int = 2,
                   smooth: float = 1.5) -> SkeletonStats:
    """Tips, junctions, length and mean width of the detached region's skeleton.

    The detached indicator is interpolated onto pixels over the lattice triangles,
    tiled 3 x 3 so that branches crossing the periodic boundaries stay whole,
    smoothed over ``smooth`` l0 and thinned with ``skimage.morphology.skeletonize``;
    only the central tile counts.
    A tip is a skeleton pixel with one 8-neighbour; neighbouring pixels with three or
    more neighbours form one junction.
    """
    from scipy import ndimage
    from skimage.morphology import skeletonize

    detached = np.asarray(detached, dtype=bool).ravel()
    raster = _raster(nx, ny, pixels_per_node)
    h, w = raster.shape
    # smoothing over ~1 l0 removes the lattice's jagged edges, which thinning would
    # turn into spurs (short false branches)
    field = ndimage.gaussian_filter(np.tile(raster.interpolate(detached.astype(np.float64)), (3, 3)),
                                    sigma=smooth * w / nx, mode="wrap")
    skeleton = skeletonize(field >= 0.5)
    neighbours = ndimage.convolve(skeleton.astype(np.int32), np.ones((3, 3), np.int32), mode="constant") - 1
    centre = (slice(h, 2 * h), slice(w, 2 * w))
    sk = skeleton[centre]
    nb = np.where(sk, neighbours[centre], 0)
    tips = int(np.count_nonzero(sk & (nb == 1)))
    junction_pixels = sk & (nb >= 3)
    junctions = int(ndimage.label(junction_pixels, structure=np.ones((3, 3)))[1])
    pixel = nx / w  # l0 per pixel
    length = float(np.count_nonzero(sk)) * pixel
    area = float(detached.sum()) * np.sqrt(3) / 2
    return SkeletonStats(length=length, tips=tips, junctions=junctions,
                         mean_width=area / length if length > 0 else 0.0)


@functools.lru_cache(maxsize=4)
def _raster(nx, ny, pixels_per_node):
    from ..render.colour import LatticeRaster

    return LatticeRaster(nx, ny, pixels_per_node)


@dataclass(frozen=True)
class CordStats:
    """A single cord's shape: length along its axis, undulation wavelength and lateral
    amplitude of its height-weighted centre line, highest crest (lengths in l0).
    ``capped``: the centre line holds more of a longer wave than of the one reported,
    which is the longest with three periods in the inner 80 %: the cord is too short to
    measure its wavelength, and ``wavelength`` is only a lower bound."""

    length: float
    wavelength: float
    lateral_amplitude: float
    crest: float
    capped: bool = False


def cord_stats(detached: np.ndarray, heights: np.ndarray, nx: int, ny: int) -> CordStats:
    """Measure one cord (a detached region that does not wrap around the box).

    The cord's axis is the principal axis of its detached nodes (weighted by height);
    the centre line is the height-weighted lateral offset in 1 l0 bins along it,
    detrended by a cubic (the cord's overall bend); the wavelength is that of the
    largest Fourier component with at least three periods in the inner 80 %.
    """
    from ..model.lattice import reference_positions

    detached = np.asarray(detached, dtype=bool).ravel()
    z = np.asarray(heights, dtype=float).ravel()
    xy = reference_positions(nx, ny, 1.0)[detached]
    w = np.maximum(z[detached], 1e-12)
    centre = np.average(xy, axis=0, weights=w)
    _, vectors = np.linalg.eigh(np.cov((xy - centre).T, aweights=w))
    along, across = (xy - centre) @ vectors[:, -1], (xy - centre) @ vectors[:, 0]
    edges = np.arange(along.min(), along.max() + 1.0, 1.0)
    index = np.digitize(along, edges)
    offsets = [np.average(across[index == k], weights=w[index == k]) for k in range(1, len(edges))
               if np.count_nonzero(index == k) > 3]
    offsets = np.asarray(offsets)
    n = offsets.size
    inner = slice(int(0.1 * n), int(0.9 * n))
    t = np.arange(n)[inner]
    line = offsets[inner] - np.polyval(np.polyfit(t, offsets[inner], 3), t)
    spectrum = np.abs(np.fft.rfft(line * np.hanning(line.size)))
    k = int(np.argmax(spectrum[3:])) + 3 if spectrum.size > 4 else 0
    return CordStats(length=float(np.ptp(along)), wavelength=float(line.size / k) if k else math.nan,
                     lateral_amplitude=float(np.sqrt(2) * line.std()), crest=float(z[detached].max()),
                     capped=bool(k and spectrum[1:3].max() > spectrum[k]))
