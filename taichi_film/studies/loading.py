"""Loading that changes in time: the mismatch strain as a schedule eps(tau).

A schedule is a list of points (tau, eps), joined by straight lines, constant before the
first and after the last; two points at the same tau are a jump.  So

    [(0, 0.04), (2e4, 0.08)]                     a ramp from 0.04 to 0.08 over tau = 2e4
    [(0, 0.05), (5e3, 0.05), (5e3, 0.06)]        a step up at tau = 5000
    [(0, 0.04), (1e4, 0.07), (2e4, 0.04)]        a cycle up and down

The substrate follows it in steps: every ``every`` of tau (and at every point of the
schedule) the substrate's lattice constant becomes l0 (1 - eps(tau)) and the periodic box
with it (``Simulation.set_eps``: the anchors move, the film's displacements from them are
kept, so the film does not jump; it is carried with its substrate).  The energy then
jumps by the work of the load, which ``Simulation.load_work`` counts: H - load_work never
rises in an overdamped run.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["Schedule", "parse_points", "MAX_UPDATES"]

#: the most substrate updates of one run
MAX_UPDATES = 1_000_000
#: the latest tau of a point (far beyond any run: checks.MAX_STEPS steps of dtau = 1)
MAX_TAU = 1e12
#: the strains a schedule may reach (Params' own range)
EPS_RANGE = (0.0, 0.5)


def parse_points(texts) -> tuple:
    """``["0:0.04", "2e4:0.08"]`` (the command line's TAU:EPS) as ((0.0, 0.04), (2e4, 0.08));
    ValueError naming the bad one."""
    out = []
    for text in texts:
        tau, sep, eps = str(text).partition(":")
        try:
            pair = (float(tau), float(eps))
        except ValueError:
            sep = ""
        if not sep:
            raise ValueError(f"--eps-schedule {text!r} is not TAU:EPS, e.g. 0:0.04 2e4:0.08") from None
        if not all(math.isfinite(v) for v in pair):
            raise ValueError(f"--eps-schedule {text!r} is out of range: TAU and EPS finite numbers")
        if not 0 <= pair[0] <= MAX_TAU or not EPS_RANGE[0] <= pair[1] < EPS_RANGE[1]:
            raise ValueError(f"--eps-schedule {text!r} is out of range: 0 <= TAU <= {MAX_TAU:g}, 0 <= EPS < 0.5")
        out.append(pair)
    return tuple(out)


@dataclass(frozen=True)
class Schedule:
    """eps(tau) through ``points`` ((tau, eps) pairs, taus not decreasing, the first at
    tau = 0), applied every ``every`` of tau."""

    points: tuple = ()
    every: float = 10.0

    def __post_init__(self):
        ok = isinstance(self.every, (int, float)) and not isinstance(self.every, bool) and math.isfinite(self.every) \
            and self.every > 0
        if not ok:
            raise ValueError(f"every={self.every!r} is out of range: a positive tau between substrate updates")
        pts = self.points
        if isinstance(pts, (str, bytes)) or not hasattr(pts, "__len__") or len(pts) < 1:
            raise ValueError(f"points={pts!r} is out of range: one or more (tau, eps) pairs")
        clean = []
        for p in pts:
            if isinstance(p, (str, bytes)) or not hasattr(p, "__len__") or len(p) != 2 \
                    or not all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in p):
                raise ValueError(f"points: {p!r} is out of range: a pair (tau, eps) of finite numbers")
            tau, eps = float(p[0]), float(p[1])
            if not 0 <= tau <= MAX_TAU:
                raise ValueError(f"points: tau={tau!r} is out of range: 0 <= tau <= {MAX_TAU:g}")
            if not EPS_RANGE[0] <= eps < EPS_RANGE[1]:
                raise ValueError(f"points: eps={eps!r} at tau = {tau:g} is out of range: 0 <= eps < 0.5")
            if clean and tau < clean[-1][0]:
                raise ValueError(f"points: tau={tau!r} comes before {clean[-1][0]:g}: the taus must not decrease")
            clean.append((tau, eps))
        if clean[0][0] != 0.0:
            raise ValueError(f"points: the first is at tau = {clean[0][0]:g}; it must be at tau = 0 (the start of "
                             "stage 2, and stage 1's strain)")
        object.__setattr__(self, "points", tuple(clean))

    @property
    def start(self) -> float:
        """eps at tau = 0 (the last point there: a jump at 0 starts on its upper value)."""
        return [e for t, e in self.points if t == 0.0][-1]

    def eps_at(self, tau: float) -> float:
        """eps(tau): linear between points; at a jump, the value after it."""
        pts = self.points
        if tau >= pts[-1][0]:
            return pts[-1][1]
        for (t0, e0), (t1, e1) in zip(pts, pts[1:]):
            if t0 <= tau < t1:
                return e0 + (e1 - e0) * (tau - t0) / (t1 - t0)
        return pts[0][1]

    def times(self, end_tau: float) -> list[float]:
        """The taus of the substrate's updates up to ``end_tau``: every ``every`` while eps
        changes, and each point of the schedule."""
        last = min(self.points[-1][0], end_tau)
        n = int(math.floor(last / self.every + 1e-9))
        if n > MAX_UPDATES:
            raise ValueError(f"every={self.every!r} is out of range: {n:,} substrate updates to tau = {last:g}; at "
                             f"most {MAX_UPDATES:,} (every >= {last / MAX_UPDATES:.3g})")
        found = {k * self.every for k in range(1, n + 1)} | {t for t, _ in self.points if 0 < t <= end_tau}
        return sorted(found)

    def record(self) -> dict:
        return {"points": [list(p) for p in self.points], "every": self.every}
