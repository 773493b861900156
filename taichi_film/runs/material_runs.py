"""``taichi-film material NAME --run``: plate theory's verdict on a film beside what quick
runs of a scene make of it, under the paper's force threshold and under the cohesive law.

Plate theory (Hutchinson and Suo 1992, :meth:`Material.plate_estimates`) says from
Gamma/G0 alone whether a straight blister grows on a rigid substrate: its tunnel front
below G0, its sides (and then they stop) up to 4/3 G0, nothing above.  A quick run is the
scene's ``--quick`` (its lattice, its end time scaled to the film) with ``--material``; it
"grows" when its class (:func:`taichi_film.studies.regimes.classify_run`) is not
``no_growth``.  The runs are kept in ``OUT/<law>/``, ordinary run folders (a rerun of the
same command reuses a finished one and resumes an interrupted one).
"""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

__all__ = ["LAWS", "plate_grows", "quick_run_argv", "check_runs", "run_quick", "report"]

#: the adhesion laws a quick run may use
LAWS = ("threshold", "cohesive")


def plate_grows(material) -> bool:
    """Whether plate theory lets a straight blister of ``material`` grow on a rigid
    substrate (Gamma below the sides' most, 4/3 G0)."""
    return material.plate_estimates()["gamma_over_G0"] < 4.0 / 3.0


def quick_run_argv(name: str, scene: str, law: str, folder: Path, extra=()) -> list[str]:
    """The command of one quick run (``python -m taichi_film run SCENE --quick ...``)."""
    argv = [sys.executable, "-m", "taichi_film", "run", scene, "--quick", "--material", str(name),
            "--adhesion", law, "--out", str(folder), *extra]
    if (folder / "params.json").exists():
        argv.append("--resume")  # a finished run is then reused, an interrupted one goes on
    return argv


def check_runs(name: str, scene, laws, out: Path, extra=(), cohesive_extra=()) -> None:
    """Every quick run's flags checked as ``scene`` (a DelaminationScene) checks them, before
    any runs: a UsageError naming the law and the bad flag otherwise."""
    from .scene_flags import build_parser
    from .settings import UsageError, settings_from_args

    for folder in (out, *out.parents):
        if folder.exists() and not folder.is_dir():
            raise UsageError(f"--out={str(out)!r} is out of range: {str(folder)!r} is a file, not a folder")
    for law in laws:
        argv = quick_run_argv(name, scene.name, law, out / law, [*extra, *(cohesive_extra if law == "cohesive"
                                                                             else ())])[5:]
        try:
            settings_from_args(scene, build_parser(scene).parse_args(argv), argv)
        except UsageError as exc:
            raise UsageError(f"--run {law}: {exc}") from None


def run_quick(name: str, scene: str, law: str, folder: Path, extra=()) -> dict:
    """Run (or reuse) one quick run; its class and fraction, or why it did not run."""
    from ..studies.regimes import classify_run

    argv = quick_run_argv(name, scene, law, folder, extra)
    print(f"taichi-film material: {law}: {' '.join(argv[1:])}", file=sys.stderr)
    done = subprocess.run(argv, stdout=subprocess.DEVNULL, check=False)
    if done.returncode != 0:
        return {"law": law, "ran": False, "why": f"the run exited {done.returncode} (its message is above)"}
    klass, measures = classify_run(folder)
    record = json.loads((folder / "params.json").read_text())
    return {"law": law, "ran": True, "class": klass, "fraction": float(measures["fraction"]),
            "grows": klass != "no_growth", "size": int(record["size"]), "end_tau": float(record["end_tau"]),
            "f_max": float(record["params"]["f_max"]), "adhesion": record.get("adhesion"),
            "energy_per_area": (record.get("units") or {}).get("energy_per_area_J_m2")}


def _law_words(result: dict) -> str:
    if result["law"] == "threshold":
        return f"threshold (the calibration's f_max = {result['f_max']:.4g})"
    law = result["adhesion"] or {}
    gamma = law.get("gamma")
    unit = result.get("energy_per_area")
    in_si = f" = {gamma * unit:.4g} J/m^2" if gamma is not None and unit else ""
    return (f"cohesive (Gamma_I = {gamma:.4g}{in_si}, as measured; rule {law.get('rule', 'bk')}, "
            f"peak force {result['f_max']:.4g}, shear ratio {law.get('shear_ratio', 1.0):g})")


def report(material, results: list[dict], scene: str) -> str:
    """The lines ``taichi-film material --run`` prints: the verdict, then each run and
    whether it agrees with the verdict."""
    grows = plate_grows(material)
    lines = [f"  plate theory: a straight blister {'grows' if grows else 'does not grow'} on a rigid substrate "
             f"(Gamma/G0 = {material.plate_estimates()['gamma_over_G0']:.3g})"]
    for r in results:
        if not r["ran"]:
            lines.append(f"  quick run, {r['law']}: not run: {r['why']}")
            continue
        agrees = "agrees with" if r["grows"] == grows else "differs from"
        lines.append(f"  quick run ({scene} --quick, {r['size']} x {r['size']} to tau = {r['end_tau']:.4g}), "
                     f"{_law_words(r)}: class {r['class']}, fraction {r['fraction']:.3f}: "
                     f"{'grows' if r['grows'] else 'does not grow'}, {agrees} plate theory")
    return "\n".join(lines)
