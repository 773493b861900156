r"""Kernels of the film energy (paper eq. 1): bond geometry, energy, and its gradient.

Forces are a *gather*: in a first pass every node c computes, for each of its six
bonds b_k, the gradient ``G[c, k] = dH_c / db_k`` of its own energy H_c with respect
to that bond vector; in the second pass every node sums its own force,

.. math::  F_c = -\partial H / \partial u_c
             = \sum_k G[c, k] - \sum_k G[n_k(c), k+3],

because b_k(c) = l0^s e_k + u_{n_k(c)} - u_c and node c is the (k+3)-th neighbour of
its k-th neighbour.  No float atomics: results are bitwise reproducible for any
number of threads.

Per-bond gradients, with a_k the unit bond vector and L_k its length:

* stretching ``(1/4) k_s (L_k - l0)^2``:  ``(1/2) k_s (L_k - l0) a_k``
* bending ``k_b (cos_{k,k+3} + 1)``:       ``k_b (a_{k+3} - cos a_k) / L_k``
* Poisson ``(1/2) k_nu (cos_{k,k+1} - 1/2)^2`` for the pairs (k, k+1) and (k-1, k):
  ``k_nu (cos - 1/2)(a_other - cos a_k) / L_k``

Kernels are built per float type by :func:`kernels`; every literal is typed so that
an f32 simulation computes in f32 whatever Taichi's ``default_fp``.  They take the
simulation's fields as one object (``film``: a taichi_film.model.fields.FieldSet, read by
name) and the constants of eq. 1 as one struct (:func:`constants_type`).
"""

import functools
from types import SimpleNamespace

from .backend import ti
from .lattice import ATTACHED, DI_EVEN, DJ

__all__ = ["kernels", "constants_type", "constants", "STRETCH", "BEND", "POISSON", "SUBSTRATE", "ALL_TERMS", "TERM_NAMES"]

#: Bit flags selecting terms of the energy (a compile-time choice of the kernels).
STRETCH, BEND, POISSON, SUBSTRATE = 1, 2, 4, 8
ALL_TERMS = STRETCH | BEND | POISSON | SUBSTRATE
TERM_NAMES = {"stretching": STRETCH, "bending": BEND, "poisson": POISSON, "substrate": SUBSTRATE}

#: Column shift of neighbour k on odd rows relative to even rows.
_ODD_SHIFT = tuple(1 if dj != 0 else 0 for dj in DJ)


@functools.cache
def constants_type(real):
    """The film's constants as the kernels take them: k_s, k_b, k_nu, l0 of eq. 1 and the
    step's h = dtau / k_s."""
    return ti.types.struct(k_s=real, k_b=real, k_nu=real, l0=real, h=real)


def constants(real, params, h: float = 0.0):
    """:func:`constants_type` of ``params`` (a taichi_film.Params), with the step ``h``."""
    return constants_type(real)(k_s=params.k_s, k_b=params.k_b, k_nu=params.k_nu, l0=params.l0, h=h)


