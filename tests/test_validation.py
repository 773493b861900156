"""Every bad input raises ValueError naming the parameter, its value and what is allowed,
before anything is allocated or compiled."""
import math
import subprocess
import sys

import numpy as np
import pytest

import taichi_film as tf
from taichi_film.model import lattice


@pytest.mark.parametrize("field, value, allowed", [
    ("k_s", 0.0, "k_s > 0"), ("k_s", -1.0, "k_s > 0"),
    ("l0", 0.0, "l0 > 0"),
    ("k_b", -0.01, "k_b >= 0"), ("k_h", -1.0, "k_h >= 0"), ("f_max", -0.1, "f_max >= 0"),
    ("eps", -0.01, "0 <= eps < 1"), ("eps", 1.0, "0 <= eps < 1"),
    ("dtau", 0.0, "dtau > 0"),
    ("k_nu", -0.3, "k_nu > -2/9"),
    ("k_b", math.nan, "real number"), ("eps", "0.05", "real number"), ("k_h", math.inf, "finite"),
])
def test_params_out_of_range(field, value, allowed):
    with pytest.raises(ValueError) as err:
        tf.Params(**{field: value})
    message = str(err.value)
    assert message.startswith(f"{field}={value!r}") and allowed in message


def test_the_poisson_bound_scales_with_l0_squared():
    """k_nu > -2/9 l0^2 k_s (nu < 1): at l0 = 2 the bound is -0.889, not -0.222 (a mutation
    run found the l0^2 dropped, unseen: every test near the bound had l0 = 1)."""
    assert tf.Params(l0=2.0, k_nu=-0.5).poisson_ratio < 1
    with pytest.raises(ValueError, match=r"k_nu=-0.9 is out of range: k_nu > -2/9 l0\^2 k_s = -0.888889"):
        tf.Params(l0=2.0, k_nu=-0.9)


def test_infinite_f_max_is_allowed():
    assert tf.Params(f_max=math.inf).f_max == math.inf


def test_params_constructors_and_derived_quantities():
    p = tf.Params.from_poisson_ratio(0.0, k_b=0.05)
    assert p.k_nu == pytest.approx(2 / 9)
    assert p.poisson_ratio == pytest.approx(0.0, abs=1e-12)
    for nu, k_nu in [(1 / 3, 0.0), (0.255, 0.0416), (0.075, 0.1602)]:
        assert tf.Params.from_poisson_ratio(nu).k_nu == pytest.approx(k_nu, abs=1e-4)
    d = tf.Params.from_dimensionless(k_b=0.05, f_max=0.03, k_h=0.01, eps=0.065, k_s=2.0, l0=3.0)
    assert (d.k_b, d.f_max, d.k_h) == pytest.approx((0.05 * 9 * 2, 0.03 * 2 * 3, 0.02))
    q = tf.Params(k_b=0.05, f_max=0.03, k_h=0.01, eps=0.09)
    assert q.euler_strain(24) == pytest.approx(0.003427, rel=1e-3)
    assert q.relaxation_length == pytest.approx(10.0)
    assert q.blister_size == pytest.approx(math.sqrt(0.09) * 0.05 / 0.03)
    assert q.max_torque == pytest.approx(0.03 * math.sqrt(3) / 2)
    assert q.replace(eps=0.07).eps == 0.07
    with pytest.raises(ValueError, match="nu=1.5 is out of range"):
        tf.Params.from_poisson_ratio(1.5)


@pytest.mark.parametrize("make, message", [
    (lambda: tf.PeriodicBox(10, 7), "ny=7 is out of range: must be even"),
    (lambda: tf.PeriodicBox(2, 8), "nx=2 is out of range"),
    (lambda: tf.PeriodicBox(8.0, 8), "nx=8.0 is out of range"),
    (lambda: tf.Stripe(length=20, rows=30, ny=28), "rows=30 is out of range"),
    (lambda: tf.Stripe(length=20, rows=27, ny=28), "rows=27 is out of range"),
    (lambda: tf.Stripe(length=20, rows=24, ny=27), "ny=27 is out of range: must be even"),
])
def test_geometry_out_of_range(make, message):
    with pytest.raises(ValueError, match=message):
        make()


def test_stripe_layout():
    s = tf.Stripe(length=10, rows=5)
    assert s.ny % 2 == 0 and s.ny >= 5 + 4
    status = s.initial_status().reshape(s.ny, s.nx)
    assert np.all(status[s.first_row:s.first_row + 5] == lattice.DETACHED)
    assert np.count_nonzero(status == lattice.DETACHED) == 50


