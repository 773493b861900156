"""The cohesive interface (taichi_film/model/laws/cohesive.py) held to its definition:
the work to take a node from intact to detached is Gamma(B) times its area, in opening,
in shear and mixed, under both mixed-mode rules; damage never heals; what the interface
stores plus what it has released never rises in an overdamped run; a checkpoint carries
the damage.  The threshold law is untouched (every other test runs it, bitwise as before)."""
import math

import numpy as np
import pytest

import taichi_film as tf
from taichi_film.model.laws.cohesive import CohesiveLaw, node_area

F_MAX = 0.05
K = 1.0         # k_h
K_N = 20.0      # the interface's normal stiffness; k_t = 20 = 20 k_h in both laws
LAWS = {"bk": CohesiveLaw(gamma=0.01, gamma_ii=0.03, k_n=K_N, rule="bk", eta=2.0, shear_ratio=math.sqrt(3.0)),
        "hs": CohesiveLaw(gamma=0.01, k_n=K_N, rule="hs", lam=0.3,
                          shear_ratio=math.sqrt(1.0 + math.tan(0.7 * math.pi / 2) ** 2))}
#: opening, shear, and a pull at 45 degrees to the substrate
DIRECTIONS = {"opening": (0.0, 0.0, 1.0), "shear": (1.0, 0.0, 0.0), "mixed": (0.6, 0.8, 1.0)}


def separation(law, direction):
    """A displacement along ``direction`` near which the law's node separates: in opening
    the triangle's base 2 Gamma_I A / f_max; with a slip, the base of the shear mode plus
    the substrate spring's stretch at its peak, over the slip's share of the direction; the
    nearer of the two where the pull has both."""
    d = np.asarray(direction, float) / np.linalg.norm(direction)
    f_ii = law.shear_ratio * F_MAX
    opening = 2.0 * law.gamma * node_area() / F_MAX
    slip = math.hypot(d[0], d[1])
    shear = (2.0 * law.gamma_shear * node_area() / f_ii + f_ii / K) / slip if slip > 0 else math.inf
    return min(opening / d[2] if d[2] > 0 else math.inf, shear), d


def pull_film(make_sim, law, direction, steps=1200, back=None):
    """A periodic film pulled off its substrate uniformly (no film force: every bond keeps
    its length), a small step at a time: (pulled distances, damage, dissipated per node)."""
    params = tf.Params(eps=0.0, k_h=K, f_max=F_MAX, dtau=1e-3)
    sim = make_sim(params, tf.PeriodicBox(8, 8), cohesive=law)
    s_f, d = separation(law, direction)
    path = np.linspace(0.0, 1.05 * s_f, steps)
    if back is not None:
        path = np.concatenate([path[:int(back * steps)], path[int(back * steps)::-1]])
    damage, u = [], np.zeros((sim.nodes, 3))
    for s in path:
        u[:] = s * d
        sim.set_displacements(u)
        sim.step(1)
        damage.append(sim.damage())
    return sim, path, np.array(damage), sim.dissipated() / sim.nodes


def test_damage_never_heals_and_a_damaged_node_reloads_along_its_secant(make_sim):
    law = LAWS["bk"]
    sim, path, damage, _ = pull_film(make_sim, law, DIRECTIONS["opening"], back=0.3)
    top = int(np.argmax(path))  # the farthest pull; then back to the substrate
    assert 0 < damage[top, 0] < 1 and path[-1] == 0
    np.testing.assert_array_equal(damage[top:], np.broadcast_to(damage[top], damage[top:].shape))  # unloading
    assert sim.attached().all() and sim.damage()[0] == damage[top, 0]
    # the pull it takes to hold the node at u is the secant's: (1 - d) k_n z, and k_eff u_x
    # (the paper's k_h in series with the damaged interface)
    u = np.zeros((sim.nodes, 3))
    u[:, 0], u[:, 2] = 0.002, 0.01
    sim.set_displacements(u)
    d = damage[top, 0]
    assert sim.forces()[0, 2] == pytest.approx(-(1 - d) * K_N * 0.01, rel=1e-12)
    k_eff = K * law.k_t * (1 - d) / (law.k_t * (1 - d) + K * d)
    assert sim.forces()[0, 0] == pytest.approx(-k_eff * 0.002, rel=1e-12) and k_eff < K


