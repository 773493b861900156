"""VTK output (taichi_film.io): the lattice's triangles, what a .vtu holds when read
back by meshio (points, triangles, arrays), the .pvd collection of a run with --vtk,
and taichi-film export of a finished run."""
import re

import meshio
import numpy as np
import pytest

from taichi_film.io import lattice_triangles, to_vtk, unwrapped_points
from taichi_film.model.lattice import box_size, reference_positions
from taichi_film.runs.scene import main
from helpers import FLAGS, load, tiny


def test_the_triangles_tile_the_lattice_less_its_periodic_seams():
    nx, ny = 8, 6
    tri = lattice_triangles(nx, ny)
    # 2 per node on the torus, less those closing across a seam: 2 (nx-1)(ny-1) remain
    assert len(tri) == 2 * (nx - 1) * (ny - 1) and len({tuple(sorted(t)) for t in tri}) == len(tri)
    xy = reference_positions(nx, ny, 1.0)
    a, b, c = xy[tri[:, 0]], xy[tri[:, 1]], xy[tri[:, 2]]
    sides = np.linalg.norm(np.stack([a - b, b - c, c - a]), axis=2)
    assert np.allclose(sides, 1.0)  # every one equilateral of side l0: no triangle spans the box
    area = 0.5 * np.abs((b - a)[:, 0] * (c - a)[:, 1] - (b - a)[:, 1] * (c - a)[:, 0])
    assert np.allclose(area, np.sqrt(3) / 4)


def test_points_are_unwrapped_around_their_anchors():
    nx, ny, s = 8, 6, 0.95
    anchors = reference_positions(nx, ny, s)
    box = np.array(box_size(nx, ny, s))
    pos = np.column_stack([anchors, np.zeros(nx * ny)])
    pos[0, :2] = (anchors[0] - [0.2, 0.1]) % box  # wrapped to the far side of the box
    pts = unwrapped_points(pos, nx, ny, s)
    assert np.allclose(pts[0, :2], anchors[0] - [0.2, 0.1]) and np.allclose(pts[1:, :2], anchors[1:])


def test_a_run_with_vtk_writes_frames_a_collection_and_the_final_state_that_read_back(tmp_path, capsys):
    out = main(tiny(load("telephone_cord")), FLAGS + ["--out", str(tmp_path / "run"), "--vtk"])
    frames = sorted((out / "vtk").glob("frame_*.vtu"))
    assert len(frames) == 5  # as many as the PNG frames: tau = 0, 3, 6, 9, 12
    pvd = (out / "vtk" / "run.pvd").read_text()
    listed = re.findall(r'timestep="([^"]+)" part="0" file="([^"]+)"', pvd)
    assert [f for _, f in listed] == [p.name for p in frames]
    assert [float(t) for t, _ in listed] == pytest.approx([0, 3, 6, 9, 12], abs=0.3)
    state = np.load(out / "final_state.npz")
    mesh = meshio.read(out / "final_state.vtu")
    assert np.allclose(mesh.points[:, 2], state["heights"].ravel())
    assert np.array_equal(mesh.cells_dict["triangle"], lattice_triangles(24, 24))
    for name in ("height", "attached", "k_h", "f_max", "node_energy"):
        assert mesh.point_data[name].shape == (576,), name
    assert np.array_equal(mesh.point_data["attached"], state["attached"].astype(float))
    assert np.allclose(mesh.point_data["node_energy"], state["node_energy"])
    last = meshio.read(frames[-1])
    assert np.allclose(last.points, mesh.points) and np.allclose(last.point_data["f_max"], state["f_max"])


def test_export_converts_a_finished_run_and_refuses_what_is_not_one(tmp_path, capsys):
    from taichi_film.cli import main as cli

    out = main(tiny(load("polygonal")), FLAGS + ["--out", str(tmp_path / "run")])
    assert not (out / "final_state.vtu").exists()
    assert cli(["export", str(out)]) == 0 and (out / "final_state.vtu").exists()
    assert meshio.read(out / "final_state.vtu").points.shape == (576, 3)
    (tmp_path / "bad.npz").write_bytes(b"nope")
    assert cli(["export", str(tmp_path / "bad.npz")]) == 2
    assert "not a final_state.npz" in capsys.readouterr().err
    with pytest.raises(ValueError, match="not a final_state.npz"):
        to_vtk(tmp_path / "missing.npz")
