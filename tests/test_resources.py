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


def test_a_map_too_large_for_the_machine_is_refused(tmp_path, capsys):
    from taichi_film.presets import delamination_map

    with pytest.raises(SystemExit) as exit_:
        delamination_map.main(["--size", "60000", "--workers", "2", "--out", str(tmp_path / "map")])
    err = capsys.readouterr().err
    assert exit_.value.code == 2 and "--size=60000 with --workers=2 needs about" in err
    assert "fewer --workers" in err and not (tmp_path / "map").exists()
