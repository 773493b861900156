"""The five delamination scenes of Sec. III (Figs. 6-10), at the paper's numbers.

Each is a :class:`~taichi_film.runs.scene_def.DelaminationScene`: its parameters, the
paper's snapshot times, and how to draw it.  f_max is the calibrated
``CALIBRATED_F_MAX`` = sqrt(3) x 0.03 of every delamination scene (``--literal``: the
printed 0.03; why: docs/reproduction.md).  Run one with ``taichi-film run NAME`` or
``python scenes/NAME.py``.
"""
from pathlib import Path

from ..model.params import CALIBRATED_F_MAX, Params
from ..runs.scene_def import DelaminationScene
from ..studies.protocol import Seed, Stage1

__all__ = ["BRAIN_LIKE", "HALTED_BLISTER", "POLYGONAL", "BRANCHING", "TELEPHONE_CORD", "GUIDED_CORDS", "COHESIVE_CORD",
           "WRINKLES", "WRINKLE_TO_BLISTER", "SCENES"]

BRAIN_LIKE = DelaminationScene(
    name="brain_like",
    figure="Fig. 6",
    description="brain-like: the film delaminates almost completely",
    params=Params(eps=0.09, k_h=1.0, k_b=0.05, k_nu=0.0, f_max=CALIBRATED_F_MAX, dtau=0.3),
    snapshots=(5e3, 2e4, 3.5e4, 2e5),
    z_max=12.0,
    skip_rest=False,  # the network covers every row: see taichi_film.runs.scene_def.FULL_LATTICE_REASON
    quick_tau=12000.0,
)

HALTED_BLISTER = DelaminationScene(
    name="halted_blister",
    figure="Fig. 7",
    description="a small blister grows near the seed, then delamination halts",
    params=Params(eps=0.085, k_h=1.0, k_b=0.05, k_nu=0.0, f_max=CALIBRATED_F_MAX, dtau=0.3),
    snapshots=(5e3, 2e4, 3.5e4, 2e5),
    z_max=12.0,
    quick_tau=12000.0,
)

POLYGONAL = DelaminationScene(
    name="polygonal",
    figure="Fig. 8",
    description="branching undulated blisters spread everywhere, leaving attached polygons",
    params=Params(eps=0.09, k_h=0.01, k_b=0.05, k_nu=0.0, f_max=CALIBRATED_F_MAX, dtau=0.3),
    snapshots=(1.2e3, 3e3, 5.4e3, 1.8e4),
    z_max=9.0,
    skip_rest=False,  # the network covers every row: see taichi_film.runs.scene_def.FULL_LATTICE_REASON
    quick_tau=18000.0,
)

BRANCHING = DelaminationScene(
    name="branching",
    figure="Fig. 9",
    description="undulated blisters spread with fewer branches",
    params=Params(eps=0.07, k_h=0.01, k_b=0.05, k_nu=0.0, f_max=CALIBRATED_F_MAX, dtau=0.3),
    snapshots=(2.4e3, 5.4e3, 3.5e4, 1e5),
    z_max=8.0,
    quick_tau=8000.0,
)

TELEPHONE_CORD = DelaminationScene(
    name="telephone_cord",
    figure="Fig. 10",
    description="a single undulating telephone cord grows from the seed",
    params=Params(eps=0.065, k_h=0.01, k_b=0.05, k_nu=0.0, f_max=CALIBRATED_F_MAX, dtau=0.3),
    snapshots=(6e2, 3.6e3, 8.4e3, 1.4e4),
    z_max=8.0,
    quick_tau=6000.0,
)