def test_stored_plus_released_energy_never_rises_as_a_blister_grows(make_sim):
    """A compressed film with a lifted seed, cohesive law, f64: elastic + interface
    energy + what the interface released never rises (measured: every one of the 400
    steps lowered it), while the detached fraction grows from 0.19 to 0.43."""
    from helpers import seed_blister

    law = CohesiveLaw(gamma=1e-3)  # the stiff substrate of Figs. 6-7 (k_h = 1), the default k_n
    sim = make_sim(tf.Params(eps=0.09, k_h=1.0, k_b=0.05, f_max=0.02), tf.PeriodicBox(24, 24), cohesive=law)
    seed_blister(sim, radius=5.0, stage1_steps=300)
    before = sim.delaminated_fraction()
    total = [sim.energy() + sim.dissipated()]
    for _ in range(400):
        sim.step(1)
        total.append(sim.energy() + sim.dissipated())
    total = np.array(total)
    assert sim.delaminated_fraction() > before, "the case must detach nodes"
    assert sim.dissipated() > 0
    assert np.diff(total).max() <= 1e-12 * abs(total).max()


@pytest.mark.parametrize("precision, n", [("f64", 24), pytest.param("f32", 48, marks=pytest.mark.slow)])
def test_the_lane_step_is_the_per_node_step_under_the_cohesive_law(make_sim, precision, n):
    """A growing blister (eps = 0.09, k_h = 1, Gamma_II = 3 Gamma_I) 400 steps on the lane
    step and on the per-node step: the same nodes detach, displacements, damage and released
    energy agree to round-off (measured: 5e-16 / 4e-15 in f64, 2e-7 / 2e-6 in f32); skipping
    rows at rest with rest_delta = 0 is bitwise the full lane step."""

    law = CohesiveLaw(gamma=1e-3, gamma_ii=3e-3)
    params = tf.Params(eps=0.09, k_h=1.0, k_b=0.05, f_max=0.02)
    runs = {}
    for name, kw in (("nodes", {"layout": "nodes"}), ("lanes", {"layout": "lanes"}),
                     ("rest", {"layout": "lanes", "rest_delta": 0.0})):
        runs[name] = cohesive_blister(make_sim, params, law, n, precision, **kw)
    nodes, lanes, rest = runs["nodes"], runs["lanes"], runs["rest"]
    assert nodes[5] is None and lanes[5] and rest[5]
    assert nodes[0] > 0 and lanes[0] == nodes[0]
    np.testing.assert_array_equal(lanes[1], nodes[1])
    tol = {"f64": 1e-12, "f32": 1e-5}[precision]
    assert np.abs(lanes[2] - nodes[2]).max() <= tol * np.abs(nodes[2]).max()
    assert np.abs(lanes[3] - nodes[3]).max() <= 10 * tol
    assert lanes[4] == pytest.approx(nodes[4], rel=10 * tol)
    for a, b in zip(rest[1:5], lanes[1:5]):
        np.testing.assert_array_equal(a, b)


def cohesive_blister(make_sim, params, law, n, precision, **kw):
    """(detached, status, displacements, damage, released energy, lanes) of a blister grown 400 steps."""
    from helpers import seed_blister

    sim = make_sim(params, tf.PeriodicBox(n, n), precision=precision, cohesive=law, **kw)
    seed_blister(sim, radius=5.0, stage1_steps=300)
    detached = sim.step(400)
    return detached, sim.status(), sim.displacements(), sim.damage(), sim.dissipated(), sim.lanes


