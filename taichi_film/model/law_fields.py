"""The fields of an interface law's per-node state (taichi_film.model.laws), by name: on the
film's nodes (FieldSet.law_fields) and, as vectors of lanes, on the lane step's cells
(LaneFields.law_fields)."""
from .backend import ti

__all__ = ["LawFields", "Constants"]


class Constants:
    """An interface law's constants as 0-D fields, one attribute per name (``write`` sets them)."""

    def __init__(self, names: tuple[str, ...], real):
        self.names = names
        for name in names:
            setattr(self, name, ti.field(real))

    def fields(self) -> list:
        return [getattr(self, name) for name in self.names]

    def write(self, values: dict) -> None:
        for name in self.names:
            getattr(self, name)[None] = values[name]


class LawFields:
    """An interface law's per-node state, in a tree of its own: one field per name, of
    ``shape`` (as attributes; the cohesive law's: damage, k_h0, dissipated, scale), and
    ``packed``, the fields in the order of ``names``; its ``constants`` (:class:`Constants`
    of ``constants``, or another LawFields' to share them).  ``lanes``: vectors of that many
    lanes (the lane step's mirror, taichi_film.model.lanes), else one number a node."""

    def __init__(self, shape: tuple, real, names: tuple[str, ...], lanes: int | None = None,
                 constants: "tuple[str, ...] | Constants" = ()):
        fb = ti.FieldsBuilder()
        self.names = names
        self.packed = tuple(ti.field(real) if lanes is None else ti.Vector.field(lanes, real) for _ in names)
        for name, field in zip(names, self.packed):
            setattr(self, name, field)
            fb.dense(ti.ij, shape).place(field)
        if isinstance(constants, Constants):
            self.constants = constants
        else:
            self.constants = Constants(tuple(constants), real)
            if constants:
                fb.place(*self.constants.fields())
        self._tree = fb.finalize()

    def destroy(self) -> None:
        self._tree.destroy()
