"""Path geometry for ops: merging segments into paths, kerf offsets, release offsets,
interior weld paths, spirals, intervals along a path."""

from __future__ import annotations

import math
from typing import Iterable

import numpy as np
import shapely
import shapely.ops
import shapely.prepared
from shapely.geometry import LineString, Point, Polygon
from shapely.ops import polylabel, substring

from ..model.geometry import distances_past, interpolated, polygons, tangent_stations
from ..process.constants import Process
from ..process.ops import Op


def merge_paths(lines: list[LineString], nodes: set) -> list[LineString]:
    """Join segments head to tail into paths, but never through a junction of the arrangement.

    A path ends at every junction, so its kerf offset can reconnect there (``offset_path``).
    """
    if not lines:
        return []
    merged = shapely.line_merge(shapely.multilinestrings(lines), directed=True)  # shapely.ops.linemerge, 9x faster
    out = []
    for line in getattr(merged, "geoms", [merged]):
        coords = shapely.get_coordinates(line)  # arrays: LineString copies a list point by point
        cuts = _junctions_inside(coords, nodes)
        if is_ring(line) and cuts:
            coords = np.vstack([coords[cuts[0] :], coords[1 : cuts[0] + 1]])  # start the ring at a junction
            cuts = _junctions_inside(coords, nodes)
        start = 0
        for i in cuts + [len(coords) - 1]:
            out.append(LineString(coords[start : i + 1]))
            start = i
    return out


def _junctions_inside(coords: np.ndarray, nodes: set) -> list[int]:
    """Indices of the inner vertices of a path (an (n, 2) array) that are junctions."""
    return [i for i, c in enumerate(coords[1:-1].tolist(), 1) if node_key(c) in nodes]


def node_key(c) -> tuple[float, float]:
    return (round(c[0], 6), round(c[1], 6))


def is_ring(line: LineString) -> bool:
    c = line.coords
    return len(c) > 3 and abs(c[0][0] - c[-1][0]) < 1e-9 and abs(c[0][1] - c[-1][1]) < 1e-9


def offset_path(path: LineString, d: float, nodes: set) -> LineString:
    """``path`` moved ``d`` to its left (negative: right).

    A closed path that passes no junction is offset as a ring. Any other path meets other
    paths at its ends, offset differently or not at all; joining its ends back to their
    original points keeps the cut linework closed, so no piece leaks through.
    """
    start, end = path.coords[0], path.coords[-1]
    if is_ring(path) and (round(start[0], 6), round(start[1], 6)) not in nodes:
        poly = Polygon(path.coords)
        ccw = poly.exterior.is_ccw
        grown = polygons(poly.buffer(-d if ccw else d, join_style="round", quad_segs=4))
        if not grown or grown[0].area < 0.5 * poly.area:
            return path  # a hole narrower than the kerf: cut on the line, the kerf clears it
        ring = shapely.get_coordinates(grown[0].exterior)
        line = LineString(ring if shapely.is_ccw(grown[0].exterior) == ccw else ring[::-1])  # the direction of travel kept, so sides keep their meaning
        return rotate_to(line, path.coords[0])
    moved = path.offset_curve(d, join_style="round", quad_segs=4)
    parts = list(getattr(moved, "geoms", [moved]))
    parts = [p for p in parts if not p.is_empty]
    if not parts:
        return path
    moved = max(parts, key=lambda p: p.length)
    coords = shapely.get_coordinates(moved)
    # keep the original direction (GEOS keeps it for offset_curve in shapely 2)
    if math.dist(coords[0], start) > math.dist(coords[-1], start):
        coords = coords[::-1]
    # every open path ends where another path goes on (a junction, or a change of
    # setting): both run back to the shared end point, so the kerf-offset linework stays closed
    return LineString(np.vstack([start, coords, end]))


