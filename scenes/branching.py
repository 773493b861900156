"""Fig. 9 of Jagla, PRB 75, 085405 (2007): undulated blisters spread with fewer branches.

    python scenes/branching.py            # 300 x 300, to tau = 1e5
    python scenes/branching.py --quick    # a preview in under a minute
    python scenes/branching.py --paper    # the paper's literal values (f_max = 0.03)
    python scenes/branching.py --help     # every flag

With the paper's values (eps = 0.07, k_h = 0.01, f_max = 0.03) this implementation
grows the same closed polygonal network as Fig. 8 (300 x 300, tau = 1e5: fraction
0.871, 31 attached islands, 56 junctions, no free tips).  At eps = 0.07 and
f_max = 0.045 (120 x 120, tau = 8000) the seed branches once at each end and the
branches run across the box (6 tips, 4 junctions).  The scene therefore runs
f_max = 0.045 and records the paper's values beside it.

Writes renders/branching/: movie.mp4, panels.png, frames/, metrics.csv,
metrics.png, final_state.npz, params.json.
"""
from taichi_film import Params
from taichi_film.scene import DelaminationScene, main

PAPER = Params(eps=0.07, k_h=0.01, k_b=0.05, k_nu=0.0, f_max=0.03, dtau=0.3)

SCENE = DelaminationScene(
    name="branching",
    figure="Fig. 9",
    description="undulated blisters spread with fewer branches",
    params=PAPER.replace(f_max=0.045),
    paper_params=PAPER,
    note="With f_max = 0.03 the seed grows the polygonal network of Fig. 8 here; fewer branches need f_max = 0.045.",
    snapshots=(2.4e3, 5.4e3, 3.5e4, 1e5),
    z_max=8.0,
    quick_tau=8000.0,
)

if __name__ == "__main__":
    main(SCENE)
