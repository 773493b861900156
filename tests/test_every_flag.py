"""Every flag of every command, and every key of every parameter table, fed bad values
generated from the parsers themselves.

The flags come from :func:`taichi_film.cli.command_parsers` (``taichi-film run NAME`` for
every scene, ``measure``, ``export``, ``material``); the keys from the dataclasses behind
the ``--params`` tables (:class:`Params`, [seed] :class:`Seed`, [stage1] :class:`Stage1`,
[substrate_map] :class:`SubstrateMap`) and behind a material file (:class:`Material`,
[measured]).  Each flag gets the values of its kind, chosen by its argparse type (or by
:data:`KINDS` where the type is a plain string): for numbers nan, inf, -inf, 0, negative,
huge, a boolean and a string; for integers also a float; for paths a missing file, a
folder, a FIFO, an empty and a garbage file; for lists each place in turn and the wrong
length.  Every one must end with exit 2 and one line that names the flag (or key) and the
value, no traceback, and nothing written or removed in the folder it ran in.  A value
that is legal by design is declared in :data:`LEGAL`, with the reason, and skipped.

A new flag of a number, integer, choice or switch is covered without anyone listing it;
a new flag taking a plain string fails here until :data:`KINDS` says what it holds.
``python tests/test_every_flag.py`` prints every input and the line the user saw.

Nothing expensive can start: the backend, the step, the stripe relaxation and the sweeps
are replaced by a sentinel (:class:`Started`), so a value that slips through fails at once
as "started", and the flags put first (:data:`PREFIX`) keep the run small anyway.
"""
from __future__ import annotations

import argparse
import contextlib
import dataclasses
import io
import os
import signal
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

#: The kind of value of each flag (by argparse dest) whose type is a plain string.
KINDS = {
    "out": "folder", "params": "file", "substrate_map": "file", "material": "material",
    "runs": "file", "materials": "material", "eps1": "number_or_word", "scheduler": "address",
    "also": "pair", "sensitivity": "pair", "cases": "name", "eps_schedule": "pair", "compare": "file", "only": "name",
}

#: Bad values by kind, as typed on a command line.
HUGE = "1e300"
HUGE_INT = "1" + "0" * 30
VALUES = {
    "float": ["nan", "inf", "-inf", "0", "-1", HUGE, "True", "abc"],
    "int": ["0", "-1", HUGE_INT, "True", "abc", "2.5", "nan"],
    "choice": ["not-a-choice", ""],
    "switch": ["=1"],
    "folder": ["{d}/a_file", "{d}/a_file/run", "", "{d}/fifo"],
    "file": ["{d}/missing.toml", "{d}/folder", "{d}/fifo", "{d}/empty.toml", "{d}/garbage.toml"],
    "material": ["{d}/missing.toml", "{d}/folder", "{d}/fifo", "{d}/empty.toml", "{d}/garbage.toml", "unobtainium"],
    "number_or_word": ["nan", "inf", "-inf", "0", "-1", HUGE, "True", "abc"],
    "address": ["", "not an address", "tcp://", "tcp://host:port"],
    "pair": ["1", "a:b", "nan:0.01", "0.05:inf", "-1:0.01", "0:0", "1e300:0.01"],
    "name": ["Fig. 11", ""],
}

#: Good values for the other places of a list flag, and flags a flag needs beside it.
BASE = {"map_f_max": ["0.02", "0.03"], "map_k_h": ["0.01", "0.01"], "map_gamma": ["1.0", "2.0"], "also": ["0.01:1000"],
        "sensitivity": ["0.065:0.01"], "cases": ["Fig. 7"], "runs": [], "materials": [], "run": ["threshold"],
        "disorder_on": ["f_max"], "defect_size": ["4", "10"], "eps_schedule": ["0:0.05"], "series": ["k_h"],
        "compare": ["{d}/report", "{d}/report"], "only": ["sec2.deep"]}
