"""The stripe pattern classifier on synthetic height fields and on relaxed stripes;
the stripe scenes end to end on a tiny stripe."""
import csv
import dataclasses
import importlib.util
from pathlib import Path

import numpy as np
import pytest

import taichi_film as tf
from taichi_film.studies.stripe import classify_pattern, euler_threshold, pattern_measures, relax_stripe
from taichi_film.runs.stripe_scene import main, stripe_params

ROWS, LENGTH = 24, 200
y = (np.arange(ROWS) + 0.5) / ROWS
x = np.arange(LENGTH) / LENGTH


def field(shift=0.0, swell=0.0, amplitude=2.0, waves=5):
    """A column cos^2 across the stripe, shifted sideways and modulated along it."""
    s = shift * np.sin(2 * np.pi * waves * x)[None, :]
    m = 1 + swell * np.cos(2 * np.pi * waves * x)[None, :]
    return amplitude * np.sin(np.pi * np.clip(y[:, None] + s, 0, 1)) ** 2 * m


@pytest.mark.parametrize("heights, expected", [
    (np.zeros((ROWS, LENGTH)), "flat"),
    (field(amplitude=0.01), "flat"),
    (field(), "euler"),
    (field(shift=0.15), "undulating"),
    (field(swell=0.3), "varicose"),
    (field(swell=0.9), "varicose_deep"),
])
def test_classifier_on_synthetic_fields(heights, expected):
    assert classify_pattern(pattern_measures(heights)) == expected


def test_measures_are_mirror_and_translation_invariant():
    h = field(swell=0.4)
    a, b, c = (dataclasses.astuple(pattern_measures(g)) for g in (h, h[::-1], np.roll(h, 37, axis=1)))
    assert a == pytest.approx(b, abs=1e-12) and a == pytest.approx(c, abs=1e-12)


@pytest.fixture(scope="module")
def eps1():
    return euler_threshold(tf.Params(k_b=0.05), ROWS)


@pytest.mark.parametrize("nu, ratio, expected, length", [
    # flat and Euler states are uniform along the stripe: a short periodic stripe holds
    # them; the modulated ones come out the same at 40, 50, 66, 100 and 200 sites (tried)
    (1 / 3, 0.8, "flat", 16), (1 / 3, 3.0, "euler", 16),
    (1 / 3, 25.0, "undulating", 50), (0.0, 4.37, "varicose_deep", 50)])
def test_relaxed_stripes(eps1, nu, ratio, expected, length):
    u, band, measures, pattern, steps, fmax = relax_stripe(stripe_params(nu, ratio * eps1), rows=ROWS,
                                                           length=length, ftol=1e-7)
    assert fmax < 1e-7
    assert pattern == expected, measures


def test_stripe_scene_writes_its_outputs(tmp_path):
    spec = importlib.util.spec_from_file_location("s", Path(__file__).resolve().parents[1] / "scenes" / "stripe_nu_third.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    scene = module.SCENE
    assert scene.nu == pytest.approx(1 / 3) and scene.ratios == (6.25, 7.5, 9.4, 12.5, 25)
    out = main(scene, ["--rows", "6", "--length", "16", "--out", str(tmp_path / "s"), "--path", "ramp",
                       "--ftol", "1e-6", "--threads", "2"])
    for name in ("panels.png", "results.csv", "states.npz", "params.json"):
        assert (out / name).exists()
    rows = list(csv.DictReader(open(out / "results.csv")))
    assert [float(r["ratio"]) for r in rows] == list(scene.ratios)
    assert all(float(r["max_force"]) < 1e-6 for r in rows)


def test_a_stripe_run_locks_its_folder_and_overwrites_only_its_own_files(tmp_path, capsys):
    """--overwrite replaces a stripe run's files (its params.json says it is ours and what
    it wrote) and keeps a user's file; a folder held by a live run is refused; no empty
    frames/ folder is left."""
    import json
    import os
    import socket

    from taichi_film.presets import scene as preset
    from taichi_film.runs.lock import LOCK_NAME

    scene = dataclasses.replace(preset("stripe_nu_third"), ratios=(6.25, 25))
    flags = ["--rows", "6", "--length", "16", "--out", str(tmp_path / "s"), "--ftol", "1e-6", "--threads", "2"]
    out = main(scene, flags)
    record = json.loads((out / "params.json").read_text())
    assert record["writes"] == ["params.json", "results.csv", "states.npz", "panels.png"] and "versions" in record
    (out / "notes.txt").write_text("mine")
    main(scene, flags + ["--overwrite"])
    assert (out / "notes.txt").read_text() == "mine" and not (out / "frames").exists()
    assert not (out / LOCK_NAME).exists()
    (out / LOCK_NAME).write_text(json.dumps({"pid": os.getpid(), "host": socket.gethostname(), "started": 0}))
    with pytest.raises(SystemExit) as exit_:
        main(scene, flags + ["--overwrite"])
    assert exit_.value.code == 2 and "is in use by a live run" in capsys.readouterr().err
    assert (out / "results.csv").exists()


@pytest.mark.slow
def test_phase_diagram_scene_on_a_tiny_grid(tmp_path):
    from taichi_film.presets import phase_diagram as module  # scenes/phase_diagram.py runs its main

    assert len(module.NU) >= 10 and len(module.RATIOS) >= 15
    module.main(["--out", str(tmp_path), "--nu", "0", "0.3", "--ratios", "0.5", "4", "--rows", "8",
                 "--length", "16", "--workers", "2"])
    rows = list(csv.DictReader(open(tmp_path / "phase_diagram.csv")))
    assert len(rows) == 4 and (tmp_path / "phase_diagram.png").exists()
    assert {r["pattern"] for r in rows if float(r["ratio"]) == 0.5} == {"flat"}
