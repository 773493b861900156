"""Material: a film on a substrate in physical units, checked, and what the model makes of it
(its Params and units, the plate estimates, its cohesive law); ``describe`` in a few lines."""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

from ..model.params import Params
from .calibration import mode_coefficient
from .units import KB_RATIO, SI, SQRT3, Units, quantity

__all__ = ["Material", "describe", "MAXIMA", "MEASURED"]


def _positive(name, value, upper=None):
    if value is None:
        return
    if not (math.isfinite(value) and value > 0) or (upper is not None and value >= upper):
        allowed = f"0 < {name} < {upper:g}" if upper is not None else f"{name} > 0"
        raise ValueError(f"{name}={value!r} is out of range: {allowed}")


@dataclass(frozen=True)
class Material:
    """A film on a substrate in physical units (SI floats, or strings with units).

    Give the mismatch as ``strain`` or as biaxial compressive ``stress`` (not both),
    the substrate as ``substrate_stiffness`` E_s (Pa/m) or ``relaxation_length`` L2 (not
    both), and the ``adhesion_energy`` Gamma.  ``lattice_constant`` (optional) asks for a
    coarser lattice than the one that keeps the paper's k_b/(k_s l0^2) = 0.05 (module
    docstring, step 2).

    Under the cohesive law (``--adhesion cohesive``, docs/cohesive.md) ``adhesion_energy``
    is Gamma_I, used as it is (no calibration), and three optional inputs are the law's:
    ``adhesion_energy_ii`` Gamma_II in pure shear (Benzeggagh-Kenane rule), or
    ``mode_lambda`` Hutchinson and Suo's lambda in (0, 1] (not both); and
    ``interface_strength``, the peak opening traction (Pa), which sets the law's peak force
    f_max = strength x node area (else the threshold's calibrated f_max is the peak).
    The threshold law ignores them.
    """

    thickness: float
    young_modulus: float
    poisson_ratio: float = 1.0 / 3.0
    strain: float | None = None
    stress: float | None = None
    substrate_stiffness: float | None = None
    relaxation_length: float | None = None
    adhesion_energy: float = 1.0
    mode_ratio: float = 4.0
    adhesion_energy_ii: float | None = None
    mode_lambda: float | None = None
    interface_strength: float | None = None
    lattice_constant: float | None = None
    #: what was measured on the film, for the comparison: cord_width, cord_period (lengths)
    measured: dict = field(default_factory=dict, compare=False)
    name: str = ""
    source: str = ""
    notes: dict = field(default_factory=dict, compare=False)

    def __post_init__(self):
        for name in SI:
            object.__setattr__(self, name, quantity(name, getattr(self, name)))
        object.__setattr__(self, "measured", _measured(self.measured))
        for name in ("poisson_ratio", "strain", "mode_ratio"):
            value = getattr(self, name)
            if value is not None and (isinstance(value, bool) or not isinstance(value, (int, float))):
                raise ValueError(f"{name}={value!r} must be a number")
        _positive("thickness", self.thickness)
        _positive("young_modulus", self.young_modulus)
        _positive("adhesion_energy", self.adhesion_energy)
        _positive("adhesion_energy_ii", self.adhesion_energy_ii)
        _positive("interface_strength", self.interface_strength)
        if self.mode_lambda is not None:
            if isinstance(self.mode_lambda, bool) or not isinstance(self.mode_lambda, (int, float)) \
                    or not 0.0 < self.mode_lambda <= 1.0:
                raise ValueError(f"mode_lambda={self.mode_lambda!r} is out of range: 0 < lambda <= 1 (Hutchinson "
                                 "and Suo's Gamma(psi) = Gamma_I [1 + tan^2((1 - lambda) psi)]; 1: mode-independent)")
            if self.adhesion_energy_ii is not None:
                raise ValueError("give adhesion_energy_ii (Benzeggagh-Kenane) or mode_lambda (Hutchinson-Suo), "
                                 "not both: each sets the shear toughness")
        if not -1.0 < self.poisson_ratio <= 1.0 / 3.0:
            raise ValueError(f"poisson_ratio={self.poisson_ratio!r} is out of range: -1 < nu <= 1/3 (the lattice "
                             "with k_nu >= 0; the paper's films have 1/3)")
        if (self.strain is None) == (self.stress is None):
            raise ValueError("give the mismatch as strain or as stress, one of them")
        if (self.substrate_stiffness is None) == (self.relaxation_length is None):
            raise ValueError("give the substrate as substrate_stiffness (E_s) or relaxation_length (L2), one of them")
        _positive("strain", self.strain, 1.0)
        _positive("stress", self.stress)
        _positive("substrate_stiffness", self.substrate_stiffness)
        _positive("relaxation_length", self.relaxation_length)
        _positive("lattice_constant", self.lattice_constant)
        for name, (most, why) in MAXIMA.items():
            value = getattr(self, name)
            if value is not None and value > most:
                raise ValueError(f"{name}={value!r} is out of range: at most {most:g} {SI.get(name, '')} ({why})")
        finest = _lattice_for(self.thickness, self.poisson_ratio)
        if self.lattice_constant is not None and self.lattice_constant < finest * (1 - 1e-9):
            raise ValueError(f"lattice_constant={self.lattice_constant!r} m is out of range: at least {finest:.4g} m "
                             f"({finest / self.thickness:.3g} h, the lattice with the paper's k_b/(k_s l0^2) = "
                             f"{KB_RATIO:g}; a finer one would be thinner than the film)")
        if self.mismatch_strain >= 0.5:
            raise ValueError(f"stress={self.stress!r} Pa is a mismatch strain of {self.mismatch_strain:.3g}: "
                             "out of range (< 0.5)")

    # -------------------------------------------------------------- film quantities
    @property
    def biaxial_stiffness(self) -> float:
        """B d = E h / (1 - nu), N/m."""
        return self.young_modulus * self.thickness / (1.0 - self.poisson_ratio)

    @property
    def bending_rigidity(self) -> float:
        """D = E h^3 / (12 (1 - nu^2)), N m."""
        return self.young_modulus * self.thickness ** 3 / (12.0 * (1.0 - self.poisson_ratio ** 2))

    @property
    def mismatch_strain(self) -> float:
        return self.strain if self.strain is not None else self.stress * (1.0 - self.poisson_ratio) / self.young_modulus

    @property
    def biaxial_stress(self) -> float:
        return self.stress if self.stress is not None else self.strain * self.young_modulus / (1.0 - self.poisson_ratio)

    @property
    def substrate_E_s(self) -> float:
        """E_s, Pa/m (from L2 if that was given: E_s = B d / L2^2)."""
        if self.substrate_stiffness is not None:
            return self.substrate_stiffness
        return self.biaxial_stiffness / self.relaxation_length ** 2

    @property
    def units(self) -> Units:
        return _units(self.thickness, self.young_modulus, self.poisson_ratio, self.lattice_constant)

    @property
    def kb_ratio(self) -> float:
        """k_b / (k_s l0^2) = h^2 / (9 (1 + nu) l0^2): the paper's 0.05 unless the lattice is coarser."""
        return self.thickness ** 2 / (9.0 * (1.0 + self.poisson_ratio) * self.units.length ** 2)

    def on_lattice_of(self, params: Params) -> "Material":
        """This film on the lattice whose k_b/(k_s l0^2) stands to the film's mismatch as
        ``params``' does to theirs, so that its blisters are as many l0 wide as those of
        ``params`` (widths go as sqrt(k_b / (k_s eps)) l0); never finer than the finest
        lattice.  A scene given a material runs it so, unless the material fixes its own
        ``lattice_constant``."""
        target = _kb_ratio(params) * self.mismatch_strain / params.eps
        finest = _lattice_for(self.thickness, self.poisson_ratio)
        l0 = max(_lattice_for(self.thickness, self.poisson_ratio, target), finest)
        return dataclasses.replace(self, lattice_constant=None if l0 == finest else l0)

    def time_scale(self, params: Params) -> float:
        """How much slower this film's blisters grow than those of ``params``, in the
        model's time: the growth rate of a buckle whose width is set by k_b and eps goes
        as eps^2 / k_b (in units of k_s; 1 for the lattice of :meth:`on_lattice_of` when
        the mismatch is the same, eps_params / eps_film for any mismatch on it)."""
        return (self.kb_ratio / self.mismatch_strain ** 2) / (_kb_ratio(params) / params.eps ** 2)

    def plate_estimates(self) -> dict:
        """Hutchinson and Suo's closed forms for a straight blister of this film on a rigid
        substrate (Adv. Appl. Mech. 29, 63 (1992)), SI units:

        - ``G0 = (1 - nu^2) h sigma^2 / (2 E)``, the energy per area that a fully relaxed
          film releases (no blister grows if Gamma exceeds 4/3 of it on a rigid substrate);
        - ``half_width``: the b at which the tunnel front of a straight blister releases
          Gamma, ``G0 (1 - sigma_c / sigma)^2 = Gamma`` with the clamped plate's Euler
          stress ``sigma_c = pi^2 E h^2 / (12 (1 - nu^2) b^2)``; None if Gamma >= G0;
        - ``stress_ratio``: sigma / sigma_c of that blister (above about 6.7, the stripe
          study's secondary threshold at nu = 1/3, a straight blister undulates: a cord);
        - ``arrest_half_width``: for G0 < Gamma < 4/3 G0, the b at which a straight blister's
          sides stop, G0 (1 - x)(1 + 3x) = Gamma on the branch x = sigma_c/sigma < 1/3; None
          otherwise (below G0 the sides never stop, above 4/3 G0 they never move);
        - ``L2``: the substrate's relaxation length sqrt(B d / E_s), which these forms
          leave out (they hold when L2 is small against b).
        """
        from ..model import plate

        E, h, nu, sigma = self.young_modulus, self.thickness, self.poisson_ratio, self.biaxial_stress
        g0 = plate.g0_of_stress(E, h, nu, sigma)
        out = {"G0": g0, "gamma_over_G0": self.adhesion_energy / g0, "half_width": None, "stress_ratio": None,
               "L2": math.sqrt(self.biaxial_stiffness / self.substrate_E_s), "arrest_half_width": None}
        g = self.adhesion_energy / g0
        if g < 1.0:  # a tunnel front runs where x = sigma_c / sigma < 1 - sqrt(g)
            sigma_c = sigma * plate.tunnel_x(g)
            out["half_width"] = plate.euler_half_width(sigma_c, E, h, nu)
            out["stress_ratio"] = sigma / sigma_c
        elif g < plate.SIDES_MOST:
            out["arrest_half_width"] = plate.euler_half_width(sigma * plate.arrest_x(g), E, h, nu)
        return out

    def plate_summary(self) -> str:
        """:meth:`plate_estimates` in one phrase (for the start of a run and ``taichi-film material``)."""
        est = self.plate_estimates()
        if est["half_width"] is not None:
            width = (f"a straight blister's tunnel front grows from {2e6 * est['half_width']:.3g} um wide (sigma/sigma_c = "
                     f"{est['stress_ratio']:.3g}) and its sides never stop")
        elif est["arrest_half_width"] is not None:
            width = (f"no tunnel front grows (Gamma > G0); a straight blister's sides grow and stop at "
                     f"{2e6 * est['arrest_half_width']:.3g} um wide")
        else:
            width = "no straight blister grows on a rigid substrate (Gamma > 4/3 G0, the sides' most)"
        return f"G0 = {est['G0']:.3g} J/m^2 (Gamma/G0 = {est['gamma_over_G0']:.3g}), {width}, L2 = {est['L2'] * 1e6:.3g} um"

    # -------------------------------------------------------------- the mapping
    def to_params(self, dtau: float | None = None) -> tuple[Params, Units]:
        """The model's parameters (k_s = l0 = 1) and the units they are in."""
        from ..model.integrators import stable_dtau

        units = self.units
        k_h = SQRT3 * units.length ** 2 * self.substrate_E_s / 2.0 / (self.biaxial_stiffness / SQRT3)
        gamma = self.adhesion_energy / units.energy_per_area
        f_max = math.sqrt(gamma * self.kb_ratio / mode_coefficient(self.mode_ratio))
        base = Params.from_poisson_ratio(self.poisson_ratio, k_b=self.kb_ratio, k_h=k_h, f_max=f_max,
                                         eps=self.mismatch_strain, dtau=0.1)
        if base.relaxation_length < 1.0:  # l0 sqrt(k_s / k_h) < l0: k_h > k_s
            raise ValueError(self._too_stiff(units.length))
        # the paper's dtau = 0.3 where it is stable, else 0.9 of the stable step
        step = dtau if dtau is not None else (0.3 if 0.3 < stable_dtau(base) else 0.9 * stable_dtau(base))
        return base.replace(dtau=step), units

    def _too_stiff(self, l0: float) -> str:
        """The refusal of a substrate whose L2 = sqrt(B d / E_s) is below sqrt(3/2) l0, i.e.
        k_h > k_s (eq. 3), with what would be allowed."""
        l2, finest = math.sqrt(self.biaxial_stiffness / self.substrate_E_s), _lattice_for(self.thickness,
                                                                                            self.poisson_ratio)
        coarsest = l2 / math.sqrt(1.5)
        fix = (f"a lattice_constant from {finest:.3g} to {coarsest:.3g} m (blisters then wider in l0)"
               if coarsest >= finest else f"no lattice: the finest, {finest:.3g} m, is too coarse already")
        return (f"the substrate relaxes the film over L2 = sqrt(B d / E_s) = {l2:.3g} m, less than sqrt(3/2) l0 = "
                f"{math.sqrt(1.5) * l0:.3g} m (k_h > k_s on this lattice, l0 = {l0:.3g} m): the film is too thick for "
                f"this lattice on this substrate; allowed: {fix}, or a substrate with E_s <= "
                f"{self.biaxial_stiffness / (1.5 * l0 ** 2):.3g} Pa/m, or a thinner film")

    @classmethod
    def from_params(cls, params: Params, thickness, young_modulus, mode_ratio: float = 4.0, **labels) -> "Material":
        """The film that ``params`` (any k_s and l0) stands for, given its thickness and
        Young's modulus: the inverse of :meth:`to_params` through the same calibration.
        Its k_b/(k_s l0^2) sets the lattice constant: the paper's 0.05 gives the finest
        lattice (``lattice_constant`` None), a smaller ratio a coarser one."""
        h = quantity("thickness", thickness)
        E = quantity("young_modulus", young_modulus)
        nu = params.poisson_ratio
        ratio = _kb_ratio(params)
        if not 0 < ratio <= KB_RATIO * (1 + 1e-9):
            raise ValueError(f"k_b/(k_s l0^2) = {ratio:g} is out of range: 0 < k_b/(k_s l0^2) <= {KB_RATIO:g} "
                             "(a larger one would need a lattice finer than the film is thick)")
        lattice = None if math.isclose(ratio, KB_RATIO, rel_tol=1e-9) else _lattice_for(h, nu, ratio)
        k_h = params.k_h / params.k_s
        gamma = mode_coefficient(mode_ratio) * (params.f_max / (params.k_s * params.l0)) ** 2 / ratio
        units = _units(h, E, nu, lattice)
        E_s = 2.0 * k_h * (units.force / units.length) / (SQRT3 * units.length ** 2)  # eq. 3 with k_h in N/m
        return cls(thickness=h, young_modulus=E, poisson_ratio=nu, strain=params.eps, substrate_stiffness=E_s,
                   adhesion_energy=gamma * units.energy_per_area, mode_ratio=mode_ratio, lattice_constant=lattice,
                   **labels)

    def cohesive_spec(self, units: Units) -> dict:
        """The cohesive law's constants in the model's units (CohesiveLaw's keywords):
        Gamma_I, and Gamma_II or the Hutchinson-Suo rule with lambda where given."""
        spec = {"gamma": self.adhesion_energy / units.energy_per_area}
        if self.adhesion_energy_ii is not None:
            spec["gamma_ii"] = self.adhesion_energy_ii / units.energy_per_area
        if self.mode_lambda is not None:
            spec.update(rule="hs", lam=float(self.mode_lambda))
        return spec

    def cohesive_f_max(self, units: Units) -> float | None:
        """The cohesive law's peak opening force per node, interface_strength x sqrt(3)/2 l0^2,
        in units of k_s l0; None without an interface_strength."""
        if self.interface_strength is None:
            return None
        return self.interface_strength * SQRT3 / 2.0 * units.length ** 2 / units.force

    def to_dict(self) -> dict:
        """What params.json records: the inputs in SI, and what they make."""
        d = {k: v for k, v in dataclasses.asdict(self).items()
             if v is not None and k != "notes" and not (k == "measured" and not v)}
        d.update({"mismatch_strain": self.mismatch_strain, "biaxial_stress_Pa": self.biaxial_stress,
                  "E_s_Pa_per_m": self.substrate_E_s, "kb_ratio": self.kb_ratio, "units": self.units.to_dict()})
        return d


