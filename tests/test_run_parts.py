"""The parts of a delamination run, each on its own (taichi_film.runs): the settings,
the folder rules, the writers' times and cut-back on resume, the checkpoint clock and
the signal guard.  The whole run through main is tested in test_scenes and test_runs."""
import csv
import os
import signal

import numpy as np
import pytest

from taichi_film.model.params import Params
from taichi_film.model.simulation import SimulationDiverged
from taichi_film.presets import scene
from taichi_film.runs.folder import RunStart, make_record, open_folder, prepare_output
from taichi_film.runs.run import StopOnSignals, Stopped
from taichi_film.runs.settings import UsageError, settings_from_args
from taichi_film.runs.scene_flags import build_parser
from taichi_film.runs.writers import Checkpoints, MetricsCsv, every


def settings(*flags, name="telephone_cord"):
    s = scene(name)
    return settings_from_args(s, build_parser(s).parse_args(list(flags)), flags)


class FakeSim:
    """What the writers read of a Simulation, on a 4 x 4 film with one detached node."""

    nx = ny = 4
    params = Params(dtau=0.3)
    precision = "f64"

    def __init__(self, energy=10.0, tau=0.0):
        self._energy, self.tau, self.steps = energy, tau, int(round(tau / 0.3))

    def energy(self):
        return self._energy

    def detached(self):
        mask = np.zeros(16, bool)
        mask[5] = True
        return mask

    def heights(self):
        return np.zeros((4, 4))

    def active_fraction(self):
        return 1.0


def test_settings_resolve_the_defaults_and_scale_the_snapshots():
    quick = settings("--quick")
    assert quick.geometry.nx == 120 and quick.end_tau == 6000.0
    assert quick.frame_every == pytest.approx(6000 / 150) and quick.metrics_every == pytest.approx(6000 / 300)
    assert quick.snapshots[-1] == pytest.approx(6000.0) and len(quick.snapshots) == 4
    assert str(quick.out) == os.path.join("renders", "telephone_cord")
    assert quick.rest["skipping"] and settings("--full-lattice").rest == {"skipping": False, "rest_delta": None}
    assert settings("--literal").params.f_max == 0.03
    assert settings("--z-max", "5").z_range == (0.0, 5.0) and quick.z_range == (0.0, 8.0)


@pytest.mark.parametrize("flags, message", [
    (("--resume", "--overwrite"), "--resume and --overwrite exclude each other"),
    (("--threads", "0"), "--threads=0 is out of range"),
    (("--checkpoint-minutes", "0"), "--checkpoint-minutes=0.0 is out of range"),
    (("--fps", "nan"), "--fps=nan is out of range"),
    (("--size", "40"), "too small for the seed"),
    (("--k-h", "-1"), "k_h=-1"),
])
def test_settings_refuse_bad_flags_with_a_usage_error_and_touch_nothing(tmp_path, flags, message):
    with pytest.raises(UsageError, match=message.replace("(", r"\(")):
        settings(*flags, "--out", str(tmp_path / "run"))
    assert not (tmp_path / "run").exists()


def test_every_includes_both_ends_despite_rounding():
    assert every(0.1, 0.3) == pytest.approx([0.0, 0.1, 0.2, 0.3])
    assert every(3.0, 10.0) == [0.0, 3.0, 6.0, 9.0]


def test_metrics_csv_cuts_back_to_the_checkpoint_and_stops_on_an_energy_rise(tmp_path):
    m = MetricsCsv(tmp_path, [0.0])
    m.open({})
    for k in range(3):
        m(FakeSim(energy=10.0 - k, tau=0.3 * k))
    m.close(finished=False)
    again = MetricsCsv(tmp_path, [0.0])
    again.open({"rows": 2})  # the checkpoint had two rows: the third is dropped
    again(FakeSim(energy=7.5, tau=0.9))
    again.close(finished=True)
    rows = list(csv.DictReader(open(tmp_path / "metrics.csv")))
    assert [float(r["energy"]) for r in rows] == [10.0, 9.0, 7.5] and rows[0]["detached_clusters"] == "1"
    with pytest.raises(SimulationDiverged, match="the energy rose from 7.5 to 8"):
        again(FakeSim(energy=8.0, tau=1.2))


def test_checkpoint_clock_counts_tau_and_wall_time_from_the_start(tmp_path):
    by_tau = Checkpoints(tmp_path, [], 0, tau=100.0, minutes=60.0, every_tau=50.0)
    assert not by_tau.due(FakeSim(tau=140.0)) and by_tau.due(FakeSim(tau=150.0))
    by_wall = Checkpoints(tmp_path, [], 0, tau=0.0, minutes=1e-9)
    assert by_wall.due(FakeSim(tau=0.3))
    assert not Checkpoints(tmp_path, [], 0, tau=0.0, minutes=60.0).due(FakeSim(tau=1e6))


