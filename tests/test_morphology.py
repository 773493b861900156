"""The morphology classifier on synthetic masks of every class, and on a small real run."""
import numpy as np
import pytest

from taichi_film.lattice import reference_positions
from taichi_film.morphology import classify_morphology

NX = NY = 80
XY = reference_positions(NX, NY, 1.0)
X, Y = XY[:, 0], XY[:, 1]
SEED = 0.01
TAUS = np.linspace(0, 1000, 11)
GROWING = np.linspace(SEED, 0.2, 11)


def band(angle, cx, cy, length, width):
    along = (X - cx) * np.cos(angle) + (Y - cy) * np.sin(angle)
    across = -(X - cx) * np.sin(angle) + (Y - cy) * np.cos(angle)
    return (np.abs(along) < length / 2) & (np.abs(across) < width / 2)


def fraction(mask):
    return mask.mean()


@pytest.mark.parametrize("name", ["no_growth", "halted_blister", "single_cord", "branching_network",
                                  "polygonal_network", "almost_complete"])
def test_classes_of_synthetic_masks(name):
    history = GROWING
    if name == "no_growth":
        mask = band(0.35, 40, 34, 10, 6)
        history = np.full(11, fraction(mask))
        seed = fraction(mask)
    elif name == "halted_blister":
        mask = band(0.35, 40, 34, 16, 8)
        history = np.r_[np.linspace(SEED, fraction(mask), 4), np.full(7, fraction(mask))]
        seed = SEED
    elif name == "single_cord":
        mask = band(0.35, 40, 34, 50, 6)
        seed = SEED
        history = np.linspace(SEED, fraction(mask), 11)
    elif name == "branching_network":
        mask = band(0.35, 40, 34, 50, 6) | band(0.35 + 2.1, 45, 36, 30, 6)
        seed = SEED
        history = np.linspace(SEED, fraction(mask), 11)
    elif name == "polygonal_network":
        mask = (np.abs(X % 20 - 10) < 4.5) | (np.abs(Y % 17.32 - 8.66) < 4.5)
        seed = SEED
        history = np.linspace(SEED, fraction(mask), 11)
    else:
        mask = ~band(0.0, 40, 34, 6, 6)
        seed = SEED
        history = np.linspace(SEED, fraction(mask), 11)
    cls, measures = classify_morphology(TAUS, history, mask, NX, NY, seed)
    assert cls == name, measures


def test_a_cord_that_crossed_the_box_and_stopped_is_still_a_cord():
    """A straight cord along a lattice row, wrapping through the periodic boundary: no
    tips, no junctions, no growth at the end: a cord (a compact blister would be halted)."""
    mask = np.abs(Y - 34) < 4
    history = np.r_[np.linspace(SEED, fraction(mask), 6), np.full(5, fraction(mask))]
    cls, measures = classify_morphology(TAUS, history, mask, NX, NY, SEED)
    assert cls == "single_cord" and measures["tips"] == 0 and measures["late_growth"] == 0, measures
    blister = band(0.35, 40, 34, 16, 8)
    cls, measures = classify_morphology(TAUS, history, blister, NX, NY, SEED)
    assert cls == "halted_blister" and measures["aspect"] < 2.5, measures


def test_needs_a_history():
    with pytest.raises(ValueError, match="history"):
        classify_morphology([0.0], [0.1], np.zeros(NX * NY, bool), NX, NY, 0.01)
