"""Beyond the paper: wrinkles first, then a blister, as the strain ramps up on a soft substrate.

    python scenes/wrinkle_to_blister.py --quick              # 128 x 128 to tau = 4e4
    python scenes/wrinkle_to_blister.py                      # 256 x 256 to tau = 4e4
    python scenes/wrinkle_to_blister.py --modulus-ratio 300  # a softer substrate: wrinkles only
    python scenes/wrinkle_to_blister.py --f-max 0.003 --modulus-ratio 300   # a blister at once

eps ramps from 0.008 to 0.06 over tau = 4e4 (--eps-schedule) on an incompressible half-space
with E_f'/E_s' = 100: the film wrinkles from eps_c = 0.0186; the seed (a detached weak spot
8 l0 wide, narrower than Mei et al.'s lambda / sqrt3 = 9.1 l0: APL 90, 151902, 2007) is
overtaken by the wrinkles, and grows into a blister at f_max = 0.008 once eps is near 0.04.
On a soft substrate the film pulls a blister's edge up far less than on a rigid one, so the
detachment force that grows the paper's patterns (0.052) grows nothing here.
"""
from taichi_film.presets import run, scene

SCENE = scene("wrinkle_to_blister")  # defined in taichi_film/presets/ (taichi-film list shows them all)
if __name__ == "__main__":
    run("wrinkle_to_blister")