def test_stop_on_signals_records_the_signal_and_gives_the_handler_back():
    before = signal.getsignal(signal.SIGTERM)
    with StopOnSignals() as stop:
        os.kill(os.getpid(), signal.SIGTERM)  # would end the test process without the guard
        assert stop.signum == signal.SIGTERM
        with pytest.raises(Stopped) as stopped:
            stop.check_stage1(FakeSim(tau=3.0))
        assert stopped.value.exit_code == 143 and stopped.value.in_stage1
    assert signal.getsignal(signal.SIGTERM) is before


def test_the_folder_rules(tmp_path):
    foreign = tmp_path / "mine"
    foreign.mkdir()
    (foreign / "notes.txt").write_text("mine")
    with pytest.raises(UsageError, match="exists and is not empty"):
        prepare_output(foreign, overwrite=False)
    with pytest.raises(UsageError, match="holds no run of taichi_film"):
        prepare_output(foreign, overwrite=True)
    assert (foreign / "notes.txt").read_text() == "mine"
    fresh = settings("--out", str(tmp_path / "fresh"), "--size", "60")
    assert open_folder(fresh, make_record(fresh)) == RunStart(None)
    assert (tmp_path / "fresh" / "params.json").exists() and (tmp_path / "fresh" / "frames").is_dir()
    resume = settings("--out", str(tmp_path / "none"), "--resume")
    with pytest.raises(UsageError, match="there is no run in"):
        open_folder(resume, make_record(resume))
    other = settings("--out", str(tmp_path / "fresh"), "--size", "80", "--resume")
    with pytest.raises(UsageError, match="size = 60 there, 80 here"):
        open_folder(other, make_record(other))


def test_a_signal_while_the_run_finishes_lets_it_finish_then_exits_130(tmp_path, capsys, monkeypatch):
    """Ctrl-C during the figures: they are written whole, the run is complete (a resume
    says so), and the exit code says it was interrupted."""
    from taichi_film.runs import run as run_module
    from taichi_film.runs.scene import main
    from helpers import FLAGS, load, tiny

    real = run_module.draw_figures

    def interrupted(*args):
        os.kill(os.getpid(), signal.SIGINT)
        return real(*args)

    monkeypatch.setattr(run_module, "draw_figures", interrupted)
    with pytest.raises(SystemExit) as exit_:
        main(tiny(load("telephone_cord")), FLAGS + ["--out", str(tmp_path / "run")])
    err = capsys.readouterr().err
    assert exit_.value.code == 130 and "arrived as the run was finishing; it finished first" in err
    for name in ("final_state.npz", "movie.mp4", "panels.png", "metrics.png"):
        assert (tmp_path / "run" / name).stat().st_size > 0
    monkeypatch.setattr(run_module, "draw_figures", real)
    main(tiny(load("telephone_cord")), FLAGS + ["--out", str(tmp_path / "run"), "--resume"])
    assert "is complete" in capsys.readouterr().err


def test_preflight_draws_a_blank_frame_before_the_folder_is_touched(tmp_path):
    from taichi_film.runs.run import preflight

    s = settings("--out", str(tmp_path / "run"), "--size", "60")
    preflight(s)
    assert not (tmp_path / "run").exists()


def test_the_kernel_cache_is_empty_until_taichi_writes_a_kernel_there(tmp_path, monkeypatch):
    """kernel_cache(): the folder of TI_OFFLINE_CACHE_FILE_PATH, empty without a .tic file
    (a run then says it compiles its kernels), not empty with one."""
    from taichi_film.model.backend import kernel_cache

    monkeypatch.setenv("TI_OFFLINE_CACHE_FILE_PATH", str(tmp_path))
    assert kernel_cache() == (True, str(tmp_path))
    (tmp_path / "T0123.tic").write_bytes(b"")
    assert kernel_cache() == (False, str(tmp_path))
    monkeypatch.setenv("TI_OFFLINE_CACHE_FILE_PATH", str(tmp_path / "missing"))
    assert kernel_cache()[0]


def test_stage_1_reports_its_steps_and_the_heights_change():
    """relax_seed's progress callback: after each batch, the steps so far and the height's
    largest change over it, falling to below the tolerance where stage 1 ends."""
    import numpy as np

    import taichi_film as tf
    from taichi_film.model.lattice import PeriodicBox
    from taichi_film.studies.protocol import Seed, Stage1, relax_seed, seed_film

    seen = []
    with tf.Simulation(tf.Params(eps=0.065, k_h=0.01, f_max=0.05), PeriodicBox(50, 50), precision="f64") as sim:
        seed_film(sim, Seed(), np.random.default_rng(1))
        steps, settled = relax_seed(sim, Stage1(check_steps=500, tolerance=1e-4),
                                    progress=lambda s, c: seen.append((s, c)))
    assert settled and seen[-1][0] == steps and [s for s, _ in seen] == list(range(500, steps + 1, 500))
    assert seen[-1][1] < 1e-4 <= seen[-2][1]
