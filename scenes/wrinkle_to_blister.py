"""Beyond the paper: wrinkles first, then a blister, as the strain ramps up on a soft substrate.

    python scenes/wrinkle_to_blister.py --quick              # 128 x 128 to tau = 4e4
    python scenes/wrinkle_to_blister.py                      # 256 x 256 to tau = 4e4
    python scenes/wrinkle_to_blister.py --modulus-ratio 100  # a stiffer substrate

eps ramps from 0.008 to 0.06 over tau = 4e4 (--eps-schedule) on an incompressible half-space
with E_f'/E_s' = 300: the film wrinkles at eps_c = 0.0086; the seed (a detached weak spot,
8 l0 wide) buckles once eps passes its Euler strain, and the blister that grows from it
at the calibrated f_max relaxes the wrinkles around it (Mei et al., APL 90, 151902, 2007:
which of the two modes a film takes first).
"""
from taichi_film.presets import run, scene

SCENE = scene("wrinkle_to_blister")  # defined in taichi_film/presets/ (taichi-film list shows them all)
if __name__ == "__main__":
    run("wrinkle_to_blister")
