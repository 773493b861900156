r"""What adhesion energy a detachment force stands for, measured on a straight blister.

The model has no adhesion energy: a node detaches for good once the film pulls it up
harder than ``f_max``.  The energy that this threshold stands for is measured here the
way an experimenter measures a film's: on a straight-sided blister at the strain where
its edge starts to advance.

The experiment (:func:`straight_blister`): a periodic box ``nx`` nodes long (along the
blister) and ``rows + 2 margin`` rows across, with ``rows`` rows detached in the
middle, lifted by a half-sine bump and relaxed with FIRE at f_max = infinity, so
nothing detaches.  The largest upward force the substrate then holds on an attached
node, ``pull``, is the f_max at which the blister's edge would start to advance at this
strain.  Hutchinson and Suo's energy release rate of the straight sides of a clamped
blister of half-width b (Adv. Appl. Mech. 29, 63 (1992)),

.. math::

    G = \frac{(1-\nu^2) h}{2E} (\sigma - \sigma_c)(\sigma + 3\sigma_c)
      = \frac{(1+\nu) B d}{2} (\varepsilon - \varepsilon_c)(\varepsilon + 3\varepsilon_c),

written with the film's biaxial stiffness B d = E h / (1 - nu) = sqrt(3) k_s (eq. 2),
the mismatch strain eps and the clamped stripe's Euler threshold eps_c of ``rows``
rows (``stripe.euler_threshold``, measured on the lattice), is then the adhesion
energy Gamma that a film with f_max = pull has.  Each relaxed blister gives one point
(f_max, Gamma); blisters of different widths and strains give the curve Gamma(f_max).

Assumptions: the substrate is stiff (k_h = k_s, so the attached film does not slide:
Hutchinson and Suo's rigid substrate), the blister is straight (a short periodic box
along it leaves no room for the telephone-cord undulation) and the edge advances
when its most loaded node lets go (the model's own rule).
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from ..model.params import Params

__all__ = ["BlisterPoint", "straight_blister", "EndedBlister", "ended_blister", "release_rate", "calibrate",
           "CALIBRATION_K_B"]

#: the paper's bending constant, at which the shipped calibration is measured
CALIBRATION_K_B = 0.05


@dataclass(frozen=True)
class BlisterPoint:
    """One relaxed straight blister: the f_max it stands at and the Gamma it releases."""

    k_b: float
    k_h: float
    rows: int
    eps: float
    eps_c: float
    pull: float        # largest upward force on an attached node: the f_max at this strain
    height: float      # the blister's crest, l0
    gamma: float       # Hutchinson and Suo's G at (eps, eps_c), units of k_s (energy per area)
    iterations: int


def release_rate(params: Params, eps: float, eps_c: float) -> float:
    """G of a straight clamped blister's sides, (1 + nu) B d / 2 (eps - eps_c)(eps + 3 eps_c),
    in units of k_s (energy per area of the model); 0 below the threshold."""
    if eps <= eps_c:
        return 0.0
    return 0.5 * (1.0 + params.poisson_ratio) * params.biaxial_modulus * (eps - eps_c) * (eps + 3.0 * eps_c)


def straight_blister(eps: float, rows: int = 12, k_b: float = CALIBRATION_K_B, k_h: float = 1.0,
                     nx: int = 8, margin: int | None = None, ftol: float = 1e-8) -> BlisterPoint:
    """Relax a straight blister of ``rows`` detached rows at mismatch ``eps`` (f_max = inf)
    and measure the pull on its edge (see the module docstring).  ``margin``: attached
    rows on each side (default: four relaxation lengths L2, at least 14)."""
    from ..model.lattice import PeriodicBox
    from ..model.simulation import Simulation
    from .stripe import euler_threshold

    params = Params(k_b=k_b, k_h=k_h, eps=eps, f_max=math.inf, dtau=0.1)
    margin = margin if margin is not None else max(14, int(math.ceil(4 * params.relaxation_length)))
    ny = rows + 2 * margin
    ny += ny % 2
    first = (ny - rows) // 2
    eps_c = euler_threshold(params, rows)
    with Simulation(params, PeriodicBox(nx, ny), precision="f64") as sim:
        row = np.repeat(np.arange(ny), nx)
        band = (row >= first) & (row < first + rows)
        sim.detach(band)
        u = sim.displacements()
        amplitude = 2.0 * math.sqrt(max(eps - eps_c, 1e-4)) * rows * math.sqrt(3) / 2 / math.pi
        u[band, 2] = amplitude * np.sin(math.pi * (row[band] - first + 1) / (rows + 1))
        sim.set_displacements(u)
        iterations, _ = sim.relax(ftol=ftol, max_steps=2_000_000)
        fz = sim.forces()[:, 2]
        pull = float(fz[sim.attached()].max())
        height = float(sim.heights().max())
    return BlisterPoint(k_b=k_b, k_h=k_h, rows=rows, eps=eps, eps_c=eps_c, pull=pull, height=height,
                        gamma=release_rate(params, eps, eps_c), iterations=iterations)


@dataclass(frozen=True)
class EndedBlister:
    """A straight blister with free ends, relaxed, then let go at f_max for a while."""

    eps: float
    rows: int
    f_max: float
    side_pull: float    # largest upward force on an attached node along its middle third
    max_pull: float     # ... anywhere (at its ends and where it undulates)
    detached_before: int
    detached_after: int
    length: int         # columns holding a detached node, after
    width: int          # detached rows across its middle, after


def ended_blister(eps: float, rows: int, f_max: float, length: int = 60, nx: int = 200, k_h: float = 1.0,
                  tau: float = 3000.0, margin: int = 24) -> EndedBlister:
    """A blister ``rows`` wide and ``length`` long in a periodic box ``nx`` long: unlike
    :func:`straight_blister`'s short box, its ends are free and it may undulate.  Relaxed
    with FIRE at f_max = infinity, its pulls are measured; then f_max is set and the
    overdamped dynamics run for ``tau``: does it grow, and where (docs/units.md)."""
    from ..model.lattice import PeriodicBox
    from ..model.simulation import Simulation
    from .stripe import euler_threshold

    ny = rows + 2 * margin
    first, start = (ny - rows) // 2, (nx - length) // 2
    params = Params(k_b=CALIBRATION_K_B, k_h=k_h, eps=eps, f_max=math.inf, dtau=0.3)
    eps_c = euler_threshold(params, rows)
    with Simulation(params, PeriodicBox(nx, ny), precision="f64") as sim:
        row, col = np.repeat(np.arange(ny), nx), np.tile(np.arange(nx), ny)
        band = (row >= first) & (row < first + rows) & (col >= start) & (col < start + length)
        sim.detach(band)
        u = sim.displacements()
        amplitude = 2.0 * math.sqrt(max(eps - eps_c, 1e-4)) * rows * math.sqrt(3) / 2 / math.pi
        u[band, 2] = (amplitude * np.sin(math.pi * (row[band] - first + 1) / (rows + 1))
                      * np.sin(math.pi * (col[band] - start + 1) / (length + 1)) ** 0.2)
        sim.set_displacements(u)
        sim.relax(ftol=1e-6, max_steps=200_000)
        fz, attached = sim.forces()[:, 2], sim.attached()
        middle = (col > start + length // 3) & (col < start + 2 * length // 3)
        side, most = float(fz[attached & middle].max()), float(fz[attached].max())
        before = int(sim.detached().sum())
        sim.set_f_max(f_max)
        sim.reset_time()
        sim.run(tau)
        d = sim.detached()
        centre = (col >= nx // 2 - 5) & (col < nx // 2 + 5)
        return EndedBlister(eps=eps, rows=rows, f_max=f_max, side_pull=side, max_pull=most,
                            detached_before=before, detached_after=int(d.sum()),
                            length=int(np.unique(col[d]).size), width=int(np.unique(row[d & centre]).size))


def calibrate(rows=(10, 14, 20), ratios=(1.5, 2.0, 3.0, 4.0, 6.0), k_b: float = CALIBRATION_K_B,
              k_h: float = 1.0) -> list[dict]:
    """The calibration points: every width at every eps/eps_c (one relaxation each)."""
    from .stripe import euler_threshold

    points = []
    for n in rows:
        eps_c = euler_threshold(Params(k_b=k_b), n)
        for r in ratios:
            if r * eps_c < 0.5:
                points.append(asdict(straight_blister(r * eps_c, rows=n, k_b=k_b, k_h=k_h)))
    return points


def main(argv=None) -> None:
    """``python -m taichi_film.studies.adhesion OUT.csv [OUT.png]``: measure the table again."""
    import csv
    import sys

    from ..model.backend import init

    args = sys.argv[1:] if argv is None else argv
    if not args:
        raise SystemExit("usage: python -m taichi_film.studies.adhesion OUT.csv [OUT.png]")
    init(precision="f64")
    points = []
    for k_h in (1.0, 0.1, 0.01):
        points += calibrate(rows=(10, 14, 20), ratios=(1.25, 1.5, 2.0, 3.0, 4.0, 6.0, 8.0), k_h=k_h)
    with open(args[0], "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(points[0]))
        writer.writeheader()
        writer.writerows(points)
    if len(args) > 1:
        from ..render.plots import calibration_figure

        calibration_figure(points, args[1])


if __name__ == "__main__":
    main()
