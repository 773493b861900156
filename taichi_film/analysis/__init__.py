"""Analysis of a state: arrays in, numbers out (no Taichi).

``metrics`` (delaminated fraction, clusters, islands, skeleton, cord shape) and
``morphology`` (the regime classifier of Sec. III).  Imports only
:mod:`taichi_film.model.lattice` (the neighbour table) and :mod:`taichi_film.render.colour`
(the raster the skeleton is drawn on).

The metrics are re-exported here: ``from taichi_film.analysis import state_metrics``.
"""
from .metrics import (CordStats, IslandStats, SkeletonStats, StateMetrics, cord_stats, island_areas,  # noqa: F401
                      island_stats, label_regions, region_sizes, skeleton_stats, state_metrics)
