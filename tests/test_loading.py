"""Loading that changes in time: the schedule's eps(tau), Simulation.set_eps
(the film carried with its substrate, the energy's jump counted as the load's work),
H - load_work never rising in a ramped run, and a ramped run resumed bitwise."""
import csv
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import taichi_film as tf
from taichi_film.model.lattice import PeriodicBox, box_size
from taichi_film.studies.loading import Schedule, parse_points

SCENE = Path(__file__).resolve().parents[1] / "scenes" / "telephone_cord.py"


def test_the_schedule_is_straight_between_its_points_and_jumps_where_two_share_a_tau():
    ramp = Schedule(((0, 0.04), (2e4, 0.08)))
    assert ramp.eps_at(0) == 0.04 and ramp.eps_at(1e4) == pytest.approx(0.06) and ramp.eps_at(5e4) == 0.08
    step = Schedule(parse_points(["0:0.05", "5e3:0.05", "5e3:0.06"]), every=100.0)
    assert step.eps_at(4999.9) == 0.05 and step.eps_at(5000.0) == 0.06
    cycle = Schedule(((0, 0.04), (1e4, 0.07), (2e4, 0.04)))
    assert cycle.eps_at(1e4) == 0.07 and cycle.eps_at(1.5e4) == pytest.approx(0.055)
    assert step.times(6000) == [100.0 * k for k in range(1, 51)]  # every 100 to the last point, which is one of them
    assert Schedule(((0, 0.05), (0, 0.06))).start == 0.06


@pytest.mark.parametrize("points, message", [
    (((1.0, 0.05),), "must be at tau = 0"), (((0, 0.05), (10, 0.6)), "eps=0.6 .* out of range"),
    (((0, 0.05), (10, 0.06), (5, 0.07)), "the taus must not decrease"), ((), "one or more"),
])
def test_bad_schedules_are_refused_naming_what(points, message):
    with pytest.raises(ValueError, match=message):
        Schedule(points)
    with pytest.raises(ValueError, match="not TAU:EPS"):
        parse_points(["0:0.05", "5e3"])


def test_set_eps_carries_the_film_with_its_substrate_and_counts_the_work():
    """The displacements from the anchors are kept, the anchors and the box scale by
    (1 - eps')/(1 - eps), the energy's jump is the load's work (returned and summed), and
    the same eps again does nothing."""
    params = tf.Params(eps=0.05, k_h=0.1, f_max=0.05)
    with tf.Simulation(params, PeriodicBox(30, 30), precision="f64") as sim:
        rng = np.random.default_rng(0)
        u = sim.displacements()
        u[:, :] = 0.01 * rng.standard_normal(u.shape)
        u[100:, 2] = 0.0  # the attached nodes on the substrate, the detached ones above it
        u[:100, 2] = np.abs(u[:100, 2])
        sim.detach(np.arange(900) < 100)
        sim.set_displacements(u)
        anchors, before = sim.anchors(), sim.energy()
        work = sim.set_eps(0.07)
        assert np.array_equal(sim.displacements(), u)
        assert np.allclose(sim.anchors(), anchors * 0.93 / 0.95, rtol=1e-12)
        assert sim.box == pytest.approx(box_size(30, 30, 0.93))
        assert work == pytest.approx(sim.energy() - before, rel=1e-12) and work > 0  # more compression
        assert sim.load_work == work and sim.set_eps(0.07) == 0.0 and sim.load_work == work
        assert sim.params.eps == 0.07


FLAGS = ["--size", "50", "--tau", "900", "--frame-every", "30", "--metrics-every", "15", "--checkpoint-every",
         "100", "--threads", "2", "--no-progress", "--precision", "f64", "--eps-schedule", "0:0.06", "600:0.075",
         "--eps-every", "20"]


def scene(out, *extra):
    return subprocess.Popen([sys.executable, str(SCENE), "--out", str(out), *FLAGS, *extra],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def test_a_ramped_run_never_raises_h_minus_the_loads_work(tmp_path):
    """A telephone cord whose eps ramps from 0.06 to 0.075 over tau = 600: the energy itself
    rises (the load works on the film), H - load_work never does; final_state.npz holds
    the substrate's eps at the end."""
    from taichi_film.presets import scene as preset
    from taichi_film.runs.scene import main

    out = main(preset("telephone_cord"), ["--out", str(tmp_path / "a"), *FLAGS])
    rows = list(csv.DictReader(open(out / "metrics.csv")))
    energy = np.array([float(r["energy"]) for r in rows])
    net = energy - np.array([float(r["load_work"]) for r in rows])
    assert float(rows[-1]["eps"]) == 0.075 and float(rows[0]["eps"]) == 0.06
    assert energy.max() > energy[0] and np.all(np.diff(net) <= 1e-9 * np.abs(net[:-1]))
    with np.load(out / "final_state.npz") as state:
        assert '"eps": 0.075' in str(state["params"])


@pytest.mark.slow
def test_a_ramped_run_stopped_and_resumed_ends_bitwise_where_the_straight_run_ends(tmp_path):
    """The ramp above, stopped with SIGINT after its checkpoints (the substrate's eps and the
    load's work are in them) and resumed."""
    import time

    straight = scene(tmp_path / "a")
    _, err = straight.communicate(timeout=600)
    assert straight.returncode == 0, err
    out = tmp_path / "b"
    proc = scene(out)
    start = time.time()
    while time.time() - start < 300 and proc.poll() is None:
        if any(int(p.stem.split("-")[1]) > 1000 for p in out.glob("checkpoint-*.npz")):
            break
        time.sleep(0.02)
    assert proc.poll() is None, "the run ended before it could be stopped"
    proc.send_signal(signal.SIGINT)
    proc.communicate(timeout=120)
    assert proc.returncode == 130
    resumed = scene(out, "--resume")
    _, err = resumed.communicate(timeout=600)
    assert resumed.returncode == 0, err
    with np.load(tmp_path / "a" / "final_state.npz") as a, np.load(out / "final_state.npz") as b:
        np.testing.assert_array_equal(a["positions"], b["positions"])
        assert a["params"] == b["params"]
    assert (tmp_path / "a" / "metrics.csv").read_text() == (out / "metrics.csv").read_text()
