"""The delamination protocol of the paper's Sec. III, and an event scheduler for runs.

1. **Seed.** A small rectangle of detached nodes, rotated against the mesh "to
   minimize spurious effects" (the paper gives neither size nor angle; the defaults,
   24 x 8 l0 at 0.35 rad in the middle of the box, are those of an independent
   prototype).  It is lifted out of the plane by a smooth bump,
   ``z = height * cos^2(pi s/length) cos^2(pi r/width)`` in the rectangle's frame,
   plus ``noise * U(0, 1) * bump`` from a seeded generator, so that the flat
   (unstable) equilibrium is left and symmetry is broken reproducibly.
2. **Stage 1.** f_max = infinity: the seed buckles but nothing detaches.  It ends
   when the largest height change over ``check_steps`` steps falls below
   ``tolerance`` (default 1e-5 l0 over 500 steps), or after ``max_steps``.
3. **Stage 2.** f_max is set to the parameters' value, tau is reset to 0, and the
   film evolves to the end time.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Iterable

import numpy as np

__all__ = ["Seed", "Stage1", "seed_film", "seed_defects", "relax_seed", "start_stage2", "run_schedule"]


def _positive(name, value, allow_zero=False, most=None):
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) \
            or value < 0 or (value == 0 and not allow_zero) or (most is not None and value > most):
        raise ValueError(f"{name}={value!r} is out of range: {name} {'>=' if allow_zero else '>'} 0"
                         + (f", at most {most:g}" if most is not None else ""))


#: The highest seed bump and noise (l0): a seed is a blister a few l0 high.
MAX_SEED_HEIGHT = 100.0


@dataclass(frozen=True)
class Seed:
    """The detached rectangle that starts delamination (lengths in l0, angle in rad)."""

    #: along the rectangle's long axis
    length: float = 24.0
    #: across it
    width: float = 8.0
    #: rotation against the lattice's x axis (a lattice direction)
    angle: float = 0.35
    #: centre as fractions of the box (x, y)
    centre: tuple = (0.5, 0.5)
    #: amplitude of the initial bump
    height: float = 0.5
    #: amplitude of the random perturbation added to the bump
    noise: float = 0.05

    def __post_init__(self):
        _positive("seed length", self.length)
        _positive("seed width", self.width)
        _positive("seed height", self.height, most=MAX_SEED_HEIGHT)
        _positive("seed noise", self.noise, allow_zero=True, most=MAX_SEED_HEIGHT)
        if isinstance(self.angle, bool) or not isinstance(self.angle, (int, float)) or not math.isfinite(self.angle) \
                or abs(self.angle) > 2 * math.pi:
            raise ValueError(f"seed angle={self.angle!r} is out of range: a number of radians in [-2 pi, 2 pi]")
        centre = self.centre
        if isinstance(centre, (str, bytes)) or not hasattr(centre, "__len__") or len(centre) != 2 \
                or not all(isinstance(c, (int, float)) and not isinstance(c, bool) and 0 <= c <= 1 for c in centre):
            raise ValueError(f"seed centre={centre!r} is out of range: two fractions of the box in [0, 1]")

    def local_coordinates(self, anchors: np.ndarray, box) -> tuple[np.ndarray, np.ndarray]:
        """Coordinates (s, r) of the anchors along and across the rectangle, from its
        centre, with the periodic minimum image."""
        box = np.asarray(box, dtype=float)
        d = anchors - np.asarray(self.centre) * box
        d -= box * np.round(d / box)
        c, s = math.cos(self.angle), math.sin(self.angle)
        return d[:, 0] * c + d[:, 1] * s, -d[:, 0] * s + d[:, 1] * c

    def mask(self, anchors: np.ndarray, box) -> np.ndarray:
        along, across = self.local_coordinates(anchors, box)
        return (np.abs(along) <= self.length / 2) & (np.abs(across) <= self.width / 2)

    def heights(self, anchors: np.ndarray, box, rng: np.random.Generator) -> np.ndarray:
        along, across = self.local_coordinates(anchors, box)
        inside = self.mask(anchors, box)
        bump = np.where(inside, np.cos(np.pi * along / self.length) ** 2 * np.cos(np.pi * across / self.width) ** 2, 0.0)
        noise = rng.random(anchors.shape[0])
        return bump * (self.height + self.noise * noise)


#: The most steps stage 1 may take (as a run's: taichi_film.runs.checks.MAX_STEPS).
MAX_STAGE1_STEPS = 10 ** 9


@dataclass(frozen=True)
class Stage1:
    """When stage 1 (f_max = infinity) counts as stationary."""

    check_steps: int = 500
    tolerance: float = 1e-5
    max_steps: int = 200_000

    def __post_init__(self):
        for name in ("check_steps", "max_steps"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= MAX_STAGE1_STEPS:
                raise ValueError(f"{name}={value!r} is out of range: a positive integer, at most {MAX_STAGE1_STEPS:.0e}")
        if self.check_steps > self.max_steps:
            raise ValueError(f"check_steps={self.check_steps!r} is out of range: at most max_steps={self.max_steps} "
                             "(stage 1 would end before its first check)")
        _positive("tolerance", self.tolerance, most=1.0)


def seed_film(sim, seed: Seed, rng: np.random.Generator) -> np.ndarray:
    """Detach the seed and lift it; returns its mask."""
    mask = seed.mask(sim.anchors(), sim.box)
    if not mask.any():
        raise ValueError(f"the seed {seed} covers no node of the {sim.nx} x {sim.ny} lattice")
    if mask.all():
        raise ValueError(f"the seed {seed} covers the whole {sim.nx} x {sim.ny} lattice")
    sim.detach(mask)
    u = sim.displacements()
    u[:, 2] = np.where(mask, seed.heights(sim.anchors(), sim.box, rng), u[:, 2])
    sim.set_displacements(u)
    return mask


#: node-steps between two calls of ``between`` / ``on_step``: about a second of the CPU
#: step (100-150 M node-steps/s on two cores), so that a stop request is seen promptly
#: on any lattice; never more than 2000 steps
CHUNK_NODE_STEPS = 100_000_000


def chunk_steps(sim, most: int = 2000) -> int:
    """Steps in one batch between two looks at the stop request: about a second."""
    return max(1, min(most, CHUNK_NODE_STEPS // max(sim.nx * sim.ny, 1)))


def seed_defects(sim, defects, rng: np.random.Generator) -> np.ndarray:
    """Detach and lift more seeds beside the first (a disorder's defects; where two overlap
    the higher bump wins); returns their union's mask."""
    anchors, box = sim.anchors(), sim.box
    union = np.zeros(anchors.shape[0], dtype=bool)
    u = sim.displacements()
    for d in defects:
        mask = d.mask(anchors, box)
        u[:, 2] = np.where(mask, np.maximum(u[:, 2], d.heights(anchors, box, rng)), u[:, 2])
        union |= mask
    sim.detach(union)
    sim.set_displacements(u)
    return union