@pytest.mark.slow
@pytest.mark.parametrize("precision, n", [("f64", 24), ("f32", 48)])
def test_skipping_tiles_is_the_per_node_step_under_the_cohesive_law(make_sim, precision, n):
    """The tiles (consecutive lanes) skipping at rest with rest_delta = 0 against the per-node
    step, on the blister above: the same nodes detach, displacements and damage agree to
    round-off (a shift of the lanes across a cell edge taken wrong would not)."""
    law = CohesiveLaw(gamma=1e-3, gamma_ii=3e-3)
    params = tf.Params(eps=0.09, k_h=1.0, k_b=0.05, f_max=0.02)
    nodes = cohesive_blister(make_sim, params, law, n, precision, layout="nodes")
    tiles = cohesive_blister(make_sim, params, law, n, precision, layout="tiles", rest_delta=0.0)
    tol = {"f64": 1e-12, "f32": 1e-5}[precision]
    assert tiles[5] and nodes[0] > 0 and tiles[0] == nodes[0]
    np.testing.assert_array_equal(tiles[1], nodes[1])
    assert np.abs(tiles[2] - nodes[2]).max() <= tol * np.abs(nodes[2]).max()
    assert np.abs(tiles[3] - nodes[3]).max() <= 10 * tol


def test_a_checkpoint_carries_the_damage(make_sim):
    law = LAWS["bk"]
    sim, *_ = pull_film(make_sim, law, DIRECTIONS["mixed"], steps=400, back=0.5)
    arrays = sim.state_arrays()
    assert {"damage", "k_h0", "dissipated"} <= set(arrays) and 0 < arrays["damage"].max() < 1
    other = make_sim(sim.params, tf.PeriodicBox(8, 8), cohesive=law)
    other.load_state_arrays(arrays)
    for s in (sim, other):
        u = s.displacements()
        u[:, 2] += 0.05
        s.set_displacements(u)
        s.step(20)
    np.testing.assert_array_equal(sim.state_arrays()["damage"], other.state_arrays()["damage"])
    np.testing.assert_array_equal(sim.displacements(), other.displacements())
    missing = {k: v for k, v in arrays.items() if k != "damage"}
    with pytest.raises(ValueError, match="state damage is missing"):
        other.load_state_arrays(missing)


def test_a_node_given_twice_the_gamma_releases_twice_the_work(make_sim):
    """Per-node Gamma (Simulation.set_gamma, a substrate map's toughness): a film whose left
    half has 2 Gamma, pulled open uniformly, releases 2 Gamma A per node there and Gamma A on
    the right (each to 1 %), and its right half detaches first."""
    law = LAWS["bk"]
    params = tf.Params(eps=0.0, k_h=K, f_max=F_MAX, dtau=0.01)
    sim = make_sim(params, tf.PeriodicBox(8, 8), cohesive=law)
    left = np.tile(np.arange(8) < 4, 8)
    sim.set_gamma(np.where(left, 2 * law.gamma, law.gamma))
    np.testing.assert_allclose(sim.gamma(), np.where(left, 0.02, 0.01))
    s_f, d = separation(law, DIRECTIONS["opening"])
    gone = None
    for s in np.linspace(0.0, 2.1 * s_f, 2400):
        sim.set_displacements(np.broadcast_to(s * d, (sim.nodes, 3)).copy())
        sim.step(1)
        if gone is None and sim.detached().any():
            gone = sim.detached()
    assert sim.detached().all() and not gone[left].any() and gone[~left].all()
    released = sim.state_arrays()["dissipated"].reshape(-1)
    np.testing.assert_allclose(released[left], 2 * law.gamma * node_area(), rtol=1e-2)
    np.testing.assert_allclose(released[~left], law.gamma * node_area(), rtol=1e-2)
    arrays = sim.state_arrays()
    other = make_sim(params, tf.PeriodicBox(8, 8), cohesive=law)
    other.load_state_arrays(arrays)
    np.testing.assert_array_equal(other.gamma(), sim.gamma())


