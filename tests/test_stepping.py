"""The stepping engine's one decision of how a run steps (taichi_film.model.stepping): the
layout of every combination a run can ask for, and the refusals, without building a film."""
import pytest

from taichi_film.model.integrators import SERIAL_NODES
from taichi_film.model.stepping import Layout, choose_layout, run_layout


def test_auto_keeps_small_lattices_on_the_serial_per_node_step_and_takes_lanes_above():
    assert choose_layout("auto", 40, 40, "f64", "cpu", None) == Layout(None, False, False, True)
    assert 96 * 96 > SERIAL_NODES
    assert choose_layout("auto", 96, 96, "f64", "cpu", None) == Layout(4, False, False, False)  # strided lanes
    assert choose_layout("auto", 96, 96, "f64", "cpu", 0.0) == Layout(4, True, True, False)     # tiles, skipping
    assert choose_layout("auto", 96, 96, "f32", "cpu", None).lanes == 8
    # no lane count divides 97 x 2: node by node, in parallel (above the serial size)
    assert choose_layout("auto", 194, 96, "f64", "cpu", None) == Layout(None, False, False, False)
    # off the CPU: node by node, never serial (one GPU thread would run it)
    assert choose_layout("auto", 96, 96, "f64", "cuda", 0.0) == Layout(None, False, False, False)
    assert choose_layout("auto", 40, 40, "f64", "cuda", None).serial is False


def test_asked_layouts_are_given_or_refused_naming_why():
    assert choose_layout("nodes", 96, 96, "f64", "cpu", 0.0) == Layout(None, False, False, False)
    assert choose_layout("lanes", 96, 96, "f64", "cpu", 0.0) == Layout(4, False, True, False)  # rows skipped
    assert choose_layout("tiles", 96, 96, "f64", "cpu", None) == Layout(4, True, False, False)
    with pytest.raises(ValueError, match="layout='tiles' is not possible here: no lane count"):
        choose_layout("tiles", 194, 96, "f64", "cpu", None)
    with pytest.raises(ValueError, match="the cuda backend steps node by node"):
        choose_layout("lanes", 96, 96, "f64", "cuda", None)
    with pytest.raises(ValueError, match="layout='rows' is not known"):
        choose_layout("rows", 96, 96, "f64", "cpu", None)


def test_a_run_skipping_by_rows_asks_for_strided_lanes_only_where_lanes_apply():
    assert run_layout("rows", 96, 96, "f64", "cpu") == "lanes"
    assert run_layout("tiles", 96, 96, "f64", "cpu") == "auto"
    assert run_layout(None, 96, 96, "f64", "cpu") == "auto"
    for where in ((40, 40, "f64", "cpu"), (194, 96, "f64", "cpu"), (96, 96, "f64", "cuda")):
        assert run_layout("rows", *where) == "auto", where
