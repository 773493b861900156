"""The delamination regime map: one run of the paper's protocol per point, classified.

    from taichi_film.studies.regimes import delamination_point
    result = delamination_point(eps=0.07, k_h=0.01)          # a JSON-able dict
    result["morphology"]                                      # e.g. "branching_network"

A point is the protocol of :mod:`taichi_film.studies.protocol` (the same seed, stage 1 and
stage 2 as the scenes) on a periodic ``size`` x ``size`` lattice, run until its class
is **settled** or to its end time, whichever comes first.  The rule, checked every
``check_every`` tau of stage 2:

1. the delaminated fraction reached ``complete`` (0.9): the film is almost completely
   delaminated and can only become more so (detachment is irreversible);
2. no node detached over the second half of the run so far, and the run is at least
   ``min_tau`` long: the delaminated region has stopped (the "fraction flat over the
   second half" of Fig. 7); since detachment needs a force that keeps rising, a state
   quiet for as long as it took to grow is taken as final;
3. otherwise the run goes to the end time: the paper's longest time for the substrate
   stiffness (:func:`end_tau_for`).

The final detached mask and fraction history go to
:func:`taichi_film.analysis.morphology.classify_morphology`; the heights and attached flags
are returned as arrays (``"_arrays"``), which the sweep runner stores beside the
point's JSON (for thumbnails).
"""
from __future__ import annotations

import math
import time

import numpy as np

from .catalogue import PAPER_BOUNDARIES, PAPER_CASES, SEC3_STATEMENTS

__all__ = ["end_tau_for", "delamination_point", "reclassify", "scalar_rows", "boundaries", "map_data",
           "thumbnail_data", "classify_run", "statement_holds", "window_of", "window_data"]

def statement_holds(name: str, result: dict, settled: float = 0.02) -> bool:
    """Whether a finished point shows the statement's class.  ``"spreading"`` (Fig. 6)
    holds for an almost complete film, or one that grew at least twice the seed and
    still grew by ``settled`` (relative) over the last quarter of its run."""
    wanted = SEC3_STATEMENTS[name].wanted
    if wanted == "spreading":
        return result["morphology"] == "almost_complete" or (
            result["growth_ratio"] >= 2.0 and result["late_growth"] >= settled and result["stopped"] != "quiet")
    return result["morphology"] == wanted


def check_sweep(size: int, workers: int | None) -> None:
    """The flags every sweep of points shares: ``size`` (even, >= 50 for the 24 l0 seed),
    ``workers`` (None: all cores) and whether one point of that size fits in this
    machine's memory (the sweep runs as many at once as fit: :func:`run_sweep`'s ``memory``);
    ValueError naming the flag otherwise."""
    if size < 50 or size % 2:
        raise ValueError(f"--size={size} is out of range: an even number >= 50 (the seed is 24 l0 long)")
    check_workers(workers, size * size, f"--size={size}")


def check_workers(workers: int | None, nodes: int, what: str = "a point", hint: str = "give a smaller --size") -> None:
    """``workers`` (None: all cores) is a positive integer and one point of ``nodes`` nodes
    fits in this machine's memory alone; ValueError naming --workers or ``what`` otherwise."""
    from ..model.resources import check_fits, point_bytes

    import os

    most = 4 * (os.cpu_count() or 1)
    if workers is not None and not 1 <= workers <= most:
        raise ValueError(f"--workers={workers} is out of range: a positive integer, at most {most} "
                         "(processes beyond the cores only wait)")
    check_fits(f"{what}: one point", nodes, point_bytes(nodes) / nodes, hint=f"not even one fits: {hint}")


def end_tau_for(k_h: float) -> float:
    """The paper's end time for a substrate stiffness: 2e5 for the stiff substrate of
    Figs. 6-7 (k_h >= 0.5), else 1e5 (Fig. 9, the longest of the soft-substrate runs)."""
    return 2e5 if k_h >= 0.5 else 1e5


