"""Benchmark 4: how compile time grows with the number of parts.

A generated campus (``common.campus``: a grid of buildings of random heights welded to a
base plate, five sheets) of 10, 100 and 1,000 buildings. Two times per size: building the
model (``Stack.extrude`` of every part: B-rep slicing and the overlap and work-area
checks) and ``Stack.compile``. The exponent is the least-squares slope of log time on log
parts; 1 is linear. Where it is clearly above 1, the largest size runs again under
cProfile and the functions that take the time are listed, so the owner can fix them.

Run:  .venv/bin/python benchmarks/bench_scaling.py [sizes...]
"""

from __future__ import annotations

import cProfile
import pstats
import sys
import time

import numpy as np
from common import campus, table

SIZES = (10, 100, 1000)
SUPERLINEAR = 1.15


def exponent(sizes, seconds) -> float:
    """Least-squares slope of log(seconds) against log(size)."""
    return float(np.polyfit(np.log(sizes), np.log(seconds), 1)[0])


def profile(label: str, fn, top: int = 8) -> None:
    """Run ``fn`` under cProfile; print stackcad's functions by cumulative time, and every
    function (shapely's too) by own time, each with its heaviest stackcad caller."""
    profiler = cProfile.Profile()
    profiler.enable()
    fn()
    profiler.disable()
    stats = pstats.Stats(profiler).stats
    total = max(v[3] for v in stats.values())

    def name(key) -> str:
        path, line, func = key
        return f"{path.split('stackcad/')[-1]}:{line} {func}" if "stackcad" in path else func

    def caller(key) -> str:
        """The stackcad function the time comes from: up the heaviest callers (shapely's
        own wrappers in between)."""
        for _ in range(6):
            callers = stats[key][4]
            if not callers:
                return ""
            key = max(callers, key=lambda k: callers[k][3])
            if "stackcad" in key[0]:
                return name(key)
        return ""

    ours = sorted((k for k in stats if "stackcad" in k[0]), key=lambda k: -stats[k][3])[1 : top + 1]
    print(f"\nprofile of {label} ({total:.1f} s under cProfile); stackcad by cumulative time:")
    print(table(["function", "calls", "cumulative s", "%"],
                [[name(k), stats[k][0], stats[k][3], f"{100 * stats[k][3] / total:.0f}"] for k in ours]))
    heavy = sorted(stats, key=lambda k: -stats[k][2])[:top]
    print("every function by own time:")
    print(table(["function", "calls", "own s", "%", "called most from"],
                [[name(k), stats[k][0], stats[k][2], f"{100 * stats[k][2] / total:.0f}", caller(k)] for k in heavy]))


def main(sizes=SIZES) -> list[list]:
    rows, builds, compiles = [], [], []
    campus(1).compile()  # warm up: imports and caches are not what grows
    for n in sizes:
        start = time.perf_counter()
        stack = campus(n)
        built = time.perf_counter()
        job = stack.compile()
        done = time.perf_counter()
        order = job.extras.get("order", {})
        builds.append(built - start)
        compiles.append(done - built)
        rows.append([n + 1, len(job.ops), len(job.stages), f"{built - start:.2f}", f"{done - built:.2f}",
                     f"{1000 * (done - built) / (n + 1):.1f}", f"{order.get('travel_before_mm', 0):.0f} -> "
                     f"{order.get('travel_after_mm', 0):.0f}"])
    parts = [n + 1 for n in sizes]
    slopes = {"build": exponent(parts, builds), "compile": exponent(parts, compiles)}
    print("4. scaling: campus of n buildings on a base plate")
    print(table(["parts", "ops", "stages", "build s", "compile s", "compile ms/part", "travel mm"], rows))
    print(f"fitted exponent: build {slopes['build']:.2f}, compile {slopes['compile']:.2f} (target close to 1)")
    largest = sizes[-1]
    if slopes["compile"] > SUPERLINEAR:
        stack = campus(largest)
        profile(f"compile, {largest} buildings", stack.compile)
    if slopes["build"] > SUPERLINEAR:
        profile(f"building the model, {largest} buildings", lambda: campus(largest))
    return rows


if __name__ == "__main__":
    main(tuple(int(a) for a in sys.argv[1:]) or SIZES)
