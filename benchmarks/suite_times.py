"""The test suite's times on a clean clone with an empty Taichi cache, as tests/README.md gives them.

    python benchmarks/suite_times.py            # print the table
    python benchmarks/suite_times.py --write    # and put it into tests/README.md

Clones this repository's HEAD into a temporary folder, points Taichi's offline cache at an
empty folder, and runs the README's test command (``python -m pytest``: the fast tier) and
the slow tier (``python -m pytest -m slow -n 0``) there with this interpreter, as
``.ci/run`` does after its install.  Printed: each tier's tests, its time in pytest and
its wall time, the slowest tests of each, the CPU, and a reference loop
(``sum(range(10**8))``) timed before and after, because this machine's speed drifts up to
2x within minutes.  ``--write`` replaces the part of tests/README.md between the markers
``<!-- suite-times -->`` and ``<!-- /suite-times -->``.  About 3 + 7 minutes on two cores.
"""
import argparse
import datetime
import os
import platform
import subprocess
import sys
import tempfile
import time
import xml.etree.ElementTree as ET
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "tests" / "README.md"
BEGIN, END = "<!-- suite-times -->", "<!-- /suite-times -->"
TIERS = {"fast": [sys.executable, "-m", "pytest"], "slow": [sys.executable, "-m", "pytest", "-m", "slow", "-n", "0"]}


def reference() -> float:
    start = time.perf_counter()
    sum(range(10**8))
    return time.perf_counter() - start


def cpu_name() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def run_tier(name: str, clone: Path, env: dict) -> dict:
    """Run one tier in the clone; its counts and times from pytest's JUnit report."""
    report = clone / f"junit-{name}.xml"
    ref_before = reference()
    start = time.perf_counter()
    done = subprocess.run([*TIERS[name], "-q", "-p", "no:cacheprovider", f"--junitxml={report}"], cwd=clone, env=env,
                          capture_output=True, text=True)
    wall = time.perf_counter() - start
    ref_after = reference()
    if not report.exists():
        raise SystemExit(f"the {name} tier wrote no report (exit {done.returncode}):\n{done.stdout[-2000:]}")
    suite = ET.parse(report).getroot()
    suite = suite.find("testsuite") if suite.tag == "testsuites" else suite
    cases = [(float(c.get("time", 0)), f"{c.get('classname', '').split('.')[-1]}::{c.get('name')}")
             for c in suite.iter("testcase")]
    return {"tests": int(suite.get("tests")), "failures": int(suite.get("failures")) + int(suite.get("errors")),
            "skipped": int(suite.get("skipped")), "time": float(suite.get("time")), "wall": wall,
            "exit": done.returncode, "slowest": sorted(cases, reverse=True)[:6], "ref": (ref_before, ref_after)}


def table(results: dict, commit: str) -> str:
    lines = [f"Measured by `python benchmarks/suite_times.py --write` on {datetime.date.today()} at commit "
             f"`{commit}`, {os.cpu_count()} cores ({cpu_name()}), Python {platform.python_version()}: a clean "
             "clone, an empty Taichi cache. The reference loop (`sum(range(10**8))`) before and after each tier "
             "says how fast the machine was.", "",
             "| tier | command | tests (failed, skipped) | in pytest | wall | reference loop |", "|---|---|---|---|---|---|"]
    for name, r in results.items():
        command = " ".join(["python"] + TIERS[name][1:])
        lines.append(f"| {name} | `{command}` | {r['tests']} ({r['failures']}, {r['skipped']}) | {r['time']:.1f} s | "
                     f"{r['wall']:.1f} s | {r['ref'][0]:.2f} s, {r['ref'][1]:.2f} s |")
    for name, r in results.items():
        lines += ["", f"The {name} tier's slowest tests (s, on a cold cache: a test that compiles a kernel first pays "
                      "for it):", ""]
        lines += [f"- {t:.1f} `{case}`" for t, case in r["slowest"]]
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], epilog=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--write", action="store_true", help="put the table into tests/README.md")
    parser.add_argument("--tiers", nargs="+", choices=tuple(TIERS), default=list(TIERS), help="default: both")
    args = parser.parse_args(argv)
    commit = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"], capture_output=True,
                            text=True, check=True).stdout.strip()
    with tempfile.TemporaryDirectory() as tmp:
        clone, cache = Path(tmp) / "clone", Path(tmp) / "ticache"
        subprocess.run(["git", "clone", "-q", str(ROOT), str(clone)], check=True)
        env = dict(os.environ, TI_OFFLINE_CACHE_FILE_PATH=str(cache))
        results = {}
        for name in args.tiers:
            print(f"{name} tier ...", flush=True)
            results[name] = run_tier(name, clone, env)
    text = table(results, commit)
    print(text)
    if args.write:
        readme = README.read_text()
        if BEGIN not in readme or END not in readme:
            raise SystemExit(f"{README} has no {BEGIN} ... {END} block to replace")
        head, rest = readme.split(BEGIN, 1)
        README.write_text(head + BEGIN + "\n" + text + END + rest.split(END, 1)[1])
    return max((r["exit"] for r in results.values()), default=0)


if __name__ == "__main__":
    sys.exit(main())