def test_a_per_node_gamma_that_would_snap_is_refused_naming_the_node(make_sim):
    law = CohesiveLaw(gamma=0.01, k_n=10.0)
    sim = make_sim(tf.Params(eps=0.0, k_h=1.0, f_max=F_MAX, dtau=0.01), tf.PeriodicBox(8, 8), cohesive=law)
    values = np.full(sim.nodes, 0.01)
    values[5] = 1e-5
    with pytest.raises(ValueError, match=r"gamma=1e-05 at node 5 is out of range: .* use gamma >= 0.000144"):
        sim.set_gamma(values)
    with pytest.raises(ValueError, match=r"gamma=-1.0 is out of range: finite and > 0"):
        sim.set_gamma(-1.0)
    with pytest.raises(ValueError, match="at node 0 is out of range"):  # f_max raised until Gamma snaps
        sim.set_f_max(np.where(np.arange(sim.nodes) == 0, 0.5, F_MAX))
    np.testing.assert_array_equal(sim.gamma(), 0.01)  # nothing changed


@pytest.mark.parametrize("kwargs, message", [
    ({"gamma": 0.0}, "gamma=0.0 is out of range: gamma > 0"),
    ({"gamma": float("nan")}, "gamma=nan must be a finite number"),
    ({"gamma": 0.01, "k_n": 1e5}, "k_n=100000.0 is out of range: k_n <= 10000"),
    ({"gamma": 0.01, "shear_ratio": 5.0}, "shear_ratio=5.0 is out of range with k_n=1000.0: .* k_t .* = 2.5e[+]04"),
    # the bound itself, reached where k_t stays small (a soft k_n, a tough mode II)
    ({"gamma": 0.01, "gamma_ii": 2.0, "k_n": 100.0, "shear_ratio": 100.5}, "shear_ratio=100.5 is out of range: shear_ratio <= 100"),
    ({"gamma": 0.01, "rule": "linear"}, "rule='linear' is not known"),
    ({"gamma": 0.01, "eta": -1.0}, "eta=-1.0 is out of range"),
    ({"gamma": 0.01, "rule": "hs"}, "rule='hs' needs lam in"),
    ({"gamma": 0.01, "rule": "hs", "lam": 0.0}, "lam=0.0 is out of range"),
    ({"gamma": 0.01, "rule": "hs", "lam": 0.5, "gamma_ii": 0.02}, "gamma_ii=0.02 is set by lam"),
    ({"gamma": 0.01, "rule": "hs", "lam": 0.5, "eta": 3.0}, "eta=3.0 is the Benzeggagh-Kenane rule's exponent"),
    ({"gamma": 0.01, "lam": 0.5}, "lam is the Hutchinson-Suo rule's"),
    ({"gamma": True}, "gamma=True must be a finite number"),
])
def test_bad_constants_are_refused_naming_them(kwargs, message):
    with pytest.raises(ValueError, match=message.replace("(", r"\(")):
        CohesiveLaw(**kwargs)


def test_a_law_that_would_float_or_snap_is_refused_with_what_would_do(make_sim):
    with pytest.raises(ValueError, match=r"k_n=1.0 is out of range: .* rise by f_max/k_n = 0.05 l0 .* use k_n >= 5"):
        CohesiveLaw(gamma=0.01, k_n=1.0).check(F_MAX, 1.0)
    with pytest.raises(ValueError, match=r"gamma=1e-05 is out of range: .* would snap .* use gamma >= 0.000144"):
        CohesiveLaw(gamma=1e-5, k_n=10.0).check(F_MAX, 1.0)
    with pytest.raises(ValueError, match="would snap"):
        make_sim(tf.Params(f_max=F_MAX, k_h=10.0), tf.PeriodicBox(8, 8), cohesive=CohesiveLaw(gamma=1e-7))
    # the interface must be stiff beside the substrate, or damaging it would spend the substrate's energy
    with pytest.raises(ValueError, match=r"k_h=200 is out of range for the cohesive law: .* k_t = 1000 .* use k_n >= 2000"):
        make_sim(tf.Params(f_max=F_MAX, k_h=200.0), tf.PeriodicBox(8, 8), cohesive=CohesiveLaw(gamma=0.01))
    with pytest.raises(ValueError, match=r"shear_ratio=0.2 is out of range: .* slip by f_II/k_t = 0.0125 l0"):
        CohesiveLaw(gamma=0.01, k_n=20.0, shear_ratio=0.2).check(F_MAX, 0.01)
    with pytest.raises(ValueError, match="semi-implicit"):
        make_sim(tf.Params(f_max=F_MAX), tf.PeriodicBox(8, 8), cohesive=LAWS["bk"], scheme="explicit")


