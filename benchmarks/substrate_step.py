"""What a compliant substrate costs per node-step, beside the rigid step, in one run.

    python benchmarks/substrate_step.py                       # 256^2 f32, E_f'/E_s' = 300
    python benchmarks/substrate_step.py --sizes 256 512 --precisions f32 f64 --ratios 30 300 3000

Each case times, on one wrinkling state (the flat film under eps = 1.5 eps_c of the
half-space, seeded with heights of 1e-3 l0), the paper's rigid step, the Winkler step (its
spring in the same kernels), and the half-space step at its own solve interval (``every``
chosen by the lag rule, taichi_film.model.substrate.SurfaceSolver.every) and at every = 10,
all in the layout a scene picks (``auto``: lanes where they pay), called in batches of 100
steps as a scene calls them.  Interleaved repeats (``--repeats``) give the spread.  Then it
splits one half-space solve into its parts (reading the heights, the FFTs, writing the
fields) beside the launch of the steps between two solves.  Prints M node-steps/s and the
time per node-step over the rigid step's; the goal is half-space / rigid <= 2 at 256^2 f32.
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
from suite_times import cpu_name  # noqa: E402
from throughput import time_steps  # noqa: E402

import taichi_film as tf  # noqa: E402
from taichi_film.model import backend, wrinkling  # noqa: E402
from taichi_film.model.substrate import HalfSpaceSubstrate, WinklerSubstrate  # noqa: E402

#: E_f' of eq. 2's film at k_s = 1, k_b = 0.05 (units k_s / l0)
E_F = 3 * math.sqrt(3) / 4 / math.sqrt(12 * tf.Params().bending_rigidity / (3 * math.sqrt(3) / 4))


def per_call(f, repeats: int = 20) -> float:
    """ms per call of f (after one call)."""
    f()
    start = time.perf_counter()
    for _ in range(repeats):
        f()
    return (time.perf_counter() - start) / repeats * 1e3


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--threads", type=int, default=None)
    parser.add_argument("--sizes", type=int, nargs="+", default=[256])
    parser.add_argument("--precisions", nargs="+", default=["f32"])
    parser.add_argument("--ratios", type=float, nargs="+", default=[300.0], help="E_f' / E_s' of the half-space")
    parser.add_argument("--seconds", type=float, default=2.0, help="wall time per measurement")
    parser.add_argument("--repeats", type=int, default=3, help="interleaved repeats")
    parser.add_argument("--json", type=Path, default=Path(__file__).parent / "results" / "substrate_step.json")
    args = parser.parse_args(argv)

    tf.init(precision="f64", threads=args.threads)
    print(f"CPU: {cpu_name()}, {args.threads or backend.available_cores()} threads")
    rows = []
    for n in args.sizes:
        for precision in args.precisions:
            for ratio in args.ratios:
                e_s = 0.75 * E_F / ratio  # incompressible: E_s' = e_s / (1 - 1/4)
                base = tf.Params(f_max=math.inf)
                eps = 1.5 * wrinkling.half_space_strain(base, e_s / 0.75)
                params = base.replace(eps=eps)
                k_z = wrinkling.half_space_foundation(e_s / 0.75)(2 * np.pi / wrinkling.half_space_wavelength(
                    base, e_s / 0.75), params.substrate_spacing)
                kinds = {"rigid": None, "winkler": WinklerSubstrate(k_z), "half-space": HalfSpaceSubstrate(e_s),
                         "half-space every 10": HalfSpaceSubstrate(e_s, every=10)}
                sims, rates = {}, {}
                for kind, substrate in kinds.items():
                    sims[kind] = sim = tf.Simulation(params, tf.PeriodicBox(n, n), precision=precision,
                                                     substrate=substrate)
                    u = np.zeros((sim.nodes, 3))
                    u[:, 2] = 1e-3 * np.random.default_rng(1).random(sim.nodes) if substrate else 0.0
                    sim.set_displacements(u)
                    rates[kind] = []
                for _ in range(args.repeats):
                    for kind, sim in sims.items():
                        rates[kind].append(time_steps(sim.step, sim.nodes, args.seconds, batch=100))
                best = {kind: max(r) for kind, r in rates.items()}
                half = sims["half-space"]
                every = half._surface.every(params.dtau / params.k_s, params.substrate_spacing)
                z, status, spacing = half._surface_inputs()
                parts = {"read heights and status": per_call(half._surface_inputs),
                         "K w (two FFTs)": per_call(lambda: half._surface.apply(z, spacing)),
                         "solve and write the fields": per_call(half._solve_surface),
                         f"{every} steps of the lane launch": per_call(
                             lambda: half._engine.step(every, half._film_constants(), half, 1e30), 5)}
                print(f"\n{n}^2 {precision}, E_f'/E_s' = {ratio:g} (eps = {eps:.4g}, lanes {half.lanes}, "
                      f"a solve every {every} steps)")
                for kind in kinds:
                    print(f"  {kind:>22} {best[kind]:8.1f} M node-steps/s ({', '.join(f'{r:.1f}' for r in rates[kind])})"
                          f"   time / rigid {best['rigid'] / best[kind]:.2f}")
                print("  one solve of the surface, and the launch between two:")
                for part, ms in parts.items():
                    print(f"  {part:>34} {ms:8.2f} ms")
                rows.append({"lattice": f"{n}^2", "precision": precision, "ratio": ratio, "every": every,
                             "mnodesteps": rates, "best": best, "parts_ms": parts,
                             "time_ratio": {k: best["rigid"] / v for k, v in best.items()}})
                for sim in sims.values():
                    sim.close()
    result = {"machine": {"cpu": cpu_name(), "platform": platform.platform(), "cores": backend.available_cores(),
                          "threads": args.threads or backend.available_cores()}, "rows": rows}
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps(result, indent=2))
    print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
