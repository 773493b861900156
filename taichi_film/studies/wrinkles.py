r"""Wrinkles of the film on a compliant substrate, measured against the closed forms.

    python -m taichi_film.studies.wrinkles                   # the table of docs/physics.md (~3 min)
    python -m taichi_film.studies.wrinkles --ratios 300 --quick

The closed forms (taichi_film.model.wrinkling, docs/physics.md): on a Winkler foundation
k_z, ``N_c = 2 sqrt(K D)`` and ``lambda = 2 pi (D / K)^(1/4)``; on an incompressible
half-space of plane-strain modulus E_s' = E_f' / ratio, ``sigma_c = (E_f'/4)(3 E_s' /
E_f')^(2/3)``, ``lambda = 2 pi h (E_f' / (3 E_s'))^(1/3)`` and, for straight wrinkles just
above threshold, the amplitude ``h sqrt(eps / eps_c - 1)``, with E_f' and h of eq. 2.

What the model is asked, each on a small periodic film with every node attached:

* **the threshold**: a small height mode of the box (the one nearest the continuum's
  wavelength) grows or decays at a rate linear in the strain near threshold; its rates at
  0.97 and 1.03 of the continuum's eps_c, interpolated to zero, give the model's threshold
  (equibiaxial: the mismatch eps; uniaxial, Winkler only: eps = 0 and a box strain -e along
  x, the substrate strained with it);
* **the wavelength**: in a box of some 20 wavelengths every mode is seeded at 1e-5 l0 and
  the film stepped at 1.02 and at 1.04 eps_c; each mode's growth rate is read off its
  amplitude, a parabola through the fastest three gives the fastest-growing wavenumber, and
  the two, extrapolated to eps_c, the wavelength at threshold (above it the fastest-growing
  wavelength is shorter by the excess membrane force: 2 % at 1.02);
* **the amplitude** (half-space): the one-wavelength box at 1.1 and 1.3 eps_c relaxed to rest
  with k_h = 0 (no shear at the interface, as the closed form assumes; the paper's k_h = 1
  pins the film in plane and lowers the amplitude by about 13 %, measured).
"""
import argparse
import math
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..model import wrinkling
from ..model.lattice import PeriodicBox
from ..model.params import Params
from ..model.simulation import Simulation
from ..model.substrate import (MIN_WAVELENGTH, HalfSpaceSubstrate, WinklerSubstrate, lattice_transform,
                               lattice_wavenumbers)

__all__ = ["half_space_for", "dominant_wavelength", "closed_form_wavelength", "first_mode", "Row", "threshold", "fastest_wavelength", "amplitude", "table", "main"]

#: the strains (over the continuum's eps_c) at which the threshold's rates are measured
BRACKET = (0.97, 1.03)


def half_space_for(params: Params, ratio: float, nu_s: float = 0.5, every: int | None = None) -> HalfSpaceSubstrate:
    """The half-space of plane-strain modulus E_f' / ``ratio`` (E_f' of eq. 2's film)."""
    if not (isinstance(ratio, (int, float)) and math.isfinite(ratio) and ratio > 0):
        raise ValueError(f"ratio={ratio!r} is out of range: E_f'/E_s', a positive number")
    return HalfSpaceSubstrate(wrinkling.film_modulus(params) / ratio * (1.0 - nu_s ** 2), nu_s=nu_s, every=every)


def dominant_wavelength(heights: np.ndarray, spacing: float, attached: np.ndarray | None = None) -> float:
    """The wrinkles' wavelength in a height map (ny, nx) of the lattice: 2 pi over the
    power-weighted mean |k| of the spectrum between half and 1.5 times its power-weighted
    median |k| (which leaves out the harmonics of wrinkles of finite amplitude; no bins, so
    that it moves smoothly as the pattern coarsens); the mean removed, detached nodes set
    to the attached film's mean (a blister is not a wrinkle).  nan on a flat film."""
    z = np.array(heights, dtype=np.float64)
    if attached is not None:
        attached = np.asarray(attached, bool).reshape(z.shape)
        if not attached.any():
            return math.nan
        z = np.where(attached, z, z[attached].mean())
    z -= z.mean()
    if not np.any(z):
        return math.nan
    power = (np.abs(lattice_transform(z)) ** 2).ravel()
    k = lattice_wavenumbers(z.shape[1], z.shape[0], spacing).ravel()
    order = np.argsort(k)
    cumulative = np.cumsum(power[order])
    median = k[order][np.searchsorted(cumulative, 0.5 * cumulative[-1])]
    near = (k >= 0.5 * median) & (k <= 1.5 * median)
    return float(2 * np.pi * power[near].sum() / (power[near] * k[near]).sum())


