"""How much memory a lattice needs, and whether this machine has it, asked before
anything is allocated (a lattice too large for the machine would otherwise allocate
until it swaps or dies).

The numbers are measured: a Simulation of 1024 x 1024 nodes after a step and a read
of its state grew the process by 297 B per node in f32 and 452 in f64; a whole
delamination scene (frames, metrics, labelling) peaked at 305 MiB at 200 x 200 and
1,150 MiB at 800 x 800 in f32 (1,220 MiB in f64): 1,480 B per node over a base of
250 MiB.  The estimates round these up.
"""
from __future__ import annotations

import os

__all__ = ["available_memory", "fits", "check_fits", "point_bytes", "pool_size", "SIMULATION_BYTES_PER_NODE",
           "LAW_BYTES_PER_FIELD", "POINT_BYTES_PER_NODE", "POINT_BASE_BYTES"]

#: a Simulation's fields and the copies its methods make, per node
SIMULATION_BYTES_PER_NODE = {"f32": 320, "f64": 480}
#: what an interface law adds per node and per field of its own (the cohesive law has four:
#: damage, intact k_h, released energy and toughness): the field, its lane copy and the
#: NumPy copies of its accessors (3 reals, rounded up)
LAW_BYTES_PER_FIELD = {"f32": 16, "f64": 32}
#: one point of a sweep in its worker process: the simulation, the labelling of its pattern,
#: Taichi itself (a map's point; a whole scene's, with its frames, is the scene's estimate,
#: ``runs/settings.py``)
POINT_BYTES_PER_NODE = 800
POINT_BASE_BYTES = 250 * 2**20


def _cgroup_limit() -> int | None:
    for path in ("/sys/fs/cgroup/memory.max", "/sys/fs/cgroup/memory/memory.limit_in_bytes"):
        try:
            text = open(path).read().strip()
        except OSError:
            continue
        if text.isdigit() and int(text) < 1 << 60:
            return int(text)
    return None


def available_memory() -> int:
    """Bytes this process can still use: MemAvailable, or the cgroup's limit if lower."""
    available = None
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    available = int(line.split()[1]) * 1024
    except OSError:
        pass
    if available is None:
        try:
            available = os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
        except (ValueError, OSError, AttributeError):
            return 1 << 62  # cannot tell: do not refuse
    limit = _cgroup_limit()
    return min(available, limit) if limit else available


def _gib(n: float) -> str:
    return f"{n / 2**30:.1f} GiB" if n >= 2**30 else f"{n / 2**20:.0f} MiB"


def fits(nodes: int, bytes_per_node: float, base: float = 0.0) -> tuple[bool, int, int]:
    """(whether it fits, the estimate, what is available)."""
    need = int(base + nodes * bytes_per_node)
    have = available_memory()
    return need <= have, need, have


def check_fits(what: str, nodes: int, bytes_per_node: float, base: float = 0.0, hint: str = "") -> None:
    """ValueError naming ``what`` with the estimate and what is available, if it does not fit."""
    ok, need, have = fits(nodes, bytes_per_node, base)
    if not ok:
        raise ValueError(f"{what} needs about {_gib(need)} of memory ({nodes:,} nodes), and this machine has "
                         f"{_gib(have)} available{'; ' + hint if hint else ''}")


def point_bytes(nodes: int, per_node: float = POINT_BYTES_PER_NODE, base: float = POINT_BASE_BYTES) -> int:
    """The memory of one point of a sweep of ``nodes`` nodes in its worker process."""
    return int(base + nodes * per_node)


def pool_size(workers: int | None, points: int, need: int, what: str = "a point") -> tuple[int, str]:
    """How many of a sweep's ``points`` run at once, ``need`` bytes each: ``workers`` (None:
    the available cores), no more than there are points, and no more than fit in the
    memory available now.  Returns (that number, a line saying why, where it is fewer
    workers than were asked for; else ""); ValueError if one point alone does not fit."""
    from .backend import available_cores

    have = available_memory()
    if need > have:
        raise ValueError(f"{what} needs about {_gib(need)} of memory, and this machine has {_gib(have)} available: "
                         "not even one fits")
    asked = workers or available_cores()
    fit = max(1, have // max(need, 1))
    n = max(1, min(asked, points, fit))
    note = ""
    if fit < min(asked, points):
        note = (f"{n} workers, not {asked}: {what} needs about {_gib(need)} of memory and {_gib(have)} "
                f"are available, so {n} fit at once")
    return n, note
