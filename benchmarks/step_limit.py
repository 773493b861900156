"""What bounds the lane step: the instructions and flops per node-step of the code Taichi
emits, the machine's peak, and where the cycles go.

    python benchmarks/step_limit.py [--size 300] [--precision f32] [--k-nu 0] [--lanes L] [--keep DIR]

This machine's virtual CPU gives no hardware counters (``perf stat -e cycles``: not
supported), so the analysis reads the code instead:

1. A child process builds the step for a ``--size``^2 film (Fig. 10's parameters; ``--k-nu``
   > 0 compiles the Poisson term too) with ``TI_PRINT_KERNEL_LLVM_IR_OPTIMIZED=1``, which
   makes Taichi write the optimised LLVM IR of every kernel it compiles.
2. In the step kernel's IR, the loops over the cells of a row are the basic blocks that
   branch to themselves.  For each: its floating-point operations, each counted once per
   vector lane (fadd, fsub, fmul, fdiv, sqrt), per node (divided by the lane count L).
3. Where LLVM's tools are installed (``llc``, ``llvm-mca``; Debian: llvm), the same IR is
   compiled for this CPU and each loop's machine code is run through llvm-mca, LLVM's
   model of the core's ports: cycles per cell, the bottleneck, the instruction mix
   (vector widths, spills to the stack); once as Taichi's JIT compiles it (no fused
   multiply-adds: its target options allow fusion only where an instruction says so, and
   its IR never does) and once with ``-fp-contract=fast`` (what FMA would change).
4. The machine's peak (cores x clock x FMA ports x lanes x 2) and the step's throughput
   measured here, so that the fraction of the peak and of the loops' model is printed.

Each figure is printed; ``--keep DIR`` keeps the IR and the assembly.
"""
import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

CHILD = r"""
import sys, time
from taichi_film.model import backend
backend.init(precision=sys.argv[2], threads=int(sys.argv[4]))
from taichi_film import Params, Simulation
from taichi_film.model.lattice import PeriodicBox
from taichi_film.model.params import CALIBRATED_F_MAX
from taichi_film.studies.protocol import Seed, seed_film
from taichi_film.model import lanes
import numpy as np
n = int(sys.argv[1])
if int(sys.argv[6]):
    lanes.LANE_WIDTHS[sys.argv[2]] = (int(sys.argv[6]),)
p = Params(eps=0.065, k_h=0.01, k_b=0.05, k_nu=float(sys.argv[3]), f_max=CALIBRATED_F_MAX, dtau=0.3)
with Simulation(p, PeriodicBox(n, n), precision=sys.argv[2], rest_delta=None) as sim:
    seed_film(sim, Seed(length=24, width=8), np.random.default_rng(1))
    sim.step(100)
    steps = int(sys.argv[5])
    start = time.perf_counter()
    for _ in range(steps // 100):
        sim.step(100)
    dt = time.perf_counter() - start
    print("LANES", getattr(sim, "lanes", None) or 0)
    print("THROUGHPUT", n * n * (steps // 100) * 100 / dt / 1e6)
"""

OPS = {"fadd": r"= fadd [^<\n]*<(\d+) x", "fsub": r"= fsub [^<\n]*<(\d+) x", "fmul": r"= fmul [^<\n]*<(\d+) x",
       "fdiv": r"= fdiv [^<\n]*<(\d+) x", "sqrt": r"@llvm\.sqrt\.v(\d+)f(?:32|64)\("}


def dump_ir(args, folder: Path) -> dict:
    """Run the child with Taichi's IR dump on, in ``folder``; returns its LANES and THROUGHPUT."""
    env = dict(os.environ, TI_PRINT_KERNEL_LLVM_IR_OPTIMIZED="1", TI_OFFLINE_CACHE="0")
    script = folder / "child.py"  # kernels must live in real files; the child's are the package's
    script.write_text(CHILD)
    done = subprocess.run([sys.executable, str(script), str(args.size), args.precision, str(args.k_nu),
                           str(args.threads), str(args.steps), str(args.lanes or 0)], cwd=folder, env=env, capture_output=True, text=True)
    if done.returncode != 0:
        sys.exit(f"the child failed:\n{done.stderr[-2000:]}")
    return {k: float(v) for k, v in re.findall(r"^(LANES|THROUGHPUT) (\S+)$", done.stdout, re.M)}


def step_kernel(folder: Path) -> Path:
    """The IR file of the lane step (the kernel named steps_...)."""
    found = [p for p in sorted(folder.glob("*.ll")) if re.search(r"define [^\n]*@steps_", p.read_text())]
    if not found:
        sys.exit(f"no step kernel among {len(list(folder.glob('*.ll')))} IR files (is this lattice on the lane step?)")
    return max(found, key=lambda p: p.stat().st_size)


def ir_blocks(ir: str) -> dict:
    """Basic block name -> its IR text."""
    out = {}
    for block in re.split(r"\n(?=[A-Za-z0-9_.]+:)", ir):
        head = block.split("\n", 1)[0]
        if ":" in head and not head.startswith(("define", ";")):
            out[head.split(":")[0].strip()] = block
    return out