#: Beyond the paper: below Fig. 10's strain (eps = 0.06, where the uniform film grows
#: nothing), three weak-adhesion lines 16 l0 wide at 30 degrees (f_max 0.03 on them, the
#: calibrated 0.052 elsewhere; guided_lines.png, which covers the box) steer a cord.
#: Measured at 120 x 120 to tau = 6000: 75 percent of the detached area on the lines,
#: which are 37 percent of the film; without the map, no growth.
GUIDED_CORDS = DelaminationScene(
    name="guided_cords",
    figure="beyond",
    description="telephone cords follow weak-adhesion lines of a patterned substrate",
    params=Params(eps=0.06, k_h=0.01, k_b=0.05, k_nu=0.0, f_max=CALIBRATED_F_MAX, dtau=0.3),
    snapshots=(1.5e3, 3.6e3, 8.4e3, 1.4e4),
    z_max=8.0,
    size=120,
    quick_size=120,
    quick_tau=6000.0,
    substrate_map={"file": str(Path(__file__).with_name("guided_lines.png")), "f_max": (0.03, CALIBRATED_F_MAX),
                   "resample": "nearest"},
)

#: Beyond the paper: Faou et al.'s mechanism (PRL 108, 116102, 2012) under the cohesive law.
#: On a stiff substrate (k_h = 1, where the paper's threshold grows no cord: its cords need
#: the in-plane sliding of k_h = 0.01), an interface much tougher in shear than in opening
#: (Hutchinson and Suo's Gamma(psi) = Gamma_I [1 + tan^2((1 - lambda) psi)], lambda = 0.1) lets
#: the front advance while the sides, loaded mostly in shear, stop: the blister undulates
#: as it grows.  Gamma_I = 0.6 G0 at eps = 0.05 (G0 = 2.89e-3 k_s); the peak opening force
#: f_max = 0.009 keeps the process zone two to three nodes long (docs/cohesive.md).
#: Measured at 150 x 150 to tau = 3e4: one undulating blister, fraction 0.085; with
#: Gamma_I = 0.5 G0 and lambda = 0.05 it branches, with 0.8 G0 and lambda = 0.1 it barely grows.
COHESIVE_CORD = DelaminationScene(
    name="cohesive_cord",
    figure="beyond",
    description="a telephone cord on a stiff substrate from a mode-dependent adhesion energy (Faou et al. 2012)",
    params=Params(eps=0.05, k_h=1.0, k_b=0.05, k_nu=0.0, f_max=0.009, dtau=0.3),
    snapshots=(1e4, 3e4, 6e4, 1e5),
    z_max=6.0,
    size=200,
    quick_size=120,
    quick_tau=20000.0,
    cohesive={"gamma": 0.00231, "rule": "hs", "lam": 0.1, "shear_ratio": 5.0},  # 0.8 G0 (docs/cohesive.md)
)

#: Beyond the paper: a film whose strain builds up as it is deposited (or cooled) on a
#: disordered interface.  eps ramps from 0.03, below the constant-strain growth threshold of
#: the soft substrate (0.0625 on the calibrated map, docs/reproduction.md), to 0.09 over
#: tau = 3e4; f_max varies by 20 % over xi = 4 l0 (lognormal), and small detached defects
#: (4-12 l0 long, 1.5e-3 per l0^2) stand where blisters may nucleate; the seed is one more
#: defect.  The run reports the strain of the first growth and how many seeds grew.
DEPOSITION = DelaminationScene(
    name="deposition",
    figure="beyond",
    description="the strain ramps up on a disordered interface: blisters nucleate at weak spots and spread",
    params=Params(eps=0.03, k_h=0.01, k_b=0.05, k_nu=0.0, f_max=CALIBRATED_F_MAX, dtau=0.3),
    snapshots=(7.5e3, 1.5e4, 2.25e4, 3e4),
    z_max=8.0,
    size=200,
    quick_size=120,
    quick_tau=30000.0,
    seed=Seed(length=10.0, width=10.0 / 3.0),
    loading={"points": ((0.0, 0.03), (30000.0, 0.09)), "every": 10.0},
    disorder={"spread": 0.2, "length": 4.0, "on": ("f_max",), "defects": 1.5e-3, "defect_size": (4.0, 12.0)},
)