def test_a_scene_runs_the_cohesive_law_and_records_it(tmp_path, monkeypatch, capsys):
    """`--adhesion cohesive` through the command line: params.json
    records the law, final_state.npz holds the damage (1 on the detached nodes, between 0 and 1 in
    the process zone around them) and what the interface released, and
    `measure` reads it.  The [cohesive] table of --params gives the same law."""
    import json

    from taichi_film.cli import main

    monkeypatch.chdir(tmp_path)
    (tmp_path / "tiny.toml").write_text("[seed]\nlength = 8\nwidth = 4\n[stage1]\ncheck_steps = 50\nmax_steps = 100\n")
    flags = ["--size", "50", "--tau", "30", "--precision", "f64", "--threads", "2", "--no-progress",
             "--params", "tiny.toml", "--frame-every", "15", "--metrics-every", "15"]
    assert main(["run", "brain_like", *flags, "--adhesion", "cohesive", "--gamma", "0.005", "--k-n", "20"]) == 0
    out = tmp_path / "renders" / "brain_like"
    record = json.loads((out / "params.json").read_text())
    assert record["adhesion"]["adhesion"] == "cohesive" and record["adhesion"]["gamma"] == 0.005
    from taichi_film.presets import scene as preset
    assert record["adhesion"]["k_n"] == 20.0 and record["rest"]["skipping"] is preset("brain_like").skip_rest
    with np.load(out / "final_state.npz") as d:
        damage, detached = d["damage"], d["detached"]
        assert float(d["dissipated"]) > 0
    assert (damage[detached] == 1).all() and ((damage > 0) & (damage < 1)).any()  # a process zone
    capsys.readouterr()
    assert main(["measure", "renders/brain_like"]) == 0
    from taichi_film.presets import scene
    from taichi_film.runs.settings import settings_from_args
    from taichi_film.runs.scene_flags import build_parser

    (tmp_path / "law.toml").write_text((tmp_path / "tiny.toml").read_text() + "[cohesive]\ngamma = 0.005\nk_n = 20\n")
    flags[flags.index("tiny.toml")] = "law.toml"
    brain = scene("brain_like")
    again = settings_from_args(brain, build_parser(brain).parse_args(flags))
    assert again.cohesive.record() == record["adhesion"]  # the table gives the same law


def test_a_substrate_map_gives_each_node_its_gamma(tmp_path, monkeypatch):
    """--map-gamma: a map half black, half white gives Gamma_I = LO and HI on the two halves
    (final_state.npz's gamma, recorded in params.json); under the threshold law it is refused."""
    import json

    import imageio.v2 as imageio

    from taichi_film.cli import main
    from taichi_film.presets import scene
    from taichi_film.runs.settings import UsageError, settings_from_args
    from taichi_film.runs.scene_flags import build_parser

    monkeypatch.chdir(tmp_path)
    picture = np.zeros((8, 8), np.uint8)
    picture[:, 4:] = 255
    imageio.imwrite(tmp_path / "halves.png", picture)
    (tmp_path / "tiny.toml").write_text("[seed]\nlength = 8\nwidth = 4\n[stage1]\ncheck_steps = 50\nmax_steps = 100\n")
    flags = ["--size", "50", "--tau", "6", "--precision", "f64", "--threads", "2", "--no-progress",
             "--params", "tiny.toml", "--substrate-map", "halves.png", "--map-resample", "nearest",
             "--frame-every", "3", "--metrics-every", "3"]
    brain = scene("brain_like")
    with pytest.raises(UsageError, match="--map-gamma .* is the cohesive law's"):
        settings_from_args(brain, build_parser(brain).parse_args(flags + ["--map-gamma", "0.005", "0.05"]))
    with pytest.raises(UsageError, match=r"--map-gamma: gamma=\[0.0, 0.05\] is out of range"):
        settings_from_args(brain, build_parser(brain).parse_args(flags + ["--adhesion", "cohesive", "--gamma", "0.005",
                                                                          "--map-gamma", "0", "0.05"]))
    assert main(["run", "brain_like", *flags, "--adhesion", "cohesive", "--gamma", "0.005",
                 "--map-gamma", "0.005", "0.05"]) == 0
    out = tmp_path / "renders" / "brain_like"
    assert json.loads((out / "params.json").read_text())["substrate_map"]["gamma"] == [0.005, 0.05]
    with np.load(out / "final_state.npz") as d:
        gamma, column = d["gamma"], np.arange(d["gamma"].size) % int(d["nx"])
    assert set(np.round(gamma, 6)) == {0.005, 0.05}
    assert (gamma[column < 20] == 0.005).all() and (gamma[column > 30] == 0.05).all()


