"""Benchmark 4: how compile time grows with the number of parts, against build123d's own.

A generated campus (``common.campus``: a grid of buildings of random heights welded to a
base plate, five sheets) of 10, 100, 1,000 and 2,000 buildings. Per size: building the
model (``Stack.extrude`` of every part: B-rep slicing and the overlap and work-area
checks), ``Stack.compile``, and the baseline, build123d alone sectioning the same solids
at every sheet's mid-height (``bench_compile.build123d_sections``). The ratio is
stackcad's work on the solids (slicing every part again, then the compile) over that
baseline, in the same run. Times are CPU seconds of this process (see ``common.best_of``).

Targets: the ratio at 1,000 buildings <= 2, and the exponent of compile time between 100
and 1,000 buildings (log of the time ratio over log of the parts ratio; 1 is linear) <=
1.1. Where it is above, the 1,000-building compile runs again under cProfile and the
functions that take the time are listed.

Run:  .venv/bin/python benchmarks/bench_scaling.py [sizes...]
"""

from __future__ import annotations

import cProfile
import pstats
import sys
import time

import numpy as np
from bench_compile import build123d_sections
from common import campus, table, verdict

SIZES = (10, 100, 1000, 2000)
EXPONENT, RATIO = 1.1, 2.0
"""Targets: compile's exponent from 100 to 1,000 buildings, and stackcad / build123d at 1,000."""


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


def slicing(stack) -> float:
    """Seconds to slice every part's B-rep again (what ``Stack.extrude`` did)."""
    from stackcad.model.slicing import slice_part

    start = time.process_time()
    for part in stack.parts:
        slice_part(part.name, part.shape, stack.boundaries, stack.tolerance, stack.snap)
    return time.process_time() - start


def main(sizes=SIZES) -> list[list]:
    rows, compiles, ratios = [], {}, {}
    campus(1).compile()  # warm up: imports and caches are not what grows
    for n in sizes:
        start = time.process_time()
        stack = campus(n)
        built = time.process_time()
        job = stack.compile()
        done = time.process_time()
        ours = slicing(stack) + (done - built)
        start_b = time.process_time()
        build123d_sections(stack)
        base = time.process_time() - start_b
        compiles[n], ratios[n] = done - built, ours / base
        order = job.extras.get("order", {})
        rows.append([n + 1, len(job.ops), len(job.stages), f"{built - start:.2f}", f"{done - built:.2f}",
                     f"{1000 * (done - built) / (n + 1):.1f}", f"{base:.2f}", f"{ours / base:.2f}",
                     f"{order.get('travel_before_mm', 0):.0f} -> {order.get('travel_after_mm', 0):.0f}"])
    print("4. scaling: campus of n buildings on a base plate; stackcad (slicing + compile) vs build123d sectioning")
    print(table(["parts", "ops", "stages", "build s", "compile s", "compile ms/part", "build123d s", "ratio",
                 "travel mm"], rows))
    slope = None
    if 100 in compiles and 1000 in compiles:
        slope = float(np.log(compiles[1000] / compiles[100]) / np.log(1001 / 101))
        print(f"compile exponent from 101 to 1001 parts {slope:.2f} (target <= {EXPONENT}): "
              f"{verdict(slope, EXPONENT)}")
    if 1000 in ratios:
        print(f"stackcad / build123d at 1001 parts {ratios[1000]:.2f} (target <= {RATIO:.0f}): "
              f"{verdict(ratios[1000], RATIO)}")
    if len(compiles) > 2:
        parts = [n + 1 for n in compiles]
        print(f"fitted exponent over all sizes: compile {exponent(parts, list(compiles.values())):.2f}")
    if slope is not None and slope > EXPONENT:
        profile("compile, 1000 buildings", campus(1000).compile)
    return rows


if __name__ == "__main__":
    main(tuple(int(a) for a in sys.argv[1:]) or SIZES)
