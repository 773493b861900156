"""How a row of nodes folds into lanes, and the lane fields that hold the folded state.

Node (j, i) is lane l of cell (j, b) with ``i = l W + b`` (strided lanes) or ``i = b L + l``
(tiles: consecutive lanes), ``W = nx / L`` cells a row (the package's docstring says why).
"""
from ..backend import available_cores, ti
from ..law_fields import LawFields
from .bands import band_count

__all__ = ["LANE_WIDTHS", "lane_width", "MAX_TILES", "tiling", "SLOTS", "LaneFields"]

#: Rows of bond gradients a band keeps: its first and last rows and the rows beyond
#: them, and a ring of three for the rows in between.
SLOTS = 7

#: Lane counts tried for each precision, best first (measured by
#: ``python benchmarks/lanes.py --sizes 240 300 --lanes 4 6 8 10 12 16 --threads 2`` on a
#: 2-vCPU Intel Xeon with AVX-512, M node-steps/s: f32 at 240^2 L = 8 124, 16 126, 12 112,
#: 10 90, 4 79, 6 46; at 300^2 12 125, 10 108, 4 90, 6 56; f64 at 240^2 8 62, 12 61, 4 58,
#: 10 56, 6 48; at 300^2 4 68, 12 62, 10 54, 6 53).  A multiple of an earlier entry
#: would never be reached, and a wider L costs compile time (L = 4: 4-6 s, 8: 14-16 s,
#: 12: 18-27 s, 16: 38 s), so f64 takes 4 before 8 or 12.  The first that divides nx is
#: used; none: the per-node step.
LANE_WIDTHS = {"f32": (8, 12, 10, 4, 6), "f64": (4, 6, 10)}

#: The most tiles a row is cut into: a row's flags in the step are a mask of its tiles.
MAX_TILES = 30


def lane_width(nx: int, precision: str) -> int | None:
    """The lane count for a row of ``nx`` nodes in ``precision``, or None if none divides it."""
    for lanes in LANE_WIDTHS[precision]:
        if nx % lanes == 0:
            return lanes
    return None


def tiling(width: int, tiled: bool) -> tuple[int, int]:
    """(tiles, cells per tile) of a row of ``width`` cells: the whole row in the strided
    layout (its cells span the row), tiles of cells in the consecutive one, at most
    MAX_TILES (the last may be shorter)."""
    if not tiled:
        return 1, width
    cells = -(-width // MAX_TILES)
    return -(-width // cells), cells


class LaneFields:
    """The evolving state of an ny x nx film in lanes: cells (ny, W) of L lanes.  The step
    kernels take the whole object (``ti.template()``) and read its fields by name.

    u       (ny, W) 3 x L     displacement components (rows x, y, z) of the L nodes,
                              with ghost columns -1 and W (the rotated edge cells)
    grad    (bands, SLOTS, W, 6) 3 x L  dH_c/db_k of the L nodes of the rows a band
                              holds (see ``slot_of``), ghost columns as u
    status  (ny, W) L i32     DETACHED / ATTACHED / CLAMPED
    k_h, f_max (ny, W) L      per-node substrate spring and detachment threshold
    barrier ()  i32           arrivals at the step kernel's band barrier
    changed (2, ny) i32       whether row j moved (more than the rest tolerance) or had a
                              node detach in the last step: buffer 0 between launches,
                              the two taking turns within one (see ``steps``)
    moved   (2, bands) i32    how many of band t's rows ``changed`` flags in each buffer
                              (recounted at each launch: the bands' edges may move)
    touched (ny,) i32         whether row j was updated in this launch (or came in from
                              the per-node fields): the rows the launch's check reads
    bad     ()  i32           non-finite or runaway components the launches' checks found
    edges   (bands + 1,) i32  the first row of each band (and ny): set before each launch
    work    ()  i32           row updates made by the last launch (the active rows' count)
    """

    def __init__(self, ny: int, nx: int, lanes: int, real):
        if nx % lanes:
            raise ValueError(f"lanes={lanes} does not divide nx={nx}")
        self.ny, self.nx, self.lanes, self.width = ny, nx, lanes, nx // lanes
        fb = ti.FieldsBuilder()
        self.u = ti.Matrix.field(3, lanes, real)
        self.grad = ti.Matrix.field(3, lanes, real)
        self.status = ti.Vector.field(lanes, ti.i32)
        self.k_h = ti.Vector.field(lanes, real)
        self.f_max = ti.Vector.field(lanes, real)
        self.barrier = ti.field(ti.i32)
        self.changed = ti.field(ti.i32)
        self.edges = ti.field(ti.i32)
        self.work = ti.field(ti.i32)
        self.moved = ti.field(ti.i32)
        self.touched = ti.field(ti.i32)
        self.bad = ti.field(ti.i32)
        for field in (self.status, self.k_h, self.f_max):
            fb.dense(ti.ij, (ny, self.width)).place(field)
        # u and grad with a ghost column on each side (-1 and W): the block edges' rotated
        # neighbours, so that every cell takes its neighbours the same way
        fb.dense(ti.ij, (ny, self.width + 2)).place(self.u, offset=(0, -1))
        self.bands = band_count(ny, available_cores())  # the most bands a step can take
        fb.dense(ti.ijkl, (self.bands, SLOTS, self.width + 2, 6)).place(self.grad, offset=(0, 0, -1, 0))
        fb.place(self.barrier, self.work, self.bad)
        fb.dense(ti.ij, (2, ny)).place(self.changed)
        fb.dense(ti.i, ny).place(self.touched)
        fb.dense(ti.ij, (2, self.bands)).place(self.moved)
        fb.dense(ti.i, self.bands + 1).place(self.edges)
        self._tree = fb.finalize()
        self._real = real
        self._law = {}

    def law_fields(self, nodes):
        """The lane mirror of an interface law's per-node fields ``nodes`` (a
        taichi_film.model.law_fields.LawFields: the same names as vectors of L, sharing its
        constants), in a tree of its own made on first use, so that a run of the threshold law
        carries none."""
        if nodes.names not in self._law:
            self._law[nodes.names] = LawFields((self.ny, self.width), self._real, nodes.names, lanes=self.lanes,
                                               constants=nodes.constants)
        return self._law[nodes.names]

    def destroy(self) -> None:
        if self._tree is not None:
            self._tree.destroy()
            for fields in self._law.values():
                fields.destroy()
        self._tree = None
        self._law = {}
