"""An ensemble of runs summed up: each measure's mean, standard deviation and 95 %
confidence interval of the mean, and each class's share of the runs.

The interval is Student's t on the n values of a measure, mean +- t(0.975, n - 1) s /
sqrt(n) with s the sample standard deviation (``scipy.stats.t``): the spread of the mean
over seeds, not of one run.  Values that are NaN (a measure a run does not have, e.g. a
cord's wavelength in a network) are left out and counted apart.
"""
from __future__ import annotations

import math
from collections import Counter

import numpy as np

__all__ = ["summarise", "class_shares", "LEVEL"]

#: the confidence level of the interval
LEVEL = 0.95


def summarise(values) -> dict:
    """n, mean, std (ddof 1), the 95 % interval of the mean (lo, hi) and the NaNs left out."""
    from scipy import stats

    x = np.asarray([float(v) for v in values], dtype=float)
    finite = x[np.isfinite(x)]
    n = int(finite.size)
    out = {"n": n, "missing": int(x.size - n), "mean": math.nan, "std": math.nan, "lo": math.nan, "hi": math.nan}
    if n == 0:
        return out
    mean = float(finite.mean())
    out["mean"] = mean
    if n == 1:
        return out
    std = float(finite.std(ddof=1))
    half = float(stats.t.ppf(0.5 + LEVEL / 2, n - 1)) * std / math.sqrt(n)
    out.update(std=std, lo=mean - half, hi=mean + half)
    return out


def class_shares(classes) -> dict[str, float]:
    """Each class's share of the runs, largest first."""
    counts = Counter(classes)
    total = sum(counts.values())
    return {k: v / total for k, v in sorted(counts.items(), key=lambda kv: (-kv[1], kv[0]))}
