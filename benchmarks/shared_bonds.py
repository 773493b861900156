"""What sharing the bonds between their two ends could gain the lane step, measured before
building it (docs/speed.md, "The limit").

    python benchmarks/shared_bonds.py                       # f32, this tree's step against the stand-in
    python benchmarks/shared_bonds.py --precision f64 --state renders/brain_like/checkpoint-0000450000.npz

Each node's step computes all six of its bonds (vector, length, square root, divide), so
every bond is computed twice, once from each end.  Sharing them would compute three per
node and read the other three from the neighbours.  This writes a *stand-in* of the model
package (its ``lanes/kernels.py`` changed) that does the arithmetic and the memory traffic of that:
each cell computes its bonds 0-2, stores their unit vectors, lengths and inverse lengths
in a field beside the gradients, and reads bonds 3-5 back from that field at a neighbour
cell's address (with the gradients' addressing), negated.  It leaves out the extra ring
rows a real design would need (so it bounds the gain from above), and its physics is
wrong (a bond read back is another one), so ``benchmarks/ab_step.py --restore`` restarts
every block of launches from the same state.  Then it runs that comparison: the stand-in
against this tree's step, in one process, launch by launch.
"""
import argparse
import shutil
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))

import ab_step  # noqa: E402

COMPUTED = """        for k in ti.static(range(6)):
            bk = neighbour(u, j, b, k, ny) - uc
            for d in ti.static(range(3)):
                for l in ti.static(range(L)):
                    bk[d, l] = ref[k][d] + bk[d, l]
            length[k] = ti.sqrt(dot(bk, bk))
            inv[k] = one / length[k]
            a[k] = times(inv[k], bk)
"""
SHARED = COMPUTED.replace("range(6)", "range(3)", 1) + """            BOND_A[t, slot, b, k] = a[k]
            BOND_N[t, slot, b, k] = length[k]
            BOND_I[t, slot, b, k] = inv[k]
        for k in ti.static(range(3, 6)):  # the stand-in: read back at a neighbour's address
            c = b + column_shift(j, k)
            a[k] = -BOND_A[t, slot, c, k - 3]
            length[k] = BOND_N[t, slot, c, k - 3]
            inv[k] = BOND_I[t, slot, c, k - 3]
"""
ANCHOR = """    @ti.func
    def store_bond_gradients("""
FIELDS = """    from .layout import SLOTS

    BOND_A = ti.Matrix.field(3, L, real, shape=(BANDS_MOST, SLOTS, COLUMNS, 3), offset=(0, 0, -1, 0))
    BOND_N = ti.Vector.field(L, real, shape=(BANDS_MOST, SLOTS, COLUMNS, 3), offset=(0, 0, -1, 0))
    BOND_I = ti.Vector.field(L, real, shape=(BANDS_MOST, SLOTS, COLUMNS, 3), offset=(0, 0, -1, 0))

"""


#: cells of a row the stand-in's bond field holds, at most (nx / L for nx up to 8192)
CELLS = 2048
#: the file of the step the stand-in changes
KERNELS = Path("taichi_film/model/lanes/kernels.py")


def stand_in(source: str, columns: int, bands: int) -> str:
    """The stand-in's lanes/kernels.py from this tree's; SystemExit if the bond loop it replaces
    has changed (then this script must follow it)."""
    for what, text in (("the bond loop", COMPUTED), ("store_bond_gradients", ANCHOR)):
        if source.count(text) != 1:
            raise SystemExit(f"{KERNELS}: {what} is not where this stand-in expects it; update "
                             f"benchmarks/shared_bonds.py to the current step")
    fields = FIELDS.replace("BANDS_MOST", str(bands)).replace("COLUMNS", str(columns + 2))
    return source.replace(COMPUTED, SHARED).replace(ANCHOR, fields + ANCHOR)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    parser.add_argument("--state", help="a run's checkpoint-*.npz (default: a seeded 300 x 300 film)")
    parser.add_argument("--precision", choices=("f32", "f64"), default="f32")
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--rounds", type=int, default=30)
    args = parser.parse_args(argv)
    source = (ROOT / KERNELS).read_text()
    with tempfile.TemporaryDirectory() as tmp:
        model = Path(tmp) / "model"
        shutil.copytree(ROOT / "taichi_film" / "model", model, ignore=shutil.ignore_patterns("__pycache__"))
        (model / "lanes" / "kernels.py").write_text(stand_in(source, columns=CELLS, bands=args.threads))
        rest = ["--state", args.state] if args.state else []
        ab_step.main([str(model), "--restore", "--precision", args.precision, "--threads", str(args.threads),
                      "--rounds", str(args.rounds)] + rest)


if __name__ == "__main__":
    main()
