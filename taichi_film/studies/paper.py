"""The paper's statements of Sec. II as numbers: what each says, what counts as holding, and
the verdict from the measured points (the rows of ``taichi-film reproduce``'s report).

A row is a dict (:mod:`.report`): id, section, statement (the paper's words), measured,
holds (True, False, or None: the measurement cannot tell), tolerance, command.

- :func:`eps1_rows`: the lattice's Euler threshold against the paper's 0.0032, and its formula
  eps1 = 4 pi^2 k_b/(n^2 k_s l0^2) tested over widths and bending stiffnesses;
- :func:`nu_c_row`: where the Euler column's first instability turns from symmetric to
  undulating, from a grid of stripe points (nu, eps/eps1);
- :func:`wedge_row`: the symmetric pattern's range in eps above nu = 0.05, and the undulating
  wrinkle at large eps, from the same grid;
- :func:`length_rows`: the L1 and L2 statements of Sec. III from the length-scale fits
  (:mod:`.scales`).
"""
from __future__ import annotations

import math

__all__ = ["eps1_rows", "first_instabilities", "nu_c_boundary", "nu_c_row", "wedge_row", "deep_spacing_row", "length_rows"]

from .catalogue import (EPS1_PAPER, EPS1_TOLERANCE, FORMULA_DELTA, FORMULA_TOLERANCE, NU_C_PAPER, NU_C_TOLERANCE,
                        NU_C_ZONE, WEDGE_FACTOR, WEDGE_NU)

SYMMETRIC = ("varicose", "varicose_deep")
STRIPE_COMMAND = "python scenes/phase_diagram.py --nu {nu} --ratios {ratios}"


def eps1_rows(thresholds: dict) -> list[dict]:
    """``thresholds``: (rows, k_b) -> the lattice's eps1 (studies.stripe.euler_threshold), with
    (24, 0.05) among them.  Two rows: the value against the paper's, and the formula."""
    eps1 = thresholds[(24, 0.05)]
    rel = eps1 / EPS1_PAPER - 1.0
    command = ("python -c \"from taichi_film.studies.stripe import euler_threshold; "
               "from taichi_film import Params; print(euler_threshold(Params(k_b={k_b}), {n}))\"")
    rows = [{"id": "sec2.eps1", "section": "II",
             "statement": "the value of the critical strain eps1 is in this case eps1 ~ 0.0032 "
                          "(24 rows, k_b/(k_s l0^2) = 0.05)",
             "measured": f"eps1 = {eps1:.5g} (the discrete stripe's linear threshold; {rel:+.1%})",
             "holds": abs(rel) <= EPS1_TOLERANCE, "tolerance": f"within {EPS1_TOLERANCE:.0%} of 0.0032",
             "command": command.format(k_b=0.05, n=24)}]
    # eps1 (n + delta)^2 = 4 pi^2 k_b: the width that makes the formula exact, in rows
    widths = {key: math.sqrt(4 * math.pi ** 2 * key[1] / e) for key, e in thresholds.items()}
    delta = sum(w - n for (n, _), w in widths.items()) / len(widths)
    worst = max(abs(e * (n + delta) ** 2 / (4 * math.pi ** 2 * k_b) - 1.0) for (n, k_b), e in thresholds.items())
    literal = 4 * math.pi ** 2 * 0.05 / 24 ** 2
    rows.append({"id": "sec2.eps1_formula", "section": "II",
                 "statement": "eps1 = (4 pi^2/n^2) k_b/(l0^2 k_s), n the rows of the stripe (w = sqrt(3)/2 l0 n)",
                 "measured": f"the formula with n + {delta:.2f} rows fits all {len(thresholds)} thresholds "
                             f"(n = {', '.join(map(str, sorted({n for n, _ in thresholds})))}; k_b = "
                             f"{', '.join(f'{k:g}' for k in sorted({k for _, k in thresholds}))}) within "
                             f"{worst:.2%}; with n itself 24 rows give {literal:.5f}, {eps1 / literal - 1:+.1%} off "
                             "(the clamped rows beside the stripe bend too)",
                 "holds": worst <= FORMULA_TOLERANCE and FORMULA_DELTA[0] <= delta <= FORMULA_DELTA[1],
                 "tolerance": f"eps1 ~ k_b/(n + delta)^2 within {FORMULA_TOLERANCE:.0%} for one delta in "
                              f"[{FORMULA_DELTA[0]:g}, {FORMULA_DELTA[1]:g}] rows",
                 "command": command.format(k_b=0.1, n=48)})
    return rows