def cell_loops(ir_path: Path) -> list[list[str]]:
    """The innermost loops of the step kernel, each as its blocks (header first), from LLVM's
    loop analysis (``opt -passes=print<loops>``); without opt, the blocks that branch to
    themselves."""
    if shutil.which("opt"):
        out = subprocess.run(["opt", "-passes=print<loops>", "-disable-output", str(ir_path)], capture_output=True,
                             text=True).stderr
        loops = [(len(m.group(1)), [b.split("<")[0] for b in m.group(2).split(",")])
                 for m in re.finditer(r"^( *)Loop at depth \d+ containing: %(.*)$", out, re.M)]
        loops = [[b.lstrip("%") for b in blocks] for blocks in (lp[1] for lp in loops)]
        return [lp for lp in loops if not any(set(o) < set(lp) for o in loops)]
    blocks = ir_blocks(ir_path.read_text())
    return [[name] for name, text in blocks.items() if re.search(rf"br [^\n]*label %{re.escape(name)}\b", text)]


def flops(block: str) -> dict:
    return {op: sum(int(w) for w in re.findall(pattern, block)) for op, pattern in OPS.items()}


def asm_blocks(asm: str) -> dict:
    """llc's output cut at its block labels: IR block name -> its instructions (the branches too)."""
    out, name = {}, None
    for line in asm.splitlines():
        s = line.strip()
        if (s.startswith(".LBB") or s.startswith("# %bb.")) and "# %" in s[1:]:
            name = s.rsplit("# %", 1)[1].strip()
            out.setdefault(name, [])
        elif name is not None and s and not s.startswith((".", "#")):
            out[name].append(line)
    return out


def asm_loop(asm: dict, blocks: list[str]) -> str | None:
    """A loop's instructions, its blocks one after another without their branches (as if
    every block ran every iteration)."""
    lines = [line for b in blocks for line in asm.get(b, []) if not line.strip().startswith("j")]
    return "\n".join(lines) + "\n" if lines else None


def mca(asm: str, cpu: str) -> dict:
    """llvm-mca's cycles per iteration, block throughput, bottleneck shares and the mix."""
    with tempfile.NamedTemporaryFile("w", suffix=".s", delete=False) as f:
        f.write(asm)
    try:
        out = subprocess.run(["llvm-mca", f"-mcpu={cpu}", "-iterations=300", "-bottleneck-analysis", f.name],
                             capture_output=True, text=True).stdout
    finally:
        os.unlink(f.name)
    cycles = int(re.search(r"Total Cycles:\s+(\d+)", out).group(1)) / 300
    shares = dict(re.findall(r"- ICX(\w+)\s+\[ ([\d.]+)% \]", out)) or dict(re.findall(r"- \w*?(Port\w+|Divider)\s+\[ ([\d.]+)% \]", out))
    mnemonics = [line.split()[0] for line in asm.splitlines() if line.strip()]
    return {"cycles": cycles, "rthroughput": float(re.search(r"Block RThroughput:\s+([\d.]+)", out).group(1)),
            "dependencies": float((re.search(r"Register Dependencies \[ ([\d.]+)% \]", out) or [0, 0])[1]),
            "shares": {k: float(v) for k, v in shares.items()}, "instructions": len(mnemonics),
            "fma": sum(m.startswith(("vfmadd", "vfmsub", "vfnmadd", "vfnmsub")) for m in mnemonics),
            "spills": asm.count("(%rsp)"), "zmm": asm.count("zmm"), "ymm": asm.count("ymm")}


def lscpu() -> str:
    return subprocess.run(["lscpu"], capture_output=True, text=True).stdout


def clock(text: str) -> float:
    """The nominal clock in GHz from lscpu's model name (2.0 if it names none)."""
    return float((re.search(r"@ ([\d.]+)GHz", text) or [0, 2.0])[1])


def peak(threads: int, precision: str) -> tuple[float, str]:
    """GFLOP/s: cores x clock (lscpu's nominal) x 2 FMA ports x lanes x 2 flops."""
    text = lscpu()
    ghz = clock(text)
    width = 512 if "avx512f" in text else 256 if "avx2" in text else 128
    lanes = width // (32 if precision == "f32" else 64)
    model = (re.search(r"Model name:\s+(.+)", text) or [0, "?"])[1].strip()
    return threads * ghz * 2 * lanes * 2, f"{model}: {threads} cores x {ghz} GHz x 2 FMA ports x {lanes} lanes x 2"


def host_cpu() -> str:
    out = subprocess.run(["llc", "--version"], capture_output=True, text=True).stdout
    return (re.search(r"Host CPU: (\S+)", out) or [0, "native"])[1]


