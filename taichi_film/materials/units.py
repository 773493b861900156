"""The model's units in SI, and quantities with units read by pint (steps 1-2 of the
package's docstring)."""
import math
from dataclasses import dataclass
from pathlib import Path

__all__ = ["Units", "quantity", "KB_RATIO", "SQRT3", "SI", "DATA"]

SQRT3 = math.sqrt(3.0)
#: k_b / (k_s l0^2), the paper's 0.05, kept by the choice of l0
KB_RATIO = 0.05
#: the named materials and the adhesion calibration shipped with the package
DATA = Path(__file__).parent

_UNITS = None

#: field -> the SI unit a value is converted to
SI = {"thickness": "m", "young_modulus": "Pa", "stress": "Pa", "substrate_stiffness": "Pa/m",
      "relaxation_length": "m", "adhesion_energy": "J/m^2", "adhesion_energy_ii": "J/m^2",
      "interface_strength": "Pa", "lattice_constant": "m"}


def _registry():
    global _UNITS
    if _UNITS is None:
        import pint

        _UNITS = pint.UnitRegistry()
    return _UNITS


def quantity(name: str, value, unit: str | None = None) -> float:
    """``value`` (a number in SI units, or a string such as "100 nm") in the SI unit of
    field ``name`` (or ``unit``); ValueError naming the field otherwise."""
    unit = unit or SI.get(name)
    if value is None:
        return None
    if isinstance(value, bool):
        raise ValueError(f"{name}={value!r} must be a number or a quantity such as '1 {unit or ''}'")
    if isinstance(value, (int, float)):
        return float(value)
    if not isinstance(value, str):
        raise ValueError(f"{name}={value!r} must be a number or a string with units")
    import pint

    try:
        q = _registry().Quantity(value)
        return float(q.to(unit).magnitude) if unit else float(q.to("dimensionless").magnitude)
    except (pint.errors.PintError, ValueError, TypeError, AttributeError) as exc:
        raise ValueError(f"{name}={value!r} is not a quantity in {unit or 'no unit'}: {exc}") from None


@dataclass(frozen=True)
class Units:
    """The model's units in SI: what one l0, one k_s l0 and one k_s l0^2 are."""

    length: float        # m per l0
    force: float         # N per k_s l0
    energy: float        # J per k_s l0^2

    @property
    def energy_per_area(self) -> float:
        """J/m^2 per k_s."""
        return self.energy / self.length ** 2

    def to_dict(self) -> dict:
        return {"l0_m": self.length, "force_N": self.force, "energy_J": self.energy,
                "energy_per_area_J_m2": self.energy_per_area}
