"""Fig. 7 of Jagla, PRB 75, 085405 (2007): a small blister grows near the seed, then delamination halts.

    python scenes/halted_blister.py            # 300 x 300, to tau = 2e5
    python scenes/halted_blister.py --quick    # a preview in under a minute
    python scenes/halted_blister.py --paper    # the paper's literal values (f_max = 0.03)
    python scenes/halted_blister.py --help     # every flag

With the paper's values (eps = 0.085, k_h = 1, f_max = 0.03) this implementation
delaminates almost completely (0.992 of a 300 x 300 film by tau = 3.5e4), like Fig. 6.
The regime map (scenes/delamination_map.py) puts the halted blister at eps = 0.05 for
the paper's k_h and f_max (no growth below, almost complete from 0.06).  The scene
runs eps = 0.05 and records the paper's values beside it.  At 300 x 300 the blister
grows from 0.0027 to 0.0068 of the film (2.5 times the seed) by tau = 6,000 and then
does not change up to tau = 2e5.

Writes renders/halted_blister/: movie.mp4, panels.png, frames/, metrics.csv,
metrics.png, final_state.npz, params.json.
"""
from taichi_film import Params
from taichi_film.scene import DelaminationScene, main

PAPER = Params(eps=0.085, k_h=1.0, k_b=0.05, k_nu=0.0, f_max=0.03, dtau=0.3)

SCENE = DelaminationScene(
    name="halted_blister",
    figure="Fig. 7",
    description="a small blister grows near the seed, then delamination halts",
    params=PAPER.replace(eps=0.05),
    paper_params=PAPER,
    note="At eps = 0.085 the film delaminates almost completely here; the regime map puts the halted blister at "
         "eps = 0.05 (k_h = 1, f_max = 0.03).",
    snapshots=(5e3, 2e4, 3.5e4, 2e5),
    z_max=12.0,
    quick_tau=12000.0,
)

if __name__ == "__main__":
    main(SCENE)
