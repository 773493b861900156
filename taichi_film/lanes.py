r"""The overdamped step on lane-packed fields: L nodes of a row per SIMD vector (CPU).

Taichi's CPU backend does not vectorise across loop iterations, but it does turn the
arithmetic on a field element that *is* a vector of L independent numbers into SIMD
instructions (``../shared/TAICHI.md``; 5x on a sqrt/divide chain).  So this layout
folds each row of ``nx`` nodes into ``L`` lanes of ``W = nx / L`` cells:

    node (j, i), i = l W + b   is lane l of cell (j, b).

An x-neighbour of a cell is the same lane of the next cell, except across the block
edge: the right neighbour of cell W-1 is cell 0 *rotated by one lane* (lane l reads
lane l+1, and the last lane wraps to lane 0 of the row: the periodic wrap), the left
neighbour of cell 0 is cell W-1 rotated the other way.  Rows are not folded, so the
row neighbours and the odd-row shift of the triangular lattice stay as in
:mod:`taichi_film.film`, one per cell (all lanes of a cell share the row).

The step is the per-node step of :mod:`taichi_film.integrators`, term for term and in
the same order of operations: the first pass stores every node's bond gradients
``G[c, k] = dH_c/db_k``, the second gathers ``F_c = sum_k G[c, k] - G[n_k(c), k+3]``,
detaches (synchronously, counted with an integer atomic), and moves the node (the
substrate spring semi-implicitly or explicitly, the hard wall, clamped nodes still).
It is a gather, so it is bitwise the same for any thread count.  Per-lane choices
(attached or not, detaching now) are ``ti.select`` on lane masks.

The per-node fields stay the simulation's state (energy, forces, FIRE, checkpoints
and every accessor read them): :class:`~taichi_film.Simulation` packs them into the
lanes at the start of a call of ``step`` and unpacks them at its end, two passes over
memory per call, not per step.
"""

import functools
from types import SimpleNamespace

from .backend import ti
from .film import BEND, POISSON, STRETCH
from .lattice import ATTACHED, CLAMPED, DETACHED, DI_EVEN, DI_ODD, DJ

__all__ = ["LANE_WIDTHS", "lane_width", "LaneFields", "lane_kernels"]

#: Lane counts tried for each precision, best first (measured by benchmarks/lanes.py on
#: this 2-core AVX-512 machine: f32 at 240^2 L = 8 4.5x the per-node step, L = 4 3.6x; at
#: 300^2 L = 10 3.2x, 12 2.8x, 6 2.6x, 4 2.4x; f64 at 300^2 L = 4 2.7x, 6 2.1x, 12 1.9x):
#: the first that divides nx is used; none: the per-node step.
LANE_WIDTHS = {"f32": (8, 10, 12, 16, 4, 6), "f64": (4, 8, 6)}


def lane_width(nx: int, precision: str) -> int | None:
    """The lane count for a row of ``nx`` nodes in ``precision``, or None if none divides it."""
    for lanes in LANE_WIDTHS[precision]:
        if nx % lanes == 0:
            return lanes
    return None


