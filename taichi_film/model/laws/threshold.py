"""The paper's interface law: an attached node is pinned at z = 0 and held in plane by its
spring k_h until the film pulls it up harder than its f_max; then it detaches for good.

Per attached node and step (``h = dtau / k_s``, F the film's force on the node):
``F_z > f_max``: the node detaches now (status DETACHED, k_h = 0, counted atomically) and
moves as a detached node in this step; otherwise ``u_xy <- (u_xy + h F_xy) / (1 + h k_h)``
(implicit, the exact proximal step of the linear spring) or ``u_xy + h (F_xy - k_h u_xy)``
(explicit), and z stays 0.  Detachment is decided from this step's forces for every node:
synchronous.
"""
import functools
from dataclasses import dataclass

from ..backend import ti
from ..lanes.algebra import HUGE, lane_algebra
from ..lattice import ATTACHED, CLAMPED, DETACHED

__all__ = ["ThresholdLaw", "THRESHOLD"]


@functools.cache
def node_update(real, implicit: bool):
    """``attached(film, state, j, i, f, h) -> free``: the step of attached node (j, i)
    under the film's force ``f``; ``free`` = 1 where it detached now (the caller moves it as
    a detached node), else it has moved and ``u[j, i]`` is written."""

    @ti.func
    def attached(film: ti.template(), state: ti.template(), j, i, f, h):
        free = 0
        if f.z > film.f_max[j, i]:
            film.status[j, i] = ti.cast(DETACHED, ti.i8)
            film.k_h[j, i] = ti.cast(0, real)
            ti.atomic_add(film.detached[None], 1)
            free = 1
        else:
            un = film.u[j, i]
            one = ti.cast(1, real)
            kh = film.k_h[j, i]
            if ti.static(implicit):
                un.x = (un.x + h * f.x) / (one + h * kh)
                un.y = (un.y + h * f.y) / (one + h * kh)
            else:
                un.x += h * (f.x - kh * un.x)
                un.y += h * (f.y - kh * un.y)
            un.z = ti.cast(0, real)
            film.u[j, i] = un
        return free

    return attached


@functools.cache
def lane_update(real, lanes: int, implicit: bool):
    """``update(lane, film, state, j, b, f, h, track) -> change``: the step of the L nodes
    of cell (j, b) (:func:`taichi_film.model.lanes.lane_step`), lane by lane as
    :func:`node_update`, clamped and detached lanes included.  Returns the largest change
    of a displacement component per lane (HUGE where a node detached), zeros without
    ``track``: the caller takes the row's maximum, a vector max per cell, and tests it
    once per row (a test and a reduction across the lanes in every cell cost the step
    25 % at 1024^2)."""
    A = lane_algebra(real, lanes)
    L, vl, ml, comp = A.L, A.vl, A.ml, A.comp

    @ti.func
    def update(lane: ti.template(), film: ti.template(), state: ti.template(), j, b, f, h, track: ti.template()):
        s = lane.status[j, b]
        kh = lane.k_h[j, b]
        uc = lane.u[j, b]
        zero, one = ti.cast(0, real), ti.cast(1, real)
        fz = comp(f, 2)
        now = ti.select(s == ATTACHED, ti.select(fz > lane.f_max[j, b], 1, 0), 0)
        newly = now.sum()
        if newly > 0:
            s = ti.select(now == 1, DETACHED, s)
            kh = ti.select(now == 1, zero, kh)
            lane.status[j, b] = s
            lane.k_h[j, b] = kh
            ti.atomic_add(film.detached[None], newly)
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
        lane.u[j, b] = un
        if ti.static(track):
            change = ti.select(now == 1, ti.cast(HUGE, real), ti.max(change, ti.abs(zn - z)))
        return change

    return update


@dataclass(frozen=True)
class ThresholdLaw:
    """The paper's force threshold (module docstring): no constants beyond the per-node
    f_max and k_h, which the film's fields hold."""

    #: the law's per-node fields beside the film's (none), those a step changes, its constants
    node_fields = ()
    stepped = ()
    constants = ()

    def node_update(self, real, implicit: bool):
        return node_update(real, implicit)

    def lane_update(self, real, lanes: int, implicit: bool):
        return lane_update(real, lanes, implicit)


#: the threshold law (it has no constants: one value serves every simulation)
THRESHOLD = ThresholdLaw()
