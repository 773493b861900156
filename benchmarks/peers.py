"""Two peers of taichi_film's step, the same model and the same gather algorithm, for
the benchmark only (not part of the package): vectorised NumPy, and Numba ``prange``.

Both take the state as arrays, node index j*nx + i: displacements ``u`` (N, 3),
``status`` (N,) int8, ``k_h`` and ``f_max`` (N,), the neighbour table ``nbr`` (N, 6)
and the reference bonds ``ref`` (6, 3).  One step: bond gradients G (N, 6, 3) of each
node's energy; force F_c = sum_k G[c, k] - G[nbr_k(c), k+3]; detachment above f_max;
the semi-implicit substrate spring; the hard wall z >= 0; clamped nodes fixed.
"""
import numpy as np

DETACHED, ATTACHED, CLAMPED = 0, 1, 2
OPPOSITE = np.array([3, 4, 5, 0, 1, 2])


# ----------------------------------------------------------------------------- NumPy
def numpy_bond_gradients(u, nbr, ref, k_s, k_b, k_nu, l0):
    b = ref[None] + u[nbr] - u[:, None]
    L = np.sqrt(np.einsum("nkd,nkd->nk", b, b))
    inv = 1.0 / L
    a = b * inv[..., None]
    g = (0.5 * k_s * (L - l0))[..., None] * a
    if k_b:
        c = np.einsum("nkd,nkd->nk", a[:, :3], a[:, 3:])[..., None]
        g[:, :3] += k_b * inv[:, :3, None] * (a[:, 3:] - c * a[:, :3])
        g[:, 3:] += k_b * inv[:, 3:, None] * (a[:, :3] - c * a[:, 3:])
    if k_nu:
        ap, am = np.roll(a, -1, axis=1), np.roll(a, 1, axis=1)
        c = np.einsum("nkd,nkd->nk", a, ap)
        cm = np.roll(c, 1, axis=1)
        g += k_nu * inv[..., None] * ((c - 0.5)[..., None] * (ap - c[..., None] * a)
                                      + (cm - 0.5)[..., None] * (am - cm[..., None] * a))
    return g


def numpy_film_force(g, nbr):
    return g.sum(axis=1) - g[nbr, OPPOSITE[None, :]].sum(axis=1)


def numpy_step(u, status, k_h, f_max, nbr, ref, k_s, k_b, k_nu, l0, dtau):
    f = numpy_film_force(numpy_bond_gradients(u, nbr, ref, k_s, k_b, k_nu, l0), nbr)
    h = dtau / k_s
    detach = (status == ATTACHED) & (f[:, 2] > f_max)
    status[detach] = DETACHED
    k_h[detach] = 0.0
    att = status == ATTACHED
    free = status == DETACHED
    u[att, :2] = (u[att, :2] + h * f[att, :2]) / (1.0 + h * k_h[att, None])
    u[att, 2] = 0.0
    u[free] += h * f[free]
    u[free, 2] = np.maximum(u[free, 2], 0.0)
    return int(detach.sum())


