"""Compliant substrates in the step (taichi_film/model/substrate.py): a Winkler foundation's
spring in the energy, the forces and the step of both layouts, against the lattice's own
linear stability (taichi_film/model/wrinkling.py) and the continuum's threshold."""
import json
import math

import numpy as np
import pytest

import taichi_film as tf
from taichi_film.model import wrinkling
from taichi_film.model.laws import CohesiveLaw
from taichi_film.model.substrate import RIGID, HalfSpaceSubstrate, WinklerSubstrate

K_Z = 0.002  #: the foundation of the dynamics tests: lambda_c = 14.2 l0, eps_c = 0.0141


def mode_amplitude(sim, m: int) -> float:
    """The amplitude of the height mode cos(2 pi m x / Lx) in the film."""
    x = sim.anchors()[:, 0]
    z = sim.heights().ravel()
    return 2 * abs(np.dot(z, np.exp(-2j * np.pi * m * x / sim.box[0]))) / sim.nodes


def assert_forces_are_minus_the_gradient(sim, u: np.ndarray, nodes, d: float = 1e-6) -> None:
    """forces() at ``u`` against the central difference of energy(), every component of
    ``nodes``, to 1e-8 (measured 5e-10 to 7e-11 at d = 1e-6)."""
    sim.set_displacements(u)
    forces = sim.forces()
    for n in nodes:
        for c in range(3):
            plus, minus = u.copy(), u.copy()
            plus[n, c] += d
            minus[n, c] -= d
            sim.set_displacements(plus)
            e_plus = sim.energy()
            sim.set_displacements(minus)
            assert -(e_plus - sim.energy()) / (2 * d) == pytest.approx(forces[n, c], abs=1e-8), (n, c)


def test_the_winkler_spring_is_in_the_energy_and_its_force_is_its_gradient(make_sim, rng):
    """Defect caught: the spring's energy or force missing, of the wrong sign or on detached
    nodes.  8 x 6 nodes, some detached, random displacements 0.05 l0: energy() minus the rigid
    film's is sum over attached of k_z z^2 / 2 (to rounding), and forces() is minus the
    central-difference gradient of energy() (measured 7e-11; tolerance 1e-8)."""
    params = tf.Params(eps=0.02)
    detached = np.zeros(48, bool)
    detached[[5, 6, 13, 30]] = True
    geometry = tf.PeriodicBox(8, 6)
    sim = make_sim(params, geometry, substrate=WinklerSubstrate(0.3), layout="nodes")
    rigid = make_sim(params, geometry, layout="nodes")
    sim.detach(detached)
    rigid.detach(detached)
    u = rng.normal(0, 0.05, (sim.nodes, 3))
    u[detached, 2] = np.abs(u[detached, 2])
    sim.set_displacements(u)
    rigid.set_displacements(u, lift_attached=True)
    attached = ~detached
    assert sim.energy() - rigid.energy() == pytest.approx(0.15 * np.sum(u[attached, 2] ** 2), rel=1e-12)
    forces = sim.forces()
    np.testing.assert_allclose(forces[:, 2] - rigid.forces()[:, 2], np.where(attached, -0.3 * u[:, 2], 0),
                               atol=1e-14)
    assert_forces_are_minus_the_gradient(sim, u, (3, 5, 17, 40))


