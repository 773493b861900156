"""Fig. 7 of Jagla, PRB 75, 085405 (2007): a small blister grows near the seed, then delamination halts.

    python scenes/halted_blister.py            # 300 x 300, to tau = 2e5
    python scenes/halted_blister.py --quick    # a preview in under a minute
    python scenes/halted_blister.py --paper    # the paper's literal values (f_max = 0.03)
    python scenes/halted_blister.py --help     # every flag

With the paper's values (eps = 0.085, k_h = 1, f_max = 0.03) this implementation
delaminates almost completely (0.997 of a 150 x 150 film by tau = 3.5e4), like Fig. 6.
At eps = 0.085 and k_h = 1 (120 x 120, tau = 2e4): f_max = 0.05 still grows steadily
(0.28 and rising), f_max = 0.07 grows a small blister next to the seed (0.018 -> 0.021
by tau = 2,500) and then stops.  The scene therefore runs f_max = 0.07 and records the
paper's values beside it.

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
    params=PAPER.replace(f_max=0.07),
    paper_params=PAPER,
    note="With f_max = 0.03 the film delaminates almost completely here; the blister halts at f_max = 0.07.",
    snapshots=(5e3, 2e4, 3.5e4, 2e5),
    z_max=12.0,
    quick_tau=6000.0,
)

if __name__ == "__main__":
    main(SCENE)
