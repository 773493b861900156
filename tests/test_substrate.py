"""Patterned substrates (taichi_film.studies.substrate, --substrate-map): the map read
and resampled onto the lattice, its ranges applied (k_h from the start, f_max from
stage 2), recorded with its hash, and bad maps refused before anything is written."""
import hashlib
import json
import re

import imageio.v2 as imageio
import numpy as np
import pytest

from taichi_film.model.lattice import box_size, reference_positions
from taichi_film.runs.scene import main
from taichi_film.studies.substrate import SubstrateMap, read_map, resample
from helpers import FLAGS, load, tiny


def halves(tmp_path, name="halves.png"):
    """Left half black (0), right half white (1), 8 x 16 pixels."""
    image = np.zeros((8, 16), np.uint8)
    image[:, 8:] = 255
    imageio.imwrite(tmp_path / name, image)
    return tmp_path / name


def test_maps_are_read_as_values_in_0_1_and_resampled_at_the_anchors(tmp_path):
    values = read_map(halves(tmp_path))
    assert values.shape == (8, 16) and values.min() == 0 and values.max() == 1
    n, s = 24, 0.935
    anchors, box = reference_positions(n, n, s), box_size(n, n, s)
    near = resample(values, anchors, box, "nearest")
    assert set(np.unique(near)) == {0.0, 1.0}
    assert np.array_equal(near == 1.0, anchors[:, 0] >= box[0] / 2)  # the white half of the box
    smooth = resample(values, anchors, box, "bilinear")
    assert smooth.min() == 0 and smooth.max() == 1 and 0 < smooth[np.abs(anchors[:, 0] - box[0] / 2) < 0.5].mean() < 1
    top = np.zeros((4, 4))
    top[0] = 1.0  # row 0 of a map is the top of the box (largest y)
    assert resample(top, anchors, box, "nearest")[anchors[:, 1] > 0.8 * box[1]].min() == 1.0


@pytest.mark.parametrize("make, message", [
    (lambda d: d / "none.png", "cannot read it (no such file)"),
    (lambda d: (imageio.imwrite(d / "rgb.png", np.zeros((4, 4, 3), np.uint8)), d / "rgb.png")[1], "a colour image"),
    (lambda d: (np.save(d / "cube.npy", np.zeros((2, 2, 2))), d / "cube.npy")[1], "is a colour image"),
    (lambda d: (np.save(d / "line.npy", np.zeros(5)), d / "line.npy")[1], "a 2D map is needed"),
    (lambda d: (np.save(d / "big.npy", np.full((3, 3), 2.0)), d / "big.npy")[1], "must be finite and in [0, 1]"),
    (lambda d: ((d / "junk.png").write_bytes(b"not a png"), d / "junk.png")[1], "cannot read it"),
])
def test_bad_maps_are_refused_naming_the_file(tmp_path, make, message):
    with pytest.raises(ValueError, match=re.escape(message)):
        read_map(make(tmp_path))


def test_ranges_are_checked():
    with pytest.raises(ValueError, match=r"f_max=\(-0.1, 0.03\) is out of range"):
        SubstrateMap("x.png", f_max=(-0.1, 0.03))
    with pytest.raises(ValueError, match="needs an f_max range, a k_h range or a gamma range"):
        SubstrateMap("x.png")


def test_a_run_on_a_patterned_substrate_gets_its_f_max_and_k_h_and_records_the_map(tmp_path, capsys):
    path = halves(tmp_path)
    scene = tiny(load("telephone_cord"))
    out = main(scene, FLAGS + ["--out", str(tmp_path / "run"), "--substrate-map", str(path), "--map-f-max",
                               "0.02", "0.08", "--map-k-h", "0.005", "0.02", "--map-resample", "nearest"])
    record = json.loads((out / "params.json").read_text())["substrate_map"]
    assert record["sha256"] == hashlib.sha256(path.read_bytes()).hexdigest() and record["shape"] == [8, 16]
    assert record["f_max"] == [0.02, 0.08] and record["resample"] == "nearest"
    state = np.load(out / "final_state.npz")
    n, s = 24, scene.params.substrate_spacing
    white = reference_positions(n, n, s)[:, 0] >= box_size(n, n, s)[0] / 2
    assert np.allclose(state["f_max"], np.where(white, 0.08, 0.02))
    attached = state["attached"]
    assert np.allclose(state["k_h"][attached], np.where(white, 0.02, 0.005)[attached])
    # the frames draw the map's black half in grey on the attached film (and say so in the title)
    from taichi_film.render.colour import BACKDROP_GREY
    frame = imageio.imread(sorted((out / "frames").glob("frame_*.png"))[0])
    assert (frame[..., :3] == BACKDROP_GREY).all(axis=-1).sum() > 100
    for flags, message in [(["--map-f-max", "0.02", "0.03"], "need --substrate-map FILE"),
                           (["--substrate-map", str(tmp_path / "none.png"), "--map-f-max", "0.02", "0.03"],
                            "cannot read it (no such file)"),
                           (["--substrate-map", str(path), "--map-k-h", "-1", "0.01"], "is out of range")]:
        with pytest.raises(SystemExit) as exit_:
            main(scene, FLAGS + ["--out", str(tmp_path / "bad")] + flags)
        assert exit_.value.code == 2 and message in capsys.readouterr().err
    assert not (tmp_path / "bad").exists()


def test_a_parameter_file_can_hold_the_map(tmp_path):
    halves(tmp_path)
    (tmp_path / "run.toml").write_text('[substrate_map]\nfile = "halves.png"\nf_max = [0.03, 0.06]\n')
    out = main(tiny(load("telephone_cord")), FLAGS + ["--out", str(tmp_path / "run"), "--params",
                                                      str(tmp_path / "run.toml")])
    state = np.load(out / "final_state.npz")
    assert state["f_max"].min() == pytest.approx(0.03) and state["f_max"].max() == pytest.approx(0.06)


def test_guided_cords_carries_its_pattern_and_reports_the_share_on_it(tmp_path, capsys):
    """The preset's map ships with the package; its summary line gives the detached share
    on the weak lines and the lines' share of the film (37 percent)."""
    from taichi_film.presets import scene

    guided = tiny(scene("guided_cords"))
    out = main(guided, FLAGS + ["--out", str(tmp_path / "run")])
    line = capsys.readouterr().out
    assert "of the detached area on the weak pattern (3" in line, line
    state = np.load(out / "final_state.npz")
    assert set(np.round(np.unique(state["f_max"]), 5)) == {0.03, round(guided.params.f_max, 5)}
    record = json.loads((out / "params.json").read_text())["substrate_map"]
    assert record["file"].endswith("guided_lines.png") and record["resample"] == "nearest"
