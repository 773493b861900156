"""taichi_film: buckling and delamination of compressed thin films.

The model of E. A. Jagla, Phys. Rev. B 75, 085405 (2007), on Taichi.  Importing the
package has no side effects beyond Python imports; call :func:`init` (or let the
first :class:`Simulation` do it with the defaults) to start Taichi.

The package in layers, each importing only the layers above it in this list:

- :mod:`taichi_film.model`: the film itself (backend, params, lattice, fields,
  film forces, interface laws, substrate, integrators, the stepping engine and its lane
  step, :class:`Simulation`);
- :mod:`taichi_film.render`: height maps, frames, movies, figures (NumPy and
  matplotlib only, never the model's kernels);
- :mod:`taichi_film.analysis`: metrics and morphology of a state (arrays in, numbers out);
- :mod:`taichi_film.studies`: the paper's protocols (seed, stripe, regime map, sweeps);
- :mod:`taichi_film.runs`: a run folder on disk (settings, record, resume, writers,
  checkpoints) for the delamination and stripe scenes;
- :mod:`taichi_film.presets`: the scenes of the paper, by name;
- :mod:`taichi_film.cli`: the ``taichi-film`` command.
"""
__version__ = "0.1.0"

#: the public names, imported on first use: ``import taichi_film`` (and ``taichi-film
#: list``) starts no Taichi
_PUBLIC = {"init": "model.backend", "Params": "model.params", "PeriodicBox": "model.lattice",
           "Stripe": "model.lattice", "Simulation": "model.simulation", "SimulationDiverged": "model.simulation"}

__all__ = ["init", "Params", "PeriodicBox", "Stripe", "Simulation", "SimulationDiverged", "__version__"]


def __getattr__(name):
    """The public names, on first use."""
    import importlib

    if name not in _PUBLIC:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f"{__name__}.{_PUBLIC[name]}"), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(_PUBLIC))
