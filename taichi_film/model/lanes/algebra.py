"""Arithmetic on lanes: a cell's L nodes as one vector (L numbers) or one 3 x L matrix
(a displacement or force per lane, component d in row d).  The interface laws' lane
updates and the step's kernels share these."""
import functools
from types import SimpleNamespace

from ..backend import ti

__all__ = ["HUGE", "lane_algebra"]

#: What a node that detached reports as its displacement change: more than any tolerance.
HUGE = 1e30


@functools.cache
def lane_algebra(real, lanes: int) -> SimpleNamespace:
    """``vl`` (L numbers) and ``ml`` (3 x L) of the float type ``real``, and the ti.funcs on
    them: ``comp`` (component d of the L lanes), ``dot``, ``times`` (lane-wise c P),
    ``rotated`` (lanes rotated by a shift), ``wrap`` (a periodic index)."""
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

    return SimpleNamespace(L=L, real=real, vl=vl, ml=ml, wrap=wrap, rotated=rotated, comp=comp, dot=dot,
                           times=times)