NEEDS = {"map_f_max": ["--substrate-map", "{d}/grey.png"], "map_k_h": ["--substrate-map", "{d}/grey.png"],
         "map_resample": ["--substrate-map", "{d}/grey.png", "--map-f-max", "0.02", "0.03"],
         "map_gamma": ["--substrate-map", "{d}/grey.png", "--adhesion", "cohesive", "--gamma", "1.0"],
         "substrate_map": ["--map-f-max", "0.02", "0.03"],
         **{dest: ["--adhesion", "cohesive", "--gamma", "1.0"] for dest in ("gamma", "gamma_ii", "rule", "eta", "k_n",
                                                                          "shear_ratio")},
         "lam": ["--adhesion", "cohesive", "--gamma", "1.0", "--rule", "hs"],
         "gamma_over_g0": ["--adhesion", "cohesive"], "eps_every": ["--eps-schedule", "0:0.05", "100:0.06"],
         # (--adhesion threshold: the cohesive scenes' law holds to the rigid substrate only)
         "k_z": ["--adhesion", "threshold", "--substrate-model", "winkler"],
         "modulus_ratio": ["--adhesion", "threshold", "--substrate-model", "half-space"],
         "nu_s": ["--adhesion", "threshold", "--substrate-model", "half-space"],
         "roughness": ["--adhesion", "threshold", "--substrate-model", "winkler", "--k-z", "0.002"],
         # (command, dest): a command's own needs, before the flags' common ones
         **{("material", dest): ["paper_fig10", "--run", "threshold"] for dest in ("shear_ratio", "size", "tau", "out")},
         **{(f"run {name}", dest): ["--seeds", "2"] for name in ("brain_like", "halted_blister", "polygonal", "branching",
                                                                 "telephone_cord", "guided_cords", "cohesive_cord",
                                                                 "deposition", "random_defects", "wrinkles",
                                                                 "wrinkle_to_blister")
            for dest in ("workers", "scheduler")}}

#: Flags put first, so that a value that slipped through would at most run a small case
#: (and ask for the session's backend, f64 on two threads).
SCENE_PREFIX = ["--size", "50", "--tau", "3", "--precision", "f64", "--threads", "2", "--no-progress"]
PREFIX = {"delamination": SCENE_PREFIX, "stripe": ["--rows", "8", "--length", "16", "--precision", "f64",
                                                   "--threads", "2"],
          "delamination_map": ["--end-tau", "10", "--no-progress"], "detachment_window": ["--no-progress"],
          "phase_diagram": ["--rows", "8", "--length", "16"]}

