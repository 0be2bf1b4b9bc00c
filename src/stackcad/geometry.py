"""2D geometry: B-rep edges and faces to shapely, at a stated chordal tolerance.

Only this module and slicing.py talk to OCP; everything downstream is shapely.
"""

from __future__ import annotations

import math

from shapely import set_precision
from shapely.geometry import MultiPolygon, Polygon
from shapely.validation import make_valid

Point2 = tuple[float, float]


def edge_points(edge, tolerance: float) -> list[Point2]:
    """Points along an OCP/build123d edge in its wire orientation, sagitta <= ``tolerance``."""
    from OCP.BRepAdaptor import BRepAdaptor_Curve
    from OCP.GCPnts import GCPnts_QuasiUniformDeflection
    from OCP.GeomAbs import GeomAbs_Line
    from OCP.TopAbs import TopAbs_REVERSED

    from OCP.GeomAbs import GeomAbs_Circle

    topo = getattr(edge, "wrapped", edge)
    curve = BRepAdaptor_Curve(topo)
    first, last = curve.FirstParameter(), curve.LastParameter()
    if curve.GetType() == GeomAbs_Circle:
        pts = _circle_points(curve, first, last, tolerance)
        return pts[::-1] if topo.Orientation() == TopAbs_REVERSED else pts
    if curve.GetType() == GeomAbs_Line:
        params = [first, last]
    else:
        sampler = GCPnts_QuasiUniformDeflection(curve, tolerance, first, last)
        if not sampler.IsDone() or sampler.NbPoints() < 2:
            n = 64
            params = [first + (last - first) * i / n for i in range(n + 1)]
        else:
            params = [sampler.Parameter(i) for i in range(1, sampler.NbPoints() + 1)]
    pts = []
    for t in params:
        p = curve.Value(t)
        pts.append((p.X(), p.Y()))
    if topo.Orientation() == TopAbs_REVERSED:
        pts.reverse()
    return pts


def _circle_points(curve, first: float, last: float, tolerance: float) -> list[Point2]:
    """Points of a circular arc on a grid of angles fixed by the circle alone.

    Two edges on the same circle (a hole and the axle filling it) then share their
    vertices, so their polygons meet exactly instead of along two different chords.
    """
    circ = curve.Circle()
    c, r = circ.Location(), circ.Radius()
    cx, cy = c.X(), c.Y()
    sense = 1.0 if circ.Axis().Direction().Z() > 0 else -1.0
    p0 = curve.Value(first)
    a0 = math.atan2(p0.Y() - cy, p0.X() - cx)
    a1 = a0 + sense * (last - first)
    step = 2 * math.pi / circle_segments(r, tolerance)
    lo, hi = sorted((a0, a1))
    grid = [k * step for k in range(math.floor(lo / step) + 1, math.ceil(hi / step))]
    grid = [a for a in grid if lo + 1e-9 < a < hi - 1e-9]
    angles = [a0] + (grid if sense > 0 else grid[::-1]) + [a1]
    return [(cx + r * math.cos(a), cy + r * math.sin(a)) for a in angles]


def wire_ring(wire, tolerance: float) -> list[Point2]:
    """A closed wire as a ring of points (first point not repeated), edges in wire order."""
    from OCP.BRepTools import BRepTools_WireExplorer

    explorer = BRepTools_WireExplorer(_as_wire(getattr(wire, "wrapped", wire)))
    ring: list[Point2] = []
    while explorer.More():
        pts = edge_points(explorer.Current(), tolerance)
        if ring and _close(ring[-1], pts[0]):
            pts = pts[1:]
        elif ring and _close(ring[-1], pts[-1]):
            pts = pts[::-1][1:]
        ring.extend(pts)
        explorer.Next()
    if len(ring) > 1 and _close(ring[0], ring[-1]):
        ring.pop()
    return ring


def face_polygon(face, tolerance: float):
    """A planar face as a valid shapely (Multi)Polygon in its XY projection."""
    from OCP.BRepTools import BRepTools

    topo = getattr(face, "wrapped", face)
    outer = BRepTools.OuterWire_s(topo)
    holes = []
    for w in _wires(topo):
        if not w.IsSame(outer):
            holes.append(wire_ring(w, tolerance))
    poly = Polygon(wire_ring(outer, tolerance), [h for h in holes if len(h) >= 3])
    return clean(poly)


GRID = 1e-6
"""Coordinates are snapped to this grid (mm) so shared outlines compare exactly."""


def clean(geom):
    """Valid polygonal geometry only, on the coordinate grid (drops lower-dimension slivers)."""
    if not geom.is_valid:
        geom = make_valid(geom)
    geom = set_precision(geom, GRID)
    polys = polygons(geom)
    return MultiPolygon(polys) if len(polys) != 1 else polys[0]


def polygons(geom) -> list[Polygon]:
    """The polygons of any shapely result, largest first, empty and zero-area ones dropped."""
    out: list[Polygon] = []
    stack = [geom]
    while stack:
        g = stack.pop()
        if g.is_empty:
            continue
        if isinstance(g, Polygon):
            if g.area > 0:
                out.append(g)
        elif hasattr(g, "geoms"):
            stack.extend(g.geoms)
    return sorted(out, key=lambda p: (-p.area, p.bounds))


def circle_segments(radius: float, tolerance: float) -> int:
    """Segments for a full circle whose sagitta stays within ``tolerance``."""
    if radius <= tolerance:
        return 8
    return max(8, math.ceil(math.pi / math.acos(1 - tolerance / radius)))


def _wires(topo):
    from OCP.TopAbs import TopAbs_WIRE
    from OCP.TopExp import TopExp_Explorer

    exp = TopExp_Explorer(topo, TopAbs_WIRE)
    while exp.More():
        yield _as_wire(exp.Current())
        exp.Next()


def _as_wire(shape):
    # OCP 7.9 names the downcast TopoDS.Wire_s, OCP 8 TopoDS.Wire
    from OCP.TopoDS import TopoDS

    return getattr(TopoDS, "Wire_s", None)(shape) if hasattr(TopoDS, "Wire_s") else TopoDS.Wire(shape)


def _close(a: Point2, b: Point2, eps: float = 1e-6) -> bool:
    return abs(a[0] - b[0]) <= eps and abs(a[1] - b[1]) <= eps
