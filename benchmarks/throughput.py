"""Throughput of the whole overdamped step (forces, detachment, update), in M node-steps/s.

    python benchmarks/throughput.py                 # CPU, f32 and f64, all sizes, both peers
    python benchmarks/throughput.py --arch cuda --sizes 300 2048 4096 --no-peers

Periodic lattices of 64^2 ... 2048^2 nodes and the paper's 24 x 200 stripe, in f32
and f64, and two peers of the same model and gather algorithm kept in
benchmarks/peers.py: vectorised NumPy and Numba (prange; ``pip install -e .[bench]``).
Before timing, the three implementations must agree on the forces of a random
configuration to 1e-10 (relative, f64), so the race is fair.  Prints a table and
writes JSON (default benchmarks/results/throughput.json).
"""
import argparse
import json
import math
import platform
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import peers  # noqa: E402

import taichi_film as tf  # noqa: E402
from taichi_film.model import backend  # noqa: E402
from taichi_film.model.lattice import neighbour_table  # noqa: E402
from taichi_film.studies.protocol import Seed, seed_film  # noqa: E402

FILM = ["stretching", "bending", "poisson"]


def field_bytes_per_node(sim) -> float:
    total = 0
    for f in vars(sim._fields).values():
        if hasattr(f, "shape") and hasattr(f, "dtype"):
            n = int(np.prod(f.shape)) if f.shape else 1
            width = getattr(f, "n", 1) * getattr(f, "m", 1) if hasattr(f, "n") else 1
            total += n * width * np.dtype(backend.ti.lang.util.to_numpy_type(f.dtype)).itemsize
    return total / sim.nodes


def delamination_state(sim, rng):
    """A representative state: an attached film with a buckled detached seed."""
    seed_film(sim, Seed(length=min(24, sim.nx / 3), width=min(8, sim.nx / 8)), rng)


