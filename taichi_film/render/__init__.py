"""Offscreen rendering: height maps, stills, panels, metrics plots and movies.

Reads NumPy arrays only; never imported by the simulation core.
"""
from .colour import LatticeRaster, colourise
from .figures import StillRenderer, metrics_figure, panel_figure
from .movie import MovieWriter

__all__ = ["LatticeRaster", "colourise", "StillRenderer", "panel_figure", "metrics_figure", "MovieWriter"]
