"""The studies' plots, drawn from the numbers they return: the stripe's phase diagram
(Fig. 2), the length scales L1 and L2, the plate study, and the adhesion calibration.
Each function takes plain numbers (the study lays them out) and writes one PNG."""
import numpy as np
from matplotlib.figure import Figure

__all__ = ["PATTERN_MARKERS", "phase_diagram_figure", "length_scales_figure", "plate_figure", "calibration_figure"]

#: the stripe's patterns: marker and colour
PATTERN_MARKERS = {"flat": ("s", "0.6"), "euler": ("o", "tab:blue"), "undulating": ("^", "tab:red"),
                   "varicose": ("D", "tab:green"), "varicose_deep": ("v", "tab:purple")}


def phase_diagram_figure(rows, patterns, path, eps1: float) -> None:
    """Fig. 2: each point (``rows``: dicts of nu, ratio = eps/eps1 and pattern) as a marker
    of its pattern, and the boundaries where each pattern's indicator crosses one half
    (``patterns``: the patterns in their order)."""
    nus = sorted({r["nu"] for r in rows})
    ratios = sorted({r["ratio"] for r in rows})
    index = {p: k for k, p in enumerate(patterns)}
    grid = np.full((len(ratios), len(nus)), np.nan)
    for r in rows:
        grid[ratios.index(r["ratio"]), nus.index(r["nu"])] = index[r["pattern"]]
    fig = Figure(figsize=(7, 5.5))
    ax = fig.subplots()
    X, Y = np.meshgrid(nus, ratios)
    for pattern in patterns:  # boundaries: where each class's indicator crosses one half
        if (grid == index[pattern]).any() and (grid != index[pattern]).any():
            ax.contour(X, Y, (grid == index[pattern]).astype(float), levels=[0.5], colors="k", linewidths=0.8)
    for pattern, (marker, colour) in PATTERN_MARKERS.items():
        pts = [(r["nu"], r["ratio"]) for r in rows if r["pattern"] == pattern]
        if pts:
            ax.scatter(*zip(*pts), marker=marker, c=colour, s=45, label=pattern.replace("_", " "), zorder=3)
    ax.set_yscale("log")
    ax.set_xlabel(r"Poisson ratio $\nu$")
    ax.set_ylabel(r"$\varepsilon/\varepsilon_1$")
    ax.set_title(f"Stripe of 24 rows: stable patterns ($\\varepsilon_1$ = {eps1:.5f})")
    ax.legend(fontsize=8, loc="upper left")
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def length_scales_figure(panels, path) -> None:
    """Two log-log panels, each ``(series, fit, xlabel, ylabel)``: ``series`` a list of
    (label, xs, ys) drawn as dots, ``fit`` None or (xs, ys, label) drawn as a line."""
    fig = Figure(figsize=(10, 4.2))
    axes = fig.subplots(1, 2)
    for ax, (series, fit, xlabel, ylabel) in zip(axes, panels):
        for i, (label, xs, ys) in enumerate(series):
            ax.plot(xs, ys, "o", ms=4, color=f"C{i}", label=label)
        if fit is not None:
            ax.plot(fit[0], fit[1], "k-", lw=1, label=fit[2])
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel(xlabel)
        ax.set_ylabel(ylabel)
        ax.legend(fontsize=7)
        ax.grid(alpha=0.3, which="both")
    fig.suptitle("The paper's length scales (each dot a run; 95 % intervals of the slopes)", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def plate_figure(data: dict, path) -> None:
    """Gamma / G0 against sigma / sigma_c (``data`` of taichi_film.studies.plate.figure_data):
    the closed forms' G_ss and G_side, the lattice's G_ss, the cohesive tunnel threshold
    (bracket and speed -> 0), the Gamma the threshold law's f_c stands for, and the sides'
    end states."""
    fig = Figure(figsize=(6.4, 4.0), dpi=110)
    ax = fig.add_subplot()
    r = data["ratios"]
    ax.plot(r, data["tunnel"], "k-", lw=1, label="tunnel front $G_{ss}$ (Hutchinson-Suo)")
    ax.plot(r, data["side"], "k--", lw=1, label="sides $G_{side}$ (Hutchinson-Suo)")
    for x, lo, hi, zero, lattice in data["cohesive"]:
        ax.plot([x, x], [lo, hi], color="C0", lw=3, alpha=0.5)
        ax.plot(x, zero, "o", color="C0", ms=5)
        ax.plot(x, lattice, "s", mfc="none", color="k", ms=6)
    for x, gamma in data["threshold"]:
        ax.plot(x, gamma, "^", color="C3", ms=6)
    for x, gamma, edge in data["sides"]:
        ax.plot(x, gamma, "D", color="C2", ms=5, mfc="none" if edge else "C2")
    ax.plot([], [], "s", mfc="none", color="k", label="lattice $G_{ss}$ (relaxed energies)")
    ax.plot([], [], "o", color="C0", label=r"cohesive: front stops at $\Gamma_c$ (speed $\to$ 0; bar: bracket)")
    ax.plot([], [], "^", color="C3", label="threshold: the $\\Gamma$ its $f_c$ stands for (sides' C)")
    ax.plot([], [], "D", color="C2", label=r"cohesive sides: $\Gamma$ at the width they stopped")
    ax.plot([], [], "D", color="C2", mfc="none", label="cohesive sides: still growing, or at the box's edge (width at the end)")
    ax.set_xscale("log")
    ax.set_xlim(1.0, r[-1])
    ax.set_xlabel(r"$\sigma/\sigma_c = \varepsilon/\varepsilon_c$ of the blister (log)")
    ax.set_ylabel(r"$\Gamma / G_0$")
    ax.set_ylim(0, 4.5)
    ax.set_title("Straight blisters on a stiff substrate: both adhesion laws against plate theory", fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=6.5, loc="upper right")
    fig.tight_layout()
    fig.savefig(path)


def calibration_figure(points: list[dict], path) -> None:
    """C = Gamma k_b / f_max^2 against eps/eps_c, one line per width and substrate (the
    points of taichi_film.studies.adhesion.calibrate)."""
    fig = Figure(figsize=(6.2, 3.6), dpi=110)
    ax = fig.add_subplot()
    styles = {1.0: "-", 0.1: "--", 0.01: ":"}
    for k_h in sorted({p["k_h"] for p in points}, reverse=True):
        for n in sorted({p["rows"] for p in points}):
            line = sorted((p["eps"] / p["eps_c"], p["gamma"] * p["k_b"] / p["pull"] ** 2)
                          for p in points if p["k_h"] == k_h and p["rows"] == n)
            ax.plot(*zip(*line), styles.get(k_h, "-."), marker="o", ms=3,
                    label=f"k_h = {k_h:g}, {n} rows")
    ax.set_xlabel(r"$\varepsilon / \varepsilon_c$ of the straight blister")
    ax.set_ylabel(r"$C = \Gamma\, k_b / f_{max}^2$")
    ax.set_title("Adhesion energy of f_max, measured on straight blisters", fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=6, ncol=3)
    fig.tight_layout()
    fig.savefig(path)
