"""The arrangement of a stage: every boundary between labels, noded into segments, with the
labels on each side in every sheet."""

from __future__ import annotations

import collections
import dataclasses
import functools
from dataclasses import dataclass

import numpy as np
import shapely
import shapely.prepared
from shapely import STRtree
from shapely.geometry import LineString, Point, Polygon
from shapely.ops import unary_union

from ..model.geometry import GRID, polygons
from ..model.sheetmap import OUTSIDE, design_memo
from .paths import is_ring, node_key


class _Void:
    """Label of material removed between stages."""

    def __repr__(self) -> str:
        return "VOID"


VOID = _Void()


SAMPLE = 1e-3
"""Distance (mm) either side of a segment at which its labels are read."""


NEAR = 0.1
"""Reach (mm) of a fusion's melt strip beside its path, as the planner counts it."""

MIN_WELD_AREA = 0.5
"""Overlaps smaller than this (mm^2) are not welded."""


@dataclass
class Segment:
    """A piece of the stage's arrangement with uniform labels along it."""

    line: LineString
    left: tuple  # label per sheet (index = sheet), left of the line's direction
    right: tuple
    weld_at: int | None = None  # upper sheet of an interior weld laid along it
    spiral: bool = False  # that interior weld is a spiral (an axle's): never healed
    strength: bool = False  # that spiral adds to the outline welds for a strength asked
    near_left: tuple = ()  # per sheet: every label within a fusion's reach on the left
    near_right: tuple = ()
    shifted_left: tuple = ()  # near_left reaching half a kerf across the line, under its k (see fusion_sets)
    # decisions
    kind: str = "cut"
    k: int = 0

    @property
    def required(self) -> list[int]:
        return [i for i, (a, b) in enumerate(zip(self.left, self.right)) if a != b and a is not VOID and b is not VOID]

    def side(self, name: str) -> tuple:
        return self.left if name == "left" else self.right

    def near(self, name: str) -> tuple:
        return self.near_left if name == "left" else self.near_right


def side_strips(lines: list[LineString], width: float, shifts=None, junctions: set = frozenset(), reach: float = 0.0,
                right: bool = True):
    """The bands a fusion on each side of each line can touch (``right`` False: the left
    ones alone, the right None).

    Left: from ``shift`` right of the line to ``width`` left of it; right: from the line to
    ``width + shift`` right of it. ``shift`` is how far the laid path moves right of the
    design line (kerf compensation): its left melt strip then lies on the design's right.
    An end at a junction also reaches ``reach`` all round, on both sides: there the laid
    path turns back to the junction and its melt touches every cell meeting there. Closed
    lines are banded as polygons (GEOS's single-sided buffer does not tell their sides apart).
    """
    n = len(lines)
    shifts = np.zeros(n) if shifts is None else np.asarray(shifts, dtype=float)
    lefts, rights = np.empty(n, dtype=object), np.empty(n, dtype=object)
    ring = np.array([is_ring(line) for line in lines], dtype=bool)
    for i in np.flatnonzero(ring):
        line, shift = lines[i], shifts[i]
        poly = Polygon(line.coords)
        inside = lambda d: poly.difference(poly.buffer(-d)) if d > 0 else Polygon()  # noqa: E731
        outside = lambda d: poly.buffer(d).difference(poly) if d > 0 else Polygon()  # noqa: E731
        if shapely.is_ccw(line):  # left is inside
            lefts[i] = shapely.union(inside(width), outside(shift))
            rights[i] = outside(width + shift) if right else None
        else:
            lefts[i] = shapely.union(outside(width), inside(shift))
            rights[i] = inside(width + shift) if right else None
    # open lines, all at once (the same GEOS calls one by one cost mostly Python)
    idx = np.flatnonzero(~ring)
    if len(idx):
        opened, shift = np.array([lines[i] for i in idx], dtype=object), shifts[idx]

        def side(d: np.ndarray) -> np.ndarray:
            out = np.array([Polygon()] * len(opened), dtype=object)
            some = d != 0
            # quad_segs as LineString.buffer has it (shapely.buffer defaults to 8)
            out[some] = shapely.buffer(opened[some], d[some], quad_segs=16, single_sided=True, cap_style="flat")
            return out

        lb = shapely.union(side(np.full(len(idx), width)), side(-shift))
        rb = side(-(width + shift)) if right else np.full(len(idx), None, dtype=object)
        caps = np.array([None] * len(idx), dtype=object)
        firsts = shapely.get_coordinates(shapely.get_point(opened, 0)).tolist()
        lasts = shapely.get_coordinates(shapely.get_point(opened, -1)).tolist()
        for k, (a, b) in enumerate(zip(firsts, lasts)):
            ends = [Point(c).buffer(reach) for c in (a, b) if node_key(c) in junctions]
            if ends:
                caps[k] = shapely.union_all(ends)
        has = np.array([c is not None for c in caps], dtype=bool)
        lb[has] = shapely.union(lb[has], caps[has])
        if right:
            rb[has] = shapely.union(rb[has], caps[has])
        lefts[idx], rights[idx] = lb, rb
    return lefts, rights


