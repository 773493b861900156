"""The --params file: a TOML or JSON table of parameter changes and sub-tables, read and
checked (an unknown key, a table that is not a table, a value of the wrong type or out of
range is refused naming the file and the key)."""
import dataclasses
import json
from pathlib import Path

from ..model.params import Params
from ..studies.disorder import Disorder
from ..studies.loading import Schedule
from ..studies.protocol import Seed, Stage1

__all__ = ["read_param_file", "read_param_tables", "PARAM_KEYS", "SEED_KEYS", "STAGE1_KEYS", "MAP_KEYS",
           "COHESIVE_KEYS", "DISORDER_FLAGS", "DISORDER_DESTS", "COHESIVE_FLAGS", "MAX_PARAM_FILE_BYTES"]

#: The largest --params file read (a parameter file is a few hundred bytes).
MAX_PARAM_FILE_BYTES = 1 << 16

PARAM_KEYS = tuple(f.name for f in dataclasses.fields(Params))
SEED_KEYS = ("length", "width", "angle", "centre", "height", "noise")
STAGE1_KEYS = ("check_steps", "tolerance", "max_steps")
MAP_KEYS = ("file", "f_max", "k_h", "resample", "gamma")
#: the [cohesive] table of --params: the fields of taichi_film.model.laws.cohesive.CohesiveLaw
COHESIVE_KEYS = ("gamma", "gamma_ii", "rule", "eta", "lam", "k_n", "shear_ratio")
#: [disorder] of --params (taichi_film.studies.disorder.Disorder) and the flags that give them
DISORDER_FLAGS = {"spread": "--disorder-spread", "length": "--disorder-length", "on": "--disorder-on",
                  "distribution": "--disorder-distribution", "defects": "--defects", "defect_size": "--defect-size"}
DISORDER_DESTS = {k: v[2:].replace("-", "_") for k, v in DISORDER_FLAGS.items()}
#: the flags of the cohesive law, by field
COHESIVE_FLAGS = {"gamma": "--gamma", "gamma_ii": "--gamma-ii", "rule": "--rule", "eta": "--eta", "lam": "--lam",
                  "k_n": "--k-n", "shear_ratio": "--shear-ratio"}


def read_param_file(path: Path) -> tuple[dict, dict, dict]:
    """(parameter, seed and stage-1 changes) of a TOML or JSON parameter file (its
    [substrate_map] table: :func:`read_param_tables`)."""
    found = read_param_tables(path)
    return found["params"], found["seed"], found["stage1"]


def _read_text(path: Path) -> str:
    """The text of a regular file of sane size (a FIFO or a device would block or never end)."""
    try:
        if not path.is_file():
            raise OSError("not a regular file" if path.exists() else "no such file")
        if path.stat().st_size > MAX_PARAM_FILE_BYTES:
            raise OSError(f"{path.stat().st_size} bytes; a parameter file has at most {MAX_PARAM_FILE_BYTES}")
        return path.read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise ValueError(f"--params {str(path)!r}: cannot read it ({exc})") from None


def _tuples(value):
    """TOML's lists as tuples, nested ones too (a schedule's points)."""
    return tuple(_tuples(v) for v in value) if isinstance(value, list) else value


def read_param_tables(path: Path) -> dict:
    """{"params", "seed", "stage1", "substrate_map", "cohesive", "disorder"} changes of a TOML or JSON parameter file
    (a substrate map's file relative to the parameter file's folder).

    Raises ValueError naming the file and the offending key for an unreadable file,
    an unknown key, a table that is not a table, or a value of the wrong type or out
    of range (the last two checked by building the objects).
    """
    path = Path(path)
    text = _read_text(path)
    try:
        if path.suffix.lower() == ".json":
            data = json.loads(text)
        else:
            import tomllib
            data = tomllib.loads(text)
    except ValueError as exc:  # JSONDecodeError and TOMLDecodeError
        kind = "JSON" if path.suffix.lower() == ".json" else "TOML"
        raise ValueError(f"--params {str(path)!r} is not valid {kind}: {exc}") from None
    if not isinstance(data, dict):
        raise ValueError(f"--params {str(path)!r} must hold a table of keys, not {type(data).__name__}")
    tables = {"seed": SEED_KEYS, "stage1": STAGE1_KEYS, "substrate_map": MAP_KEYS, "cohesive": COHESIVE_KEYS,
              "disorder": tuple(DISORDER_FLAGS), "loading": ("points", "every")}
    found = {"params": {}, "seed": {}, "stage1": {}, "substrate_map": {}, "cohesive": {}, "disorder": {},
             "loading": {}}
    for key, value in data.items():
        if key in tables:
            if not isinstance(value, dict):
                raise ValueError(f"--params {str(path)!r}: {key} must be a table ([{key}]), not {value!r}")
            for sub, v in value.items():
                if sub not in tables[key]:
                    raise ValueError(f"--params {str(path)!r}: unknown key {key}.{sub}; "
                                     f"allowed in [{key}]: {', '.join(tables[key])}")
                found[key][sub] = _tuples(v)
        elif key in PARAM_KEYS:
            found["params"][key] = value
        else:
            raise ValueError(f"--params {str(path)!r}: unknown key {key!r}; allowed: {', '.join(PARAM_KEYS)}, "
                             "[seed], [stage1], [substrate_map], [cohesive], [disorder], [loading]")
    if "file" in found["substrate_map"]:
        found["substrate_map"]["file"] = str(path.parent / str(found["substrate_map"]["file"]))
    try:
        Params().replace(**found["params"])
        Seed(**found["seed"])
        Stage1(**found["stage1"])
        Disorder(**found["disorder"])
        if found["loading"]:
            Schedule(**found["loading"])
    except (ValueError, TypeError) as exc:
        raise ValueError(f"--params {str(path)!r}: {exc}") from None
    return found
