"""2D geometry: B-rep edges and faces to shapely, at a stated chordal tolerance, and back.

Only this module and slicing.py talk to OCP; everything downstream is shapely.
"""

from __future__ import annotations

import math

import numpy as np
import shapely
from shapely import STRtree, set_precision
from shapely.geometry import LineString, MultiPolygon, Polygon
from shapely.validation import make_valid

Point2 = tuple[float, float]


def edge_points(edge, tolerance: float) -> list[Point2]:
    """Points along an OCP/build123d edge in its wire orientation, sagitta <= ``tolerance``."""
    from OCP.BRepAdaptor import BRepAdaptor_Curve
    from OCP.GCPnts import GCPnts_QuasiUniformDeflection
    from OCP.GeomAbs import GeomAbs_Circle, GeomAbs_Line
    from OCP.TopAbs import TopAbs_REVERSED

    topo = getattr(edge, "wrapped", edge)
    curve = BRepAdaptor_Curve(topo)
    first, last = curve.FirstParameter(), curve.LastParameter()
    if curve.GetType() == GeomAbs_Circle and abs(abs(curve.Circle().Axis().Direction().Z()) - 1) < 1e-9:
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
    """Points of a horizontal circular arc on a grid of angles fixed by the circle alone.

    Two edges on the same circle (a hole and the axle filling it) then share their
    vertices, so their polygons meet exactly instead of along two different chords,
    whatever the edges' start points. A full circle gets the grid points only (its
    start vertex depends on how it was made, e.g. rotated); an arc keeps its exact
    end points so it joins its neighbours.
    """
    circ = curve.Circle()
    c, r = circ.Location(), circ.Radius()
    cx, cy = c.X(), c.Y()
    sense = 1 if circ.Axis().Direction().Z() > 0 else -1
    n = circle_segments(r, tolerance)
    step = 2 * math.pi / n

    def at(k: int) -> Point2:
        a = (k % n) * step  # the same k on every circle of this centre and radius
        return (cx + r * math.cos(a), cy + r * math.sin(a))

    p0, p1 = curve.Value(first), curve.Value(last)
    a0 = math.atan2(p0.Y() - cy, p0.X() - cx)
    if last - first >= 2 * math.pi - 1e-9:
        k0 = math.ceil(a0 / step - 1e-9) if sense > 0 else math.floor(a0 / step + 1e-9)
        ks = [k0 + sense * i for i in range(n)]
        return [at(k) for k in ks] + [at(ks[0])]
    a1 = a0 + sense * (last - first)
    lo, hi = sorted((a0, a1))
    ks = [k for k in range(math.floor(lo / step), math.ceil(hi / step) + 1) if lo + 1e-9 < k * step < hi - 1e-9]
    if sense < 0:
        ks.reverse()
    return [(p0.X(), p0.Y())] + [at(k) for k in ks] + [(p1.X(), p1.Y())]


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


def polygon_face(poly: Polygon, z: float = 0.0):
    """A shapely polygon as a build123d Face with its holes, at height ``z`` (the way back
    from :func:`face_polygon`: the importers build parts with it, the live view sheets)."""
    import build123d as bd
    from shapely.geometry.polygon import orient

    poly = orient(poly, 1.0)
    outer = bd.Wire.make_polygon([(x, y, z) for x, y in poly.exterior.coords[:-1]], close=True)
    inner = [bd.Wire.make_polygon([(x, y, z) for x, y in r.coords[:-1]], close=True) for r in poly.interiors]
    return bd.Face(outer, inner)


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


TOUCH = 1e-3
"""Overlap length (mm) or area (mm^2) below which parts do not touch."""


TREE_SEGMENTS = 256
"""Segments from which ``distances`` is faster through a tree (measured: 1.1x at 256, 3.4x at
1,024; 4x slower at 16)."""


