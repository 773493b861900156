"""Measure saved delamination states: ``taichi-film measure RUN_DIR_OR_NPZ ...``

Prints, for each ``final_state.npz`` a scene wrote: the metrics of ``metrics.csv``
(fraction, clusters, islands), the skeleton of the detached region (tips, junctions,
length, mean width) and, when it is a single cord (two tips, no junction), its
undulation (wavelength, lateral amplitude); with the run's ``metrics.csv`` and
``params.json`` beside it, its morphology class (:mod:`taichi_film.morphology`).
"""
import argparse
import json
import math
import sys
import zipfile
from pathlib import Path

import numpy as np

from ..analysis.metrics import cord_stats, skeleton_stats, state_metrics


def describe(path: Path) -> str:
    """The line :func:`main` prints for one final_state.npz; ValueError if it is not one."""
    try:
        if not path.is_file():  # a FIFO or a device would block np.load
            raise OSError("not a regular file" if path.exists() else "no such file")
        with np.load(path) as d:
            nx, ny = int(d["nx"]), int(d["ny"])
            detached, heights, tau = d["detached"], d["heights"], float(d["tau"])
    except (OSError, KeyError, ValueError, EOFError, zipfile.BadZipFile) as exc:
        raise ValueError(f"{path}: not a final_state.npz of taichi_film ({exc})") from None
    from ..analysis.metrics import island_stats

    m = state_metrics(tau, float("nan"), detached, heights, nx, ny)
    s, c = shape(detached, heights, nx, ny, m.detached_clusters)
    line = (f"{path}: tau {tau:g}, fraction {m.delaminated_fraction:.3f}, clusters {m.detached_clusters}, "
            f"attached islands {m.attached_islands}, tips {s.tips}, junctions {s.junctions}, "
            f"skeleton {s.length:.0f} l0, mean width {s.mean_width:.1f} l0, highest {m.max_height:.2f} l0")
    cells = island_stats(~np.asarray(detached, bool), nx, ny)
    if cells.count > 1:  # a network's cells: the attached islands of 10 nodes or more
        line += (f"; cells: {cells.count} islands, median area {cells.median_area:.0f} l0^2, cell size "
                 f"{cells.cell_size:.1f} l0")
    if c is not None:
        bound = (">= ", " (under three periods along the cord: a lower bound)") if c.capped else ("", "")
        line += (f"; cord {c.length:.0f} l0 long, wavelength {bound[0]}{c.wavelength:.1f} l0{bound[1]}, "
                 f"lateral amplitude {c.lateral_amplitude:.2f} l0")
    folder = Path(path).parent
    line += in_micrometres(folder, s.mean_width, c)
    if (folder / "metrics.csv").exists() and (folder / "params.json").exists():
        from ..studies.regimes import classify_run
        try:
            line += f"; class {classify_run(folder)[0]}"
        except (OSError, KeyError, ValueError) as exc:
            line += f"; no class ({type(exc).__name__}: {exc})"
    return line


def shape(detached, heights, nx: int, ny: int, clusters: int):
    """The skeleton of the detached region and, when it is a single cord (two tips, no
    junction, one cluster, at least 2.5 widths long), the cord's undulation (else None)."""
    s = skeleton_stats(detached, nx, ny)
    if s.tips == 2 and s.junctions == 0 and clusters == 1 and s.length >= 2.5 * s.mean_width:
        return s, cord_stats(detached, heights, nx, ny)
    return s, None


def in_micrometres(folder: Path, width: float, cord) -> str:
    """The width and, for a cord (CordStats or None), period (l0) in micrometres when the
    run in ``folder`` was given a material, next to what its ``measured`` table holds;
    "" otherwise.  A period the cord is too short to measure is given as a lower bound."""
    try:
        material = json.loads((folder / "params.json").read_text()).get("material")
    except (OSError, ValueError):
        return ""
    if not isinstance(material, dict) or "units" not in material:
        return ""
    l0 = float(material["units"]["l0_m"]) * 1e6
    measured = material.get("measured", {})

    def pair(name, value, key, bound=""):
        text = f"{name} {bound}{value * l0:.3g} um"
        if key in measured:
            m = 1e6 * float(measured[key])
            text += f" (measured {m:.3g} um, {100 * (value * l0 - m) / m:+.0f} %)"
        return text

    parts = [pair("width", width, "cord_width")]
    if cord is not None and math.isfinite(cord.wavelength):
        parts.append(pair("period", cord.wavelength, "cord_period", ">= " if cord.capped else ""))
    return f"; {material.get('name', 'material')}: " + ", ".join(parts)


def build_parser(prog: str | None = None) -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog=prog, description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("states", nargs="+", metavar="RUN",
                        help="final_state.npz files, or run folders that hold one")
    return parser


def main(argv=None, prog: str | None = None) -> int:
    parser = build_parser(prog)
    args = parser.parse_args(argv)
    for given in args.states:
        path = Path(given)
        if path.is_dir():
            path = path / "final_state.npz"
        try:
            print(describe(path))
        except ValueError as exc:
            print(exc, file=sys.stderr)
            return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
