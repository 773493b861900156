"""Shared helpers of the test suite (not fixtures): films to start from, the scenes on a
tiny lattice, and a scene run as a subprocess."""
import dataclasses
import importlib.util
import math
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

import taichi_film as tf

ROOT = Path(__file__).resolve().parents[1]
SCENES = ROOT / "scenes"
#: the paper's delamination scenes (Figs. 6-10)
DELAMINATION = ["brain_like", "halted_blister", "polygonal", "branching", "telephone_cord"]
#: the flags of a scene run on a tiny lattice in the test session's process: its backend (f64,
#: 2 threads) must be what the scene asks for, or init would reset it
FLAGS = ["--size", "24", "--tau", "12", "--frame-every", "3", "--metrics-every", "1.5",
         "--precision", "f64", "--threads", "2", "--no-progress"]
#: the scene a subprocess runs (:func:`scene`), and its flags: 50 x 50 to tau = 900 with a
#: checkpoint every 100
SCENE = SCENES / "telephone_cord.py"
SUBPROCESS_FLAGS = ["--size", "50", "--tau", "900", "--frame-every", "30", "--metrics-every", "15",
                    "--checkpoint-every", "100", "--threads", "1", "--no-progress", "--precision", "f64"]


def load(name):
    """The SCENE of scenes/<name>.py."""
    spec = importlib.util.spec_from_file_location(name, SCENES / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.SCENE


def tiny(scene):
    """A scene with a seed and a stage 1 that fit a tiny lattice."""
    from taichi_film.studies.protocol import Seed, Stage1

    return dataclasses.replace(scene, seed=Seed(length=8, width=4), stage1=Stage1(check_steps=50, max_steps=100))


def scene(out, *extra, **kwargs):
    """scenes/telephone_cord.py with SUBPROCESS_FLAGS into ``out``, as a running subprocess."""
    return subprocess.Popen([sys.executable, str(SCENE), "--out", str(out), *SUBPROCESS_FLAGS, *extra],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kwargs)


def wait_for_checkpoints(out, proc, count, timeout=240):
    """Wait until the run has written ``count`` checkpoints after the one at the start
    of stage 2 (tau = 100, 200, ...), and has not finished."""
    from taichi_film.runs import checkpoint_files

    start = time.time()
    while time.time() - start < timeout:
        steps = [int(p.stem.split("-")[1]) for p in checkpoint_files(out)]
        if steps and max(steps) >= count * 100 / 0.3 and not (out / "final_state.npz").exists():
            return True
        if proc.poll() is not None:
            return False
        time.sleep(0.02)
    return False


def seed_blister(sim, radius, height=0.5, stage1_steps=1500):
    """Detach a disc at the centre of the box, lift it with a smooth bump and let it
    buckle with f_max = infinity; then restore the uniform f_max of the parameters."""
    xy = sim.anchors()
    centre = np.array(sim.box) / 2
    r = np.hypot(*(xy - centre).T)
    disc = r < radius
    sim.detach(disc)
    u = sim.displacements()
    u[disc, 2] = height * (1 - (r[disc] / radius) ** 2)
    sim.set_displacements(u)
    sim.set_f_max(math.inf)
    sim.step(stage1_steps)
    sim.set_f_max(sim.params.f_max)
    sim.reset_time()
    return disc


def delamination_params(**changes):
    base = dict(eps=0.09, k_h=0.01, k_b=0.05, f_max=0.03)
    base.update(changes)
    return tf.Params(**base)


def dying_point(value: int, marker_dir: str, deaths: int = 0, fault: str = "", seconds: float = 0.0) -> dict:
    """A sweep task that counts its attempts in ``marker_dir`` and then: SIGKILLs its own
    worker process the first ``deaths`` times it runs (what the out-of-memory killer does);
    with ``fault="raise"`` raises ValueError; with ``fault="hang"`` never returns (a point
    stuck past any timeout); else sleeps ``seconds``, marks itself done and returns its value
    and square."""
    import os
    import signal
    import time
    from pathlib import Path

    folder = Path(marker_dir)
    attempt = len(list(folder.glob(f"{value}-*"))) + 1
    (folder / f"{value}-{attempt}").touch()
    if attempt <= deaths:
        os.kill(os.getpid(), signal.SIGKILL)
    if fault == "raise":
        raise ValueError(f"value={value} is out of range: the point's own error")
    while fault == "hang":
        time.sleep(0.05)
    time.sleep(seconds)
    (folder / f"done-{value}-{attempt}").touch()
    return {"value": value, "square": value * value}
