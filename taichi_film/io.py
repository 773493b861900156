"""The film as VTK for ParaView or VisIt: its triangles in 3D, and a run as an animation.

A state is written as an unstructured grid (``.vtu``, through meshio) of the lattice's
triangles: each node (i, j) owns the two triangles (c, E, NE) and (c, NE, NW), the ones
that would close across the periodic box are left out, and the points are the film's
positions unwrapped around their anchors (so that no triangle spans the box).  Point
data: ``height``, ``attached`` (1/0), ``k_h``, ``f_max`` and ``node_energy`` where the
state has them.  A run's frames are listed in a ``.pvd`` collection with tau as the time.

    from taichi_film.io import to_vtk
    to_vtk("renders/telephone_cord/final_state.npz")      # -> final_state.vtu beside it
"""
from __future__ import annotations

import os
import zipfile
from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np

from .model.lattice import DI_EVEN, DI_ODD, DJ, box_size, reference_positions

__all__ = ["lattice_triangles", "unwrapped_points", "write_vtu", "write_pvd", "to_vtk"]

#: the bond directions of a node's two triangles: E, NE and NW (taichi_film.model.lattice)
E, NE, NW = 0, 1, 2


def lattice_triangles(nx: int, ny: int) -> np.ndarray:
    """(triangles, 3) node indices j*nx + i of the lattice, the periodic seams left out."""
    j, i = np.divmod(np.arange(nx * ny), nx)
    odd = j % 2

    def neighbour(k):
        di = np.where(odd == 1, DI_ODD[k], DI_EVEN[k])
        ii, jj = i + di, j + DJ[k]
        inside = (ii >= 0) & (ii < nx) & (jj >= 0) & (jj < ny)
        return jj * nx + ii, inside

    c = np.arange(nx * ny)
    (e, e_in), (ne, ne_in), (nw, nw_in) = neighbour(E), neighbour(NE), neighbour(NW)
    up = np.stack([c, e, ne], axis=1)[e_in & ne_in]
    down = np.stack([c, ne, nw], axis=1)[ne_in & nw_in]
    return np.concatenate([up, down]).astype(np.int64)


def unwrapped_points(positions: np.ndarray, nx: int, ny: int, spacing: float) -> np.ndarray:
    """Positions (nodes, 3) moved to the periodic image nearest their anchors."""
    anchors = reference_positions(nx, ny, spacing)
    box = np.array(box_size(nx, ny, spacing))
    u = positions[:, :2] - anchors
    u -= box * np.round(u / box)
    return np.column_stack([anchors + u, positions[:, 2]])


def write_vtu(path: Path, points: np.ndarray, triangles: np.ndarray, point_data: dict) -> Path:
    """A .vtu of triangles, written to a temporary file and renamed (never half a file)."""
    import meshio

    path = Path(path)
    tmp = path.with_name(f".{path.stem}.tmp.vtu")
    mesh = meshio.Mesh(np.asarray(points, float), [("triangle", np.asarray(triangles))],
                       point_data={k: np.asarray(v, float) for k, v in point_data.items()})
    try:
        meshio.write(tmp, mesh, file_format="vtu")
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
    return path


def write_pvd(path: Path, entries) -> Path:
    """A ParaView collection of (tau, .vtu file relative to the .pvd) entries."""
    path = Path(path)
    lines = ['<?xml version="1.0"?>', '<VTKFile type="Collection" version="0.1">', "  <Collection>"]
    lines += [f'    <DataSet timestep="{tau!r}" part="0" file={quoteattr(str(name))}/>' for tau, name in entries]
    lines += ["  </Collection>", "</VTKFile>", ""]
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text("\n".join(lines))
    os.replace(tmp, path)
    return path


def state_point_data(arrays: dict) -> dict:
    """The point data a state has: height, attached, and k_h, f_max, node_energy, damage (the
    cohesive law's; 1 on detached nodes under the threshold) and gamma (the cohesive law's
    Gamma_I per node) if present."""
    data = {"height": np.asarray(arrays["heights"]).ravel(), "attached": np.asarray(arrays["attached"]).ravel()}
    for name in ("k_h", "f_max", "node_energy", "damage", "gamma"):
        if name in arrays:
            data[name] = np.asarray(arrays[name]).ravel()
    return data


def to_vtk(final_state, out: Path | None = None) -> Path:
    """Convert a run's ``final_state.npz`` (or a run folder) to a .vtu beside it (or ``out``)."""
    import json

    path = Path(final_state)
    if path.is_dir():
        path = path / "final_state.npz"
    try:
        if not path.is_file():  # a FIFO or a device would block np.load
            raise OSError("not a regular file" if path.exists() else "no such file")
        with np.load(path) as d:
            arrays = {k: d[k] for k in d.files}
        nx, ny = int(arrays["nx"]), int(arrays["ny"])
        spacing = json.loads(str(arrays["params"]))
        spacing = spacing["l0"] * (1.0 - spacing["eps"])
    except (OSError, KeyError, ValueError, EOFError, zipfile.BadZipFile) as exc:
        raise ValueError(f"{path}: not a final_state.npz of taichi_film ({exc})") from None
    points = unwrapped_points(arrays["positions"], nx, ny, spacing)
    return write_vtu(out or path.with_suffix(".vtu"), points, lattice_triangles(nx, ny), state_point_data(arrays))
