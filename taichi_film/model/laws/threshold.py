"""The paper's interface law: an attached node is pinned at z = 0 and held in plane by its
spring k_h until the film pulls it up harder than its f_max; then it detaches for good.

Per attached node and step (``h = dtau / k_s``, F the film's force on the node):
``F_z > f_max``: the node detaches now (status DETACHED, k_h = 0, counted atomically) and
moves as a detached node in this step; otherwise ``u_xy <- (u_xy + h F_xy) / (1 + h k_h)``
(implicit, the exact proximal step of the linear spring) or ``u_xy + h (F_xy - k_h u_xy)``
(explicit), and z stays 0 on the rigid substrate (on a Winkler foundation,
``z <- (z + h F_z) / (1 + h k_z)``: taichi_film.model.substrate).  Detachment is decided from this step's forces for every node:
synchronous.
"""
import functools
from dataclasses import dataclass

from ..backend import ti
from ..lanes.algebra import HUGE, lane_algebra
from ..lattice import ATTACHED, CLAMPED, DETACHED

__all__ = ["ThresholdLaw", "THRESHOLD"]


@functools.cache
def node_update(real, implicit: bool, normal=None):
    """``attached(film, state, j, i, f, h) -> free``: the step of attached node (j, i)
    under the film's force ``f``; ``free`` = 1 where it detached now (the caller moves it as
    a detached node), else it has moved and ``u[j, i]`` is written.  ``normal``: the
    substrate's key (None: rigid, z = 0; "winkler": the spring ``film.k_z`` implicitly;
    "half_space": its self-stiffness ``film.k_z`` implicitly and the rest of its force,
    ``state.sub_force``, from the last solve of the surface)."""
    _known(normal)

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
            if ti.static(normal == "winkler"):
                un.z = (un.z + h * f.z) / (one + h * film.k_z[None])
            elif ti.static(normal == "half_space"):
                un.z = (un.z + h * (f.z + state.sub_force[j, i])) / (one + h * film.k_z[None])
            else:
                un.z = ti.cast(0, real)
            film.u[j, i] = un
        return free

    return attached


@functools.cache
def lane_update(real, lanes: int, implicit: bool, normal=None):
    """``update(lane, film, state, j, b, f, h, track) -> change``: the step of the L nodes
    of cell (j, b) (:func:`taichi_film.model.lanes.lane_step`), lane by lane as
    :func:`node_update`, clamped and detached lanes included.  Returns the largest change
    of a displacement component per lane (HUGE where a node detached), zeros without
    ``track``: the caller takes the row's maximum, a vector max per cell, and tests it
    once per row (a test and a reduction across the lanes in every cell cost the step
    25 % at 1024^2).  ``normal``: as :func:`node_update`'s."""
    _known(normal)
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
        zn = vl(0)
        if ti.static(normal == "winkler"):
            za = (z + h * fz) / (one + h * film.k_z[None])
            zn = ti.select(clamped, z, ti.select(attached, za, ti.max(z + h * fz, zero)))
        elif ti.static(normal == "half_space"):
            za = (z + h * (fz + state.sub_force[j, b])) / (one + h * film.k_z[None])
            zn = ti.select(clamped, z, ti.select(attached, za, ti.max(z + h * fz, state.sub_height[j, b])))
        else:
            zn = ti.select(clamped, z, ti.select(attached, zero, ti.max(z + h * fz, zero)))
        for l in ti.static(range(L)):
            un[2, l] = zn[l]
        lane.u[j, b] = un
        if ti.static(track):
            change = ti.select(now == 1, ti.cast(HUGE, real), ti.max(change, ti.abs(zn - z)))
        return change

    return update


def _known(normal) -> None:
    if normal not in (None, "winkler", "half_space"):
        raise ValueError(f"the threshold law's step knows the rigid, Winkler and half-space substrates, not {normal!r}")


@dataclass(frozen=True)
class ThresholdLaw:
    """The paper's force threshold (module docstring): no constants beyond the per-node
    f_max and k_h, which the film's fields hold."""

    #: the law's per-node fields beside the film's (none), those a step changes, its constants
    node_fields = ()
    stepped = ()
    constants = ()

    def node_update(self, real, implicit: bool, normal=None):
        return node_update(real, implicit, normal)

    def lane_update(self, real, lanes: int, implicit: bool, normal=None):
        return lane_update(real, lanes, implicit, normal)


#: the threshold law (it has no constants: one value serves every simulation)
THRESHOLD = ThresholdLaw()