def grow_until_settled(sim, end_tau: float, check_every: float, min_tau: float, complete: float,
                       snapshots=(), taken=None):
    """Stage 2 until ``end_tau``, stopping early once the film is almost all detached
    ("complete") or, past ``min_tau``, no node detached over the second half of the run
    ("quiet").  Returns (taus, fractions every ``check_every``, last growth tau, reason).
    ``snapshots``: times (tau) at which to append (tau, heights, attached) to the list
    ``taken``, at the first check at or after each (the run is the same with or without);
    those after an early stop get the final state."""
    pending = sorted(snapshots)

    def take(every_left: bool = False):
        while pending and (every_left or sim.tau >= pending[0] - 1e-9):
            pending.pop(0)
            taken.append((sim.tau, sim.heights().astype(np.float32), sim.attached()))

    taus, fractions = [0.0], [sim.delaminated_fraction()]
    last_change, reason = 0.0, "end_time"
    dtau = sim.params.dtau
    step = max(1, int(round(check_every / dtau)))
    while sim.tau < end_tau - 1e-9:
        sim.step(min(step, int(math.ceil((end_tau - sim.tau) / dtau - 1e-9))))
        taus.append(sim.tau)
        fractions.append(sim.delaminated_fraction())
        take()
        if fractions[-1] != fractions[-2]:
            last_change = sim.tau
        if fractions[-1] >= complete:
            reason = "complete"
            break
        if sim.tau >= min_tau and sim.tau - last_change >= 0.5 * sim.tau:
            reason = "quiet"
            break
    take(every_left=True)
    return taus, fractions, last_change, reason


def _state_arrays(sim, taken) -> dict:
    """The final heights and attached mask, and the snapshots ``taken`` (grow_until_settled's)."""
    arrays = {"heights": sim.heights().astype(np.float32), "attached": sim.attached()}
    if taken:
        arrays.update(snap_heights=np.stack([t[1] for t in taken]), snap_attached=np.stack([t[2] for t in taken]))
    return arrays


def _check_point(end_tau: float, check_every: float, size: int, seed_length: float, seed_width: float) -> float:
    """A point's end time, or ValueError naming the argument that is out of range."""
    if not (math.isfinite(end_tau) and end_tau > 0):
        raise ValueError(f"end_tau={end_tau!r} is out of range: a positive number")
    if not check_every > 0:
        raise ValueError(f"check_every={check_every!r} is out of range: a positive number")
    if max(seed_length, seed_width) > 0.5 * size:
        raise ValueError(f"size={size} is too small for a {seed_length:g} x {seed_width:g} seed")
    return end_tau


def _point_params(params):
    """``params`` at the paper's dtau = 0.3 where the step is stable at it, else at 0.9 of
    the stable step (a film stiffer than the paper's, k_b > 0.096)."""
    from ..model.integrators import stable_dtau

    return params if 0.3 < stable_dtau(params) else params.replace(dtau=0.9 * stable_dtau(params))


def _point_law(params, gamma_over_g0, shear_ratio, rule, lam):
    """The cohesive law of a map point at Gamma_I = gamma_over_g0 x G0 of its eps, or None."""
    if gamma_over_g0 is None:
        return None
    from ..model.laws.cohesive import CohesiveLaw
    from ..model.plate import G0

    return CohesiveLaw(gamma=gamma_over_g0 * G0(params), shear_ratio=shear_ratio, rule=rule, lam=lam)


def _disorder_f_max(sim, f_max: float, spread: float, length: float, random_seed: int) -> None:
    """f_max per node from the lognormal field of .disorder, drawn from the point's seed."""
    from .disorder import factors, gaussian_field, rng_of

    g = gaussian_field(sim.anchors(), sim.box, length, rng_of(random_seed), sim.params.substrate_spacing)
    sim.set_f_max(f_max * factors(g, spread))


