"""Interface laws: how an attached node holds to the substrate and when it lets go.

A law is one frozen value (its constants) that the stepping engine asks for what it
compiles into the step, so that one serial step and one lane step serve every law:

``node_fields``               the law's per-node fields beside the film's (names), and
``stepped``                   the indices of those a step changes (what the lanes unpack)
``constants``                 the names of its constants, which its kernels read by name from
                              0-D fields of its state (``state.constants``; the cohesive law's
                              ``constant_values(params)`` gives their values)
``node_update(real, implicit, normal)``     ti.func ``attached(film, state, j, i, f, h) -> free``
``lane_update(real, L, implicit, normal)``  ti.func ``update(lane, film, state, j, b, f, h, track) -> change``

(``normal``: the substrate's compile-time key, taichi_film.model.substrate: None for the
paper's rigid substrate.)

The two update factories are cached on what the compiled code depends on (the float type,
the lanes, the implicit spring, the substrate's key, the cohesive law's rule), never on a law's values, so two
laws that differ only in Gamma share one compiled step.

:mod:`.threshold` is the paper's force threshold, :mod:`.cohesive` the cohesive zone with
its damage; a third law is a third module with the same members.
"""
from .cohesive import CohesiveLaw
from .threshold import THRESHOLD, ThresholdLaw

__all__ = ["THRESHOLD", "ThresholdLaw", "CohesiveLaw", "law_of"]


def law_of(cohesive) -> "ThresholdLaw | CohesiveLaw":
    """The law of Simulation's ``cohesive`` argument: None is the paper's threshold."""
    if cohesive is None:
        return THRESHOLD
    if not isinstance(cohesive, CohesiveLaw):
        raise TypeError(f"cohesive must be a taichi_film.model.laws.CohesiveLaw, not {type(cohesive).__name__}")
    return cohesive