@pytest.mark.parametrize("ratio", [0.98, 1.02])
def test_a_height_mode_grows_or_decays_as_the_lattice_stability_says(make_sim, ratio):
    """Defect caught: the spring taken explicitly, with the wrong h, on the wrong nodes, or the
    node's height still pinned at 0.  A 28 x 4 film on k_z = 0.002, all attached, the box's mode
    of two wavelengths (14 L, next to lambda_c = 14.2 l0) seeded at 1e-4 l0, at 0.98 and 1.02
    of that mode's own threshold strain: after 3000 steps (amplitude x 0.926 and x 1.080) it
    is the seed times the lattice's step factor (wrinkling.step_factor) to the 3000th power,
    to 1e-6 (measured 1.2e-7 and 1.4e-7, the mode's quartic terms: 100x that at 1e-3 l0);
    the mode's threshold is the continuum's 2 sqrt(K D) within 2 % (measured 0.07 %)."""
    nx, m, steps = 28, 2, 3000
    q = 2 * np.pi * m / nx
    eps_mode = float(wrinkling.mode_strain(tf.Params(), K_Z, q))
    assert eps_mode == pytest.approx(wrinkling.winkler_strain(tf.Params(), K_Z), rel=0.02)
    params = tf.Params(eps=ratio * eps_mode, f_max=math.inf)
    sim = make_sim(params, tf.PeriodicBox(nx, 4), substrate=WinklerSubstrate(K_Z), layout="nodes")
    u = np.zeros((sim.nodes, 3))
    u[:, 2] = 1e-4 * np.cos(2 * np.pi * m * sim.anchors()[:, 0] / sim.box[0])
    sim.set_displacements(u)
    sim.step(steps)
    k = q / params.substrate_spacing
    expected = 1e-4 * wrinkling.step_factor(params, K_Z, k) ** steps
    assert mode_amplitude(sim, m) == pytest.approx(expected, rel=1e-6)
    assert (mode_amplitude(sim, m) > 1e-4) == (ratio > 1)


@pytest.mark.parametrize("ratio, wrinkled", [(0.9, False), pytest.param(1.3, True, marks=pytest.mark.slow)])
def test_fire_holds_attached_nodes_on_their_spring(make_sim, ratio, wrinkled):
    """Defect caught: FIRE pinning attached heights at 0 (or dropping the spring) on a Winkler
    foundation.  The seeded mode of the test above relaxes back to flat below its threshold
    (largest |z| under 1e-3 l0) and, above it (slow tier: 2 s), to a wrinkle whose remaining force
    is below ftol."""
    nx = 28
    eps_mode = float(wrinkling.mode_strain(tf.Params(), K_Z, 4 * np.pi / nx))
    sim = make_sim(tf.Params(eps=ratio * eps_mode, f_max=math.inf), tf.PeriodicBox(nx, 4),
                   substrate=WinklerSubstrate(K_Z), layout="nodes")
    u = np.zeros((sim.nodes, 3))
    u[:, 2] = 1e-2 * np.cos(4 * np.pi * sim.anchors()[:, 0] / sim.box[0])
    sim.set_displacements(u)
    steps, left = sim.relax(ftol=1e-9, max_steps=200_000)
    assert left < 1e-9, steps
    assert (np.abs(sim.heights()).max() > 1e-3) == wrinkled, np.abs(sim.heights()).max()
    assert np.abs(sim.forces()).max() < 1e-8




def test_a_winkler_state_is_kept_and_restored(make_sim, rng):
    """An attached node's height is state on a compliant substrate: state_arrays() round-trips
    it, a rigid simulation refuses it (attached nodes off z = 0)."""
    params = tf.Params(eps=0.03, f_max=math.inf)
    sim = make_sim(params, tf.PeriodicBox(8, 6), substrate=WinklerSubstrate(K_Z), layout="nodes")
    u = np.zeros((sim.nodes, 3))
    u[:, 2] = rng.normal(0, 1e-2, sim.nodes)
    sim.set_displacements(u)
    sim.step(10)
    arrays = sim.state_arrays()
    other = make_sim(params, tf.PeriodicBox(8, 6), substrate=WinklerSubstrate(K_Z), layout="nodes")
    other.load_state_arrays(arrays)
    assert np.array_equal(other.displacements(), sim.displacements())
    with pytest.raises(ValueError, match="lifts attached nodes"):
        make_sim(params, tf.PeriodicBox(8, 6), layout="nodes").load_state_arrays(arrays)


def test_bad_substrates_are_refused_naming_what_is_allowed(make_sim):
    for bad in (0, -1.0, math.inf, math.nan, True, "1"):
        with pytest.raises(ValueError, match=r"k_z=.* is out of range: .*positive finite"):
            WinklerSubstrate(bad)
    with pytest.raises(TypeError, match="substrate must be"):
        make_sim(tf.Params(), tf.PeriodicBox(8, 6), substrate=0.1)
    with pytest.raises(ValueError, match="the cohesive law holds to the rigid substrate only"):
        make_sim(tf.Params(f_max=0.02), tf.PeriodicBox(8, 6), substrate=WinklerSubstrate(0.1),
                 cohesive=CohesiveLaw(gamma=2e-4))
    assert make_sim(tf.Params(), tf.PeriodicBox(8, 6)).substrate is RIGID


