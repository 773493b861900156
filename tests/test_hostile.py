"""Hostile input, as a table: every bad flag, file or folder a user might give a scene,
the stripe scenes and the regime map refuses in one line that names what was typed,
exits 2, ends in no traceback and writes nothing.  ``python tests/test_hostile.py``
prints the table (input, exit code, the line the user sees)."""
import os
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

# (what, command, [extra flags], what the one line must say); {d} is a scratch folder
SCENE = [
    ("odd --size", "telephone_cord", ["--size", "51"], "--size=51: ny=51 is out of range"),
    ("--size below the seed", "telephone_cord", ["--size", "30"], "--size=30 is too small for the seed"),
    ("--size 0", "telephone_cord", ["--size", "0"], "--size=0 is too small for the seed (length=24, width=8 l0): use at least 50"),
    ("--size negative", "telephone_cord", ["--size", "-4"], "--size=-4 is too small for the seed"),
    ("--size not a number", "telephone_cord", ["--size", "big"], "invalid int value: 'big'"),
    ("--size beyond memory", "telephone_cord", ["--size", "100000"], "needs about"),
    ("--eps 1.5", "telephone_cord", ["--eps", "1.5"], "eps=1.5 is out of range"),
    ("--eps nan", "telephone_cord", ["--eps", "nan"], "eps=nan"),
    ("--eps negative", "telephone_cord", ["--eps=-0.1"], "eps=-0.1 is out of range"),
    ("--k-h negative", "telephone_cord", ["--k-h=-1"], "k_h=-1.0 is out of range"),
    ("--k-h inf", "telephone_cord", ["--k-h", "inf"], "k_h=inf must be finite"),
    ("--f-max nan", "telephone_cord", ["--f-max", "nan"], "f_max=nan"),
    ("--f-max negative", "telephone_cord", ["--f-max=-0.1"], "f_max=-0.1 is out of range"),
    ("--tau negative", "telephone_cord", ["--tau=-1"], "--tau=-1.0 is out of range"),
    ("--tau 0", "telephone_cord", ["--tau", "0"], "--tau=0.0 is out of range"),
    ("--tau inf", "telephone_cord", ["--tau", "inf"], "--tau=inf is out of range"),
    ("--frame-every 0", "telephone_cord", ["--frame-every", "0"], "--frame-every=0.0 is out of range"),
    ("--frame-every tiny", "telephone_cord", ["--frame-every", "1e-6"], "--frame-every=1e-06 asks for"),
    ("--metrics-every inf", "telephone_cord", ["--metrics-every", "inf"], "--metrics-every=inf is out of range"),
    ("--fps 0", "telephone_cord", ["--fps", "0"], "--fps=0.0 is out of range"),
    ("--z-max 0", "telephone_cord", ["--z-max", "0"], "--z-max=0.0 is out of range"),
    ("--material with --eps", "telephone_cord", ["--material", "paper_fig10", "--eps", "0.07"],
     "--material sets the film's parameters: it excludes --eps"),
    ("--material unknown", "telephone_cord", ["--material", "unobtainium"], "neither a shipped material"),
    ("--threads 0", "telephone_cord", ["--threads", "0"], "--threads=0 is out of range"),
    ("--seed negative", "telephone_cord", ["--seed=-1"], "--seed=-1 is out of range"),
    ("--checkpoint-minutes 0", "telephone_cord", ["--checkpoint-minutes", "0"], "--checkpoint-minutes=0.0"),
    ("--checkpoint-every negative", "telephone_cord", ["--checkpoint-every=-5"], "--checkpoint-every=-5.0"),
    ("--rest-delta negative", "telephone_cord", ["--rest-delta=-1e-6"], "--rest-delta=-1e-06 is out of range"),
    ("--rest-delta with --full-lattice", "telephone_cord", ["--rest-delta", "0", "--full-lattice"],
     "exclude each other"),
    ("--skip-by with --full-lattice", "telephone_cord", ["--skip-by", "rows", "--full-lattice"],
     "--skip-by and --full-lattice exclude each other"),
    ("--resume with --overwrite", "telephone_cord", ["--resume", "--overwrite"], "exclude each other"),
    ("--arch unknown", "telephone_cord", ["--arch", "tpu"], "invalid choice: 'tpu'"),
    ("--precision f16", "telephone_cord", ["--precision", "f16"], "invalid choice: 'f16'"),
    ("--out empty", "telephone_cord", ["--out", ""], "'' is not a folder name"),
    ("--out is a file", "telephone_cord", ["--out", "{d}/a_file"], "is a file, not a folder"),
    ("--out under a file", "telephone_cord", ["--out", "{d}/a_file/run"], "cannot create the output folder"),
    ("--out not empty", "telephone_cord", ["--out", "{d}/full"], "exists and is not empty"),
    ("--overwrite a folder of someone else's", "telephone_cord", ["--out", "{d}/full", "--overwrite"],
     "holds no run of taichi_film"),
    ("--resume with no run", "telephone_cord", ["--out", "{d}/nothing", "--resume"], "there is no run in"),
    ("--params missing", "telephone_cord", ["--params", "{d}/none.toml"], "cannot read it (no such file)"),
    ("--params a folder", "telephone_cord", ["--params", "{d}"], "cannot read it (not a regular file)"),
    ("--params a FIFO", "telephone_cord", ["--params", "{d}/fifo.toml"], "cannot read it (not a regular file)"),
    ("--params too large", "telephone_cord", ["--params", "{d}/huge.toml"], "a parameter file has at most"),
    ("--params not TOML", "telephone_cord", ["--params", "{d}/broken.toml"], "is not valid TOML"),
    ("--params a JSON list", "telephone_cord", ["--params", "{d}/list.json"], "must hold a table of keys, not list"),
    ("--params unknown key", "telephone_cord", ["--params", "{d}/unknown.toml"], "unknown key 'epsilon'"),
    ("--params a boolean for a number", "telephone_cord", ["--params", "{d}/boolean.toml"],
     "eps=True must be a real number"),
    ("--params a string for a number", "telephone_cord", ["--params", "{d}/string.toml"],
     "k_h='soft' must be a real number"),
    ("--params seed not a table", "telephone_cord", ["--params", "{d}/seedvalue.toml"], "seed must be a table"),
    ("--params negative seed length", "telephone_cord", ["--params", "{d}/seedneg.toml"], "length=-3"),
    ("--params seed on no node", "telephone_cord", ["--params", "{d}/seedtiny.toml"], "the seed covers no node"),
    ("--params seed centre outside the box", "telephone_cord", ["--params", "{d}/seedout.toml"],
     "seed centre=(2, 2) is out of range"),
    ("--params stage1 max_steps 0", "telephone_cord", ["--params", "{d}/stage1.toml"], "max_steps=0 is out of range"),
    ("--params an unstable dtau", "telephone_cord", ["--params", "{d}/dtau.toml"], "dtau=5"),
    ("--substrate-map missing", "telephone_cord", ["--substrate-map", "{d}/none.png", "--map-f-max", "0.02", "0.03"],
     "--substrate-map '{d}/none.png': cannot read it (no such file)"),
    ("--substrate-map a colour image", "telephone_cord", ["--substrate-map", "{d}/rgb.png", "--map-f-max", "0.02",
                                                          "0.03"], "is a colour image (3 channels)"),
    ("--substrate-map a 3D array", "telephone_cord", ["--substrate-map", "{d}/cube.npy", "--map-f-max", "0.02", "0.03"],
     "is a colour image (2 channels)"),
    ("--map-k-h with a negative end", "telephone_cord", ["--substrate-map", "{d}/grey.png", "--map-k-h", "-1", "0.01"],
     "k_h=[-1.0, 0.01] is out of range: two numbers >= 0"),
    ("--map-f-max without a map", "telephone_cord", ["--map-f-max", "0.02", "0.03"], "need --substrate-map FILE"),
    ("stripe: --rows 0", "stripe_nu_0", ["--rows", "0"], "rows=0 is out of range"),
    ("stripe: --ftol 0", "stripe_nu_0", ["--ftol", "0"], "--ftol=0.0 is out of range"),
    ("stripe: --eps1 2", "stripe_nu_0", ["--eps1", "2"], "--eps1='2' is out of range"),
    ("stripe: --length 1", "stripe_nu_0", ["--length", "1"], "length=1"),
    ("map: --eps upside down", "delamination_map", ["--eps", "0.1", "0.05", "0.01"], "is out of range: 0 < MIN"),
    ("map: odd --size", "delamination_map", ["--size", "51"], "--size=51 is out of range"),
    ("map: --workers 0", "delamination_map", ["--workers", "0"], "--workers=0 is out of range"),
    ("map: --k-h negative", "delamination_map", ["--k-h=-1"], "--k-h -1 is out of range"),
    ("map: beyond memory", "delamination_map", ["--size", "60000", "--workers", "2"], "needs about"),
    ("window: unknown case", "detachment_window", ["--cases", "Fig. 11"], "--cases 'Fig. 11' is not one of"),
    ("window: --c 0", "detachment_window", ["--c", "0"], "--c 0 is out of range"),
]