def test_the_cohesive_cord_scene_carries_its_law_and_the_flags_change_it():
    """cohesive_cord runs the cohesive law by default (Hutchinson-Suo, lambda = 0.1, Gamma_I =
    0.8 G0 at its eps); a flag changes one constant and keeps the others; --adhesion threshold
    runs the paper's law on the same film."""
    from taichi_film.presets import scene
    from taichi_film.runs.settings import settings_from_args
    from taichi_film.runs.scene_flags import build_parser
    from taichi_film.model.plate import G0

    cord = scene("cohesive_cord")
    parse = lambda *flags: settings_from_args(cord, build_parser(cord).parse_args(["--size", "50", *flags]))  # noqa
    law = parse().cohesive
    assert (law.rule, law.lam, law.shear_ratio) == ("hs", 0.1, 5.0)
    assert law.gamma / G0(cord.params) == pytest.approx(0.8, abs=0.01)
    changed = parse("--lam", "0.3").cohesive
    assert changed.lam == 0.3 and changed.gamma == law.gamma
    bk = parse("--rule", "bk", "--gamma-ii", "0.01").cohesive  # another rule: the scene's lam goes
    assert (bk.rule, bk.lam, bk.gamma_ii, bk.gamma) == ("bk", None, 0.01, law.gamma)
    assert parse("--adhesion", "threshold").cohesive is None


def test_a_map_point_runs_the_cohesive_law_at_a_fixed_gamma_over_g0():
    """delamination_map --adhesion cohesive: each point's Gamma_I is gamma_over_g0 x G0 of its
    own eps, recorded with the point; a law that would snap is refused before anything runs."""
    from taichi_film.presets.delamination_map import main as map_main
    from taichi_film.model.plate import G0
    from taichi_film.studies.regimes import delamination_point

    r = delamination_point(eps=0.06, k_h=1.0, f_max=0.02, size=50, end_tau=50.0, min_tau=10.0,
                           gamma_over_g0=0.5)
    assert r["adhesion"]["adhesion"] == "cohesive"
    assert r["adhesion"]["gamma"] == pytest.approx(0.5 * G0(tf.Params(eps=0.06)), rel=1e-12)
    assert delamination_point(eps=0.06, k_h=1.0, f_max=0.02, size=50, end_tau=50.0, min_tau=10.0)["adhesion"] is None
    with pytest.raises(SystemExit) as exit_:
        map_main(["--adhesion", "cohesive", "--k-h", "0.01", "--eps", "0.05", "0.07", "0.01", "--f-max", "5"])
    assert exit_.value.code == 2


