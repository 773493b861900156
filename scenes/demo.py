"""A small delamination demo: a blister seeded in a 96 x 96 film grows for a while.

    python scenes/demo.py [--size 96] [--tau 1500] [--out renders/demo]

Writes ``heights.png`` (height in l0; attached nodes white) and prints the
delaminated fraction.  Runs in well under a minute on two cores.
"""
import argparse
import math
import sys
from pathlib import Path

import numpy as np

import taichi_film as tf


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--size", type=int, default=96, help="nodes per side (even; default 96)")
    parser.add_argument("--tau", type=float, default=1500.0, help="time after the seed's buckling (default 1500)")
    parser.add_argument("--eps", type=float, default=0.09, help="mismatch strain (default 0.09)")
    parser.add_argument("--k-h", type=float, default=0.01, help="substrate spring k_h (default 0.01)")
    parser.add_argument("--out", type=Path, default=Path("renders/demo"), help="output folder")
    parser.add_argument("--arch", default="cpu", help="Taichi backend (default cpu)")
    args = parser.parse_args(argv)

    params = tf.Params(eps=args.eps, k_h=args.k_h, k_b=0.05, f_max=0.03)  # validated here
    geometry = tf.PeriodicBox(args.size, args.size)
    tf.init(arch=args.arch, precision="f32")
    with tf.Simulation(params, geometry) as sim:
        xy = sim.anchors()
        r = np.hypot(*(xy - np.array(sim.box) / 2).T)
        seed = r < 6.0
        sim.detach(seed)
        u = sim.displacements()
        u[seed, 2] = 0.5 * (1 - (r[seed] / 6.0) ** 2)
        sim.set_displacements(u)
        sim.set_f_max(math.inf)
        sim.step(2000)                      # stage 1: the seed buckles, nothing detaches
        sim.set_f_max(params.f_max)
        sim.reset_time()                    # stage 2
        report = lambda s: print(f"\rtau = {s.tau:7.0f}  delaminated = {s.delaminated_fraction():.3f}",
                                 end="", file=sys.stderr)
        sim.run(args.tau, callback=report, every=100.0)
        print(file=sys.stderr)
        heights = sim.heights()
        attached = sim.attached().reshape(heights.shape)
        fraction = sim.delaminated_fraction()

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    args.out.mkdir(parents=True, exist_ok=True)
    image = np.ma.masked_where(attached, heights)
    cmap = plt.get_cmap("viridis").with_extremes(bad="white")
    fig, ax = plt.subplots(figsize=(5, 4.5))
    shown = ax.imshow(image, origin="lower", cmap=cmap, aspect=math.sqrt(3) / 2, interpolation="nearest")
    fig.colorbar(shown, ax=ax, label="height (l0)")
    ax.set_title(f"eps={args.eps}, k_h={args.k_h}, tau={args.tau:g}")
    fig.savefig(args.out / "heights.png", dpi=120)
    print(f"delaminated fraction {fraction:.3f}; wrote {args.out / 'heights.png'}")


if __name__ == "__main__":
    main()