MEASURED = {"cord_width": "m", "cord_period": "m", "source": None}

#: The largest value of each input (SI) and why: far beyond any thin film, and where the
#: model's units (l0 ~ h, k_s ~ E h) would overflow a float.
MAXIMA = {
    "thickness": (1e-2, "a film of a centimetre is no thin film"),
    "young_modulus": (1e13, "ten times diamond's 1.2e12 Pa"),
    "stress": (1e12, "ten times diamond's modulus"),
    "substrate_stiffness": (1e25, "a rigid substrate long before: E_s of a bulk substrate under a 1 nm layer is ~1e20"),
    "relaxation_length": (1.0, "a metre"),
    "adhesion_energy": (1e6, "a hundred thousand times the strongest measured interfaces"),
    "adhesion_energy_ii": (1e6, "a hundred thousand times the strongest measured interfaces"),
    "interface_strength": (1e12, "ten times diamond's modulus"),
    "lattice_constant": (1e-2, "a centimetre"),
}


def _measured(values) -> dict:
    """The ``measured`` table in SI (lengths may carry units); ValueError naming a bad key."""
    if not isinstance(values, dict):
        raise ValueError(f"measured={values!r} must be a table of {', '.join(MEASURED)}")
    out = {}
    for key, value in values.items():
        if key not in MEASURED:
            raise ValueError(f"measured.{key} is not known: allowed {', '.join(MEASURED)}")
        if MEASURED[key] is None:
            out[key] = str(value)
            continue
        out[key] = quantity(f"measured.{key}", value, MEASURED[key])
        _positive(f"measured.{key}", out[key])
        if out[key] > 1.0:
            raise ValueError(f"measured.{key}={out[key]!r} is out of range: at most 1 m")
    return out