def test_the_cohesive_map_has_a_line_per_substrate_and_gamma_with_its_own_shear_ratio():
    """--gamma-over-g0 G1 G2 with --shear-ratio per --k-h: a line of points per (k_h, Gamma/G0),
    each with its k_h's shear ratio (1, the default, left out of the stored keys); the map's
    lines and boundaries are told apart by Gamma/G0; a shear ratio per k_h of the wrong count
    is refused."""
    from taichi_film.presets.delamination_map import build_parser, check, map_points
    from taichi_film.studies.regimes import boundaries, map_lines

    parser = build_parser()
    args = parser.parse_args(["--adhesion", "cohesive", "--gamma-over-g0", "0.5", "1.1", "--k-h", "1", "0.01",
                              "--shear-ratio", "1", "0.15", "--eps", "0.05", "0.06", "0.01", "--f-max", "0.02",
                              "--also", "none"])
    check(args, parser)
    points = map_points(args, parser)
    lines = {(p["k_h"], p["gamma_over_g0"], p.get("shear_ratio")) for p in points}
    assert lines == {(1.0, 0.5, None), (1.0, 1.1, None), (0.01, 0.5, 0.15), (0.01, 1.1, 0.15)} and len(points) == 8
    rows = [{"eps": e, "k_h": k, "end_tau": 1e5, "gamma_over_g0": g, "morphology": m}
            for (k, g, m) in ((1.0, 0.5, "almost_complete"), (1.0, 1.1, "no_growth")) for e in (0.05, 0.06)]
    rows[-1] = {**rows[-1], "morphology": "growing_blister"}
    assert map_lines(rows) == [(1.0, 1e5, 0.5), (1.0, 1e5, 1.1)]
    assert [(b["gamma_over_g0"], b["below"], b["above"]) for b in boundaries(rows)] == [
        (1.1, "no_growth", "growing_blister")]
    bad = parser.parse_args(["--adhesion", "cohesive", "--k-h", "1", "0.1", "0.01", "--shear-ratio", "1", "0.5"])
    with pytest.raises(SystemExit) as exit_:
        check(bad, parser)
    assert exit_.value.code == 2


def test_a_material_gives_the_cohesive_law_its_measured_gamma_without_a_calibration(capsys):
    """--material runs the cohesive law by default: Gamma is the film's adhesion energy in
    the model's units (J/m^2 over k_s), not the calibration's f_max, also on the soft
    substrate of Fig. 10 (k_h = 0.01: the law's onset does not grow as 1/k_h); --adhesion
    threshold runs the paper's law, and the note says how uncertain its Gamma is."""
    from taichi_film.presets import scene
    from taichi_film.runs.settings import settings_from_args
    from taichi_film.runs.scene_flags import build_parser

    cord = scene("telephone_cord")
    parser = build_parser(cord)
    base = ["--material", "paper_fig10", "--size", "50", "--tau", "3"]
    settings = settings_from_args(cord, parser.parse_args(base))
    m, units = settings.material, settings.units
    assert settings.params.k_h == pytest.approx(0.01, rel=1e-9)
    assert settings.cohesive.gamma == pytest.approx(m.adhesion_energy / units.energy_per_area, rel=1e-12)
    assert settings.cohesive.shear_ratio == 1.0 and settings.params.f_max == m.to_params()[0].f_max
    assert "the cohesive law at the film's measured Gamma_I = 222.5 J/m^2" in settings.law_note
    threshold = settings_from_args(cord, parser.parse_args(base + ["--adhesion", "threshold"]))
    assert threshold.cohesive is None and "uncertain by that factor" in threshold.law_note
    assert settings_from_args(cord, parser.parse_args(["--size", "50"])).law_note is None


