"""What the benchmarks share: the models (every example plus generated stacks), timers and
a table printer.

Models are compiled once per process and cached, so ``run_all.py`` compiles each model
once for all benchmarks.
"""

from __future__ import annotations

import functools
import logging
import random
import runpy
import time
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Sequence

ROOT = Path(__file__).resolve().parent.parent
EXAMPLES = ROOT / "examples"

logging.getLogger("build123d").setLevel(logging.WARNING)
warnings.filterwarnings("ignore", module="stackcad.model.stack")  # tall-stack warnings of generated models


@dataclass
class Model:
    name: str
    stack: object  # stackcad.Stack
    job: object  # stackcad.Job, compiled by stackcad
    seconds: float  # compile time of that job (CPU seconds)


def campus(buildings: int, sheets: int = 5, seed: int = 1):
    """A campus-like stack: a grid of ``buildings`` (boxes and towers, one in four round) of
    random heights on a base plate, all welded to it. Pitch 12 mm, footprints 6-9 mm."""
    from build123d import Circle, Pos, Rectangle

    from stackcad import Stack

    rnd = random.Random(seed)
    cols = max(1, round(buildings**0.5))
    rows = -(-buildings // cols)
    width, height = cols * 12.0 + 10, rows * 12.0 + 10
    stack = Stack(sheets=sheets, thickness=3.0, size=(width, height), name=f"campus{buildings}")
    stack.extrude(Pos(width / 2, height / 2) * Rectangle(width - 4, height - 4), sheets=0, name="base")
    for i in range(buildings):
        r, c = divmod(i, cols)
        at = Pos(11 + 12 * c, 11 + 12 * r)
        w, d = rnd.uniform(6, 9), rnd.uniform(6, 9)
        footprint = at * Circle(min(w, d) / 2) if i % 4 == 3 else at * Rectangle(w, d)
        stack.extrude(footprint, sheets=(1, rnd.randint(1, sheets - 1)), name=f"building{i}")
    return stack


def tiles(n: int = 6):
    """A chessboard of ``n`` x ``n`` loose 10 mm tiles in one sheet, each touching its
    neighbours, under a welded frame: shared edges and their kerf ends meet at every corner."""
    from build123d import Pos, Rectangle

    from stackcad import Stack

    size = 10 * n + 20
    stack = Stack(sheets=2, thickness=3.0, size=(size, size), name=f"tiles{n}")
    for i in range(n):
        for j in range(n):
            tile = stack.extrude(Pos(15 + 10 * i, 15 + 10 * j) * Rectangle(10, 10), sheets=0, name=f"t{i}_{j}")
            stack.loosen(tile)
    frame = Pos(size / 2, size / 2) * (Rectangle(size - 4, size - 4) - Rectangle(10 * n + 4, 10 * n + 4))
    stack.extrude(frame, sheets=(0, 1), name="frame")
    return stack


GENERATED: dict[str, Callable] = {"campus30": lambda: campus(30), "campus100": lambda: campus(100), "tiles6": tiles}


def example_stacks() -> list[tuple[str, object]]:
    """Every Stack defined by examples/*.py, named after the file (and variable, if several)."""
    from stackcad import Stack

    out = []
    for path in sorted(EXAMPLES.glob("*.py")):
        ns = runpy.run_path(str(path), run_name="__stackcad__")
        found = [(var, v) for var, v in ns.items() if isinstance(v, Stack)]
        out += [(path.stem if len(found) == 1 else f"{path.stem}.{var}", stack) for var, stack in found]
    return out


@functools.cache
def models() -> tuple[Model, ...]:
    """The examples and the generated stacks, each compiled once (in ``seconds``)."""
    stacks = example_stacks() + [(name, make()) for name, make in GENERATED.items()]
    out = []
    for name, stack in stacks:
        start = time.process_time()
        job = stack.compile()
        out.append(Model(name, stack, job, time.process_time() - start))
    return tuple(out)


def best_of(fn: Callable[[], object], runs: int = 3) -> float:
    """The shortest CPU time of ``runs`` calls, seconds (this process's: other work on a
    shared machine slows a ratio's two sides alike, where wall time would not)."""
    best = float("inf")
    for _ in range(runs):
        start = time.process_time()
        fn()
        best = min(best, time.process_time() - start)
    return best


def best_of_both(a: Callable[[], object], b: Callable[[], object], runs: int = 5) -> tuple[float, float]:
    """``best_of`` for ``a`` and for ``b``, their calls alternating: a spell in which this
    shared machine runs slower then falls on both sides of their ratio, not on one."""
    best = [float("inf"), float("inf")]
    for _ in range(runs):
        for k, fn in enumerate((a, b)):
            start = time.process_time()
            fn()
            best[k] = min(best[k], time.process_time() - start)
    return best[0], best[1]


def table(headers: Sequence[str], rows: Sequence[Sequence[object]]) -> str:
    """A plain text table, numbers right-aligned."""
    cells = [[str(h) for h in headers]] + [[f"{c:.2f}" if isinstance(c, float) else str(c) for c in r] for r in rows]
    widths = [max(len(r[i]) for r in cells) for i in range(len(headers))]
    lines = []
    for n, r in enumerate(cells):
        lines.append("  ".join(c.ljust(w) if i == 0 else c.rjust(w) for i, (c, w) in enumerate(zip(r, widths))))
        if n == 0:
            lines.append("  ".join("-" * w for w in widths))
    return "\n".join(lines)


def fmt(seconds: float) -> str:
    """m:ss (stackcad.job.timing's format)."""
    from stackcad.job.timing import fmt_time

    return fmt_time(seconds)


def verdict(value: float, target: float, below: bool = True) -> str:
    return "ok" if (value <= target if below else value >= target) else "MISSED"
