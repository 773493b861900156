"""Every delamination scene runs end to end on a tiny lattice into a temporary folder."""
import csv
import dataclasses
import json

import imageio.v2 as imageio
import numpy as np
import pytest

from taichi_film.runs.scene import main
from taichi_film.runs.scene_def import OUTPUTS
from helpers import DELAMINATION, FLAGS, load, tiny

@pytest.mark.parametrize("name", DELAMINATION)
def test_scene_writes_every_output(name, tmp_path):
    scene = load(name)
    assert scene.size == 300 and len(scene.snapshots) == 4
    out = main(tiny(scene), FLAGS + ["--out", str(tmp_path / name)])
    for item in OUTPUTS:
        assert (out / item).exists(), item
    frames = sorted((out / "frames").glob("frame_*.png"))
    assert len(frames) == 5  # tau = 0, 3, 6, 9, 12
    reader = imageio.get_reader(out / "movie.mp4")
    assert sum(1 for _ in reader) == 5
    reader.close()
    rows = list(csv.DictReader(open(out / "metrics.csv")))
    assert len(rows) == 9 and float(rows[-1]["tau"]) == pytest.approx(12.0)
    state = np.load(out / "final_state.npz")
    assert state["positions"].shape == (576, 3) and state["attached"].shape == (576,)
    assert float(state["tau"]) == pytest.approx(12.0)
    record = json.loads((out / "params.json").read_text())
    assert record["params"]["eps"] == scene.params.eps and record["size"] == 24


def test_scene_refuses_to_overwrite_and_reports_bad_flags(tmp_path, capsys):
    scene = tiny(load("telephone_cord"))
    out = tmp_path / "run"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    with pytest.raises(SystemExit) as exit_:
        main(scene, FLAGS + ["--out", str(out)])
    assert exit_.value.code == 2 and "exists and is not empty" in capsys.readouterr().err
    assert (out / "notes.txt").read_text() == "mine"
    for flags, message in [(["--size", "23"], "ny=23 is out of range"), (["--eps", "1.5"], "eps=1.5 is out of range"),
                           (["--tau", "-1"], "--tau=-1.0 is out of range"), (["--size", "10"], "too small for the seed"),
                           (["--frame-every", "0"], "--frame-every=0.0 is out of range"),
                           (["--metrics-every", "inf"], "--metrics-every=inf is out of range"),
                           (["--rest-delta=-1e-6"], "--rest-delta=-1e-06 is out of range"),
                           (["--rest-delta", "nan"], "--rest-delta=nan is out of range"),
                           (["--rest-delta", "0", "--full-lattice"], "exclude each other")]:
        with pytest.raises(SystemExit) as exit_:
            main(scene, FLAGS + flags + ["--out", str(tmp_path / "other")])
        assert exit_.value.code == 2 and message in capsys.readouterr().err
    assert not (tmp_path / "other").exists()  # nothing written before the flags were checked
    with pytest.raises(SystemExit) as exit_:
        main(scene, FLAGS + ["--out", ""])
    assert exit_.value.code == 2 and "'' is not a folder name" in capsys.readouterr().err


def test_literal_flag_runs_the_printed_f_max_and_the_record_says_which(tmp_path):
    """Default: the calibrated f_max, recorded with its reason; --literal (old name
    --paper): f_max = 0.03 as printed, everything else the same."""
    from taichi_film.model.params import CALIBRATED_F_MAX, PAPER_F_MAX

    scene = load("telephone_cord")
    out = main(tiny(scene), FLAGS + ["--out", str(tmp_path / "default")])
    record = json.loads((out / "params.json").read_text())
    assert record["params"]["f_max"] == CALIBRATED_F_MAX and record["params"]["eps"] == 0.065
    assert record["detachment"]["calibrated"] is True and record["detachment"]["literal"] is False
    assert record["detachment"]["factor"] == pytest.approx(3 ** 0.5) and "sqrt(3)" in record["detachment"]["reason"]
    for flag in ("--literal", "--paper"):
        out = main(tiny(scene), FLAGS + ["--out", str(tmp_path / flag[2:]), flag])
        record = json.loads((out / "params.json").read_text())
        assert record["params"] == {**dataclasses.asdict(scene.params), "f_max": PAPER_F_MAX}
        assert record["detachment"]["literal"] is True and record["detachment"]["calibrated"] is False
    out = main(tiny(scene), FLAGS + ["--out", str(tmp_path / "mine"), "--literal", "--f-max", "0.04"])
    assert json.loads((out / "params.json").read_text())["params"]["f_max"] == 0.04  # a flag given wins


def test_measure_reads_a_final_state(tmp_path, capsys):
    from taichi_film.runs import measure
    out = main(tiny(load("polygonal")), FLAGS + ["--out", str(tmp_path / "run")])
    assert measure.main([str(out / "final_state.npz")]) == 0
    line = capsys.readouterr().out
    assert "fraction" in line and "tips" in line and "junctions" in line
    (tmp_path / "bad.npz").write_bytes(b"nope")
    assert measure.main([str(tmp_path / "bad.npz")]) == 2


def test_skipping_the_film_at_rest_is_recorded_and_can_be_turned_off(tmp_path):
    """params.json says whether rows at rest were skipped and at what tolerance, and
    metrics.csv gives the share of rows updated between its rows; a resume with the
    other setting is refused (its runs differ)."""
    from taichi_film.model.stepping import REST_DELTA

    scene = tiny(load("telephone_cord"))
    runs = {}
    for name, flags, rest in [("default", [], {"skipping": True, "rest_delta": REST_DELTA, "skip_by": "tiles"}),
                              ("exact", ["--rest-delta", "0"], {"skipping": True, "rest_delta": 0.0, "skip_by": "tiles"}),
                              ("rows", ["--skip-by", "rows"], {"skipping": True, "rest_delta": REST_DELTA,
                                                               "skip_by": "rows"}),
                              ("full", ["--full-lattice"], {"skipping": False, "rest_delta": None})]:
        out = main(scene, FLAGS + flags + ["--out", str(tmp_path / name)])
        assert json.loads((out / "params.json").read_text())["rest"] == rest
        rows = list(csv.DictReader(open(out / "metrics.csv")))
        assert all(0 < float(r["active_fraction"]) <= 1 for r in rows)
        runs[name] = rows
    # the network scenes run the full lattice unless told (see scene.FULL_LATTICE_REASON)
    from taichi_film.runs.scene_flags import build_parser
    from taichi_film.runs.settings import rest_setting

    for name, skips in [("polygonal", False), ("brain_like", False), ("halted_blister", True), ("branching", True)]:
        network = load(name)
        assert rest_setting(network, build_parser(network).parse_args([]))["skipping"] is skips
        assert rest_setting(network, build_parser(network).parse_args(["--rest-delta", "0"])) == \
            {"skipping": True, "rest_delta": 0.0, "skip_by": "tiles"}
    # 24^2 is below the lane layout's size: every row is updated, and the runs agree
    assert [r["delaminated_fraction"] for r in runs["exact"]] == [r["delaminated_fraction"] for r in runs["full"]]
    with pytest.raises(SystemExit) as exit_:
        main(scene, FLAGS + ["--resume", "--full-lattice", "--out", str(tmp_path / "default")])
    assert exit_.value.code == 2