def join_offsets(paths: list[LineString], laid: list[LineString], shifts: list[float], nodes: set) -> list[LineString]:
    """``laid`` (the kerf offsets of ``paths``) with no leg back to the design line where
    one path hands on to the next at a change of setting (two path ends meet there, not a
    junction), both moved the same way: they meet where their offsets cross (a mitre at a
    corner, the shared point on a straight run).

    A leg back to the design point would leave the design's corner between two zero-width
    severs, a speck that the kerf really clears, in the surplus: a later stage's weld
    rounding the corner then reads as fusing it.
    """
    ends: dict[tuple, list[tuple[int, int]]] = {}
    for i, path in enumerate(paths):
        if is_ring(path):
            continue
        for which in (0, -1):
            ends.setdefault(node_key(path.coords[which]), []).append((i, which))
    out = [list(line.coords) for line in laid]
    for key, found in sorted(ends.items()):
        if key in nodes or len(found) != 2:
            continue
        (i, wi), (j, wj) = sorted(found, key=lambda e: e[1])  # i ends there, j starts
        if wi != -1 or wj != 0 or not shifts[i] or abs(shifts[i] - shifts[j]) > 1e-9:
            continue
        a, b = out[i], out[j]
        if len(a) < 3 or len(b) < 3 or node_key(a[-1]) != key or node_key(b[0]) != key:
            continue
        meet = _crossing(a[-3], a[-2], b[1], b[2])
        if meet is None or math.dist(meet, key) > 4 * abs(shifts[i]):
            continue
        out[i], out[j] = a[:-2] + [meet], [meet] + b[2:]  # the offset ends move to the crossing
    return [LineString(np.asarray(c)) for c in out]


def _crossing(p0, p1, q0, q1):
    """Where the line through ``p0 p1`` meets the line through ``q0 q1`` (their middle if parallel)."""
    (x1, y1), (x2, y2), (x3, y3), (x4, y4) = p0, p1, q0, q1
    den = (x1 - x2) * (y3 - y4) - (y1 - y2) * (x3 - x4)
    if abs(den) < 1e-12 * max(1.0, math.dist(p0, p1) * math.dist(q0, q1)):
        return ((x2 + x3) / 2, (y2 + y3) / 2) if math.dist(p1, q0) < 1e-3 else None
    t = ((x1 - x3) * (y3 - y4) - (y1 - y3) * (x3 - x4)) / den
    return (x1 + t * (x2 - x1), y1 + t * (y2 - y1))


def release_path(op: Op, d: float, kerf: float) -> LineString | None:
    """A release path: the parent's laid path moved ``d`` to its left, round at the corners
    it goes outside of, with a spur into every corner of the parent it cannot follow (see
    ``sliver_spurs``), so that no point of the sliver is more than a kerf from both."""
    line = release_line(op)
    if op.closed:
        return sliver_spurs(offset_path(line, d, set()), line, kerf)
    moved = line.offset_curve(d, join_style="round", quad_segs=4)
    parts = [p for p in getattr(moved, "geoms", [moved]) if not p.is_empty]
    if not parts:
        return None
    out = max(parts, key=lambda p: p.length)
    coords = shapely.get_coordinates(out)
    if math.dist(coords[0], op.points[0]) > math.dist(coords[-1], op.points[0]):
        out = LineString(coords[::-1])
    return sliver_spurs(out, line, kerf)


SLIVER_STEP = 0.05
"""Spacing (mm) of the points at which a release's sliver is measured."""

SLIVER_TOL = 1e-3
"""mm a release may lie farther than a kerf from its parent without a dent. The vertices of a
rounded outline's laid path lie a little farther than the offset distance from the inward
offset's edges (up to 6e-5 mm on the campus example's site plate): at 1e-6 every such vertex
asked for one, about 4,000 candidates for one release, for a sliver 60 nm wider than the
kerfs that meet over it (the simulator lets a sliver reach 1.5 kerfs,
``simulate.machine.SLIVER_MAX``)."""


