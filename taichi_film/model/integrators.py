r"""Time stepping of the overdamped dynamics (paper eq. 4) and its stability limit.

Eq. 4 in the paper's time ``tau = lambda k_s t`` reads ``du/dtau = -(1/k_s) dH/du``.
The step of :class:`~taichi_film.Simulation` is first order (explicit Euler) in the
film forces, with two ways to treat the substrate spring of attached nodes:

* ``"semi-implicit"`` (default): ``u_xy <- (u_xy + h F_film,xy) / (1 + h k_h)``,
  ``h = dtau/k_s``, the exact proximal step of the linear spring.  Its stability
  does not depend on k_h, so the paper's dtau = 0.3 is stable for k_h = k_s.
* ``"explicit"``: ``u_xy <- u_xy + h (F_film,xy - k_h u_xy)``, the paper's literal
  scheme, stable only while ``dtau < 2 k_s / (rate + k_h)``.

Stability estimate.  Explicit Euler on a gradient flow is stable (and lowers the
energy every step) while ``dtau < 2 k_s / lambda_max``, with ``lambda_max`` the
largest eigenvalue of the Hessian.  For the flat film (the largest rates are those
of the flat lattice; compression only lowers them) the spectrum measured from the
Hessian of the energy (tests/test_integrators.py repeats the measurement) is, with
``k_b' = k_b / l0^2`` and ``k_nu' = k_nu / l0^2``:

* in-plane: ``max(6 k_s + 8 k_b', 2 k_s + 24 k_b') + 9 k_nu'`` (exact for
  ``k_nu' <= 1/2`` and ``k_b' <= k_s/4``; elsewhere the bound ``10.07 |k_nu'|`` of the
  Poisson term alone is used instead of ``9 k_nu'``: with ``k_b' > k_s/4`` the
  sum is not additive, and ``+ 9 k_nu'`` fell 0.6-3.6 % short of the spectrum, e.g.
  at k_b = 0.26-0.3, k_nu = 0.1-0.5), plus ``k_h`` on attached nodes when the spring
  is explicit;
* out of plane: ``32 k_b'``.

For the paper's k_b = 0.05 that is 6.4 in-plane: dtau = 0.3 is stable with the
semi-implicit spring for any k_h, and explicitly only for k_h < 0.27 k_s.  The
Poisson term is never implicit: for nu = 0 (k_nu = 2/9) the limit is dtau < 0.238.
"""
import functools
from types import SimpleNamespace

from .film import constants_type as film_constants, kernels as film_kernels
from .backend import ti
from .lattice import ATTACHED, CLAMPED
from .params import Params

__all__ = ["SCHEMES", "max_rate", "stable_dtau", "check_time_step", "node_step", "fire_kernels", "SERIAL_NODES"]

#: On the CPU, lattices up to this many nodes step in one serial kernel launch per batch of steps
#: (on a GPU a serial loop would run on one GPU thread, so there the two parallel passes are used):
#: a kernel launch costs ~60-100 us of Python here, and one thread without launches
#: beats two threads with two launches per step up to ~1e4 nodes (measured: the
#: 24 x 200 stripe at 16.6 against 10.8 M node-steps/s in f32).
SERIAL_NODES = 8192

SCHEMES = ("semi-implicit", "explicit")


