r"""Both adhesion laws against plate fracture mechanics, in the rigid-substrate limit.

Hutchinson and Suo (Adv. Appl. Mech. 29, 63 (1992); their closed forms are
:mod:`taichi_film.model.plate`) give, for a straight blister of width 2b clamped at its edges under the equibiaxial mismatch strain eps of a film with
biaxial stiffness B d = E h / (1 - nu) and Poisson ratio nu (the lattice's own, eq. 2;
docs/cohesive.md derives them from the plate equations in these constants):

* the energy per area stored in the flat film, ``G0 = (1 + nu) B d eps^2 / 2``;
* with ``x = eps_c / eps`` (sigma_c / sigma; eps_c the clamped stripe's Euler threshold,
  measured on the lattice: :func:`taichi_film.studies.stripe.euler_threshold`):
  the tunnel front's steady-state release rate ``G_ss / G0 = (1 - x)^2`` and the
  sides' ``G_side / G0 = (1 - x)(1 + 3 x)``.

With a mode-independent toughness Gamma, a tunnel front advances where Gamma < G_ss and
the sides of a blister grow until ``G_side = Gamma`` on the branch x < 1/3, which exists
for 1 < Gamma / G0 < 4/3: they arrest at ``x_a = (1 - sqrt(4 - 3 g)) / 3``, g = Gamma/G0.

Two experiments measure these on the lattice, for both adhesion laws:

* :func:`tunnel_front`: a channel of ``rows`` attached rows between clamped rows (a
  rigid, unbreakable side: the closed form's clamped edges), periodic along x, with a
  detached seed two widths long relaxed into its Euler buckle (FIRE, f_max = inf).  The
  front advances, or not, in the overdamped dynamics for ``tau``.  Bisected on Gamma
  (cohesive law) or on f_max (threshold law): the critical Gamma_c against G_ss; for the
  threshold law the critical f_c, and the Gamma the f_c stands for on the sides of the
  same width (:func:`taichi_film.studies.adhesion.straight_blister`: C of docs/units.md).
* :func:`side_arrest`: a straight blister (periodic box 8 nodes along it: no room to
  undulate) on attached film (k_h = 4 k_s: L2 = l0/2), grown from ``rows0`` detached rows
  until it stops; its final width against the closed form's arrest width.  For the
  threshold law at an f_max, the Gamma_side that its arrest width releases.

The lattice's own G_ss is measured too (:func:`lattice_tunnel_release`: the energy per
area released between the flat channel and the relaxed buckle), so the table separates
what plate theory misses on this lattice from what each law does.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from ..model.params import Params
from ..model.plate import G0, arrest_x, side_mixity, side_release, tunnel_release

__all__ = ["table", "extrapolated", "figure_data", "lattice_tunnel_release", "tunnel_front", "side_arrest", "tunnel_point",
           "side_point", "EPS", "K_B", "K_H", "F_MAX_COHESIVE"]

#: the validation's film: the paper's k_b, a mismatch with small slopes, a stiff substrate
EPS, K_B, K_H = 0.02, 0.05, 4.0
#: the cohesive law's peak opening force: its process zone spans a few nodes (measured)
F_MAX_COHESIVE = 3e-3
#: its shear strength over f_max. The closed forms' rigid substrate is the substrate spring
#: k_h = 4 (L2 = l0/2) behind an interface of k_t = k_n = 1000: the attached film slides by
#: the paper's k_h alone until its interface softens
SHEAR_RATIO = 1.0
#: clamped rows on each side of the tunnel's channel (the bending stencil reaches two)
CLAMP_ROWS = 3
AREA = math.sqrt(3.0) / 2.0


def _params(eps=EPS, k_b=K_B, k_h=K_H, f_max=math.inf) -> Params:
    from ..model.integrators import stable_dtau

    p = Params(k_b=k_b, k_h=k_h, eps=eps, f_max=f_max)
    return p.replace(dtau=0.8 * stable_dtau(p))


def _euler(params: Params, rows: int) -> float:
    from .stripe import euler_threshold

    return euler_threshold(params, rows)


def _arrest_rows(params: Params, g: float, rows=range(8, 81)) -> float:
    """The width (rows, interpolated) at which the closed form's sides arrest, on the lattice's eps_c."""
    xa = arrest_x(g)
    xs = np.array([_euler(params, n) / params.eps for n in rows])
    n = np.array(list(rows), dtype=float)
    # x falls with the width; the arrest is where x crosses x_a
    k = int(np.argmax(xs < xa))
    if k == 0:
        raise ValueError(f"g={g}: the arrest width lies outside {rows.start}..{rows.stop - 1} rows")
    # eps_c ~ 1 / w_eff^2: interpolate 1/sqrt(x) linearly in the width
    a, b = 1.0 / math.sqrt(xs[k - 1]), 1.0 / math.sqrt(xs[k])
    return float(n[k - 1] + (1.0 / math.sqrt(xa) - a) / (b - a))


def _law(gamma: float, f_max: float, k_h: float, shear_ratio: float | None = None):
    from ..model.laws.cohesive import CohesiveLaw

    law = CohesiveLaw(gamma=gamma, shear_ratio=SHEAR_RATIO if shear_ratio is None else shear_ratio)
    law.check(f_max, k_h)
    return law


def _simulation(params: Params, law: str, value: float, nx: int, ny: int):
    """A periodic nx x ny film (f64) under ``law``: "cohesive" at Gamma = value x G0 (peak
    force F_MAX_COHESIVE), or "threshold" at f_max = value."""
    from ..model.lattice import PeriodicBox
    from ..model.simulation import Simulation

    if law == "cohesive":
        return Simulation(params.replace(f_max=F_MAX_COHESIVE), PeriodicBox(nx, ny), precision="f64",
                          cohesive=_law(value * G0(params), F_MAX_COHESIVE, K_H))
    return Simulation(params.replace(f_max=value), PeriodicBox(nx, ny), precision="f64")


def _buckle(u, mask, row, first, rows, eps, eps_c):
    amplitude = 2.0 * math.sqrt(max(eps - eps_c, 1e-4)) * rows * AREA / math.pi
    u[mask, 2] = amplitude * np.sin(math.pi * (row[mask] - first + 1) / (rows + 1))
    return u


def lattice_tunnel_release(params: Params, rows: int, nx: int = 8) -> float:
    """G_ss / G0 on the lattice: the energy per area released when the channel of ``rows``
    rows between clamped rows goes from flat and attached to its relaxed buckle."""
    from ..model.lattice import PeriodicBox
    from ..model.simulation import Simulation

    ny = rows + 2 * CLAMP_ROWS
    ny += ny % 2
    first = CLAMP_ROWS
    with Simulation(params.replace(f_max=math.inf), PeriodicBox(nx, ny), precision="f64") as sim:
        row = np.repeat(np.arange(ny), nx)
        channel = (row >= first) & (row < first + rows)
        sim.clamp(~channel)
        flat = sim.energy()
        sim.detach(channel)
        sim.set_displacements(_buckle(sim.displacements(), channel, row, first, rows, params.eps,
                                      _euler(params, rows)))
        sim.relax(ftol=1e-9, max_steps=2_000_000)
        buckled = sim.energy()
    return (flat - buckled) / (rows * nx * AREA) / G0(params)


@dataclass(frozen=True)
class FrontRun:
    rows: int
    law: str
    value: float          # Gamma / G0 (cohesive) or f_max (threshold)
    tau: float
    advanced: float       # columns the front moved along the channel's middle row (both fronts, halved)
    zone: float           # nodes with 0 < d < 1 in the middle row at the end (the process zone, cohesive)


def _tunnel_start(params: Params, rows: int, nx: int, seed: int):
    """The channel with its seed relaxed at f_max = inf (threshold law, FIRE): (u, status, pull)."""
    from ..model.lattice import PeriodicBox
    from ..model.simulation import Simulation

    ny = rows + 2 * CLAMP_ROWS
    ny += ny % 2
    first = CLAMP_ROWS
    row, col = np.repeat(np.arange(ny), nx), np.tile(np.arange(nx), ny)
    channel = (row >= first) & (row < first + rows)
    with Simulation(params.replace(f_max=math.inf), PeriodicBox(nx, ny), precision="f64") as sim:
        sim.clamp(~channel)
        seeded = channel & (col < seed)
        sim.detach(seeded)
        sim.set_displacements(_buckle(sim.displacements(), seeded, row, first, rows, params.eps,
                                      _euler(params, rows)))
        sim.relax(ftol=1e-7, max_steps=2_000_000)
        pull = float(sim.forces()[:, 2][sim.attached()].max())
        return sim.displacements(), seeded, channel, row, first, pull


def tunnel_front(rows: int, law: str, value: float, tau: float, *, eps=EPS, k_b=K_B, start=None,
                 nx: int | None = None) -> FrontRun:
    """One run: does the tunnel front of a ``rows``-row channel advance in ``tau``?
    ``value``: Gamma / G0 for ``law="cohesive"``, f_max for ``"threshold"``.  ``advanced``
    counts the columns each front moved between tau/4 and tau (after the seed's start-up),
    or the columns left when the two fronts met."""
    width = max(1, round(rows * AREA))
    nx = nx or 6 * width
    params = _params(eps=eps, k_b=k_b)
    u, seeded, channel, row, first, _ = start or _tunnel_start(params, rows, nx, 2 * width)
    ny = row.size // nx
    middle = row == first + rows // 2
    with _simulation(params, law, value, nx, ny) as sim:
        sim.clamp(~channel)
        sim.detach(seeded)
        sim.set_displacements(u)
        sim.run(tau / 4)
        early = int(np.count_nonzero(sim.detached() & middle))
        sim.run(tau)
        after = int(np.count_nonzero(sim.detached() & middle))
        d = sim.damage()
        zone = float(np.count_nonzero((d > 0) & (d < 1) & middle)) / 2.0
    met = after == nx
    return FrontRun(rows=rows, law=law, value=value, tau=tau, advanced=(nx - early if met else after - early) / 2.0,
                    zone=zone)


def tunnel_point(rows: int, law: str, tau: float, steps: int = 5, lo: float | None = None,
                 hi: float | None = None, advance: float | None = None, eps=EPS, k_b=K_B) -> dict:
    """Bisect the critical Gamma / G0 (cohesive) or f_max (threshold) of the tunnel front:
    below it the front is still advancing after the seed's start-up, by at least ``advance``
    columns (default 2) between tau/4 and tau (:func:`tunnel_front`)."""
    params = _params(eps=eps, k_b=k_b)
    width = max(1, round(rows * AREA))
    nx = 6 * width
    start = _tunnel_start(params, rows, nx, 2 * width)
    pull = start[-1]
    eps_c = _euler(params, rows)
    x = eps_c / eps
    target = tunnel_release(x)
    if law == "cohesive":
        lo, hi = (lo or 0.7 * target), (hi or 1.3 * target)
    else:
        lo, hi = (lo or 0.5 * pull), (hi or 1.5 * pull)
    advance = advance if advance is not None else 2.0
    runs = []

    def grows(v):
        run = tunnel_front(rows, law, v, tau, eps=eps, k_b=k_b, start=start, nx=nx)
        runs.append(asdict(run))
        return run.advanced >= advance

    # the front advances at the low end (weak adhesion); widen the bracket until it does / does not
    for _ in range(3):
        if grows(lo):
            break
        lo *= 0.6
    for _ in range(3):
        if not grows(hi):
            break
        hi *= 1.5
    for _ in range(steps):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if grows(mid) else (lo, mid)
    out = {"experiment": "tunnel", "rows": rows, "law": law, "eps": eps, "k_b": k_b, "k_h": K_H,
           "eps_c": eps_c, "x": x, "hs_tunnel": target, "hs_side": side_release(x),
           "lattice_tunnel": lattice_tunnel_release(params, rows), "static_pull": pull,
           "lo": lo, "hi": hi, "tau": tau, "advance": advance, "runs": runs,
           "f_max_cohesive": F_MAX_COHESIVE if law == "cohesive" else None}
    if law == "threshold":
        from .adhesion import straight_blister

        side = straight_blister(eps, rows=rows, k_b=k_b, k_h=K_H)
        out["side_pull"], out["side_gamma"] = side.pull, side.gamma / G0(params)
    return out


@dataclass(frozen=True)
class SideRun:
    law: str
    value: float
    rows0: int
    rows: int            # detached rows at the end (d = 1)
    effective: float     # rows + the partial damage across the middle column (sum of d)
    zone: int            # partially damaged nodes across the column
    tau: float
    last_change: float   # tau of the last detachment
    reached_edge: bool = False  # the sides ran to within 4 rows of the box's edge: they do not arrest


def side_arrest(law: str, value: float, tau: float, rows0: int = 14, ny: int = 72, nx: int = 8,
                eps=EPS, k_b=K_B, every: float = 500.0) -> SideRun:
    """A straight blister of ``rows0`` rows grown until ``tau``; ``value``: Gamma / G0
    (cohesive, mode-independent) or f_max (threshold)."""
    from ..model.lattice import PeriodicBox
    from ..model.simulation import Simulation

    params = _params(eps=eps, k_b=k_b)
    first = (ny - rows0) // 2
    row = np.repeat(np.arange(ny), nx)
    band = (row >= first) & (row < first + rows0)
    # the seed relaxed at f_max = inf first (FIRE), as the tunnel's
    with Simulation(params, PeriodicBox(nx, ny), precision="f64") as sim:
        sim.detach(band)
        sim.set_displacements(_buckle(sim.displacements(), band, row, first, rows0, eps, _euler(params, rows0)))
        sim.relax(ftol=1e-7, max_steps=2_000_000)
        u = sim.displacements()
    sim = _simulation(params, law, value, nx, ny)
    last, count, edge = 0.0, rows0 * nx, False
    with sim:
        sim.detach(band)
        sim.set_displacements(u)
        t = 0.0
        while t < tau and not edge:
            t = min(t + every, tau)
            sim.run(t)
            n = int(np.count_nonzero(sim.detached()))
            if n != count:
                last, count = t, n
            edge = bool(sim.detached().reshape(ny, nx)[list(range(4)) + list(range(ny - 4, ny))].any())
        d = sim.damage().reshape(ny, nx)
        column = d[:, 0]
        rows = int(np.count_nonzero(column >= 1.0))
        zone = int(np.count_nonzero((column > 0) & (column < 1)))
        effective = float(column.sum())
    return SideRun(law=law, value=value, rows0=rows0, rows=rows, effective=effective, zone=zone, tau=t,
                   last_change=last, reached_edge=edge)


def side_point(law: str, value: float, tau: float, rows0: int = 14, ny: int = 72, eps=EPS, k_b=K_B) -> dict:
    """One side-arrest run with the closed form's prediction beside it."""
    params = _params(eps=eps, k_b=k_b)
    run = side_arrest(law, value, tau, rows0=rows0, ny=ny, eps=eps, k_b=k_b)
    out = {"experiment": "side", **asdict(run), "eps": eps, "k_b": k_b, "k_h": K_H}
    x = _euler(params, run.rows) / eps
    out["x_final"], out["hs_side_final"] = x, side_release(x)
    if law == "cohesive":
        if 1.0 < value < 4.0 / 3.0:
            out["hs_rows"] = _arrest_rows(params, value)
        out["f_max_cohesive"] = F_MAX_COHESIVE
    return out


# ----------------------------------------------------------------------------- the study
#: the tunnel's widths (rows) and run lengths: tau grows as the width squared
TUNNEL_ROWS = (14, 17, 20, 24)
TUNNEL_TAU14 = 40_000.0
#: Gamma / G0 of the cohesive sides (below G0: they never stop; in (1, 4/3): they arrest at the
#: closed form's width), f_max of the threshold sides; the sides near their arrest creep (speed ~ G - Gamma)
SIDE_GAMMAS = (0.5, 0.9, 1.1, 1.2, 1.3)
SIDE_F_MAX = (0.007, 0.006, 0.005, 0.004)
SIDE_TAU = 120_000.0


def point(experiment: str, law: str, rows: int = 0, value: float = 0.0, quick: bool = False) -> dict:
    """One point of :func:`study` (a sweep task)."""
    if experiment == "tunnel":
        scale = (rows / 14.0) ** 2
        return tunnel_point(rows, law, TUNNEL_TAU14 * scale / (4 if quick else 1), steps=2 if quick else 4)
    return side_point(law, value, SIDE_TAU / (4 if quick else 1), rows0=14, ny=128)


def points(quick: bool = False) -> list[dict]:
    tunnel = [{"experiment": "tunnel", "law": law, "rows": n} for n in TUNNEL_ROWS[:1 if quick else None]
              for law in ("cohesive", "threshold")]
    sides = [{"experiment": "side", "law": "cohesive", "value": g} for g in SIDE_GAMMAS[:1 if quick else None]]
    sides += [{"experiment": "side", "law": "threshold", "value": f} for f in SIDE_F_MAX[:1 if quick else None]]
    return [{**p, "quick": quick} for p in tunnel + sides]


def extrapolated(runs: list[dict], least: float = 1.0, most: float = 8.0) -> float:
    """The Gamma (or f_max) at which the front's speed would vanish: a straight line through
    the runs' advances against their values, from the runs that moved at least ``least``
    columns (half a column is one node of the start-up creeping on, seen at 1.3 G_ss) but
    less than ``most`` (not run into the other front), extrapolated to zero (nan if fewer
    than two such runs).  In the overdamped steady state the speed is proportional to
    G_ss - Gamma, so this removes the bias of a finite run length that the bracket has."""
    pts = [(r["value"], r["advanced"]) for r in runs if least <= r["advanced"] < most]
    if len(pts) < 2 or len({v for v, _ in pts}) < 2:
        return float("nan")
    v, a = np.array(pts).T
    slope, icept = np.polyfit(v, a, 1)
    return float(-icept / slope) if slope < 0 else float("nan")


def table(results: dict) -> str:
    """The validation table (Markdown) of the study's results."""
    tunnel = sorted((r for r in results.values() if r["experiment"] == "tunnel"), key=lambda r: (r["rows"], r["law"]))
    side = sorted((r for r in results.values() if r["experiment"] == "side"), key=lambda r: (r["law"], r["value"]))
    lines = ["**Tunnel front** (channel between clamped rows; Gamma_c / G0 bracketed by bisection on 'still "
             "moving 2 columns', and where the speed extrapolates to zero; the threshold law's f_c likewise, and "
             "the Gamma that f_c stands for on the sides of the same width, Gamma_side (f_c / pull_side)^2 with C "
             "of docs/units.md):", "",
             "| rows | eps/eps_c | G_ss/G0 (HS) | G_ss/G0 (lattice) | cohesive Gamma_c/G0: bracket | speed -> 0 "
             "| vs HS | vs lattice | zone (nodes) | threshold f_c: bracket | speed -> 0 | its Gamma/G0 "
             "| its Gamma / G_ss |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    by = {}
    for r in tunnel:
        by.setdefault(r["rows"], {})[r["law"]] = r
    for n, laws in sorted(by.items()):
        c, t = laws.get("cohesive"), laws.get("threshold")
        r = c or t
        cells = [str(n), f"{1 / r['x']:.2f}", f"{r['hs_tunnel']:.3f}", f"{r['lattice_tunnel']:.3f}"]
        if c:
            g_c = extrapolated(c["runs"])
            zone = max((run["zone"] for run in c["runs"] if run["value"] == c["hi"]), default=float("nan"))
            cells += [f"{c['lo']:.3f}-{c['hi']:.3f}", f"{g_c:.3f}", f"{g_c / c['hs_tunnel'] - 1:+.1%}",
                      f"{g_c / c['lattice_tunnel'] - 1:+.1%}", f"{zone:g}"]
        else:
            cells += ["", "", "", "", ""]
        if t:  # a threshold front runs or stops (no slow creep near f_c): then the bracket's middle
            f_c = extrapolated(t["runs"])
            shown = f"{f_c:.4f}" if math.isfinite(f_c) else "runs or stops"
            f_c = f_c if math.isfinite(f_c) else 0.5 * (t["lo"] + t["hi"])
            g = t["side_gamma"] * (f_c / t["side_pull"]) ** 2
            cells += [f"{t['lo']:.4f}-{t['hi']:.4f}", shown, f"{g:.2f}", f"{g / t['hs_tunnel']:.2f}"]
        else:
            cells += ["", "", "", ""]
        lines.append("| " + " | ".join(cells) + " |")
    lines += ["", "**Straight sides** (a blister of 14 rows in a box 8 nodes long grown until it stops; mode-"
              "independent Gamma for the cohesive law; for the threshold law, C = Gamma k_b / f_max^2 with Gamma "
              "the G_side where its sides stopped):", "",
              "| law | Gamma/G0 or f_max | rows at the end | effective rows (sum of d) | closed form's rows "
              "| G_side/G0 at the end (HS) | G_side / Gamma | HS psi there |",
              "|---|---|---|---|---|---|---|---|"]
    for r in side:
        g_side = r["hs_side_final"]
        if r["law"] == "cohesive":
            value, ratio = f"{r['value']:g}", f"{g_side / r['value']:.2f}"
            hs_rows = (f"{r['hs_rows']:.1f}" if "hs_rows" in r else
                       "none: they never stop (Gamma < G0)" if r["value"] < 1 else "none: they never move")
        else:  # the Gamma the threshold's f_max stands for at the sides: G_side where they stopped
            c = g_side * G0(_params(eps=r["eps"], k_b=r["k_b"])) * r["k_b"] / r["value"] ** 2
            value, hs_rows, ratio = f"f_max = {r['value']:g}", "", f"(C = {c:.2f})"
        if r.get("reached_edge"):
            lines.append(f"| {r['law']} | {value} | ran to the box's edge ({r['rows']} rows at tau = {r['tau']:g}) | "
                         f"| {hs_rows} | | no arrest | |")
            continue
        lines.append(f"| {r['law']} | {value} | {r['rows']} | {r['effective']:.1f} | {hs_rows} | {g_side:.3f} | "
                     f"{ratio} | {side_mixity(r['x_final']):.0f} deg |")
    return "\n".join(lines) + "\n"


def figure_data(results: dict) -> dict:
    """What the plate figure (render.plots.plate_figure) draws: the closed forms' G_ss and
    G_side / G0 over sigma / sigma_c from 1 to past the widest run (log-spaced: runaway
    sides end at sigma / sigma_c of 100 and more), and per experiment (sigma / sigma_c, ...):
    the cohesive tunnel's bracket, its speed -> 0 and the lattice's G_ss; the Gamma each
    threshold f_c stands for; the cohesive sides' Gamma where they stopped, and whether
    they were still growing in the last quarter of the run or ran to the box's edge instead."""
    tunnel = [v for v in results.values() if v["experiment"] == "tunnel"]
    threshold = []
    for t in (v for v in tunnel if v["law"] == "threshold"):
        f_c = extrapolated(t["runs"])
        f_c = f_c if math.isfinite(f_c) else 0.5 * (t["lo"] + t["hi"])
        threshold.append((1 / t["x"], t["side_gamma"] * (f_c / t["side_pull"]) ** 2))
    sides = [(1 / s_["x_final"], s_["value"], bool(s_.get("reached_edge")) or s_["last_change"] > 0.75 * s_["tau"])
             for s_ in results.values() if s_["experiment"] == "side" and s_["law"] == "cohesive"]
    widest = max([8.0] + [x for x, *_ in sides] + [1 / v["x"] for v in tunnel])
    r = np.geomspace(1.0, 1.2 * widest, 400)
    return {"ratios": r, "tunnel": [tunnel_release(1 / v) for v in r], "side": [side_release(1 / v) for v in r],
            "cohesive": [(1 / c["x"], c["lo"], c["hi"], extrapolated(c["runs"]), c["lattice_tunnel"])
                         for c in tunnel if c["law"] == "cohesive"],
            "threshold": threshold, "sides": sides}


#: a point's node count at most, from its arguments (the sweep sizes its pool by it:
#: run_sweep's memory): the side runs' 128 rows of 6 widths, the tunnels' fewer rows
point.nodes = lambda rows, **_: 128 * 6 * max(1, round(max(rows, 14) * AREA))
