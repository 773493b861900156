"""The paper's length scales with error bars: the stripes' width against L1 = sqrt(eps) k_b / f_max,
the sectors' size against L2 = l0 sqrt(k_s / k_h).

Defined in taichi_film/presets/length_scales.py; ``python scenes/length_scales.py --help`` (or
``taichi-film run length_scales --help``) says every flag.
"""
from taichi_film.presets.length_scales import main

if __name__ == "__main__":
    main()