def relax_seed(sim, stage1: Stage1 = Stage1(), between: Callable[[], object] | None = None,
               progress: Callable[[int, float], object] | None = None) -> tuple[int, bool]:
    """Stage 1: evolve with f_max = infinity until stationary.  Returns (steps, settled).
    ``between()`` is called before each batch of ``check_steps`` steps and about every
    second within one (a scene raises there when it was told to stop); the batches'
    steps are the same either way.  ``progress(steps, change)`` after each batch: the
    steps so far and the largest change of height over the batch (stage 1 ends once it
    is below the tolerance)."""
    sim.set_f_max(math.inf)
    previous = sim.heights()
    steps = 0
    chunk = chunk_steps(sim)
    while steps < stage1.max_steps:
        n = min(stage1.check_steps, stage1.max_steps - steps)
        done = 0
        while done < n:
            if between is not None:
                between()
            k = min(chunk, n - done)
            sim.step(k)
            done += k
        steps += n
        now = sim.heights()
        change = float(np.abs(now - previous).max())
        if progress is not None:
            progress(steps, change)
        if change < stage1.tolerance:
            return steps, True
        previous = now
    return steps, False


def start_stage2(sim, f_max: float) -> None:
    """Set the detachment threshold and reset tau to 0."""
    sim.set_f_max(f_max)
    sim.reset_time()


def run_schedule(sim, until_tau: float, events: Iterable[tuple[Iterable[float], Callable]],
                 on_step: Callable | None = None, after_step: int = -1) -> None:
    """Advance to ``until_tau`` and fire ``handler(sim)`` at the first step at or past
    each of its times (``events`` pairs an iterable of taus with a handler).

    ``on_step(sim)`` is called between events after every batch of steps (about a
    second: :func:`chunk_steps`) and after
    the handlers of each event step, never between reaching an event step and firing
    its handlers: a checkpoint taken there has every event up to its step done.
    ``after_step`` skips the events at or before that step (a resumed run).
    """
    dtau = sim.params.dtau
    chunk = chunk_steps(sim)
    due: dict[int, list[Callable]] = {}
    for times, handler in events:
        for t in times:
            if t <= until_tau + 1e-9:
                step = max(int(math.ceil(t / dtau - 1e-9)), 0)
                due.setdefault(step, []).append(handler)
    last = int(math.ceil(until_tau / dtau - 1e-9))
    for step in sorted(set(due) | {last}):
        if step <= after_step:
            continue
        while sim.steps < step:
            sim.step(min(step - sim.steps, chunk))
            if on_step is not None and sim.steps < step:
                on_step(sim)
        for handler in due.get(step, ()):
            handler(sim)
        if on_step is not None:
            on_step(sim)
