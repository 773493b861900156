"""The model: a film on a triangular lattice, its substrate, and how it moves.

``backend`` (Taichi start-up), ``params`` (Params), ``lattice`` (geometry, node
states), ``fields`` (the Taichi fields), ``film`` (the forces of eq. 1), ``laws`` (the
interface laws: the paper's threshold, the cohesive zone), ``substrate`` (the rigid
substrate and the seam for others), ``integrators`` (the per-node overdamped step, FIRE,
the stability limit), ``lanes`` (the lane-packed step), ``stepping`` (the engine: the
layout of a run and its step), ``state_io`` (a state as arrays, for checkpoints),
``simulation`` (:class:`Simulation`, the one object a user holds).

This layer imports nothing else of taichi_film.
"""
