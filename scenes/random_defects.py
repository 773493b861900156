"""Beyond the paper: a network grown from many random defects at once.

    python scenes/random_defects.py --quick                   # 120 x 120 to tau = 6000
    python scenes/random_defects.py                           # 200 x 200 to tau = 1.8e4
    python scenes/random_defects.py --defects 0.003           # more defects
    taichi-film measure renders/random_defects                # the network's cells

At Fig. 8's strain on the soft substrate (eps = 0.09, k_h = 0.01) one seed grows a
polygonal network. Here defects (1e-3 per l0^2, 6-14 l0 long, at random places and
angles) grow at once; the attached islands they leave are the network's cells, whose areas
`taichi-film measure` reports (docs/ensembles.md).
"""
from taichi_film.presets import run, scene

SCENE = scene("random_defects")  # defined in taichi_film/presets/ (taichi-film list shows them all)
if __name__ == "__main__":
    run("random_defects")