def delamination_point(eps: float, k_h: float, f_max: float = 0.03, size: int = 120, k_b: float = 0.05,
                       seed_length: float = 24.0, seed_width: float = 8.0, seed_angle: float = 0.35,
                       stage1_tolerance: float = 1e-5, end_tau: float | None = None, random_seed: int = 1,
                       precision: str = "f32", check_every: float = 100.0, min_tau: float = 2000.0,
                       complete: float = 0.9, rest_delta: float | None = "default",
                       gamma_over_g0: float | None = None, shear_ratio: float = 1.0, rule: str = "bk",
                       lam: float | None = None, disorder_spread: float = 0.0, disorder_length: float = 5.0,
                       snapshots=()) -> dict:
    """Run the protocol at one point and classify the final state (the sweep's task).
    ``rest_delta``: skip the film at rest (Simulation's; default simulation.REST_DELTA,
    None for the full lattice).  ``gamma_over_g0``: the cohesive law instead of the
    threshold, with Gamma_I = gamma_over_g0 x G0 of the point's eps (plate theory's flat-film
    energy, model.plate.G0), ``f_max`` its peak opening force, and ``shear_ratio``,
    ``rule``, ``lam`` as CohesiveLaw's (mode-independent by default).  ``disorder_spread``:
    f_max per node from the lognormal random field of :mod:`.disorder` (correlation length
    ``disorder_length``), drawn from ``random_seed``.  ``snapshots``: times (tau) whose
    states are also kept (``snapshot_tau``, and the arrays ``snap_heights``, ``snap_attached``;
    :func:`grow_until_settled`)."""
    from ..model.lattice import PeriodicBox
    from ..analysis.morphology import MorphologyThresholds, classify_morphology
    from ..model.params import Params
    from .protocol import Seed, Stage1, relax_seed, seed_film, start_stage2
    from ..model.simulation import Simulation
    from ..model.stepping import REST_DELTA

    rest_delta = REST_DELTA if rest_delta == "default" else rest_delta
    start = time.perf_counter()
    params = _point_params(Params(eps=eps, k_h=k_h, k_b=k_b, k_nu=0.0, f_max=f_max, dtau=0.3))
    end_tau = _check_point(float(end_tau if end_tau is not None else end_tau_for(k_h)), check_every, size,
                           seed_length, seed_width)
    law = _point_law(params, gamma_over_g0, shear_ratio, rule, lam)
    with Simulation(params, PeriodicBox(size, size), precision=precision, rest_delta=rest_delta,
                    cohesive=law) as sim:
        mask = seed_film(sim, Seed(length=seed_length, width=seed_width, angle=seed_angle),
                         np.random.default_rng(random_seed))
        seed_fraction = float(mask.mean())
        stage1_steps, settled1 = relax_seed(sim, Stage1(tolerance=stage1_tolerance))
        start_stage2(sim, f_max)
        if disorder_spread > 0:
            _disorder_f_max(sim, f_max, disorder_spread, disorder_length, random_seed)
        taken = []
        taus, fractions, last_change, reason = grow_until_settled(sim, end_tau, check_every, min_tau, complete,
                                                                  snapshots, taken)
        morphology, measures = classify_morphology(taus, fractions, sim.detached(), sim.nx, sim.ny, seed_fraction,
                                                   MorphologyThresholds(complete=complete))
        energy, tau, arrays = sim.energy(), sim.tau, _state_arrays(sim, taken)
    return {
        "eps": eps, "k_h": k_h, "f_max": f_max, "size": size, "seed_length": seed_length,
        "seed_width": seed_width, "seed_angle": seed_angle, "stage1_tolerance": stage1_tolerance,
        "random_seed": random_seed, "precision": precision, "complete": complete,
        **({"disorder_spread": disorder_spread, "disorder_length": disorder_length} if disorder_spread > 0 else {}),
        "adhesion": None if law is None else law.record(), "history_tau": taus, "history_fraction": fractions,
        "morphology": morphology, **measures, "seed_fraction": seed_fraction, "energy": energy,
        "tau": tau, "end_tau": end_tau, "stopped": reason, "last_growth_tau": last_change,
        "stage1_steps": stage1_steps, "stage1_settled": settled1, "active_fraction": sim.active_fraction(),
        "rest_delta": rest_delta if sim.skipping else None,
        **({"snapshots": sorted(snapshots), "snapshot_tau": [t[0] for t in taken]} if snapshots else {}),
        "seconds": time.perf_counter() - start, "_arrays": arrays,
    }


# ------------------------------------------------------------------ the map and the numbers of its figures


