"""The fields of an interface law's per-node state (taichi_film.model.laws), by name: on the
film's nodes (FieldSet.law_fields) and, as vectors of lanes, on the lane step's cells
(LaneFields.law_fields)."""
from .backend import ti

__all__ = ["LawFields"]


class LawFields:
    """An interface law's per-node state, in a tree of its own: one field per name, of
    ``shape`` (as attributes; the cohesive law's: damage, k_h0, dissipated, scale), and
    ``packed``, the fields in the order of ``names``.  ``lanes``: vectors of that many lanes
    (the lane step's mirror, taichi_film.model.lanes), else one number a node."""

    def __init__(self, shape: tuple, real, names: tuple[str, ...], lanes: int | None = None):
        fb = ti.FieldsBuilder()
        self.names = names
        self.packed = tuple(ti.field(real) if lanes is None else ti.Vector.field(lanes, real) for _ in names)
        for name, field in zip(names, self.packed):
            setattr(self, name, field)
            fb.dense(ti.ij, shape).place(field)
        self._tree = fb.finalize()

    def destroy(self) -> None:
        self._tree.destroy()