def first_instabilities(points) -> dict:
    """nu -> (the first class past the Euler column along increasing eps, its eps/eps1), or
    (None, None) where the column never breaks on the grid; ``points`` are dicts with nu,
    ratio, pattern."""
    out = {}
    for nu in sorted({p["nu"] for p in points}):
        line = sorted((p for p in points if p["nu"] == nu), key=lambda p: p["ratio"])
        first = next((p for p in line if p["pattern"] not in ("flat", "euler")), None)
        out[nu] = (None, None) if first is None else (first["pattern"], first["ratio"])
    return out


def _grid_command(points) -> str:
    nus = " ".join(f"{nu:.4g}" for nu in sorted({p["nu"] for p in points}))
    return STRIPE_COMMAND.format(nu=nus, ratios=" ".join(f"{r:g}" for r in sorted({p["ratio"] for p in points})))


def nu_c_boundary(points) -> tuple[float, float] | None:
    """(lo, hi): every grid nu up to lo turns symmetric first, every nu from hi on undulates
    first; None where the grid has no such pair with lo < hi."""
    lines = [(nu, c) for nu, (c, _) in first_instabilities(points).items() if c]
    lo = next((lines[k - 1][0] for k in range(len(lines), 0, -1)
               if all(c in SYMMETRIC for _, c in lines[:k])), None)
    hi = next((lines[k][0] for k in range(len(lines)) if all(c == "undulating" for _, c in lines[k:])), None)
    return None if lo is None or hi is None or lo >= hi else (lo, hi)


def nu_c_row(points) -> dict:
    """nu_c: the boundary between the lines whose Euler column first turns symmetric (all
    nu up to ``lo``) and those whose column first undulates (all nu from ``hi`` on); lines
    in between, where the two modes are nearly degenerate and either comes first, are the
    boundary's zone.  Holds if lo < hi, the zone is at most NU_C_ZONE wide and its middle
    lies within NU_C_TOLERANCE of 0.25."""
    first = first_instabilities(points)
    words = ("by increasing eps, the instability of the Euler column corresponds to a non-symmetric pattern for "
             "nu > nu_c ~ 0.25, whereas it corresponds to a symmetric one for nu < nu_c")
    seen = "; ".join(f"nu = {nu:.3g}: {c or 'none'}" + (f" at {r:g}" if r else "") for nu, (c, r) in first.items())
    row = {"id": "sec2.nu_c", "section": "II", "statement": words,
           "tolerance": f"symmetric first at every nu up to lo, undulating first from hi on, hi - lo <= {NU_C_ZONE:g}, "
                        f"nu_c = (lo + hi)/2 within {NU_C_TOLERANCE:g} of {NU_C_PAPER:g}", "command": _grid_command(points)}
    found = nu_c_boundary(points)
    if found is None:
        return {**row, "measured": f"no such boundary on the grid ({seen})", "holds": False}
    lo, hi = found
    nu_c, zone = 0.5 * (lo + hi), [nu for nu, (c, _) in first.items() if c and lo < nu < hi]
    mixed = (f"; between them {', '.join(f'{nu:.3g}' for nu in zone)} (either mode first)" if zone else "")
    return {**row, "measured": f"nu_c = {nu_c:.3f} +- {(hi - lo) / 2:.3f}: symmetric first up to nu = {lo:.3g}, "
                               f"undulating from {hi:.3g}{mixed} (first instabilities: {seen})",
            "holds": hi - lo <= NU_C_ZONE + 1e-12 and abs(nu_c - NU_C_PAPER) <= NU_C_TOLERANCE}


