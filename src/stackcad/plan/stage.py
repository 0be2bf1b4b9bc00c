"""One stage's plan: which op lays each segment (cut or weld, depth), the welds the design's
overlaps need, releases for unwanted fusions, heals for unwanted severs."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import shapely
from shapely import STRtree
from shapely.geometry import LineString, Polygon
from shapely.ops import substring

from ..errors import PlanError, fmt_point
from ..model.sheetmap import SheetMap, WeldRequest, design_memo
from ..process.constants import Process
from ..process.ops import Op, Stage, rounded
from .arrangement import (
    MIN_WELD_AREA,
    NEAR,
    VOID,
    Arrangement,
    Segment,
    junctions_of,
    overlaps_at,
    samples_of,
    segments_of,
)
from .paths import (
    enclosed_area,
    interval,
    is_ring,
    join_offsets,
    merge_intervals,
    merge_paths,
    offset_path,
    parent_note,
    release_line,
    release_path,
    side_points,
    spiral_path,
    sub_path,
    weld_path,
)


MIN_DASH = 5.0
"""Shortest dash (mm) of an interior weld sized to a strength: shorter ones weld mostly ends."""


@dataclass
class Hint:
    """Why the current stages do not work: a sheet that must be the top of a stage."""

    sheet: int
    reason: str
    soft: bool = False
    """Taken only when the plan fails the simulation too, after what the simulation finds
    (trapped surplus names the break better): a heal the profile does not prove."""


@dataclass
class StagePlan:
    ops: list[Op]
    hints: list[Hint] = field(default_factory=list)


class StagePlanner:
    """Plans one stage: the sheets ``first_new .. top`` are new; lower sheets were cut before."""

    def __init__(self, maps: list[SheetMap], process: Process, stage: Stage, first_new: int, next_id: int, requests=()):
        self.maps = maps
        self.requests = [r for r in requests if first_new <= r.interface + 1 <= stage.top]
        self.process = process
        self.stage = stage
        self.top = stage.top
        self.first_new = first_new
        self.next_id = next_id
        self.arrangement = Arrangement(maps, process, stage, first_new)

    # -- decisions ----------------------------------------------------------------
    def decide(self, segments: list[Segment], convert: set[int]) -> None:
        for idx, s in enumerate(segments):
            req = [i for i in s.required if i >= self.first_new]
            k = min(req) if req else None
            if s.weld_at is not None and (k is None or s.weld_at <= k):
                s.kind, s.k = "weld", s.weld_at
            elif idx in convert and k is not None and k >= 1:
                s.kind, s.k = "weld", k
            else:
                s.kind, s.k = "cut", (k if k is not None else self.top)

    def fused(self, s: Segment) -> range:
        return range(s.k - 1 if s.kind == "weld" else s.k, self.top)

    def fusion_sets(self, s: Segment, side: str, weld: bool | None = None) -> tuple:
        """Per sheet, the labels this side's fusion joins.

        A weld also fuses sheet k-1, which its own sever does not split: there the laid
        path's melt strip, moved half a kerf right by kerf compensation, reaches across the
        design line, into whatever lies on the right in that sheet.
        """
        near = s.near(side)
        weld = s.kind == "weld" if weld is None else weld
        if not weld or side != "left" or s.k < 1 or not s.shifted_left:
            return near
        return near[: s.k - 1] + (s.shifted_left[s.k - 1],) + near[s.k :]

    def lowest_unwanted(self, s: Segment, side: str) -> int | None:
        """The lowest interface where this side's fusion joins two labels that must stay apart."""
        return lowest_unwanted_of(self.fusion_sets(s, side), self.fused(s))

    def surviving(self, s: Segment, side: str) -> list[tuple[str, int]]:
        """(body, interface) fusions that stay after this side's release."""
        u = self.lowest_unwanted(s, side)
        near = self.fusion_sets(s, side)
        return [
            (next(iter(near[i])), i)
            for i in self.fused(s)
            if (u is None or i < u) and fusion_kind(near[i], near[i + 1]) == "wanted"
        ]

    # -- welds --------------------------------------------------------------------
    def overlaps(self) -> list[tuple[str, int, Polygon]]:
        """Every connected overlap of one body between sheet i and i+1, i+1 new in this stage."""
        interfaces = range(max(self.first_new - 1, 0), self.top)
        return [o for i in interfaces for o in overlaps_at(self.maps, i, self.process.kerf)]

    def coverage(self, segments: list[Segment], overlaps) -> set[int]:
        """Indices of overlaps that some surviving fusion welds."""
        if not overlaps:
            return set()
        tree = STRtree([p for _, _, p in overlaps])
        covered = set()
        _, lps, rps = samples_of([s.line for s in segments])
        for side, points in (("left", lps), ("right", rps)):
            hits: dict[int, list[int]] = {}  # segment -> overlaps its sample on this side lies in
            for k, j in zip(*tree.query(points, predicate="intersects").tolist()):
                hits.setdefault(k, []).append(j)
            for k, js in hits.items():
                for body, i in self.surviving(segments[k], side):
                    covered |= {j for j in js if overlaps[j][:2] == (body, i)}
        return covered

    def conversions(self, segments: list[Segment], overlaps, uncovered: set[int]) -> set[int]:
        """Boundary cuts that become welds: those on the edge of an unwelded overlap.

        Where some edge of an overlap welds for free (its other side fuses nothing that would
        need a release), only those edges are converted: a release costs laser time and
        trims what it passes (a rim welded on its inner edge needs no weld on its outer one).
        Where every edge's release would trim a body (an axle in the bore of a loose part),
        the overlap is a *pin*: it gets the paper's spiral inside it instead (``self.pins``),
        and the part around it keeps its designed size.
        """
        self.pins = set()
        if not uncovered:
            return set()
        tree = STRtree([overlaps[j][2] for j in sorted(uncovered)])
        index = sorted(uncovered)
        candidates: dict[int, dict[int, tuple[bool, bool]]] = {}  # overlap -> {segment: (free, trims)}
        cuts = [idx for idx, s in enumerate(segments) if s.kind == "cut" and s.k >= max(1, self.first_new)]
        _, lps, rps = samples_of([segments[idx].line for idx in cuts])
        for idx, lp, rp in zip(cuts, lps, rps):
            s = segments[idx]
            for side, p in (("left", lp), ("right", rp)):
                near, i = self.fusion_sets(s, side, weld=True), s.k - 1
                if fusion_kind(near[i], near[i + 1]) != "wanted":
                    continue
                other = "right" if side == "left" else "left"
                u = lowest_unwanted_of(self.fusion_sets(s, other, weld=True), range(i, self.top))
                trims = u is not None and any(_is_body(s.side(other)[j]) for j in range(u + 1, self.top + 1))
                for j in tree.query(p, predicate="intersects"):
                    body, ii, _ = overlaps[index[int(j)]]
                    if ii == i and near[i] == {body}:
                        candidates.setdefault(index[int(j)], {})[idx] = (u is None, trims)
        out = set()
        for j, found in candidates.items():
            free = {idx for idx, (ok, _) in found.items() if ok}
            clean = {idx for idx, (_, trims) in found.items() if not trims}
            if free or clean:
                out |= free or _one_edge(segments, clean)
            elif self._pin(overlaps[j]):
                self.pins.add(j)
            else:
                out |= _one_edge(segments, set(found))
        return out

    def _pin(self, overlap) -> bool:
        """Whether a spiral alone may weld this overlap: the user did not forbid one
        (``stack.weld(..., spiral=False)``), one fits, and it carries the strength asked
        (else the outline weld stays too, and its release trims the part round it)."""
        body, i, poly = overlap
        asked = self._asked(overlap)
        if any(r.spiral is False for r in asked):
            return False
        # an axle is solid: a spiral through an overlap round a bore would crack the part
        # round it, which only the axle spiral may (docs/process.md)
        if poly.interiors and not any(r.spiral for r in asked):
            return False
        # the spiral cuts every sheet above too: only the pin's own body or surplus may lie there
        for m in self.maps[i + 2 : self.top + 1]:
            others = (r for r in m.regions if r.label not in (body, None))
            if any(r.polygon.intersection(poly).area > MIN_WELD_AREA for r in others):
                return False
        densest = self._spiral_for(poly, 0.0)
        return densest is not None and densest.length >= 1.05 * sum(r.min_length for r in asked)

    def _asked(self, overlap) -> list[WeldRequest]:
        """The welds asked for (``stack.weld(..., strength=, spiral=)``) in this overlap."""
        body, i, poly = overlap
        return [r for r in self.requests
                if r.body == body and r.interface == i and r.region.intersection(poly).area > MIN_WELD_AREA]

    def pin_requests(self, overlaps) -> list[WeldRequest]:
        """The spiral welds of the pins (see conversions), as if asked for with ``spiral=True``."""
        return [
            WeldRequest(body, i, poly, spiral=True, parts=(body, body))
            for j, (body, i, poly) in enumerate(overlaps) if j in self.pins
        ]

    def interior_welds(self, overlaps, uncovered: set[int]) -> list[tuple[LineString, int]]:
        """Welds laid inside the overlaps no outline weld reaches: an inset ring, healed in
        the top sheet, or only as much of it as the strength asked needs (a few dashes)."""
        out = []
        for j in sorted(uncovered):
            body, i, poly = overlaps[j]
            ring = weld_path(poly, self.process)
            if ring is None:
                continue
            need = sum(r.min_length for r in self._asked(overlaps[j]))
            dashes = self._dashes(ring, 1.05 * need) if 0 < 1.05 * need < ring.length else [ring]
            out += [(d, i + 1) for d in dashes]
        return out

    def _dashes(self, ring: LineString, length: float, count: int = 4) -> list[LineString]:
        """``count`` dashes along ``ring``, ``length`` mm in all, evenly spaced (the load is
        shared round the overlap) and turned so that as much of them as can lies under a
        later sheet's body, where the heal's scar is hidden."""
        count = max(1, min(count, int(length // MIN_DASH) or 1))
        each, pitch = length / count, ring.length / count
        cover = self._covered_later()
        best, best_hidden = None, -1.0
        for step in range(24):
            start = pitch * step / 24
            dashes = [substring(ring, start + n * pitch, start + n * pitch + each) for n in range(count)]
            hidden = sum(d.intersection(cover).length for d in dashes) if cover is not None else 0.0
            if hidden > best_hidden + 1e-6:
                best, best_hidden = dashes, hidden
        return best

    def _covered_later(self):
        """Where the sheets laid on after this stage hold a body: a heal's scar there is hidden."""
        later = [r.polygon for m in self.maps[self.top + 1:] for r in m.regions if r.label is not None]
        return shapely.union_all(later) if later else None

    # -- the whole stage ----------------------------------------------------------
    def run(self) -> StagePlan:
        overlaps = self.overlaps()
        segments = self.arrangement.segments([])
        self.decide(segments, set())
        uncovered = set(range(len(overlaps))) - self.coverage(segments, overlaps)
        convert = self.conversions(segments, overlaps, uncovered)
        self.decide(segments, convert)
        self.requests += self.pin_requests(overlaps)
        uncovered = set(range(len(overlaps))) - self.coverage(segments, overlaps) - self.pins
        interior = [wl for wl in self.interior_welds(overlaps, uncovered) if wl[0] is not None]
        spirals = self.spirals(segments)
        for _ in range(3):
            if not interior and not spirals:
                break
            segments = self.arrangement.segments(interior + spirals)
            self.decide(segments, set())
            # a spiral added for a strength asked adds to the outline welds it was sized
            # against: they stay welds (the paper's axle spiral, asked for, replaces them)
            counted = [s for s in segments if not s.strength]
            base_uncovered = set(range(len(overlaps))) - self.coverage(counted, overlaps)
            convert = self.conversions(segments, overlaps, base_uncovered)
            self.decide(segments, convert)
            # size the spirals again against the outline welds that stayed
            resized = self.spirals(segments)
            if [len(line.coords) for line, *_ in resized] == [len(line.coords) for line, *_ in spirals]:
                break
            spirals = resized
        self.segments = segments
        return self.emit(segments)

    def spirals(self, segments: list[Segment]) -> list[tuple[LineString, int, str]]:
        """Spiral welds for the welds asked for: always with ``spiral``, else where too short."""
        out = []
        outline = [s for s in segments if not s.spiral]  # what welds there besides a spiral
        tree = STRtree([s.line for s in outline]) if self.requests else None
        for req in self.requests:
            have = self.weld_length(outline, req, tree)
            if not req.spiral and have >= req.min_length:
                continue
            # 5 % over what is missing: the ends and kerf offsets of the laid paths weld a little less
            line = self._spiral_for(req.region, 1.05 * (req.min_length - have) if not req.spiral else 0.0)
            if not req.spiral and have + (line.length if line is not None else 0.0) < req.min_length - 1e-6:
                raise self._too_weak(req, have)
            if line is not None:
                out.append((line, req.interface + 1, "spiral" if req.spiral else "strength"))
        return out

    def _spiral_for(self, region: Polygon, length: float) -> LineString | None:
        """A spiral in ``region`` at least ``length`` mm long if one fits (0: the densest).

        The spiral starts half a turn out from the centre, so it comes out a little shorter
        than the pitch it is given promises: tighten the pitch until it is long enough."""
        line = None
        for factor in (1.0, 1.25, 1.6, 2.5, 4.0, math.inf):
            line = spiral_path(region, length * factor, self.process)
            if line is None or length == 0 or line.length >= length:
                return line
        return line

    def _too_weak(self, req: WeldRequest, have: float) -> PlanError:
        """The strength asked is more than the overlap can carry, even with its densest spiral."""
        p = self.process
        per_mm = p.weld_strength_kpa * p.joint_width * 1e-3
        densest = spiral_path(req.region, 0.0, p)
        most = (have + (densest.length if densest is not None else 0.0)) * per_mm
        at = req.region.representative_point()
        lower, upper = req.parts
        return PlanError(
            f"weld between '{lower}' (sheet {req.interface}) and '{upper}' (sheet {req.interface + 1}): "
            f"{req.min_length * per_mm:g} N asked, but their overlap near {fmt_point(at.x, at.y)} "
            f"({req.region.area:.0f} mm^2) carries at most {most:.0f} N (its outline welds and the densest "
            f"spiral, {per_mm:.2f} N per mm of weld): make the overlap larger, weld more sheets together, "
            f"or ask for at most {math.floor(most):.0f} N"
        )

    def weld_length(self, segments: list[Segment], req: WeldRequest, tree: STRtree | None = None) -> float:
        """How much surviving weld path the segments lay inside a requested region (a path
        welding on both sides counts once: the strength is per mm of path). ``tree``: of the
        segments' lines, to read only those that reach the region."""
        zone = req.region.buffer(NEAR)
        total = 0.0
        at = range(len(segments)) if tree is None else sorted(tree.query(zone, predicate="intersects").tolist())
        for s in (segments[i] for i in at):
            if any((req.body, req.interface) in self.surviving(s, side) for side in ("left", "right")):
                total += s.line.intersection(zone).length
        return total

    def emit(self, segments: list[Segment]) -> StagePlan:
        """Merge segments into ops: parents (deepest first, inner before outer), releases, heals."""
        groups: dict[tuple, list[Segment]] = {}
        for s in segments:
            key = (
                s.kind, s.k, _offset_sign(s), self.lowest_unwanted(s, "left"), self.lowest_unwanted(s, "right"),
                _interior(s),
            )
            groups.setdefault(key, []).append(s)
        nodes = junctions_of(segments)
        paths = [(key, path) for key, members in groups.items() for path in merge_paths([m.line for m in members], nodes)]
        paths.sort(key=lambda t: (t[0][1], enclosed_area(t[1]), t[1].bounds, str(t[0])))
        half = self.process.kerf / 2
        trees: dict[tuple, STRtree] = {}
        parents, laid_paths, releases, hints, heal_pieces = [], [], [], [], []
        laids = join_offsets(
            [path for _, path in paths],
            [offset_path(path, key[2] * half, nodes) if key[2] else path for key, path in paths],
            [key[2] * half for key, _ in paths], nodes,
        )
        for (key, path), laid in zip(paths, laids):
            kind, k, sign, ul, ur, interior = key
            op = self._op(kind, k, laid, note=parent_note(kind, k) + (f" ({interior} inside the body)" if interior else ""))
            # only the paper's axle spiral cuts its body on purpose (docs/process.md); an interior
            # ring's cut is healed in the top sheet, and below it is a crack: a stage break owed
            if interior == "spiral":
                op.declared_severs = tuple(range(k, self.top + 1))
            parents.append(op)
            laid_paths.append(laid)
            if interior == "spiral":
                # the paper's spiral cuts its axle on purpose; a heal's defocused pass there
                # would come within a kerf of the parts turning on the axle
                continue
            members = segments_of(path, groups[key], trees, key)
            for m in members:
                for j, body in self._severed_bodies(m):
                    if j == self.top:
                        heal_pieces.append((m.line, len(parents) - 1))
                    else:
                        mid = m.line.interpolate(0.5, normalized=True)
                        hints.append(
                            Hint(
                                j,
                                f"sheet {j} would need healing under sheet {self.top} at "
                                f"{fmt_point(mid.x, mid.y)} (body '{body}'): split the job into two "
                                f"stages or make sheet {j + 1} surplus there",
                            )
                        )
        # a release depends on its parent's path alone: the plans a compile weighs (a draft,
        # then a break's) lay most parents alike, so each is worked out once per design
        made = design_memo(self.maps, ("release paths", self.process.kerf))
        for op, (key, _) in zip(parents, paths):
            for side, u in (("left", key[3]), ("right", key[4])):
                if u is None:
                    continue
                d = self.process.release_offset * (1 if side == "left" else -1)
                at = (tuple(op.points), op.closed, d)
                if at not in made:
                    made[at] = release_path(op, d, self.process.kerf)
                rel = made[at]
                if rel is not None:
                    releases.append(
                        self._op("release", u + 1, rel, side=side, parent=op.id, note=f"release of op {op.id}")
                    )
        self.hints = hints
        heals = self._heals(parents, laid_paths, heal_pieces, releases)
        return StagePlan(parents + releases + heals, hints)

    def _severed_bodies(self, m: Segment):
        """(sheet, body) where the op on ``m`` severs one body through and through: a heal is owed."""
        for j in range(m.k, self.top + 1):
            a, b = m.left[j], m.right[j]
            if a == b and a is not None and a is not VOID and j not in m.required:
                yield j, a

    def _heals(self, parents: list[Op], paths: list[LineString], pieces, releases: list[Op]) -> list[Op]:
        by_parent: dict[int, list[LineString]] = {}
        for line, pi in pieces:
            by_parent.setdefault(pi, []).append(line)
        near = STRtree([release_line(r) for r in releases]) if releases else None
        out = []
        for pi in sorted(by_parent):
            path = paths[pi]
            intervals = [interval(path, line) for line in by_parent[pi]]
            for a, b in merge_intervals(intervals):
                piece = sub_path(path, a, b)
                if piece is None or piece.length < 1e-6:
                    continue
                closed = abs((b - a) - path.length) < 1e-6 and is_ring(path)
                side = self._heal_side(piece, near)
                self._check_keepout(piece, side, parents[pi])
                hint = self._unproven_heal(piece, side, near, parents[pi])
                if hint is not None:
                    self.hints.append(hint)
                pts = shapely.get_coordinates(piece)
                if closed:
                    pts = pts[:-1]
                out.append(
                    Op(
                        self.next_id + 0,
                        self.stage.index,
                        "heal",
                        self.top,
                        rounded(pts),
                        closed=closed,
                        side=side,
                        parent=parents[pi].id,
                        note=f"heal sheet {self.top} along op {parents[pi].id}",
                    )
                )
                self.next_id += 1
        return out

    def _heal_side(self, piece: LineString, near: STRtree | None) -> str:
        """The side of ``piece`` where the top sheet's sliver is intact (docs/process.md, heal): the
        healed body's material within the heal offset, with no release running through it.

        Chosen from the geometry, never a fixed side: which side is "left" depends on the
        direction the path runs, and a mirrored design runs every circle the other way.
        ``near`` indexes the stage's release paths.
        """
        h = self.process.heal_offset
        scores = {}
        for side, points in zip(("left", "right"), side_points(piece, h / 2)):
            labels = {self.arrangement.label(self.top, p) for p in points}
            intact = len(labels) == 1 and None not in labels and VOID not in labels
            if intact and near is not None:
                hits = near.query(points, predicate="dwithin", distance=h / 2 - 1e-3)
                intact = len(hits[0]) == 0
            scores[side] = intact
        return "right" if scores["right"] and not scores["left"] else "left"

    def _check_keepout(self, piece: LineString, side: str, parent: Op) -> None:
        """No heal comes nearer than ``heal_keepout`` to another body in its sheet: the
        defocused pass could weld a loose part there to the healed one."""
        left, right = side_points(piece, self.process.heal_offset / 2)
        healed = {self.arrangement.label(self.top, p) for p in left + right}
        keep = self.process.heal_keepout
        for region in self.maps[self.top].regions:
            if region.label is None or region.label in healed:
                continue
            gap = region.polygon.distance(piece)
            if gap < keep - 1e-6:
                at = piece.interpolate(piece.project(region.polygon.representative_point()))
                raise PlanError(
                    f"a heal of sheet {self.top} along {parent.kind} {parent.id} near {fmt_point(at.x, at.y)} "
                    f"would pass {gap:.2f} mm from body '{region.label}', nearer than the {keep:g} mm its "
                    f"defocused heat needs to stay clear of another part: move the parts apart there (a larger "
                    f"cover, a smaller axle), or let sheet {self.top} be surplus over the cut"
                )

    def _unproven_heal(self, piece: LineString, side: str, near: STRtree | None, parent: Op) -> Hint | None:
        """A stage break before the healed sheet, where this heal is one the profile does not
        allow: a gap a release doubled (wider than ``heal_max_gap``), or a defocused pass
        within ``heal_keepout_below`` of a loose part's kerf in a sheet below (docs/process.md,
        heal). With the break, the cut is made before the sheet goes on and needs no heal."""
        p, j = self.process, self.top
        if j - 1 < self.first_new:
            return None  # no break inside this stage removes it: the simulator names the heal
        mid = piece.interpolate(0.5, normalized=True)
        where = f"sheet {j} would need a heal along {parent.kind} {parent.id} near {fmt_point(mid.x, mid.y)}"
        left, right = side_points(piece, p.release_offset, stations=max(5, int(piece.length)))
        beside = right if side == "left" else left
        if near is not None and p.kerf + p.release_offset > p.heal_max_gap + 1e-6:
            hits = near.query(beside, predicate="dwithin", distance=p.kerf / 2)
            if len(hits[0]):
                return Hint(j - 1, soft=True, reason=(
                    f"{where} across a {p.kerf + p.release_offset:.2f} mm gap (the cut's kerf and a release "
                    f"beside it), wider than heal_max_gap {p.heal_max_gap:g} mm: sheet {j} goes on after the cut "
                    f"(`stackcad calibrate heal` measures the gap a heal bridges)"
                ))
        sides = side_points(piece, p.heal_offset / 2)
        healed = {self.arrangement.label(j, q) for q in sides[0] if side == "left"} | {
            self.arrangement.label(j, q) for q in sides[1] if side == "right"}
        for i in range(j - 1, -1, -1):
            for region in self.maps[i].regions:
                if region.label is None or region.label in healed:
                    continue
                gap = region.polygon.boundary.distance(piece)
                if gap < p.heal_keepout_below - 1e-6:
                    return Hint(j - 1, soft=True, reason=(
                        f"{where} {gap:.2f} mm over the kerf of loose part '{region.label}' in sheet {i}, nearer "
                        f"than heal_keepout_below {p.heal_keepout_below:g} mm: sheet {j} goes on after the cut "
                        f"(`stackcad calibrate heal` measures how near a heal may pass)"
                    ))
        return None

    def _op(self, kind: str, sheet: int, path: LineString, side=None, parent=None, note="") -> Op:
        pts = shapely.get_coordinates(path)  # one array, not a tuple per vertex
        closed = is_ring(path)
        if closed:
            pts = pts[:-1]
        op = Op(
            self.next_id,
            self.stage.index,
            kind,
            sheet,
            rounded(pts),
            closed=closed,
            side=side,
            parent=parent,
            note=note,
        )
        self.next_id += 1
        return op


def lowest_unwanted_of(near: tuple, interfaces: range) -> int | None:
    return next((i for i in interfaces if fusion_kind(near[i], near[i + 1]) == "unwanted"), None)


def fusion_kind(lower: frozenset, upper: frozenset) -> str:
    """'wanted' (one body on both sheets), 'harmless' (only surplus, or nothing) or 'unwanted'."""
    lower, upper = lower - {VOID}, upper - {VOID}  # nothing joins what was taken out
    if not lower or not upper or (lower | upper) <= {None}:
        return "harmless"
    if len(lower) == 1 and lower == upper:
        return "wanted"
    return "unwanted"


def _one_edge(segments: list[Segment], found: set[int]) -> set[int]:
    """Of an overlap's edges (connected runs of segments) the shortest: one edge welds the
    overlap, and each welded edge also needs its release (a rim welded on its inner edge
    needs no weld, and no release, on its outer one)."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    index = sorted(found)
    lines = [segments[j].line for j in index]
    a, b = STRtree(lines).query(lines, predicate="intersects")
    _, run_of = connected_components(coo_matrix((np.ones(len(a)), (a, b)), shape=(len(index),) * 2), directed=False)
    runs = [{j for j, r in zip(index, run_of) if r == k} for k in set(run_of.tolist())]
    return min(runs, key=lambda r: (sum(segments[j].line.length for j in sorted(r)), min(r)))


def _is_body(label) -> bool:
    return label is not None and label is not VOID


def _interior(s: Segment) -> str | None:
    """"spiral" or "ring" for an interior weld (laid inside a body's overlap, on no boundary
    of the design), else None."""
    if s.kind == "weld" and s.weld_at is not None and not s.required:
        return "spiral" if s.spiral else "ring"
    return None


def _offset_sign(s: Segment) -> int:
    """-1: move right (surplus is right of an oriented segment in sheet k), 0: stay on the line."""
    if _interior(s):
        return 0
    a, b = s.left[s.k], s.right[s.k]
    if b is None and a is not None and a is not VOID:
        return -1
    return 0
