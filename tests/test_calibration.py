"""The detachment calibration: one constant, the one every delamination scene runs, and
a cheap run in which the printed and the calibrated f_max give different outcomes."""
import math

import pytest

from taichi_film.model.params import CALIBRATED_F_MAX, CALIBRATION_REASON, DETACHMENT_CALIBRATION, PAPER_F_MAX
from taichi_film.studies.regimes import delamination_point, statement_holds, window_of
from taichi_film.studies.catalogue import PAPER_CASES, SEC3_STATEMENTS
from helpers import DELAMINATION, load


def test_the_constant_is_sqrt3_times_the_printed_f_max():
    assert PAPER_F_MAX == 0.03 and DETACHMENT_CALIBRATION == math.sqrt(3.0)
    assert CALIBRATED_F_MAX == pytest.approx(0.0519615242, rel=1e-9)
    assert "sqrt(3)" in CALIBRATION_REASON and "--literal" in CALIBRATION_REASON


@pytest.mark.parametrize("name", DELAMINATION)
def test_every_scene_runs_the_papers_eps_and_k_h_with_the_calibrated_f_max(name):
    scene = load(name)
    eps, k_h, _, end_tau = PAPER_CASES[scene.figure]
    p = scene.params
    assert (p.eps, p.k_h, p.k_b, p.k_nu, p.dtau) == (eps, k_h, 0.05, 0.0, 0.3)
    assert p.f_max is CALIBRATED_F_MAX or p.f_max == CALIBRATED_F_MAX
    assert scene.end_tau == end_tau and scene.size == 300
    assert scene.literal_params.f_max == PAPER_F_MAX and scene.literal_params.eps == eps


def test_the_statements_are_the_papers_cases():
    for figure, (eps, k_h, wanted, _) in PAPER_CASES.items():
        s = SEC3_STATEMENTS[figure]
        assert (s.eps, s.k_h) == (eps, k_h)
        assert s.wanted == ("spreading" if wanted == "almost_complete" else wanted)
    assert (SEC3_STATEMENTS["below"].eps, SEC3_STATEMENTS["below"].k_h) == (0.06, 0.01)


@pytest.mark.slow
def test_printed_and_calibrated_f_max_are_told_apart_below_the_cord():
    """eps = 0.06, k_h = 0.01 (the paper: "the blister is not able to grow"), 52 x 52 to
    tau = 1000: with f_max = 0.03 the seed grows (measured 2.93x its area), with
    sqrt(3) x 0.03 only its rim detaches (1.49x). Either threshold wrong by the factor,
    or the scenes' constant swapped for the printed one, turns one of the two around."""
    runs = {f: delamination_point(0.06, 0.01, f_max=f, size=52, end_tau=1000.0, precision="f64", min_tau=1e9)
            for f in (PAPER_F_MAX, CALIBRATED_F_MAX)}
    literal, calibrated = runs[PAPER_F_MAX], runs[CALIBRATED_F_MAX]
    assert literal["growth_ratio"] > 2.5 and literal["morphology"] != "no_growth", literal["growth_ratio"]
    assert calibrated["growth_ratio"] < 1.8 and calibrated["morphology"] == "no_growth", calibrated["growth_ratio"]
    assert statement_holds("below", {**calibrated, "stopped": "end_time"})
    assert not statement_holds("below", {**literal, "stopped": "end_time"})


def test_spreading_means_still_growing_not_halted():
    grown = {"morphology": "branching_network", "growth_ratio": 5.0, "late_growth": 0.1, "stopped": "end_time"}
    assert statement_holds("Fig. 6", grown)
    assert statement_holds("Fig. 6", {**grown, "morphology": "almost_complete", "stopped": "complete"})
    assert not statement_holds("Fig. 6", {**grown, "late_growth": 0.01})        # stopped growing
    assert not statement_holds("Fig. 6", {**grown, "stopped": "quiet"})
    assert not statement_holds("Fig. 6", {**grown, "growth_ratio": 1.5})       # only the rim
    assert statement_holds("Fig. 7", {**grown, "morphology": "halted_blister"})
    assert not statement_holds("Fig. 7", {**grown, "morphology": "no_growth"})


def test_the_window_is_the_unbroken_run_of_good_factors_around_sqrt3():
    cases = ["a", "b"]
    cs = [1.5, 1.6, 1.7, math.sqrt(3), 1.8, 1.9, 2.0]
    good = {1.6, 1.7, math.sqrt(3), 1.8, 2.0}  # 1.9 breaks the run, 2.0 lies outside it
    rows = [{"case": n, "c": c, "holds": c in good} for c in cs for n in cases]
    assert window_of(rows, cases, cs) == (1.6, 1.8)
    rows_b_fails = [r if not (r["case"] == "b" and r["c"] == 1.6) else {**r, "holds": False} for r in rows]
    assert window_of(rows_b_fails, cases, cs) == (1.7, 1.8)
    missing = [r for r in rows if not (r["case"] == "b" and r["c"] == 1.8)]  # not run is not good
    assert window_of(missing, cases, cs) == (1.6, math.sqrt(3))
    assert window_of([{**r, "holds": False} for r in rows], cases, cs) is None
