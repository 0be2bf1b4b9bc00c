"""Benchmark 5: start-up time of ``import stackcad`` and ``stackcad --help``.

Each command runs in a fresh interpreter (subprocess), best of seven; a bare interpreter
(``python -c pass``) is the baseline, and ``import build123d`` shows what lazy imports
spare. DESIGN.md: both must stay fast, so heavy modules load only where they are needed.

Run:  .venv/bin/python benchmarks/bench_startup.py
"""

from __future__ import annotations

import shutil
import subprocess
import sys
import time
from pathlib import Path

from common import table

RUNS = 7
CLI = Path(sys.executable).with_name("stackcad")


def wall(argv: list[str], runs: int = RUNS) -> float:
    """Best wall time of ``runs`` runs of ``argv``, seconds."""
    best = float("inf")
    for _ in range(runs):
        start = time.perf_counter()
        subprocess.run(argv, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        best = min(best, time.perf_counter() - start)
    return best


def main() -> list[list]:
    cli = str(CLI) if CLI.exists() else shutil.which("stackcad")
    commands = {
        "python -c pass": [sys.executable, "-c", "pass"],
        "import stackcad": [sys.executable, "-c", "import stackcad"],
        "stackcad --help": [cli, "--help"],
        "import build123d": [sys.executable, "-c", "import build123d"],
    }
    times = {label: wall(argv, runs=3 if "build123d" in label else RUNS) for label, argv in commands.items()}
    base = times["python -c pass"]
    rows = [[label, f"{1000 * t:.0f}", f"{1000 * (t - base):.0f}"] for label, t in times.items()]
    print(f"5. start-up (ms, best of {RUNS}, fresh interpreter each)")
    print(table(["command", "wall ms", "over bare python ms"], rows))
    return rows


if __name__ == "__main__":
    main()