def distances(points: np.ndarray, line: LineString) -> np.ndarray:
    """Each point's distance to ``line``; for a long line through a tree of its segments:
    GEOS alone measures every point against every segment (a sawtooth's release, sampled
    every 0.05 mm, took 20 ms that way)."""
    if len(line.coords) <= TREE_SEGMENTS:
        return shapely.distance(points, line)
    (i, _), d = STRtree(_segments(line)).query_nearest(points, return_distance=True, all_matches=False)
    out = np.empty(len(points))
    out[i] = d
    return out


def nearest_within(line: LineString, points: np.ndarray, reach: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(indices, distances, nearest points of ``line``) of the ``points`` (an array of Points)
    within ``reach`` of ``line``, in their order, through a tree of the line's segments (as
    ``distances``: a heal's 2,500 stations beside a 1,500-vertex release took GEOS 10 ms);
    each distance the least to any segment, as GEOS's to the line."""
    segments = _segments(line)
    (i, j), d = STRtree(segments).query_nearest(points, max_distance=2 * reach, return_distance=True,
                                                all_matches=False)
    keep = d <= reach
    order = np.argsort(i[keep], kind="stable")
    i, j, d = i[keep][order], j[keep][order], d[keep][order]
    return i, d, shapely.get_point(shapely.shortest_line(segments[j], points[i]), 0)


def _segments(line: LineString) -> np.ndarray:
    """The straight segments of ``line``, each a LineString."""
    c = shapely.get_coordinates(line)
    return shapely.linestrings(np.stack([c[:-1], c[1:]], axis=1))


def distances_past(coords: np.ndarray, line: LineString, within: float) -> np.ndarray:
    """Each point's (an (n, 2) array's) distance to ``line``, 0 for those inside its buffer
    by ``within``: a prepared polygon answers those in O(log n) each, and the buffer's
    chords lie inside the true one, so they are nearer still. For the few farther, where
    a path's offset cannot follow its corners."""
    out = np.zeros(len(coords))
    todo = np.ones(len(coords), dtype=bool)
    if within > 0:
        zone = line.buffer(within)
        shapely.prepare(zone)
        todo = ~shapely.contains_xy(zone, coords[:, 0], coords[:, 1])
    if todo.any():
        out[todo] = distances(shapely.points(coords[todo]), line)
    return out


def interpolated(line: LineString, at) -> np.ndarray:
    """The points ``at`` (distances from the start, >= 0) along ``line`` as an (n, 2) array,
    to the last bit what GEOS's ``line_interpolate_point`` gives: the first segment that
    reaches past the distance, its start moved by the fraction of it. GEOS walks the line
    from its start for every point; this measures it once."""
    c = shapely.get_coordinates(line)
    at = np.asarray(at, dtype=float)
    out = np.empty((len(at), 2))
    if len(c) < 2:
        out[:] = c[0] if len(c) else np.nan
        return out
    d = c[1:] - c[:-1]
    seg = np.sqrt(d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1])
    before = np.concatenate([[0.0], np.cumsum(seg)])  # summed in order, as GEOS sums
    k = np.searchsorted(before[1:], at, side="right")
    end = k >= len(seg)
    out[end] = c[-1]
    k, s = k[~end], at[~end]
    frac = (s - before[k]) / seg[k]
    p = d[k] * frac[:, None] + c[k]
    past, start = frac >= 1.0, (frac <= 0.0) | (s <= 0.0)  # GEOS takes the vertex itself
    p[past], p[start] = c[k + 1][past], c[k][start]
    out[~end] = p
    return out


def tangent_stations(line: LineString, at, step: float = 1e-3) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(before, after, mid): ``interpolated`` at ``step`` before each of ``at`` and after it
    (within the line's ends), and at it; ``after - before`` is the line's direction there."""
    at = np.asarray(at, dtype=float)
    ends = [np.maximum(at - step, 0.0), np.minimum(at + step, line.length), at]
    before, after, mid = np.split(interpolated(line, np.concatenate(ends)), 3)
    return before, after, mid
