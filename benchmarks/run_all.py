"""Every benchmark, one after another, each printing its table; the models are compiled
once and shared (``common.models``). About 10 minutes, most of it the 1,000-part campus.

Run:  .venv/bin/python benchmarks/run_all.py [names...]   (e.g. travel compile: those alone)
"""

from __future__ import annotations

import platform
import sys
import time

import bench_batch
import bench_compile
import bench_job_time
import bench_scaling
import bench_simulate
import bench_startup
import bench_travel
from common import models

import stackcad


def main() -> None:
    start = time.perf_counter()
    print(f"stackcad {stackcad.__version__}, Python {platform.python_version()}, {platform.machine()}")
    print(f"models: {', '.join(m.name for m in models())}\n")
    benches = (bench_job_time, bench_travel, bench_compile, bench_scaling, bench_startup, bench_simulate, bench_batch)
    chosen = sys.argv[1:]
    for bench in benches:
        if chosen and bench.__name__.removeprefix("bench_") not in chosen:
            continue
        bench.main()
        print()
    print(f"all benchmarks: {time.perf_counter() - start:.0f} s")


if __name__ == "__main__":
    main()
