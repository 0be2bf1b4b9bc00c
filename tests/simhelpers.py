"""Small builders for hand-written simulator cases: sheets, paths and op lists."""

from __future__ import annotations

import math

from shapely.geometry import LineString, Polygon, box
from shapely.ops import unary_union

from stackcad.model.sheetmap import Region, SheetMap
from stackcad.process.ops import Op, Stage

WIDTH = HEIGHT = 20.0
THICKNESS = 3.0
HALF_KERF = 0.1


def sheet(index: int, *bodies: tuple[str, Polygon], width=WIDTH, height=HEIGHT) -> SheetMap:
    """Sheet ``index`` with the given (label, polygon) bodies; the rest is surplus."""
    work = box(0, 0, width, height)
    regions = [Region(label, poly) for label, poly in bodies]
    rest = work.difference(unary_union([poly for _, poly in bodies])) if bodies else work
    regions += [Region(None, g) for g in getattr(rest, "geoms", [rest]) if not g.is_empty]
    return SheetMap(index, index * THICKNESS, THICKNESS, width, height, regions)


def rect(x0, y0, x1, y1, grow=HALF_KERF, ccw=True) -> list[tuple[float, float]]:
    """A closed rectangular path ``grow`` outside the box (kerf compensation into the surplus)."""
    x0, y0, x1, y1 = x0 - grow, y0 - grow, x1 + grow, y1 + grow
    pts = [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]
    return pts if ccw else pts[::-1]


def circle(cx, cy, r, n=256) -> list[tuple[float, float]]:
    """A counter-clockwise circle of radius ``r`` as ``n`` points (chordal error ~ r*(pi/n)^2/2)."""
    turns = [2 * math.pi * k / n for k in range(n)]
    return [(cx + r * math.cos(t), cy + r * math.sin(t)) for t in turns]


def spiral(cx, cy, r, pitch=1.0) -> list[tuple[float, float]]:
    """An open Archimedean spiral out to radius ``r``, from half a turn (the axle weld's shape)."""
    t0, t1 = math.pi, 2 * math.pi * r / pitch
    n = max(16, int((t1 - t0) / 0.1))
    ts = [t0 + (t1 - t0) * k / n for k in range(n + 1)]
    return [(cx + pitch * t / (2 * math.pi) * math.cos(t), cy + pitch * t / (2 * math.pi) * math.sin(t)) for t in ts]


def disc(cx, cy, r, n=256) -> Polygon:
    return Polygon(circle(cx, cy, r, n))


class Ops:
    """An op list built in execution order: ``ops.cut(0, path)`` returns the new op's id."""

    def __init__(self) -> None:
        self.ops: list[Op] = []

    def add(self, kind, sheet, points, closed=True, side=None, parent=None, stage=0) -> int:
        self.ops.append(Op(len(self.ops), stage, kind, sheet, list(points), closed, side, parent))
        return len(self.ops) - 1

    def cut(self, sheet, points, closed=True, stage=0) -> int:
        return self.add("cut", sheet, points, closed, stage=stage)

    def weld(self, sheet, points, closed=True, stage=0) -> int:
        return self.add("weld", sheet, points, closed, stage=stage)

    def release(self, parent, side, sheet, stage=None, offset=0.2) -> int:
        """A release of ``parent`` on ``side`` through ``sheet..top``, drawn at ``offset``."""
        p = self.ops[parent]
        pts = offset_path(p.points, p.closed, side, offset)
        stage = p.stage if stage is None else stage
        return self.add("release", sheet, pts, p.closed, side, parent, stage)

    def heal(self, sheet, points, side, closed=True, stage=0) -> int:
        return self.add("heal", sheet, points, closed, side, stage=stage)


def offset_path(points, closed, side, d):
    """``points`` moved ``d`` to ``side`` of their direction of travel."""
    if closed:
        poly = Polygon(points)
        inward = (side == "left") == poly.exterior.is_ccw
        moved = poly.buffer(-d if inward else d, join_style="mitre")
        return list(moved.exterior.coords)[:-1]
    sign = 1 if side == "left" else -1
    return list(LineString(points).offset_curve(sign * d).coords)


def one_stage(n_sheets: int) -> list[Stage]:
    return [Stage(0, list(range(n_sheets)))]