def reclassify(result: dict, attached: np.ndarray) -> dict:
    """The result with its class recomputed from its stored history and final mask by
    the current classifier (so the map follows a change of thresholds without a rerun)."""
    from ..analysis.morphology import MorphologyThresholds, classify_morphology

    size = int(result["size"])
    morphology, measures = classify_morphology(result["history_tau"], result["history_fraction"],
                                               ~np.asarray(attached, bool).ravel(), size, size,
                                               result["seed_fraction"],
                                               MorphologyThresholds(complete=result.get("complete", 0.9)))
    return {**result, **measures, "morphology": morphology}


def scalar_rows(results) -> list[dict]:
    """The sweep's results without their histories, sorted by (k_h, eps); a cohesive
    point's Gamma_I / G0 and shear ratio as columns of their own (``gamma_over_g0``,
    ``shear_ratio``), read from its law's record."""
    from ..model.params import Params
    from ..model.plate import G0

    rows = []
    for r in results:
        row = {k: v for k, v in r.items() if not isinstance(v, (list, dict))}
        law = r.get("adhesion")
        if isinstance(law, dict) and "gamma" in law:
            row["gamma_over_g0"] = round(law["gamma"] / G0(Params(eps=r["eps"])), 6)
            row["shear_ratio"] = law.get("shear_ratio", 1.0)
        rows.append(row)
    return sorted(rows, key=lambda r: (r["k_h"], r["eps"]))


def line_of(row) -> tuple:
    """The line of the map a point belongs to: (k_h, end time, Gamma/G0 or None)."""
    return row["k_h"], row["end_tau"], row.get("gamma_over_g0")


def map_lines(rows) -> list[tuple]:
    """The lines of the map, (k_h, end_tau, Gamma/G0 or None) each, stiffest substrate
    last, and on one substrate the longest run and the weakest interface first."""
    return sorted({line_of(r) for r in rows}, key=lambda kt: (kt[0], -kt[1], kt[2] or 0.0))


def line_label(line) -> str:
    k, t, g = line
    return f"{k:g}\n(to {t:.2g})" + ("" if g is None else f"\n$\\Gamma$ = {g:g} $G_0$")


def boundaries(rows) -> list[dict]:
    """Each change of class along eps on a line of the map, seed by seed: the eps on
    either side and the midpoint (the measured boundary, uncertain by half the step)."""
    found = []
    seeds = sorted({r.get("random_seed", 1) for r in rows})
    for k_h, end_tau, g in map_lines(rows):
        for seed in seeds:
            line = sorted((r for r in rows if line_of(r) == (k_h, end_tau, g) and r.get("random_seed", 1) == seed),
                          key=lambda r: r["eps"])
            for a, b in zip(line, line[1:]):
                if a["morphology"] != b["morphology"]:
                    found.append({"k_h": k_h, "end_tau": end_tau, **({} if g is None else {"gamma_over_g0": g}),
                                  **({} if len(seeds) == 1 else {"random_seed": seed}),
                                  "below": a["morphology"], "above": b["morphology"],
                                  "eps_below": a["eps"], "eps_above": b["eps"], "eps": 0.5 * (a["eps"] + b["eps"])})
    return found


def boundary_spread(found, seeds: int) -> list[dict]:
    """The boundaries of several seeds taken together: per line and change of class, in how
    many of the ``seeds`` it is seen (and how many times in all: a seed may cross it twice),
    where (mean, std, lowest and highest midpoint) and whether it is sharp (every seed has
    it once, in the same grid interval)."""
    groups: dict = {}
    for b in found:
        key = (b["k_h"], b["end_tau"], b.get("gamma_over_g0"), b["below"], b["above"])
        groups.setdefault(key, []).append((b.get("random_seed", 1), b["eps"]))
    out = []
    for (k, t, g, below, above), seen in sorted(groups.items(),
                                                key=lambda kv: (kv[0][0], -kv[0][1], min(e for _, e in kv[1]))):
        e = np.asarray([eps for _, eps in seen])
        having = len({seed for seed, _ in seen})
        out.append({"k_h": k, "end_tau": t, **({} if g is None else {"gamma_over_g0": g}), "below": below,
                    "above": above, "seeds": having, "of": seeds, "times": len(e), "eps_mean": float(e.mean()),
                    "eps_std": float(e.std(ddof=1)) if e.size > 1 else 0.0, "eps_lo": float(e.min()),
                    "eps_hi": float(e.max()), "sharp": bool(having == seeds == len(e) and e.min() == e.max())})
    return out


