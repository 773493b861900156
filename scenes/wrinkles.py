"""Beyond the paper: a labyrinth of wrinkles on a soft elastic half-space.

    python scenes/wrinkles.py --quick                        # 128 x 128 to tau = 1.2e4
    python scenes/wrinkles.py                                # 256 x 256 to tau = 3e4
    python scenes/wrinkles.py --modulus-ratio 1000           # a softer substrate: longer wrinkles
    python scenes/wrinkles.py --substrate-model winkler --k-z 0.002

The film of the paper (k_b = 0.05, nu = 1/3) on an incompressible half-space with
E_f'/E_s' = 300 (--modulus-ratio), at eps = 0.026, three times its wrinkling strain: the
film is attached everywhere and never detaches; wrinkles of Chen and Hutchinson's
wavelength 2 pi h (E_f' / 3 E_s')^(1/3) = 22.6 l0 grow from its roughness and order into a
labyrinth. The attached film is drawn in greys of its height. docs/physics.md has the
closed forms and the table of the model against them.
"""
from taichi_film.presets import run, scene

SCENE = scene("wrinkles")  # defined in taichi_film/presets/ (taichi-film list shows them all)
if __name__ == "__main__":
    run("wrinkles")