#: (command, flag dest or table key, value): why it is legal.  A command of "*" is every one.
LEGAL = {
    ("*", "seed", "0"): "the random seed 0 is a seed like any other",
    ("*", "seed", HUGE_INT): "NumPy's generators take integers of any size",
    ("*", "disorder_spread", "0"): "a spread of 0: a uniform interface, the default",
    ("*", "defects", "0"): "no defects, the default",
    ("*", "eps_schedule", "0:0"): "a jump at tau 0 to eps = 0: a film with no mismatch, the control case",
    ("*", "eps_every", HUGE): "no updates between the schedule's points: its jumps alone",
    ("*", "seeds", "0"): "the seeds 1 and 0: the random seed 0 is a seed like any other",
    ("*", "seeds", HUGE_INT): "the seeds 1 and 10^30: NumPy's generators take integers of any size",
    ("*", "rest_delta", "0"): "0 skips only the rows that would not change at all (bitwise the full lattice)",
    ("*", "eps", "0"): "no mismatch: a flat film that stays flat, the control case",
    ("*", "nu_s", "0"): "a half-space with no lateral contraction (cork): its normal response E_s k / 2",
    ("*", "k_h", "0"): "no in-plane substrate spring: the film slides freely (L2 infinite)",
    ("*", "f_max", "0"): "no adhesion: every node the film pulls up detaches",
    ("*", "f_max", "inf"): "f_max = inf never detaches (stage 1 runs with it)",
    ("*", "f_max", HUGE): "as good as infinite: never detaches",
    ("*", "checkpoint_minutes", "inf"): "never checkpoint on the clock (--checkpoint-every still does)",
    ("*", "checkpoint_minutes", HUGE): "as good as infinite: never on the clock",
    ("*", "checkpoint_every", "inf"): "never checkpoint by tau (the clock still does)",
    ("*", "checkpoint_every", HUGE): "as good as infinite: never by tau",
    ("*", "params", "{d}/empty.toml"): "an empty parameter file changes nothing",
    ("*", "nu", "0"): "nu = 0, Fig. 5's film",
    ("*", "map_f_max", "0"): "f_max = 0 where the map says so: no adhesion there",
    ("*", "map_f_max", "inf"): "f_max = inf where the map is above 0: never detaches there",
    ("*", "map_f_max", HUGE): "as good as infinite: never detaches there",
    ("*", "map_k_h", "0"): "no substrate spring where the map says so",
    ("*", "gamma", HUGE): "an interface as good as unbreakable (as f_max = inf under the threshold)",
    ("*", "gamma_ii", HUGE): "as good as unbreakable in shear",
    ("run detachment_window", "c", HUGE): "f_max = c x 0.03 as good as infinite: never detaches",
    ("run detachment_window", "c", "inf"): "f_max = inf: never detaches",
}
LEGAL_VALUES_OF_TABLES = {
    ("params", "eps", "0"): LEGAL[("*", "eps", "0")],
    ("params", "k_h", "0"): LEGAL[("*", "k_h", "0")],
    ("params", "k_nu", "0"): "k_nu = 0 is the paper's nu = 1/3",
    ("params", "k_b", "0"): "no bending: a membrane (the Euler threshold is zero)",
    ("params", "f_max", "0"): LEGAL[("*", "f_max", "0")],
    ("params", "f_max", "inf"): LEGAL[("*", "f_max", "inf")],
    ("params", "f_max", HUGE): LEGAL[("*", "f_max", HUGE)],
    ("seed", "noise", "0"): "a seed without its random perturbation",
    ("seed", "angle", "0"): "along a lattice direction",
    ("seed", "angle", "-1"): "an angle in radians, either sense",
    ("seed", "centre", "[0, 0]"): "a corner of the periodic box is a point like any other",
    ("substrate_map", "f_max", "[0.5, inf]"): LEGAL[("*", "map_f_max", "inf")],
    ("cohesive", "gamma", "1e300"): LEGAL[("*", "gamma", HUGE)],
    ("cohesive", "gamma_ii", "1e300"): LEGAL[("*", "gamma_ii", HUGE)],
    ("loading", "every", "1e300"): "no updates between the schedule's points: its jumps alone",
    ("disorder", "spread", "0"): LEGAL[("*", "disorder_spread", "0")],
    ("disorder", "defects", "0"): LEGAL[("*", "defects", "0")],
    ("material", "poisson_ratio", "0"): "nu = 0: a film with no Poisson effect (Fig. 5's)",
    ("material", "name", None): "a label: any string", ("material", "source", None): "a label: any string",
    ("material", "notes", None): "free notes: any table", ("measured", "source", None): "a label: any string",
}


class Started(BaseException):
    """What the backend, the step and the sweeps raise here: the input got past the checks."""


def scratch(d: Path) -> Path:
    """The folder a command runs in: a file, a FIFO, an empty folder, an empty and a garbage
    file, a greyscale map, and a folder of the user's that must survive."""
    import imageio.v2 as imageio
    import numpy as np

    (d / "a_file").write_text("not a folder")
    (d / "folder").mkdir()
    (d / "run").mkdir()
    (d / "empty.toml").write_text("")
    (d / "garbage.toml").write_bytes(b"\x00\xff not a file of ours = [\n")
    os.mkfifo(d / "fifo")
    imageio.imwrite(d / "grey.png", np.full((8, 8), 128, np.uint8))
    (d / "report").mkdir()  # a reproduction report, for --compare's other place
    (d / "report" / "report.json").write_text('{"rows": [], "meta": {}}')
    (d / "mine").mkdir()
    (d / "mine" / "holiday.jpg").write_text("mine")
    return d


def commands():
    from taichi_film.cli import command_parsers
    from taichi_film.presets import PRESETS

    found = {}
    for words, parser in command_parsers().items():
        name = words.split()[-1]
        kind = PRESETS[name].kind if words.startswith("run ") else words
        prefix = PREFIX.get(kind, PREFIX.get(name, []))
        found[words] = (parser, prefix)
    return found