@pytest.mark.parametrize("kwargs, message", [
    (dict(scheme="rk4"), "scheme='rk4' is not known"),
    (dict(precision="f16"), "precision='f16' is not supported"),
    (dict(check_every=0), "check_every=0 is out of range"),
    (dict(box_strain=np.eye(3)), "box_strain"),
])
def test_simulation_options_out_of_range(kwargs, message):
    with pytest.raises(ValueError, match=message):
        tf.Simulation(tf.Params(), tf.PeriodicBox(8, 8), **kwargs)


def test_dtau_beyond_the_stability_estimate():
    with pytest.raises(ValueError, match=r"dtau=0.3 is out of range: the semi-implicit step is stable only for dtau < 0.23"):
        tf.Simulation(tf.Params.from_poisson_ratio(0.0), tf.Stripe(length=8, rows=4))


def test_box_strain_needs_a_film_without_substrate_springs():
    with pytest.raises(ValueError, match="box_strain is only allowed"):
        tf.Simulation(tf.Params(), tf.PeriodicBox(8, 8), box_strain=np.eye(2) * 0.01)


def test_bad_state_arrays(make_sim):
    sim = make_sim(tf.Params(), tf.PeriodicBox(8, 8))
    with pytest.raises(ValueError, match=r"shape \(3, 3\) do not fit: expected \(64, 3\)"):
        sim.set_displacements(np.zeros((3, 3)))
    bad = np.zeros((64, 3))
    bad[3, 1] = np.nan
    with pytest.raises(ValueError, match="must be finite"):
        sim.set_displacements(bad)
    with pytest.raises(ValueError, match="f_max=-1 is out of range"):
        sim.set_f_max(-1)
    with pytest.raises(ValueError, match="k_h=-0.5 is out of range"):
        sim.set_k_h(-0.5)
    k_h = np.full(64, 0.1)
    k_h[[7, 9]] = np.nan
    for call, message in [
        (lambda: sim.set_k_h(k_h), r"k_h=nan at node 7 \(2 such nodes\) is out of range"),
        (lambda: sim.set_k_h(np.ones(3)), r"k_h of shape \(3,\) does not fit: a scalar or shape \(64,\)"),
        (lambda: sim.set_f_max(np.array(["0.1"] * 64)), "f_max must be a real number"),
        (lambda: sim.set_k_h(True), "k_h must be a real number"),
        (lambda: sim.detach(np.full(64, 0.5)), "mask must be boolean .* not float64"),
        (lambda: sim.detach(np.full(64, 2)), "mask must be boolean"),
        (lambda: sim.clamp(["a"] * 64), "mask must be boolean"),
        (lambda: sim.detach(np.ones(10, bool)), r"mask of shape \(10,\) does not fit: expected \(64,\)"),
    ]:
        with pytest.raises(ValueError, match=message):
            call()
    assert sim.detach(np.eye(8, dtype=int).ravel()) == 8  # integers 0 and 1 are a mask
    with pytest.raises(ValueError, match="terms='twist' is not a term"):
        sim.energy("twist")
    with pytest.raises(ValueError, match="n=-1 is out of range"):
        sim.step(-1)


def test_positions_round_trip_across_the_periodic_edge(make_sim):
    """set_positions(positions()) is the identity, also for nodes displaced across the box's
    edge (positions() wraps them into the box; set_positions takes each at the image nearest
    its anchor): a mutation run found the wrap dropped, off by a box length, unseen."""
    sim = make_sim(tf.Params(), tf.PeriodicBox(8, 8, attached=False))
    rng = np.random.default_rng(3)
    u = rng.normal(0, 0.3, (64, 3))
    u[:, 2] = np.abs(u[:, 2])
    sim.set_displacements(u)
    p = sim.positions()
    assert (p[:, :2] < 0.5).any() and (p[:, :2] > np.array(sim.box) - 0.5).any()  # nodes near both edges
    sim.set_positions(p)
    np.testing.assert_allclose(sim.displacements(), u, rtol=0, atol=1e-12)


def test_attached_nodes_stay_on_the_substrate_unless_asked(make_sim):
    """z != 0 on an attached node is refused (the model pins them); lift_attached=True
    allows it, to probe such a state; a detached node may go anywhere; a checkpoint
    state that lifts one is refused on load."""
    sim = make_sim(tf.Params(), tf.PeriodicBox(8, 8))
    u = np.zeros((64, 3))
    u[[3, 5], 2] = 0.2
    with pytest.raises(ValueError, match=r"lift 2 attached nodes off the substrate \(z != 0\)"):
        sim.set_displacements(u)
    with pytest.raises(ValueError, match="lift 2 attached nodes"):
        sim.set_positions(sim.positions() + u)
    sim.set_displacements(u, lift_attached=True)
    assert sim.heights().ravel()[3] == pytest.approx(0.2)
    sim.detach(np.isin(np.arange(64), [3, 5]))
    u[[3, 5], 2] = -0.1  # below the wall: allowed, the step pushes them back
    sim.set_displacements(u)
    arrays = sim.state_arrays()
    arrays["status"][:] = 1
    with pytest.raises(ValueError, match="lifts attached nodes off the substrate"):
        sim.load_state_arrays(arrays)


