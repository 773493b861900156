"""The regime map: boundaries, the settle rule and the classes of small real runs, the map scene."""
import csv
import json
import subprocess
import sys
from pathlib import Path

import pytest

from taichi_film.studies.regimes import boundaries, delamination_point, end_tau_for

SCENE = Path(__file__).resolve().parents[1] / "scenes" / "delamination_map.py"


def test_boundaries_are_the_midpoints_between_changes_of_class():
    rows = [{"k_h": 1.0, "end_tau": 2e5, "eps": e, "morphology": m} for e, m in
            [(0.03, "no_growth"), (0.04, "no_growth"), (0.05, "halted_blister"), (0.06, "almost_complete")]]
    rows += [{"k_h": 0.01, "end_tau": 1e5, "eps": e, "morphology": "no_growth"} for e in (0.03, 0.04)]
    rows += [{"k_h": 0.01, "end_tau": 1.8e4, "eps": e, "morphology": m} for e, m in
             [(0.03, "no_growth"), (0.04, "single_cord")]]
    found = boundaries(rows)
    assert [(b["k_h"], b["end_tau"], b["below"], b["above"]) for b in found] == [
        (0.01, 1.8e4, "no_growth", "single_cord"),
        (1.0, 2e5, "no_growth", "halted_blister"), (1.0, 2e5, "halted_blister", "almost_complete")]
    assert [b["eps"] for b in found] == pytest.approx([0.035, 0.045, 0.055])


def test_end_time_is_the_papers_for_the_substrate():
    assert end_tau_for(1.0) == 2e5 and end_tau_for(0.01) == 1e5


@pytest.mark.slow
def test_a_seed_that_does_not_grow_stops_quietly_and_is_no_growth():
    """eps = 0.03 on a stiff substrate, 50 x 50: the seed's rim detaches (a few tens of
    nodes), then nothing for as long again: the run stops and the class is no growth."""
    r = delamination_point(0.03, 1.0, size=50, end_tau=2e4, precision="f64", snapshots=(500.0, 1000.0, 1e4))
    assert r["stopped"] == "quiet" and r["morphology"] == "no_growth", r
    assert r["tau"] >= 2 * r["last_growth_tau"] and r["tau"] >= 2000 and r["tau"] < 2e4
    assert 1.0 <= r["growth_ratio"] < 2.0
    a = r["_arrays"]
    assert a["heights"].shape == (50, 50) and a["attached"].sum() > 0
    # the snapshots: at the first check at or after each time (checks every ~100); the one
    # after the early stop is the final state; and keeping them changes nothing in the run
    first, second, late = r["snapshot_tau"]
    assert 500 <= first < 600 and 1000 <= second < 1100 and late == r["tau"]
    assert a["snap_heights"].shape == (3, 50, 50) and (a["snap_heights"][2] == a["heights"]).all()
    assert (a["snap_attached"][2] == a["attached"]).all() and a["snap_attached"][0].sum() >= a["attached"].sum()
    plain = delamination_point(0.03, 1.0, size=50, end_tau=2e4, precision="f64")
    assert (plain["energy"], plain["history_fraction"]) == (r["energy"], r["history_fraction"])
    assert (plain["_arrays"]["heights"] == a["heights"]).all() and "snapshot_tau" not in plain


@pytest.mark.slow
def test_a_strong_mismatch_on_a_soft_substrate_delaminates_almost_completely():
    r = delamination_point(0.10, 0.01, size=50, end_tau=2e4, precision="f64")
    assert r["stopped"] == "complete" and r["morphology"] == "almost_complete" and r["fraction"] >= 0.9, r
    fractions = r["history_fraction"]
    assert all(b >= a for a, b in zip(fractions, fractions[1:]))  # detachment is for good
    assert r["tau"] < 2e4


@pytest.mark.slow
def test_map_scene_writes_its_files_resumes_and_refuses_bad_flags(tmp_path):
    out = tmp_path / "map"
    flags = [sys.executable, str(SCENE), "--out", str(out), "--size", "50", "--eps", "0.03", "0.09", "0.06",
             "--k-h", "1", "--end-tau", "150", "--workers", "1", "--no-progress", "--thumbnail-step", "0.06"]
    done = subprocess.run(flags, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    for name in ("map.png", "thumbnails.png", "points.csv"):
        assert (out / name).exists(), name
    rows = list(csv.DictReader(open(out / "points.csv")))
    assert [float(r["eps"]) for r in rows] == [0.03, 0.09] and {r["k_h"] for r in rows} == {"1.0"}
    assert len(list((out / "sweep" / "arrays").glob("*.npz"))) == 2
    stamp = {p.name: p.stat().st_mtime_ns for p in (out / "sweep" / "points").glob("*.json")}
    again = subprocess.run(flags, capture_output=True, text=True, timeout=600)  # resumable: nothing rerun
    assert again.returncode == 0
    assert {p.name: p.stat().st_mtime_ns for p in (out / "sweep" / "points").glob("*.json")} == stamp
    assert json.loads(next((out / "sweep" / "points").glob("*.json")).read_text())["end_tau"] == 150
    for extra, message in [(["--eps", "0.1", "0.05", "0.01"], "--eps MIN MAX = 0.1 0.05 is out of range"),
                           (["--size", "41"], "--size=41 is out of range"),
                           (["--k-h", "-1"], "--k-h -1 is out of range"),
                           (["--sensitivity", "0.06"], "must be EPS:K_H")]:
        bad = subprocess.run(flags + extra, capture_output=True, text=True, timeout=120)
        assert bad.returncode == 2 and message in bad.stderr and "Traceback" not in bad.stderr, bad.stderr