def kind_of(action) -> str:
    if action.nargs == 0:
        return "switch"
    if action.choices is not None:
        return "choice"
    if action.dest in KINDS:
        return KINDS[action.dest]
    if action.type is float:
        return "float"
    if action.type is int:
        return "int"
    raise AssertionError(f"flag {action.option_strings or action.dest} takes {action.type}: say in KINDS what it holds")


def legal(command: str, dest: str, value: str) -> bool:
    return (command, dest, value) in LEGAL or ("*", dest, value) in LEGAL


def good_values(action, places: int) -> list:
    """Good values for the places of a list flag: BASE's, or its defaults."""
    if action.dest in BASE:
        return list(BASE[action.dest])
    if isinstance(action.default, (list, tuple)) and len(action.default) >= places:
        return [str(v) for v in action.default]
    return ["1"] * places


def flag_cases():
    """(command, dest, argv, the names of which the line must show one, the value it must show or None)
    for every bad input."""
    cases = []
    for command, (parser, prefix) in commands().items():
        for action in parser._actions:
            if isinstance(action, (argparse._HelpAction, argparse._VersionAction)):
                continue
            kind = kind_of(action)
            flag = action.option_strings[-1] if action.option_strings else None
            needs = NEEDS.get((command, action.dest), NEEDS.get(action.dest, []))
            words = command.split()
            for value in VALUES[kind]:
                if legal(command, action.dest, value):
                    continue
                names = {flag, action.dest, f"--{action.dest.replace('_', '-')}"} if flag else set()
                if kind == "switch":
                    cases.append((command, action.dest, [*words, *prefix, flag + value], names, value[1:]))
                    continue
                places = action.nargs if isinstance(action.nargs, int) else 1
                base = good_values(action, places)
                for k in range(places):
                    given = base[:k] + [value] + base[k + 1:places]
                    if action.nargs in ("+", "*") and base and k == 0 and value:
                        given = base[:1] + [value]
                    if flag and places == 1 and action.nargs not in ("+", "*") and value.startswith("-"):
                        argv = [*words, *prefix, *needs, f"{flag}={value}"]  # argparse reads "-inf" as a flag
                    else:
                        argv = [*words, *prefix, *needs] + ([flag] if flag else []) + given
                    if value.startswith("-") and len(given) > 1 or (action.nargs in ("+", "*") and value[:1] == "-"):
                        # argparse reads a list place "-inf" as a flag: its line names the flag or the value
                        cases.append((command, action.dest, argv, names | {value}, None))
                    else:
                        cases.append((command, action.dest, argv, names, value))
            if isinstance(action.nargs, int) and action.nargs > 1:  # the wrong length
                base = good_values(action, action.nargs)
                cases.append((command, action.dest, [*words, *prefix, *needs, flag, *base[:-1]], {flag}, None))
            elif action.nargs == "+" and flag:
                cases.append((command, action.dest, [*words, *prefix, *needs, flag], {flag}, None))
    return cases


# --------------------------------------------------------------------- the tables
def _toml(value) -> str:
    return value if isinstance(value, str) else repr(value)


#: Bad TOML values by a key's type.
TOML_VALUES = {
    "float": ["nan", "inf", "-inf", "0", "-1", "1e300", "true", '"abc"', "[1.0]", "{ a = 1 }"],
    "int": ["0", "-1", "1" + "0" * 18, "true", '"abc"', "2.5", "[1]"],
    "pair": ["[0.5]", "[0.5, 0.5, 0.5]", '["a", "b"]', "[nan, 0.5]", "[0.5, inf]", "0.5", "[-1, 0.5]"],
    "file": ['"missing.png"', '"folder"', '"fifo"', '"empty.toml"', '"garbage.toml"', "3", "true"],
    "choice": ['"cubic"', "1", "true"],
    "quantity": ["nan", "inf", "-inf", "0", "-1", "1e300", "true", '"abc"', '"1 kg"', "[1.0]"],
    "string": ["3", "true", "[1]"],
    "table": ["3", '"abc"', "[1]"],
}


