r"""The paper's length scales measured: L1 = sqrt(eps) k_b / f_max and L2 = l0 sqrt(k_s / k_h).

Jagla (Sec. III): a blister's equilibrium size is of order L1 = sqrt(eps) k_b / f_max (the
balance of the film's bending against the detachment force); the attached film relaxes
in plane over L2 = l0 sqrt(k_s / k_h); in the networks "the typical size of these sectors
is roughly determined by L2, whereas the typical width of the delaminated stripes between
sectors is order L1".

Each point is the regime map's protocol (:func:`~taichi_film.studies.regimes.delamination_point`)
measured for

- the stripes' width: the detached area over the length of its centre lines
  (``skeleton_stats``' mean width, l0), for cords and networks alike;
- the sectors' size: sqrt of the median area of the attached islands of 10 nodes or more
  (``island_stats``' cell size, l0).

:func:`power_fit` fits log y = log a + b log x by least squares and gives b with its 95 %
interval (Student's t on the residuals); :func:`exponents` fits several variables at once
(log y = c + sum_i b_i log x_i), so that a sweep that varies eps, k_b and f_max separately
tells which of them enter, and how, against the paper's L1 = eps^(1/2) k_b^1 f_max^(-1).
"""
from __future__ import annotations

import math

import numpy as np

__all__ = ["L1", "L2", "power_fit", "exponents", "scale_point", "PAPER_EXPONENTS"]

#: the exponents of L1 = eps^(1/2) k_b f_max^(-1) and L2 = k_h^(-1/2)
PAPER_EXPONENTS = {"eps": 0.5, "k_b": 1.0, "f_max": -1.0, "k_h": -0.5}


def L1(eps: float, k_b: float, f_max: float) -> float:
    """sqrt(eps) k_b / f_max (k_s = l0 = 1)."""
    return math.sqrt(eps) * k_b / f_max


def L2(k_h: float, k_s: float = 1.0, l0: float = 1.0) -> float:
    """l0 sqrt(k_s / k_h)."""
    return l0 * math.sqrt(k_s / k_h)


def _t(n_dof: int) -> float:
    from scipy import stats

    return float(stats.t.ppf(0.975, n_dof))


def exponents(columns: dict, y) -> dict:
    """log y = c + sum b_i log x_i by least squares over the finite, positive rows: each
    b_i with its 95 % interval, the prefactor exp(c), n and R^2; NaN intervals when there
    are no more rows than unknowns."""
    names = list(columns)
    X = np.column_stack([np.log(np.asarray(columns[k], float)) for k in names])
    yv = np.asarray(y, float)
    ok = np.isfinite(yv) & (yv > 0) & np.all(np.isfinite(X), axis=1)
    X, ly = X[ok], np.log(yv[ok])
    n, p = X.shape[0], len(names) + 1
    A = np.column_stack([np.ones(n), X])
    if n < p:
        raise ValueError(f"a fit of {p} unknowns needs {p} points or more; {n} are usable")
    coef, *_ = np.linalg.lstsq(A, ly, rcond=None)
    resid = ly - A @ coef
    dof = n - p
    out = {"n": n, "prefactor": float(math.exp(coef[0]))}
    ss = float(resid @ resid)
    total = float(((ly - ly.mean()) ** 2).sum())
    out["r2"] = 1.0 - ss / total if total > 0 else math.nan
    if dof > 0:
        cov = ss / dof * np.linalg.pinv(A.T @ A)
        half = _t(dof) * np.sqrt(np.diag(cov))
    else:
        half = np.full(p, math.nan)
    for k, name in enumerate(names, start=1):
        out[name] = {"exponent": float(coef[k]), "lo": float(coef[k] - half[k]), "hi": float(coef[k] + half[k])}
    return out


def power_fit(x, y) -> dict:
    """y = a x^b: b (``exponent``) with its 95 % interval (``lo``, ``hi``), a, n, R^2."""
    fit = exponents({"x": x}, y)
    return {**fit["x"], "prefactor": fit["prefactor"], "n": fit["n"], "r2": fit["r2"]}


def scale_point(eps: float, k_h: float, f_max: float, k_b: float = 0.05, size: int = 150,
                end_tau: float | None = None, random_seed: int = 1, seed_scale: float = 1.0) -> dict:
    """One point of a length-scale sweep (the sweep's task): the map's protocol with the
    seed's sides times ``seed_scale`` (so that a stiffer film's seed still buckles: scale
    it as sqrt(k_b / 0.05)), and the stripes' width and the sectors' size."""
    from ..analysis.metrics import island_stats, skeleton_stats
    from .regimes import delamination_point

    r = delamination_point(eps=eps, k_h=k_h, f_max=f_max, k_b=k_b, size=size, end_tau=end_tau,
                           random_seed=random_seed, seed_length=24.0 * seed_scale, seed_width=8.0 * seed_scale)
    attached = r["_arrays"]["attached"]
    s = skeleton_stats(~attached, size, size)
    cells = island_stats(attached, size, size, spacing=1.0 - eps)
    r.update(k_b=k_b, seed_scale=seed_scale, L1=L1(eps, k_b, f_max), L2=L2(k_h), stripe_width=s.mean_width,
             skeleton=s.length, cell_count=cells.count, cell_size=cells.cell_size)
    return r


#: a point's node count, from its arguments (the sweep sizes its pool by it: run_sweep's memory)
scale_point.nodes = lambda size, **_: size * size
