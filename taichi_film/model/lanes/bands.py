"""Bands of rows: how many threads the lane step takes, and where their rows begin.

Each thread of the lane step sweeps a band of rows, and the bands meet at a spin barrier
twice a step (:mod:`taichi_film.model.lanes.kernels`).  Where the bands lie changes no
result: the step is bitwise the same in any bands.
"""
import numpy as np

from ..backend import available_cores

__all__ = ["band_count", "BandPolicy", "BANDS", "band_edges", "REST_ROW_COST"]

#: In balancing the bands, a row at rest costs this fraction of a moving row (its flags' test).
REST_ROW_COST = 0.02


def band_count(ny: int, threads: int) -> int:
    """Bands of rows the step splits the lattice into: one per thread, at most one per
    core of this machine (a band waits for the others at every pass, so two bands on one
    core would take turns a time slice at a time), and at least 4 rows each."""
    return max(1, min(threads, available_cores(), ny // 4))


class BandPolicy:
    """How many bands the next launch of the step takes: :func:`band_count`, or one for
    the next ``backoff`` launches after a launch whose bands did not each get a core.

    A band that waits at the barrier spins, so when other work shares the cores (a
    second run, a test suite) the bands take turns a time slice at a time: two runs of
    two threads each on two cores ran at 16 M node-steps/s each, against 69 each on one
    thread (300^2 f32).  Such a launch shows as process CPU time well under ``bands``
    times its wall time.  The results do not depend on the band count (bitwise)."""

    def __init__(self, backoff: int = 20, share: float = 0.75, shortest: float = 0.02):
        self.backoff, self.share, self.shortest = backoff, share, shortest
        self.waiting = 0

    def bands(self, ny: int, threads: int) -> int:
        if self.waiting > 0:
            self.waiting -= 1
            return 1
        return band_count(ny, threads)

    def record(self, bands: int, wall: float, cpu: float) -> None:
        """After a launch of ``bands`` bands that took ``wall`` seconds and ``cpu`` seconds
        of this process's CPU time (launches shorter than ``shortest`` say nothing)."""
        if bands > 1 and wall >= self.shortest and cpu < self.share * bands * wall:
            self.waiting = self.backoff


#: The policy of every simulation of this process (contention is the machine's).
BANDS = BandPolicy()


def band_edges(bands: int, most: int, ny: int, changed: np.ndarray | None) -> np.ndarray:
    """The first row of each of ``bands`` bands and ny, padded with ny to ``most + 1``
    entries: equal shares of the rows that will move (a row within two of a row that
    ``changed`` flags; every row when ``changed`` is None), each band at least 4 rows."""
    edges = np.zeros(most + 1, dtype=np.int32)
    edges[bands:] = ny
    if bands == 1:
        return edges
    if changed is not None:
        changed = np.asarray(changed).astype(bool)
        moving = np.zeros(ny, dtype=bool)
        for d in range(-2, 3):
            moving |= np.roll(changed, d)
        cost = np.where(moving, 1.0, REST_ROW_COST)
    else:
        cost = np.ones(ny)
    total = np.concatenate([[0.0], np.cumsum(cost)])
    for t in range(1, bands):
        j = int(np.searchsorted(total, t * total[-1] / bands))
        edges[t] = min(max(j, edges[t - 1] + 4), ny - 4 * (bands - t))
    return edges
