"""What a delamination scene is: the paper's case (or one beyond it) and how to draw it."""
from dataclasses import dataclass, field

from ..model.params import PAPER_F_MAX, Params
from ..studies.protocol import Seed, Stage1

__all__ = ["DelaminationScene", "OUTPUTS", "FULL_LATTICE_REASON", "SKIP_BY"]

OUTPUTS = ("params.json", "frames", "movie.mp4", "metrics.csv", "metrics.png", "panels.png", "final_state.npz")

#: Why Figs. 6 and 8 run the full lattice by default (measured at 300^2, docs/speed.md "Skipping
#: the film at rest").
FULL_LATTICE_REASON = ("the network soon covers every row, so skipping saves nothing, and it changes "
                       "the network's details: at 300^2 the final detached masks had an intersection "
                       "over union of 0.73-0.81 with the full lattice's")


#: Values of --skip-by: the Simulation layout each selects.
SKIP_BY = ("tiles", "rows")


@dataclass(frozen=True)
class DelaminationScene:
    """What a delamination scene is: the paper's case and how to draw it."""

    name: str
    figure: str
    description: str
    #: the paper's values, with the calibrated f_max (params.CALIBRATED_F_MAX)
    params: Params
    snapshots: tuple            # the paper's snapshot times (tau)
    z_max: float                # top of the colour scale (l0)
    size: int = 300
    quick_size: int = 120
    quick_tau: float = 3000.0
    seed: Seed = field(default_factory=Seed)
    stage1: Stage1 = field(default_factory=Stage1)
    cmap: str = "viridis"
    #: skip the film at rest by default (--full-lattice / --rest-delta override it)
    skip_rest: bool = True
    #: a patterned substrate by default ({"file", "f_max", "k_h", "resample"}; --params and flags win)
    substrate_map: dict | None = None
    #: the cohesive law by default (a [cohesive] table: --params and flags win; --adhesion
    #: threshold runs the paper's law instead); None: the paper's threshold
    cohesive: dict | None = None
    #: a disordered interface by default (a [disorder] table: --params and flags win)
    disorder: dict | None = None
    #: eps(tau) by default (a [loading] table: --params and flags win)
    loading: dict | None = None
    #: a compliant substrate by default ({"model": "half-space", "modulus_ratio": 300} or
    #: {"model": "winkler", "k_z": ...}; flags win); None: the paper's rigid substrate
    substrate_model: dict | None = None
    #: the attached film's grey relief on a compliant substrate spans -relief .. relief (l0)
    relief: float = 1.0
    #: detach the seed (False: a film with no weak spot, which only wrinkles)
    detach_seed: bool = True

    @property
    def end_tau(self) -> float:
        return float(self.snapshots[-1])

    @property
    def literal_params(self) -> Params:
        """The paper's values as printed: ``params`` with f_max = 0.03 (``--literal``)."""
        return self.params.replace(f_max=PAPER_F_MAX)