def closed_form_wavelength(params: Params, substrate) -> float:
    """The continuum's wrinkle wavelength on ``substrate`` (Winkler or half-space)."""
    if isinstance(substrate, HalfSpaceSubstrate):
        return wrinkling.half_space_wavelength(params, substrate.plane_strain_modulus)
    return wrinkling.winkler_wavelength(params, substrate.k_z)


@dataclass(frozen=True)
class Row:
    """One check: what, the closed form's value, the model's, and the tolerance (relative)."""

    substrate: str
    quantity: str
    closed_form: float
    measured: float
    tolerance: float
    note: str = ""

    @property
    def error(self) -> float:
        return self.measured / self.closed_form - 1.0

    @property
    def holds(self) -> bool:
        return bool(abs(self.error) <= self.tolerance)


def _film(params, nx, ny, substrate, box_strain=None, precision="f64") -> Simulation:
    return Simulation(params, PeriodicBox(nx, ny), precision=precision, substrate=substrate, layout="nodes",
                      box_strain=box_strain)


def _mode_amplitude(sim, m: int) -> float:
    x = sim.anchors()[:, 0]
    return 2 * abs(np.dot(sim.heights().ravel(), np.exp(-2j * np.pi * m * x / sim.box[0]))) / sim.nodes


def threshold(params: Params, substrate, eps_c: float, wavelength: float, uniaxial: bool = False,
              steps: int = 3000) -> tuple[float, float]:
    """The model's threshold strain (module docstring) and the wavelength of the box mode it
    was measured on; ``eps_c`` and ``wavelength`` are the continuum's (the bracket and the
    box)."""
    m = 2
    nx = max(8, round(m * wavelength / params.l0))
    rates = []
    for r in BRACKET:
        eps = r * eps_c
        p = params.replace(eps=0.0 if uniaxial else eps, f_max=math.inf)
        strain = np.diag([-eps, 0.0]) if uniaxial else None
        with _film(p, nx, 4, substrate, strain) as sim:
            u = np.zeros((sim.nodes, 3))
            u[:, 2] = 1e-4 * np.cos(2 * np.pi * m * sim.anchors()[:, 0] / sim.box[0])
            sim.set_displacements(u)
            sim.step(steps)
            rates.append(math.log(_mode_amplitude(sim, m) / 1e-4) / steps)
            box = sim.box[0]
    (r0, r1), (e0, e1) = rates, BRACKET
    return eps_c * (e0 - r0 * (e1 - e0) / (r1 - r0)), box / m / (1 - (0 if uniaxial else eps_c))


