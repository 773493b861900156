"""Keep one mutant per operator site, then a fixed random sample of them, in a cosmic-ray session.

cosmic-ray (``pip install cosmic-ray``) writes each mutant to disk and runs the test
command in a fresh process, which is what the Taichi kernels need (a forked warm process,
as mutmut uses, can hang after Taichi's threads started).  Its operator set replaces each
binary operator by every other one (``*`` by ``+ - / // % ** << >> | & ^``): eleven
mutants per site, most of them failing to compile in a kernel.  This keeps the one
replacement per site that mutmut would make (``*``->``/``, ``+``->``-``, ``-``->``+``,
``/``->``*``, ``**``->``*``, ``%``->``/``, ``&``->``|``, ``|``->``&``), every number,
comparison, boolean and loop mutant, and then a random sample of ``--keep`` of those
(seeded), marking the rest skipped::

    cosmic-ray init tests/mutation/film.toml /tmp/film.sqlite
    python tests/mutation/sample.py /tmp/film.sqlite --keep 60 --seed 1
    cosmic-ray exec tests/mutation/film.toml /tmp/film.sqlite     # in a copy of the repository
    cr-report /tmp/film.sqlite --show-pending

``--same-as OTHER.sqlite`` keeps instead exactly the mutants that were run in another
session (same operator, line text and columns; ``--other-root`` names the checkout that
session mutated, if its file differs): the "before" score of a module is the
same sample run against an older checkout's tests.  The sample is drawn from the mutants
ordered by (operator, occurrence, position), so a seed gives the same sample on the same
file in any session.

The score of the sample estimates the module's score (binomial standard error
sqrt(p(1-p)/n)); the survivors are listed in tests/README.md.
"""
import argparse
import functools
import random
from pathlib import Path

from cosmic_ray.work_db import WorkDB, use_db
from cosmic_ray.work_item import WorkerOutcome, WorkResult

#: the one replacement per binary-operator site that is kept
KEPT_BINARY = {"Mul_Div", "Add_Sub", "Sub_Add", "Div_Mul", "Pow_Mul", "Mod_Div", "BitAnd_BitOr", "BitOr_BitAnd",
               "FloorDiv_Div"}
#: operators dropped whole: a removed decorator only changes how Taichi compiles, never a value
DROPPED = {"core/RemoveDecorator"}


def kept(operator: str) -> bool:
    if operator in DROPPED:
        return False
    if operator.startswith("core/ReplaceBinaryOperator_"):
        return operator.removeprefix("core/ReplaceBinaryOperator_") in KEPT_BINARY
    if operator.startswith("core/ReplaceComparisonOperator_"):
        return not operator.endswith(("_Is", "_IsNot"))  # `x is 1.0`: a syntax warning, not a mutant
    return True


def key(mutation, root: Path = Path(".")) -> tuple:
    """What identifies a mutant across sessions: its operator, occurrence count in its line's
    text and columns; the line's text, not its number, so that a session on an edited file
    still finds the mutants of the lines that did not change."""
    lines = _lines(root / mutation.module_path)
    row, col = mutation.start_pos
    return (str(mutation.module_path), mutation.operator_name, lines[row - 1].strip(), col, mutation.end_pos[1])


def numbered(items, root: Path) -> dict:
    """job id -> (key, n): the n-th mutant of that key in file order (equal lines repeat keys;
    two number mutants of one site, +1 and -1, are told apart by their occurrence order)."""
    order = sorted(items, key=lambda item: [(m.start_pos, m.end_pos, m.operator_name, m.occurrence)
                                            for m in item.mutations])
    seen, names = {}, {}
    for item in order:
        k = tuple(key(m, root) for m in item.mutations)
        seen[k] = seen.get(k, -1) + 1
        names[item.job_id] = (k, seen[k])
    return names


@functools.cache
def _lines(path: Path) -> list:
    return path.read_text().splitlines()


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("session", help="a cosmic-ray session database made by `cosmic-ray init`")
    parser.add_argument("--keep", type=int, default=60, help="mutants to keep after the operator filter (default 60)")
    parser.add_argument("--seed", type=int, default=1, help="seed of the sample (default 1)")
    parser.add_argument("--same-as", metavar="SESSION", help="keep the mutants that ran in this other session")
    parser.add_argument("--other-root", type=Path, default=Path("."), metavar="DIR",
                        help="the checkout the other session mutated (default: this one)")
    args = parser.parse_args(argv)
    if args.keep < 1:
        parser.error(f"--keep must be at least 1, got {args.keep}")
    with use_db(args.session, WorkDB.Mode.open) as db:
        items = sorted(db.pending_work_items, key=lambda item: [key(m) for m in item.mutations])
        candidates = [item for item in items if all(kept(m.operator_name) for m in item.mutations)]
        if args.same_as:
            with use_db(args.same_as, WorkDB.Mode.open) as other:
                done = [(item, result) for item, result in other.completed_work_items]
                names = numbered([item for item, _ in done], args.other_root)
                ran = {names[item.job_id] for item, result in done if result.worker_outcome != WorkerOutcome.SKIPPED}
            mine = numbered(items, Path("."))
            sample = {item.job_id for item in items if mine[item.job_id] in ran}
        else:
            rng = random.Random(args.seed)
            sample = {item.job_id for item in rng.sample(candidates, min(args.keep, len(candidates)))}
        for item in items:
            if item.job_id not in sample:
                db.set_result(item.job_id, WorkResult(output="not in the sample", worker_outcome=WorkerOutcome.SKIPPED))
    how = f"as in {args.same_as}" if args.same_as else f"seed {args.seed}"
    print(f"{len(items)} mutants, {len(candidates)} after the operator filter, {len(sample)} kept ({how})")


if __name__ == "__main__":
    main()
