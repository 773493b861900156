"""The lane step's kernels, in parts: the lattice in lanes (:func:`lane_geometry`: neighbours,
ghost columns, bond gradients, the force gather), the bands' bookkeeping
(:func:`lane_bands`: gradient slots, rest masks, the barrier, the soundness check), the
step (:func:`lane_step`: many steps a launch, an interface law's update per cell) and the
transfers between the per-node and the lane fields (:func:`lane_transfer`).

Every kernel takes the lane fields, the per-node fields and the law's fields as whole
objects (``ti.template()``: read by name) and its numbers as a few structs, so that no
kernel takes more than a handful of arguments; every compile-time choice (the float type,
the lanes, tiles or strided, the energy's terms, the law's update, itself keyed on its rule
and the implicit spring, tracking the film at rest) is a key of the cached factory that
builds it.
"""
import functools
from types import SimpleNamespace

from ..backend import ti
from ..film import BEND, POISSON, STRETCH
from ..lattice import DI_EVEN, DI_ODD, DJ
from .algebra import lane_algebra

__all__ = ["BAND_STRIDE", "lane_geometry", "lane_bands", "lane_step", "lane_transfer", "run_type"]

#: Loop indices per band in the step kernel (see ``steps``): at least Taichi's 512.
BAND_STRIDE = 512


@functools.cache
def run_type(real):
    """The launch's numbers: the rest tolerance ``delta`` (l0), the runaway ``limit``, ``n``
    steps, ``bands``, ``tiles`` of ``tile_cells`` cells a row, and ``zero`` (a 0 the
    barrier's atomic read adds, so that it cannot be folded into a load)."""
    return ti.types.struct(delta=real, limit=real, n=ti.i32, bands=ti.i32, tiles=ti.i32, tile_cells=ti.i32,
                           zero=ti.i32)


@functools.cache
def lane_geometry(real, lanes: int, tiled: bool) -> SimpleNamespace:
    """The triangular lattice in lanes: a cell's neighbours, the ghost columns, the bond
    gradients of a row and the film's force on a cell (strided lanes, or with ``tiled``
    consecutive ones)."""
    A = lane_algebra(real, lanes)
    L, vl, ml, wrap, rotated, dot, times = A.L, A.vl, A.ml, A.wrap, A.rotated, A.dot, A.times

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
    def gradient_row(lane: ti.template(), ref: ti.template(), fc, terms: ti.template(), r, t, slot, tiles,
                     tile_cells, mask, whole: ti.template()):
        """The bond gradients of row r's tiles in ``mask`` (bit T: cells T C .. T C + C - 1),
        or with ``whole`` of every cell (the full lattice: one plain loop, which the tiles'
        loops slowed by 8 %); ``fc`` the film's constants (film.constants_type)."""
        u, grad, width = ti.static(lane.u, lane.grad, lane.status.shape[1])
        j = wrap(r, u.shape[0])
        if ti.static(whole):
            for b in range(width):
                store_bond_gradients(u, ref, grad, j, b, fc.k_s, fc.k_b, fc.k_nu, fc.l0, terms, t, slot)
        else:
            for T in range(tiles):
                if (mask >> T) & 1:
                    for b in range(T * tile_cells, ti.min((T + 1) * tile_cells, width)):
                        store_bond_gradients(u, ref, grad, j, b, fc.k_s, fc.k_b, fc.k_nu, fc.l0, terms, t, slot)
        fill_gradient_ghosts(grad, t, slot, width)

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

    return SimpleNamespace(fill_ghosts=fill_ghosts, gradient_row=gradient_row, gather=gather)


@functools.cache
def lane_bands(real, lanes: int) -> SimpleNamespace:
    """The bands' bookkeeping: which gradient slot holds a row, the rest masks of rows and
    tiles, the spin barrier, and the count of unsound displacement components."""
    A = lane_algebra(real, lanes)
    L, wrap = A.L, A.wrap
    int_type, exponent = (ti.u32, 0x7F800000) if real == ti.f32 else (ti.u64, 0x7FF0000000000000)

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
    def any_changed(changed: ti.template(), p, r, reach: ti.template(), ny):
        """The tiles that changed in the last step (buffer p) in the rows within ``reach``
        of row r (a mask; 0: none)."""
        c = 0
        for d in ti.static(range(-reach, reach + 1)):
            c |= changed[p, wrap(r + d, ny)]
        return c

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

    return SimpleNamespace(slot_of=slot_of, spread=spread, any_changed=any_changed, count_changed=count_changed,
                           band_barrier=band_barrier, unsound_row=unsound_row)


