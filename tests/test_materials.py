"""Physical units (taichi_film.materials): the bridge of eqs. 2-3 checked against the
closed forms, the two ways of giving the mismatch and the substrate, the round trip
through the adhesion calibration, the shipped materials, and --material in a scene."""
import csv
import dataclasses
import json
import math
import re

import pytest

from taichi_film.materials import DATA, KB_RATIO, Material, available, load, mode_coefficient, quantity
from taichi_film.presets import delamination

FILM = dict(thickness="100 nm", young_modulus="200 GPa", poisson_ratio=0.25, stress="1.5 GPa",
            relaxation_length="2 um", adhesion_energy="3 J/m^2")


def test_quantities_with_units_are_read_in_si_and_bad_ones_name_the_field():
    assert quantity("thickness", "100 nm") == pytest.approx(1e-7)
    assert quantity("young_modulus", "1.2 GPa") == pytest.approx(1.2e9)
    assert quantity("adhesion_energy", "2 J/m^2") == pytest.approx(2.0)
    assert quantity("thickness", 3e-7) == 3e-7
    with pytest.raises(ValueError, match="thickness='3 kg' is not a quantity in m"):
        quantity("thickness", "3 kg")
    with pytest.raises(ValueError, match="thickness=True must be a number"):
        quantity("thickness", True)


@pytest.mark.parametrize("change, message", [
    ({"thickness": "-5 nm"}, "thickness=-5e-09 is out of range: thickness > 0"),
    ({"poisson_ratio": 0.6}, "poisson_ratio=0.6 is out of range: -1 < nu <= 1/3"),
    ({"strain": 0.01}, "give the mismatch as strain or as stress, one of them"),
    ({"substrate_stiffness": "1e15 Pa/m"}, "give the substrate as substrate_stiffness"),
    ({"adhesion_energy": "0 J/m^2"}, "adhesion_energy=0.0 is out of range"),
    ({"mode_ratio": 20.0}, "mode_ratio=20.0 is out of range: the calibration covers"),
    ({"relaxation_length": "10 nm"}, "the film is too thick for this lattice"),
])
def test_bad_materials_are_refused_naming_the_field(change, message):
    with pytest.raises(ValueError, match=message.replace("(", r"\(")):
        Material(**{**FILM, **change}).to_params()


def test_the_bridge_is_eqs_2_and_3():
    """k_s and l0 chosen so that the lattice's B d, D, nu and E_s are the film's, with the
    paper's k_b/(k_s l0^2) = 0.05."""
    m = Material(**FILM)
    p, u = m.to_params()
    h, E, nu = 1e-7, 2e11, 0.25
    assert p.k_b / (p.k_s * p.l0 ** 2) == pytest.approx(KB_RATIO)
    assert u.length == pytest.approx(h / (3 * math.sqrt((1 + nu) * KB_RATIO)))
    assert p.biaxial_modulus * u.force / u.length == pytest.approx(E * h / (1 - nu))         # B d, N/m
    assert p.bending_rigidity * u.energy == pytest.approx(E * h ** 3 / (12 * (1 - nu ** 2)))  # D, N m
    assert p.poisson_ratio == pytest.approx(nu)
    assert p.eps == pytest.approx(1.5e9 * (1 - nu) / E)
    E_s = (E * h / (1 - nu)) / 2e-6 ** 2                                                     # B d / L2^2
    assert p.substrate_stiffness * u.force / u.length ** 3 == pytest.approx(E_s)             # eq. 3, Pa/m
    gamma = mode_coefficient(4.0) * p.f_max ** 2 / p.k_b
    assert gamma * u.energy_per_area == pytest.approx(3.0)


def test_stress_or_strain_and_e_s_or_l2_give_the_same_film():
    a, _ = Material(**FILM).to_params()
    nu, E = 0.25, 2e11
    b, _ = Material(**{**FILM, "stress": None, "strain": 1.5e9 * (1 - nu) / E, "relaxation_length": None,
                       "substrate_stiffness": (E * 1e-7 / (1 - nu)) / 2e-6 ** 2}).to_params()
    for name in ("eps", "k_h", "f_max", "k_nu", "k_b"):
        assert getattr(a, name) == pytest.approx(getattr(b, name), rel=1e-12), name


