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
:mod:`taichi_film.film`, one per cell (all lanes of a cell share the row).

The step is the per-node step of :mod:`taichi_film.integrators`, term for term and in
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

**Tiles** (``lane_kernels(..., tiled=True)``, Simulation's layout "tiles", and "auto"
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
and every accessor read them): :class:`~taichi_film.Simulation` packs them into the
lanes at the start of a call of ``step`` and unpacks them at its end, two passes over
memory per call, not per step.
"""

import functools
from types import SimpleNamespace

from .backend import available_cores, ti
from .film import BEND, POISSON, STRETCH
from .integrators import toughness
from .lattice import ATTACHED, CLAMPED, DETACHED, DI_EVEN, DI_ODD, DJ

__all__ = ["LANE_WIDTHS", "lane_width", "tiling", "band_count", "BandPolicy", "BANDS", "LaneFields", "lane_kernels"]

#: Loop indices per band in the step kernel (see ``steps``): at least Taichi's 512.
BAND_STRIDE = 512

#: What a node that detached reports as its displacement change: more than any tolerance.
HUGE = 1e30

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


def lane_width(nx: int, precision: str) -> int | None:
    """The lane count for a row of ``nx`` nodes in ``precision``, or None if none divides it."""
    for lanes in LANE_WIDTHS[precision]:
        if nx % lanes == 0:
            return lanes
    return None


#: The most tiles a row is cut into: a row's flags in the step are a mask of its tiles.
MAX_TILES = 30


def tiling(width: int, tiled: bool) -> tuple[int, int]:
    """(tiles, cells per tile) of a row of ``width`` cells: the whole row in the strided
    layout (its cells span the row), tiles of cells in the consecutive one, at most
    MAX_TILES (the last may be shorter)."""
    if not tiled:
        return 1, width
    cells = -(-width // MAX_TILES)
    return -(-width // cells), cells


def band_count(ny: int, threads: int) -> int:
    """Bands of rows the step splits the lattice into: one per thread, at most one per
    core of this machine (a band waits for the others at every pass, so two bands on one
    core would take turns a time slice at a time), and at least 4 rows each."""
    return max(1, min(threads, available_cores(), ny // 4))


class BandPolicy:
    """How many bands the next launch of the step takes: :func:`band_count`, or one for
    the next ``backoff`` launches after a launch whose bands did not each get a core.

    A band that waits at the barrier spins, so when other work shares the cores (a
    second run, a test suite) the bands take turns a time slice at a time: two runs of
    two threads each on two cores ran at 16 M node-steps/s each, against 69 each on one
    thread (300^2 f32).  Such a launch shows as process CPU time well under ``bands``
    times its wall time.  The results do not depend on the band count (bitwise)."""

    def __init__(self, backoff: int = 20, share: float = 0.75, shortest: float = 0.02):
        self.backoff, self.share, self.shortest = backoff, share, shortest
        self.waiting = 0

    def bands(self, ny: int, threads: int) -> int:
        if self.waiting > 0:
            self.waiting -= 1
            return 1
        return band_count(ny, threads)

    def record(self, bands: int, wall: float, cpu: float) -> None:
        """After a launch of ``bands`` bands that took ``wall`` seconds and ``cpu`` seconds
        of this process's CPU time (launches shorter than ``shortest`` say nothing)."""
        if bands > 1 and wall >= self.shortest and cpu < self.share * bands * wall:
            self.waiting = self.backoff


#: The policy of every simulation of this process (contention is the machine's).
BANDS = BandPolicy()