def _lattice_for(thickness: float, nu: float, ratio: float = KB_RATIO) -> float:
    """The l0 at which k_b/(k_s l0^2) = h^2 / (9 (1 + nu) l0^2) is ``ratio``; the default,
    the paper's 0.05, gives the finest lattice: h / (3 sqrt(0.05 (1 + nu)))."""
    return thickness / (3.0 * math.sqrt((1.0 + nu) * ratio))


def _kb_ratio(params: Params) -> float:
    """k_b / (k_s l0^2) of model parameters: the bending constant against stretching."""
    return params.k_b / (params.k_s * params.l0 ** 2)


def _units(thickness: float, young_modulus: float, nu: float, lattice_constant: float | None = None) -> Units:
    """Steps 1-2 of the module docstring: l0 keeps k_b/(k_s l0^2) = 0.05 unless a coarser
    ``lattice_constant`` is given; k_s = B d / sqrt(3)."""
    l0 = lattice_constant if lattice_constant is not None else _lattice_for(thickness, nu)
    k_s = young_modulus * thickness / (1.0 - nu) / SQRT3
    return Units(length=l0, force=k_s * l0, energy=k_s * l0 ** 2)


def describe(material: Material, params: Params | None = None, label: str = "the scene") -> str:
    """A few lines on what ``material`` is and what the model makes of it: its inputs, the
    plate estimates, the model's parameters on its own lattice and, given a scene's
    ``params``, on the lattice a scene runs it on (``label`` names the scene)."""
    m = material
    p, u = m.to_params()
    lines = [f"{m.name or 'material'}" + (f": {m.source}" if m.source else ""),
             f"  film: h = {m.thickness * 1e9:.4g} nm, E = {m.young_modulus / 1e9:.4g} GPa, nu = {m.poisson_ratio:.3g}, "
             f"eps = {m.mismatch_strain:.4g} (sigma = {m.biaxial_stress / 1e9:.4g} GPa), E_s = {m.substrate_E_s:.3g} Pa/m, "
             f"Gamma = {m.adhesion_energy:.4g} J/m^2",
             f"  plate estimates: {m.plate_summary()}",
             f"  model: l0 = {u.length * 1e9:.4g} nm, {_model_line(p)}",
             "  law: " + law_line(m, u, p)]
    if params is not None and m.lattice_constant is None:
        on = m.on_lattice_of(params)
        try:
            q, v = on.to_params()
            lines.append(f"  on {label}'s lattice: l0 = {v.length * 1e9:.4g} nm, {_model_line(q)}, "
                         f"times x{on.time_scale(params):.3g}")
        except ValueError as exc:
            lines.append(f"  on {label}'s lattice (l0 = {on.units.length * 1e9:.4g} nm): refused: {exc}")
    if m.measured:
        parts = [f"{k.replace('cord_', 'cord ')} {v * 1e6:.3g} um" for k, v in m.measured.items() if k != "source"]
        lines.append("  measured: " + ", ".join(parts) + (f" ({m.measured['source']})" if "source" in m.measured else ""))
    return "\n".join(lines)


