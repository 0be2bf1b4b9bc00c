"""Benchmark 2: the travel of our order against the travel lower bound.

Per model: travel in the planner's order and in ours (every pen set from the origin, as
``stackcad.job.timing`` measures it), the bound the report prints (``timing.travel_bound``:
the largest of the nearest-move, spanning-tree and chain bounds, groups of up to
``timing.EXACT`` paths run through exactly), and a tighter bound that runs groups of up to
10 paths through exactly (too slow for every build, fine here). The tight bound is the
exact optimum, precedence aside, wherever every pen has at most 10 paths: there the ratio
measures the order alone; elsewhere it measures the order and the bound's slack together.

Run:  .venv/bin/python benchmarks/bench_travel.py
"""

from __future__ import annotations

import statistics
import time

from common import models, table, verdict

from stackcad.job.timing import travel_bound, travel_mm

TARGET = 1.15
TIGHT = 10


def bounds(job) -> tuple[float, float, bool]:
    """(bound as reported, tight bound, whether the tight one is exact) over all pen sets."""
    reported = tight = 0.0
    exact = True
    for pen_set in job.pen_plan():
        groups = [pen.paths for pen in pen_set.pens for _ in range(pen.passes)]
        reported += travel_bound(groups)[0]
        tight += travel_bound(groups, exact=TIGHT)[0]
        exact &= all(len(g) <= TIGHT for g in groups)
    return reported, tight, exact


def main() -> list[list]:
    rows = []
    for m in models():
        ours = sum(travel_mm(s) for s in m.job.pen_plan())
        planner = m.job.extras["order"]["travel_before_mm"]
        start = time.perf_counter()
        reported, tight, exact = bounds(m.job)
        rows.append(
            [m.name, len(m.job.ops), f"{planner:.0f}", f"{ours:.0f}", f"{reported:.0f}", ours / reported,
             f"{tight:.0f}" + (" =opt" if exact else ""), ours / tight, f"{time.perf_counter() - start:.1f}"]
        )
    print("2. travel (mm): our order vs the travel lower bound (target ratio <= %.2f)" % TARGET)
    print(table(["model", "ops", "planner", "ours", "bound", "ratio", "tight bound", "ratio", "bounds s"], rows))
    reported = statistics.geometric_mean(r[5] for r in rows)
    tight = statistics.geometric_mean(r[7] for r in rows)
    print(f"geometric mean ratio {reported:.2f} to the reported bound, {tight:.2f} to the tight one: "
          f"{verdict(tight, TARGET)}")
    return rows


if __name__ == "__main__":
    main()
