"""The materials shipped with the package (*.toml beside this module), and a material file read."""
import dataclasses
import tomllib
from pathlib import Path

from .material import Material
from .units import DATA

__all__ = ["available", "load"]


def available() -> list[str]:
    """The names of the materials shipped with the package."""
    return sorted(p.stem for p in DATA.glob("*.toml"))


def load(name_or_file) -> Material:
    """A shipped material by name, or a TOML file of the fields of :class:`Material`."""
    path = Path(name_or_file)
    if not path.suffix and str(name_or_file) in available():
        path = DATA / f"{name_or_file}.toml"
    if not path.is_file():
        raise ValueError(f"--material {str(name_or_file)!r} is neither a shipped material "
                         f"({', '.join(available())}) nor a TOML file")
    if path.stat().st_size > 1 << 16:
        raise ValueError(f"--material {str(path)!r}: a material file has at most {1 << 16} bytes")
    try:
        data = tomllib.loads(path.read_text())
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise ValueError(f"--material {str(path)!r} is not valid TOML: {exc}") from None
    known = {f.name for f in dataclasses.fields(Material)}
    unknown = sorted(set(data) - known)
    if unknown:
        raise ValueError(f"--material {str(path)!r}: unknown key {unknown[0]!r}; allowed: {', '.join(sorted(known))}")
    data.setdefault("name", path.stem)
    try:
        return Material(**data)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"--material {str(path)!r}: {exc}") from None