@functools.cache
def node_step(real, attached, terms: int, normal=None) -> SimpleNamespace:
    """The per-node step under an interface law: ``attached(film, state, j, i, f, h) -> free``
    is the law's move of an attached node (taichi_film.model.laws).  ``update(film, state,
    fc)`` is the second pass of one step in parallel over nodes (the first is
    ``film.kernels(real).bond_gradients``); ``serial(n, film, state, fc)`` runs ``n`` whole
    steps in one launch on one thread,
    for small lattices, where the launch costs more than the arithmetic.  ``film``: the
    simulation's FieldSet, ``state`` the law's fields, ``fc`` film.constants_type.
    ``normal``: the substrate's key (taichi_film.model.substrate): on a half-space the wall
    under a detached node is the surface's height there (``state.sub_height``), else z = 0."""
    fk = film_kernels(real)
    fc_type = film_constants(real)

    @ti.func
    def update_node(film: ti.template(), state: ti.template(), j, i, h):
        """One step of eq. 4 for node (j, i), ``du/dtau = F/k_s``, ``h = dtau/k_s``: an
        attached node moves under the law (or detaches now, and moves as a detached node:
        ``free``); detached nodes move freely above the hard wall z >= 0; clamped nodes never
        move."""
        s = film.status[j, i]
        if s != CLAMPED:
            f = fk.film_force(film.grad, j, i)
            free = 1
            if s == ATTACHED:
                free = attached(film, state, j, i, f, h)
            if free == 1:
                un = film.u[j, i]
                un += h * f
                if ti.static(normal == "half_space"):
                    un.z = ti.max(un.z, state.sub_height[j, i])
                else:
                    un.z = ti.max(un.z, ti.cast(0, real))
                film.u[j, i] = un

    @ti.kernel
    def update(film: ti.template(), state: ti.template(), fc: fc_type):
        """The second pass of one step, in parallel over nodes."""
        for j, i in film.u:
            update_node(film, state, j, i, fc.h)

    @ti.kernel
    def serial(n: ti.i32, film: ti.template(), state: ti.template(), fc: fc_type):
        """``n`` whole steps in one launch, on one thread.  Same per-node operations."""
        ny, nx = film.u.shape[0], film.u.shape[1]
        ti.loop_config(serialize=True)
        for _ in range(n):
            for j, i in ti.ndrange(ny, nx):
                fk.store_bond_gradients(film.u, film.ref, film.grad, j, i, fc.k_s, fc.k_b, fc.k_nu, fc.l0, terms)
            for j, i in ti.ndrange(ny, nx):
                update_node(film, state, j, i, fc.h)

    return SimpleNamespace(update=update, serial=serial)


