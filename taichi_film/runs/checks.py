"""The checks every command's flags share, in one place: each raises :class:`UsageError`
(a ValueError) naming the flag, the value and what is allowed, before anything is made.

Used by the delamination scenes (:mod:`.settings`), the stripe scenes
(:mod:`.stripe_scene`) and the studies (:mod:`taichi_film.presets`); what they refuse
is tried by ``tests/test_every_flag.py`` on every flag of every command.
"""
from __future__ import annotations

import math
import os
import re

__all__ = ["UsageError", "sweep", "MAX_STEPS", "MAX_FPS", "MAX_K_H", "max_threads", "positive", "at_most", "steps_of",
           "threads", "scheduler", "seed", "k_h"]


class UsageError(ValueError):
    """A flag, file or folder the run cannot use: the command exits 2 with this message."""


#: The most steps a run may ask for: 1e9 steps of a 50 x 50 lattice are days, of the paper's
#: 300 x 300 months (an end time beyond it is a typing slip, not a run).
MAX_STEPS = 10 ** 9
#: The most frames per second a movie may play at (players show no more).
MAX_FPS = 240.0
#: The stiffest substrate spring, in k_s: beyond it the substrate is rigid to 1e-4 of the
#: film's own stiffness, and in f32 the semi-implicit update 1 + h k_h loses the film's forces.
MAX_K_H = 1e4


def max_threads() -> int:
    """The CPUs of this machine: more threads than that only take turns."""
    return os.cpu_count() or 1


def positive(flag: str, value, *, finite: bool = True, zero: bool = False) -> float:
    """``value`` if it is a number > 0 (>= 0 with ``zero``; inf allowed unless ``finite``)."""
    ok = isinstance(value, (int, float)) and not isinstance(value, bool) and not math.isnan(value) \
        and (value >= 0 if zero else value > 0) and (math.isfinite(value) or not finite)
    if not ok:
        what = "a number >= 0" if zero else "a positive number"
        raise UsageError(f"{flag}={value!r} is out of range: {'a finite ' + what[2:] if finite else what}")
    return value


def at_most(flag: str, value: float, most: float, why: str) -> float:
    if value > most:
        raise UsageError(f"{flag}={value!r} is out of range: at most {most:g} ({why})")
    return value


def steps_of(flag: str, tau: float, dtau: float) -> int:
    """The steps of a run to ``tau``; refused beyond :data:`MAX_STEPS`."""
    positive(flag, tau)
    steps = tau / dtau
    if steps > MAX_STEPS:
        raise UsageError(f"{flag}={tau!r} is out of range: {steps:.3g} steps of dtau = {dtau:g}; at most "
                         f"{MAX_STEPS:.0e} steps (tau <= {MAX_STEPS * dtau:.3g})")
    return int(math.ceil(steps))


def threads(flag: str, value: int | None) -> int | None:
    if value is None:
        return None
    most = max_threads()
    if not 1 <= value <= most:
        raise UsageError(f"{flag}={value!r} is out of range: a positive integer, at most this machine's "
                         f"{most} CPUs")
    return value


def seed(flag: str, value: int) -> int:
    if value < 0:
        raise UsageError(f"{flag}={value!r} is out of range: an integer >= 0 (the random seed)")
    return value


def k_h(flag: str, value: float, k_s: float = 1.0) -> float:
    """A substrate spring: finite, >= 0, at most :data:`MAX_K_H` k_s."""
    positive(flag, value, zero=True)
    return at_most(flag, value, MAX_K_H * k_s, "the substrate is rigid long before; "
                   "k_h = 1 is the paper's stiff substrate")


_ADDRESS = re.compile(r"^([a-z][a-z0-9+.-]*://)?[A-Za-z0-9_.-]+(:\d{1,5})?$|^[a-z]+://\[[0-9a-fA-F:]+\](:\d{1,5})?$")


def sweep(args) -> None:
    """The flags of flags.add_sweep but --workers (whose default differs): --scheduler and
    --point-timeout (a positive finite number of seconds, or not given)."""
    scheduler("--scheduler", args.scheduler)
    if args.point_timeout is not None:
        positive("--point-timeout", args.point_timeout)
        at_most("--point-timeout", args.point_timeout, 1e6, "11.6 days; for no limit leave it out")


def scheduler(flag: str, value: str | None) -> str | None:
    """A Dask scheduler's address, e.g. tcp://host:8786 or host:8786 (checked for its form
    only: whether one answers there is known when the sweep connects)."""
    if value is None:
        return None
    if not _ADDRESS.match(value):
        raise UsageError(f"{flag}={value!r} is not a scheduler address: give one such as tcp://host:8786")
    return value
