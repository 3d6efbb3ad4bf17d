"""Overhead of the Python layer: one solve from Python against `ffp bench`'s
median for the same case, and solve_many over 10^4 configurations at 1 and
2 threads. Usage: python python/bench.py [case.json]"""

import os
import statistics
import sys
import time

import ffp

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))
case = sys.argv[1] if len(sys.argv) > 1 else os.path.join(ROOT, "tests", "cases", "b17_roll_p02_LF.json")
c = ffp.Configuration.load(case)
for _ in range(200):
    c.solve()
times = []
for _ in range(2000):
    t = time.perf_counter()
    c.solve()
    times.append(time.perf_counter() - t)
print(f"Configuration.solve: median {statistics.median(times) * 1e6:.1f} us over 2000 ({os.path.basename(case)})")
times = []
for _ in range(500):
    t = time.perf_counter()
    ffp.solve_case(case)
    times.append(time.perf_counter() - t)
print(f"solve_case (reads the case and URDF each call): median {statistics.median(times) * 1e6:.1f} us")
configs = [c] * 10_000
for threads in (1, 2):
    t = time.perf_counter()
    ffp.solve_many(configs, threads=threads)
    dt = time.perf_counter() - t
    print(f"solve_many 10^4, {threads} thread(s): {dt:.3f} s ({dt / 1e4 * 1e6:.1f} us per solve)")