class LaneFields:
    """The evolving state of an ny x nx film in lanes: cells (ny, W) of L lanes.

    u       (ny, W) 3 x L     displacement components (rows x, y, z) of the L nodes
    grad    (ny, W, 6) 3 x L  dH_c/db_k of the L nodes
    status  (ny, W) L i32     DETACHED / ATTACHED / CLAMPED
    k_h, f_max (ny, W) L      per-node substrate spring and detachment threshold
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
        for field in (self.u, self.status, self.k_h, self.f_max):
            fb.dense(ti.ij, (ny, self.width)).place(field)
        fb.dense(ti.ijk, (ny, self.width, 6)).place(self.grad)
        self._tree = fb.finalize()

    def destroy(self) -> None:
        if self._tree is not None:
            self._tree.destroy()
        self._tree = None


@functools.cache
def lane_kernels(real, lanes: int) -> SimpleNamespace:
    """Pack, unpack and step kernels for ``lanes`` lanes of the Taichi float type ``real``."""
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
    def at(f: ti.template(), jj, b, bond: ti.template()):
        """Cell (jj, b) of a displacement field (``bond`` < 0) or bond ``bond`` of a gradient field."""
        M = ml(0)
        if ti.static(bond < 0):
            M = f[jj, b]
        else:
            M = f[jj, b, bond]
        return M

    @ti.func
    def cell(f: ti.template(), jj, b, di: ti.template(), width, bond: ti.template()):
        """Cell holding the lanes' neighbours ``di`` columns away (-1, 0, 1) in row jj."""
        M = ml(0)
        if ti.static(di == 0):
            M = at(f, jj, b, bond)
        elif ti.static(di == 1):
            if b + 1 < width:
                M = at(f, jj, b + 1, bond)
            else:
                M = rotated(at(f, jj, 0, bond), 1)
        else:
            if b > 0:
                M = at(f, jj, b - 1, bond)
            else:
                M = rotated(at(f, jj, width - 1, bond), L - 1)
        return M

    @ti.func
    def neighbour(f: ti.template(), j, b, k: ti.template(), ny, width, interior: ti.template(),
                  bond: ti.template()):
        """Neighbour k of the lanes of cell (j, b), in a displacement field (``bond`` = -1) or
        a gradient field's bond ``bond``; ``interior``: 0 < b < W-1, where every neighbour is
        a whole cell at a computed column (no lane rotation)."""
        M = ml(0)
        if ti.static(interior):
            M = at(f, row_of(j, k, ny), b + column_shift(j, k), bond)
        elif ti.static(DJ[k] == 0):
            M = cell(f, j, b, DI_EVEN[k], width, bond)
        else:
            jj = wrap(j + DJ[k], ny)
            if j & 1:
                M = cell(f, jj, b, DI_ODD[k], width, bond)
            else:
                M = cell(f, jj, b, DI_EVEN[k], width, bond)
        return M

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
        return vl([M[d, l] for l in ti.static(range(L))])

    @ti.func
    def dot(P, Q):
        return comp(P, 0) * comp(Q, 0) + comp(P, 1) * comp(Q, 1) + comp(P, 2) * comp(Q, 2)

    @ti.func
    def times(c, P):
        """Lane-wise c * P (c: L lanes, P: 3 x L)."""
        R = ml(0)
        for d in ti.static(range(3)):
            for l in ti.static(range(L)):
                R[d, l] = c[l] * P[d, l]
        return R

    @ti.func
    def store_bond_gradients(u: ti.template(), ref: ti.template(), grad: ti.template(), j, b,
                             k_s, k_b, k_nu, l0, terms: ti.template(), interior: ti.template()):
        """grad[j, b, k] = dH_c/db_k for the L nodes c of cell (j, b) (film.node_gradient)."""
        ny, width = u.shape[0], u.shape[1]
        uc = u[j, b]
        half = ti.cast(0.5, real)
        one = ti.cast(1, real)
        a = [ml(0) for _ in ti.static(range(6))]
        length = [vl(0) for _ in ti.static(range(6))]
        inv = [vl(0) for _ in ti.static(range(6))]
        for k in ti.static(range(6)):
            bk = neighbour(u, j, b, k, ny, width, interior, -1) - uc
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
            grad[j, b, k] = g[k]

    @ti.func
    def update_cell(u: ti.template(), grad: ti.template(), status: ti.template(), k_h: ti.template(),
                    f_max: ti.template(), detached: ti.template(), j, b, h, implicit: ti.template(),
                    interior: ti.template()):
        """Second pass for the L nodes of cell (j, b): integrators.update_node lane by lane."""
        ny, width = u.shape[0], u.shape[1]
        f = ml(0)
        for k in ti.static(range(6)):
            f += grad[j, b, k] - neighbour(grad, j, b, k, ny, width, interior, (k + 3) % 6)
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
        for d in ti.static(range(2)):
            x, fx = comp(uc, d), comp(f, d)
            xa = vl(0)
            if ti.static(implicit):
                xa = (x + h * fx) / (one + h * kh)
            else:
                xa = x + h * (fx - kh * x)
            xn = ti.select(clamped, x, ti.select(attached, xa, x + h * fx))
            for l in ti.static(range(L)):
                un[d, l] = xn[l]
        z = comp(uc, 2)
        zn = ti.select(clamped, z, ti.select(attached, zero, ti.max(z + h * fz, zero)))
        for l in ti.static(range(L)):
            un[2, l] = zn[l]
        u[j, b] = un

    @ti.kernel
    def bond_gradients(u: ti.template(), ref: ti.template(), grad: ti.template(),
                       k_s: real, k_b: real, k_nu: real, l0: real, terms: ti.template()):
        for j, b in u:
            if 0 < b < u.shape[1] - 1:
                store_bond_gradients(u, ref, grad, j, b, k_s, k_b, k_nu, l0, terms, True)
            else:
                store_bond_gradients(u, ref, grad, j, b, k_s, k_b, k_nu, l0, terms, False)

    @ti.kernel
    def update(u: ti.template(), grad: ti.template(), status: ti.template(), k_h: ti.template(),
               f_max: ti.template(), detached: ti.template(), h: real, implicit: ti.template()):
        for j, b in u:
            if 0 < b < u.shape[1] - 1:
                update_cell(u, grad, status, k_h, f_max, detached, j, b, h, implicit, True)
            else:
                update_cell(u, grad, status, k_h, f_max, detached, j, b, h, implicit, False)

    @ti.kernel
    def pack(u: ti.template(), status: ti.template(), k_h: ti.template(), f_max: ti.template(),
             lu: ti.template(), lstatus: ti.template(), lk_h: ti.template(), lf_max: ti.template()):
        """Per-node fields -> lanes: lane l of cell (j, b) is node (j, l W + b)."""
        width = lu.shape[1]
        for j, b in lu:
            M = ml(0)
            s = ti.Vector.zero(ti.i32, L)
            kh, fm = vl(0), vl(0)
            for l in ti.static(range(L)):
                i = l * width + b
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
        width = lu.shape[1]
        for j, b in lu:
            M = lu[j, b]
            s = lstatus[j, b]
            kh = lk_h[j, b]
            for l in ti.static(range(L)):
                i = l * width + b
                u[j, i] = ti.Vector([M[0, l], M[1, l], M[2, l]])
                status[j, i] = ti.cast(s[l], ti.i8)
                k_h[j, i] = kh[l]

    return SimpleNamespace(bond_gradients=bond_gradients, update=update, pack=pack, unpack=unpack)