def time_steps(step, nodes, seconds, batch=None):
    """M node-steps/s of ``step(batch)`` called for ``seconds``; ``batch`` defaults to
    ~2e6 node-steps per call (one step per call at 2048^2).  The simulations are timed
    in calls of ``check_every`` = 100 steps, as a scene calls them between its events
    (a call of the lane step packs and unpacks the state: 3.5 steps' worth at 2048^2)."""
    step(2)  # warm up (compiles)
    n, start = 0, time.perf_counter()
    batch = batch or max(1, int(2e6 // nodes))
    while time.perf_counter() - start < seconds:
        step(batch)
        n += batch
    return n * nodes / (time.perf_counter() - start) / 1e6


def agreement(rng):
    """Film forces of Taichi, NumPy and Numba on a random configuration (f64)."""
    params = tf.Params(k_b=0.2, k_nu=0.16, eps=0.05, dtau=0.1)
    nx = ny = 32
    with tf.Simulation(params, tf.PeriodicBox(nx, ny), precision="f64") as sim:
        u = rng.normal(0, 0.1, (sim.nodes, 3))
        u[:, 2] = np.abs(u[:, 2])
        sim.set_displacements(u, lift_attached=True)  # a probe of the forces, attached nodes lifted too
        f_taichi = sim.forces(FILM)
        ref = sim._fields.ref.to_numpy().astype(np.float64)
    nbr = neighbour_table(nx, ny)
    g = peers.numpy_bond_gradients(u, nbr, ref, params.k_s, params.k_b, params.k_nu, params.l0)
    f_numpy = peers.numpy_film_force(g, nbr)
    errors = {"numpy": float(np.linalg.norm(f_numpy - f_taichi) / np.linalg.norm(f_taichi))}
    try:
        stepper = peers.NumbaStepper(u.copy(), np.zeros(sim.nodes, np.int8), np.zeros(sim.nodes), np.zeros(sim.nodes),
                                     nbr, ref, params.k_s, params.k_b, params.k_nu, params.l0, params.dtau)
        errors["numba"] = float(np.linalg.norm(stepper.forces() - f_taichi) / np.linalg.norm(f_taichi))
    except ImportError:
        errors["numba"] = None
    return errors


def peer_state(nx, ny, dtype, rng):
    params = tf.Params(eps=0.07, k_h=0.01)
    with tf.Simulation(params, tf.PeriodicBox(nx, ny), precision="f64") as sim:
        delamination_state(sim, rng)
        u, status = sim.displacements().astype(dtype), sim.status().copy()
        ref = sim._fields.ref.to_numpy().astype(dtype)
        k_h = sim.k_h().astype(dtype)
    f_max = np.full(nx * ny, params.f_max, dtype)
    return params, u, status, k_h, f_max, neighbour_table(nx, ny), ref


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--arch", default="cpu")
    parser.add_argument("--threads", type=int, default=None)
    parser.add_argument("--sizes", type=int, nargs="+", default=[64, 128, 300, 1024, 2048])
    parser.add_argument("--precisions", nargs="+", default=["f32", "f64"])
    parser.add_argument("--seconds", type=float, default=2.0, help="wall time per measurement")
    parser.add_argument("--no-peers", action="store_true")
    parser.add_argument("--layout", choices=["auto", "nodes", "lanes", "tiles"], default="auto",
                        help="the step's layout (Simulation's layout; default auto: lanes where they apply)")
    parser.add_argument("--peer-sizes", type=int, nargs="+", default=[64, 300])
    parser.add_argument("--json", type=Path, default=Path(__file__).parent / "results" / "throughput.json")
    args = parser.parse_args(argv)

    tf.init(arch=args.arch, precision="f64", threads=args.threads)
    rng = np.random.default_rng(7)
    results = {"machine": {"platform": platform.platform(), "processor": platform.processor(),
                           "cores": backend.available_cores(), "threads": args.threads or backend.available_cores(),
                           "arch": args.arch}, "taichi": [], "peers": [], "agreement": None}
    if not args.no_peers:
        results["agreement"] = agreement(rng)
        bad = {k: v for k, v in results["agreement"].items() if v is not None and not v < 1e-10}
        if bad:
            sys.exit(f"the peers disagree with taichi_film on the forces: {bad}")
        print("forces agree (relative, f64):", {k: (f"{v:.1e}" if v is not None else "numba missing")
                                                for k, v in results["agreement"].items()})

    cases = [(f"{n}^2", tf.PeriodicBox(n, n)) for n in args.sizes] + [("stripe 24x200", tf.Stripe(200, 24))]
    params = tf.Params(eps=0.07, k_h=0.01)
    print(f"\n{'lattice':>14} {'nodes':>9} {'prec':>5} {'lanes':>5} {'M node-steps/s':>15} {'bytes/node':>11}")
    for label, geometry in cases:
        for precision in args.precisions:
            p = params if isinstance(geometry, tf.PeriodicBox) else tf.Params(eps=0.02)
            with tf.Simulation(p, geometry, precision=precision, layout=args.layout) as sim:
                if isinstance(geometry, tf.PeriodicBox):
                    delamination_state(sim, rng)
                else:
                    u = sim.displacements()
                    u[sim.detached(), 2] = 0.1
                    sim.set_displacements(u)
                rate = time_steps(sim.step, sim.nodes, args.seconds, batch=sim.check_every)
                mem = field_bytes_per_node(sim)
                lanes = sim.lanes
            results["taichi"].append({"lattice": label, "nodes": geometry.nodes, "precision": precision,
                                      "lanes": lanes, "mnodesteps": rate, "bytes_per_node": mem})
            print(f"{label:>14} {geometry.nodes:>9} {precision:>5} {lanes or '-':>5} {rate:>15.2f} {mem:>11.0f}")

    if not args.no_peers:
        print(f"\n{'peer':>14} {'lattice':>9} {'prec':>5} {'M node-steps/s':>15}")
        for n in args.peer_sizes:
            for precision in args.precisions:
                dtype = np.float32 if precision == "f32" else np.float64
                p, u, status, k_h, f_max, nbr, ref = peer_state(n, n, dtype, rng)
                step = lambda k: [peers.numpy_step(u, status, k_h, f_max, nbr, ref, p.k_s, p.k_b, p.k_nu, p.l0, p.dtau)
                                  for _ in range(k)]
                rate = time_steps(step, n * n, min(args.seconds, 3.0))
                results["peers"].append({"peer": "numpy", "lattice": f"{n}^2", "precision": precision, "mnodesteps": rate})
                print(f"{'numpy':>14} {f'{n}^2':>9} {precision:>5} {rate:>15.2f}")
                try:
                    p, u, status, k_h, f_max, nbr, ref = peer_state(n, n, dtype, rng)
                    stepper = peers.NumbaStepper(u, status, k_h, f_max, nbr.astype(np.int32), ref,
                                                 p.k_s, p.k_b, p.k_nu, p.l0, p.dtau)
                    if args.threads:
                        stepper.numba.set_num_threads(args.threads)
                    rate = time_steps(stepper.step, n * n, args.seconds)
                    results["peers"].append({"peer": "numba", "lattice": f"{n}^2", "precision": precision,
                                             "mnodesteps": rate})
                    print(f"{'numba':>14} {f'{n}^2':>9} {precision:>5} {rate:>15.2f}")
                except ImportError:
                    print(f"{'numba':>14}  not installed (pip install -e .[bench])")

    by = {(r["lattice"], r["precision"]): r["mnodesteps"] for r in results["taichi"]}
    summary = {}
    if ("300^2", "f32") in by:
        summary["f64_over_f32_at_300"] = by.get(("300^2", "f64"), math.nan) / by[("300^2", "f32")]
        if ("2048^2", "f32") in by:
            summary["cost_per_node_2048_over_300_f32"] = by[("300^2", "f32")] / by[("2048^2", "f32")]
    for r in results["peers"]:
        if (r["lattice"], r["precision"]) in by:
            n = r["lattice"].split("^")[0]
            summary[f"taichi_over_{r['peer']}_at_{n}_{r['precision']}"] = by[(r["lattice"], r["precision"])] / r["mnodesteps"]
    results["summary"] = summary
    print("\nsummary:", json.dumps({k: round(v, 2) for k, v in summary.items()}))
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps(results, indent=2))
    print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