@pytest.mark.slow
def test_the_lane_step_on_a_foundation_is_the_node_step():
    """The lane step's Winkler branch against the per-node step: a 56 x 8 film (lanes of 4
    in f64) from the same seeded wrinkle and some detached nodes, 2000 steps at 1.2 eps_c:
    the same displacements to 1e-12 l0 and the same nodes detached."""
    params = tf.Params(eps=1.2 * wrinkling.winkler_strain(tf.Params(), K_Z), f_max=2e-4)
    rng = np.random.default_rng(3)
    runs = []
    for layout in ("nodes", "lanes"):
        with tf.Simulation(params, tf.PeriodicBox(56, 8), substrate=WinklerSubstrate(K_Z), layout=layout) as sim:
            u = np.zeros((sim.nodes, 3))
            u[:, 2] = 1e-2 * rng.random(sim.nodes) if not runs else runs[0][2]
            seed = u[:, 2].copy()
            sim.set_displacements(u)
            sim.detach(np.arange(sim.nodes) % 37 == 0)
            sim.step(2000)
            runs.append((sim.displacements(), sim.status(), seed, sim.lanes))
    assert runs[1][3] is not None
    np.testing.assert_allclose(runs[1][0], runs[0][0], atol=1e-12)
    assert np.array_equal(runs[1][1], runs[0][1]) and np.count_nonzero(runs[0][1] == 0) > 0


# ----------------------------------------------------------------- the elastic half-space
#: E_f' of eq. 2's film at the default constants (k_s = 1, k_b = 0.05): the plane-strain
#: 2D modulus (3 sqrt3 / 4) k_s over the thickness h = sqrt(12 D / that)
E_F = 3 * math.sqrt(3) / 4 / math.sqrt(12 * tf.Params().bending_rigidity / (3 * math.sqrt(3) / 4))


def half_space(ratio: float, **kwargs) -> HalfSpaceSubstrate:
    """The half-space of plane-strain modulus E_f' / ratio, incompressible."""
    return HalfSpaceSubstrate(0.75 * E_F / ratio, nu_s=0.5, **kwargs)


def box_mode_strain(substrate, q: float) -> float:
    """The strain at which the box's mode of phase q per bond has zero energy on the
    half-space (its foundation k_z = E_s' (q / L) / 2 A depends on L: a fixed point)."""
    params, eps = tf.Params(), 0.0
    for _ in range(60):
        L = params.l0 * (1 - eps)
        eps = float(wrinkling.mode_strain(params, substrate.plane_strain_modulus * q / 2 * math.sqrt(3) * L / 2, q))
    return eps


def test_the_half_space_force_is_boussinesq_mode_by_mode(make_sim):
    """Defect caught: the odd rows' half-spacing shift missing from the transform (a mode
    along x then mixes with others: 4e-2 off before the fix), a wavevector taken outside the
    Brillouin zone, the node's area or E_s' wrong.  On 24 x 16 nodes, w = cos(k . r) for
    modes along x, along y and oblique: K w = (E_s' |k| / 2) (sqrt3 L^2 / 2) w to 1e-14, and
    K_0 is the mean of the kernel (the diagonal of the real-space operator)."""
    substrate = half_space(100)
    sim = make_sim(tf.Params(eps=0.0), tf.PeriodicBox(24, 16), substrate=substrate, layout="nodes")
    xy, L, solver = sim.anchors(), sim.params.substrate_spacing, sim._surface
    for m, n in ((3, 0), (0, 2), (5, 3), (-7, 5), (12, 8)):
        k = np.array([2 * np.pi * m / sim.box[0], 2 * np.pi * n / sim.box[1]])
        w = np.cos(xy @ k).reshape(16, 24)
        # the shortest image of k in the reciprocal lattice is |k| itself inside the zone
        expected = substrate.plane_strain_modulus * np.linalg.norm(k) / 2 * (math.sqrt(3) * L * L / 2)
        if (m, n) == (12, 8):  # a zone-edge mode: its shortest image is shorter than k
            assert np.abs(solver.apply(w, L) - expected * w).max() > 1e-3
            continue
        np.testing.assert_allclose(solver.apply(w, L), expected * w, atol=1e-14)
    delta = np.zeros((16, 24))
    delta[5, 7] = 1.0
    assert solver.apply(delta, L)[5, 7] == pytest.approx(solver.K0, rel=1e-12)


