"""The stepping engine: which layout steps a run, and the step itself in that layout.

One decision, made here and asked for by every caller (:func:`choose_layout`): the film
steps node by node (one serial launch per batch on the CPU for small lattices, two
parallel passes elsewhere), or in lanes of L nodes of a row packed into SIMD vectors
(:mod:`taichi_film.model.lanes`), strided across the row or as consecutive tiles, and
with or without skipping the film at rest.  :class:`Engine` holds what that needs: the
compiled kernels (keyed on the float type, the layout, the energy's terms and the
interface law's update, itself keyed on what its code depends on), the law's fields, the
bands, the rest flags and their bookkeeping.  The interface law (taichi_film.model.laws)
is one object whose update the kernels call.  The step is a gather: bitwise the same for any thread count and any bands.
"""
import time
from dataclasses import dataclass

import numpy as np

from . import backend
from .film import constants_type as film_constants
from .film import kernels as film_kernels
from .integrators import SERIAL_NODES, node_step
from .lanes import BANDS, LANE_WIDTHS, band_edges, lane_step, lane_transfer, lane_width, run_type, tiling

__all__ = ["LAYOUTS", "Layout", "choose_layout", "run_layout", "Engine", "LAUNCH_NODE_STEPS", "REST_DELTA"]

#: Values of Simulation's ``layout``.
LAYOUTS = ("auto", "lanes", "tiles", "nodes")

#: Node-steps per launch of the lane step at most (~0.3 s on 2 cores), so that Ctrl-C
#: is heard between launches on a large lattice.
LAUNCH_NODE_STEPS = 1 << 25

#: The rest tolerance of the delamination runs (scenes, the regime map; l0 per step, see
#: Simulation's rest_delta): measured by ``python benchmarks/active_tiles.py compare``
#: (docs/speed.md, "Skipping the film at rest").
REST_DELTA = 3e-7


@dataclass(frozen=True)
class Layout:
    """How a run steps: ``lanes`` L (None: node by node), ``tiled`` (consecutive lanes),
    ``skipping`` the film at rest (lanes only) and, node by node, ``serial`` (one launch per
    batch of steps on one thread: the CPU, lattices of up to SERIAL_NODES nodes)."""

    lanes: int | None
    tiled: bool
    skipping: bool
    serial: bool


def choose_layout(layout: str, nx: int, ny: int, precision: str, arch: str, rest_delta) -> Layout:
    """The layout of Simulation's ``layout`` argument.  ``"auto"`` keeps lattices of up to
    SERIAL_NODES nodes on the per-node serial kernel (there a launch costs more than the
    arithmetic, and the lane kernels' compile, 3-20 s, more than the run), takes lanes
    elsewhere on the CPU where a lane count divides nx, and tiles where the film at rest is
    skipped (``rest_delta`` given).  ValueError where "lanes" or "tiles" cannot apply."""
    if layout not in LAYOUTS:
        raise ValueError(f"layout={layout!r} is not known; allowed: {', '.join(LAYOUTS)}")
    serial = nx * ny <= SERIAL_NODES and arch == "cpu"
    if layout == "nodes" or (layout == "auto" and nx * ny <= SERIAL_NODES):
        return Layout(None, False, False, serial)
    lanes = lane_width(nx, precision) if arch == "cpu" else None
    if layout in ("lanes", "tiles") and lanes is None:
        why = (f"the {arch} backend steps node by node (lanes are for the CPU)" if arch != "cpu" else
               f"no lane count of {LANE_WIDTHS[precision]} divides nx={nx}")
        raise ValueError(f"layout={layout!r} is not possible here: {why}; use layout='auto' or 'nodes'")
    if lanes is None:
        return Layout(None, False, False, serial)
    tiled = layout == "tiles" or (layout == "auto" and rest_delta is not None)
    return Layout(lanes, tiled, rest_delta is not None, False)


def run_layout(skip_by: str | None, nx: int, ny: int, precision: str, arch: str) -> str:
    """The Simulation layout a run asks for: "auto" (lanes where they apply, tiles where the
    film at rest is skipped), or strided "lanes" for skipping by rows where lanes apply."""
    if skip_by == "rows" and choose_layout("auto", nx, ny, precision, arch, None).lanes is not None:
        return "lanes"
    return "auto"


