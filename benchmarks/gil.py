"""Does a Taichi kernel let other Python threads run while it runs on the CPU?

    python benchmarks/gil.py

A thread counts in a Python loop while the main thread runs one long kernel (one
Taichi thread); the count during the kernel against the count in the half second after it
says whether the kernel held the GIL.  (The answer decides whether frames and metrics can
be computed on a thread beside the step, or need a process: docs/speed.md.)
"""
import threading
import time

import taichi as ti


def main():
    ti.init(arch=ti.cpu, cpu_max_num_threads=1, offline_cache=False, log_level=ti.WARN)
    x = ti.field(ti.f32, shape=2_000_000)

    @ti.kernel
    def work(n: ti.i32):
        for _ in range(1):  # one serial task
            for _k in range(n):
                for j in range(2_000_000):
                    x[j] = ti.sqrt(x[j] + 1.0)

    work(1)
    state = {"count": 0, "stop": False}

    def spin():
        while not state["stop"]:
            state["count"] += 1

    thread = threading.Thread(target=spin)
    thread.start()
    time.sleep(0.2)
    c0, t0 = state["count"], time.perf_counter()
    work(600)
    c1, t1 = state["count"], time.perf_counter()
    time.sleep(0.5)
    c2 = state["count"]
    state["stop"] = True
    thread.join()
    during, after = (c1 - c0) / (t1 - t0), (c2 - c1) / 0.5
    print(f"kernel {t1 - t0:.2f} s: the other thread counted {during:,.0f}/s during it, {after:,.0f}/s after it "
          f"({during / after:.0%}): the kernel {'held' if during < 0.5 * after else 'released'} the GIL")


if __name__ == "__main__":
    main()
