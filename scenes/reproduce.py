"""The paper's statements of Secs. II and III, each measured, with a verdict, in one report.

Defined in taichi_film/presets/reproduce.py; ``python scenes/reproduce.py --help`` (or
``taichi-film reproduce --help``) says every flag.
"""
import sys

from taichi_film.presets.reproduce import main

if __name__ == "__main__":
    sys.exit(main())