def _table_kind(table: str, name: str, default) -> str:
    if table == "substrate_map":
        return {"file": "file", "f_max": "pair", "k_h": "pair", "gamma": "pair", "resample": "choice"}[name]
    if table == "cohesive":
        return "choice" if name == "rule" else "float"
    if table == "disorder":
        return {"on": "choice", "distribution": "choice", "defect_size": "pair"}.get(name, "float")
    if table == "loading":
        return "pair" if name == "points" else "float"
    if table in ("material", "measured"):
        if name in ("name", "source"):
            return "string"
        if name in ("notes", "measured"):
            return "table"
        return "float" if name in ("poisson_ratio", "strain", "mode_ratio") else "quantity"
    if isinstance(default, tuple):
        return "pair"
    return "int" if isinstance(default, int) and not isinstance(default, bool) else "float"


PAPER_FIG10 = {"thickness": '"100 nm"', "young_modulus": '"100 GPa"', "poisson_ratio": "0.3333333333333333",
               "strain": "0.065", "substrate_stiffness": '"6e15 Pa/m"', "adhesion_energy": '"222.5154 J/m^2"',
               "mode_ratio": "4.0"}
EXCLUSIVE = {"stress": "strain", "relaxation_length": "substrate_stiffness"}


def table_cases():
    """(table, key, file text, command words, value) for every bad value of every key."""
    from taichi_film.materials import Material
    from taichi_film.model.params import Params
    from taichi_film.studies.protocol import Seed, Stage1
    from taichi_film.studies.substrate import SubstrateMap

    from taichi_film.model.laws.cohesive import CohesiveLaw

    from taichi_film.studies.disorder import Disorder
    from taichi_film.studies.loading import Schedule

    tables = {"params": Params, "seed": Seed, "stage1": Stage1, "substrate_map": SubstrateMap,
              "cohesive": CohesiveLaw, "disorder": Disorder, "loading": Schedule, "material": Material,
              "measured": None}
    cases = []
    for table, cls in tables.items():
        names = (["cord_width", "cord_period", "source"] if cls is None
                 else [f.name for f in dataclasses.fields(cls)])
        for f_name in names:
            default = None
            if cls is not None:
                f = next(f for f in dataclasses.fields(cls) if f.name == f_name)
                default = f.default if f.default is not dataclasses.MISSING else None
                if f.default_factory is not dataclasses.MISSING:
                    default = f.default_factory()
            kind = "quantity" if table == "measured" and f_name != "source" else _table_kind(table, f_name, default)
            if table == "measured" and f_name == "source":
                kind = "string"
            for value in TOML_VALUES[kind]:
                if ((table, f_name, value) in LEGAL_VALUES_OF_TABLES
                        or (table, f_name, None) in LEGAL_VALUES_OF_TABLES):
                    continue
                if table in ("material", "measured"):
                    body = dict(PAPER_FIG10)
                    if table == "material":
                        body.pop(EXCLUSIVE.get(f_name, ""), None)
                        body[f_name] = value
                        text = "".join(f"{k} = {v}\n" for k, v in body.items())
                    else:
                        text = "".join(f"{k} = {v}\n" for k, v in body.items()) + f"[measured]\n{f_name} = {value}\n"
                    cases.append((table, f_name, text, ["material", "{d}/bad.toml"], value))
                    continue
                if table == "params":
                    text = f"{f_name} = {value}\n"
                elif table in ("substrate_map", "cohesive"):
                    base = ({"file": '"grey.png"', "f_max": "[0.02, 0.03]"} if table == "substrate_map"
                            else {"gamma": "1.0", **({"rule": '"hs"'} if f_name == "lam" else {})})
                    base[f_name] = value
                    text = f"[{table}]\n" + "".join(f"{k} = {v}\n" for k, v in base.items())
                else:
                    text = f"[{table}]\n{f_name} = {value}\n"
                cases.append((table, f_name, text, ["run", "telephone_cord", *SCENE_PREFIX, "--params",
                                                    "{d}/bad.toml"], value))
    return cases