class LaneFields:
    """The evolving state of an ny x nx film in lanes: cells (ny, W) of L lanes.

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

        self._cohesion = None

    def cohesion(self) -> SimpleNamespace:
        """The cohesive law's lane fields (damage, k_h0, dissipated, scale: vectors of L), in
        a tree of their own made on first use, so that a threshold run carries none."""
        if self._cohesion is None:
            fb = ti.FieldsBuilder()
            c = SimpleNamespace(**{name: ti.Vector.field(self.lanes, self._real)
                                   for name in ("damage", "k_h0", "dissipated", "scale")})
            for field in vars(c).values():
                fb.dense(ti.ij, (self.ny, self.width)).place(field)
            c.tree = fb.finalize()
            self._cohesion = c
        return self._cohesion

    def destroy(self) -> None:
        if self._tree is not None:
            self._tree.destroy()
            if self._cohesion is not None:
                self._cohesion.tree.destroy()
        self._tree = None
        self._cohesion = None


@functools.cache
def lane_kernels(real, lanes: int, tiled: bool = False) -> SimpleNamespace:
    """Pack, unpack and step kernels for ``lanes`` lanes of the Taichi float type ``real``:
    lane l of cell (j, b) is node (j, l W + b) (strided), or with ``tiled`` node
    (j, b L + l) (consecutive: a cell is L neighbouring nodes, so that a tile of cells is a
    patch of the film the step can skip)."""
    L = lanes
    vl = ti.types.vector(L, real)
    ml = ti.types.matrix(3, L, real)

    @ti.func
    def wrap(a, n):
        return ti.select(a < 0, a + n, ti.select(a >= n, a - n, a))

    @ti.func
    def rotated(M, shift: ti.template()):
        """Lane l of the result is lane (l + shift) mod L of M."""
        R = ml(0)
        for d in ti.static(range(3)):
            for l in ti.static(range(L)):
                R[d, l] = M[d, (l + shift) % L]
        return R

    @ti.func
    def shifted(left, centre, right, di: ti.template()):
        """Consecutive lanes: lane l of the result is node l + di of the cell ``centre``,
        reaching into the lanes of ``left`` (its last) and ``right`` (its first)."""
        R = ml(0)
        for d in ti.static(range(3)):
            for l in ti.static(range(L)):
                if ti.static(l + di < 0):
                    R[d, l] = left[d, L - 1]
                elif ti.static(l + di >= L):
                    R[d, l] = right[d, 0]
                else:
                    R[d, l] = centre[d, l + di]
        return R

    @ti.func
    def by_parity(j, k: ti.template(), left, centre, right):
        """Consecutive lanes: the lanes of neighbour k of row j's cell ``centre``, from the
        cells of the neighbour's row at columns b - 1, b, b + 1 (the x offset of a diagonal
        neighbour depends on the row's parity)."""
        R = shifted(left, centre, right, DI_EVEN[k])
        if ti.static(DI_ODD[k] != DI_EVEN[k]):
            odd = shifted(left, centre, right, DI_ODD[k])
            for d in ti.static(range(3)):
                for l in ti.static(range(L)):
                    R[d, l] = ti.select(j & 1, odd[d, l], R[d, l])
        return R

    @ti.func
    def neighbour(u: ti.template(), j, b, k: ti.template(), ny):
        """Displacements of neighbour k of the lanes of cell (j, b): the cell at the
        neighbour's column, a ghost column (-1 or W) at the block edges (strided lanes), or
        the lanes shifted across the cells either side (consecutive lanes)."""
        R = ml(0)
        if ti.static(tiled):
            jj = row_of(j, k, ny)
            R = by_parity(j, k, u[jj, b - 1], u[jj, b], u[jj, b + 1])
        else:
            R = u[row_of(j, k, ny), b + column_shift(j, k)]
        return R

    @ti.func
    def fill_ghosts(u: ti.template(), j, width):
        """Ghost columns of row j.  Strided lanes: column W is cell 0 rotated by one lane
        (lane l is node (l + 1) W, the last lane wraps to node 0: the periodic wrap), column
        -1 is cell W-1 rotated the other way.  Consecutive lanes: copies of cells W-1 and 0."""
        if ti.static(tiled):
            u[j, width] = u[j, 0]
            u[j, -1] = u[j, width - 1]
        else:
            u[j, width] = rotated(u[j, 0], 1)
            u[j, -1] = rotated(u[j, width - 1], L - 1)

    @ti.func
    def fill_gradient_ghosts(grad: ti.template(), t, slot, width):
        """The ghost columns of band t's gradient slot, as :func:`fill_ghosts`."""
        for k in ti.static(range(6)):
            if ti.static(tiled):
                grad[t, slot, width, k] = grad[t, slot, 0, k]
                grad[t, slot, -1, k] = grad[t, slot, width - 1, k]
            else:
                grad[t, slot, width, k] = rotated(grad[t, slot, 0, k], 1)
                grad[t, slot, -1, k] = rotated(grad[t, slot, width - 1, k], L - 1)

    @ti.func
    def slot_of(r, j0, j1):
        """The gradient slot of (unwrapped) row r in the band of rows j0 .. j1-1: 0-3 for
        rows j0-1, j0, j1-1, j1 (computed before the barrier), a ring 4-6 for the rest."""
        s = 4 + (r - j0 - 1) % 3
        if r == j0 - 1:
            s = 0
        elif r == j0:
            s = 1
        elif r == j1 - 1:
            s = 2
        elif r == j1:
            s = 3
        return s

    @ti.func
    def gradient_row(u: ti.template(), ref: ti.template(), grad: ti.template(), r, width, k_s, k_b, k_nu, l0,
                     terms: ti.template(), t, slot, tiles, tile_cells, mask, whole: ti.template()):
        """The bond gradients of row r's tiles in ``mask`` (bit T: cells T C .. T C + C - 1),
        or with ``whole`` of every cell (the full lattice: one plain loop, which the tiles'
        loops slowed by 8 %)."""
        j = wrap(r, u.shape[0])
        if ti.static(whole):
            for b in range(width):
                store_bond_gradients(u, ref, grad, j, b, k_s, k_b, k_nu, l0, terms, t, slot)
        else:
            for T in range(tiles):
                if (mask >> T) & 1:
                    for b in range(T * tile_cells, ti.min((T + 1) * tile_cells, width)):
                        store_bond_gradients(u, ref, grad, j, b, k_s, k_b, k_nu, l0, terms, t, slot)
        fill_gradient_ghosts(grad, t, slot, width)

    @ti.func
    def spread(m, tiles, reach: ti.template()):
        """The tiles of mask m and those within ``reach`` of them (cyclic: the periodic
        wrap joins the last tile to the first)."""
        full = (1 << tiles) - 1
        r = m
        if m != 0:
            if tiles <= 2 * reach + 1:
                r = full
            else:
                for d in ti.static(range(1, reach + 1)):
                    r |= ((m << d) | (m >> (tiles - d))) & full
                    r |= ((m >> d) | (m << (tiles - d))) & full
        return r

    @ti.func
    def row_of(j, k: ti.template(), ny):
        jj = j
        if ti.static(DJ[k] != 0):
            jj = wrap(j + DJ[k], ny)
        return jj

    @ti.func
    def column_shift(j, k: ti.template()):
        """Column offset of neighbour k in cells (the lanes' own offset: rows are not folded)."""
        di = DI_EVEN[k]
        if ti.static(DI_ODD[k] != DI_EVEN[k]):
            di += j & 1
        return di

    @ti.func
    def comp(M, d: ti.template()):
        """Row d of M (component d of its L lanes).  Whole-matrix expressions here and in
        :func:`times`, not one per lane: the step kernel's Python frontend (every run, cache
        or not) builds a statement per lane of a per-lane loop."""
        return M[d, :]

    @ti.func
    def dot(P, Q):
        return comp(P, 0) * comp(Q, 0) + comp(P, 1) * comp(Q, 1) + comp(P, 2) * comp(Q, 2)

    @ti.func
    def times(c, P):
        """Lane-wise c * P (c: L lanes, P: 3 x L)."""
        return ti.Matrix.rows([c, c, c]) * P

    @ti.func
    def store_bond_gradients(u: ti.template(), ref: ti.template(), grad: ti.template(), j, b,
                             k_s, k_b, k_nu, l0, terms: ti.template(), t, slot):
        """grad[t, slot, b, k] = dH_c/db_k for the L nodes c of cell (j, b) (film.node_gradient)."""
        ny = u.shape[0]
        uc = u[j, b]
        half = ti.cast(0.5, real)
        one = ti.cast(1, real)
        a = [ml(0) for _ in ti.static(range(6))]
        length = [vl(0) for _ in ti.static(range(6))]
        inv = [vl(0) for _ in ti.static(range(6))]
        for k in ti.static(range(6)):
            bk = neighbour(u, j, b, k, ny) - uc
            for d in ti.static(range(3)):
                for l in ti.static(range(L)):
                    bk[d, l] = ref[k][d] + bk[d, l]
            length[k] = ti.sqrt(dot(bk, bk))
            inv[k] = one / length[k]
            a[k] = times(inv[k], bk)
        g = [ml(0) for _ in ti.static(range(6))]
        if ti.static(terms & STRETCH):
            for k in ti.static(range(6)):
                g[k] += times(half * k_s * (length[k] - l0), a[k])
        if ti.static(terms & BEND):
            for k in ti.static(range(3)):
                c = dot(a[k], a[k + 3])
                g[k] += times(k_b * inv[k], a[k + 3] - times(c, a[k]))
                g[k + 3] += times(k_b * inv[k + 3], a[k] - times(c, a[k + 3]))
        if ti.static(terms & POISSON):
            c = [dot(a[k], a[(k + 1) % 6]) for k in ti.static(range(6))]
            for k in ti.static(range(6)):
                kp, km = ti.static((k + 1) % 6, (k + 5) % 6)
                g[k] += times(k_nu * inv[k], times(c[k] - half, a[kp] - times(c[k], a[k]))
                              + times(c[km] - half, a[km] - times(c[km], a[k])))
        for k in ti.static(range(6)):
            grad[t, slot, b, k] = g[k]

    @ti.func
    def gather(grad: ti.template(), j, b, t, below, here, above):
        """The film's force on the L nodes of cell (j, b): F_c = sum_k G[c, k] - G[n_k(c), k+3],
        from the gradient rows ``below``, ``here``, ``above`` (slots of band t)."""
        f = ml(0)
        for k in ti.static(range(6)):
            slot = here
            if ti.static(DJ[k] == 1):
                slot = above
            elif ti.static(DJ[k] == -1):
                slot = below
            if ti.static(tiled):
                k3 = ti.static((k + 3) % 6)
                f += grad[t, here, b, k] - by_parity(j, k, grad[t, slot, b - 1, k3], grad[t, slot, b, k3],
                                                     grad[t, slot, b + 1, k3])
            else:
                f += grad[t, here, b, k] - grad[t, slot, b + column_shift(j, k), (k + 3) % 6]
        return f

    @ti.func
    def update_cell(u: ti.template(), grad: ti.template(), status: ti.template(), k_h: ti.template(),
                    f_max: ti.template(), detached: ti.template(), j, b, h, implicit: ti.template(),
                    t, below, here, above, track: ti.template()):
        """Second pass for the L nodes of cell (j, b): integrators.update_node lane by lane.
        The bond gradients of rows j - 1, j, j + 1 are slots ``below``, ``here``, ``above``
        of band t.  Returns, lane by lane, the largest change of a displacement component
        (a huge value where the node detached): the caller takes the row's maximum, a
        vector max per cell, and tests it once per row (a test and a reduction across the
        lanes in every cell cost the step 25 % at 1024^2).  Without ``track``, zeros."""
        f = gather(grad, j, b, t, below, here, above)
        s = status[j, b]
        kh = k_h[j, b]
        uc = u[j, b]
        zero, one = ti.cast(0, real), ti.cast(1, real)
        fz = comp(f, 2)
        now = ti.select(s == ATTACHED, ti.select(fz > f_max[j, b], 1, 0), 0)
        newly = now.sum()
        if newly > 0:
            s = ti.select(now == 1, DETACHED, s)
            kh = ti.select(now == 1, zero, kh)
            status[j, b] = s
            k_h[j, b] = kh
            ti.atomic_add(detached[None], newly)
        attached = s == ATTACHED
        clamped = s == CLAMPED
        un = ml(0)
        change = vl(0)
        for d in ti.static(range(2)):
            x, fx = comp(uc, d), comp(f, d)
            xa = vl(0)
            if ti.static(implicit):
                xa = (x + h * fx) / (one + h * kh)
            else:
                xa = x + h * (fx - kh * x)
            xn = ti.select(clamped, x, ti.select(attached, xa, x + h * fx))
            if ti.static(track):
                change = ti.max(change, ti.abs(xn - x))
            for l in ti.static(range(L)):
                un[d, l] = xn[l]
        z = comp(uc, 2)
        zn = ti.select(clamped, z, ti.select(attached, zero, ti.max(z + h * fz, zero)))
        for l in ti.static(range(L)):
            un[2, l] = zn[l]
        u[j, b] = un
        if ti.static(track):
            change = ti.select(now == 1, ti.cast(HUGE, real), ti.max(change, ti.abs(zn - z)))
        return change

    @ti.func
    def update_cell_cohesive(u: ti.template(), grad: ti.template(), status: ti.template(), k_h: ti.template(),
                             f_max: ti.template(), detached: ti.template(), damage: ti.template(),
                             k_h0: ti.template(), dissipated: ti.template(), scale: ti.template(),
                             law: ti.template(), j, b, h, t, below, here, above, track: ti.template(),
                             rule: ti.template()):
        """:func:`update_cell` under the cohesive law: integrators.update_cohesive_node lane
        by lane, in its order of operations (the secant springs implicitly, then the damage
        from the new state, never decreasing; detached at d = 1)."""
        f = gather(grad, j, b, t, below, here, above)
        s = status[j, b]
        uc = u[j, b]
        zero, one, half, two = ti.cast(0, real), ti.cast(1, real), ti.cast(0.5, real), ti.cast(2, real)
        attached = s == ATTACHED
        clamped = s == CLAMPED
        d = damage[j, b]
        kh = k_h0[j, b]
        kn = law[0]
        w = one - d
        x, y, z = comp(uc, 0), comp(uc, 1), comp(uc, 2)
        fx, fy, fz = comp(f, 0), comp(f, 1), comp(f, 2)
        xn = ti.select(clamped, x, ti.select(attached, (x + h * fx) / (one + h * w * kh), x + h * fx))
        yn = ti.select(clamped, y, ti.select(attached, (y + h * fy) / (one + h * w * kh), y + h * fy))
        zn = ti.select(clamped, z, ti.select(attached, ti.max((z + h * fz) / (one + h * w * kn), zero),
                                             ti.max(z + h * fz, zero)))
        s2 = xn * xn + yn * yn
        phi_s = half * kh * s2
        phi = phi_s + half * kn * zn * zn
        # the quadratic traction criterion q = phi / phi_0 (integrators.update_cohesive_node): a
        # cell none of whose lanes is past its onset changes no damage, and skips the rest
        fm = f_max[j, b]
        q = (kn * kn * zn * zn + kh * kh * s2 * law[7]) / (fm * fm)
        grows = attached & (q > one)
        gone = clamped & attached  # no lane: only a lane whose damage grows to 1 below is gone
        if ti.select(grows, 1, 0).sum() > 0:
            phi_l = ti.select(grows, phi, one)
            q_l = ti.select(grows, q, two)
            B = phi_s / phi_l
            e = ti.sqrt(phi_l)
            e0 = ti.sqrt(phi_l / q_l)
            ef = scale[j, b] * toughness(B, law, rule) * law[6] / e0
            dn = ti.min(ef * (e - e0) / (e * (ef - e0)), one)
            up = grows & (dn > d)
            dissipated[j, b] += ti.select(up, phi * (dn - d), zero)
            d = ti.select(up, dn, d)
            gone = attached & (d >= one)
            newly = ti.select(gone, 1, 0).sum()
            if newly > 0:
                status[j, b] = ti.select(gone, DETACHED, s)
                ti.atomic_add(detached[None], newly)
            k_h[j, b] = ti.select(gone, zero, ti.select(attached, (one - d) * kh, k_h[j, b]))
            damage[j, b] = ti.select(gone, one, d)
        un = ml(0)
        for l in ti.static(range(L)):
            un[0, l] = xn[l]
            un[1, l] = yn[l]
            un[2, l] = zn[l]
        u[j, b] = un
        change = vl(0)
        if ti.static(track):
            change = ti.max(ti.max(ti.abs(xn - x), ti.abs(yn - y)), ti.abs(zn - z))
            change = ti.select(gone, ti.cast(HUGE, real), change)
        return change

    int_type, exponent = (ti.u32, 0x7F800000) if ti.static(real == ti.f32) else (ti.u64, 0x7FF0000000000000)

    @ti.func
    def unsound_row(u: ti.template(), j, width, limit):
        """How many displacement components of row j are non-finite (all exponent bits set:
        a bit test, which fast math cannot assume away) or larger than ``limit`` in magnitude."""
        bad = 0
        mask = int_type(exponent)
        for b in range(width):
            M = u[j, b]
            for d in ti.static(range(3)):
                for l in ti.static(range(L)):
                    x = M[d, l]
                    if (ti.bit_cast(x, int_type) & mask) == mask or ti.abs(x) > limit:
                        bad += 1
        return bad

    @ti.func
    def count_changed(changed: ti.template(), p, j0, j1):
        c = 0
        for j in range(j0, j1):
            c += ti.select(changed[p, j] != 0, 1, 0)
        return c

    @ti.func
    def band_barrier(barrier: ti.template(), target, zero):
        """Wait until every band has arrived ``target`` times in all (a spin barrier).

        The read is an atomic add of ``zero``, a kernel argument, so that neither Taichi
        nor LLVM can turn it into a load hoisted out of the loop; Taichi's atomics are
        sequentially consistent, so what a band wrote before it arrived is what the
        others read after the barrier."""
        ti.atomic_add(barrier[None], 1)
        while ti.atomic_add(barrier[None], zero) < target:
            pass

    @ti.func
    def any_changed(changed: ti.template(), p, r, reach: ti.template(), ny):
        """The tiles that changed in the last step (buffer p) in the rows within ``reach``
        of row r (a mask; 0: none)."""
        c = 0
        for d in ti.static(range(-reach, reach + 1)):
            c |= changed[p, wrap(r + d, ny)]
        return c

    @ti.func
    def update_cells(u: ti.template(), grad: ti.template(), status: ti.template(), k_h: ti.template(),
                     f_max: ti.template(), detached: ti.template(), damage: ti.template(), k_h0: ti.template(),
                     dissipated: ti.template(), scale: ti.template(), law: ti.template(), cohesive: ti.template(),
                     rule: ti.template(), implicit: ti.template(), track: ti.template(), h, t, j, b0, b1, below,
                     here, above):
        """Update cells b0 .. b1-1 of row j; the largest change of each lane (zeros without
        ``track``)."""
        biggest = vl(0)
        for b in range(b0, b1):
            change = vl(0)
            if ti.static(cohesive):
                change = update_cell_cohesive(u, grad, status, k_h, f_max, detached, damage, k_h0, dissipated,
                                              scale, law, j, b, h, t, below, here, above, track, rule)
            else:
                change = update_cell(u, grad, status, k_h, f_max, detached, j, b, h, implicit, t, below, here,
                                     above, track)
            if ti.static(track):
                biggest = ti.max(biggest, change)
        return biggest

    @ti.func
    def sweep(u: ti.template(), ref: ti.template(), grad: ti.template(), status: ti.template(),
              k_h: ti.template(), f_max: ti.template(), detached: ti.template(), barrier: ti.template(),
              changed: ti.template(), moved: ti.template(), touched: ti.template(), k_s, k_b, k_nu, l0, h, delta,
              bands, zero, terms: ti.template(), implicit: ti.template(), track: ti.template(),
              damage: ti.template(), k_h0: ti.template(), dissipated: ti.template(), scale: ti.template(),
              law: ti.template(), cohesive: ti.template(), rule: ti.template(), t, j0, j1, p, arrived, tiles,
              tile_cells):
        """One step of band t (rows j0 .. j1-1; ``changed[p]`` the step before), meeting the
        other bands once (the barrier after the four rows they share, at ``arrived + bands``);
        returns the cells updated.

        Items 0-3: the gradients of the rows that need another band's displacements (j0-1,
        j0, j1-1, j1), then the barrier: before any band moves a node.  Items 4...: a sweep,
        the gradients of row j + 1 (into the ring) and the update of row j.  One loop, so
        that the bond pass is compiled once."""
        ny, width = status.shape[0], status.shape[1]
        full = (1 << tiles) - 1
        updates = 0
        moving = 0
        for item in range(4 + j1 - j0):
            j = j0 + item - 4
            r = j + 1
            if item < 2:
                r = j0 - 1 + item
            elif item < 4:
                r = j1 - 3 + item
            if item < 4 or r < j1 - 1:
                # row r's gradients are read by the updates of rows r - 1 .. r + 1 (and a
                # tile's by its neighbour tiles')
                mask = full
                if ti.static(track):
                    mask = spread(any_changed(changed, p, r, 3, ny), tiles, 2)
                if ti.static(not track) or mask != 0:  # static on the full lattice: its branches cost 5 %
                    gradient_row(u, ref, grad, r, width, k_s, k_b, k_nu, l0, terms, t, slot_of(r, j0, j1),
                                 tiles, tile_cells, mask, not track)
            if item == 3:
                band_barrier(barrier, arrived + bands, zero)
            elif item >= 4:
                mask = full
                if ti.static(track):
                    mask = spread(any_changed(changed, p, j, 2, ny), tiles, 1)
                if ti.static(not track) or mask != 0:
                    below, here, above = slot_of(j - 1, j0, j1), slot_of(j, j0, j1), slot_of(j + 1, j0, j1)
                    flags = 0
                    if ti.static(not track):
                        update_cells(u, grad, status, k_h, f_max, detached, damage, k_h0, dissipated, scale, law,
                                     cohesive, rule, implicit, track, h, t, j, 0, width, below, here, above)
                        updates += width
                    else:
                        for T in range(tiles):
                            if (mask >> T) & 1:
                                b1 = ti.min((T + 1) * tile_cells, width)
                                biggest = update_cells(u, grad, status, k_h, f_max, detached, damage, k_h0,
                                                       dissipated, scale, law, cohesive, rule, implicit, track, h,
                                                       t, j, T * tile_cells, b1, below, here, above)
                                updates += b1 - T * tile_cells
                                flags |= ti.select((biggest > delta).any(), 1 << T, 0)
                    fill_ghosts(u, j, width)
                    if ti.static(track):
                        changed[1 - p, j] = flags
                        moving += ti.select(flags != 0, 1, 0)
                        touched[j] = 1
                elif ti.static(track):
                    changed[1 - p, j] = 0
        if ti.static(track):
            moved[1 - p, t] = moving
        return updates

    @ti.kernel
    def steps(u: ti.template(), ref: ti.template(), grad: ti.template(), status: ti.template(),
              k_h: ti.template(), f_max: ti.template(), detached: ti.template(), barrier: ti.template(),
              changed: ti.template(), edges: ti.template(), work: ti.template(), moved: ti.template(),
              touched: ti.template(), bad: ti.template(), limit: real,
              k_s: real, k_b: real, k_nu: real, l0: real, h: real, delta: real, n: ti.i32, bands: ti.i32,
              tiles: ti.i32, tile_cells: ti.i32, zero: ti.i32, terms: ti.template(), implicit: ti.template(),
              track: ti.template(),
              damage: ti.template(), k_h0: ti.template(), dissipated: ti.template(), scale: ti.template(),
              law: ti.template(), cohesive: ti.template(), rule: ti.template()):
        """``n`` overdamped steps in one launch: band t (rows ``edges[t]`` .. ``edges[t+1]-1``)
        runs on its own thread, and the bands meet at a barrier twice a step (``barrier``
        must be 0 at the launch; ``bands`` at most the threads of Taichi's pool and the
        bands ``grad`` holds).

        A tile of a row (``tiles`` of ``tile_cells`` cells: one, the whole row, in the
        strided lanes) is updated only if a tile within two rows and one tile of it changed
        in the step before (``changed[p, j]``: a mask of row j's tiles in which a
        displacement component changed by more than ``delta``, or a node detached).  A
        node's update reads the displacements within two bonds of it alone, so a tile whose
        neighbourhood did not change at all would come out of the step as it went in: with
        ``delta = 0`` skipping it is exact (bitwise the step that updates every tile).  The
        gradients of a tile are computed where a tile within three rows and two tiles
        changed: those that the updates read.  Without ``track`` every cell is updated
        every step and nothing is measured (the full lattice: the measurement costs the
        step about 8 %, see ``update_cell``), no flag is read or written.  ``work`` counts
        the cells updated.  A band none of whose
        rows nor its neighbour bands' rows changed (``moved``) skips its sweep whole: what
        the sweep would do there is nothing, and then the flags it would write are zeros.

        At the end each band counts, in its rows updated in the launch (``touched``, all
        rows without ``track``), the displacement components :func:`unsound_row` finds,
        into ``bad``: rows at rest are as the last check found them.

        One launch for many steps, because waking the pool's threads is slow on virtual
        machines (measured: two 1 ms tasks on 2 vCPUs ran one after the other; a launch per
        pass left the second core idle).  Band t is the index t * BAND_STRIDE, so that it is
        a task of its own however Taichi cuts the range into tasks (block_dim 1, or its
        make_cpu_multithreaded_range_for pass: chunks of max(N / threads, 512)).

        With ``cohesive`` the cells move under the cohesive law (:func:`update_cell_cohesive`,
        its lane fields ``damage`` .. ``law`` and ``rule``); without, those arguments are
        not read (the threshold's calls pass any fields)."""
        ti.loop_config(block_dim=1)
        for index in range(bands * BAND_STRIDE):
            if index % BAND_STRIDE == 0:
                t = index // BAND_STRIDE
                ny, width = status.shape[0], status.shape[1]
                j0, j1 = edges[t], edges[t + 1]
                for j in range(j0, j1):
                    fill_ghosts(u, j, width)
                if ti.static(track):
                    for q in ti.static(range(2)):
                        moved[q, t] = count_changed(changed, q, j0, j1)
                arrived = bands
                band_barrier(barrier, arrived, zero)
                updates = 0
                for s in range(n):
                    p = s % 2  # changed[p]: the step before; changed[1 - p]: this one
                    quiet = 0
                    if ti.static(track):
                        quiet = ti.select(moved[p, t] + moved[p, (t + 1) % bands] + moved[p, (t + bands - 1) % bands]
                                          == 0, 1, 0)
                    if ti.static(track) and quiet == 1:  # every row a sweep of this band would read is at rest
                        if moved[1 - p, t] != 0:
                            for j in range(j0, j1):
                                changed[1 - p, j] = 0
                            moved[1 - p, t] = 0
                        arrived += bands
                        band_barrier(barrier, arrived, zero)
                    else:
                        updates += sweep(u, ref, grad, status, k_h, f_max, detached, barrier, changed, moved,
                                         touched, k_s, k_b, k_nu, l0, h, delta, bands, zero, terms, implicit,
                                         track, damage, k_h0, dissipated, scale, law, cohesive, rule, t, j0, j1, p,
                                         arrived, tiles, tile_cells)
                        arrived += bands
                    arrived += bands
                    band_barrier(barrier, arrived, zero)
                if ti.static(track):
                    if n % 2 == 1:  # the last step's flags into buffer 0, for the next launch
                        for j in range(j0, j1):
                            changed[0, j] = changed[1, j]
                found = 0
                for j in range(j0, j1):
                    if ti.static(not track) or touched[j] != 0:
                        found += unsound_row(u, j, width, limit)
                    if ti.static(track):
                        touched[j] = 0
                ti.atomic_add(bad[None], found)
                ti.atomic_add(work[None], updates)

    @ti.func
    def node_column(l, b, width):
        """The column of lane l of cell b: l W + b (strided) or b L + l (consecutive)."""
        i = l * width + b
        if ti.static(tiled):
            i = b * L + l
        return i

    @ti.kernel
    def pack(u: ti.template(), status: ti.template(), k_h: ti.template(), f_max: ti.template(),
             lu: ti.template(), lstatus: ti.template(), lk_h: ti.template(), lf_max: ti.template()):
        """Per-node fields -> lanes: lane l of cell (j, b) is node (j, node_column(l, b, W))."""
        width = lstatus.shape[1]
        for j, b in lstatus:
            M = ml(0)
            s = ti.Vector.zero(ti.i32, L)
            kh, fm = vl(0), vl(0)
            for l in ti.static(range(L)):
                i = node_column(l, b, width)
                for d in ti.static(range(3)):
                    M[d, l] = u[j, i][d]
                s[l] = ti.cast(status[j, i], ti.i32)
                kh[l] = k_h[j, i]
                fm[l] = f_max[j, i]
            lu[j, b] = M
            lstatus[j, b] = s
            lk_h[j, b] = kh
            lf_max[j, b] = fm

    @ti.kernel
    def unpack(lu: ti.template(), lstatus: ti.template(), lk_h: ti.template(),
               u: ti.template(), status: ti.template(), k_h: ti.template()):
        """Lanes -> per-node fields (what a step changes: u, status, k_h)."""
        width = lstatus.shape[1]
        for j, b in lstatus:
            M = lu[j, b]
            s = lstatus[j, b]
            kh = lk_h[j, b]
            for l in ti.static(range(L)):
                i = node_column(l, b, width)
                u[j, i] = ti.Vector([M[0, l], M[1, l], M[2, l]])
                status[j, i] = ti.cast(s[l], ti.i8)
                k_h[j, i] = kh[l]

    @ti.kernel
    def pack_cohesive(damage: ti.template(), k_h0: ti.template(), dissipated: ti.template(), scale: ti.template(),
                      ld: ti.template(), lk: ti.template(), lq: ti.template(), ls: ti.template()):
        """The cohesive law's per-node fields -> lanes."""
        width = ld.shape[1]
        for j, b in ld:
            d, k, q, c = vl(0), vl(0), vl(0), vl(0)
            for l in ti.static(range(L)):
                i = node_column(l, b, width)
                d[l] = damage[j, i]
                k[l] = k_h0[j, i]
                q[l] = dissipated[j, i]
                c[l] = scale[j, i]
            ld[j, b] = d
            lk[j, b] = k
            lq[j, b] = q
            ls[j, b] = c

    @ti.kernel
    def unpack_cohesive(ld: ti.template(), lq: ti.template(), damage: ti.template(), dissipated: ti.template()):
        """Lanes -> per-node fields (what a step changes: damage, dissipated)."""
        width = ld.shape[1]
        for j, b in ld:
            d, q = ld[j, b], lq[j, b]
            for l in ti.static(range(L)):
                i = node_column(l, b, width)
                damage[j, i] = d[l]
                dissipated[j, i] = q[l]

    @ti.kernel
    def unsound(u: ti.template(), status: ti.template(), limit: real) -> ti.i32:
        """How many displacement components of the lane fields :func:`unsound_row` counts."""
        bad = 0
        for j in range(status.shape[0]):
            bad += unsound_row(u, j, status.shape[1], limit)
        return bad

    return SimpleNamespace(steps=steps, pack=pack, unpack=unpack, unsound=unsound, pack_cohesive=pack_cohesive,
                           unpack_cohesive=unpack_cohesive)