@pytest.mark.parametrize("name", list(delamination.SCENES))
def test_params_to_material_and_back_is_the_identity(name):
    params = delamination.SCENES[name].params
    material = Material.from_params(params, "50 nm", "70 GPa")
    again, _ = material.to_params()
    for field in ("k_s", "k_b", "k_nu", "k_h", "f_max", "l0", "eps"):
        assert getattr(again, field) == pytest.approx(getattr(params, field), rel=1e-12), field
    back = Material.from_params(again, "50 nm", "70 GPa")
    assert back.adhesion_energy == pytest.approx(material.adhesion_energy, rel=1e-12)


def test_a_coarser_lattice_keeps_the_plate_and_inverts():
    """lattice_constant: the same B d, D, nu, E_s and Gamma on a lattice 3 times coarser,
    k_b/(k_s l0^2) down by 9, and from_params finds the lattice again from that ratio."""
    fine = Material(**FILM)
    l0 = 3 * fine.units.length
    coarse = Material(**FILM, lattice_constant=l0)
    p, u = coarse.to_params()
    q, v = fine.to_params()
    assert u.length == pytest.approx(l0) and coarse.kb_ratio == pytest.approx(KB_RATIO / 9)
    assert p.k_b / (p.k_s * p.l0 ** 2) == pytest.approx(KB_RATIO / 9)
    assert p.biaxial_modulus * u.force / u.length == pytest.approx(q.biaxial_modulus * v.force / v.length)
    assert p.bending_rigidity * u.energy == pytest.approx(q.bending_rigidity * v.energy)
    assert p.substrate_stiffness * u.force / u.length ** 3 == pytest.approx(q.substrate_stiffness * v.force / v.length ** 3)
    assert mode_coefficient(4.0) * p.f_max ** 2 / p.k_b * u.energy_per_area == pytest.approx(3.0)
    assert p.relaxation_length == pytest.approx(q.relaxation_length / 3)      # L2 is the same in metres
    back = Material.from_params(p, FILM["thickness"], FILM["young_modulus"])
    assert back.lattice_constant == pytest.approx(l0, rel=1e-12)
    assert back.adhesion_energy == pytest.approx(3.0, rel=1e-12)
    assert Material.from_params(q, FILM["thickness"], FILM["young_modulus"]).lattice_constant is None
    with pytest.raises(ValueError, match="lattice_constant=.* is out of range: at least"):
        Material(**FILM, lattice_constant=0.9 * fine.units.length)


@pytest.mark.slow
def test_the_calibration_holds_on_a_coarser_lattice():
    """Gamma k_b / f_max^2 of a straight blister hardly depends on k_b/(k_s l0^2): at 0.01
    (a lattice 2.2 times coarser) it is within 6 percent of the table measured at 0.05,
    so the coarse lattice of lattice_constant uses the same table."""
    from taichi_film.model.params import Params
    from taichi_film.studies.adhesion import straight_blister
    from taichi_film.studies.stripe import euler_threshold

    for ratio in (2.0, 4.0):
        point = straight_blister(ratio * euler_threshold(Params(k_b=0.01), 14), rows=14, k_b=0.01)
        c = point.gamma * point.k_b / point.pull ** 2
        assert c == pytest.approx(mode_coefficient(ratio), rel=0.06), (ratio, c)