# --------------------------------------------------------------------- running one
@contextlib.contextmanager
def sealed_in(d: Path):
    """Run in ``d`` with every expensive start replaced by :class:`Started`: the backend
    (unless it is the session's own), the step of a delamination run, the stripe's
    relaxation and the sweeps of the studies."""
    from unittest import mock

    import taichi_film
    from taichi_film.model import backend
    from taichi_film.runs import scene, stripe_scene
    from taichi_film.studies import sweep

    config, real_init = backend._config, backend.init

    def init(arch="cpu", precision="f64", threads=None, debug=False):
        if backend.BackendConfig(arch, precision, threads, bool(debug)) != config:
            raise Started(f"init({arch}, {precision}, threads={threads})")
        return real_init(arch, precision, threads, debug)

    def started(*args, **kwargs):
        raise Started("the run started")

    cwd = os.getcwd()
    with mock.patch.object(backend, "init", init), mock.patch.object(taichi_film, "init", init, create=True), \
            mock.patch.object(scene, "execute", started), mock.patch.object(stripe_scene, "_run", started), \
            mock.patch.object(sweep, "run_sweep", started):
        os.chdir(d)
        try:
            yield d
        finally:
            os.chdir(cwd)


@pytest.fixture
def sealed(tmp_path):
    with sealed_in(scratch(tmp_path)) as d:
        yield d


def run_words(words, d: Path):
    """(exit code, stderr) of ``taichi-film WORDS`` in-process, given 20 s at most."""
    from taichi_film.cli import main

    def late(signum, frame):
        raise TimeoutError("no answer within 20 s (a FIFO read, or a run that started)")

    err = io.StringIO()
    words = [w.replace("{d}", str(d)) for w in words]
    old = signal.signal(signal.SIGALRM, late)
    signal.setitimer(signal.ITIMER_REAL, 20.0)
    try:
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
            try:
                code = main(words)
            except SystemExit as exc:
                code = exc.code
            except Started as exc:
                code = f"started: {exc}"
            except BaseException:
                import traceback

                traceback.print_exc(file=err)
                code = "Traceback"
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)
    return code, err.getvalue()


def tree(d: Path):
    return sorted((str(p.relative_to(d)), p.is_file() and not p.is_fifo() and p.stat().st_size)
                  for p in d.rglob("*"))


def shown_forms(value: str | None) -> set:
    """The ways a line may show the value typed."""
    if value is None:
        return set()
    forms = {value, repr(value)}
    try:
        x = float(value)
        forms |= {repr(x), f"{x:g}", str(x)}
        if x == int(x):
            forms.add(str(int(x)))
    except (ValueError, OverflowError):
        pass
    return forms


def last_line(err: str) -> str:
    lines = [line for line in err.splitlines() if line.strip()]
    return lines[-1][:300] if lines else "(nothing on stderr)"


def undo(d: Path, before) -> None:
    """Remove what an input that slipped through wrote, so that the next one starts clean."""
    import shutil

    kept = {name for name, _ in before}
    for p in sorted(d.rglob("*"), reverse=True):
        if str(p.relative_to(d)) not in kept:
            shutil.rmtree(p) if p.is_dir() and not p.is_symlink() else p.unlink()


def check_refusal(code, err: str, d: Path, before, names: set, value: str | None) -> str | None:
    """What is wrong with how the input was refused, or None."""
    if code != 2:
        return f"exit {code!r}, not 2"
    if "Traceback" in err:
        return "a traceback"
    lines = [line for line in err.splitlines() if line.strip() and not line.startswith(("usage:", " "))]
    if len(lines) != 1:
        return f"{len(lines)} lines, not one"
    line = lines[0]
    if names and not any(n in line for n in names):
        return f"the line names none of {sorted(names)}"
    forms = {f.replace("{d}", str(d)) for f in shown_forms(value)}
    if value is not None and value != "" and not any(f in line for f in forms):
        return f"the line does not show the value {value!r}"
    if tree(d) != before:
        return "something was written or removed"
    if (d / "mine" / "holiday.jpg").read_text() != "mine":
        return "the user's file changed"
    return None


FLAG_CASES = flag_cases()
TABLE_CASES = table_cases()


#: Delamination scenes whose flags the fast tier leaves to the slow one: they share
#: telephone_cord's parser and checks (runs/settings.py) and differ only in their defaults
#: (guided_cords, with its default substrate map, and wrinkles, with its default half-space,
#: stay in the fast tier; wrinkle_to_blister has both a half-space and a schedule by default).
SHARED_PARSER = ("run brain_like", "run halted_blister", "run polygonal", "run branching", "run random_defects",
                 "run deposition", "run reproduce", "run wrinkle_to_blister")


