"""Simulation's arguments checked: each refusal names the argument, its value and what is allowed."""
import math

import numpy as np

from . import backend
from .film import ALL_TERMS, TERM_NAMES
from .integrators import SCHEMES
from .lattice import ATTACHED, PeriodicBox, Stripe
from .params import Params
from .stepping import LAYOUTS

__all__ = ["checked_arguments", "terms_mask", "node_mask", "per_node", "first_bad"]


def checked_arguments(params, geometry, precision, scheme, box_strain, check_every, layout, rest_delta,
                      strained_substrate: bool = False):
    """Refuse what Simulation cannot run, naming the argument; (box strain, initial status).
    ``strained_substrate``: a box strain may strain the substrate under attached nodes (a
    Winkler foundation: an anisotropic mismatch, eps plus the box strain)."""
    if not isinstance(params, Params):
        raise TypeError(f"params must be a taichi_film.Params, not {type(params).__name__}")
    if not isinstance(geometry, (PeriodicBox, Stripe)):
        raise TypeError(f"geometry must be a PeriodicBox or a Stripe, not {type(geometry).__name__}")
    if scheme not in SCHEMES:
        raise ValueError(f"scheme={scheme!r} is not known; allowed: {', '.join(SCHEMES)}")
    if precision is not None:
        backend.check_precision(precision)
    if isinstance(check_every, bool) or not isinstance(check_every, int) or check_every < 1:
        raise ValueError(f"check_every={check_every!r} is out of range: a positive integer")
    status = geometry.initial_status()
    strain = np.zeros((2, 2)) if box_strain is None else np.asarray(box_strain, dtype=float)
    if strain.shape != (2, 2) or not np.all(np.isfinite(strain)):
        raise ValueError(f"box_strain={box_strain!r} must be a finite 2x2 matrix")
    if np.any(strain) and np.any(status == ATTACHED) and not strained_substrate:
        raise ValueError("box_strain is only allowed for geometries with no attached nodes "
                         "(the anchors would not follow the strained box)")
    if layout not in LAYOUTS:  # before Taichi starts (the engine's choose_layout decides the rest)
        raise ValueError(f"layout={layout!r} is not known; allowed: {', '.join(LAYOUTS)}")
    if rest_delta is not None and (isinstance(rest_delta, bool) or not isinstance(rest_delta, (int, float))
                                   or not math.isfinite(rest_delta) or rest_delta < 0):
        raise ValueError(f"rest_delta={rest_delta!r} is out of range: None or a finite number >= 0 (l0)")
    return strain, status


def terms_mask(terms) -> int:
    if terms is None:
        return ALL_TERMS
    if isinstance(terms, str):
        terms = (terms,)
    mask = 0
    for name in terms:
        if name not in TERM_NAMES:
            raise ValueError(f"terms={name!r} is not a term of the energy; allowed: {', '.join(TERM_NAMES)}")
        mask |= TERM_NAMES[name]
    return mask


def node_mask(mask, nodes: int, name: str = "mask") -> np.ndarray:
    """``mask`` as a boolean array (nodes,): booleans, or integers 0 and 1 only."""
    a = np.asarray(mask)
    if a.shape != (nodes,):
        raise ValueError(f"{name} of shape {a.shape} does not fit: expected ({nodes},)")
    if a.dtype == bool:
        return a
    if np.issubdtype(a.dtype, np.integer) and np.all((a == 0) | (a == 1)):
        return a.astype(bool)
    raise ValueError(f"{name} must be boolean (or integers 0 and 1), not {a.dtype} values such as {a.ravel()[0]!r}")


def per_node(value, nodes: int, name: str) -> np.ndarray:
    """A scalar or an array (nodes,) of real numbers, as float64 (nodes,)."""
    a = np.asarray(value)
    if a.dtype == bool or not (np.issubdtype(a.dtype, np.integer) or np.issubdtype(a.dtype, np.floating)):
        raise ValueError(f"{name} must be a real number or an array of them, not {a.dtype}")
    if a.shape not in ((), (nodes,)):
        raise ValueError(f"{name} of shape {a.shape} does not fit: a scalar or shape ({nodes},)")
    return np.broadcast_to(a.astype(np.float64), (nodes,))


def first_bad(value, values: np.ndarray, bad: np.ndarray) -> str:
    """The offending value as the user gave it: the scalar, or an array's first bad node."""
    if np.ndim(value) == 0:
        return repr(value)
    i = int(np.flatnonzero(bad)[0])
    return f"{float(values[i])!r} at node {i} ({int(np.count_nonzero(bad))} such nodes)"
