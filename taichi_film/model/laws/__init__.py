"""Interface laws: how an attached node holds to the substrate and when it lets go.

A law is one frozen value (its constants) that the stepping engine asks for what it
compiles into the step, so that one serial step and one lane step serve every law:

``name``                      "threshold", "cohesive", ...
``node_fields``               the law's per-node fields beside the film's (names), and
``stepped``                   the indices of those a step changes (what the lanes unpack)
``variant``                   what the compiled kernels depend on (hashable; not the values)
``constants``                 the names of its constants, which its kernels read by name from
``constant_values(params)``   0-D fields of its state (``state.constants``), and their values
``node_update(real, implicit)``       ti.func ``attached(film, state, j, i, f, h) -> free``
``lane_update(real, L, implicit)``    ti.func ``update(lane, film, state, j, b, f, h, track) -> change``
``record()``                  what params.json says of it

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