def sliver_spurs(release: LineString, parent: LineString, kerf: float) -> LineString:
    """``release`` dented toward each place of ``parent`` more than a kerf from it (its
    nearest point moved to ``0.9`` kerf from the parent): the two kerfs then meet there and
    the sliver between them evaporates everywhere (a sawtooth's sharp roots, a pawl's tip).
    A dent, not a spur out and back: path order would take a doubled stretch for a doubled cut."""
    rel = np.asarray(release.coords)
    par = np.asarray(shapely.segmentize(parent, SLIVER_STEP).coords)
    gap = distances_past(par, release, kerf + SLIVER_TOL)
    far = (gap > kerf + SLIVER_TOL) & (gap < 4 * kerf)  # farther: another part of the parent
    ring = is_ring(release)
    at = np.zeros(len(par))
    at[far] = shapely.line_locate_point(release, shapely.points(par[far]))  # few: near the parent's corners
    if not ring:
        far &= (at > 1e-6) & (at < release.length - 1e-6)
    vertex_far = distances_past(rel, parent, kerf + SLIVER_TOL) > kerf + SLIVER_TOL
    spurs: list[tuple[float, tuple, tuple]] = []  # (where along the release, from, tip)
    ks = np.flatnonzero(far)
    if len(ks):  # all at once: a ring's far points can run to hundreds
        q, s = par[ks], at[ks]
        v = interpolated(release, s)
        tips = q + (v - q) * (0.9 * kerf / np.linalg.norm(v - q, axis=1))[:, None]
        # as Python floats: a ring's hundreds are sorted and run through below
        spurs += [(d, tuple(a), tuple(b)) for d, a, b in zip(s.tolist(), v.tolist(), tips.tolist())]
    for k in np.flatnonzero(vertex_far):
        v = rel[k]
        q = np.asarray(shapely.ops.nearest_points(parent, Point(v))[0].coords[0])
        s = float(release.project(Point(v)))
        spurs.append((s, tuple(v), tuple(q + (v - q) * (0.9 * kerf / np.linalg.norm(v - q)))))
    if not spurs:
        return release
    # one spur per place: the farthest parent point of each run of nearby ones
    spurs.sort()
    runs: list[list[tuple[float, tuple, tuple]]] = []
    for spur in spurs:
        if runs and spur[0] - runs[-1][-1][0] < kerf:
            runs[-1].append(spur)
        else:
            runs.append([spur])
    kept = [max(run, key=lambda sp: (math.dist(sp[1], sp[2]), -sp[0])) for run in runs]
    coords = [tuple(c) for c in rel]
    dist = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(rel, axis=0).T))])
    for s, v, tip in sorted(kept, reverse=True):  # from the end, so earlier indices hold
        k = int(np.searchsorted(dist, s - 1e-9))
        if k < len(coords) and math.dist(coords[k], v) < 1e-9:  # a vertex: it moves in
            coords[k] = tip
            if ring and k in (0, len(coords) - 1):
                coords[0] = coords[-1] = tip
        else:
            coords.insert(k, tip)
    deduped = [coords[0]] + [c for a, c in zip(coords, coords[1:]) if math.dist(a, c) > 1e-9]
    return LineString(np.asarray(deduped))


def rotate_to(ring_line: LineString, start) -> LineString:
    """A closed line started at its vertex nearest ``start`` (the first of equals)."""
    ring = shapely.get_coordinates(ring_line)[:-1]
    i = int(np.argmin((ring[:, 0] - start[0]) ** 2 + (ring[:, 1] - start[1]) ** 2))
    return LineString(np.vstack([ring[i:], ring[:i], ring[i : i + 1]]))


def enclosed_area(path: LineString) -> float:
    if is_ring(path):
        return Polygon(path.coords).area
    return path.convex_hull.area


def parent_note(kind: str, k: int) -> str:
    return f"{kind} from sheet {k} up" if kind == "cut" else f"weld sheet {k} to sheet {k - 1}"


def weld_path(overlap: Polygon, process: Process) -> LineString | None:
    """An open inset contour inside an overlap: welds it without cutting a piece out."""
    for margin in (1.0, 0.5, 0.25, process.kerf):
        inner = overlap.buffer(-margin)
        polys = polygons(inner)
        if polys:
            ring = list(polys[0].exterior.coords)[:-1]
            line = LineString(ring + [ring[0]])
            gap = min(max(2 * process.kerf, 0.05 * line.length), 2.0)
            return substring(line, 0.0, line.length - gap)
    return None


