"""The CI regression guard: a short run of a few models that fails when compile gets slow or
the job it makes gets worse, against thresholds with room for a noisy, shared machine.

Per model: stackcad's work on the solids (slicing every part again, then ``Stack.compile``
on fresh sheet maps, as ``bench_compile`` measures it) against build123d alone sectioning the
same solids at every sheet's mid-height, the best of three of each, the two alternating
(``common.best_of_both``: a slow spell then falls on both sides of the ratio, and one slow
compile is not the figure); the travel against the lower bound the report prints;
the laser time against the design's bound. Times are CPU seconds of this process, so other
work on the machine slows both sides alike, not the ratio. The models: three examples and
one generated campus of 100 buildings, under a minute on 2 cores.

Exits 1 (printing which) when a ratio is over its threshold, else 0.

Run:  .venv/bin/python benchmarks/guard.py
"""

from __future__ import annotations

import runpy
import statistics
import sys

from common import EXAMPLES, best_of_both, campus, table

COMPILE = 4.0
"""Most the campus's compile may take, as a multiple of build123d's section of the same solids.
1.4-1.6 on a quiet machine on 2026-12-25 after issue 23's tenth round (``bench_compile``'s
campus100), 1.65-2.37 in five fresh-clone CI runs after its ninth and tenth rounds, each
timing one compile (2.6 quiet and 3.3-5.1 in CI after its fourth round, 7.2 after the second,
12.2 before it; 4.2 when PyVRP's tours first ran in every compile, against 2.25 before). CI's
two lanes load the machine and once read twice the quiet figure: 4 leaves that and a half
more, and fails a compile two and a half times as slow as today's."""
EXAMPLES_MEAN = 8.0
"""Most the examples' geometric mean of that ratio may be: 3.6 on a quiet machine on
2026-12-25 after issue 23's tenth round, 3.5-4.35 in the five CI runs (7.4 quiet after the
fourth round, 11.5 after the second, 26 before it, 38 under load). A few solids take
build123d milliseconds to section, while compile's plans cost a fixed tenth of a second or
two, so these ratios swing more than the campus's: twice the quiet figure, and a tenth."""
TRAVEL = 2.5
"""Most the travel may be, as a multiple of the lower bound the report prints."""
JOB_TIME = 1.8
"""Most the laser time may be, as a multiple of the design's bound."""

EXAMPLE_MODELS = ("scissors", "robot", "pinball")
CAMPUS = 100


def stacks() -> list[tuple[str, object]]:
    from stackcad import Stack

    out = []
    for name in EXAMPLE_MODELS:
        ns = runpy.run_path(str(EXAMPLES / f"{name}.py"), run_name="__stackcad__")
        out += [(name, v) for v in ns.values() if isinstance(v, Stack)][:1]
    return out + [(f"campus{CAMPUS}", campus(CAMPUS))]


def main() -> int:
    from bench_compile import build123d_sections, stackcad_compile

    campus(1).compile()  # imports and caches are not what is guarded
    rows, failed = [], []
    for name, stack in stacks():
        jobs = [stack.compile()]  # the job whose travel and laser time are guarded
        ours, base = best_of_both(lambda: stackcad_compile(stack), lambda: build123d_sections(stack), runs=3)
        t = jobs[0].timing()
        ratios = {
            "compile": ours / base,
            "travel": t.total.travel_mm / t.total.bound_travel_mm if t.total.bound_travel_mm > 0 else 1.0,
            "job time": t.total.seconds / t.design.seconds if t.design.seconds > 0 else 1.0,
        }
        limits = {"compile": COMPILE if name.startswith("campus") else float("inf"), "travel": TRAVEL,
                  "job time": JOB_TIME}
        failed += [f"{name}: {k} {v:.2f} > {limits[k]}" for k, v in ratios.items() if v > limits[k]]
        rows.append([name, len(stack.parts), len(jobs[0].ops), f"{ours:.2f}", f"{base:.2f}", *ratios.values()])
    print("regression guard (CPU seconds of this process; thresholds: the campus's compile <= %g x build123d's "
          "section, the examples' geometric mean <= %g; travel <= %g x its bound; laser time <= %g x the design's "
          "bound)" % (COMPILE, EXAMPLES_MEAN, TRAVEL, JOB_TIME))
    print(table(["model", "parts", "ops", "stackcad s", "build123d s", "compile", "travel", "job time"], rows))
    mean = statistics.geometric_mean(r[5] for r in rows if not r[0].startswith("campus"))
    print(f"examples' geometric mean compile ratio {mean:.2f}")
    if mean > EXAMPLES_MEAN:
        failed.append(f"examples' geometric mean compile ratio {mean:.2f} > {EXAMPLES_MEAN}")
    for line in failed:
        print("OVER THRESHOLD:", line)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
