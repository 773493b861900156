"""Ensembles over random seeds: the statistics against closed forms, the
attached islands' areas on synthetic masks with known answers, --seeds' refusals, and
(slow tier) a two-seed ensemble run, rerun and summed up."""
import csv
import json
import math

import numpy as np
import pytest

from taichi_film.analysis.ensemble import class_shares, summarise
from taichi_film.analysis.metrics import island_areas, island_stats

AREA = math.sqrt(3.0) / 2.0


def test_the_interval_is_students_t_on_the_mean():
    """[1, 2, 3, 4]: mean 2.5, s = sqrt(5/3), t(0.975, 3) = 3.182446 (the tables' value);
    NaNs are left out and counted; one value has no spread."""
    s = summarise([1, 2, 3, 4, float("nan")])
    half = 3.182446305 * math.sqrt(5.0 / 3.0) / 2.0
    assert (s["n"], s["missing"]) == (4, 1)
    assert s["mean"] == pytest.approx(2.5) and s["std"] == pytest.approx(math.sqrt(5.0 / 3.0))
    assert (s["lo"], s["hi"]) == pytest.approx((2.5 - half, 2.5 + half), rel=1e-8)
    one = summarise([7.0])
    assert one["mean"] == 7.0 and math.isnan(one["std"]) and math.isnan(one["lo"])
    assert summarise([float("nan")])["n"] == 0
    assert class_shares(["a", "b", "a", "a"]) == {"a": 0.75, "b": 0.25}


def test_the_interval_covers_the_true_mean_95_percent_of_the_time():
    """2000 samples of 5 normal values: the 95 % interval holds the true mean in 93.5-96.5 %
    of them (binomial spread 0.5 %)."""
    rng = np.random.default_rng(7)
    hits = 0
    for _ in range(2000):
        s = summarise(rng.normal(3.0, 2.0, 5))
        hits += s["lo"] <= 3.0 <= s["hi"]
    assert 0.935 <= hits / 2000 <= 0.965


def cells(nx, ny, step):
    """A detached grid of lines every ``step`` rows and columns: (ny/step) x (nx/step)
    islands of (step - 1)^2 nodes each on the periodic lattice."""
    i, j = np.meshgrid(np.arange(nx), np.arange(ny))
    detached = (i % step == 0) | (j % step == 0)
    return ~detached.ravel()


def test_island_areas_of_a_grid_of_cells_are_known():
    """A 24 x 24 lattice cut by detached lines every 6 rows and every 6 columns: 16 cells of
    25 nodes (the lines wrap around the periodic box, so no cell is split or merged)."""
    attached = cells(24, 24, 6)
    a = island_areas(attached, 24, 24)
    assert a.size == 16 and np.allclose(a, 25 * AREA)
    s = island_stats(attached, 24, 24, spacing=2.0)
    assert s.count == 16 and s.median_area == pytest.approx(25 * AREA * 4)
    assert s.weighted_area == pytest.approx(25 * AREA * 4) and s.cell_size == pytest.approx(math.sqrt(100 * AREA))


def test_island_areas_count_an_island_across_the_edge_once_and_drop_small_ones():
    """One attached band across the box's edge (rows 0-2 and 21-23 of 24) is one island of
    6 x 24 nodes; a lone attached node in the detached sheet is left out at min_nodes = 2."""
    rows = np.repeat(np.arange(24), 24)
    attached = (rows < 3) | (rows >= 21)
    attached[12 * 24 + 5] = True
    a = island_areas(attached, 24, 24, min_nodes=2)
    assert a.size == 1 and a[0] == pytest.approx(6 * 24 * AREA)
    assert island_areas(attached, 24, 24).size == 2
    assert island_stats(np.zeros(24 * 24, bool), 24, 24).count == 0


def parse(argv):
    from taichi_film.presets import scene
    from taichi_film.runs.scene_flags import build_parser

    cord = scene("telephone_cord")
    parser = build_parser(cord)
    return cord, parser, parser.parse_args(argv)


def test_seeds_are_n_or_a_list_and_bad_ensembles_are_refused_before_anything_runs(tmp_path, capsys):
    from taichi_film.runs.ensemble import run_ensemble, seeds_of
    from taichi_film.runs.scene import run_parsed
    from taichi_film.runs.settings import UsageError

    assert seeds_of([3]) == [1, 2, 3] and seeds_of([5, 0, 9]) == [5, 0, 9]
    for bad, message in (([0], "--seeds=0 is out of range: 1 to 1000"), ([2, 2], "a seed is repeated"),
                         ([10_000], "--seeds=10000 is out of range")):
        with pytest.raises(UsageError, match=message):
            seeds_of(bad)
    (tmp_path / "single").mkdir()
    (tmp_path / "single" / "params.json").write_text("{}")
    for argv, message in ((["--out", str(tmp_path / "single")], "holds a single run"),
                          (["--resume"], "--resume is implied by --seeds"),
                          (["--workers", "0"], "--workers=0 is out of range"),
                          (["--size", "30"], "--size=30 is too small for the seed")):
        cord, parser, args = parse(["--seeds", "2", "--out", str(tmp_path / "e"), *argv])
        with pytest.raises(SystemExit) as exit_:
            run_ensemble(cord, parser, args, [], run_parsed)
        assert exit_.value.code == 2 and message in capsys.readouterr().err
    assert not (tmp_path / "e").exists()