def test_closed_simulation_refuses_to_run(make_sim):
    sim = make_sim(tf.Params(), tf.PeriodicBox(8, 8))
    sim.close()
    with pytest.raises(RuntimeError, match="closed"):
        sim.step(1)


@pytest.mark.parametrize("kwargs, message", [
    (dict(arch="tpu"), "arch='tpu' is not a known backend"),
    (dict(precision="f128"), "precision='f128' is not supported"),
    (dict(threads=0), "threads=0 is not allowed"),
])
def test_init_rejects_unknown_settings(kwargs, message):
    with pytest.raises(ValueError, match=message):
        tf.init(**kwargs)


def test_unavailable_backend_is_an_error_not_a_fallback():
    """On a machine without an NVIDIA driver, arch='cuda' must fail (in a fresh process:
    a failed ti.init would reset this session's fields)."""
    code = ("import taichi_film as tf\n"
            "try:\n    tf.init(arch='cuda')\nexcept RuntimeError as e:\n    print('ERROR', e)\n"
            "else:\n    import taichi as ti\n    print('OK', ti.lang.impl.current_cfg().arch)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    line = out.stdout.strip().splitlines()[-1]
    if line.startswith("OK"):
        assert "cuda" in line  # a GPU machine: it really runs on CUDA
    else:
        assert line.startswith("ERROR arch='cuda': this Taichi backend is not available")


def test_the_anchors_are_the_substrate_lattice_in_its_periodic_box(make_sim):
    """Every bond of the flat film on its anchors has the substrate's length l0 (1 - eps),
    taken through the periodic box: catches anchors or a box of the wrong spacing (a
    divided lattice constant, an odd-row shift other than half a site, a row height of
    a / (sqrt3/2)), which runs at eps = 0 and on a rotated stripe cannot show."""
    from taichi_film.model.lattice import neighbour_table

    params = tf.Params(eps=0.1)
    sim = make_sim(params, tf.PeriodicBox(8, 6))
    assert sim.box == pytest.approx((8 * 0.9, 6 * math.sqrt(3) / 2 * 0.9), rel=1e-12)
    pos = sim.positions()[:, :2]
    d = pos[neighbour_table(8, 6)] - pos[:, None, :]
    d -= np.round(d / np.array(sim.box)) * np.array(sim.box)  # nearest periodic image
    np.testing.assert_allclose(np.linalg.norm(d, axis=2), params.substrate_spacing, rtol=1e-12)


def test_geometries_are_frozen_and_the_default_stripe_is_the_papers():
    stripe = tf.Stripe()
    assert (stripe.length, stripe.rows) == (200, 24)  # Sec. II: a stripe of 24 rows, 200 sites long
    with pytest.raises(AttributeError):
        stripe.rows = 12


def test_a_state_missing_an_array_every_run_writes_is_refused_naming_it():
    """load (eps and the load's work), a cohesive state's gamma_scale, and moving_tiles beside
    moving are written by every run; a state without one is refused in one line naming it
    (no shim guesses what a run that never shipped would have meant)."""
    from taichi_film.model.state_io import check_state_arrays

    nx, ny = 4, 6
    real = np.float64
    base = {"u": np.zeros((ny, nx, 3), real), "status": np.ones((ny, nx), np.int8), "k_h": np.ones((ny, nx), real),
            "f_max": np.full((ny, nx), 0.03, real), "clock": np.array([0.0, 0.0]), "load": np.array([0.05, 0.0])}
    check_state_arrays(base, nx, ny, "f64")
    with pytest.raises(ValueError, match="state load"):
        check_state_arrays({k: v for k, v in base.items() if k != "load"}, nx, ny, "f64")
    with pytest.raises(ValueError, match="moving_tiles"):
        check_state_arrays({**base, "moving": np.zeros(ny, np.int32)}, nx, ny, "f64")
    cohesive = {**base, **{k: np.zeros((ny, nx), real) for k in ("damage", "k_h0", "dissipated")},
                "gamma_scale": np.ones((ny, nx), real)}
    check_state_arrays(cohesive, nx, ny, "f64", cohesive=True)
    with pytest.raises(ValueError, match="gamma_scale"):
        check_state_arrays({k: v for k, v in cohesive.items() if k != "gamma_scale"}, nx, ny, "f64", cohesive=True)