def samples_of(lines: list[LineString]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per line, the middle of its longest edge and points just left and right of it, as
    three arrays of Points (made at once: one Point at a time cost a campus's arrangement
    more than choosing the edges).

    The longest edge keeps the samples away from vertices, where left and right of a
    corner would read the wrong cells.
    """
    xy, owner = shapely.get_coordinates(np.asarray(lines, dtype=object), return_index=True)
    step = np.diff(xy, axis=0)
    length = np.where(owner[1:] == owner[:-1], np.hypot(step[:, 0], step[:, 1]), -1.0)  # -1: between two lines
    longest = np.maximum.reduceat(length, np.searchsorted(owner[:-1], np.arange(len(lines))))
    at = np.flatnonzero(length == longest[owner[:-1]])
    at = at[np.unique(owner[at], return_index=True)[1]]  # each line's first longest edge
    a, b, seg = xy[at], xy[at + 1], length[at]
    mid = (a + b) / 2
    normal = np.column_stack([a[:, 1] - b[:, 1], b[:, 0] - a[:, 0]]) / np.where(seg > 0, seg, 1.0)[:, None]
    off = normal * np.minimum(SAMPLE, seg / 4)[:, None]
    c = np.hstack([mid, mid + off, mid - off])
    return shapely.points(c[:, 0:2]), shapely.points(c[:, 2:4]), shapely.points(c[:, 4:6])


def oriented(segments: list[Segment]) -> list[Segment]:
    """The segments oriented so that, in each one's lowest required sheet, the body is on the left.

    Between two bodies the alphabetically first is on the left; this makes the side of
    kerf compensation and the grouping key independent of how shapely noded the line.
    The flipped lines are reversed at once; ``shapely.reverse`` keeps a line's precision
    model, so the lines must float (``Arrangement._noded``'s do).
    """
    flip = [i for i, s in enumerate(segments) if _backwards(s)]
    out = list(segments)
    if flip:
        lines = shapely.reverse(np.array([segments[i].line for i in flip], dtype=object))
        for i, line in zip(flip, lines):
            s = segments[i]
            out[i] = Segment(line, s.right, s.left, s.weld_at, s.spiral, s.strength)
    return out


def _backwards(s: Segment) -> bool:
    req = s.required
    k = min(req) if req else (s.weld_at or 0)
    a, b = s.left[k], s.right[k]
    return (a is None and b is not None) or (a is not None and b is not None and a is not VOID and b is not VOID and str(b) < str(a))


class Arrangement:
    """The labels of a stage: sheets ``first_new .. top`` are new, lower sheets were cut before."""

    def __init__(self, maps, process, stage, first_new):
        self.maps = maps
        self.process = process
        self.top = stage.top
        self.first_new = first_new
        self.sheets = list(range(0, self.top + 1))
        self._slivers: dict[int, tuple] = {}
        self._near_memo: dict[tuple, tuple] = {}

    # -- labels -------------------------------------------------------------------
    @functools.cached_property
    def _void(self) -> list:
        """Per old sheet: the surplus a user takes out between stages (no body above it).
        Made when a label is first read (a stage whose segments were noded before reads none)."""
        out = []
        for j in range(self.first_new):
            above = unary_union([maps_geom for i in range(j + 1, self.first_new) for maps_geom in self._bodies(i)])
            surplus = self.maps[j].geometry(None)
            out.append(surplus.difference(above) if not above.is_empty else surplus)
        shapely.prepare(out)  # asked for many points: prepared, each costs O(log n)
        return out

    def _bodies(self, i: int):
        return [r.polygon for r in self.maps[i].regions if r.label is not None]

    def label(self, sheet: int, p: Point):
        lab = self.maps[sheet].label_at(p.x, p.y)
        if lab is OUTSIDE:
            return VOID
        if lab is None and sheet < self.first_new and self._void[sheet].covers(p):
            return VOID
        return lab

    def labels(self, sheet: int, points: list[Point]) -> list:
        """``label`` of each point in ``sheet``."""
        m = self.maps[sheet]
        found = m.region_index.regions_at(np.array(points, dtype=object))
        out = [VOID if i < 0 else m.regions[i].label for i in found]
        if sheet < self.first_new:
            surplus = [k for k, lab in enumerate(out) if lab is None]
            if surplus:
                taken = shapely.covers(self._void[sheet], np.asarray(points, dtype=object)[surplus])
                for k in np.asarray(surplus)[taken].tolist():
                    out[k] = VOID
        return out

    # -- the arrangement ----------------------------------------------------------
    def segments(self, weld_lines: list[tuple], reach: bool = True) -> list[Segment]:
        """The stage's boundaries and ``weld_lines`` ((line, upper sheet), or (line, upper sheet,
        "spiral" | "strength") for spirals) noded into segments, each with its labels (and,
        with ``reach``, the labels within a fusion's reach: ``near_left`` and the like)."""
        if weld_lines:
            segments = self._noded(weld_lines)
        else:
            # the stage's own boundaries are noded once per design: the planner and the
            # design's bound (``stackcad.job.bound``) ask for the same stages' (copies: the
            # planner decides on them)
            kept = design_memo(self.maps, "segments")
            if (self.first_new, self.top) not in kept:
                kept[self.first_new, self.top] = self._noded([])
            segments = [dataclasses.replace(s) for s in kept[self.first_new, self.top]]
        if reach:
            self._reach(segments)
        return segments

    def _noded(self, weld_lines: list[tuple]) -> list[Segment]:
        """``segments`` before the fusions' reach is read."""
        lines = []
        # the top old sheet's boundaries too: a weld of the first new sheet fuses it, and a
        # new outline lying partly over its parts and partly over what was taken out (a
        # lid over walls and a cavity) is welded where it lies over a part and cut elsewhere
        for i in range(max(self.first_new - 1, 0), self.top + 1):
            for b in self.maps[i].boundaries():
                lines.extend(b.geometry.geoms)
        lines += [w[0] for w in weld_lines]
        if not lines:
            return []
        noded = shapely.set_precision(unary_union([shapely.set_precision(ln, GRID) for ln in lines]), GRID)
        # the pieces' coordinates stay on the grid, their precision model floats: GEOS keeps a
        # fixed-precision geometry's buffers and overlays on its grid, at a cost (tiles6's strip
        # overlays took 4x as long where the segments kept it)
        pieces = shapely.set_precision(shapely.get_parts(noded), 0)
        pieces = pieces[shapely.length(pieces) > 1e-9].tolist()
        segments = []
        mids, lps, rps = samples_of(pieces)
        lefts = zip(*(self.labels(i, lps) for i in self.sheets))
        rights = zip(*(self.labels(i, rps) for i in self.sheets))
        welds: dict[int, tuple] = {}  # piece -> the weld line it lies on (the last the tree lists)
        if weld_lines:
            on = STRtree([w[0] for w in weld_lines]).query(mids, predicate="dwithin", distance=1e-4)
            for k, j in zip(*on.tolist()):
                welds[k] = weld_lines[j]
        new = self.first_new
        for k, (piece, left, right) in enumerate(zip(pieces, lefts, rights)):
            weld = welds.get(k)
            apart = any(a != b and a is not VOID and b is not VOID for a, b in zip(left[new:], right[new:]))
            if weld is None and not apart:
                continue  # a boundary of an old sheet only, or between surplus and void
            kind = None if weld is None else (weld[2:] or [None])[0]
            segments.append(Segment(piece, left, right, None if weld is None else weld[1], kind is not None,
                                    kind == "strength"))
        return oriented(segments)

    def _reach(self, segments: list[Segment]) -> None:
        """Every label a fusion on each side of each segment can reach, per sheet, from the
        sheet under the lowest it can sever (``_read_from``: the planner reads none below;
        None there).

        One sample in the middle would miss a region that only comes near the segment
        (a circle tangent to it, a corner at its end), and a weld fuses whatever its melt
        strip touches.
        """
        if not segments:
            return
        junctions = junctions_of(segments)
        half = self.process.kerf / 2
        plain: dict[int, list[int]] = {}  # segments by the sheet their reach is read from
        moved: dict[tuple[int, int], list[int]] = {}
        for i, s in enumerate(segments):
            low, k = self._read_from(s)
            plain.setdefault(low, []).append(i)
            if k > low:
                moved.setdefault((low, k), []).append(i)
        for low, at in plain.items():
            sheets = range(low, self.top + 1)
            for i, left, right in zip(at, *self.near([segments[i].line for i in at], None, junctions, sheets=sheets)):
                segments[i].near_left, segments[i].near_right = left, right
        for (low, k), at in moved.items():
            lines = [segments[i].line for i in at]
            shifted, _ = self.near(lines, [half] * len(at), junctions, right=False, sheets=range(low, k))
            for i, left in zip(at, shifted):
                segments[i].shifted_left = left

    def _read_from(self, s: Segment) -> tuple[int, int]:
        """(the lowest sheet the planner reads this segment's reach in, the sheet up to which
        it reads its left side shifted). A segment severs from its lowest new boundary or
        from its weld line's, whichever is lower (``StagePlanner.decide``), and a weld fuses
        the sheet under it too (``fused``); its laid path moves right of it (kerf compensation:
        ``fusion_sets`` reads that in the sheet under it) where, at its lowest new boundary
        ``k``, a body is on its left and surplus on its right: then the second is ``k``, else
        0."""
        req = [i for i in s.required if i >= self.first_new]
        k = min(req) if req else self.top
        low = max(min(k, s.weld_at) if s.weld_at is not None else k, 1) - 1
        moved = bool(req) and s.right[k] is None and s.left[k] is not None and s.left[k] is not VOID
        return low, k if moved else 0

    def near(self, lines: list[LineString], shifts=None, junctions: set = frozenset(), right: bool = True,
             sheets: range | None = None):
        """Per line, left and right: a tuple (one per sheet) of the labels within a fusion's reach;
        ``right`` False: the left alone (the right None); ``sheets``: those alone (None in
        the others; default all). Worked out once per line, shift and junction ends: a stage's
        arrangement is noded again with its interior welds and spirals, and most segments
        stay as they were."""
        shifts = [0.0] * len(lines) if shifts is None else [float(d) for d in shifts]
        arr = np.asarray(lines, dtype=object)
        firsts = shapely.get_coordinates(shapely.get_point(arr, 0)).tolist()
        lasts = shapely.get_coordinates(shapely.get_point(arr, -1)).tolist()
        keys = [
            (wkb, d, node_key(a) in junctions, node_key(b) in junctions)
            for wkb, d, a, b in zip(shapely.to_wkb(arr).tolist(), shifts, firsts, lasts)
        ]
        sheets = range(self.top + 1) if sheets is None else sheets
        memo, asked = self._near_memo, (right, sheets.start, sheets.stop)
        todo = list(dict.fromkeys(k for k in keys if (k, asked) not in memo))
        if todo:
            at = {k: i for i, k in enumerate(keys)}
            found = self._near([lines[at[k]] for k in todo], todo, junctions, (0, 1) if right else (0,), sheets)
            memo.update(((k, asked), v) for k, v in zip(todo, zip(*found)))
        return [memo[k, asked][0] for k in keys], [memo[k, asked][1] for k in keys]

    def _near(self, lines: list[LineString], keys: list[tuple], junctions, sides, sheets) -> tuple[list, list]:
        """``near`` for ``lines`` not worked out yet, ``keys`` theirs (see ``near``), on ``sides``
        (0 left, 1 right; a side not asked for is None) in ``sheets`` (None in the others)."""
        half = self.process.kerf / 2
        # a new sheet's labels near a strip depend on the strip and the sheet alone: kept on
        # the map, so the stages and plans after the first (a draft's one stage, then the
        # stages of a break) read them wherever a segment lies as it lay there
        kept = {sheet: self.maps[sheet].derived.setdefault(("near", half), {}) for sheet in sheets
                if sheet >= self.first_new}
        old = any(sheet < self.first_new for sheet in sheets)
        need = [i for i, k in enumerate(keys) if old or any((k, s) not in kept[sh] for sh in kept for s in sides)]
        strips = [np.full(len(lines), None, dtype=object) for _ in (0, 1)]
        # a strip depends on its key alone too: the stages of a break read old sheets beside
        # the very segments a draft's one stage banded (kept per design, both sides or the left)
        made = design_memo(self.maps, ("near strips", half))
        right = 1 in sides
        missing = [i for i in need if (keys[i], True) not in made and (right or (keys[i], False) not in made)]
        if missing:
            found = side_strips([lines[i] for i in missing], NEAR, [keys[i][1] for i in missing], junctions,
                                reach=NEAR + half, right=right)
            made.update(((keys[i], right), pair) for i, pair in zip(missing, zip(*found)))
        for i in need:
            strips[0][i], strips[1][i] = made.get((keys[i], True)) or made[keys[i], False]
        out = [[None] * len(lines), [None] * len(lines)]
        for s in sides:
            geoms = strips[s]
            found = [[set() if sheet in sheets else None for sheet in self.sheets] for _ in lines]
            for sheet in sheets:
                regions = self.maps[sheet].regions
                if sheet in kept:
                    seen = kept[sheet]
                    todo = [i for i, k in enumerate(keys) if (k, s) not in seen]
                    labels = [set() for _ in todo]
                    # against the regions cut in small pieces: a strip beside one part then
                    # costs the same however many holes the surplus around it has
                    for i, j in _touching(self.maps[sheet].region_index.overlap_areas(geoms[todo])):
                        labels[i].add(regions[j].label)
                    seen.update(((keys[i], s), frozenset(labs)) for i, labs in zip(todo, labels))
                    for i, k in enumerate(keys):
                        found[i][sheet] |= seen[(k, s)]
                    continue
                # sheets cut in an earlier stage carry half a kerf of surplus on each part,
                # which stayed with the part when the surplus around it was taken out: a
                # strip that comes that near a part touches it. That sliver is the part's:
                # the parts grown by it are read for parts only (each sheet's grown once,
                # not every strip widened: that was a campus's largest GEOS cost)
                grown, labels = self.maps[sheet].grown_index(self.process.kerf / 2)
                for i, j in _touching(grown.overlap_areas(geoms)):
                    found[i][sheet].add(labels[j])
                # surplus beyond the parts' slivers
                for i, j in _touching(self.maps[sheet].region_index.overlap_areas(self._beyond_sliver(sheet, geoms))):
                    if regions[j].label is None:
                        found[i][sheet].add(None)
            out[s] = [self._as_present(f, g) for f, g in zip(found, geoms)]
        return out[0], out[1]

    def _sliver_parts(self, sheet: int) -> tuple[np.ndarray, STRtree]:
        """The parts of an old sheet with the half kerf of surplus each kept (see ``near``),
        one polygon each, and their tree."""
        if sheet not in self._slivers:
            parts = shapely.union_all(self._bodies(sheet)) if self._bodies(sheet) else Polygon()
            pieces = shapely.get_parts(parts.buffer(self.process.kerf / 2))
            shapely.prepare(pieces)  # most strips lie inside one: asked in O(log n) each
            self._slivers[sheet] = (pieces, STRtree(pieces))
        return self._slivers[sheet]

    def _beyond_sliver(self, sheet: int, strips: np.ndarray) -> np.ndarray:
        """``strips`` less the slivered parts of an old sheet, each against only the parts it
        meets (against all of them at once, GEOS overlays every strip with the whole sheet:
        0.4 s for a campus of 100 buildings); a strip inside its one part leaves nothing, with
        no overlay (most do: 0.22 -> 0.07 s of campus100's compile)."""
        parts, tree = self._sliver_parts(sheet)
        out = strips.copy()
        si, pi = tree.query(strips, predicate="intersects")
        if len(si):
            order = np.argsort(si, kind="stable")
            si, pi = si[order], pi[order]
            strip, first, count = np.unique(si, return_index=True, return_counts=True)
            one = count == 1  # most strips meet one part: one overlay each, all at once
            alone, part = strip[one], pi[first[one]]
            inside = shapely.contains(parts[part], strips[alone])  # prepared: O(log n) each
            out[alone[inside]] = np.array([Polygon()] * int(inside.sum()), dtype=object)
            out[alone[~inside]] = shapely.difference(strips[alone[~inside]], parts[part[~inside]])
            for k, at, n in zip(strip[~one], first[~one], count[~one]):
                out[k] = shapely.difference(strips[k], shapely.union_all(parts[pi[at : at + n]]))
        return out

    def _as_present(self, sets: list[set], strip) -> tuple:
        """Label sets per sheet, with surplus of old sheets that was taken out read as void
        (None where not worked out stays None)."""
        p = None  # made only where an old sheet asks (most stages have none)
        res = []
        for sheet, labs in enumerate(sets):
            if labs is None:
                res.append(None)
                continue
            if sheet < self.first_new and labs <= {None} and not strip.is_empty:
                p = p or strip.representative_point()
                labs = {self.label(sheet, p)}
            res.append(frozenset(labs) if labs else frozenset({None}))
        return tuple(res)


def overlaps_at(maps, i: int, kerf: float) -> tuple[tuple[str, int, Polygon], ...]:
    """Every connected overlap of one body between sheets ``i`` and ``i + 1`` that a weld
    could hold (``MIN_WELD_AREA``, wider than a kerf): the same in every stage holding both,
    so worked out once per design."""
    kept = design_memo(maps[i : i + 2], "overlaps")
    if kerf not in kept:
        lower, upper = maps[i], maps[i + 1]
        out = []
        for body in sorted({r.label for r in upper.regions if r.label is not None}):
            for poly in polygons(lower.geometry(body).intersection(upper.geometry(body))):
                if poly.area >= MIN_WELD_AREA and not poly.buffer(-kerf / 2).is_empty:
                    out.append((body, i, poly))
        kept[kerf] = tuple(out)
    return kept[kerf]


def _touching(overlaps) -> list[tuple[int, int]]:
    """``(probe, region)`` of ``RegionIndex.overlap_areas``'s answer where they share more
    than a sliver of area (``NEAR * 1e-3``: a strip that only grazes a region is not near it)."""
    probe, region, area = overlaps
    hit = area > NEAR * 1e-3
    return list(zip(probe[hit].tolist(), region[hit].tolist()))


def segments_of(path: LineString, segments: list[Segment], trees: dict, key) -> list[Segment]:
    """The segments a merged path was made of."""
    if key not in trees:
        trees[key] = STRtree([m.line for m in segments])
    zone = shapely.prepared.prep(path.buffer(1e-6))
    return [segments[int(i)] for i in trees[key].query(path) if zone.covers(segments[int(i)].line)]


def junctions_of(segments: list[Segment]) -> set[tuple[float, float]]:
    """Arrangement vertices where three or more segment ends meet, or open ends: junctions."""
    if not segments:
        return set()
    lines = np.array([s.line for s in segments], dtype=object)
    ends = shapely.get_coordinates(shapely.get_point(lines, [[0], [-1]])).tolist()  # all at once
    count = collections.Counter(node_key(c) for c in ends)
    return {k for k, v in count.items() if v != 2}