def wedge_row(points, nu_c: float = NU_C_PAPER) -> dict:
    """The symmetric wedge: at every grid nu in [WEDGE_NU, nu_c) the symmetric pattern's range
    (its lowest eps/eps1 to the first undulating one above it) spans at most WEDGE_FACTOR in
    eps, and at the grid's largest eps/eps1 every nu >= WEDGE_NU undulates."""
    nus = sorted({p["nu"] for p in points if p["nu"] >= WEDGE_NU - 1e-12})
    spans, top = [], []
    for nu in nus:
        line = sorted((p for p in points if p["nu"] == nu), key=lambda p: p["ratio"])
        top.append((nu, line[-1]["ratio"], line[-1]["pattern"]))
        sym = [p["ratio"] for p in line if p["pattern"] in SYMMETRIC]
        if nu >= nu_c or not sym:
            continue
        above = [p["ratio"] for p in line if p["ratio"] > min(sym) and p["pattern"] == "undulating"]
        spans.append((nu, min(sym), min(above) if above else math.inf))
    narrow = bool(spans) and all(b / a <= WEDGE_FACTOR for _, a, b in spans)
    wrinkled = bool(top) and all(c == "undulating" for *_, c in top)
    measured = ("symmetric from eps/eps1 = " + "; ".join(f"{a:g} to below {b:g} at nu = {nu:.3g} (x {b / a:.2f})"
                                                         for nu, a, b in spans) if spans else "no symmetric point")
    measured += "; at the largest strain: " + ", ".join(f"nu = {nu:.3g} {c} ({r:g})" for nu, r, c in top)
    return {"id": "sec2.wedge", "section": "II",
            "statement": "when larger values of eps are considered, the stability range of the symmetric pattern is "
                         "(at least for nu >~ 0.05) only a rather small wedge in the phase diagram; for sufficiently "
                         "large eps the undulated wrinkle pattern is observed always to be the stable one",
            "measured": measured, "holds": narrow and wrinkled,
            "tolerance": f"the symmetric range spans at most x {WEDGE_FACTOR:g} in eps at every nu in "
                         f"[{WEDGE_NU:g}, nu_c); undulating at the largest eps/eps1 for every nu >= {WEDGE_NU:g}",
            "command": _grid_command([p for p in points if p["nu"] >= WEDGE_NU - 1e-12])}


def deep_spacing_row(points) -> dict:
    """"When moving to larger values of eps [the deep valleys] become closer": along every nu
    line with two or more varicose_deep points, the number of deep valleys along the stripe
    (studies.stripe.deep_valleys of each point's ``_arrays["heights"]``) never falls as eps
    rises.  Undecided where no line has two such points."""
    from .stripe import deep_valleys

    lines = {}
    for p in sorted(points, key=lambda p: (p["nu"], p["ratio"])):
        if p["pattern"] == "varicose_deep" and "heights" in p.get("_arrays", {}):
            lines.setdefault(p["nu"], []).append((p["ratio"], deep_valleys(p["_arrays"]["heights"])))
    usable = {nu: line for nu, line in lines.items() if len(line) >= 2}
    closer = all(b >= a for line in usable.values() for (_, a), (_, b) in zip(line, line[1:]))
    seen = "; ".join(f"nu = {nu:.3g}: " + ", ".join(f"{n} at {r:g}" for r, n in line) for nu, line in lines.items())
    return {"id": "sec2.deep_spacing", "section": "II",
            "statement": "close to the dotted line of the phase diagram deep valleys are well separated from each "
                         "other, whereas when moving to larger values of eps they become closer",
            "measured": (f"deep valleys along the 200 sites: {seen}" if lines else "no deep valleys on the grid"),
            "holds": closer if usable else None,
            "tolerance": "their number never falls with eps along any nu line with two or more deep-valley points "
                         "(undecided with fewer)", "command": _grid_command(points)}


def _exponent_verdict(fit) -> bool | None:
    """True if the 95 % interval of the exponent lies above 0 (it grows), False below or at 0
    throughout, None if the interval holds 0 (the points cannot tell)."""
    if fit["lo"] > 0:
        return True
    return False if fit["hi"] <= 0 else None


def length_rows(found) -> list[dict]:
    """The L1 and L2 statements from the length-scale fits (presets.length_scales.fits), as
    scaling statements: the stripes' width grows with L1, the sectors' size with L2."""
    by = {f["fit"]: f for f in found}
    command = "python scenes/length_scales.py"
    rows = []
    for key, fit_name, words, what in (
            ("sec3.L1", "stripe width ~ L1^b", "the typical width of the delaminated stripes between sectors is "
             "order L1 (L1 ~ sqrt(eps) k_b/f_max)", "the stripes' width"),
            ("sec3.L2", "sector size ~ L2^b", "the typical size of these sectors is roughly determined by L2 "
             "(L2 ~ l0 sqrt(k_s/k_h))", "the sectors' size")):
        fit = by.get(fit_name)
        if fit is None:
            rows.append({"id": key, "section": "III", "statement": words, "measured": "not measured", "holds": False,
                         "tolerance": "", "command": command})
            continue
        rows.append({"id": key, "section": "III", "statement": words,
                     "measured": f"{what} ~ {fit['variable']}^{fit['exponent']:.2f} (95 % {fit['lo']:.2f} .. "
                                 f"{fit['hi']:.2f}; proportion would be 1), {fit['n']} parameter points",
                     "holds": _exponent_verdict(fit),
                     "tolerance": f"as a scaling: {what} grows with {fit['variable']} (the exponent's 95 % interval "
                                  "above 0; undecided if it holds 0)", "command": command})
    return rows
