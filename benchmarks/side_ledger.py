"""Energy ledger of a straight blister's sides under the cohesive law.

The setup of taichi_film.studies.plate.side_arrest (cohesive, periodic box nx x ny, f64, a
seed of rows0 detached rows relaxed at f_max = inf with FIRE, Gamma = value * G0), but every
``every`` tau it records tau, the detached nodes, the sum of damage, sim.energy() (elastic +
interface stored) and sim.dissipated(); then, per group of intervals spanning >= 16 newly
detached nodes (a row on each side), the energy released and dissipated per failed node.

    python benchmarks/side_ledger.py 0.7 0.9 1.1 1.2 --tau 60000 --out renders/side_ledger.json

(about 20 s a value on one thread; also renders/side_ledger.md).  An older checkout runs it with
PYTHONPATH=<checkout> from outside the repository (docs/cohesive.md compares 16ee6c8's law).
"""
import argparse
import json
import math
import time

import numpy as np

import taichi_film
from taichi_film.model.lattice import PeriodicBox
from taichi_film.model.plate import G0
from taichi_film.model.simulation import Simulation
from taichi_film.studies import plate

A = math.sqrt(3.0) / 2.0


def ledger(value, tau, every=250.0, nx=8, ny=128, rows0=14):
    params = plate._params()
    first = (ny - rows0) // 2
    row = np.repeat(np.arange(ny), nx)
    band = (row >= first) & (row < first + rows0)
    with Simulation(params, PeriodicBox(nx, ny), precision="f64") as seed:  # f_max = inf, FIRE
        seed.detach(band)
        seed.set_displacements(plate._buckle(seed.displacements(), band, row, first, rows0, params.eps,
                                             plate._euler(params, rows0)))
        seed.relax(ftol=1e-7, max_steps=2_000_000)
        u = seed.displacements()
    edge_rows = (row < 4) | (row >= ny - 4)
    records = []

    def per_node(sim):  # the dissipated per node (None under a law without it)
        arrays = sim.state_arrays()
        return arrays["dissipated"].reshape(-1).astype(np.float64) if "dissipated" in arrays else None

    def record(sim):
        det = sim.detached()
        edge = bool(det[edge_rows].any())  # side_arrest stops within 4 rows of the box's edge
        records.append({"tau": sim.tau, "detached": int(det.sum()), "damage": float(sim.damage().sum()),
                        "energy": sim.energy(), "dissipated": sim.dissipated(), "edge": edge})
        q, d = per_node(sim), sim.damage()
        if q is not None:  # split into the nodes failed (d = 1) and the process zone (0 < d < 1)
            records[-1].update(dissipated_failed=float(q[d >= 1].sum()), dissipated_zone=float(q[d < 1].sum()))
        return not edge

    t0 = time.perf_counter()
    with plate._simulation(params, "cohesive", value, nx, ny) as sim:
        sim.detach(band)
        sim.set_displacements(u)
        record(sim)
        sim.run(tau, callback=record, every=every)
        q, d = per_node(sim), sim.damage()
        final = {"damage": d.tolist(), "dissipated": None if q is None else q.tolist()}
    return {"value": value, "gamma": value * G0(params), "G0": G0(params), "nx": nx, "ny": ny, "rows0": rows0,
            "every": every, "tau": tau, "reached_edge": records[-1]["edge"], "run_wall_s": time.perf_counter() - t0,
            "records": records, "final": final}


