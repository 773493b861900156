"""A simulation's state as arrays: what a checkpoint holds, checked before it is restored.

``state_arrays(sim)`` is everything that evolves, in the fields' own precision:
displacements ``u``, ``status``, ``k_h``, ``f_max``, the step counter and tau offset
(``clock``), the substrate's eps and the work its changes did (``load``), the interface
law's per-node fields (the cohesive law's ``damage``, ``k_h0``, ``dissipated`` and
``gamma_scale``), and, when the film at rest is skipped, the rest flags (the stepping
engine's ``moving``, ``moving_tiles``, ``row_updates``).  ``load_state_arrays`` restores
them bitwise, after :func:`check_state_arrays` has refused what no run of this lattice
could have written.
"""
import numpy as np

from .lattice import ATTACHED, CLAMPED, DETACHED

__all__ = ["check_state_arrays", "state_arrays", "load_state_arrays", "LAW_ARRAYS"]

#: the name in a state of each of the cohesive law's per-node fields (its ``scale`` is the
#: node's Gamma over the law's)
LAW_ARRAYS = {"damage": "damage", "k_h0": "k_h0", "dissipated": "dissipated", "scale": "gamma_scale"}


def check_state_arrays(arrays: dict, nx: int, ny: int, precision: str, cohesive: bool = False,
                       compliant: str | None = None) -> None:
    """Refuse state arrays (:meth:`Simulation.state_arrays`) that no run of an nx x ny
    lattice in ``precision`` could have written: a ValueError naming the array and what
    is wrong (shape, type, a non-finite value, a status that is none of DETACHED,
    ATTACHED, CLAMPED, an attached node off z = 0 on a rigid substrate (``compliant``, the
    substrate's key: its surface moves with the node), a detached one below the wall (on a
    half-space: below the surface's height in the state's ``surface_height``))."""
    np_real = np.float32 if precision == "f32" else np.float64
    expected = {"u": (ny, nx, 3), "status": (ny, nx), "k_h": (ny, nx), "f_max": (ny, nx), "clock": (2,)}
    for name, shape in expected.items():
        a = arrays.get(name)
        if a is None or np.shape(a) != shape:
            got = None if a is None else np.shape(a)
            raise ValueError(f"state {name} of shape {got} does not fit a {nx} x {ny} lattice")
        if name in ("u", "k_h", "f_max") and a.dtype != np_real:
            raise ValueError(f"state {name} is {a.dtype}, this simulation is {precision}")
    u, status, clock = arrays["u"], arrays["status"], arrays["clock"]
    if not np.issubdtype(status.dtype, np.integer) or not np.isin(status, (DETACHED, ATTACHED, CLAMPED)).all():
        raise ValueError(f"state status holds values other than {DETACHED}, {ATTACHED}, {CLAMPED} "
                         "(detached, attached, clamped)")
    for name, a in (("u", u), ("k_h", arrays["k_h"]), ("clock", clock)):
        if not np.isfinite(a).all():
            raise ValueError(f"state {name} holds {np.count_nonzero(~np.isfinite(a))} non-finite values")
    if (arrays["k_h"] < 0).any() or np.isnan(arrays["f_max"]).any() or (arrays["f_max"] < 0).any():
        raise ValueError("state k_h or f_max holds negative or NaN values")
    if cohesive:
        for name in ("damage", "k_h0", "dissipated"):
            a = arrays.get(name)
            if a is None or np.shape(a) != (ny, nx) or a.dtype != np_real or not np.isfinite(a).all():
                raise ValueError(f"state {name} is missing, of another shape or type, or not finite: a run of the "
                                 "cohesive law keeps it")
        if ((arrays["damage"] < 0) | (arrays["damage"] > 1)).any():
            raise ValueError("state damage holds values outside [0, 1]")
        scale = arrays.get("gamma_scale")
        if scale is None or (np.shape(scale) != (ny, nx) or scale.dtype != np_real
                             or not np.isfinite(scale).all() or (scale <= 0).any()):
            raise ValueError("state gamma_scale (each node's Gamma over the law's) must be finite and > 0, "
                             f"{nx} x {ny} in {precision}")
        if (u[..., 2][status == ATTACHED] < 0).any():
            raise ValueError("state u puts attached nodes below the substrate (z < 0)")
    elif not compliant and (u[..., 2][status == ATTACHED] != 0).any():
        raise ValueError("state u lifts attached nodes off the substrate (their z must be 0)")
    floor = arrays.get("surface_height") if compliant == "half_space" else None
    floor = 0 if floor is None or np.shape(floor) != (ny, nx) else floor
    if (u[..., 2][status == DETACHED] < (floor[status == DETACHED] if np.ndim(floor) else 0)).any():
        raise ValueError("state u puts detached nodes below the substrate (z < 0, or under a half-space's surface)")
    if clock[0] < 0 or clock[0] != int(clock[0]):
        raise ValueError(f"state clock has {clock[0]!r} steps: a whole number >= 0")
    if "moving" in arrays and "moving_tiles" not in arrays:
        raise ValueError("state moving (the rows at rest) comes without moving_tiles (how many tiles a row's flags "
                         "cover)")
    load = arrays.get("load")
    if load is None or np.shape(load) != (2,) or not np.all(np.isfinite(load)):
        raise ValueError("state load (the substrate's eps and the work its changes did) is missing or not two "
                         "finite numbers")


