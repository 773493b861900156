"""What the cohesive law costs per node-step, beside the threshold step, in one run.

    python benchmarks/cohesive_step.py                      # 300^2 and 1024^2, f32 and f64
    python benchmarks/cohesive_step.py --sizes 300 --threads 2 --seconds 4

Each case times, on the same delamination state (an attached film with a buckled seed,
benchmarks/throughput.py's), the paper's threshold step in the layout a scene picks
(``auto``: the lane step where it pays) and the cohesive step in the same layout, then
both in the per-node layout (small lattices and GPUs run there).  Prints M
node-steps/s and the ratios of times per node-step; the target is cohesive /
threshold <= 1.3.  Interleaved repeats (``--repeats``) give the spread that two-thread
timings have between processes (docs/speed.md).
"""
import argparse
import json
import platform
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from throughput import delamination_state, time_steps  # noqa: E402

import taichi_film as tf  # noqa: E402
from taichi_film.model import backend  # noqa: E402
from taichi_film.model.laws.cohesive import CohesiveLaw  # noqa: E402


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--arch", default="cpu")
    parser.add_argument("--threads", type=int, default=None)
    parser.add_argument("--sizes", type=int, nargs="+", default=[300, 1024])
    parser.add_argument("--precisions", nargs="+", default=["f32", "f64"])
    parser.add_argument("--seconds", type=float, default=2.0, help="wall time per measurement")
    parser.add_argument("--repeats", type=int, default=3, help="interleaved repeats of the three steps")
    parser.add_argument("--json", type=Path, default=Path(__file__).parent / "results" / "cohesive_step.json")
    args = parser.parse_args(argv)

    tf.init(arch=args.arch, precision="f64", threads=args.threads)
    # the stiff substrate of Figs. 6-7: k_h = 1, f_max at the calibrated scenes' 0.05, Gamma
    # well above the onset energy (no snap)
    params = tf.Params(eps=0.09, k_h=1.0, f_max=0.05, dtau=0.3)
    law = CohesiveLaw(gamma=0.01, k_n=10.0)
    kinds = {"threshold (auto layout)": dict(layout="auto"), "cohesive (auto layout)": dict(layout="auto", cohesive=law),
             "threshold (per node)": dict(layout="nodes"), "cohesive (per node)": dict(layout="nodes", cohesive=law)}
    rows = []
    print(f"{'lattice':>9} {'prec':>5} {'step':>24} {'M node-steps/s (repeats)':>34}")
    for n in args.sizes:
        for precision in args.precisions:
            sims = {}
            for kind, kw in kinds.items():
                sims[kind] = sim = tf.Simulation(params, tf.PeriodicBox(n, n), precision=precision, **kw)
                delamination_state(sim, np.random.default_rng(7))
            rates = {kind: [] for kind in kinds}
            for _ in range(args.repeats):  # interleaved, so that a slow spell of the machine hits all three
                for kind, sim in sims.items():
                    rates[kind].append(time_steps(sim.step, sim.nodes, args.seconds, batch=sim.check_every))
            for kind, sim in sims.items():
                best = max(rates[kind])
                lanes = sim.lanes
                sim.close()
                rows.append({"lattice": f"{n}^2", "precision": precision, "step": kind, "lanes": lanes,
                             "mnodesteps": rates[kind], "best": best})
                print(f"{n:>7}^2 {precision:>5} {kind:>24} {best:>10.1f} ({', '.join(f'{r:.1f}' for r in rates[kind])})")
            by = {r["step"]: r["best"] for r in rows[-4:]}
            ratio_nodes = by["threshold (per node)"] / by["cohesive (per node)"]
            ratio_auto = by["threshold (auto layout)"] / by["cohesive (auto layout)"]
            rows[-1]["time_ratio_per_node"] = ratio_nodes
            rows[-1]["time_ratio_auto"] = ratio_auto
            print(f"{'':>15} cohesive / threshold, time per node-step: {ratio_auto:.2f} in the auto layout "
                  f"(lanes {rows[-3]['lanes']}), {ratio_nodes:.2f} per node")
    result = {"machine": {"platform": platform.platform(), "processor": platform.processor(),
                          "cores": backend.available_cores(),
                          "threads": args.threads or backend.available_cores(), "arch": args.arch},
              "rows": rows}
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps(result, indent=2))
    print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