FILES = {
    "broken.toml": "eps = = 0.07\n", "list.json": "[1, 2]", "unknown.toml": "epsilon = 0.07\n",
    "boolean.toml": "eps = true\n", "string.toml": "k_h = 'soft'\n", "seedvalue.toml": "seed = 3\n",
    "seedneg.toml": "[seed]\nlength = -3\n", "seedtiny.toml": "[seed]\nlength = 0.2\nwidth = 0.2\ncentre = [0.0105, 0.0105]\n",
    "seedout.toml": "[seed]\ncentre = [2, 2]\n", "stage1.toml": "[stage1]\nmax_steps = 0\n",
    "dtau.toml": "dtau = 5\n",
}


def scratch(d: Path) -> Path:
    (d / "a_file").write_text("not a folder")
    (d / "full").mkdir()
    (d / "full" / "holiday.jpg").write_text("mine")
    for name, text in FILES.items():
        (d / name).write_text(text)
    (d / "huge.toml").write_text("# " + "x" * 70_000 + "\n")
    import imageio.v2 as imageio
    import numpy as np

    imageio.imwrite(d / "rgb.png", np.zeros((4, 4, 3), np.uint8))
    imageio.imwrite(d / "grey.png", np.zeros((4, 4), np.uint8))
    np.save(d / "cube.npy", np.zeros((2, 2, 2)))
    if not (d / "fifo.toml").exists():
        os.mkfifo(d / "fifo.toml")
    return d


