"""Benchmark 2: the travel of our order against the travel lower bound.

Per model: travel in the planner's order and in ours (every pen set from the origin, as
``stackcad.job.timing`` measures it), the bound the report prints (``timing.travel_bound``:
the largest of the nearest-move, spanning-tree and chain bounds, groups of up to
``timing.EXACT`` paths run through exactly), and a tighter bound that runs groups of up to
10 paths through exactly (too slow for every build, fine here). The tight bound is the
exact optimum, precedence aside, wherever every pen has at most 10 paths: there the ratio
measures the order alone; elsewhere it measures the order and the bound's slack together.

To tell the two apart where no bound is tight, ``long solve`` is the best tour found (not a
bound) with the precedence dropped and ten times the solver's iterations: each pen solved by
PyVRP from where the last ended, polished by the local search. Ours / long solve near 1
means the order is near what more search finds, and the rest is the bound's slack (a closed
path is left where it was entered, which the bounds' relaxations do not see) and the
precedence.

Run:  .venv/bin/python benchmarks/bench_travel.py
"""

from __future__ import annotations

import dataclasses
import statistics
import time

from common import models, table, verdict

from stackcad.job.order import routing
from stackcad.job.order.tours import Tour, TourPath, greedy
from stackcad.job.timing import travel_bound, travel_mm

TARGET = 1.3
"""Geometric mean of the default order's travel over the tight bound."""
THOROUGH = 1.15
"""The same for the thorough search (``order="thorough"``)."""
WORST = 1.5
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


def long_solve(job, factor: int = 10) -> float:
    """Travel of the best tours found with no precedence and ``factor`` times the iterations."""
    saved = routing.MAX_ITERATIONS, routing.ITERATIONS_PER_PATH
    routing.MAX_ITERATIONS, routing.ITERATIONS_PER_PATH = saved[0] * factor, saved[1] * factor
    try:
        total = 0.0
        for pen_set in job.pen_plan():
            here = (0.0, 0.0)
            for pen in pen_set.pens:
                ids = list(dict.fromkeys(t.op for t in pen.paths))
                paths = [TourPath(job.op(k)) for k in ids]
                free = [[] for _ in paths]
                starts = [greedy(paths, here, free, free)]
                found = routing._solve(paths, here, list(range(len(paths)))) if len(paths) >= routing.MIN_PATHS else None
                if found is not None:
                    rank, choice = found
                    starts.append((sorted(rank, key=rank.__getitem__), choice))
                cost, seq, choice = min((Tour(paths, here, q, c, free, free).improved() for q, c in starts),
                                        key=lambda t: t[0])
                for _ in range(pen.passes - 1):  # further passes start where the last ended
                    cost += Tour(paths, paths[seq[-1]].leave(choice[seq[-1]]), seq, choice, free, free).cost()
                total += cost
                here = paths[seq[-1]].leave(choice[seq[-1]])
        return total
    finally:
        routing.MAX_ITERATIONS, routing.ITERATIONS_PER_PATH = saved


def thorough(job) -> tuple[float, float, str]:
    """Travel (mm) and CPU seconds of the thorough search run on the compiled job (its
    default order is then one of the starts), and the search whose order was kept."""
    from stackcad.job.order import optimise

    copy = dataclasses.replace(job, ops=list(job.ops), extras=dict(job.extras))
    start = time.process_time()
    optimise(copy, "thorough")
    seconds = time.process_time() - start
    return sum(travel_mm(s) for s in copy.pen_plan()), seconds, copy.extras["order"]["search"]


def main() -> list[list]:
    rows = []
    for m in models():
        ours = sum(travel_mm(s) for s in m.job.pen_plan())
        planner = m.job.extras["order"]["travel_before_mm"]
        start = time.perf_counter()
        reported, tight, exact = bounds(m.job)
        seconds = time.perf_counter() - start
        deep, deep_s, _ = thorough(m.job)
        best = long_solve(m.job) if deep / tight > THOROUGH else deep
        rows.append(
            [m.name, len(m.job.ops), f"{planner:.0f}", f"{ours:.0f}", m.job.extras["order"].get("search", "-"),
             f"{reported:.0f}", ours / reported, f"{tight:.0f}" + (" =opt" if exact else ""), ours / tight,
             f"{deep:.0f}", deep / tight, f"{deep_s:.1f}", f"{best:.0f}", deep / best, f"{seconds:.1f}"]
        )
    print("2. travel (mm): the default order and the thorough one vs the travel lower bound (target ratios "
          "<= %.2f and <= %.2f to the tight bound)" % (TARGET, THOROUGH))
    print(table(["model", "ops", "planner", "default", "search", "bound", "ratio", "tight bound", "ratio", "thorough",
                 "ratio", "thorough cpu s", "long solve", "thorough / long", "bounds s"], rows))
    reported = statistics.geometric_mean(r[6] for r in rows)
    tight = statistics.geometric_mean(r[8] for r in rows)
    deep = statistics.geometric_mean(r[10] for r in rows)
    worst = max(rows, key=lambda r: r[8])
    print(f"default order: geometric mean ratio {reported:.2f} to the reported bound, {tight:.2f} to the tight one "
          f"(target <= {TARGET}): {verdict(tight, TARGET)}; worst {worst[0]} {worst[8]:.2f} (target <= {WORST}): "
          f"{verdict(worst[8], WORST)}")
    print(f"thorough order: geometric mean ratio {deep:.2f} to the tight bound (target <= {THOROUGH}): "
          f"{verdict(deep, THOROUGH)}")
    print("long solve: the best tour found with no precedence and 10x the iterations, where the thorough ratio is "
          f"over {THOROUGH} (else the thorough tour); geometric mean thorough / long solve "
          f"{statistics.geometric_mean(r[13] for r in rows):.2f}")
    return rows


if __name__ == "__main__":
    main()