def fastest_wavelength(params: Params, substrate, eps_c: float, wavelength: float, waves: int = 20,
                       over: float = 1.02, steps: int = 20000, seed: int = 1) -> float:
    """The fastest-growing wavelength at ``over`` eps_c in a box of ``waves`` continuum
    wavelengths (module docstring), in l0.  Above threshold it is shorter than lambda_c:
    to first order by the excess membrane force over N_c on either foundation
    (d ln k / d N = 1 / N_c at k_c, from the rate N k^2 - D k^4 - K(k)), so
    :func:`wavelength_at_threshold` extrapolates two of them."""
    nx = round(waves * wavelength / params.l0)
    p = params.replace(eps=over * eps_c, f_max=math.inf)
    with _film(p, nx, 4, substrate) as sim:
        u = np.zeros((sim.nodes, 3))
        u[:, 2] = 1e-5 * np.random.default_rng(seed).standard_normal(sim.nodes)
        sim.set_displacements(u)
        before = np.abs(lattice_transform(sim.heights()))[0]
        sim.step(steps)
        after = np.abs(lattice_transform(sim.heights()))[0]
        k = lattice_wavenumbers(sim.nx, sim.ny, p.substrate_spacing)[0]
    half = slice(1, nx // 2)
    with np.errstate(divide="ignore"):  # the stiffest modes decay below the smallest float: rate -inf
        rate = np.log(after[half] / before[half]) / steps
    i = int(np.argmax(rate))
    i = min(max(i, 1), rate.size - 2)
    y0, y1, y2 = rate[i - 1:i + 2]
    k0, dk = k[half][i], k[half][i + 1] - k[half][i]
    peak = k0 + dk * 0.5 * (y0 - y2) / (y0 - 2 * y1 + y2)
    return 2 * math.pi / peak


def wavelength_at_threshold(params: Params, substrate, eps_c: float, wavelength: float,
                            overs=(1.02, 1.04)) -> float:
    """The fastest-growing wavelength extrapolated linearly to eps_c from ``overs``."""
    (a, la), (b, lb) = ((o, fastest_wavelength(params, substrate, eps_c, wavelength, over=o)) for o in overs)
    return la + (la - lb) * (a - 1.0) / (b - a)


def amplitude(params: Params, substrate, eps_c: float, wavelength: float, over: float,
              steps: int = 4_000_000, check: int = 20_000, rtol: float = 2e-5) -> tuple[float, float]:
    """(the amplitude of the one-wavelength box's wrinkle at rest, at ``over`` times the box
    mode's threshold, k_h = 0; that box mode's threshold) (module docstring).  Started at
    0.9 of the closed form's amplitude (the approach to rest is slow near threshold: its
    rate is twice the linear growth rate, some 1e-6 per step at E_f'/E_s' = 3000), and
    stepped until the amplitude changes by less than ``rtol`` in ``check`` steps."""
    nx = round(wavelength / params.l0)
    p = params.replace(k_h=0.0, f_max=math.inf)
    eps_box, _ = threshold(p, substrate, eps_c, nx * params.l0)  # its mode m = 2 of 2 nx: this box's mode
    start = 0.9 * wrinkling.film_thickness(params) * math.sqrt(over - 1.0)
    with _film(p.replace(eps=over * eps_box), nx, 4, substrate) as sim:
        u = np.zeros((sim.nodes, 3))
        u[:, 2] = start * np.cos(2 * np.pi * sim.anchors()[:, 0] / sim.box[0])
        sim.set_displacements(u)
        done, last = 0, start
        while done < steps:
            sim.step(check)
            done += check
            now = _mode_amplitude(sim, 1)
            if abs(now - last) < rtol * now:
                break
            last = now
        return now, eps_box


def labyrinth(params: Params, substrate, size: int = 256, tau: float = 3e4, every: float = 2e3,
              roughness: float = 1e-3, seed: int = 1, precision: str = "f32") -> list[tuple[float, float, float]]:
    """The wrinkles' wavelength and rms height as they grow and coarsen: a ``size``^2 film,
    every node attached, from random heights of ``roughness``; (tau, wavelength, rms) every
    ``every``."""
    p = params.replace(f_max=math.inf)
    out = []
    with Simulation(p, PeriodicBox(size, size), precision=precision, substrate=substrate) as sim:
        u = np.zeros((sim.nodes, 3))
        u[:, 2] = roughness * np.random.default_rng(seed).standard_normal(sim.nodes)
        sim.set_displacements(u)
        while sim.tau < tau - 1e-9:
            sim.step(int(round(every / p.dtau)))
            z = sim.heights()
            out.append((sim.tau, dominant_wavelength(z, p.substrate_spacing), float(np.sqrt(np.mean(z * z)))))
    return out


#: what counts as having appeared (l0): wrinkles, an rms height of the attached film away
#: from the seed; the seed's blister, its highest node above the attached film's highest
WRINKLED_RMS = 0.05
BUCKLED_HEIGHT = 1.0


def first_mode(params: Params, substrate, width: float, size: int | None = None, over: float = 3.0,
               tau: float = 2e4, every: float = 50.0, seed: int = 1, precision: str = "f32",
               both: bool = True) -> dict:
    """Which buckling mode a film with a debond of ``width`` (a detached rectangle, 3 widths
    long along x, barely lifted) takes first as eps ramps from 0.3 times the lower of the
    wrinkling strain (``eps_c``) and the debond's Euler strain on a rigid substrate
    (``eps_E = 4 pi^2 D / (a^2 sqrt3 k_s)``, clamped edges) to ``over`` times the higher (at
    most 0.12), over ``tau``, with no
    detachment (f_max = inf), on a ``size``^2 film (default: 3 (width + lambda), at least 96):
    the strains at which the attached film farther than width + lambda / 2 from the debond
    wrinkles (rms height WRINKLED_RMS) and at which the debond has buckled (its highest node
    BUCKLED_HEIGHT above the attached film's), checked every ``every`` (without ``both``, only
    until the first appears); ``first`` is "blister", "wrinkles", "both" (at one check) or
    "neither"."""
    from .protocol import Seed, seed_film

    D = params.bending_rigidity
    eps_c = (wrinkling.half_space_strain(params, substrate.plane_strain_modulus)
             if isinstance(substrate, HalfSpaceSubstrate) else wrinkling.winkler_strain(params, substrate.k_z))
    eps_e = 4 * math.pi ** 2 * D / (width ** 2 * math.sqrt(3) * params.k_s)
    top = min(max(over * min(eps_c, eps_e), over * max(eps_c, eps_e)), 0.12)  # well past both onsets
    start = 0.3 * min(eps_c, eps_e)
    lam = closed_form_wavelength(params, substrate)
    size = size or max(96, 2 * int(math.ceil(1.5 * (width + lam) / params.l0)))
    p = params.replace(eps=start, f_max=math.inf)
    rng = np.random.default_rng(seed)
    found = {"wrinkles": None, "blister": None}
    with Simulation(p, PeriodicBox(size, size), precision=precision, substrate=substrate) as sim:
        mask = seed_film(sim, Seed(length=min(3 * width, size / 2), width=width, angle=0.0, height=0.01, noise=0.0),
                         rng)
        x, y = sim.anchors().T
        cx, cy = sim.box[0] / 2, sim.box[1] / 2
        far = (np.hypot(np.minimum(abs(x - cx), sim.box[0] - abs(x - cx)),
                        np.minimum(abs(y - cy), sim.box[1] - abs(y - cy)))
               > width + lam / 2)
        u = sim.displacements()
        u[~mask, 2] += 1e-3 * rng.standard_normal(int((~mask).sum()))
        sim.set_displacements(u)
        steps = int(round(every / p.dtau))
        checks = int(math.ceil(tau / every))
        for i in range(1, checks + 1):
            eps = start + (top - start) * i / checks
            sim.set_eps(eps)
            sim.step(steps)
            z = sim.heights().ravel()
            attached = sim.attached()
            if found["wrinkles"] is None and far.any() and np.sqrt(np.mean(z[far & attached] ** 2)) > WRINKLED_RMS:
                found["wrinkles"] = eps
            if found["blister"] is None and z[mask].max() - z[attached].max() > BUCKLED_HEIGHT:
                found["blister"] = eps
            if all(v is not None for v in found.values()) or (not both and any(v is not None for v in found.values())):
                break
    onsets = {k: v for k, v in found.items() if v is not None}
    first = min(onsets, key=onsets.get) if onsets else "neither"
    if len(onsets) == 2 and onsets["wrinkles"] == onsets["blister"]:
        first = "both"
    return {"width": width, "eps_c": eps_c, "eps_E": eps_e, "wrinkles_at": found["wrinkles"],
            "blister_at": found["blister"], "first": first,
            "mei_width": lam / math.sqrt(3), "size": size}


def mode_map(params: Params, ratios=(30.0, 100.0, 300.0, 1000.0), widths=(4, 6, 8, 12, 16, 24), progress=print,
             **kwargs) -> list[dict]:
    """:func:`first_mode` over modulus ratios (half-spaces) and debond widths."""
    rows = []
    for ratio in ratios:
        substrate = half_space_for(params, ratio)
        for width in widths:
            row = {"ratio": ratio, **first_mode(params, substrate, width, **kwargs)}
            rows.append(row)
            progress(f"E_f'/E_s' = {ratio:g}, width {width:g} l0: {row['first']} first")
    return rows


def mode_map_figure(rows: list[dict], path) -> None:
    """Which mode came first, over E_f'/E_s' and the debond's width, with Mei et al.'s line
    2b = lambda / sqrt3 (the debond buckles as a clamped plate before the film wrinkles
    where it is wider)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    style = {"blister": ("o", "tab:red", "blister first"), "wrinkles": ("s", "tab:blue", "wrinkles first"),
             "both": ("D", "tab:purple", "at the same check"), "neither": ("x", "grey", "neither")}
    fig, ax = plt.subplots(figsize=(6.4, 3.8), dpi=110)
    for kind, (marker, colour, label) in style.items():
        chosen = [r for r in rows if r["first"] == kind]
        if chosen:
            ax.scatter([r["ratio"] for r in chosen], [r["width"] for r in chosen], marker=marker, color=colour,
                       label=label, zorder=3)
    ratios = np.geomspace(min(r["ratio"] for r in rows) / 1.3, max(r["ratio"] for r in rows) * 1.3, 100)
    params = Params()
    mei = [wrinkling.half_space_wavelength(params, half_space_for(params, q).plane_strain_modulus) / math.sqrt(3)
           for q in ratios]
    ax.plot(ratios, mei, "k--", label="Mei et al.: 2b = lambda / sqrt3")
    ax.set_xscale("log")
    ax.set_xlabel("E_f' / E_s'")
    ax.set_ylabel("debond width 2b (l$_0$)")
    ax.set_title("which mode appears first as eps ramps up", fontsize=10)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def table(ratios=(30.0, 300.0, 3000.0), k_zs=(0.002, 0.0005), quick: bool = False, progress=print) -> list[Row]:
    """The checks of the module docstring, as rows."""
    params = Params()
    rows = []
    for k_z in k_zs:
        sub = WinklerSubstrate(k_z)
        name = f"Winkler k_z = {k_z:g}"
        eps_c = wrinkling.winkler_strain(params, k_z)
        lam = wrinkling.winkler_wavelength(params, k_z)
        eps, _ = threshold(params, sub, eps_c, lam)
        rows.append(Row(name, "eps_c, equibiaxial", eps_c, eps, 0.02))
        # uniaxial (plane strain along x): N_xx = (lambda + 2 mu) e, lambda = mu = sqrt3 k_s / 4
        e_uni = 2 * math.sqrt(wrinkling.winkler_modulus(params, k_z, 0.0) * params.bending_rigidity) / (
            3 * math.sqrt(3) / 4 * params.k_s)
        eps, _ = threshold(params, sub, e_uni, lam, uniaxial=True)
        rows.append(Row(name, "e_c, uniaxial", e_uni, eps, 0.02))
        if not quick:
            rows.append(Row(name, "wavelength", lam, wavelength_at_threshold(params, sub, eps_c, lam), 0.02,
                            "the fastest-growing at 1.02 and 1.04 eps_c, extrapolated to eps_c"))
        progress(f"{name}: done")
    for ratio in ratios:
        sub = half_space_for(params, ratio)
        name = f"half-space E_f'/E_s' = {ratio:g}"
        e_s = sub.plane_strain_modulus
        eps_c, lam = wrinkling.half_space_strain(params, e_s), wrinkling.half_space_wavelength(params, e_s)
        eps, _ = threshold(params, sub, eps_c, lam)
        rows.append(Row(name, "eps_c", eps_c, eps, 0.03))
        if not quick:
            rows.append(Row(name, "wavelength", lam, wavelength_at_threshold(params, sub, eps_c, lam), 0.03,
                            "the fastest-growing at 1.02 and 1.04 eps_c, extrapolated to eps_c"))
            h = wrinkling.film_thickness(params)
            for over in (1.1, 1.3):
                a, eps_box = amplitude(params, sub, eps_c, lam, over)
                rows.append(Row(name, f"amplitude at {over:g} eps_c", h * math.sqrt(over - 1), a, 0.05,
                                "k_h = 0, the one-wavelength box"))
        progress(f"{name}: done")
    return rows


def markdown(rows: list[Row]) -> str:
    lines = ["| substrate | quantity | closed form | model | error | tolerance | |",
             "|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r.substrate} | {r.quantity} | {r.closed_form:.5g} | {r.measured:.5g} | "
                     f"{100 * r.error:+.2f} % | {100 * r.tolerance:g} % | {'holds' if r.holds else '**differs**'}"
                     f"{' (' + r.note + ')' if r.note else ''} |")
    return "\n".join(lines)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m taichi_film.studies.wrinkles", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--ratios", type=float, nargs="+", default=[30.0, 300.0, 3000.0], metavar="R",
                        help="E_f'/E_s' of the half-spaces (default 30 300 3000)")
    parser.add_argument("--k-z", type=float, nargs="+", default=[0.002, 0.0005], metavar="K",
                        help="the Winkler foundations' k_z (default 0.002 0.0005: wavelengths of 14 and 20 l0)")
    parser.add_argument("--quick", action="store_true", help="thresholds only (about 10 s)")
    parser.add_argument("--mode-map", type=Path, default=None, metavar="PNG",
                        help="instead: which mode a film with a debond takes first as eps ramps up, over --ratios and "
                             "debond widths 4-24 l0, against Mei et al.'s criterion; its figure to PNG and its rows "
                             "beside it as .json (some 20 min)")
    parser.add_argument("--threads", type=int, default=None)
    args = parser.parse_args(argv)
    for r in args.ratios:
        if not (math.isfinite(r) and 20 <= r <= 1e5):
            parser.error(f"--ratios {r:g} is out of range: 20 to 1e5 (below 20 the wrinkles are shorter than the "
                         f"{MIN_WAVELENGTH:g} l0 the lattice resolves)")
    for k in args.k_z:
        if not (math.isfinite(k) and 1e-6 <= k <= 0.05):
            parser.error(f"--k-z {k:g} is out of range: 1e-6 to 0.05 (wavelengths of 9 to 900 l0)")
    import taichi_film as tf

    if args.mode_map is not None:
        tf.init(precision="f32", threads=args.threads)
        rows = mode_map(Params(k_h=0.0036), args.ratios, progress=lambda s: print(s, file=sys.stderr, flush=True))
        print("| E_f'/E_s' | width | eps_c | eps_E (rigid edges) | wrinkles at | blister at | first | Mei's width |")
        print("|---|---|---|---|---|---|---|---|")
        for r in rows:
            fmt = lambda v: "-" if v is None else f"{v:.4g}"  # noqa: E731
            print(f"| {r['ratio']:g} | {r['width']:g} | {r['eps_c']:.4g} | {r['eps_E']:.4g} | {fmt(r['wrinkles_at'])} | "
                  f"{fmt(r['blister_at'])} | {r['first']} | {r['mei_width']:.3g} |")
        mode_map_figure(rows, args.mode_map)
        import json

        args.mode_map.with_suffix(".json").write_text(json.dumps(rows, indent=1))
        print(f"wrote {args.mode_map} and {args.mode_map.with_suffix('.json')}")
        return 0
    tf.init(precision="f64", threads=args.threads)
    start = time.perf_counter()
    rows = table(args.ratios, args.k_z, args.quick, progress=lambda s: print(s, file=sys.stderr, flush=True))
    print(markdown(rows))
    print(f"\n{sum(r.holds for r in rows)} of {len(rows)} rows within their tolerance "
          f"({time.perf_counter() - start:.0f} s)")
    return 0 if all(r.holds for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