def cell_shares(rows) -> dict:
    """Per cell of the map, (eps, *line): each class's share of its seeds, in the order of
    the classes (analysis.morphology.MORPHOLOGIES), and the mean delaminated fraction."""
    from ..analysis.morphology import MORPHOLOGIES

    cells: dict = {}
    for r in rows:
        cells.setdefault((r["eps"], *line_of(r)), []).append(r)
    out = {}
    for key, members in cells.items():
        shares = {c: sum(m["morphology"] == c for m in members) / len(members) for c in MORPHOLOGIES}
        out[key] = {"shares": {c: v for c, v in shares.items() if v > 0}, "seeds": len(members),
                    "fraction": float(np.mean([m["fraction"] for m in members])),
                    "modal": max(shares, key=lambda c: (shares[c], -MORPHOLOGIES.index(c)))}
    return out


def present_classes(rows) -> list[str]:
    """The classes the rows reach, in the classes' order."""
    from ..analysis.morphology import MORPHOLOGIES

    return [c for c in MORPHOLOGIES if any(r["morphology"] == c for r in rows)]


def map_data(rows, paper_cases: dict = PAPER_CASES) -> dict:
    """What the regime map (render.regimes.map_figure) draws: the lines' labels, the eps
    grid and its step, each cell (eps, line, class shares, its label, seeds), the measured
    boundaries between the classes most seeds reach (eps, line), the paper's cases as
    (name, eps, line, class) on the line of their k_h whose end time is nearest theirs,
    and the paper's boundaries (eps, line)."""
    lines = map_lines(rows)
    eps = sorted({r["eps"] for r in rows})
    cells = cell_shares(rows)
    drawn = [(e, lines.index(tuple(line)), c["shares"],
              f"{c['fraction']:.2f}" + (f"\n{c['seeds']} seeds" if c["seeds"] > 1 else ""), c["seeds"])
             for (e, *line), c in cells.items()]
    modal = [{**dict(zip(("k_h", "end_tau", "gamma_over_g0"), line)), "eps": e, "morphology": c["modal"]}
             for (e, *line), c in cells.items()]
    stars = []
    for name, (e, k, cls, t) in paper_cases.items():
        candidates = [(abs(math.log(lt / t)), lines.index((lk, lt, g))) for lk, lt, g in lines if lk == k and g is None]
        if candidates:
            stars.append((name, e, min(candidates)[1], cls))
    paper = [(e, y) for e, k in PAPER_BOUNDARIES for y, (lk, _, g) in enumerate(lines)
             if lk == k and g is None and eps[0] <= e <= eps[-1]]
    return {"labels": [line_label(line) for line in lines], "eps": eps,
            "step": min(np.diff(eps)) if len(eps) > 1 else 0.005, "cells": drawn,
            "boundaries": [(b["eps"], lines.index(line_of(b))) for b in boundaries(modal)], "stars": stars,
            "paper_boundaries": paper, "present": present_classes(rows),
            "threshold": any(g is None for *_, g in lines), "all_threshold": all(g is None for *_, g in lines),
            "several_seeds": any(c["seeds"] > 1 for c in cells.values())}


def thumbnail_data(rows, images: dict) -> dict:
    """What the thumbnails (render.regimes.thumbnail_figure) draw: ``images`` maps
    (eps, *line_of(point)) to an RGB image; a row per line (its label, and per eps the
    image and its class, or None), the stiffest substrate first."""
    lines = [kt for kt in reversed(map_lines(rows)) if any(key[1:] == kt for key in images)]
    eps = sorted({key[0] for key in images})
    classes = {(r["eps"], *line_of(r)): r["morphology"] for r in rows}
    out = []
    for k, t, g in lines:
        label = f"$k_h$={k:g}\n$\\tau$ {t:.2g}" + ("" if g is None else f"\n$\\Gamma$={g:g}$G_0$")
        out.append((label, [(images[(e, k, t, g)], classes.get((e, k, t, g), "")) if (e, k, t, g) in images else None
                            for e in eps]))
    return {"rows": out, "eps": eps}