def law_line(m: Material, units, params: Params) -> str:
    """Which interface law a run of the film runs, and why."""
    spec = m.cohesive_spec(units)
    shear = ("" if len(spec) == 1 else f", Gamma_II = {m.adhesion_energy_ii:.4g} J/m^2" if "gamma_ii" in spec else
             f", Hutchinson-Suo lambda = {m.mode_lambda:g}")
    peak = m.cohesive_f_max(units)
    peak = (f"its interface_strength's f_max = {peak:.4g}" if peak is not None else
            f"the calibrated f_max = {params.f_max:.4g} as its peak opening force")
    return (f"cohesive (the default: the film has a measured Gamma), Gamma_I = {m.adhesion_energy:.4g} J/m^2 = "
            f"{spec['gamma']:.4g} k_s{shear}, {peak}; --adhesion threshold runs the paper's law at the calibrated "
            f"f_max = {params.f_max:.4g}, whose Gamma is uncertain about 2.5x (docs/units.md)")


def _model_line(p: Params) -> str:
    return (f"k_b = {p.k_b:.4g}, k_nu = {p.k_nu:.4g}, k_h = {p.k_h:.4g}, f_max = {p.f_max:.4g}, eps = {p.eps:.4g}, "
            f"dtau = {p.dtau:.3g}")