def test_workers_without_seeds_is_refused(capsys):
    from taichi_film.runs.scene import main
    from taichi_film.presets import scene

    with pytest.raises(SystemExit) as exit_:
        main(scene("telephone_cord"), ["--workers", "2", "--size", "50"])
    assert exit_.value.code == 2 and "--workers=2 is --seeds'" in capsys.readouterr().err


@pytest.mark.slow
def test_an_ensemble_runs_each_seed_in_its_folder_resumes_and_sums_up(tmp_path, capsys):
    """Two seeds of a small telephone cord: a run per seed (their own params.json with their
    random seed), members.csv with their measures, ensemble.csv whose mean and interval are
    those of the members' values; a rerun runs nothing; other settings in the same folder
    are refused."""
    from taichi_film.runs.ensemble import run_ensemble
    from taichi_film.runs.scene import run_parsed

    out = tmp_path / "e"
    argv = ["--seeds", "2", "--size", "60", "--tau", "600", "--out", str(out), "--no-progress"]
    cord, parser, args = parse(argv)
    assert run_ensemble(cord, parser, args, argv, run_parsed) == out
    for s in (1, 2):
        assert json.loads((out / f"seed_{s}" / "params.json").read_text())["random_seed"] == s
    members = list(csv.DictReader(open(out / "members.csv")))
    assert [int(m["random_seed"]) for m in members] == [1, 2]
    summary = {r["measure"]: r for r in csv.DictReader(open(out / "ensemble.csv"))}
    fractions = [float(m["fraction"]) for m in members]
    assert float(summary["fraction"]["mean"]) == pytest.approx(np.mean(fractions))
    assert float(summary["fraction"]["std"]) == pytest.approx(np.std(fractions, ddof=1))
    assert (out / "ensemble.png").stat().st_size > 0
    stamp = (out / "seed_1" / "final_state.npz").stat().st_mtime_ns
    cord, parser, args = parse(argv)
    run_ensemble(cord, parser, args, argv, run_parsed)
    assert (out / "seed_1" / "final_state.npz").stat().st_mtime_ns == stamp
    cord, parser, args = parse([*argv, "--eps", "0.06"])
    with pytest.raises(SystemExit) as exit_:
        run_ensemble(cord, parser, args, [], run_parsed)
    assert exit_.value.code == 2 and "holds an ensemble of other settings (they differ in params" in \
        capsys.readouterr().err


def test_the_maps_boundaries_over_seeds_say_where_and_whether_sharp():
    """Three seeds on one line: no growth -> cord between 0.06 and 0.07 in all three (sharp);
    cord -> branching at 0.075 in two and 0.085 in one (not sharp: mean 0.07833, spread
    0.00577); each cell's class shares and the modal class."""
    from taichi_film.studies.regimes import boundaries, boundary_spread, cell_shares

    classes = {1: ["no_growth", "single_cord", "branching_network", "branching_network"],
               2: ["no_growth", "single_cord", "branching_network", "branching_network"],
               3: ["no_growth", "single_cord", "single_cord", "branching_network"]}
    rows = [{"eps": e, "k_h": 0.01, "end_tau": 1.8e4, "random_seed": s, "morphology": c, "fraction": 0.1 * j}
            for s, line in classes.items() for j, (e, c) in enumerate(zip((0.06, 0.07, 0.08, 0.09), line))]
    found = boundaries(rows)
    assert len(found) == 6 and {b["random_seed"] for b in found} == {1, 2, 3}
    spread = {(b["below"], b["above"]): b for b in boundary_spread(found, 3)}
    first, second = spread[("no_growth", "single_cord")], spread[("single_cord", "branching_network")]
    assert first["sharp"] and first["eps_mean"] == pytest.approx(0.065) and first["seeds"] == 3
    assert not second["sharp"] and second["eps_mean"] == pytest.approx((0.075 * 2 + 0.085) / 3)
    assert second["eps_std"] == pytest.approx(np.std([0.075, 0.075, 0.085], ddof=1))
    cell = cell_shares(rows)[(0.08, 0.01, 1.8e4, None)]
    assert cell["shares"] == pytest.approx({"single_cord": 1 / 3, "branching_network": 2 / 3})
    assert cell["modal"] == "branching_network" and cell["seeds"] == 3 and cell["fraction"] == pytest.approx(0.2)
