"""Beyond the paper: a telephone cord on a stiff substrate from a mode-dependent adhesion energy.

    python scenes/cohesive_cord.py --quick                   # 120 x 120 to tau = 2e4
    python scenes/cohesive_cord.py                           # 200 x 200 to tau = 1e5
    python scenes/cohesive_cord.py --adhesion threshold      # the paper's law on the same film
    python scenes/cohesive_cord.py --lam 0.3                 # a weaker mode dependence

Faou et al. (PRL 108, 116102, 2012): on a rigid substrate a film whose interface is much
tougher in shear than in opening grows telephone cords, the sides (loaded mostly in shear)
stopping while the front advances. Here the cohesive law (--adhesion cohesive, set by the
scene) with Hutchinson and Suo's Gamma(psi) = Gamma_I [1 + tan^2((1 - lambda) psi)],
Gamma_I = 0.6 G0, lambda = 0.1, on k_h = 1 at eps = 0.05: the paper's other mechanism,
in-plane sliding (k_h = 0.01, Fig. 10), is absent. docs/cohesive.md compares the two.
"""
from taichi_film.presets import run, scene

SCENE = scene("cohesive_cord")  # defined in taichi_film/presets/ (taichi-film list shows them all)
if __name__ == "__main__":
    run("cohesive_cord")
