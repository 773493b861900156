"""Frames, metrics rows and snapshots written by a worker process (taichi_film.runs.offload):
the same files byte for byte as written between steps, an error in the worker stops the run
as one in the main process does, and a run stopped and resumed ends where the straight one
does."""
import signal

import numpy as np
import pytest

from taichi_film.runs import checkpoint_files


def _tiny_scene():
    from helpers import FLAGS as TINY, load, tiny
    return tiny(load("telephone_cord")), TINY


def files(out):
    """Every file a run wrote (not its checkpoints or params.json, which records the flags)."""
    return {p.relative_to(out).as_posix(): p.read_bytes() for p in sorted(out.rglob("*"))
            if p.is_file() and not p.name.startswith("checkpoint-") and p.name != "params.json"}


def test_the_worker_writes_the_files_the_step_writes_between_its_steps(tmp_path):
    from taichi_film.runs.scene import main

    scene, flags = _tiny_scene()
    inline = main(scene, flags + ["--out", str(tmp_path / "inline"), "--writers", "inline"])
    worker = main(scene, flags + ["--out", str(tmp_path / "worker"), "--writers", "process"])
    a, b = files(inline), files(worker)
    assert sorted(a) == sorted(b) and {"movie.mp4", "metrics.csv", "panels.png", "frames/frame_00004.png"} <= set(a)
    assert [k for k in a if a[k] != b[k]] == []


def test_an_energy_rise_found_in_the_worker_stops_the_run_as_in_the_main_process(tmp_path, capsys, monkeypatch):
    """The metrics rows' energy check runs in the worker: a rise there must stop the run with
    exit 3, DIVERGED.txt, the message, no movie and no final state, as inline."""
    from taichi_film.model.simulation import Simulation
    from taichi_film.runs.scene import main

    scene, flags = _tiny_scene()
    real = Simulation.energy
    out = tmp_path / "run"

    def rising(self):  # the energy the main process copies for the rows, rising from tau > 6
        return real(self) + (1.0 if self.tau > 6.0 else 0.0)

    monkeypatch.setattr(Simulation, "energy", rising)
    with pytest.raises(SystemExit) as exit_:
        main(scene, flags + ["--out", str(out), "--writers", "process"])
    err = capsys.readouterr().err
    assert exit_.value.code == 3 and "the energy rose from" in err and "Traceback" not in err, err
    assert "the energy rose from" in (out / "DIVERGED.txt").read_text()
    for name in ("movie.mp4", "final_state.npz", "panels.png", "metrics.png"):
        assert not (out / name).exists(), name
    assert checkpoint_files(out)


@pytest.mark.slow
@pytest.mark.cores
def test_a_run_stopped_by_sigint_and_resumed_with_the_worker_ends_as_the_straight_run(tmp_path):
    from helpers import scene, wait_for_checkpoints

    straight = tmp_path / "straight"
    proc = scene(straight, "--writers", "inline")
    assert proc.communicate(timeout=600) and proc.returncode == 0
    out = tmp_path / "run"
    proc = scene(out, "--writers", "process")
    assert wait_for_checkpoints(out, proc, 2)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130 and "Traceback" not in err, err
    resumed = scene(out, "--resume", "--writers", "process")
    _, err = resumed.communicate(timeout=600)
    assert resumed.returncode == 0, err
    a, b = np.load(straight / "final_state.npz"), np.load(out / "final_state.npz")
    np.testing.assert_array_equal(a["positions"], b["positions"])
    assert (straight / "metrics.csv").read_bytes() == (out / "metrics.csv").read_bytes()
    frames_a, frames_b = sorted((straight / "frames").glob("*.png")), sorted((out / "frames").glob("*.png"))
    assert len(frames_a) == 31 and [p.read_bytes() for p in frames_a] == [p.read_bytes() for p in frames_b]


def test_auto_takes_a_process_only_where_the_step_leaves_a_core_idle_on_a_large_film():
    from taichi_film.runs.offload import AUTO_NODES, use_worker

    assert use_worker("process", 100, threads=2, cores=2) and not use_worker("inline", AUTO_NODES, 1, 8)
    assert use_worker("auto", AUTO_NODES, threads=2, cores=4)
    assert not use_worker("auto", AUTO_NODES, threads=2, cores=2)  # the worker would take the second band's core
    assert not use_worker("auto", AUTO_NODES - 1, threads=1, cores=4)  # too small to pay for its start