@functools.cache
def kernels(real) -> SimpleNamespace:
    """The film's kernels for the Taichi float type ``real`` (ti.f32 or ti.f64)."""
    vec3 = ti.types.vector(3, real)

    @ti.func
    def wrap(a, n):
        return ti.select(a < 0, a + n, ti.select(a >= n, a - n, a))

    @ti.func
    def neighbour(j, i, k: ti.template(), ny, nx):
        """Row and column of neighbour k of node (j, i), periodic."""
        jj = j
        if ti.static(DJ[k] != 0):
            jj = wrap(j + DJ[k], ny)
        ii = i + DI_EVEN[k]
        if ti.static(_ODD_SHIFT[k]):
            ii += j & 1
        if ti.static(DI_EVEN[k] != 0 or _ODD_SHIFT[k]):
            ii = wrap(ii, nx)
        return jj, ii

    @ti.func
    def bond_units(u: ti.template(), ref: ti.template(), j, i):
        """Bonds of node (j, i) as rows of a 6x5 matrix: unit vector a_k, length L_k, 1/L_k."""
        ny, nx = u.shape[0], u.shape[1]
        uc = u[j, i]
        A = ti.Matrix.zero(real, 6, 5)
        for k in ti.static(range(6)):
            jj, ii = neighbour(j, i, k, ny, nx)
            b = ref[k] + u[jj, ii] - uc
            length = ti.sqrt(b.dot(b))
            inv = ti.cast(1, real) / length
            for d in ti.static(range(3)):
                A[k, d] = b[d] * inv
            A[k, 3] = length
            A[k, 4] = inv
        return A

    @ti.func
    def row(A, k: ti.template()):
        return vec3(A[k, 0], A[k, 1], A[k, 2])

    @ti.func
    def node_gradient(A, k_s, k_b, k_nu, l0, terms: ti.template()):
        """G[k] = dH_c/db_k for the selected terms, as rows of a 6x3 matrix."""
        half = ti.cast(0.5, real)
        a = [row(A, k) for k in ti.static(range(6))]
        L = [A[k, 3] for k in ti.static(range(6))]
        inv = [A[k, 4] for k in ti.static(range(6))]
        G = ti.Matrix.zero(real, 6, 3)
        g = [vec3(0) for _ in ti.static(range(6))]
        if ti.static(terms & STRETCH):
            for k in ti.static(range(6)):
                g[k] += half * k_s * (L[k] - l0) * a[k]
        if ti.static(terms & BEND):
            for k in ti.static(range(3)):
                c = a[k].dot(a[k + 3])
                g[k] += k_b * inv[k] * (a[k + 3] - c * a[k])
                g[k + 3] += k_b * inv[k + 3] * (a[k] - c * a[k + 3])
        if ti.static(terms & POISSON):
            # c[k] = cos(a_k, a_{k+1}); bond k belongs to the pairs (k, k+1) and (k-1, k)
            c = [a[k].dot(a[(k + 1) % 6]) for k in ti.static(range(6))]
            for k in ti.static(range(6)):
                kp, km = ti.static((k + 1) % 6, (k + 5) % 6)
                g[k] += k_nu * inv[k] * ((c[k] - half) * (a[kp] - c[k] * a[k])
                                         + (c[km] - half) * (a[km] - c[km] * a[k]))
        for k in ti.static(range(6)):
            for d in ti.static(range(3)):
                G[k, d] = g[k][d]
        return G

    @ti.func
    def store_bond_gradients(u: ti.template(), ref: ti.template(), grad: ti.template(), j, i,
                             k_s, k_b, k_nu, l0, terms: ti.template()):
        A = bond_units(u, ref, j, i)
        G = node_gradient(A, k_s, k_b, k_nu, l0, terms)
        for k in ti.static(range(6)):
            grad[j, i, k] = row(G, k)

    fc_type = constants_type(real)

    @ti.kernel
    def bond_gradients(film: ti.template(), fc: fc_type, terms: ti.template()):
        """First pass: grad[j, i, k] = dH_(j,i) / db_k."""
        for j, i in film.u:
            store_bond_gradients(film.u, film.ref, film.grad, j, i, fc.k_s, fc.k_b, fc.k_nu, fc.l0, terms)

    @ti.func
    def film_force(grad: ti.template(), j, i):
        """Second pass, gather: F = sum_k G[c, k] - G[n_k(c), k+3]."""
        ny, nx = grad.shape[0], grad.shape[1]
        f = vec3(0)
        for k in ti.static(range(6)):
            jj, ii = neighbour(j, i, k, ny, nx)
            f += grad[j, i, k] - grad[jj, ii, ti.static((k + 3) % 6)]
        return f

    @ti.kernel
    def total_force(film: ti.template(), terms: ti.template()):
        """film.vec_scratch = -dH/du of the selected terms, before constraints (from the
        gradients of :func:`bond_gradients`)."""
        u, k_h = ti.static(film.u, film.k_h)
        for j, i in u:
            f = film_force(film.grad, j, i)
            if ti.static(terms & SUBSTRATE):
                if film.status[j, i] == ATTACHED:
                    f.x -= k_h[j, i] * u[j, i].x
                    f.y -= k_h[j, i] * u[j, i].y
            film.vec_scratch[j, i] = f

    @ti.kernel
    def node_energy(film: ti.template(), fc: fc_type, terms: ti.template()):
        """film.scratch[j, i] = H_(j,i) of eq. 1 for the selected terms, plus the substrate spring."""
        u, k_h = ti.static(film.u, film.k_h)
        k_s, k_b, k_nu, l0 = fc.k_s, fc.k_b, fc.k_nu, fc.l0
        for j, i in u:
            A = bond_units(u, film.ref, j, i)
            L = [A[k, 3] for k in ti.static(range(6))]
            half = ti.cast(0.5, real)
            e = ti.cast(0, real)
            if ti.static(terms & STRETCH):
                for k in ti.static(range(6)):
                    e += half * half * k_s * (L[k] - l0) ** 2
            if ti.static(terms & BEND):
                for k in ti.static(range(3)):
                    e += k_b * (row(A, k).dot(row(A, k + 3)) + ti.cast(1, real))
            if ti.static(terms & POISSON):
                for k in ti.static(range(6)):
                    c = row(A, k).dot(row(A, ti.static((k + 1) % 6)))
                    e += half * k_nu * (c - half) ** 2
            if ti.static(terms & SUBSTRATE):
                if film.status[j, i] == ATTACHED:
                    uc = u[j, i]
                    e += half * k_h[j, i] * (uc.x * uc.x + uc.y * uc.y)
            film.scratch[j, i] = e

    return SimpleNamespace(bond_gradients=bond_gradients, total_force=total_force,
                           node_energy=node_energy, store_bond_gradients=store_bond_gradients,
                           film_force=film_force)
