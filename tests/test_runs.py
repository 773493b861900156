"""Long runs that survive: checkpoints, resume after SIGKILL, SIGINT, bad checkpoints."""
import math
import signal
import time
from pathlib import Path

import numpy as np
import pytest

import taichi_film as tf
from taichi_film.runs import CheckpointError, checkpoint_files, latest_checkpoint, load_checkpoint, save_checkpoint

from helpers import FLAGS as TINY, load, scene, tiny, wait_for_checkpoints


@pytest.fixture(scope="module")
def straight_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("straight") / "run"
    proc = scene(out)
    _, err = proc.communicate(timeout=600)
    assert proc.returncode == 0, err
    return out


@pytest.mark.slow
@pytest.mark.cores
def test_resume_after_sigkill_is_bitwise_identical(straight_run, tmp_path):
    out = tmp_path / "run"
    proc = scene(out)
    assert wait_for_checkpoints(out, proc, 2), "the run ended before it could be killed"
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert proc.returncode == -signal.SIGKILL and not (out / "movie.mp4").exists()
    resumed = scene(out, "--resume")
    _, err = resumed.communicate(timeout=600)
    assert resumed.returncode == 0, err
    assert "resuming from checkpoint-" in err
    a, b = np.load(straight_run / "final_state.npz"), np.load(out / "final_state.npz")
    for key in ("positions", "attached", "heights", "tau"):
        np.testing.assert_array_equal(a[key], b[key])
    assert (straight_run / "metrics.csv").read_text() == (out / "metrics.csv").read_text()
    frames_a = sorted((straight_run / "frames").glob("*.png"))
    frames_b = sorted((out / "frames").glob("*.png"))
    assert [p.name for p in frames_a] == [p.name for p in frames_b] and len(frames_a) == 31
    assert all(x.read_bytes() == y.read_bytes() for x, y in zip(frames_a, frames_b))
    import imageio.v2 as imageio
    reader = imageio.get_reader(out / "movie.mp4")
    assert sum(1 for _ in reader) == 31
    reader.close()
    assert len(checkpoint_files(out)) == 2  # the last two are kept


def test_sigint_writes_a_checkpoint_says_how_to_resume_and_resumes_to_the_straight_run(straight_run, tmp_path):
    out = tmp_path / "run"
    proc = scene(out)
    assert wait_for_checkpoints(out, proc, 1)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130
    lines = [l for l in err.strip().splitlines() if l.strip()]
    assert lines[-1].startswith("SIGINT: stopped at tau") and "--resume --out" in lines[-1]
    assert "Traceback" not in err
    header, _ = load_checkpoint(checkpoint_files(out)[-1])
    assert header["tau"] > 0
    resumed = scene(out, "--resume")
    _, err = resumed.communicate(timeout=600)
    assert resumed.returncode == 0, err
    a, b = np.load(straight_run / "final_state.npz"), np.load(out / "final_state.npz")
    np.testing.assert_array_equal(a["positions"], b["positions"])
    frames = sorted((out / "frames").glob("*.png"))
    assert [p.name for p in frames] == [p.name for p in sorted((straight_run / "frames").glob("*.png"))]


def test_resume_refuses_other_flags_and_bad_checkpoints(straight_run, tmp_path):
    import shutil
    out = tmp_path / "run"
    shutil.copytree(straight_run, out)
    cases = [
        (["--resume", "--eps", "0.07"], "cannot resume: the run in"),
        (["--resume", "--overwrite"], "exclude each other"),
    ]
    for extra, message in cases:
        proc = scene(out, *extra)
        _, err = proc.communicate(timeout=120)
        assert proc.returncode == 2 and message in err and "Traceback" not in err
    # a truncated newest checkpoint: the older one is used, with a warning
    newest = checkpoint_files(out)[-1]
    newest.write_bytes(newest.read_bytes()[:100])
    path, header, arrays, warnings = latest_checkpoint(out)
    assert path != newest and warnings and "corrupt or truncated" in warnings[0]
    # every checkpoint corrupt: a clear refusal
    for p in checkpoint_files(out):
        p.write_bytes(b"garbage")
    proc = scene(out, "--resume")
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 2 and "no readable checkpoint" in err and "Traceback" not in err


