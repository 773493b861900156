"""The adhesion calibration shipped with the package: C(r) = Gamma k_b / f_max^2 of a straight
blister at r = eps / eps_c (step 6 of the package's docstring; adhesion_calibration.csv,
measured by taichi_film.studies.adhesion)."""
import csv

from .units import DATA

__all__ = ["mode_coefficient"]


def _calibration_rows() -> list[dict]:
    with open(DATA / "adhesion_calibration.csv", newline="") as f:
        return [{k: float(v) for k, v in row.items()} for row in csv.DictReader(f)]


def mode_coefficient(ratio: float) -> float:
    """C(r) = Gamma k_b / f_max^2 of a straight blister at r = eps / eps_c on the stiff
    substrate (k_h = k_s, Hutchinson and Suo's rigid one), interpolated in the shipped
    calibration: the mean over its three widths (10, 14, 20 rows), which agree within
    1.2 percent up to r = 2 and 10 percent at r = 8."""
    import numpy as np

    by_ratio = {}
    for r in _calibration_rows():
        if r["k_h"] == 1.0:
            by_ratio.setdefault(round(r["eps"] / r["eps_c"], 6), []).append(r["gamma"] * r["k_b"] / r["pull"] ** 2)
    ratios = sorted(by_ratio)
    if not (isinstance(ratio, (int, float)) and ratios[0] <= ratio <= ratios[-1]):
        raise ValueError(f"mode_ratio={ratio!r} is out of range: the calibration covers eps/eps_c = "
                         f"{ratios[0]:g} .. {ratios[-1]:g}")
    return float(np.interp(ratio, ratios, [float(np.mean(by_ratio[r])) for r in ratios]))
