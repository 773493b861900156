from .backend import init
from .params import Params
from .lattice import PeriodicBox, Stripe
from .simulation import Simulation, SimulationDiverged
from . import integrators