def window_data(rows, cases, window=None) -> dict:
    """What the window figure (render.regimes.window_figure) draws: a row per statement of
    ``cases``, a cell per factor c (x, y, class shares, seeds that hold, seeds, mean
    fraction), the ticks and labels, and the ``window`` (of :func:`window_of`) as indices."""
    from ..analysis.morphology import MORPHOLOGIES

    cs = sorted({r["c"] for r in rows})
    grouped: dict = {}
    for r in rows:  # several seeds: a cell per (case, c), its classes side by side, the share that holds
        grouped.setdefault((r["case"], r["c"]), []).append(r)
    cells = []
    for (case, c), members in grouped.items():
        shares = {cls: sum(m["morphology"] == cls for m in members) / len(members) for cls in MORPHOLOGIES}
        cells.append((cs.index(c), len(cases) - 1 - cases.index(case), {k: v for k, v in shares.items() if v},
                      sum(bool(m["holds"]) for m in members), len(members),
                      float(np.mean([m["fraction"] for m in members]))))
    labels = [f"{n}: eps {SEC3_STATEMENTS[n].eps:g}, k_h {SEC3_STATEMENTS[n].k_h:g}\n"
              f"want {SEC3_STATEMENTS[n].wanted.replace('_', ' ')}" for n in cases]
    ticks = [("sqrt3" if abs(c - math.sqrt(3)) < 1e-12 else f"{c:g}") + f"\n{c * 0.03:.4f}" for c in cs]
    return {"cells": cells, "ticks": ticks, "labels": labels, "present": present_classes(rows),
            "window": None if not window else (cs.index(window[0]), cs.index(window[1])),
            "window_note": "" if not window else f";\nall hold for c = {window[0]:.3g}-{window[1]:.3g} (box)"}


def classify_run(folder) -> tuple[str, dict]:
    """The class of a finished scene run, from its ``params.json`` (seed, lattice),
    ``metrics.csv`` (fraction history) and ``final_state.npz`` (detached mask)."""
    import csv
    import json
    from pathlib import Path

    from ..model.lattice import box_size, reference_positions
    from ..analysis.morphology import classify_morphology
    from .protocol import Seed

    folder = Path(folder)
    record = json.loads((folder / "params.json").read_text())
    n, eps = int(record["size"]), float(record["params"]["eps"])
    with open(folder / "metrics.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    with np.load(folder / "final_state.npz") as state:
        detached = state["detached"]
    seed = Seed(**{k: tuple(v) if isinstance(v, list) else v for k, v in record["seed"].items()})
    spacing = float(record["params"]["l0"]) * (1.0 - eps)
    seed_fraction = float(seed.mask(reference_positions(n, n, spacing), box_size(n, n, spacing)).mean())
    return classify_morphology([float(r["tau"]) for r in rows], [float(r["delaminated_fraction"]) for r in rows],
                               detached, n, n, seed_fraction)


def window_of(rows, cases, cs, centre: float = math.sqrt(3.0)):
    """The window of the factor c: the smallest and largest grid value of the unbroken
    run of grid points, around the one nearest ``centre``, at which every case was run
    and holds (rows: dicts with ``case``, ``c``, ``holds``); None where none does."""
    cs = sorted(cs)
    holds: dict = {}
    for r in rows:
        holds.setdefault(r["c"], {})[r["case"]] = bool(r["holds"])
    good = [c for c in cs if set(holds.get(c, {})) >= set(cases) and all(holds[c][n] for n in cases)]
    if not good:
        return None
    i = j = cs.index(min(good, key=lambda c: abs(c - centre)))
    while i > 0 and cs[i - 1] in good:
        i -= 1
    while j < len(cs) - 1 and cs[j + 1] in good:
        j += 1
    return cs[i], cs[j]


#: a point's node count, from its arguments (the sweep sizes its pool by it: run_sweep's memory)
delamination_point.nodes = lambda size, **_: size * size
