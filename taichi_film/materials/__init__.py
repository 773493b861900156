r"""A film in physical units: thickness, moduli, stress, substrate and adhesion in,
the model's :class:`~taichi_film.model.params.Params` and its units out.

The bridge, step by step (a thin, isotropic, linear-elastic plate on a rigid
substrate that holds it by in-plane springs; Jagla's eqs. 2 and 3):

1. The film's biaxial stiffness and bending rigidity::

       B d = E h / (1 - nu)              D = E h^3 / (12 (1 - nu^2))

2. The lattice gives ``B d = sqrt(3) k_s`` and ``D = (3 sqrt(3) / 4) k_b`` (eq. 2), so
   ``k_s = B d / sqrt(3)`` sets the unit of force per length, and
   ``k_b / (k_s l0^2) = (4/3) D / (B d l0^2) = h^2 / (9 (1 + nu) l0^2)``.  The lattice
   constant is chosen so that this ratio is the paper's 0.05 (``KB_RATIO``)::

       l0 = h / (3 sqrt((1 + nu) 0.05))           (1.29 h at nu = 1/3)

   Units of the model: length l0, force k_s l0, energy k_s l0^2, energy per area k_s.
   A coarser lattice may be asked for (``lattice_constant``, at least the l0 above): then
   ``k_b / (k_s l0^2) = h^2 / (9 (1 + nu) l0^2)`` is below 0.05.  A real film at a stress
   of a GPa has a mismatch of a few 1e-3, and its blisters are then a hundred l0 wide at
   the paper's ratio; since the model's widths scale as sqrt(k_b / (k_s eps)) l0 and its
   times as (width)^4 / k_b, a lattice a few h across brings them back to the paper's
   tens of l0 and 1e4 time units.  The film is still the same plate (B d, D, nu and E_s
   are kept); only its discretisation is coarser.
3. nu enters through k_nu (eq. 2, ``Params.from_poisson_ratio``); k_nu >= 0 allows
   -1 < nu <= 1/3 (the paper's films have k_nu = 0, nu = 1/3).
4. The mismatch: a strain eps, or a biaxial compressive stress sigma with
   ``eps = sigma (1 - nu) / E``.
5. The substrate: its in-plane stiffness per area E_s (Pa/m), or the relaxation length
   ``L2 = sqrt(B d / E_s)`` of the attached film; eq. 3, ``E_s = 2 k_h / (sqrt(3) l0^2)``,
   gives ``k_h / k_s = sqrt(3) l0^2 E_s / (2 k_s) = (3/2) (l0 / L2)^2``.
6. The adhesion energy Gamma: measured on straight blisters
   (:mod:`taichi_film.studies.adhesion`, the table ``adhesion_calibration.csv``).  A
   blister's edge lets go at ``f_max`` when it releases ``Gamma = C(r) f_max^2 / k_b``,
   where ``C`` depends on how far above its Euler threshold the blister stands,
   ``r = eps / eps_c`` (the mode mixity of its edge: C = 0.30 at r = 1.25, 0.48 at 4,
   0.71 at 8), and on its width by 1.2 percent up to r = 2 and 10 percent at r = 8 (the
   mean over 10, 14 and 20 rows is used), measured on the stiff substrate
   (k_h = k_s) where Hutchinson and Suo's rigid-substrate G holds.  The table is measured at
   k_b/(k_s l0^2) = 0.05; C hardly depends on it (14 and 20 rows: 0.476 and 0.485 at
   0.05, 0.499 and 0.498 at 0.01, 0.504 and 0.500 at 0.002 for r = 4; 0.350 to 0.360 for
   r = 2), so a coarser lattice uses the same table, within 6 percent.  The mapping uses ``C``
   at ``r = mode_ratio`` (default 4, the order of the ratios of telephone cords) for
   every substrate, since Gamma belongs to the interface, and records it::

       f_max = sqrt(Gamma k_b / C(r))      (model units)

Every quantity accepts a number in SI units or a string with units (``"100 nm"``,
``"1.2 GPa"``, ``"2 J/m^2"``), read by pint.
"""
from .calibration import mode_coefficient
from .catalogue import available, load
from .material import Material, describe
from .units import DATA, KB_RATIO, Units, quantity

__all__ = ["Material", "Units", "available", "load", "describe", "quantity", "mode_coefficient", "KB_RATIO", "DATA"]
