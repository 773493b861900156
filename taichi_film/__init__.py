"""taichi_film: buckling and delamination of compressed thin films.

The model of E. A. Jagla, Phys. Rev. B 75, 085405 (2007), on Taichi.  Importing the
package has no side effects; call :func:`init` (or let the first
:class:`Simulation` do it with the defaults) to start Taichi.
"""
__version__ = "0.1.0"

from . import integrators
from .backend import init
from .lattice import PeriodicBox, Stripe
from .params import Params
from .simulation import Simulation, SimulationDiverged

__all__ = ["init", "Params", "PeriodicBox", "Stripe", "Simulation", "SimulationDiverged", "integrators",
           "__version__"]