def test_a_scene_runs_a_material_on_the_lattice_of_its_own_blisters():
    """on_lattice_of: k_b/(k_s l0^2) over eps is the scene's, so the film's blisters are as
    many l0 wide (widths ~ sqrt(k_b/eps)); their growth is then eps_scene/eps_film slower.
    The paper's own film is its own lattice; a film stressed past the scene is kept on
    the finest lattice."""
    cord = delamination.TELEPHONE_CORD.params
    film = Material(**FILM)                        # eps = 1.5 GPa x 0.75 / 200 GPa = 0.005625
    on = film.on_lattice_of(cord)
    assert on.kb_ratio / on.mismatch_strain == pytest.approx(cord.k_b / cord.eps, rel=1e-12)
    assert on.time_scale(cord) == pytest.approx(cord.eps / film.mismatch_strain, rel=1e-12)
    assert on.lattice_constant == pytest.approx(
        1e-7 / (3 * math.sqrt(1.25 * cord.k_b * film.mismatch_strain / cord.eps)), rel=1e-12)
    fig10 = load("paper_fig10")
    assert fig10.on_lattice_of(cord).lattice_constant is None and fig10.time_scale(cord) == pytest.approx(1.0)
    hot = Material(**{**FILM, "stress": "20 GPa"})  # eps = 0.075 > 0.065: finer than the film allows
    assert hot.on_lattice_of(cord).lattice_constant is None


def test_the_plate_estimates_are_hutchinson_and_suo():
    """half_width solves G0 (1 - sigma_c/sigma)^2 = Gamma with the clamped plate's sigma_c;
    Gamma above G0 leaves no straight blister."""
    film = Material(**FILM)
    est = film.plate_estimates()
    E, h, nu, sigma = 2e11, 1e-7, 0.25, 1.5e9
    g0 = (1 - nu ** 2) * h * sigma ** 2 / (2 * E)
    assert est["G0"] == pytest.approx(g0) and est["gamma_over_G0"] == pytest.approx(3.0 / g0)
    strong = Material(**{**FILM, "stress": "6 GPa"}).plate_estimates()   # G0 = 16 x 0.0527 J/m^2 > 3 J/m^2
    b, ratio = strong["half_width"], strong["stress_ratio"]
    sigma_c = math.pi ** 2 * E * h ** 2 / (12 * (1 - nu ** 2) * b ** 2)
    assert sigma_c * ratio == pytest.approx(6e9)
    assert strong["G0"] * (1 - 1 / ratio) ** 2 == pytest.approx(3.0)
    assert est["half_width"] is None and est["stress_ratio"] is None      # 3 J/m^2 > G0 = 0.053 J/m^2
    assert est["arrest_half_width"] is None and "no straight blister grows" in film.plate_summary()
    assert est["L2"] == pytest.approx(2e-6)
    # between G0 and 4/3 G0 the sides stop where G0 (1 - x)(1 + 3x) = Gamma, x = sigma_c / sigma < 1/3
    g0_strong = strong["G0"]
    mid = Material(**{**FILM, "stress": "6 GPa", "adhesion_energy": 1.2 * g0_strong})
    b = mid.plate_estimates()["arrest_half_width"]
    x = math.pi ** 2 * E * h ** 2 / (12 * (1 - nu ** 2) * b ** 2) / 6e9
    assert x < 1 / 3 and (1 - x) * (1 + 3 * x) == pytest.approx(1.2)
    assert "sides grow and stop at" in mid.plate_summary() and "tunnel front grows" in \
        Material(**{**FILM, "stress": "6 GPa"}).plate_summary()


def test_the_measured_table_is_read_in_si_and_checked():
    film = Material(**FILM, measured={"cord_width": "12 um", "cord_period": 3e-5, "source": "a paper"})
    assert film.measured == {"cord_width": pytest.approx(1.2e-5), "cord_period": 3e-5, "source": "a paper"}
    assert film.to_dict()["measured"]["cord_width"] == pytest.approx(1.2e-5)
    assert "measured" not in Material(**FILM).to_dict()
    with pytest.raises(ValueError, match="measured.width is not known: allowed cord_width, cord_period, source"):
        Material(**FILM, measured={"width": "1 um"})
    with pytest.raises(ValueError, match="measured.cord_width='1 GPa' is not a quantity in m"):
        Material(**FILM, measured={"cord_width": "1 GPa"})


