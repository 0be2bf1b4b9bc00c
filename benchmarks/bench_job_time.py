"""Benchmark 1: estimated job time against a naive export of the same model.

The naive export (``common.naive_job``) cuts every body region's outline and holes in
every sheet as its own operation at that sheet, sheet by sheet in model order: no
coincident boundaries merged into one deeper cut, no sorting. It is not even a working
job (no welds, releases or heals), so it only bounds what merging and ordering buy. The
planner's own order of our ops, before ``stackcad.job.order``, is shown as well, so the
ordering's share is visible. Times are ``stackcad.job.timing`` estimates on the job's machine.

Run:  .venv/bin/python benchmarks/bench_job_time.py
"""

from __future__ import annotations

import statistics

from common import fmt, models, naive_job, table, verdict

TARGET = 0.7


def main() -> list[list]:
    rows = []
    for m in models():
        ours = m.job.estimate()
        naive = naive_job(m.job).estimate()
        order = m.job.extras.get("order", {})
        travel = (order.get("travel_after_mm", 0), order.get("travel_before_mm", 0))
        rows.append([m.name, len(m.job.ops), fmt(naive), fmt(ours), ours / naive, "%.0f / %.0f" % travel])
    print("1. estimated job time: ours vs a naive export (target ratio <= %.1f)" % TARGET)
    print(table(["model", "ops", "naive", "ours", "ratio", "travel mm, ordered / planner's"], rows))
    ratio = statistics.geometric_mean(r[4] for r in rows)
    print(f"geometric mean ratio {ratio:.2f}: {verdict(ratio, TARGET)}")
    return rows


if __name__ == "__main__":
    main()
