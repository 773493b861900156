"""Fig. 10 of Jagla, PRB 75, 085405 (2007): a single undulating telephone cord grows from the seed.

    python scenes/telephone_cord.py            # 300 x 300, to tau = 1.4e4
    python scenes/telephone_cord.py --quick    # a preview in under a minute
    python scenes/telephone_cord.py --paper    # the paper's literal values (f_max = 0.03)
    python scenes/telephone_cord.py --help     # every flag

With the paper's values (eps = 0.065, k_h = 0.01, f_max = 0.03) this implementation
grows a branching network with closed attached polygons, not a single cord (as an
independent prototype did).  The regime map (scenes/delamination_map.py) puts the
single cord at eps = 0.04-0.045 for the paper's k_h and f_max; the scene runs
eps = 0.045 and records the paper's values beside it.  At 300 x 300 it grows one
undulating cord: 2 tips, no junction, 139 l0 long at tau = 1.4e4, 26 l0 wide,
wavelength 28 l0.

Writes renders/telephone_cord/: movie.mp4, panels.png, frames/, metrics.csv,
metrics.png, final_state.npz, params.json.
"""
from taichi_film import Params
from taichi_film.scene import DelaminationScene, main

PAPER = Params(eps=0.065, k_h=0.01, k_b=0.05, k_nu=0.0, f_max=0.03, dtau=0.3)

SCENE = DelaminationScene(
    name="telephone_cord",
    figure="Fig. 10",
    description="a single undulating telephone cord grows from the seed",
    params=PAPER.replace(eps=0.045),
    paper_params=PAPER,
    note="At eps = 0.065 the seed grows into a branching network here; the regime map puts the single cord at "
         "eps = 0.04-0.045 (k_h = 0.01, f_max = 0.03).",
    snapshots=(6e2, 3.6e3, 8.4e3, 1.4e4),
    z_max=8.0,
    quick_tau=6000.0,
)

if __name__ == "__main__":
    main(SCENE)