def test_checkpoint_round_trip_and_mismatch(make_sim, tmp_path):
    sim = make_sim(tf.Params(eps=0.07, k_h=0.01), tf.PeriodicBox(16, 16))
    sim.detach(np.arange(sim.nodes) < 20)
    sim.step(30)
    path = save_checkpoint(sim, tmp_path, {"note": 1})
    header, arrays = load_checkpoint(path)
    assert header["steps"] == 30 and header["extra"] == {"note": 1}
    other = make_sim(tf.Params(eps=0.07, k_h=0.01), tf.PeriodicBox(16, 16))
    other.load_state_arrays(arrays)
    np.testing.assert_array_equal(other.displacements(), sim.displacements())
    assert other.tau == sim.tau and other.delaminated_fraction() == sim.delaminated_fraction()
    sim.step(10)
    other.step(10)
    np.testing.assert_array_equal(other.displacements(), sim.displacements())
    small = make_sim(tf.Params(), tf.PeriodicBox(8, 8))
    with pytest.raises(ValueError, match=r"state u of shape \(16, 16, 3\) does not fit a 8 x 8 lattice"):
        small.load_state_arrays(arrays)
    with pytest.raises(ValueError, match=r"state k_h of shape None does not fit"):  # the message names what came
        small.load_state_arrays({**small.state_arrays(), "k_h": None})
    with pytest.raises(ValueError, match="this simulation is f32"):
        make_sim(tf.Params(eps=0.07), tf.PeriodicBox(16, 16), precision="f32").load_state_arrays(arrays)
    bad = tmp_path / "checkpoint-0000000001.npz"
    bad.write_bytes(path.read_bytes()[: len(path.read_bytes()) // 2])
    with pytest.raises(CheckpointError, match="corrupt or truncated"):
        load_checkpoint(bad)


def test_output_folder_that_cannot_be_made_is_a_clear_error(tmp_path, capsys):
    """(As root a read-only folder is still writable, so the folder's parent is a file.)"""
    from taichi_film.runs.scene import main
    blocker = tmp_path / "a_file"
    blocker.write_text("not a folder")
    with pytest.raises(SystemExit) as exit_:
        main(tiny(load("telephone_cord")), TINY + ["--out", str(blocker / "run")])
    err = capsys.readouterr().err
    assert exit_.value.code == 2 and "cannot create the output folder" in err and "Traceback" not in err
    assert blocker.read_text() == "not a folder"


def test_memory_stays_flat_over_many_frames_and_checkpoints(make_sim, tmp_path):
    """No growth per frame, checkpoint or metrics row: the resident memory after 300
    cycles of step + render + checkpoint + metrics is what it was after 50."""
    import resource

    from taichi_film.analysis import state_metrics
    from taichi_film.render import LatticeRaster, StillRenderer, colourise

    sim = make_sim(tf.Params(eps=0.07, k_h=0.01), tf.PeriodicBox(40, 40))
    sim.detach(np.arange(sim.nodes) % 7 == 0)
    raster = LatticeRaster(40, 40)
    still = StillRenderer(raster.shape, (0, 3))

    def cycle():
        sim.step(5)
        still.render(colourise(raster, sim.heights(), sim.attached(), (0, 3)), sim.tau)
        save_checkpoint(sim, tmp_path, {"k": 1})
        state_metrics(sim.tau, sim.energy(), sim.detached(), sim.heights(), 40, 40)

    def rss_kb():
        with open("/proc/self/statm") as f:
            return int(f.read().split()[1]) * resource.getpagesize() // 1024

    for _ in range(50):
        cycle()
    before = rss_kb()
    for _ in range(300):
        cycle()
    assert rss_kb() - before < 8 * 1024  # less than 8 MB over 300 cycles (~27 kB per cycle would show)


def test_an_energy_rise_stops_the_run_with_step_and_tau(make_sim):
    from taichi_film.runs.writers import check_energy
    sim = make_sim(tf.Params(), tf.PeriodicBox(8, 8))
    sim.step(3)
    check_energy(10.0, 10.0, sim)
    check_energy(10.0, 9.0, sim)
    with pytest.raises(tf.SimulationDiverged, match=r"energy rose from 10 to 10.1 by step 3 \(tau = 0.9\)"):
        check_energy(10.0, 10.1, sim)
    with pytest.raises(tf.SimulationDiverged):
        check_energy(10.0, float("nan"), sim)


def test_the_energy_check_allows_its_precisions_rounding_floor_and_no_more():
    """f32's floor (writers.energy_floor: 16 k_b epsilon per node, 3.9e-4 at 64^2) lets a rise of
    0.9 of it through at an energy of 0.15 (6e-3 of it: the relative bound alone would stop the
    run), and stops one of twice it; in f64 the floor is 1.9e-9 of that."""
    from types import SimpleNamespace

    from taichi_film.runs.writers import check_energy, energy_floor

    sim = SimpleNamespace(nx=64, ny=64, params=SimpleNamespace(k_b=0.05, dtau=0.3), precision="f32", steps=3, tau=0.9)
    floor = energy_floor(sim)
    assert floor == pytest.approx(16 * 4096 * 0.05 * 2.0 ** -23)
    check_energy(0.15, 0.15 + 0.9 * floor, sim)
    with pytest.raises(tf.SimulationDiverged):
        check_energy(0.15, 0.15 + 2 * floor + 1e-4 * 0.15, sim)
    sim.precision = "f64"
    assert energy_floor(sim) < 2e-9 * floor
    with pytest.raises(tf.SimulationDiverged):
        check_energy(0.15, 0.15 + 0.9 * floor, sim)


@pytest.mark.slow
def test_an_f32_film_under_a_ramp_at_small_strain_stays_within_the_floor(make_sim):
    """The case that led to the floor: a 64 x 64 film in f32 at eps = 0.005 with the seed relaxed
    (20000 steps), eps raised by 1.375e-5 every 33 steps (wrinkle_to_blister's ramp, first
    version): H minus the load's work rose by up to 3.6e-4 of itself (5e-5) over motions of 3e-7
    l0; every rise is within the floor, and none in f64."""
    from taichi_film.runs.writers import energy_floor
    from taichi_film.studies.protocol import Seed, seed_film

    for precision in ("f32", "f64"):
        sim = make_sim(tf.Params(eps=0.005, k_h=0.0036, f_max=math.inf), tf.PeriodicBox(64, 64),
                       precision=precision)
        seed_film(sim, Seed(), np.random.default_rng(1))
        sim.step(20000)
        energies = [sim.energy() - sim.load_work]
        for _ in range(20):
            sim.set_eps(sim.params.eps + 1.375e-5)
            sim.step(33)
            energies.append(sim.energy() - sim.load_work)
        rises = np.diff(energies)
        assert rises.max() < energy_floor(sim), (precision, rises.max(), energy_floor(sim))
        if precision == "f64":
            assert rises.max() < 1e-12


def _tiny_scene():
    return tiny(load("telephone_cord")), TINY


def test_parameter_file_sets_values_and_bad_files_are_refused(tmp_path, capsys):
    import json
    from taichi_film.runs.scene import main
    scene, tiny_flags = _tiny_scene()
    good = tmp_path / "good.toml"
    good.write_text("eps = 0.07\nf_max = 0.04\n[seed]\nangle = 0.2\n[stage1]\ntolerance = 1e-4\n")
    out = main(scene, tiny_flags + ["--out", str(tmp_path / "good"), "--params", str(good), "--f-max", "0.045"])
    record = json.loads((out / "params.json").read_text())
    assert record["params"]["eps"] == 0.07 and record["params"]["f_max"] == 0.045  # the flag wins
    assert record["seed"]["angle"] == 0.2 and record["seed"]["length"] == scene.seed.length
    assert record["stage1"]["tolerance"] == 1e-4 and record["params_file"] == str(good)
    cases = {
        "unknown.toml": ("epsilon = 0.07\n", "unknown key 'epsilon'; allowed: k_s"),
        "type.toml": ('eps = "0.07"\n', "eps='0.07' must be a real number"),
        "range.json": ('{"k_h": -1}', "k_h=-1.0 is out of range"),
        "syntax.toml": ("eps = \n", "is not valid TOML"),
        "syntax.json": ('{"eps": 0.07,}', "is not valid JSON"),
        "list.json": ("[0.07]", "must hold a table of keys"),
        "seed_key.toml": ("[seed]\nsize = 3\n", "unknown key seed.size; allowed in [seed]: length"),
        "seed_table.toml": ("seed = 3\n", "seed must be a table"),
        "stage1.toml": ("[stage1]\ncheck_steps = 0.5\n", "check_steps=0.5 is out of range"),
    }
    for name, (text, message) in cases.items():
        path = tmp_path / name
        path.write_text(text)
        with pytest.raises(SystemExit) as exit_:
            main(scene, tiny_flags + ["--out", str(tmp_path / "bad"), "--params", str(path)])
        err = capsys.readouterr().err
        assert exit_.value.code == 2 and message in err and name in err and "Traceback" not in err, (name, err)
    with pytest.raises(SystemExit) as exit_:
        main(scene, tiny_flags + ["--out", str(tmp_path / "bad"), "--params", str(tmp_path / "missing.toml")])
    assert exit_.value.code == 2 and "cannot read it" in capsys.readouterr().err
    import os
    fifo = tmp_path / "fifo.toml"
    os.mkfifo(fifo)  # reading it would block for ever
    huge = tmp_path / "huge.toml"
    huge.write_text("# " + "x" * 70_000 + "\neps = 0.07\n")
    for path, message in [(fifo, "not a regular file"), (tmp_path, "not a regular file"),
                          (huge, "a parameter file has at most 65536")]:
        with pytest.raises(SystemExit) as exit_:
            main(scene, tiny_flags + ["--out", str(tmp_path / "bad"), "--params", str(path)])
        err = capsys.readouterr().err
        assert exit_.value.code == 2 and message in err and "Traceback" not in err, (path, err)
    assert not (tmp_path / "bad").exists()  # refused before anything was written


def test_a_full_disk_stops_the_run_clearly_and_resume_completes_it(tmp_path, capsys, monkeypatch):
    import csv
    import errno

    import imageio.v2 as imageio

    from taichi_film.render import figures
    from taichi_film.runs.scene import main
    scene, tiny_flags = _tiny_scene()
    real, calls = figures.write_png, []

    def full_after_three(path, rgb):
        calls.append(path)
        if len(calls) > 3:
            raise OSError(errno.ENOSPC, "No space left on device", str(path))
        real(path, rgb)

    monkeypatch.setattr(figures, "write_png", full_after_three)
    out = tmp_path / "run"
    with pytest.raises(SystemExit) as exit_:
        main(scene, tiny_flags + ["--out", str(out)])
    err = capsys.readouterr().err
    assert exit_.value.code == 2 and "No space left on device" in err and "--resume" in err, err
    assert "Traceback" not in err
    # nothing that looks finished; the checkpoint of the start of stage 2 is kept
    for name in ("movie.mp4", "final_state.npz", "panels.png", "metrics.png"):
        assert not (out / name).exists(), name
    assert checkpoint_files(out)
    monkeypatch.setattr(figures, "write_png", real)
    main(scene, tiny_flags + ["--out", str(out), "--resume"])
    assert len(list((out / "frames").glob("frame_*.png"))) == 5  # tau = 0, 3, ..., 12: none missing
    reader = imageio.get_reader(out / "movie.mp4")
    assert sum(1 for _ in reader) == 5
    reader.close()
    taus = [float(r["tau"]) for r in csv.DictReader(open(out / "metrics.csv"))]
    assert taus == pytest.approx([1.5 * k for k in range(9)])


def test_a_checkpoint_of_another_format_version_is_refused(straight_run, tmp_path):
    import json
    import shutil
    out = tmp_path / "run"
    shutil.copytree(straight_run, out)
    for path in checkpoint_files(out):
        with np.load(path) as data:
            arrays = {k: data[k] for k in data.files}
        header = json.loads(str(arrays.pop("header")))
        header["format"] = 99
        with open(path, "wb") as f:
            np.savez(f, header=np.array(json.dumps(header)), **arrays)
    with pytest.raises(CheckpointError, match="has format 99, this taichi_film reads format 1"):
        load_checkpoint(checkpoint_files(out)[-1])
    proc = scene(out, "--resume")
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 2 and "has format 99" in err and "Traceback" not in err, err


def test_a_checkpoint_of_another_run_is_refused(straight_run, tmp_path, make_sim):
    """params.json matches, but the checkpoint was copied in from a 16 x 16 run."""
    import shutil
    out = tmp_path / "run"
    shutil.copytree(straight_run, out)
    for path in checkpoint_files(out):
        path.unlink()
    other = make_sim(tf.Params(eps=0.065, k_h=0.01), tf.PeriodicBox(16, 16))
    save_checkpoint(other, out, {"counters": {"frames": 0, "rows": 0, "snapshots": 0}, "stage1_steps": 0})
    proc = scene(out, "--resume")
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 2 and "belongs to another run (lattice 16 x 16" in err and "Traceback" not in err, err


def test_a_missing_backend_leaves_no_folder_and_spares_an_old_run(straight_run, tmp_path):
    """CI and this machine have no GPU: --arch cuda fails before any file is touched,
    even with --overwrite on an existing run."""
    import shutil
    if shutil.which("nvidia-smi"):
        pytest.skip("this machine may have CUDA")
    out = tmp_path / "new"
    proc = scene(out, "--arch", "cuda")
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 2 and "arch='cuda'" in err and "Traceback" not in err, err
    assert not out.exists()
    old = tmp_path / "old"
    shutil.copytree(straight_run, old)
    before = sorted(p.name for p in old.iterdir())
    proc = scene(old, "--arch", "cuda", "--overwrite")
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 2 and sorted(p.name for p in old.iterdir()) == before


@pytest.mark.slow
@pytest.mark.cores
def test_sigterm_checkpoints_exits_143_and_resume_equals_the_straight_run(straight_run, tmp_path):
    """Defects caught: SIGTERM not handled (exit -15, no checkpoint) or mapped to
    SIGINT's 130; a stop that loses or repeats a frame or metrics row on resume."""
    out = tmp_path / "run"
    proc = scene(out)
    assert wait_for_checkpoints(out, proc, 1)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 143, err
    assert err.strip().splitlines()[-1].startswith("SIGTERM: stopped at tau") and "Traceback" not in err
    resumed = scene(out, "--resume")
    _, err = resumed.communicate(timeout=600)
    assert resumed.returncode == 0, err
    a, b = np.load(straight_run / "final_state.npz"), np.load(out / "final_state.npz")
    for key in ("positions", "attached", "tau"):
        np.testing.assert_array_equal(a[key], b[key])
    assert (straight_run / "metrics.csv").read_text() == (out / "metrics.csv").read_text()


def test_a_diverging_run_stops_with_diverged_txt_and_exit_3(tmp_path, capsys, monkeypatch):
    """Defect caught: a SimulationDiverged that escapes as a traceback, or a run that
    goes on to write a movie, a final state and figures of a broken state."""
    from taichi_film.runs.scene import main
    from taichi_film.model.simulation import Simulation, SimulationDiverged
    scene, tiny_flags = _tiny_scene()
    real = Simulation.step
    out = tmp_path / "run"

    def diverge_late(self, n=1):  # in stage 2 (after its first checkpoint), at tau > 6
        if checkpoint_files(out) and self.tau > 6.0:
            raise SimulationDiverged(f"non-finite displacement at step {self.steps} (tau = {self.tau:g})")
        return real(self, n)

    monkeypatch.setattr(Simulation, "step", diverge_late)
    with pytest.raises(SystemExit) as exit_:
        main(scene, tiny_flags + ["--out", str(out)])
    err = capsys.readouterr().err
    assert exit_.value.code == 3 and "non-finite displacement at step" in err and "Traceback" not in err, err
    assert "non-finite displacement" in (out / "DIVERGED.txt").read_text()
    for name in ("movie.mp4", "final_state.npz", "panels.png", "metrics.png"):
        assert not (out / name).exists(), name
    assert checkpoint_files(out)  # the last good checkpoint is kept
    frames = sorted((out / "frames").glob("frame_*.png"))
    assert 1 <= len(frames) < 5  # frames before the divergence only


def test_a_run_diverging_before_any_checkpoint_does_not_claim_one(tmp_path, capsys, monkeypatch):
    from taichi_film.runs.scene import main
    from taichi_film.model.simulation import Simulation, SimulationDiverged
    scene, tiny_flags = _tiny_scene()

    def diverge(self, n=1):
        raise SimulationDiverged("non-finite displacement at step 0 (tau = 0)")

    monkeypatch.setattr(Simulation, "step", diverge)  # in stage 1
    out = tmp_path / "run"
    with pytest.raises(SystemExit) as exit_:
        main(scene, tiny_flags + ["--out", str(out)])
    assert exit_.value.code == 3 and not checkpoint_files(out)
    text = (out / "DIVERGED.txt").read_text()
    assert "no checkpoint" in text and "checkpoint is kept" not in text


def test_overwrite_replaces_the_runs_files_and_spares_the_users(straight_run, tmp_path):
    """Defect caught: --overwrite that empties the folder (the user's notes, a second
    run's subfolder) instead of removing only what a run writes."""
    import shutil
    out = tmp_path / "run"
    shutil.copytree(straight_run, out)
    (out / "notes.txt").write_text("mine")
    (out / "analysis").mkdir()
    (out / "analysis" / "fit.csv").write_text("1,2\n")
    old_checkpoints = {p.name for p in checkpoint_files(out)}
    (out / "frames" / "frame_99999.png").write_bytes(b"stale")  # a frame of the old run
    (out / "frames" / "holiday.jpg").write_bytes(b"the user's")  # not the run's
    proc = scene(out, "--overwrite", "--tau", "60")
    _, err = proc.communicate(timeout=600)
    assert proc.returncode == 0, err
    assert "kept what the run did not write: analysis/, " in err and "notes.txt" in err
    assert (out / "frames" / "holiday.jpg").read_bytes() == b"the user's"
    assert (out / "notes.txt").read_text() == "mine" and (out / "analysis" / "fit.csv").read_text() == "1,2\n"
    assert not (out / "frames" / "frame_99999.png").exists()
    assert len(list((out / "frames").glob("frame_*.png"))) == 3  # tau = 0, 30, 60
    assert not old_checkpoints & {p.name for p in checkpoint_files(out)}


def test_a_failed_figure_write_keeps_the_run_and_leaves_no_half_figure(tmp_path, capsys, monkeypatch):
    """Defect caught: a figure error that loses the finished run, or leaves a
    half-written panels.png that looks complete."""
    from taichi_film import render
    from taichi_film.runs.scene import main
    scene, tiny_flags = _tiny_scene()

    def half_then_fail(*args, **kwargs):
        path = [a for a in args if isinstance(a, Path)][0]
        path.write_bytes(b"\x89PNG half")
        raise OSError(28, "No space left on device", str(path))

    monkeypatch.setattr(render, "panel_figure", half_then_fail)
    out = tmp_path / "run"
    with pytest.raises(SystemExit) as exit_:
        main(scene, tiny_flags + ["--out", str(out)])
    err = capsys.readouterr().err
    assert exit_.value.code == 2 and "figures could not be written" in err and "Traceback" not in err, err
    assert (out / "final_state.npz").exists() and (out / "movie.mp4").exists()
    assert not (out / "panels.png").exists() and not (out / "metrics.png").exists()


def test_resume_of_a_completed_run_says_so_and_changes_nothing(straight_run):
    """Defect caught: --resume on a finished run ran it again from its last checkpoint."""
    before = {p.name: p.stat().st_mtime_ns for p in straight_run.rglob("*") if p.is_file()}
    proc = scene(straight_run, "--resume")
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 0, err
    assert "is complete" in err and "nothing to do" in err
    assert {p.name: p.stat().st_mtime_ns for p in straight_run.rglob("*") if p.is_file()} == before


def test_overwrite_refuses_a_folder_that_holds_no_run_of_ours(tmp_path):
    """Defect caught: --overwrite on a folder that was not a run deleted the user's
    frames/holiday.jpg and metrics.csv."""
    out = tmp_path / "mine"
    (out / "frames").mkdir(parents=True)
    (out / "frames" / "holiday.jpg").write_bytes(b"the user's")
    (out / "metrics.csv").write_text("a,b\n1,2\n")
    (out / "params.json").write_text('{"something": "else"}')
    proc = scene(out, "--overwrite")
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 2 and "holds no run of taichi_film" in err
    assert (out / "frames" / "holiday.jpg").read_bytes() == b"the user's"
    assert (out / "metrics.csv").read_text() == "a,b\n1,2\n"
    assert sorted(p.name for p in out.rglob("*")) == ["frames", "holiday.jpg", "metrics.csv", "params.json"]


def test_ctrl_c_in_stage_1_stops_at_once_and_says_what_to_do(tmp_path):
    """Defect caught: SIGINT was only heard once stage 1 (the seed's relaxation, minutes at
    300^2) had ended.  Stage 1 here never settles (a tolerance of 1e-30)."""
    params = tmp_path / "long_stage1.toml"
    params.write_text("[stage1]\ntolerance = 1e-30\nmax_steps = 10000000\n")
    out = tmp_path / "run"
    proc = scene(out, "--params", str(params))
    start = time.time()
    while not (out / "params.json").exists() and time.time() - start < 120 and proc.poll() is None:
        time.sleep(0.05)
    time.sleep(2.0)  # into stage 1 (the handlers are set just after params.json is written)
    assert proc.poll() is None, "the run ended before it could be interrupted"
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "stopped in stage 1" in err and "--overwrite" in err
    assert not checkpoint_files(out)  # the first checkpoint is stage 2's
