"""Lines and exact circular arcs recovered from a toolpath's points.

Toolpaths arrive as polylines (the slicer discretised circles and arcs to a chordal
tolerance). Laser software cuts true arcs more smoothly and from far smaller files, so
writers ask :func:`segments` to find runs of points that lie on one circle and write
them as arcs (SVG ``A``, DXF bulges, G-code ``G2``/``G3``, LightBurn cubic Béziers).

A run of at least four points becomes an arc when every point lies within
``tolerance`` (1e-3 mm) of a least-squares circle through them, they go round it in one
direction, and no chord strays more than ``max_sagitta`` from the circle, so that a
deliberate polygon (a square, a hexagon) is never rounded off. Anything else stays a
line. Coordinates are y up, as in the job; a positive sweep is counter-clockwise.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence, Union

import numpy as np

Point2 = tuple[float, float]

TOLERANCE = 1e-3
"""Largest distance (mm) of a point from the circle its arc is written as."""
MAX_SAGITTA = 0.05
"""Largest gap (mm) between a chord and its arc: a quarter of a typical kerf, so a polygon
that close to a circle cuts the same as the circle."""
MAX_RADIUS = 1e4
"""Larger fitted radii are straight lines with noise."""


@dataclass(frozen=True)
class Line:
    """A straight segment."""

    start: Point2
    end: Point2


@dataclass(frozen=True)
class Arc:
    """A circular arc from ``start`` to ``end`` about ``center``; ``sweep`` in radians, + = CCW."""

    start: Point2
    end: Point2
    center: Point2
    sweep: float

    @property
    def radius(self) -> float:
        return math.dist(self.start, self.center)

    @property
    def bulge(self) -> float:
        """DXF bulge: tan(sweep / 4), positive counter-clockwise."""
        return math.tan(self.sweep / 4.0)

    def split(self, pieces: int) -> list["Arc"]:
        """``pieces`` equal arcs covering this one."""
        cx, cy = self.center
        a0 = math.atan2(self.start[1] - cy, self.start[0] - cx)
        r, step = self.radius, self.sweep / pieces
        ends = [(cx + r * math.cos(a0 + step * i), cy + r * math.sin(a0 + step * i)) for i in range(1, pieces)]
        points = [self.start, *ends, self.end]
        return [Arc(p, q, self.center, step) for p, q in zip(points, points[1:])]

    def quarters(self) -> list["Arc"]:
        """Pieces of at most 90 degrees: every writer can state those without ambiguity."""
        return self.split(max(1, math.ceil(abs(self.sweep) / (math.pi / 2) - 1e-9)))

    def beziers(self, tolerance: float = TOLERANCE) -> list[tuple[Point2, Point2, Point2, Point2]]:
        """Cubic Béziers (start, control 1, control 2, end) within ``tolerance`` of the arc."""
        pieces = len(self.quarters())
        while True:
            curves = [_bezier(a) for a in self.split(pieces)]
            if _bezier_error(curves[0], self.center, self.radius) <= tolerance:
                return curves
            pieces += 1


Segment = Union[Line, Arc]


def segments(
    points: Sequence[Point2],
    closed: bool,
    tolerance: float = TOLERANCE,
    max_sagitta: float = MAX_SAGITTA,
) -> list[Segment]:
    """The path through ``points`` (closing back to the first when ``closed``) as lines and arcs.

    Greedy from the start: at each point take the longest arc that begins there, else one
    line. The segments join end to start; the last one of a closed path ends at the first
    point.
    """
    pts = np.asarray(points, dtype=float)
    if closed:
        pts = np.vstack([pts, pts[:1]])
    out: list[Segment] = []
    i, n = 0, len(pts)
    while i < n - 1:
        arc, j = None, i + 3
        while j < n:
            fitted = _fit_arc(pts[i : j + 1], tolerance, max_sagitta)
            if fitted is None:
                break
            arc, j = fitted, j + 1
        if arc is not None:
            out.append(arc)
            i = j - 1
        else:
            out.append(Line(_pt(pts[i]), _pt(pts[i + 1])))
            i += 1
    return out


def _fit_arc(pts: np.ndarray, tolerance: float, max_sagitta: float) -> Arc | None:
    """The arc through ``pts`` if they pass the tests in the module docstring, else None."""
    start, end = pts[0], pts[-1]
    chord, rel_start = end - start, pts - start
    length = math.hypot(*chord)
    if length > 1e-12:
        offsets = np.abs(chord[0] * rel_start[:, 1] - chord[1] * rel_start[:, 0]) / length
        if offsets.max() < tolerance:
            return None  # straight within tolerance: lines say it exactly
    # Kasa fit, x^2 + y^2 + D x + E y + F = 0, about the mean for conditioning.
    mean = pts.mean(axis=0)
    q = pts - mean
    a = np.column_stack([q, np.ones(len(q))])
    rhs = -(q**2).sum(axis=1)
    (d, e, f), *_ = np.linalg.lstsq(a, rhs, rcond=None)
    c = np.array([-d / 2.0, -e / 2.0])
    r2 = c @ c - f
    if not r2 > 0 or r2 > MAX_RADIUS**2:
        return None
    r = math.sqrt(r2)
    rel = q - c
    if np.abs(np.hypot(rel[:, 0], rel[:, 1]) - r).max() > tolerance:
        return None
    angles = np.unwrap(np.arctan2(rel[:, 1], rel[:, 0]))
    steps = np.diff(angles)
    if not (np.all(steps > 0) or np.all(steps < 0)) or np.abs(steps).max() >= math.pi:
        return None
    sweep = float(angles[-1] - angles[0])
    if abs(sweep) > 2 * math.pi + 1e-9:
        return None
    half_chords = np.hypot(*np.diff(pts, axis=0).T) / 2.0
    if (r - np.sqrt(np.maximum(r2 - half_chords**2, 0.0))).max() > max_sagitta:
        return None
    return Arc(_pt(start), _pt(end), _pt(c + mean), sweep)


def _bezier(arc: Arc) -> tuple[Point2, Point2, Point2, Point2]:
    """The standard cubic for an arc of at most 90 degrees (control length 4/3 tan(sweep/4))."""
    (x0, y0), (x3, y3), (cx, cy) = arc.start, arc.end, arc.center
    k = 4.0 / 3.0 * math.tan(arc.sweep / 4.0)
    c1 = (x0 - k * (y0 - cy), y0 + k * (x0 - cx))
    c2 = (x3 + k * (y3 - cy), y3 - k * (x3 - cx))
    return arc.start, c1, c2, arc.end


def _bezier_error(curve: tuple[Point2, ...], center: Point2, radius: float) -> float:
    """Largest radial distance of the cubic from the circle, sampled finely."""
    t = np.linspace(0.0, 1.0, 33)[:, None]
    p0, p1, p2, p3 = (np.asarray(p) for p in curve)
    xy = (1 - t) ** 3 * p0 + 3 * (1 - t) ** 2 * t * p1 + 3 * (1 - t) * t**2 * p2 + t**3 * p3
    return float(np.abs(np.hypot(*(xy - center).T) - radius).max())


def _pt(p: np.ndarray) -> Point2:
    return (float(p[0]), float(p[1]))