def test_a_materials_own_shear_toughness_and_strength_make_the_law(tmp_path):
    """A film's adhesion_energy_ii or mode_lambda sets the law's shear part, its
    interface_strength the peak force (strength x node area over the unit of force), all
    in the model's units; flags win over the film; giving both shear inputs is refused."""
    from taichi_film.materials import Material
    from taichi_film.presets import scene
    from taichi_film.runs.settings import settings_from_args
    from taichi_film.runs.scene_flags import build_parser

    film = dict(thickness="100 nm", young_modulus="100 GPa", strain=0.065, substrate_stiffness="6e15 Pa/m",
                adhesion_energy="20 J/m^2")
    with pytest.raises(ValueError, match="adhesion_energy_ii .* or mode_lambda .*not both"):
        Material(**film, adhesion_energy_ii="30 J/m^2", mode_lambda=0.3)
    with pytest.raises(ValueError, match=r"mode_lambda=1.5 is out of range: 0 < lambda <= 1"):
        Material(**film, mode_lambda=1.5)
    cord = scene("telephone_cord")
    parser = build_parser(cord)

    def law_of(extra: str, *flags):
        path = tmp_path / "film.toml"
        path.write_text("\n".join(f"{k} = {v!r}" for k, v in film.items()) + "\n" + extra)
        s = settings_from_args(cord, parser.parse_args(["--material", str(path), "--size", "50", "--tau", "3", *flags]))
        return s, s.units.energy_per_area

    s, unit = law_of('adhesion_energy_ii = "50 J/m^2"\ninterface_strength = "2 GPa"\n')
    assert s.cohesive.gamma == pytest.approx(20.0 / unit, rel=1e-12)
    assert s.cohesive.gamma_ii == pytest.approx(50.0 / unit, rel=1e-12) and s.cohesive.rule == "bk"
    l0, force = s.units.length, s.units.force
    assert s.params.f_max == pytest.approx(2e9 * math.sqrt(3) / 2 * l0 ** 2 / force, rel=1e-12)
    s, unit = law_of("mode_lambda = 0.3\n")
    assert (s.cohesive.rule, s.cohesive.lam) == ("hs", 0.3)
    assert s.params.f_max == s.material.to_params()[0].f_max  # no strength: the calibration's peak
    s, unit = law_of("mode_lambda = 0.3\n", "--rule", "bk", "--gamma-ii", "0.05")
    assert (s.cohesive.rule, s.cohesive.gamma_ii) == ("bk", 0.05) and s.cohesive.gamma == pytest.approx(20.0 / unit)


def test_material_run_checks_every_quick_run_first_and_reports_against_plate_theory(tmp_path, capsys):
    """taichi-film material NAME --run: a bad flag of a run is refused naming the law before
    any run starts; the report says plate theory's verdict and, per run, whether it agrees
    (a run that grew nothing beside Gamma > 4/3 G0 agrees, one that grew differs)."""
    from taichi_film.cli import main
    from taichi_film.materials import load
    from taichi_film.runs.material_runs import report

    out = tmp_path / "runs"
    assert main(["material", "paper_fig10", "--run", "cohesive", "--size", "60", "--shear-ratio", "50", "--out",
                 str(out)]) == 2
    err = capsys.readouterr().err
    assert "--run cohesive" in err and "shear_ratio=50.0 is out of range with k_n=1000.0" in err and not out.exists()
    assert main(["material", "paper_fig10", "--tau", "5"]) == 2
    assert "--tau=5.0 is --run's" in capsys.readouterr().err
    fig10 = load("paper_fig10")  # Gamma/G0 = 5.3: plate theory grows nothing
    runs = [{"law": "threshold", "ran": True, "class": "single_cord", "fraction": 0.2, "grows": True, "size": 120,
             "end_tau": 6000.0, "f_max": 0.052, "adhesion": None, "energy_per_area": None},
            {"law": "cohesive", "ran": True, "class": "no_growth", "fraction": 0.02, "grows": False, "size": 120,
             "end_tau": 6000.0, "f_max": 0.052, "adhesion": {"gamma": 0.0257, "rule": "bk", "shear_ratio": 0.4},
             "energy_per_area": 8660.0}]
    text = report(fig10, runs, "telephone_cord")
    assert "does not grow on a rigid substrate (Gamma/G0 = 5.27)" in text
    assert "single_cord, fraction 0.200: grows, differs from plate theory" in text
    assert "Gamma_I = 0.0257 = 222.6 J/m^2" in text and "no_growth, fraction 0.020: does not grow, agrees" in text