# ----------------------------------------------------------------------------- Numba
def numba_kernels():
    """Compile the Numba peer (import here: numba is a benchmark-only extra)."""
    import numba
    from numba import njit, prange

    @njit(parallel=True, fastmath=True, cache=True)
    def bond_gradients(u, nbr, ref, g, k_s, k_b, k_nu, l0, units, lengths, zero, half, one):
        # units (n, 6, 3) and lengths (n, 6, 2) are preallocated scratch: an array
        # allocated per node inside prange costs more than the arithmetic.  zero, half and
        # one come in the arrays' dtype: a Python float literal would promote f32 to f64
        n = u.shape[0]
        for c in prange(n):
            a = units[c]
            L = lengths[c, :, 0]
            inv = lengths[c, :, 1]
            for k in range(6):
                m = nbr[c, k]
                s = zero
                for d in range(3):
                    bd = ref[k, d] + u[m, d] - u[c, d]
                    a[k, d] = bd
                    s += bd * bd
                L[k] = np.sqrt(s)
                inv[k] = one / L[k]
                for d in range(3):
                    a[k, d] *= inv[k]
            for k in range(6):
                w = half * k_s * (L[k] - l0)
                for d in range(3):
                    g[c, k, d] = w * a[k, d]
            for k in range(3):
                cos = a[k, 0] * a[k + 3, 0] + a[k, 1] * a[k + 3, 1] + a[k, 2] * a[k + 3, 2]
                for d in range(3):
                    g[c, k, d] += k_b * inv[k] * (a[k + 3, d] - cos * a[k, d])
                    g[c, k + 3, d] += k_b * inv[k + 3] * (a[k, d] - cos * a[k + 3, d])
            if k_nu != zero:
                for k in range(6):
                    kp = (k + 1) % 6
                    cos = a[k, 0] * a[kp, 0] + a[k, 1] * a[kp, 1] + a[k, 2] * a[kp, 2]
                    w = k_nu * (cos - half)
                    for d in range(3):
                        g[c, k, d] += w * inv[k] * (a[kp, d] - cos * a[k, d])
                        g[c, kp, d] += w * inv[kp] * (a[k, d] - cos * a[kp, d])

    @njit(parallel=True, fastmath=True, cache=True)
    def update(u, g, nbr, status, k_h, f_max, h, detached, zero, one):
        n = u.shape[0]
        for c in prange(n):
            if status[c] == CLAMPED:
                continue
            f0 = zero
            f1 = zero
            f2 = zero
            for k in range(6):
                m = nbr[c, k]
                o = (k + 3) % 6
                f0 += g[c, k, 0] - g[m, o, 0]
                f1 += g[c, k, 1] - g[m, o, 1]
                f2 += g[c, k, 2] - g[m, o, 2]
            s = status[c]
            if s == ATTACHED and f2 > f_max[c]:
                s = DETACHED
                status[c] = DETACHED
                k_h[c] = zero
                detached[c] = 1
            if s == ATTACHED:
                u[c, 0] = (u[c, 0] + h * f0) / (one + h * k_h[c])
                u[c, 1] = (u[c, 1] + h * f1) / (one + h * k_h[c])
                u[c, 2] = zero
            else:
                u[c, 0] += h * f0
                u[c, 1] += h * f1
                u[c, 2] = max(u[c, 2] + h * f2, zero)

    @njit(parallel=True, fastmath=True, cache=True)
    def film_force(g, nbr, out, zero):
        for c in prange(g.shape[0]):
            for d in range(3):
                s = zero
                for k in range(6):
                    s += g[c, k, d] - g[nbr[c, k], (k + 3) % 6, d]
                out[c, d] = s

    return numba, bond_gradients, update, film_force


class NumbaStepper:
    def __init__(self, u, status, k_h, f_max, nbr, ref, k_s, k_b, k_nu, l0, dtau):
        self.numba, self._grad, self._update, self._force = numba_kernels()
        self.u, self.status, self.k_h, self.f_max = u, status, k_h, f_max
        self.nbr, self.ref = nbr, ref.astype(u.dtype)
        dt = u.dtype.type
        self.k = (dt(k_s), dt(k_b), dt(k_nu), dt(l0))
        self.h = dt(dtau / k_s)
        self.g = np.zeros((u.shape[0], 6, 3), dtype=u.dtype)
        self.units = np.zeros((u.shape[0], 6, 3), dtype=u.dtype)
        self.lengths = np.zeros((u.shape[0], 6, 2), dtype=u.dtype)
        self.detached = np.zeros(u.shape[0], dtype=np.int8)
        self.consts = (dt(0), dt(0.5), dt(1))

    def forces(self):
        self._grad(self.u, self.nbr, self.ref, self.g, *self.k, self.units, self.lengths, *self.consts)
        out = np.zeros_like(self.u)
        self._force(self.g, self.nbr, out, self.consts[0])
        return out

    def step(self, n=1):
        for _ in range(n):
            self._grad(self.u, self.nbr, self.ref, self.g, *self.k, self.units, self.lengths, *self.consts)
            self._update(self.u, self.g, self.nbr, self.status, self.k_h, self.f_max, self.h, self.detached,
                         self.consts[0], self.consts[2])