class Engine:
    """The step of one simulation in its layout (module docstring).

    ``fields`` the simulation's FieldSet, ``law`` its interface law, ``layout`` a :class:`Layout`, ``terms`` the energy's terms the step computes,
    ``implicit`` whether the substrate spring is taken implicitly, ``substrate`` the
    substrate (taichi_film.model.substrate; None: rigid).  The rest flags
    (``moving``) describe the state only while :attr:`rest_known`; whoever changes the state
    outside a step calls :meth:`forget_rest`."""

    #: The bands are rebalanced every this many launches (and when their number changes):
    #: reading the flags and writing the edges cost ~0.26 ms, as much as a launch of 100 steps
    #: wholly at rest; where the edges lie changes no result (bitwise the same in any bands).
    REBALANCE_LAUNCHES = 10

    def __init__(self, fields, law, layout: Layout, precision: str, terms: int, implicit: bool, substrate=None):
        self.fields, self.law, self.layout = fields, law, layout
        self.real = backend.real_type(precision)
        self.terms = terms
        normal = None if substrate is None else substrate.normal
        #: the per-node fields of the law and the substrate, which the step reads as ``state``
        self.extra = law.node_fields + (() if substrate is None else substrate.node_fields)
        self.state = fields.law_fields(self.extra, law.constants) if self.extra else fields
        self.rest_known = False  # the lane fields' flags describe this state
        self._edges_for = None  # the band count the lane fields' edges were set for
        self._launches = 0
        self._warm = False
        self.row_updates = self.row_steps = 0
        self._runs = {}  # (delta, limit, steps, bands) -> the launch's struct
        if layout.lanes is None:
            update = law.node_update(self.real, implicit, normal)
            self.nodes = node_step(self.real, update, terms, normal)
            self.film = film_kernels(self.real)
        else:
            L = layout.lanes
            self.lanes = fields.lanes(L)
            self.lane_state = self.lanes.law_fields(self.state) if self.extra else self.lanes
            update = law.lane_update(self.real, L, implicit, normal)
            self.transfer = lane_transfer(self.real, L, layout.tiled)
            self.steps = lane_step(self.real, L, layout.tiled, update, film_constants(self.real), terms,
                                   layout.skipping)
            self.tiles, self.tile_cells = tiling(self.lanes.width, layout.tiled)

    def forget_rest(self) -> None:
        """The state changed outside a step: every tile counts as moving at the next step."""
        self.rest_known = False

    def step(self, n: int, fc, clock, limit: float, rest_delta=None) -> None:
        """``n`` steps; ``fc`` the film's constants (with h), ``clock`` the
        simulation (its ``_chunk(left)`` and ``_advance(chunk, last, lanes)``: the step count
        and the divergence check), ``limit`` the runaway displacement, ``rest_delta`` the rest
        tolerance when skipping (l0; a negative one counts every tile as moving)."""
        if self.layout.lanes is None:
            self._step_nodes(n, fc, clock)
        else:
            self._step_lanes(n, fc, clock, limit, 0.0 if rest_delta is None else float(rest_delta))

    def _step_nodes(self, n: int, fc, clock) -> None:
        f, done = self.fields, 0
        while done < n:
            chunk = clock._chunk(n - done)
            if self.layout.serial:
                self.nodes.serial(chunk, f, self.state, fc)
            else:
                for _ in range(chunk):
                    self.film.bond_gradients(f, fc, self.terms)
                    self.nodes.update(f, self.state, fc)
            done += chunk
            clock._advance(chunk, done == n, None)

    def _step_lanes(self, n: int, fc, clock, limit: float, delta: float) -> None:
        """Pack, step, unpack (also when it diverges)."""
        f, lf, law = self.fields, self.lanes, self.law
        self.transfer.pack(f, lf)
        if self.extra:
            self.transfer.pack_law(self.state, self.lane_state, tuple(range(len(self.extra))))
        threads = backend.config().threads or backend.available_cores()
        ny, nodes = lf.ny, lf.ny * lf.nx
        most = max(1, LAUNCH_NODE_STEPS // nodes)
        if self.layout.skipping and not self.rest_known:  # a new state: every tile counts as moving
            lf.changed.fill((1 << self.tiles) - 1)
            self.rest_known = True
            self._edges_for = None
        lf.touched.fill(1)  # what came in from the per-node fields is checked by the first launch
        done = 0
        try:
            while done < n:
                chunk = min(clock._chunk(n - done), most)
                bands = min(BANDS.bands(ny, threads), lf.bands)  # lf holds gradient rows for lf.bands
                if bands != self._edges_for or self._launches % self.REBALANCE_LAUNCHES == 0:
                    lf.edges.from_numpy(self.band_edges(bands))
                    self._edges_for = bands
                self._launches += 1
                lf.barrier[None] = 0
                lf.work[None] = 0
                run = self._run_struct(delta, limit, chunk, bands)
                wall, cpu = time.perf_counter(), time.process_time()
                self.steps(lf, f, self.lane_state, fc, run)
                self.row_updates += int(lf.work[None])
                self.row_steps += chunk * ny * lf.width  # cells
                if self._warm:  # a first launch may have compiled the kernel, on one core
                    BANDS.record(bands, time.perf_counter() - wall, time.process_time() - cpu)
                self._warm = True
                done += chunk
                clock._advance(chunk, done == n, lf)
        finally:
            self.transfer.unpack(lf, f)
            if law.stepped:
                self.transfer.unpack_law(self.lane_state, self.state, law.stepped)

    def _run_struct(self, delta: float, limit: float, chunk: int, bands: int):
        """The launch's numbers (lanes.run_type), kept for the few combinations a run uses (a
        struct costs ~130 us to build, as much as a launch of a few steps at 100^2)."""
        key = (delta, limit, chunk, bands)
        if key not in self._runs:
            if len(self._runs) > 16:
                self._runs.clear()
            self._runs[key] = run_type(self.real)(delta=delta, limit=limit, n=chunk, bands=bands, tiles=self.tiles,
                                                  tile_cells=self.tile_cells, zero=0)
        return self._runs[key]

    def band_edges(self, bands: int) -> np.ndarray:
        """The first row of each band and ny: equal shares of the rows that will move."""
        lf = self.lanes
        changed = lf.changed.to_numpy()[0] if self.layout.skipping else None
        return band_edges(bands, lf.bands, lf.ny, changed)

    def active_fraction(self) -> float:
        """The share of the lattice (its cells) updated per step since the last call (1 without
        skipping; 1 before any step), and a fresh count from now."""
        fraction = self.row_updates / self.row_steps if self.row_steps else 1.0
        self.row_updates = self.row_steps = 0
        return fraction

    # ----------------------------------------------------------------- the rest flags in a state
    def rest_arrays(self) -> dict:
        """What a checkpoint keeps of the rest tracking (skipping only): which tiles of each
        row moved in the last step (``moving``: a mask per row over ``moving_tiles`` tiles, 1 a
        whole row in the strided layout) and the count behind active_fraction (``row_updates``)."""
        if not self.layout.skipping:
            return {}
        lf = self.lanes
        moving = lf.changed.to_numpy()[0] if self.rest_known else np.full(lf.ny, (1 << self.tiles) - 1)
        return {"moving": moving.astype(np.int32), "moving_tiles": np.array(self.tiles, dtype=np.int32),
                "row_updates": np.array([self.row_updates, self.row_steps], dtype=np.int64)}

    def load_rest_arrays(self, arrays: dict) -> None:
        """Restore :meth:`rest_arrays` (a state of the other lane layout: a row that moved moves whole)."""
        self.rest_known = False
        moving = arrays.get("moving")
        if not self.layout.skipping or moving is None:
            return
        lf = self.lanes
        saved = int(arrays["moving_tiles"])
        moving = np.asarray(moving).astype(np.int64)
        if moving.shape != (lf.ny,) or saved < 1 or np.any((moving < 0) | (moving >= 1 << saved)):
            raise ValueError(f"state moving of shape {moving.shape} must be {lf.ny} masks of "
                             f"{saved} tile(s), 0 .. {(1 << saved) - 1}")
        if saved != self.tiles:
            moving = np.where(moving != 0, (1 << self.tiles) - 1, 0)
        lf.changed.from_numpy(np.stack([moving, moving]).astype(np.int32))
        self.rest_known = True
        self._edges_for = None
        counts = arrays.get("row_updates")
        if counts is not None and np.shape(counts) == (2,):
            self.row_updates, self.row_steps = (int(c) for c in counts)