def test_the_shipped_materials_and_the_papers_fig_10():
    assert "paper_fig10" in available()
    params, units = load("paper_fig10").to_params()
    cord = delamination.TELEPHONE_CORD.params
    assert params.eps == cord.eps and params.k_h == pytest.approx(cord.k_h, rel=1e-12)
    assert params.f_max == pytest.approx(cord.f_max, rel=1e-6) and params.dtau == cord.dtau
    assert 300 * units.length * (1 - params.eps) * 1e6 == pytest.approx(36.2, abs=0.05)  # the box in micrometres
    with pytest.raises(ValueError, match="neither a shipped material"):
        load("unobtainium")


def test_the_calibration_is_measured_and_holds_across_widths():
    """C(r) = Gamma k_b / f_max^2 rises with eps/eps_c (the edge's mode mixity); on the
    stiff substrate it is the same for 10, 14 and 20 rows within 1.2 percent up to r = 2,
    and within 10 percent up to r = 8 (wider blisters a little higher); one point of the
    table is measured again here."""
    from taichi_film.studies.adhesion import straight_blister

    rows = [{k: float(v) for k, v in r.items()} for r in csv.DictReader(open(DATA / "adhesion_calibration.csv"))]
    stiff = [r for r in rows if r["k_h"] == 1.0]
    by_ratio = {}
    for r in stiff:
        by_ratio.setdefault(round(r["eps"] / r["eps_c"], 3), []).append(r["gamma"] * r["k_b"] / r["pull"] ** 2)
    for ratio, cs in by_ratio.items():
        assert max(cs) / min(cs) < (1.012 if ratio <= 2 else 1.10), (ratio, cs)
        if ratio >= 2:
            assert cs == sorted(cs)  # 10, 14, 20 rows: the wider, the higher
    assert [mode_coefficient(r) for r in (1.25, 2.0, 4.0, 8.0)] == sorted(mode_coefficient(r) for r in (1.25, 2.0, 4.0, 8.0))
    row = next(r for r in stiff if r["rows"] == 10 and round(r["eps"] / r["eps_c"], 3) == 2.0)
    again = straight_blister(row["eps"], rows=10)
    assert again.pull == pytest.approx(row["pull"], rel=1e-6) and again.gamma == pytest.approx(row["gamma"], rel=1e-9)


def test_a_scene_with_a_material_records_it_and_draws_in_micrometres(tmp_path, capsys):
    from taichi_film.runs.scene import main
    from helpers import FLAGS, load as load_scene, tiny

    scene = tiny(load_scene("telephone_cord"))
    out = main(scene, FLAGS + ["--out", str(tmp_path / "run"), "--material", "paper_fig10"])
    record = json.loads((out / "params.json").read_text())
    assert record["material"]["name"] == "paper_fig10" and record["units"]["l0_m"] == pytest.approx(1.291e-7, rel=1e-3)
    assert record["params"]["eps"] == 0.065
    for flags, message in [(["--material", "paper_fig10", "--eps", "0.07"], "--material sets the film's parameters"),
                           (["--material", "nothing_such"], "neither a shipped material")]:
        with pytest.raises(SystemExit) as exit_:
            main(scene, FLAGS + ["--out", str(tmp_path / "bad")] + flags)
        assert exit_.value.code == 2 and message in capsys.readouterr().err
    bad = tmp_path / "film.toml"
    bad.write_text('thickness = "100 nm"\nyoung_modulus = "100 GPa"\npoisson_ratio = 0.6\nstrain = 0.01\n'
                   'relaxation_length = "2 um"\nadhesion_energy = "1 J/m^2"\n')
    with pytest.raises(SystemExit):
        main(scene, FLAGS + ["--out", str(tmp_path / "bad"), "--material", str(bad)])
    assert "poisson_ratio=0.6 is out of range" in capsys.readouterr().err and not (tmp_path / "bad").exists()