@functools.cache
def lane_step(real, lanes: int, tiled: bool, update, film_type, terms: int, track: bool):
    """The step kernel ``steps(lane, film, state, fc, run)``: ``run.n`` overdamped steps of
    the lane fields ``lane`` (a :class:`~taichi_film.model.lanes.layout.LaneFields`) in one
    launch; ``film`` the per-node fields (the reference bonds ``ref`` and the counter
    ``detached``), ``state`` the law's lane fields (and its constants), ``fc`` the film's
    constants (``film_type``), ``run`` a :func:`run_type`.

    ``update(lane, film, state, j, b, f, h, track)`` is the interface law's move of the
    L nodes of cell (j, b) under the film's force ``f`` (3 x L): it writes the cell's
    displacements (and its status, k_h and the law's state), counts the nodes it detaches
    into ``film.detached`` and returns, lane by lane, the largest change of a displacement
    component (a huge value where a node detached; zeros without ``track``).

    Band t (rows ``edges[t]`` .. ``edges[t+1]-1``) runs on its own thread, and the bands
    meet at a barrier twice a step (``lane.barrier`` must be 0 at the launch; ``run.bands``
    at most the threads of Taichi's pool and the bands ``lane.grad`` holds).

    With ``track``, a tile of a row (``tiles`` of ``tile_cells`` cells: one, the whole row,
    in the strided lanes) is updated only if a tile within two rows and one tile of it
    changed in the step before (``changed[p, j]``: a mask of row j's tiles in which a
    displacement component changed by more than ``delta``, or a node detached).  A
    node's update reads the displacements within two bonds of it alone, so a tile whose
    neighbourhood did not change at all would come out of the step as it went in: with
    ``delta = 0`` skipping it is exact (bitwise the step that updates every tile).  The
    gradients of a tile are computed where a tile within three rows and two tiles
    changed: those that the updates read.  Without ``track`` every cell is updated
    every step and nothing is measured (the full lattice: the measurement costs the
    step about 8 %), no flag is read or written.  ``work`` counts the cells updated.  A
    band none of whose rows nor its neighbour bands' rows changed (``moved``) skips its
    sweep whole: what the sweep would do there is nothing, and then the flags it would
    write are zeros.

    At the end each band counts, in its rows updated in the launch (``touched``, all
    rows without ``track``), the displacement components ``unsound_row`` finds, into
    ``bad``: rows at rest are as the last check found them.

    One launch for many steps, because waking the pool's threads is slow on virtual
    machines (measured: two 1 ms tasks on 2 vCPUs ran one after the other; a launch per
    pass left the second core idle).  Band t is the index t * BAND_STRIDE, so that it is
    a task of its own however Taichi cuts the range into tasks (block_dim 1, or its
    make_cpu_multithreaded_range_for pass: chunks of max(N / threads, 512))."""
    A, geo, bk = lane_algebra(real, lanes), lane_geometry(real, lanes, tiled), lane_bands(real, lanes)
    vl, run_t = A.vl, run_type(real)

    @ti.func
    def update_cells(lane: ti.template(), film: ti.template(), state: ti.template(), fc, t, j, b0, b1, below,
                     here, above):
        """Update cells b0 .. b1-1 of row j; the largest change of each lane (zeros without
        ``track``)."""
        biggest = vl(0)
        for b in range(b0, b1):
            f = geo.gather(lane.grad, j, b, t, below, here, above)
            change = update(lane, film, state, j, b, f, fc.h, track)
            if ti.static(track):
                biggest = ti.max(biggest, change)
        return biggest

    @ti.func
    def update_row(lane: ti.template(), film: ti.template(), state: ti.template(), fc, run, t, j, mask, below,
                   here, above):
        """Update row j (its tiles in ``mask`` with ``track``); the cells updated, and with
        ``track`` the row's flags (the tiles that moved more than ``delta``)."""
        width = lane.status.shape[1]
        updates, flags = 0, 0
        if ti.static(not track):
            update_cells(lane, film, state, fc, t, j, 0, width, below, here, above)
            updates += width
        else:
            for T in range(run.tiles):
                if (mask >> T) & 1:
                    b1 = ti.min((T + 1) * run.tile_cells, width)
                    biggest = update_cells(lane, film, state, fc, t, j, T * run.tile_cells, b1, below, here,
                                           above)
                    updates += b1 - T * run.tile_cells
                    flags |= ti.select((biggest > run.delta).any(), 1 << T, 0)
        geo.fill_ghosts(lane.u, j, width)
        return updates, flags

    @ti.func
    def sweep(lane: ti.template(), film: ti.template(), state: ti.template(), fc, run, t, j0, j1, p, arrived):
        """One step of band t (rows j0 .. j1-1; ``changed[p]`` the step before), meeting the
        other bands once (the barrier after the four rows they share, at ``arrived + bands``);
        returns the cells updated.

        Items 0-3: the gradients of the rows that need another band's displacements (j0-1,
        j0, j1-1, j1), then the barrier: before any band moves a node.  Items 4...: a sweep,
        the gradients of row j + 1 (into the ring) and the update of row j.  One loop, so
        that the bond pass is compiled once."""
        ny, changed = ti.static(lane.status.shape[0], lane.changed)
        full = (1 << run.tiles) - 1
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
                    mask = bk.spread(bk.any_changed(changed, p, r, 3, ny), run.tiles, 2)
                if ti.static(not track) or mask != 0:  # static on the full lattice: its branches cost 5 %
                    geo.gradient_row(lane, film.ref, fc, terms, r, t, bk.slot_of(r, j0, j1), run.tiles,
                                     run.tile_cells, mask, not track)
            if item == 3:
                bk.band_barrier(lane.barrier, arrived + run.bands, run.zero)
            elif item >= 4:
                mask = full
                if ti.static(track):
                    mask = bk.spread(bk.any_changed(changed, p, j, 2, ny), run.tiles, 1)
                if ti.static(not track) or mask != 0:
                    done, flags = update_row(lane, film, state, fc, run, t, j, mask, bk.slot_of(j - 1, j0, j1),
                                             bk.slot_of(j, j0, j1), bk.slot_of(j + 1, j0, j1))
                    updates += done
                    if ti.static(track):
                        changed[1 - p, j] = flags
                        moving += ti.select(flags != 0, 1, 0)
                        lane.touched[j] = 1
                elif ti.static(track):
                    changed[1 - p, j] = 0
        if ti.static(track):
            lane.moved[1 - p, t] = moving
        return updates

    @ti.func
    def rest_step(lane: ti.template(), run, t, j0, j1, p):
        """Band t's step when every row a sweep of it would read is at rest: its flags go to
        zero (nothing moves), and it is quiet (1), or it must sweep (0)."""
        quiet = ti.select(lane.moved[p, t] + lane.moved[p, (t + 1) % run.bands]
                          + lane.moved[p, (t + run.bands - 1) % run.bands] == 0, 1, 0)
        if quiet == 1 and lane.moved[1 - p, t] != 0:
            for j in range(j0, j1):
                lane.changed[1 - p, j] = 0
            lane.moved[1 - p, t] = 0
        return quiet

    @ti.func
    def band(lane: ti.template(), film: ti.template(), state: ti.template(), fc, run, t):
        """Band t's ``run.n`` steps, then its rows' soundness check and its counts."""
        width = lane.status.shape[1]
        j0, j1 = lane.edges[t], lane.edges[t + 1]
        for j in range(j0, j1):
            geo.fill_ghosts(lane.u, j, width)
        if ti.static(track):
            for q in ti.static(range(2)):
                lane.moved[q, t] = bk.count_changed(lane.changed, q, j0, j1)
        arrived = run.bands
        bk.band_barrier(lane.barrier, arrived, run.zero)
        updates = 0
        for s in range(run.n):
            p = s % 2  # changed[p]: the step before; changed[1 - p]: this one
            quiet = 0
            if ti.static(track):
                quiet = rest_step(lane, run, t, j0, j1, p)
            if ti.static(track) and quiet == 1:  # every row a sweep of this band would read is at rest
                arrived += run.bands
                bk.band_barrier(lane.barrier, arrived, run.zero)
            else:
                updates += sweep(lane, film, state, fc, run, t, j0, j1, p, arrived)
                arrived += run.bands
            arrived += run.bands
            bk.band_barrier(lane.barrier, arrived, run.zero)
        if ti.static(track):
            if run.n % 2 == 1:  # the last step's flags into buffer 0, for the next launch
                for j in range(j0, j1):
                    lane.changed[0, j] = lane.changed[1, j]
        found = 0
        for j in range(j0, j1):
            if ti.static(not track) or lane.touched[j] != 0:
                found += bk.unsound_row(lane.u, j, width, run.limit)
            if ti.static(track):
                lane.touched[j] = 0
        ti.atomic_add(lane.bad[None], found)
        ti.atomic_add(lane.work[None], updates)

    @ti.kernel
    def steps(lane: ti.template(), film: ti.template(), state: ti.template(), fc: film_type, run: run_t):
        """``run.n`` steps in one launch, a band of rows per thread (see :func:`lane_step`)."""
        ti.loop_config(block_dim=1)
        for index in range(run.bands * BAND_STRIDE):
            if index % BAND_STRIDE == 0:
                band(lane, film, state, fc, run, index // BAND_STRIDE)

    return steps


@functools.cache
def lane_transfer(real, lanes: int, tiled: bool) -> SimpleNamespace:
    """Kernels between the per-node fields and the lanes: lane l of cell (j, b) is node
    (j, l W + b), or with ``tiled`` node (j, b L + l).  ``pack(film, lane)`` and
    ``unpack(lane, film)`` the film's state (unpack: what a step changes, u, status, k_h);
    ``pack_law(nodes, lane, which)`` and ``unpack_law(lane, nodes, which)`` the law's fields
    of the indices ``which`` (a tuple) of their ``packed`` tuples; ``unsound(lane, limit)``."""
    A, bk = lane_algebra(real, lanes), lane_bands(real, lanes)
    L, vl, ml = A.L, A.vl, A.ml

    @ti.func
    def node_column(l, b, width):
        """The column of lane l of cell b: l W + b (strided) or b L + l (consecutive)."""
        i = l * width + b
        if ti.static(tiled):
            i = b * L + l
        return i

    @ti.kernel
    def pack(film: ti.template(), lane: ti.template()):
        """Per-node fields -> lanes: lane l of cell (j, b) is node (j, node_column(l, b, W))."""
        width = lane.status.shape[1]
        for j, b in lane.status:
            M = ml(0)
            s = ti.Vector.zero(ti.i32, L)
            kh, fm = vl(0), vl(0)
            for l in ti.static(range(L)):
                i = node_column(l, b, width)
                for d in ti.static(range(3)):
                    M[d, l] = film.u[j, i][d]
                s[l] = ti.cast(film.status[j, i], ti.i32)
                kh[l] = film.k_h[j, i]
                fm[l] = film.f_max[j, i]
            lane.u[j, b] = M
            lane.status[j, b] = s
            lane.k_h[j, b] = kh
            lane.f_max[j, b] = fm

    @ti.kernel
    def unpack(lane: ti.template(), film: ti.template()):
        """Lanes -> per-node fields (what a step changes: u, status, k_h)."""
        width = lane.status.shape[1]
        for j, b in lane.status:
            M = lane.u[j, b]
            s = lane.status[j, b]
            kh = lane.k_h[j, b]
            for l in ti.static(range(L)):
                i = node_column(l, b, width)
                film.u[j, i] = ti.Vector([M[0, l], M[1, l], M[2, l]])
                film.status[j, i] = ti.cast(s[l], ti.i8)
                film.k_h[j, i] = kh[l]

    @ti.kernel
    def pack_law(nodes: ti.template(), lane: ti.template(), which: ti.template()):
        """The law's per-node fields ``nodes.packed[q]`` -> ``lane.packed[q]``, q in ``which``."""
        width = lane.packed[0].shape[1]
        for j, b in lane.packed[0]:
            for q in ti.static(which):
                v = vl(0)
                for l in ti.static(range(L)):
                    v[l] = nodes.packed[q][j, node_column(l, b, width)]
                lane.packed[q][j, b] = v

    @ti.kernel
    def unpack_law(lane: ti.template(), nodes: ti.template(), which: ti.template()):
        """Lanes -> the law's per-node fields, those of the indices ``which``."""
        width = lane.packed[0].shape[1]
        for j, b in lane.packed[0]:
            for q in ti.static(which):
                v = lane.packed[q][j, b]
                for l in ti.static(range(L)):
                    nodes.packed[q][j, node_column(l, b, width)] = v[l]

    @ti.kernel
    def unsound(lane: ti.template(), limit: real) -> ti.i32:
        """How many displacement components of the lane fields ``unsound_row`` counts."""
        bad = 0
        for j in range(lane.status.shape[0]):
            bad += bk.unsound_row(lane.u, j, lane.status.shape[1], limit)
        return bad

    return SimpleNamespace(pack=pack, unpack=unpack, pack_law=pack_law, unpack_law=unpack_law, unsound=unsound)