#: Beyond the paper: a network grown from many defects at once, at a constant strain where a
#: single seed grows a polygonal network (Fig. 8's eps = 0.09 on the soft substrate); its
#: cells are the attached islands (taichi-film measure gives their sizes).
RANDOM_DEFECTS = DelaminationScene(
    name="random_defects",
    figure="beyond",
    description="a network grown from many random defects at once; its cells' sizes",
    params=Params(eps=0.09, k_h=0.01, k_b=0.05, k_nu=0.0, f_max=CALIBRATED_F_MAX, dtau=0.3),
    snapshots=(1.5e3, 4e3, 9e3, 1.8e4),
    z_max=8.0,
    size=200,
    quick_size=120,
    quick_tau=6000.0,
    seed=Seed(length=10.0, width=10.0 / 3.0),
    disorder={"defects": 1.0e-3, "defect_size": (6.0, 14.0)},
)

#: Beyond the paper: a film on a soft elastic half-space (E_f'/E_s' = 300, incompressible;
#: Chen and Hutchinson's lambda = 22.6 l0 and eps_c = 0.0086 in the model's constants, docs/
#: physics.md) at three times its wrinkling strain, with no weak spot and a detachment
#: force it never reaches (f_max = 1: the crests pull with some 1e-3): a labyrinth of
#: wrinkles grows from the film's roughness.
#: k_h = sqrt3 E_s l0^2 / 2 (eq. 3 with the half-space's E_s: the film slides in plane as
#: freely as the half-space would let it).
WRINKLES = DelaminationScene(
    name="wrinkles",
    figure="beyond",
    description="a labyrinth of wrinkles on a soft half-space (equibiaxial, three times the wrinkling strain)",
    params=Params(eps=0.026, k_h=0.0036, k_b=0.05, k_nu=0.0, f_max=1.0, dtau=0.3),
    snapshots=(2e3, 5e3, 1e4, 3e4),
    z_max=3.0,
    size=256,
    quick_size=128,
    quick_tau=12000.0,
    skip_rest=False,  # the wrinkles move everywhere
    detach_seed=False,
    substrate_model={"model": "half-space", "modulus_ratio": 300.0},
    relief=1.5,
)

#: Beyond the paper: the strain ramps up on a soft half-space (E_f'/E_s' = 100: lambda = 15.7
#: l0, eps_c = 0.0186) from 0.008 to 0.06 over tau = 4e4, with a weak spot (the seed, 8 l0
#: wide, under Mei et al.'s lambda / sqrt3 = 9.1 l0, so the film wrinkles first) and a weak
#: interface, f_max = 0.008: on a soft substrate the film pulls a blister's edge up far less
#: than on a rigid one (measured at eps = 0.04, 128^2: 0.0038 at E_f'/E_s' = 300, 0.024 at 30,
#: 0.049 rigid, the wrinkles' crests 0.0015 to 0.003), so the calibrated f_max grows nothing.
#: Measured at 128^2: wrinkles from eps ~ 0.02, the blister growing from eps = 0.038.
WRINKLE_TO_BLISTER = DelaminationScene(
    name="wrinkle_to_blister",
    figure="beyond",
    description="the strain ramps up on a soft half-space: wrinkles first, then a blister grows from a weak spot",
    params=Params(eps=0.008, k_h=0.0036, k_b=0.05, k_nu=0.0, f_max=0.008, dtau=0.3),
    snapshots=(1e4, 2e4, 3e4, 4e4),
    z_max=8.0,
    size=256,
    quick_size=128,
    quick_tau=40000.0,
    skip_rest=False,
    loading={"points": ((0.0, 0.008), (40000.0, 0.06)), "every": 10.0},
    # a weak spot barely lifted: near the wrinkling strain the film's slowest modes relax for
    # hundreds of thousands of steps, and stage 1 need not wait for them
    seed=Seed(height=0.05, noise=0.01),
    stage1=Stage1(max_steps=50_000),
    substrate_model={"model": "half-space", "modulus_ratio": 100.0},
    relief=1.5,
)

#: by name, in the paper's order
SCENES = {s.name: s for s in (BRAIN_LIKE, HALTED_BLISTER, POLYGONAL, BRANCHING, TELEPHONE_CORD, GUIDED_CORDS,
                              COHESIVE_CORD, DEPOSITION, RANDOM_DEFECTS, WRINKLES, WRINKLE_TO_BLISTER)}