def test_the_half_space_energy_is_what_its_forces_are_the_gradient_of(make_sim, rng):
    """Defect caught: the half-space's force or energy on detached nodes (its surface is free
    there), a factor 2 between them.  24 x 16 nodes, three detached, random displacements:
    forces() is minus the central-difference gradient of energy() (measured 5e-10;
    tolerance 1e-8)."""
    sim = make_sim(tf.Params(eps=0.02), tf.PeriodicBox(24, 16), substrate=half_space(100), layout="nodes")
    detached = np.zeros(sim.nodes, bool)
    detached[[3, 50, 51]] = True
    sim.detach(detached)
    u = rng.normal(0, 0.05, (sim.nodes, 3))
    u[detached, 2] = np.abs(u[detached, 2])
    sim.set_displacements(u)
    assert_forces_are_minus_the_gradient(sim, u, (3, 10, 50, 100))


@pytest.mark.parametrize("ratio", [pytest.param(0.97, marks=pytest.mark.slow), 1.03])
def test_on_a_half_space_a_mode_grows_only_above_its_threshold_and_the_energy_never_rises(make_sim, ratio):
    """Defect caught: the half-space's force lagged unstably, of the wrong sign, or the
    self-stiffness counted twice.  E_f'/E_s' = 300 (lambda_c = 22.6 l0), a 23 x 4 film with
    its one-wavelength mode seeded at 1e-4 l0, at 0.97 and 1.03 of that mode's threshold
    (the lattice's, with the half-space's foundation E_s' k / 2; 0.10 % above the continuum's
    eps_c): after 20000 steps (a solve of the surface every 107) the mode has decayed or
    grown (measured x 0.85 and x 1.18), and the energy fell at every one of the 40 checks."""
    substrate = half_space(300)
    eps_mode = box_mode_strain(substrate, 2 * np.pi / 23)
    assert eps_mode == pytest.approx(wrinkling.half_space_strain(tf.Params(), substrate.plane_strain_modulus),
                                     rel=0.03)
    sim = make_sim(tf.Params(eps=ratio * eps_mode, f_max=math.inf), tf.PeriodicBox(23, 4), substrate=substrate,
                   layout="nodes")
    u = np.zeros((sim.nodes, 3))
    u[:, 2] = 1e-4 * np.cos(2 * np.pi * sim.anchors()[:, 0] / sim.box[0])
    sim.set_displacements(u)
    energies = [sim.energy()]
    for _ in range(40):
        sim.step(500)
        energies.append(sim.energy())
    assert np.all(np.diff(energies) <= 1e-15 * abs(energies[0]))
    grown = mode_amplitude(sim, 1) / 1e-4
    assert (grown > 1.1) if ratio > 1 else (grown < 0.9), grown


def test_the_half_space_surface_is_free_under_a_detached_node_and_kept_in_a_state(make_sim):
    """Under a detached node the surface relaxes (towards the shape the attached film's
    heights give it, never above the film) and the state keeps it: a film pushed into the
    half-space around a detached node (z = -0.01 on the attached, 0.02 on the detached one)
    bulges the free surface there down with its neighbours; state_arrays() keeps it and what
    the step reads from its last solve, so that a run restored between two solves goes on
    bitwise; a state without it is refused."""
    params = tf.Params(eps=0.0, f_max=math.inf)
    sim = make_sim(params, tf.PeriodicBox(24, 16), substrate=half_space(100), layout="nodes")
    free = np.zeros(sim.nodes, bool)
    free[8 * 24 + 12] = True
    sim.detach(free)
    u = np.zeros((sim.nodes, 3))
    u[:, 2] = np.where(free, 0.02, -0.01)
    sim.set_displacements(u)
    sim.step(1)
    w = sim._surface.w.ravel()
    assert -0.0101 < w[free][0] < 0 and np.all(w[free] <= sim.displacements()[free, 2])
    sim.step(5)  # mid-way between two solves of the surface
    arrays = sim.state_arrays()
    other = make_sim(params, tf.PeriodicBox(24, 16), substrate=half_space(100), layout="nodes")
    other.load_state_arrays(arrays)
    assert np.array_equal(other._surface.w, sim._surface.w)
    sim.step(300)
    other.step(300)
    assert np.array_equal(other.displacements(), sim.displacements())  # a resumed run goes on bitwise
    assert np.array_equal(other._surface.w, sim._surface.w)
    del arrays["surface"]
    with pytest.raises(ValueError, match="state surface"):
        other.load_state_arrays(arrays)