def state_arrays(sim) -> dict:
    """Everything that evolves in ``sim`` (module docstring), in the fields' own precision."""
    f = sim._fields
    arrays = {"u": f.u.to_numpy(), "status": f.status.to_numpy(), "k_h": f.k_h.to_numpy(),
              "f_max": f.f_max.to_numpy(), "clock": np.array([sim._steps, sim._tau0], dtype=np.float64),
              "load": np.array([sim.params.eps, sim.load_work], dtype=np.float64)}
    for name in sim.law.node_fields:
        arrays[LAW_ARRAYS[name]] = getattr(sim._engine.state, name).to_numpy()
    if sim._surface is not None:  # the surface, and what the launches read from its last solve
        arrays["surface"] = sim._surface.w.copy()
        arrays["surface_force"] = sim._engine.state.sub_force.to_numpy()
        arrays["surface_height"] = sim._engine.state.sub_height.to_numpy()
        arrays["surface_since"] = np.array(-1 if sim._since_solve is None else sim._since_solve, dtype=np.int64)
    arrays.update(sim._engine.rest_arrays())
    return arrays


def load_state_arrays(sim, arrays: dict) -> None:
    """Restore :func:`state_arrays` into ``sim`` exactly (bitwise), after checking them."""
    f = sim._fields
    check_state_arrays(arrays, sim.nx, sim.ny, sim.precision, cohesive=bool(sim.law.node_fields),
                       compliant=sim.substrate.normal)
    if sim._surface is not None:
        np_real = np.float32 if sim.precision == "f32" else np.float64
        for name, dtype in (("surface", np.float64), ("surface_force", np_real), ("surface_height", np_real)):
            a = arrays.get(name)
            if a is None or np.shape(a) != (sim.ny, sim.nx) or a.dtype != dtype or not np.isfinite(a).all():
                raise ValueError(f"state {name} (the half-space's surface and its last solve) is missing, not "
                                 f"{sim.nx} x {sim.ny} in {np.dtype(dtype).name} or not finite: a run on a half-space "
                                 "keeps it")
        since = arrays.get("surface_since")
        if since is None or np.shape(since) != () or not -1 <= int(since) <= 1000:
            raise ValueError("state surface_since (steps since the half-space's last solve) is missing or not in "
                             "-1 .. 1000")
    f.u.from_numpy(arrays["u"])
    for name in sim.law.node_fields:
        getattr(sim._engine.state, name).from_numpy(arrays[LAW_ARRAYS[name]])
    f.status.from_numpy(arrays["status"])
    f.k_h.from_numpy(arrays["k_h"])
    f.f_max.from_numpy(arrays["f_max"])
    steps, tau0 = arrays["clock"]
    sim._steps, sim._tau0 = int(steps), float(tau0)
    sim.set_eps(float(arrays["load"][0]), count_work=False)
    sim.load_work = float(arrays["load"][1])
    sim._last_good_step = sim._steps
    sim._movable = int(np.count_nonzero(sim.status() != CLAMPED))
    sim._engine.load_rest_arrays(arrays)
    if sim._surface is not None:
        sim._surface.w = np.asarray(arrays["surface"], dtype=np.float64).copy()
        sim._engine.state.sub_force.from_numpy(arrays["surface_force"])
        sim._engine.state.sub_height.from_numpy(arrays["surface_height"])
        since = int(arrays["surface_since"])
        sim._since_solve = None if since < 0 else since
        sim._fields.k_z[None] = sim._surface.self_stiffness(sim.params.substrate_spacing)