def groups(run, per=16):
    """Consecutive intervals merged until each group has >= ``per`` newly detached nodes (the
    relaxation after the last detachment is a last group with none), and the whole run."""
    r, nx, gA = run["records"], run["nx"], run["gamma"] * A
    cuts, start = [0], 0
    for i in range(1, len(r)):
        if r[i]["detached"] - r[start]["detached"] >= per:
            cuts.append(i)
            start = i
    if cuts[-1] != len(r) - 1:
        cuts.append(len(r) - 1)

    def span(a, b):
        n = r[b]["detached"] - r[a]["detached"]
        dE = r[b]["energy"] - r[a]["energy"]
        dD = r[b]["dissipated"] - r[a]["dissipated"]
        dd = r[b]["damage"] - r[a]["damage"]
        q = lambda x, y: x / y if y else None
        f = r[b].get("dissipated_failed")
        dF = None if f is None else f - r[a]["dissipated_failed"]
        return {"tau0": r[a]["tau"], "tau1": r[b]["tau"], "rows0": r[a]["detached"] / nx,
                "rows1": r[b]["detached"] / nx, "new_nodes": n, "d_damage": dd, "minus_dE": -dE, "dD": dD,
                "viscous": -dE - dD, "dD_per_node": q(dD, n * gA), "dD_per_damage": q(dD, dd * gA),
                "release_per_area": q(-dE, n * A * run["gamma"]),
                "dD_failed": dF, "dD_failed_per_node": None if dF is None else q(dF, n * gA),
                "dD_zone": None if dF is None else dD - dF}

    return [span(a, b) for a, b in zip(cuts, cuts[1:])], span(0, len(r) - 1)


def fmt(x, f):
    return "-" if x is None else format(x, f)


def table(run):
    rows, total = run["groups"], run["total"]
    out = [f"**Gamma/G0 = {run['value']:g}** (Gamma = {run['gamma']:.4e}, G0 = {run['G0']:.4e}; tau run "
           f"{run['records'][-1]['tau']:g}{', stopped at the box edge' if run['reached_edge'] else ''}; "
           f"wall {run['run_wall_s']:.0f} s)", "",
           "| tau | rows | new nodes | sum d increase | -dE | dD | viscous -dE-dD | dD/(n Gamma A) "
           "| dD/(dsum_d Gamma A) | -dE/(n A Gamma) | dD on failed nodes/(n Gamma A) | dD in the zone |",
           "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for g in rows + [dict(total, tau0="**total** " + format(total["tau0"], "g"))]:
        out.append(f"| {g['tau0'] if isinstance(g['tau0'], str) else format(g['tau0'], 'g')}-{g['tau1']:g} "
                   f"| {g['rows0']:g}->{g['rows1']:g} | {g['new_nodes']} | {g['d_damage']:.2f} "
                   f"| {g['minus_dE']:.4e} | {g['dD']:.4e} | {g['viscous']:.4e} | {fmt(g['dD_per_node'], '.3f')} "
                   f"| {fmt(g['dD_per_damage'], '.3f')} | {fmt(g['release_per_area'], '.3f')} "
                   f"| {fmt(g['dD_failed_per_node'], '.3f')} | {fmt(g['dD_zone'], '.3e')} |")
    q, d = run["final"]["dissipated"], np.array(run["final"]["damage"])
    if q is not None:  # each node failed in the run (the seed's were detached, with nothing dissipated)
        q = np.array(q)[(d >= 1) & (np.array(q) > 0)] / (run["gamma"] * A)
        if q.size:
            out += ["", f"Per failed node at the end, dissipated / (Gamma A): {q.size} nodes, mean {q.mean():.4f}, "
                        f"min {q.min():.4f}, max {q.max():.4f}"]
    return "\n".join(out) + "\n"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("values", type=float, nargs="+", help="Gamma / G0")
    ap.add_argument("--tau", type=float, default=60_000.0)
    ap.add_argument("--every", type=float, default=250.0)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--out", default="renders/side_ledger.json")
    a = ap.parse_args()
    taichi_film.init("cpu", "f64", threads=a.threads)
    runs = []
    for v in a.values:
        t0 = time.perf_counter()
        run = ledger(v, a.tau, a.every)
        run["wall_s"] = time.perf_counter() - t0
        run["groups"], run["total"] = groups(run)
        runs.append(run)
        print(table(run), flush=True)
        with open(a.out, "w") as f:
            json.dump({"package": taichi_film.__file__, "threads": a.threads, "runs": runs}, f, indent=1)
    with open(a.out.rsplit(".", 1)[0] + ".md", "w") as f:
        f.write("\n".join(table(r) for r in runs))


if __name__ == "__main__":
    main()
