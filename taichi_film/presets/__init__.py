"""The scenes of the paper, by name: what ``taichi-film list`` shows and ``run`` runs.

Each :class:`Preset` names a scene, its figure, one line of what it shows, and
where it is defined; the scene object and the code behind it are imported only when
it runs, so listing the scenes starts no Taichi.  ``scenes/<name>.py`` in the
repository are three-line scripts that call :func:`run` with their name.

    >>> from taichi_film.presets import PRESETS, run
    >>> run("telephone_cord", ["--quick"])        # as `taichi-film run telephone_cord --quick`
"""
from __future__ import annotations

import importlib
from dataclasses import dataclass

__all__ = ["Preset", "PRESETS", "get", "run", "scene"]


@dataclass(frozen=True)
class Preset:
    """A scene of the paper: ``kind`` is "delamination" (a run with a movie), "stripe"
    (a relaxed stripe, five panels) or "study" (a sweep of many points)."""

    name: str
    figure: str
    summary: str
    kind: str
    module: str       # under taichi_film.presets
    attribute: str    # the scene object (delamination, stripe) or the main function (study)

    def load(self):
        return getattr(importlib.import_module(f"{__name__}.{self.module}"), self.attribute)

    def run(self, argv=None, prog: str | None = None):
        """Run it with command-line flags ``argv`` (default: sys.argv[1:]); returns what its main returns."""
        target = self.load()
        if self.kind == "delamination":
            from ..runs.scene import main
        elif self.kind == "stripe":
            from ..runs.stripe_scene import main
        else:
            return target(argv, prog=prog)
        return main(target, argv, prog=prog)

    def parser(self, prog: str | None = None):
        """The scene's argparse parser, as ``run`` builds it (nothing is run or imported
        beyond the scene's definition)."""
        prog = prog or f"taichi-film run {self.name}"
        if self.kind == "delamination":
            from ..runs.scene_flags import build_parser
        elif self.kind == "stripe":
            from ..runs.stripe_scene import build_parser
        else:
            return importlib.import_module(f"{__name__}.{self.module}").build_parser(prog)
        return build_parser(self.load(), prog)


def _delamination(name, figure, summary):
    return Preset(name, figure, summary, "delamination", "delamination", name.upper())


def _stripe(name, figure, summary):
    return Preset(name, figure, summary, "stripe", "stripe", name.upper())


#: every scene, in the paper's order (tests check that figure and summary match the scene objects)
PRESETS = {p.name: p for p in (
    Preset("phase_diagram", "Fig. 2", "the nu - eps/eps1 phase diagram of the buckled stripe", "study",
           "phase_diagram", "main"),
    _stripe("stripe_nu_third", "Fig. 3", "the buckled stripe at nu = 1/3: Euler column to varicose with deep valleys"),
    _stripe("stripe_nu_0075", "Fig. 4", "the buckled stripe at nu = 0.075: Euler column, undulating, varicose"),
    _stripe("stripe_nu_0", "Fig. 5", "the buckled stripe at nu = 0: Euler column, then undulating"),
    _delamination("brain_like", "Fig. 6", "brain-like: the film delaminates almost completely"),
    _delamination("halted_blister", "Fig. 7", "a small blister grows near the seed, then delamination halts"),
    _delamination("polygonal", "Fig. 8",
                  "branching undulated blisters spread everywhere, leaving attached polygons"),
    _delamination("branching", "Fig. 9", "undulated blisters spread with fewer branches"),
    _delamination("telephone_cord", "Fig. 10", "a single undulating telephone cord grows from the seed"),
    _delamination("guided_cords", "beyond", "telephone cords follow weak-adhesion lines of a patterned substrate"),
    _delamination("cohesive_cord", "beyond",
                  "a telephone cord on a stiff substrate from a mode-dependent adhesion energy (Faou et al. 2012)"),
    _delamination("deposition", "beyond",
                  "the strain ramps up on a disordered interface: blisters nucleate at weak spots and spread"),
    _delamination("random_defects", "beyond", "a network grown from many random defects at once; its cells' sizes"),
    _delamination("wrinkles", "beyond",
                  "a labyrinth of wrinkles on a soft half-space (equibiaxial, three times the wrinkling strain)"),
    _delamination("wrinkle_to_blister", "beyond",
                  "the strain ramps up on a soft half-space: wrinkles first, then a blister grows from a weak spot"),
    Preset("delamination_map", "Sec. III", "the regime map: which pattern grows, over eps and k_h", "study",
           "delamination_map", "main"),
    Preset("detachment_window", "Sec. III", "the window of f_max in which all six of the paper's statements hold",
           "study", "detachment_window", "main"),
    Preset("reproduce", "Secs. II-III", "the paper's statements measured, each with a verdict, in one report",
           "study", "reproduce", "main"),
    Preset("length_scales", "Sec. III", "the stripes' width against L1 and the sectors' size against L2, with error "
           "bars", "study", "length_scales", "main"),
)}


def get(name: str) -> Preset:
    """The preset called ``name``; ValueError naming the known ones otherwise."""
    try:
        return PRESETS[name]
    except KeyError:
        raise ValueError(f"no scene called {name!r}; the scenes are: {', '.join(PRESETS)}") from None


def scene(name: str):
    """The scene object of a delamination or stripe preset (what ``scenes/<name>.py`` calls SCENE)."""
    return get(name).load()


def run(name: str, argv=None, prog: str | None = None):
    """Run the preset ``name`` with command-line flags ``argv`` (default: sys.argv[1:])."""
    return get(name).run(argv, prog=prog)
