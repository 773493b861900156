"""Beyond the paper: the strain builds up on a disordered interface, and blisters nucleate.

    python scenes/deposition.py --quick                       # 120 x 120, the same ramp
    python scenes/deposition.py                               # 200 x 200, eps 0.03 -> 0.09 over tau = 3e4
    python scenes/deposition.py --eps-schedule 0:0.03 1e4:0.09 --tau 1e4     # a faster ramp
    python scenes/deposition.py --disorder-spread 0.4         # a rougher interface

A film deposited (or cooled) on its substrate is not compressed at once: its mismatch
strain rises, and blisters nucleate where the interface is weakest. Here eps ramps from
0.03, below the soft substrate's growth threshold at constant strain (0.0625), to 0.09;
f_max varies by 20 % over 4 l0 (a lognormal random field), and small detached defects stand
where blisters may start. The run reports the strain of the first growth and how many of
the seeds grew (docs/ensembles.md).
"""
from taichi_film.presets import run, scene

SCENE = scene("deposition")  # defined in taichi_film/presets/ (taichi-film list shows them all)
if __name__ == "__main__":
    run("deposition")