def test_a_scene_scales_a_real_film_and_compares_it_with_its_measurement(tmp_path, capsys):
    """A film at eps = 0.0065 runs on the lattice of the scene's blisters, ten times longer
    (the scene's --tau 12 unless --tau is given: here --quick's end, scaled), and the
    summary gives its width in micrometres next to the measured one."""
    from taichi_film.runs.scene import main
    from helpers import FLAGS, load as load_scene, tiny

    film = tmp_path / "film.toml"
    film.write_text('name = "film"\nthickness = "100 nm"\nyoung_modulus = "100 GPa"\npoisson_ratio = 0.3333333333333333\n'
                    'strain = 0.0065\nrelaxation_length = "5 um"\nadhesion_energy = "2 J/m^2"\n'
                    '[measured]\ncord_width = "4 um"\n')
    scene = dataclasses.replace(tiny(load_scene("telephone_cord")), quick_tau=1.2)
    flags = [f for f in FLAGS if f not in ("--tau", "12")] + ["--quick"]
    out = main(scene, flags + ["--out", str(tmp_path / "run"), "--material", str(film)])
    captured = capsys.readouterr()
    record = json.loads((out / "params.json").read_text())
    assert record["material"]["kb_ratio"] == pytest.approx(0.005)            # 0.05 x 0.0065 / 0.065
    assert record["units"]["l0_m"] == pytest.approx(1.291e-7 * math.sqrt(10), rel=1e-3)
    assert record["end_tau"] == pytest.approx(12.0)                           # 1.2 x (0.065 / 0.0065)
    assert "--material film: l0 = 408.2 nm" in captured.err and "times x10" in captured.err
    assert re.search(r"film: width [0-9.]+ um \(measured 4 um, [+-][0-9]+ %\)", captured.out), captured.out


@pytest.mark.slow
def test_a_blister_with_free_ends_grows_between_its_static_pulls():
    """The edge rule, dynamically (eps = 0.065, stiff substrate, 10 rows): let go at
    f_max = 0.052, below its most loaded node's pull (0.062), the blister stays within a
    few nodes of its size (those nodes let go and the load spreads); at 0.03, still above
    its sides' pull (0.027), it widens by rows.  Neither static pull is the threshold."""
    from taichi_film.studies.adhesion import ended_blister

    kept = ended_blister(0.065, 10, 0.052, length=30, nx=80, tau=1000.0, margin=16)
    grown = ended_blister(0.065, 10, 0.03, length=30, nx=80, tau=1000.0, margin=16)
    assert kept.side_pull == grown.side_pull and kept.max_pull == grown.max_pull
    assert kept.side_pull < 0.03 < 0.052 < kept.max_pull
    assert kept.detached_after <= 1.05 * kept.detached_before and kept.width == 10
    assert grown.width >= 14 and grown.detached_after > 1.5 * grown.detached_before


def test_a_substrate_too_stiff_for_the_lattice_is_refused_with_what_would_do():
    """L2 = sqrt(B d / E_s) below sqrt(3/2) l0 (k_h > k_s): refused, naming the lattice
    constants that would resolve it, or saying none does, and the softest E_s allowed."""
    from taichi_film.materials import describe

    cord = delamination.TELEPHONE_CORD.params
    film = Material(**{**FILM, "relaxation_length": "500 nm"})   # fine on the finest lattice (l0 = 133 nm)
    film.to_params()
    on = film.on_lattice_of(cord)                                  # l0 = 453 nm: 500 nm < sqrt(1.5) x 453 nm
    with pytest.raises(ValueError, match=r"allowed: a lattice_constant from 1\.33e-07 to 4\.08e-07 m"):
        on.to_params()
    with pytest.raises(ValueError, match="allowed: no lattice: the finest, 1.33e-07 m, is too coarse already"):
        Material(**{**FILM, "relaxation_length": "100 nm"}).to_params()
    assert "refused: the substrate relaxes the film over L2" in describe(film, cord, "Fig. 10")
    Material(**{**FILM, "relaxation_length": "500 nm", "lattice_constant": 4.0e-7}).to_params()
