"""The substrate: where the film's nodes are anchored, and how it responds.

:class:`RigidSubstrate` is the paper's (Sec. I): a triangular lattice of constant
``l0 (1 - eps)`` (the mismatch strain eps), rigid out of plane and in plane; its in-plane
elasticity is the per-node spring k_h between a node and its anchor, which the interface
law holds (taichi_film.model.laws).  A substrate owns the anchors, the periodic box and the
film's reference bonds (which follow the box), and changes of eps in a run.

The seam for a compliant substrate: ``Simulation.substrate`` is the one object that places
the film.  A substrate whose surface moves under the film locally (a Winkler foundation: a
normal spring beside k_h) becomes a compile-time branch of the laws' node and lane updates,
keyed as the laws' are; one whose response is non-local (an elastic half-space, solved in
Fourier space) is a force computed between launches of the local step, beside it, as a
long-range solver sits beside pair forces.  The rigid substrate needs neither, so the step
knows nothing of it today.
"""
from dataclasses import dataclass

import numpy as np

from .lattice import bond_directions, box_size, reference_positions

__all__ = ["RigidSubstrate", "RIGID"]


@dataclass(frozen=True)
class RigidSubstrate:
    """The paper's rigid substrate (module docstring)."""

    def place(self, fields, nx: int, ny: int, spacing: float, strain: np.ndarray, np_real) -> tuple:
        """Anchor a film of nx x ny nodes on the substrate of lattice constant ``spacing``
        under the box strain: writes the anchors and the reference bond vectors (the step
        reads only the latter) into ``fields``; returns (box, anchors (nodes, 2))."""
        box = tuple(np.array(box_size(nx, ny, spacing)) * (1 + np.diag(strain)))
        anchors = reference_positions(nx, ny, spacing)
        ref = np.zeros((6, 3))
        ref[:, :2] = spacing * bond_directions() @ (np.eye(2) + strain).T
        fields.ref.from_numpy(ref.astype(np_real))
        fields.anchor.from_numpy(anchors.reshape(ny, nx, 2).astype(np_real))
        return box, anchors


#: the rigid substrate (it has no constants: one value serves every simulation)
RIGID = RigidSubstrate()