def test_bad_half_spaces_are_refused_naming_the_parameter(make_sim):
    for bad in (0, -1.0, math.inf, math.nan, True):
        with pytest.raises(ValueError, match=r"e_s=.* is out of range: .*positive finite"):
            HalfSpaceSubstrate(bad)
    for bad in (-0.1, 0.51, math.nan):
        with pytest.raises(ValueError, match=r"nu_s=.* is out of range: .*\[0, 0.5\]"):
            HalfSpaceSubstrate(0.01, nu_s=bad)
    with pytest.raises(ValueError, match=r"every=0 is out of range"):
        HalfSpaceSubstrate(0.01, every=0)
    # E_f'/E_s' = 10: lambda = 2 pi h (E_f' / 3 E_s')^(1/3) = 7.3 l0, under the 8 l0 the lattice resolves
    # the scenes refuse it (substrate.check; a Simulation takes any, to probe)
    with pytest.raises(ValueError, match=r"e_s=.*: the film would wrinkle at 7.\d+ l0, shorter than the 8 l0"):
        half_space(10).check(tf.Params(), 8, 6)
    with pytest.raises(ValueError, match="relax: FIRE runs in one kernel launch"):
        make_sim(tf.Params(), tf.PeriodicBox(8, 6), substrate=half_space(100)).relax()


@pytest.mark.slow
def test_every_threshold_of_the_closed_form_table_holds():
    """The thresholds of `python -m taichi_film.studies.wrinkles --quick`: Winkler k_z = 0.002
    and 0.0005 equibiaxial and uniaxial within 2 %, the half-space at E_f'/E_s' = 30, 300,
    3000 within 3 % (measured: at most 0.96 %, docs/physics.md), each from the growth rates
    of the box mode at 0.97 and 1.03 of the continuum's eps_c, interpolated."""
    from taichi_film.studies import wrinkles

    rows = wrinkles.table(quick=True, progress=lambda _: None)
    assert len(rows) == 7
    bad = [(r.substrate, r.quantity, r.error) for r in rows if not r.holds]
    assert not bad, bad
    assert max(abs(r.error) for r in rows) < 0.012


@pytest.mark.slow
def test_the_wavelength_and_the_amplitude_on_a_half_space_are_chen_and_hutchinsons():
    """E_f'/E_s' = 300: the fastest-growing wavelength extrapolated to threshold within 3 % of
    2 pi h (E_f' / 3 E_s')^(1/3) (measured -0.19 %), the wrinkle at rest at 1.3 eps_c (k_h = 0)
    within 5 % of h sqrt(eps / eps_c - 1) (measured +1.9 %)."""
    from taichi_film.studies import wrinkles

    params = tf.Params()
    substrate = wrinkles.half_space_for(params, 300)
    e_s = substrate.plane_strain_modulus
    eps_c, lam = wrinkling.half_space_strain(params, e_s), wrinkling.half_space_wavelength(params, e_s)
    assert wrinkles.wavelength_at_threshold(params, substrate, eps_c, lam) == pytest.approx(lam, rel=0.03)
    a, _ = wrinkles.amplitude(params, substrate, eps_c, lam, 1.3)
    assert a == pytest.approx(wrinkling.film_thickness(params) * math.sqrt(0.3), rel=0.05)