#: put first, so that an input that slipped through would run a small, short case (and
#: the session's backend, f64 on two threads, is the one asked for)
PREFIX = {"telephone_cord": ["--size", "50", "--tau", "3", "--precision", "f64", "--threads", "2", "--no-progress"],
          "stripe_nu_0": ["--rows", "8", "--length", "16", "--precision", "f64", "--threads", "2"],
          "delamination_map": ["--end-tau", "10", "--no-progress"], "detachment_window": ["--no-progress"]}


def run(command, flags, d):
    """Exit code and stderr of ``command`` with ``flags``, in-process (as taichi-film run)."""
    import contextlib
    import io

    from taichi_film.cli import main

    err = io.StringIO()
    flags = PREFIX[command] + [f.replace("{d}", str(d)) for f in flags]
    if "--out" not in flags and command != "stripe_nu_0":
        flags += ["--out", str(d / "out")]
    elif "--out" not in flags:
        flags += ["--out", str(d / "stripe")]
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        try:
            code = main(["run", command, *flags])
        except SystemExit as exc:
            code = exc.code
    return code, err.getvalue()


@pytest.mark.parametrize("what, command, flags, message", SCENE, ids=[c[0] for c in SCENE])
def test_bad_input_is_one_line_exit_2_and_writes_nothing(tmp_path, what, command, flags, message):
    d = scratch(tmp_path)
    before = sorted(str(p) for p in d.rglob("*"))
    code, err = run(command, flags, d)
    assert code == 2 and message.replace("{d}", str(d)) in err and "Traceback" not in err, err
    lines = [line for line in err.splitlines() if line.strip() and not line.startswith(("usage:", " "))]
    assert len(lines) == 1, err
    assert sorted(str(p) for p in d.rglob("*")) == before  # nothing written, nothing removed
    assert (d / "full" / "holiday.jpg").read_text() == "mine"


if __name__ == "__main__":
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        d = scratch(Path(tmp))
        print("| input | command | exit | the line the user saw |\n|---|---|---|---|")
        for what, command, flags, _ in SCENE:
            code, err = run(command, flags, d)
            line = [x for x in err.splitlines() if x.strip() and not x.startswith(("usage:", " "))]
            shown = (line[-1] if line else "").replace(str(d), "D").replace("|", "\\|")
            print(f"| {what} | `{command} {' '.join(flags)}` | {code} | {shown} |")
    sys.exit(0)