@pytest.mark.parametrize("command", [pytest.param(c, marks=pytest.mark.slow) if c in SHARED_PARSER else c
                                     for c in sorted({c[0] for c in FLAG_CASES})])
def test_every_flag_refuses_every_bad_value_in_one_line(sealed, command, record_property):
    failures = []
    cases = [c for c in FLAG_CASES if c[0] == command]
    for _, dest, argv, names, value in cases:
        before = tree(sealed)
        code, err = run_words(argv, sealed)
        wrong = check_refusal(code, err, sealed, before, names, value)
        undo(sealed, before)
        if wrong:
            failures.append(f"{' '.join(argv[len(command.split()):])}: {wrong}\n    {last_line(err)}")
    record_property("inputs", len(cases))
    assert not failures, f"{len(failures)} of {len(cases)} inputs:\n" + "\n".join(failures)


@pytest.mark.parametrize("table", sorted({c[0] for c in TABLE_CASES}))
def test_every_key_of_every_table_refuses_every_bad_value_in_one_line(sealed, table, record_property):
    failures = []
    cases = [c for c in TABLE_CASES if c[0] == table]
    for _, key, text, words, value in cases:
        (sealed / "bad.toml").write_text(text)
        before = tree(sealed)
        code, err = run_words(words, sealed)
        shown = None if value.startswith(("[", "{", '"')) or value in ("true",) else value
        names = {key, f"[{table}]"} | ({"--substrate-map"} if (table, key) == ("substrate_map", "file") else set())
        wrong = check_refusal(code, err, sealed, before, names, shown)
        undo(sealed, before)
        if wrong:
            failures.append(f"[{table}] {key} = {value}: {wrong}\n    {last_line(err)}")
    record_property("inputs", len(cases))
    assert not failures, f"{len(failures)} of {len(cases)} inputs:\n" + "\n".join(failures)


def test_the_walk_covers_every_flag_of_every_command():
    """Every flag of every parser gives at least one input, and every scene is a command here."""
    from taichi_film.presets import PRESETS

    covered = {(c[0], c[1]) for c in FLAG_CASES}
    for command, (parser, _) in commands().items():
        for action in parser._actions:
            if not isinstance(action, (argparse._HelpAction, argparse._VersionAction)):
                assert (command, action.dest) in covered, (command, action.dest)
    assert {f"run {name}" for name in PRESETS} <= {c[0] for c in FLAG_CASES}
    print("\n" + summary())


def summary() -> str:
    """What the walk covers, in one line (printed at the end of a pytest run by conftest.py)."""
    flags = {(c[0], c[1]) for c in FLAG_CASES}
    keys = {(c[0], c[1]) for c in TABLE_CASES}
    return (f"generated hostile inputs: {len(flags)} flags of {len(commands())} commands and {len(keys)} keys of "
            f"{len({c[0] for c in TABLE_CASES})} tables, {len(FLAG_CASES) + len(TABLE_CASES)} bad inputs, "
            f"{len(LEGAL) + len(LEGAL_VALUES_OF_TABLES)} values declared legal; "
            f"{sum(c[0] in SHARED_PARSER for c in FLAG_CASES)} of the inputs are the slow tier's "
            f"({', '.join(c.split()[1] for c in SHARED_PARSER)})")


if __name__ == "__main__":
    import tempfile

    import taichi_film as tf

    tf.init(precision="f64", threads=2)
    print("| command | input | exit | the line the user saw |\n|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp, sealed_in(scratch(Path(tmp))) as d:
        for command, dest, argv, _, _ in FLAG_CASES:
            code, err = run_words(argv, d)
            line = [x for x in err.splitlines() if x.strip() and not x.startswith(("usage:", " "))]
            shown = (line[-1] if line else "").replace(str(d), "D").replace("|", "\\|")
            print(f"| {command} | `{' '.join(argv[len(command.split()):]).replace(str(d), 'D')}` | {code} | {shown} |")
