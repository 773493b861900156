"""Memory is asked for before it is allocated: a lattice, a scene or a map too large
for the machine is refused in one line with the estimate, and nothing is written."""
import pytest

import taichi_film as tf
from taichi_film.model import resources
from taichi_film.runs.scene import main
from helpers import FLAGS, load, tiny


def test_available_memory_is_what_the_machine_says():
    total = next(int(line.split()[1]) * 1024 for line in open("/proc/meminfo") if line.startswith("MemTotal:"))
    assert 0 < resources.available_memory() <= total


def test_a_scene_too_large_for_the_machine_is_refused_before_anything_is_written(tmp_path, capsys):
    with pytest.raises(SystemExit) as exit_:
        main(tiny(load("telephone_cord")), FLAGS + ["--size", "100000", "--out", str(tmp_path / "run")])
    err = capsys.readouterr().err
    assert exit_.value.code == 2 and "--size=100000 (f64) needs about" in err and "TiB" not in err
    assert "the largest --size that fits is about" in err and not (tmp_path / "run").exists()


def test_the_estimates_scale_with_the_lattice(monkeypatch, tmp_path, capsys):
    """With 300 MiB left, a 24 x 24 scene fits and a 200 x 200 one does not; a library
    Simulation of 600 x 600 (about 170 MiB of fields in f64) does not fit in 100 MiB."""
    monkeypatch.setattr(resources, "available_memory", lambda: 300 * 2**20)
    with pytest.raises(SystemExit) as exit_:
        main(tiny(load("telephone_cord")), FLAGS + ["--size", "200", "--out", str(tmp_path / "big")])
    assert exit_.value.code == 2 and "the largest --size that fits is about 1" in capsys.readouterr().err
    assert main(tiny(load("telephone_cord")), FLAGS + ["--out", str(tmp_path / "small")]).exists()
    monkeypatch.setattr(resources, "available_memory", lambda: 100 * 2**20)
    with pytest.raises(ValueError, match=r"a 600 x 600 lattice in f64 needs about 1\d\d MiB of memory"):
        tf.Simulation(tf.Params(), tf.PeriodicBox(600, 600), precision="f64")


def test_a_map_whose_point_alone_does_not_fit_is_refused(tmp_path, capsys):
    from taichi_film.presets import delamination_map

    with pytest.raises(SystemExit) as exit_:
        delamination_map.main(["--size", "60000", "--workers", "2", "--out", str(tmp_path / "map")])
    err = capsys.readouterr().err
    assert exit_.value.code == 2 and "--size=60000: one point needs about" in err
    assert "not even one fits: give a smaller --size" in err and not (tmp_path / "map").exists()
    assert len(err.strip().splitlines()) == 1


def test_a_sweep_runs_as_many_points_at_once_as_fit(monkeypatch):
    """With room for 2.5 points, 8 workers asked for become 2 and a line says why; fewer
    points than workers, or workers that fit, are not cut; a point that does not fit alone
    is refused; the checks of the presets no longer refuse --workers that would not fit
    together (the pool is sized instead).  A task's ``nodes`` gives its points' estimate
    (defaults included)."""
    from taichi_film.studies import regimes, sweep

    need = resources.point_bytes(200 * 200)
    monkeypatch.setattr(resources, "available_memory", lambda: int(2.5 * need))
    n, note = resources.pool_size(8, 10, need)
    assert n == 2 and note.startswith("2 workers, not 8: a point needs about") and "so 2 fit at once" in note
    assert resources.pool_size(8, 1, need) == (1, "") and resources.pool_size(2, 10, need) == (2, "")
    with pytest.raises(ValueError, match="a point needs about .* not even one fits"):
        resources.pool_size(1, 1, 3 * need)
    regimes.check_sweep(200, 8)  # 8 points of 200^2 do not fit at once, one does
    with pytest.raises(ValueError, match="--size=1200: one point needs about 1.3 GiB"):
        regimes.check_sweep(1200, 1)
    task = "taichi_film.studies.regimes:delamination_point"
    assert sweep._need(task, {"eps": 0.09, "k_h": 1.0}, None) == resources.point_bytes(120 * 120)  # the default size
    assert sweep._pool(task, 8, [("a", {"eps": 0.09, "k_h": 1.0, "size": 200})] * 5, None)[0] == 2
    assert sweep._pool(task, 8, [("a", {"eps": 0.09, "k_h": 1.0, "size": 200})] * 5, 1)[0] == 5  # memory given
    assert sweep._pool("helpers:dying_point", None, [("a", {})] * 3, None)[0] <= 3  # no estimate: the cores
