r"""The overdamped step on lane-packed fields: L nodes of a row per SIMD vector (CPU).

Taichi's CPU backend does not vectorise across loop iterations, but it does turn the
arithmetic on a field element that *is* a vector of L independent numbers into SIMD
instructions (``../shared/TAICHI.md``; 5x on a sqrt/divide chain).  So this layout
folds each row of ``nx`` nodes into ``L`` lanes of ``W = nx / L`` cells:

    node (j, i), i = l W + b   is lane l of cell (j, b).

An x-neighbour of a cell is the same lane of the next cell, except across the block
edge: the right neighbour of cell W-1 is cell 0 *rotated by one lane* (lane l reads
lane l+1, and the last lane wraps to lane 0 of the row: the periodic wrap), the left
neighbour of cell 0 is cell W-1 rotated the other way.  The rotated cells are kept in
ghost columns W and -1 of the displacement and gradient fields, refilled after each
row is computed, so that every cell reads its neighbours the same way: one copy of each pass in
the compiled step (an edge copy beside an interior copy took 3x the compile time; a
branch at each neighbour instead ran at 0.4x the speed).  Rows are not folded, so the
row neighbours and the odd-row shift of the triangular lattice stay as in
:mod:`taichi_film.model.film`, one per cell (all lanes of a cell share the row).

The step is the per-node step of :mod:`taichi_film.model.stepping`, term for term and in
the same order of operations: the bond gradients ``G[c, k] = dH_c/db_k`` of every
node, then the gather ``F_c = sum_k G[c, k] - G[n_k(c), k+3]``, detachment
(synchronously, counted with an integer atomic), and the move (the substrate spring
semi-implicitly or explicitly, the hard wall, clamped nodes still).  It is a gather,
so it is bitwise the same for any thread count.  Per-lane choices (attached or not,
detaching now) are ``ti.select`` on lane masks.

Many steps run in one kernel launch: each thread takes a band of rows
(:func:`band_count`), and the bands meet at a spin barrier twice a step.  A launch per
pass left the second core of a 2-vCPU virtual machine idle (its thread woke too late
to take a task: 40 M node-steps/s on one thread and on two, at 300^2 in f32).  Within
a step a band first computes the gradients of the four rows that read another band's
displacements (its first and last rows and the rows beyond them), meets the others,
and then sweeps its rows in order: the gradients of row j + 1 into a ring of three
rows, the update of row j in place (row j's old displacements were last needed by row
j + 1's gradients).  So the gradients never leave the cache: ~40 bytes of memory
traffic per node-step instead of ~190 with a gradient field between two passes
(2048^2 f32, 2 threads: 153 M node-steps/s against 58).

**Tiles** (``lane_geometry(..., tiled=True)``, Simulation's layout "tiles", and "auto"
where the film at rest is skipped): the lanes are consecutive nodes instead,

    node (j, i), i = b L + l   is lane l of cell (j, b),

so that a cell is a patch of L neighbouring nodes and the step can skip the cells of a
row at rest and update those that move.  An x-neighbour is then the lanes shifted by
one, reaching into the cell either side (the ghost columns hold plain copies of cells
W-1 and 0: the periodic wrap); a diagonal neighbour's shift depends on the row's
parity, so both shifts are formed and one is selected.  A row's rest flags become a
mask of its tiles (:func:`tiling`: up to 30 tiles of whole cells), and a tile is
updated if a tile within two rows and one tile of it moved.  Where everything moves
the shifts cost ~10 % (300^2 f32, one thread: 83 against 87 M node-steps/s); the
strided lanes' cells span the row (cell b holds nodes b, b + W, ...), so tiles of
them would skip nothing a row does not (measured in docs/speed.md).

The per-node fields stay the simulation's state (energy, forces, FIRE, checkpoints
and every accessor read them): the stepping engine (:mod:`taichi_film.model.stepping`) packs them into the
lanes at the start of a call of ``step`` and unpacks them at its end, two passes over
memory per call, not per step.
"""

from .algebra import HUGE, lane_algebra
from .bands import BANDS, BandPolicy, band_count, band_edges
from .kernels import BAND_STRIDE, lane_bands, lane_geometry, lane_step, lane_transfer, run_type
from .layout import LANE_WIDTHS, MAX_TILES, SLOTS, LaneFields, lane_width, tiling

__all__ = ["LANE_WIDTHS", "MAX_TILES", "SLOTS", "HUGE", "BAND_STRIDE", "lane_width", "tiling", "band_count",
           "band_edges", "BandPolicy", "BANDS", "LaneFields", "lane_algebra", "lane_geometry",
           "lane_bands", "lane_step", "lane_transfer", "run_type"]