def report(args, found: dict, ir_path: Path, keep: Path) -> None:
    ir = ir_path.read_text()
    L = int(found.get("LANES", 0)) or 1
    blocks = ir_blocks(ir)
    loops = [lp for lp in cell_loops(ir_path) if sum(flops("".join(blocks.get(b, "") for b in lp)).values())]
    print(f"step kernel {ir_path.name}: {len(ir.splitlines())} lines of IR, L = {L} lanes per cell; the innermost "
          f"loops with floating-point work: {len(loops)}")
    total = {}
    for lp in loops:
        per_node = {k: v / L for k, v in flops("".join(blocks.get(b, "") for b in lp)).items()}
        for k, v in per_node.items():
            total[k] = total.get(k, 0.0) + v
        print(f"  {' + '.join(lp)}: per node " + ", ".join(f"{k} {v:.1f}" for k, v in per_node.items()))
    n_flops = sum(total.values())
    print(f"  per node-step in the cell loops: {n_flops:.0f} floating-point operations "
          f"(a divide or square root counted as one; {total.get('fdiv', 0):.1f} divides, {total.get('sqrt', 0):.1f} roots)")
    gflops, how = peak(args.threads, args.precision)
    rate = found.get("THROUGHPUT", 0.0)
    print(f"measured: {rate:.1f} M node-steps/s ({args.size}^2, {args.precision}, {args.threads} threads, full lattice) "
          f"= {rate * n_flops / 1e3:.1f} GFLOP/s; peak {gflops:.0f} GFLOP/s ({how}): {rate * n_flops / 1e3 / gflops:.1%}")
    if not (shutil.which("llc") and shutil.which("llvm-mca")):
        print("llc / llvm-mca not found: no cycle model (Debian: apt-get install llvm)")
        return
    mca_report(args, loops, ir_path, keep, L, rate)


def mca_report(args, loops, ir_path: Path, keep: Path, L: int, rate: float) -> None:
    cpu = args.cpu or host_cpu()
    ghz = clock(lscpu())
    cycles_total = {}
    for label, extra in (("as Taichi compiles it", []), ("with fused multiply-adds", ["-fp-contract=fast"])):
        asm_path = keep / f"step{'_fma' if extra else ''}.s"
        subprocess.run(["llc", "-O3", f"-mcpu={cpu}", *extra, str(ir_path), "-o", str(asm_path)], check=True)
        asm = asm_blocks(asm_path.read_text())
        print(f"llvm-mca, -mcpu={cpu}, {label}:")
        cycles_total[label] = 0.0
        for lp in loops:
            body = asm_loop(asm, lp)
            if body is None:
                continue
            name = lp[0]
            m = mca(body, cpu)
            cycles_total[label] += m["cycles"]
            top = ", ".join(f"{k} {v:.0f} %" for k, v in sorted(m["shares"].items(), key=lambda kv: -kv[1])[:3])
            print(f"  {name}: {m['instructions']} instructions per cell ({m['instructions'] / L:.0f} per node), "
                  f"{m['cycles']:.0f} cycles per cell (ports alone: {m['rthroughput']:.0f}), FMA {m['fma']}, "
                  f"stack operands {m['spills']}, ymm {m['ymm']} zmm {m['zmm']}; busiest: {top}; "
                  f"register dependencies {m['dependencies']:.0f} %")
        per_node = cycles_total[label] / L
        bound = args.threads * ghz * 1e3 / per_node
        print(f"  the cell loops: {per_node:.1f} cycles per node-step -> at most {bound:.0f} M node-steps/s on "
              f"{args.threads} cores at {ghz} GHz" + (f"; measured {rate:.1f} ({rate / bound:.0%})" if rate else ""))


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--size", type=int, default=300, help="nodes per side (default 300)")
    parser.add_argument("--precision", choices=["f32", "f64"], default="f32")
    parser.add_argument("--k-nu", type=float, default=0.0, help="Poisson spring (default 0: the paper's nu = 1/3)")
    parser.add_argument("--threads", type=int, default=2, help="threads of the timed run (default 2)")
    parser.add_argument("--steps", type=int, default=3000, help="steps timed (default 3000)")
    parser.add_argument("--lanes", type=int, default=None,
                        help="force this lane count L (it must divide --size; default: the step's own choice)")
    parser.add_argument("--cpu", default=None, help="llvm-mca's CPU model (default: llc's host CPU)")
    parser.add_argument("--keep", type=Path, default=None, help="keep the IR and the assembly in this folder")
    args = parser.parse_args(argv)
    folder = Path(tempfile.mkdtemp(prefix="step_limit_"))
    try:
        start = time.perf_counter()
        found = dump_ir(args, folder)
        keep = args.keep or folder
        keep.mkdir(parents=True, exist_ok=True)
        ir_path = step_kernel(folder)
        if args.keep:
            ir_path = Path(shutil.copy(ir_path, keep / ir_path.name))
        report(args, found, ir_path, keep)
        print(f"({time.perf_counter() - start:.0f} s)", file=sys.stderr)
    finally:
        shutil.rmtree(folder, ignore_errors=True)


if __name__ == "__main__":
    main()