@functools.cache
def fire_kernels(real) -> SimpleNamespace:
    """FIRE's kernel ``fire_serial(n, film, fc, ftol, dt_max, terms, winkler)`` for the float type
    ``real`` (``winkler``: attached nodes' heights held by the spring ``film.k_z``, not at 0)."""
    fk = film_kernels(real)
    fc_type = film_constants(real)

    @ti.func
    def constrained_force(u: ti.template(), grad: ti.template(), status: ti.template(), k_h: ti.template(), k_z,
                          j, i, winkler: ti.template()):
        """Film force plus substrate spring, with the constrained components removed:
        none for clamped nodes, no z for attached ones (on a Winkler foundation: its spring),
        no downward z at the wall."""
        f = ti.Vector.zero(real, 3)
        s = status[j, i]
        if s != CLAMPED:
            f = fk.film_force(grad, j, i)
            if s == ATTACHED:
                f.x -= k_h[j, i] * u[j, i].x
                f.y -= k_h[j, i] * u[j, i].y
                if ti.static(winkler):
                    f.z -= k_z * u[j, i].z
                else:
                    f.z = ti.cast(0, real)
            elif u[j, i].z <= 0 and f.z < 0:
                f.z = ti.cast(0, real)
        return f

    @ti.kernel
    def fire_serial(n: ti.i32, film: ti.template(), fc: fc_type, ftol: real, dt_max: real,
                    terms: ti.template(), winkler: ti.template()) -> ti.i32:
        """Up to ``n`` FIRE iterations (Bitzek et al., PRL 97, 170201, 2006; unit masses,
        semi-implicit Euler) in one launch, on one thread, so that the global sums are
        taken in a fixed order.  ``film.fire`` holds (dt, alpha, steps with P > 0, largest
        force), ``film.velocity`` the velocities; returns the iterations done (fewer than n
        once the largest constrained force is below ftol)."""
        u, grad, status, k_h, v, force, state = ti.static(film.u, film.grad, film.status, film.k_h, film.velocity,
                                                          film.vec_scratch, film.fire)
        ny, nx = u.shape[0], u.shape[1]
        zero = ti.cast(0, real)
        k_z = film.k_z[None]
        done = 0
        ti.loop_config(serialize=True)
        for _ in range(n):
            for j, i in ti.ndrange(ny, nx):
                fk.store_bond_gradients(u, film.ref, grad, j, i, fc.k_s, fc.k_b, fc.k_nu, fc.l0, terms)
            P, F2, V2, fmax = zero, zero, zero, zero
            for j, i in ti.ndrange(ny, nx):
                f = constrained_force(u, grad, status, k_h, k_z, j, i, winkler)
                force[j, i] = f
                P += f.dot(v[j, i])
                F2 += f.dot(f)
                V2 += v[j, i].dot(v[j, i])
                fmax = ti.max(fmax, f.norm())
            state[3] = fmax
            if fmax < ftol:
                break
            dt, alpha, npos = state[0], state[1], state[2]
            mix = zero
            if P > 0:
                npos += 1
                mix = alpha * ti.sqrt(V2 / F2)
                if npos > 5:
                    dt = ti.min(dt * ti.cast(1.1, real), dt_max)
                    alpha *= ti.cast(0.99, real)
            else:
                npos = zero
                dt *= ti.cast(0.5, real)
                alpha = ti.cast(0.1, real)
            for j, i in ti.ndrange(ny, nx):
                f = force[j, i]
                vel = v[j, i]
                if P > 0:
                    vel = (ti.cast(1, real) - alpha) * vel + mix * f
                else:
                    vel = ti.Vector.zero(real, 3)
                vel += dt * f
                un = u[j, i] + dt * vel
                s = status[j, i]
                if s == CLAMPED:
                    un = u[j, i]
                    vel = ti.Vector.zero(real, 3)
                elif s == ATTACHED:
                    if ti.static(not winkler):
                        un.z = zero
                        vel.z = zero
                elif un.z < 0:
                    un.z = zero
                    vel.z = zero
                u[j, i] = un
                v[j, i] = vel
            state[0], state[1], state[2] = dt, alpha, npos
            done += 1
        return done

    return SimpleNamespace(fire_serial=fire_serial)


def _check_scheme(scheme: str) -> None:
    if scheme not in SCHEMES:
        raise ValueError(f"scheme={scheme!r} is not known; allowed: {', '.join(SCHEMES)}")


def max_rate(params: Params, scheme: str = "semi-implicit") -> float:
    """The estimated largest relaxation rate (Hessian eigenvalue, energy/length^2)
    that the explicit part of the step sees."""
    _check_scheme(scheme)
    p = params
    kb = p.k_b / p.l0 ** 2
    knu = p.k_nu / p.l0 ** 2
    stretch_bend = max(6.0 * p.k_s + 8.0 * kb, 2.0 * p.k_s + 24.0 * kb)
    poisson = 9.0 * knu if knu <= 0.5 and kb <= 0.25 * p.k_s else 10.07 * abs(knu)
    in_plane = stretch_bend + poisson
    if scheme == "explicit":
        in_plane += p.k_h
    return max(in_plane, 32.0 * kb)


def stable_dtau(params: Params, scheme: str = "semi-implicit") -> float:
    """The largest stable step, ``2 k_s / max_rate``: any dtau below it is stable."""
    return 2.0 * params.k_s / max_rate(params, scheme)


def check_time_step(params: Params, scheme: str = "semi-implicit") -> None:
    """Raise ValueError if ``params.dtau`` is not below the stability estimate."""
    limit = stable_dtau(params, scheme)
    if not params.dtau < limit:
        hint = "" if scheme == "semi-implicit" or params.k_h == 0 else \
            f" (scheme='semi-implicit' allows up to {stable_dtau(params):.4g})"
        raise ValueError(
            f"dtau={params.dtau!r} is out of range: the {scheme} step is stable only for "
            f"dtau < {limit:.4g} with k_s={params.k_s:g}, k_b={params.k_b:g}, "
            f"k_nu={params.k_nu:g}, k_h={params.k_h:g}{hint}")