# ----------------------------------------------------------------- in the scenes
@pytest.mark.parametrize("extra, message", [
    (["--substrate-model", "winkler"], "--substrate-model winkler needs --k-z"),
    pytest.param(["--k-z", "0.002"], "--k-z=0.002 is for another --substrate-model than 'rigid'", marks=pytest.mark.slow),
    pytest.param(["--substrate-model", "winkler", "--k-z", "0.002", "--modulus-ratio", "300"],
     "--modulus-ratio=300.0 is for another --substrate-model than 'winkler' (this one takes --k-z, --roughness)", marks=pytest.mark.slow),
    (["--substrate-model", "winkler", "--k-z", "0.05"], "--k-z: k_z=0.05: the film would wrinkle at 6.24 l0, "
                                                          "shorter than the 8 l0"),
    pytest.param(["--substrate-model", "half-space", "--modulus-ratio", "10"], "--modulus-ratio: e_s=", marks=pytest.mark.slow),
    pytest.param(["--substrate-model", "half-space", "--modulus-ratio", "3e4"],
     "--modulus-ratio=30000.0: the film would wrinkle at 104.9 l0, longer than the box (19.43 l0 across)", marks=pytest.mark.slow),
    pytest.param(["--substrate-model", "half-space", "--nu-s", "0.6"], "--nu-s=0.6 is out of range", marks=pytest.mark.slow),
    pytest.param(["--substrate-model", "half-space", "--roughness", "0.5"], "--roughness=0.5 is out of range: at most 0.1", marks=pytest.mark.slow),
    (["--substrate-model", "half-space", "--adhesion", "cohesive", "--gamma", "0.01"],
     "the cohesive law holds to the rigid substrate only; add --adhesion threshold"),
])
def test_bad_compliant_substrates_are_refused_in_one_line_before_anything_is_written(tmp_path, capsys, extra,
                                                                                     message):
    from taichi_film.runs.scene import main
    from helpers import FLAGS, load, tiny

    out = tmp_path / "run"
    with pytest.raises(SystemExit) as exit_info:
        main(tiny(load("telephone_cord")), FLAGS + ["--out", str(out), *extra])
    assert exit_info.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert message in err[-1], err[-1]
    assert not out.exists()


def test_a_scene_on_a_half_space_records_it_and_reports_its_wrinkles(tmp_path, capsys):
    """A 24 x 24 telephone-cord film on a half-space of E_f'/E_s' = 30 (its wrinkles of 10.5 l0
    fit the box; --eps 0.06, 1.5 eps_c) for tau = 12: params.json records the substrate and the roughness,
    the final state has attached nodes off z = 0 and the summary line reports the wrinkles;
    the grey relief is in the title."""
    from taichi_film.runs.scene import main
    from helpers import FLAGS, load, tiny

    out = main(tiny(load("telephone_cord")), FLAGS + ["--out", str(tmp_path / "run"), "--eps", "0.06",
                                                      "--substrate-model", "half-space", "--modulus-ratio", "30",
                                                      "--roughness", "0.01"])
    record = json.loads((out / "params.json").read_text())["substrate_model"]
    assert record["kind"] == "half_space" and record["nu_s"] == 0.5 and record["roughness"] == 0.01
    assert record["e_s"] == pytest.approx(0.75 * E_F / 30)
    state = np.load(out / "final_state.npz")
    attached = state["attached"]
    assert np.count_nonzero(state["heights"].ravel()[attached.ravel()]) > 0.9 * attached.sum()
    line = capsys.readouterr().out
    assert "wrinkles of wavelength" in line or "no wrinkles (rms height" in line, line


@pytest.mark.slow
@pytest.mark.parametrize("width, first", [(4, "wrinkles"), (16, "blister")])
def test_a_narrow_debond_is_overtaken_by_wrinkles_and_a_wide_one_buckles_first(width, first):
    """Mei et al.'s choice on E_f'/E_s' = 100 (2b = lambda / sqrt3 = 9.1 l0): as eps ramps up,
    a debond 4 l0 wide is overtaken by the wrinkles, one 16 l0 wide buckles first
    (studies.wrinkles.first_mode; the map of docs/physics.md)."""
    from taichi_film.studies import wrinkles

    params = tf.Params(k_h=0.0036)
    row = wrinkles.first_mode(params, wrinkles.half_space_for(params, 100), width, size=64, both=False)
    assert row["first"] == first, row