def interval(path: LineString, line: LineString) -> tuple[float, float]:
    """Where ``line`` (a piece of the design linework) lies along the laid ``path``, as distances.

    On a closed path the interval may run past the end (b > length): it wraps.
    """
    L = path.length
    a = path.project(Point(line.coords[0]))
    b = path.project(Point(line.coords[-1]))
    if not is_ring(path):
        return (min(a, b), max(a, b))
    if is_ring(line) or abs(line.length - L) < 1e-3 * max(L, 1.0) and abs(a - b) < 1e-6:
        return (0.0, L)
    m = path.project(line.interpolate(0.5, normalized=True))
    lo, hi = min(a, b), max(a, b)
    return (lo, hi) if lo <= m <= hi else (hi, lo + L)


MIN_PITCH = 1.0
"""Closest spacing (mm) of a spiral weld's turns: their melt zones stay apart."""


def spiral_path(region: Polygon, length: float, process: Process) -> LineString | None:
    """An open Archimedean spiral inside ``region``, at least ``length`` mm long if it fits.

    Open, so it welds without cutting a piece out; from the region's innermost point out
    to a margin from its edge. ``length`` 0 asks for the densest spiral (the paper's axle).
    """
    centre = polylabel(region, tolerance=0.05)
    margin = max(0.5, 2 * process.kerf)
    radius = region.boundary.distance(centre) - margin
    pitch = max(MIN_PITCH, 5 * process.kerf)
    if length > 0:
        pitch = max(pitch, min(radius, math.pi * radius**2 / length))
    if radius < pitch:
        return None
    theta0, theta1 = math.pi, 2 * math.pi * radius / pitch
    steps = max(16, int((theta1 - theta0) / 0.1))
    pts = []
    for i in range(steps + 1):
        t = theta0 + (theta1 - theta0) * i / steps
        r = pitch * t / (2 * math.pi)
        pts.append((centre.x + r * math.cos(t), centre.y + r * math.sin(t)))
    return LineString(pts)


def merge_intervals(intervals: Iterable[tuple[float, float]]) -> list[tuple[float, float]]:
    out: list[list[float]] = []
    for a, b in sorted(intervals):
        if out and a <= out[-1][1] + 1e-6:
            out[-1][1] = max(out[-1][1], b)
        else:
            out.append([a, b])
    return [(a, b) for a, b in out]


def sub_path(path: LineString, a: float, b: float) -> LineString | None:
    L = path.length
    if b <= L + 1e-9:
        return substring(path, a, min(b, L))
    first = list(substring(path, a, L).coords)
    second = list(substring(path, 0.0, b - L).coords)
    return LineString(first + second[1:])


def release_line(op: Op) -> LineString:
    """An op's path as a line (a closed path ends where it starts)."""
    pts = np.asarray(op.points, dtype=float).reshape(-1, 2)
    return LineString(np.vstack([pts, pts[:1]]) if op.closed else pts)


def side_points(line: LineString, d: float, stations: int = 5) -> tuple[list[Point], list[Point]]:
    """Points ``d`` to the left and to the right of ``line``, at ``stations`` places along it
    (away from its ends, where another path may turn off)."""
    left, right = [], []
    a, b, m = tangent_stations(line, [line.length * (k + 0.5) / stations for k in range(stations)])
    for (ax, ay), (bx, by), (mx, my) in zip(a.tolist(), b.tolist(), m.tolist()):
        tx, ty = bx - ax, by - ay
        norm = math.hypot(tx, ty) or 1.0
        nx, ny = -ty / norm, tx / norm
        left.append((mx + d * nx, my + d * ny))
        right.append((mx - d * nx, my - d * ny))
    return shapely.points(left).tolist(), shapely.points(right).tolist()
