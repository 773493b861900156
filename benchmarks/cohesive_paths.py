"""The cohesive law's work of separation on every path of tests/test_cohesive_paths.py,
as a table: W / (Gamma_I A) and the booked dissipation over Gamma_I A, per path and law.

    python benchmarks/cohesive_paths.py            # markdown table on stdout (~10 s)

The laws are the tests' (f_max = 0.05, k_h = 1, k_n = k_t = 20): mode-independent,
Benzeggagh-Kenane with Gamma_II = 3 Gamma_I, Hutchinson-Suo with lambda = 0.3
(Gamma_II = 4.85 Gamma_I).  W is the driver's work with the law's NumPy forces
(trapezoids) up to separation; a fixed-angle path's expected value is Gamma(psi) / Gamma_I.
"""
import math
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))
from test_cohesive_paths import A, ANGLES, LAWS, drive, fixed_angle, paths, stack  # noqa: E402


def main() -> None:
    names = list(LAWS)
    rows = {}
    for name in names:
        law = LAWS[name]
        unit = law.gamma * A
        labels = [f"fixed traction angle {a:g} deg" for a in ANGLES]
        family = [fixed_angle(law, math.radians(a)) for a in ANGLES]
        more = paths(law)
        labels += list(more)
        family += list(more.values())
        work, booked, d, *_ = drive(law, stack(family))
        expected = [float(law.toughness(math.sin(math.radians(a)) ** 2)) / law.gamma for a in ANGLES]
        expected += [None] * len(more)
        for label, w, b, e, ok in zip(labels, work / unit, booked / unit, expected, d == 1.0):
            rows.setdefault(label, {})[name] = (w, b, e, ok)
    head = " | ".join(f"{n}: W | booked" for n in names)
    print(f"| path | {head} |")
    print("|---|" + "---|---|" * len(names))
    for label, per in rows.items():
        cells = []
        for n in names:
            w, b, e, ok = per[n]
            tag = "" if ok else " (not separated)"
            cells.append(f"{w:.4f}{tag} | {b:.4f}" + ("" if e is None else f" (Gamma(psi)/Gamma_I = {e:.4f})"))
        print(f"| {label} | " + " | ".join(cells) + " |")
    print("\nGamma_II / Gamma_I: " + ", ".join(f"{n} {LAWS[n].gamma_shear / LAWS[n].gamma:.3f}" for n in names))


if __name__ == "__main__":
    main()
