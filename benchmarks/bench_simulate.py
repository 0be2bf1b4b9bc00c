"""Time simulate() on a full bed: 600 x 300 mm, 6 sheets, ~1,000 regions.

A grid of objects, planned the way the planner plans them (docs/process.md): stepped pyramids
of squares or discs (cut the base at its depth and release the inside, weld each level
and release it outside and, above the level, inside). Each case must come out ok.

The grid also held columns under a larger top in the top sheet, in one stage: cut the
column, release the overhang's underside, cut the top, heal the column's sever in the top
sheet. That heal bridges its cut's kerf and the release's beside it, twice what a heal may
close unless calibrated (docs/process.md, Operations: `heal_max_gap`), and the simulator refuses it:
the planner puts such a top in a later stage. ``column`` is kept to show the refusal
(``--columns``).

Run:  .venv/bin/python benchmarks/bench_simulate.py [--columns]
"""

from __future__ import annotations

import time

import shapely
from shapely.geometry import Point, Polygon, box
from shapely.ops import unary_union

from stackcad.model.sheetmap import Region, SheetMap
from stackcad.process import DEFAULT_PROCESS
from stackcad.process.ops import Op, Stage
from stackcad.simulate import simulate

WIDTH, HEIGHT, SHEETS, PITCH = 600.0, 300.0, 6, 25.0
TOP = SHEETS - 1
HALF_KERF = DEFAULT_PROCESS.kerf / 2
CIRCLE_POINTS = 96


def outline(kind: str, cx: float, cy: float, half: float) -> Polygon:
    if kind == "disc":
        return Point(cx, cy).buffer(half, quad_segs=CIRCLE_POINTS // 4)
    return box(cx - half, cy - half, cx + half, cy + half)


def path(poly: Polygon, grow: float) -> list[tuple[float, float]]:
    """The closed, counter-clockwise cut path ``grow`` outside ``poly``."""
    ring = poly.buffer(grow, join_style="mitre").exterior
    pts = list(ring.coords)[:-1]
    return pts if ring.is_ccw else pts[::-1]


class Bed:
    """Bodies per sheet and ops in planner order."""

    def __init__(self) -> None:
        self.bodies: list[list[tuple[str, Polygon]]] = [[] for _ in range(SHEETS)]
        self.ops: list[Op] = []

    def op(self, kind, sheet, poly=None, side=None, parent=None, grow=HALF_KERF) -> int:
        points = path(poly, grow) if poly is not None else []
        self.ops.append(Op(len(self.ops), 0, kind, sheet, points, True, side, parent))
        return len(self.ops) - 1

    def release(self, parent: int, side: str, sheet: int) -> None:
        d = DEFAULT_PROCESS.release_offset
        poly = Polygon(self.ops[parent].points)
        self.op("release", sheet, poly, side, parent, grow=d if side == "right" else -d)

    def pyramid(self, name, kind, cx, cy, low):
        levels = [outline(kind, cx, cy, 10 - 2.5 * n) for n in range(min(4, SHEETS - low))]
        for n, poly in enumerate(levels):
            self.bodies[low + n].append((name, poly))
        base = self.op("cut", low, levels[0])
        if low < TOP:
            self.release(base, "left", low + 1)
        for n, poly in enumerate(levels[1:], start=1):
            weld = self.op("weld", low + n, poly)
            self.release(weld, "right", low + n)  # the level below to the ring around this one
            if low + n < TOP:
                self.release(weld, "left", low + n + 1)  # this level to the ring above it

    def column(self, name, kind, cx, cy, low):
        shaft, cap = outline(kind, cx, cy, 4), outline("square", cx, cy, 10)
        for s in range(low, TOP):
            self.bodies[s].append((name, shaft))
        self.bodies[TOP].append((name, cap))
        cut = self.op("cut", low, shaft)  # welds the shaft together all the way up
        self.release(cut, "right", TOP)  # ...and the frame of sheet 4 under the cap
        self.op("cut", TOP, cap)
        # the shaft's cut went through the cap; the release outside it took that side's sliver,
        # so the heal bends the one inside (left of the counter-clockwise path)
        self.op("heal", TOP, shaft, "left")

    def sheet_maps(self) -> list[SheetMap]:
        maps = []
        for s, bodies in enumerate(self.bodies):
            rest = box(0, 0, WIDTH, HEIGHT).difference(unary_union([p for _, p in bodies]))
            regions = [Region(n, p) for n, p in bodies]
            regions += [Region(None, g) for g in getattr(rest, "geoms", [rest])]
            maps.append(SheetMap(s, 3.0 * s, 3.0, WIDTH, HEIGHT, regions))
        return maps


def build(columns: bool = False) -> Bed:
    bed = Bed()
    nx, ny = int(WIDTH // PITCH), int(HEIGHT // PITCH)
    for i in range(nx):
        for j in range(ny):
            k = i * ny + j
            cx, cy = (i + 0.5) * PITCH, (j + 0.5) * PITCH
            kind = "disc" if k % 2 else "square"
            if columns and k % 4 == 3:
                bed.column(f"c{k}", kind, cx, cy, low=k % 3)
            else:
                bed.pyramid(f"p{k}", kind, cx, cy, low=k % 3)
    return bed


def main() -> None:
    import sys

    bed = build(columns="--columns" in sys.argv)
    maps = bed.sheet_maps()
    regions = sum(len(m.regions) for m in maps)
    vertices = sum(shapely.get_num_coordinates(r.polygon) for m in maps for r in m.regions)
    by_kind = {k: sum(op.kind == k for op in bed.ops) for k in ("cut", "weld", "release", "heal")}
    print(f"bed {WIDTH:.0f} x {HEIGHT:.0f} mm, {SHEETS} sheets, {regions} regions, {vertices} vertices")
    print(f"{len(bed.ops)} ops: " + ", ".join(f"{n} {k}" for k, n in by_kind.items()))
    start = time.perf_counter()
    outcome = simulate(maps, bed.ops, [Stage(0, list(range(SHEETS)))])
    elapsed = time.perf_counter() - start
    bodies = sum(not p.is_surplus for p in outcome.pieces)
    print(f"{len(outcome.pieces)} pieces ({bodies} bodies), ok={outcome.ok}, "
          f"{len(outcome.errors)} errors, {len(outcome.warnings)} warnings")
    for problem in outcome.problems[:5]:
        print("  ", problem)
    print(f"simulate: {elapsed:.2f} s (target < 10 s)")
    if not outcome.ok:
        raise SystemExit("the benchmark's job should pass verify")


if __name__ == "__main__":
    main()
