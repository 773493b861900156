"""Time the rendering of one 300 x 300 frame to PNG (the budget asked for: 50 ms).

    python benchmarks/render_frame.py [--size 300] [--repeat 20]

Splits the cost into: height map (interpolation over the triangles and colours),
the still (colour bar and tau label on a persistent figure), and PNG encoding.
"""
import argparse
import tempfile
import time
from pathlib import Path

import imageio.v3 as iio
import numpy as np

from taichi_film.model.lattice import reference_positions
from taichi_film.render import LatticeRaster, StillRenderer, colourise
from taichi_film.render.figures import write_png


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--size", type=int, default=300)
    parser.add_argument("--repeat", type=int, default=20)
    args = parser.parse_args(argv)
    n = args.size
    xy = reference_positions(n, n, 1.0)
    z = 4 * np.sin(xy[:, 0] / 9) ** 2 * np.cos(xy[:, 1] / 13) ** 2
    attached = z < 0.5
    raster = LatticeRaster(n, n, pixels_per_node=2)
    still = StillRenderer(raster.shape, (0, 6), "viridis", "benchmark")
    times = {"height map": [], "still": [], "png": []}
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(args.repeat + 2):
            t0 = time.perf_counter()
            rgb = colourise(raster, z + 0.01 * k, attached, (0, 6), "viridis", shade=0.3)
            t1 = time.perf_counter()
            frame = still.render(rgb, 100.0 * k)
            t2 = time.perf_counter()
            write_png(Path(tmp) / f"f{k}.png", frame)
            t3 = time.perf_counter()
            if k >= 2:  # the first frames warm up caches
                for name, t in zip(times, (t1 - t0, t2 - t1, t3 - t2)):
                    times[name].append(t)
        size = iio.imread(Path(tmp) / f"f{args.repeat + 1}.png").shape
    total = sum(np.median(v) for v in times.values())
    for name, v in times.items():
        print(f"{name:>11}: {1e3 * np.median(v):6.1f} ms")
    print(f"{'total':>11}: {1e3 * total:6.1f} ms per {n} x {n} frame ({size[1]} x {size[0]} pixels)")


if __name__ == "__main__":
    main()
