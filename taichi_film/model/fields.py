"""The Taichi fields of one simulation, and a pool that reuses them.

Taichi compiles a kernel anew for every new field it is given (about 1.5 s for the
film's kernels), and taichi 1.7.4 crashes after some 500 SNode trees.  A closed
(or garbage-collected) simulation therefore hands its fields back to a small pool,
and the next simulation of the same lattice size and precision takes them, with
its kernels already compiled.  Sweeps and test suites build simulation after
simulation at the cost of one.
"""
from __future__ import annotations

from collections import OrderedDict

from . import backend
from .backend import ti
from .law_fields import LawFields

__all__ = ["FieldSet", "acquire", "release", "clear_pool"]

#: Idle field sets kept for reuse (the least recently used beyond are destroyed).
POOL_SIZE = 4


class FieldSet:
    """All fields of a film of ny x nx nodes in one SNode tree, each field in its own
    dense block (structure of arrays: a kernel that reads only u streams 12 bytes per
    node instead of the 60 of a node's whole record; 7 % faster step at 300^2 than one
    block holding them all).

    u        (ny, nx) vec3   displacement of each node from its anchor
    anchor   (ny, nx) vec2   anchor position on the substrate
    status   (ny, nx) i8     DETACHED / ATTACHED / CLAMPED
    k_h      (ny, nx)        substrate spring per node (0 when not attached)
    f_max    (ny, nx)        detachment threshold per node
    grad     (ny, nx, 6) vec3  dH_c/db_k, the first pass of the force gather
    ref      (6,) vec3       reference bond vectors l0^s e_k (with a box strain)
    scratch, vec_scratch     per-node outputs of energy and force kernels
    velocity (ny, nx) vec3   FIRE's velocities
    fire (4,)                FIRE's time step, mixing, steps with P > 0, largest force
    detached ()  i32         nodes detached since the counter was reset
    k_z      ()              the substrate's normal spring (taichi_film.model.substrate; 0: rigid)
    An interface law's state is a tree of its own, made on first use (:meth:`law_fields`),
    so that a threshold run carries none of it.  The step kernels take the whole set
    (``ti.template()``) and read its fields by name.
    """

    def __init__(self, ny: int, nx: int, precision: str):
        real = backend.real_type(precision)
        self.key = (ny, nx, precision, backend.generation)
        fb = ti.FieldsBuilder()
        self.u = ti.Vector.field(3, real)
        self.grad = ti.Vector.field(3, real)
        self.ref = ti.Vector.field(3, real)
        self.status = ti.field(ti.i8)
        self.k_h = ti.field(real)
        self.f_max = ti.field(real)
        self.anchor = ti.Vector.field(2, real)
        self.scratch = ti.field(real)
        self.vec_scratch = ti.Vector.field(3, real)
        self.velocity = ti.Vector.field(3, real)
        self.fire = ti.field(real)
        self.detached = ti.field(ti.i32)
        self.k_z = ti.field(real)
        for field in (self.u, self.status, self.k_h, self.f_max, self.anchor, self.scratch,
                      self.vec_scratch, self.velocity):
            fb.dense(ti.ij, (ny, nx)).place(field)
        fb.dense(ti.i, 4).place(self.fire)
        fb.dense(ti.ijk, (ny, nx, 6)).place(self.grad)
        fb.dense(ti.i, 6).place(self.ref)
        fb.place(self.detached, self.k_z)
        self._tree = fb.finalize()
        self._real = real
        self._lanes = {}
        self._law = {}

    def lanes(self, lanes: int):
        """The lane-packed mirror of the evolving fields (taichi_film.model.lanes), made once per lane count."""
        if lanes not in self._lanes:
            from .lanes import LaneFields

            ny, nx = self.key[0], self.key[1]
            self._lanes[lanes] = LaneFields(ny, nx, lanes, self._real)
        return self._lanes[lanes]

    def law_fields(self, names: tuple[str, ...], constants: tuple[str, ...] = ()) -> "LawFields":
        """An interface law's per-node fields ``names`` and its ``constants`` (0-D) for this
        lattice (taichi_film.model.laws), made once, in a tree of their own."""
        if (names, constants) not in self._law:
            from .resources import LAW_BYTES_PER_FIELD, check_fits

            ny, nx, precision = self.key[:3]
            check_fits(f"the interface law's fields of a {nx} x {ny} lattice in {precision}", nx * ny,
                       LAW_BYTES_PER_FIELD[precision] * len(names), hint="choose a smaller lattice")
            self._law[names, constants] = LawFields((ny, nx), self._real, names, constants=constants)
        return self._law[names, constants]

    def destroy(self) -> None:
        if self._tree is not None and self.key[3] == backend.generation:
            self._tree.destroy()
            for lanes in self._lanes.values():
                lanes.destroy()
            for law in self._law.values():
                law.destroy()
        self._tree = None
        self._lanes = {}
        self._law = {}


_pool: "OrderedDict[int, FieldSet]" = OrderedDict()


def acquire(ny: int, nx: int, precision: str) -> FieldSet:
    """Fields for a new simulation: an idle set of the same size if there is one, the one
    released last (Taichi compiles a kernel once per set of fields it is given, so simulations
    made and closed one after another keep reusing one set and its compiled kernels; the
    oldest-first order made them take the sets in turn, compiling each kernel for each)."""
    key = (ny, nx, precision, backend.generation)
    for ident, fields in reversed(_pool.items()):
        if fields.key == key:
            del _pool[ident]
            return fields
    from .resources import SIMULATION_BYTES_PER_NODE, check_fits

    check_fits(f"a {nx} x {ny} lattice in {precision}", nx * ny, SIMULATION_BYTES_PER_NODE[precision],
               hint="choose a smaller lattice")
    return FieldSet(ny, nx, precision)


def release(fields: FieldSet) -> None:
    """Give the fields of a closed simulation back to the pool."""
    if fields.key[3] != backend.generation:
        return  # Taichi was re-initialised: these fields are gone already
    _pool[id(fields)] = fields
    while len(_pool) > POOL_SIZE:
        _, oldest = _pool.popitem(last=False)
        oldest.destroy()


def clear_pool() -> None:
    """Destroy every idle field set."""
    while _pool:
        _, fields = _pool.popitem()
        fields.destroy()
