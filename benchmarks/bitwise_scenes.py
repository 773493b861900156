"""Every scene's final state at --quick, hashed, to tell whether a change of the code kept
the results bitwise: run it on the tree before and on the tree after, then compare.

    python benchmarks/bitwise_scenes.py run --tree /path/to/old/checkout --json before.json
    python benchmarks/bitwise_scenes.py run --json after.json          # this checkout
    python benchmarks/bitwise_scenes.py compare before.json after.json

Each delamination scene runs at --quick under the threshold law and under the cohesive law
(--adhesion cohesive --gamma 0.3 --k-n 20, constants that hold at every scene's k_h and
f_max, --gamma 0.8 for deposition's weak spots; the cohesive scene keeps its own law), in f32 and f64; each stripe scene (FIRE) in
f32 and f64 on 60 sites to a force of 1e-5.  A run's hash is the SHA-256 of every array of
its final_state.npz (states.npz for a stripe: names, dtypes, shapes and bytes, in sorted
order).  A run takes 10-60 s (one thread each, --jobs at a time).
"""
import argparse
import hashlib
import itertools
import json
import os
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

DELAMINATION = ("brain_like", "halted_blister", "polygonal", "branching", "telephone_cord", "guided_cords",
                "cohesive_cord", "deposition", "random_defects")
STRIPES = ("stripe_nu_third", "stripe_nu_0075", "stripe_nu_0")
COHESIVE = ("--adhesion", "cohesive", "--gamma", "0.3", "--k-n", "20")
STRIPE = ("--length", "60", "--ftol", "1e-5")


def cases(only=None):
    """(label, flags) of every run."""
    out = []
    for name, precision in itertools.product(DELAMINATION, ("f32", "f64")):
        laws = [("threshold", ())] if name != "cohesive_cord" else [("cohesive", ())]
        if name != "cohesive_cord":  # deposition's weak spots need a larger Gamma not to snap
            laws.append(("cohesive", COHESIVE if name != "deposition" else COHESIVE[:3] + ("0.8",) + COHESIVE[4:]))
        for law, extra in laws:
            out.append((f"{name} {law} {precision}", (name, "--precision", precision, *extra)))
    for name, precision in itertools.product(STRIPES, ("f32", "f64")):
        out.append((f"{name} {precision}", (name, "--precision", precision, *STRIPE)))
    return [c for c in out if only is None or any(o in c[0] for o in only)]


def digest(path: Path) -> str:
    h = hashlib.sha256()
    with np.load(path) as data:
        for name in sorted(data.files):
            a = data[name]
            h.update(f"{name} {a.dtype} {a.shape}".encode())
            h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()


def run_one(tree: Path | None, flags, scratch: Path) -> str:
    env = dict(os.environ, TI_CPU_MAX_NUM_THREADS="1")
    if tree is not None:
        env["PYTHONPATH"] = str(tree)
    out = scratch / "_".join(flags).replace("-", "")
    stripe = flags[0] in STRIPES
    quick = () if stripe else ("--quick", "--no-progress")
    cmd = [sys.executable, "-m", "taichi_film", "run", *flags, *quick, "--threads", "1", "--out", str(out)]
    done = subprocess.run(cmd, cwd=scratch, env=env, capture_output=True, text=True)
    if done.returncode != 0:
        return f"failed ({done.returncode}): {done.stderr.strip().splitlines()[-1] if done.stderr else ''}"
    return digest(out / ("states.npz" if stripe else "final_state.npz"))


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True)
    r = sub.add_parser("run", help="run every case and write the hashes")
    r.add_argument("--tree", type=Path, default=None, help="a checkout to import taichi_film from (default: this one)")
    r.add_argument("--json", type=Path, required=True, help="where the hashes go")
    r.add_argument("--jobs", type=int, default=1, help="runs at a time (one thread each; default 1)")
    r.add_argument("--only", nargs="+", default=None, help="only the cases whose label holds one of these")
    c = sub.add_parser("compare", help="compare two runs' hashes")
    c.add_argument("before", type=Path)
    c.add_argument("after", type=Path)
    args = parser.parse_args(argv)
    if args.command == "compare":
        a, b = json.loads(args.before.read_text()), json.loads(args.after.read_text())
        same = 0
        for label in sorted(set(a) | set(b)):
            verdict = "identical" if a.get(label) == b.get(label) and len(a.get(label, "")) == 64 else "DIFFERS"
            same += verdict == "identical"
            print(f"| {label} | {verdict} | {str(a.get(label))[:12]} | {str(b.get(label))[:12]} |")
        print(f"{same} of {len(set(a) | set(b))} identical")
        return 0 if same == len(set(a) | set(b)) else 1
    tree = args.tree.resolve() if args.tree else None
    todo = cases(args.only)
    results = {}
    with tempfile.TemporaryDirectory() as scratch, ThreadPoolExecutor(args.jobs) as pool:
        start = time.perf_counter()
        futures = {label: pool.submit(run_one, tree, flags, Path(scratch)) for label, flags in todo}
        for label, future in futures.items():
            results[label] = future.result()
            print(f"{time.perf_counter() - start:7.1f} s  {label}: {results[label][:16]}", flush=True)
    args.json.write_text(json.dumps(results, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
