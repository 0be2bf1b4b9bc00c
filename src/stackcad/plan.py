"""Planning: sheet maps -> cut, weld, release and heal operations, in stages (PROCESS.md).

The planner works on the *arrangement* of a stage: every boundary between different
labels in the stage's new sheets (plus interior weld paths), noded into segments. A
segment has one label per sheet on each side, so each question PROCESS.md asks becomes a
lookup along the segment's column of sheets:

- which sheets need a sever here (labels differ) -> the op's depth ``k`` (the lowest);
- which interfaces the op fuses, on which side, and whether that fusion is wanted
  (one body on both sheets), unwanted (needs a release) or harmless;
- which sheets above ``k`` it severs through one body (needs a heal, only on the top).

Welds come from the design's overlaps: every connected overlap of one body between two
adjacent sheets gets a weld, preferably by turning a boundary cut on its edge into a weld,
otherwise by an open interior weld path (open, so it cannot cut a piece out of the sheet).
Segments with the same decisions merge back into paths, kerf compensation moves paths on
part/surplus boundaries into the surplus, and releases and heals follow their parents.

Stages: one, unless a heal would be needed below the top or surplus would be trapped; the
planner then splits the stack after that sheet and plans again (fewest stages first).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Iterable

import numpy as np
import shapely
import shapely.prepared
from shapely import STRtree
from shapely.geometry import LineString, Point, Polygon
from shapely.ops import linemerge, polylabel, substring, unary_union

from .errors import PlanError, fmt_point
from .geometry import GRID, polygons
from .ops import Op, Stage
from .process import Process
from .sheetmap import OUTSIDE, SheetMap, WeldRequest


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
    near_left: tuple = ()  # per sheet: every label within a fusion's reach on the left
    near_right: tuple = ()
    shifted_left: tuple = ()  # near_left, reaching half a kerf across the line (see fusion_sets)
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


@dataclass
class Hint:
    """Why the current stages do not work: a sheet that must be the top of a stage."""

    sheet: int
    reason: str


@dataclass
class StagePlan:
    ops: list[Op]
    hints: list[Hint] = field(default_factory=list)


# ----------------------------------------------------------------------------------------
# entry points


def compile_stack(stack, material=None, machine=None, stages="auto", **options):
    """Compile a Stack into a Job. See ``Stack.compile``."""
    from .job import Job
    from .provenance import provenance

    process, material_name, machine_name, extras = _settings(material, machine, stack.process)
    maps = stack.sheet_maps()
    bodies = {b.name: list(b.parts) for b in stack.bodies}
    check_connected(maps, bodies, process)
    ops, stage_list, warnings = plan(maps, process, stages=stages, requests=stack.weld_requests(process), **options)
    job = Job(
        name=stack.name,
        sheet_maps=maps,
        bodies=bodies,
        stages=stage_list,
        ops=ops,
        process=process,
        material=material_name,
        machine=machine_name,
        provenance=provenance(),
        extras=extras,
    )
    job.warnings = warnings
    job.optimise()  # paths ordered inside every pen, doubled cuts merged (stackcad.order)
    return job


def check_connected(maps: list[SheetMap], bodies: dict[str, list[str]], process: Process) -> None:
    """Refuse a body whose material falls apart in the design: no weld can join it."""
    for body, parts in bodies.items():
        cells = [(m.index, p) for m in maps for p in polygons(m.geometry(body))]
        if len(cells) < 2:
            continue
        parent = list(range(len(cells)))

        def find(i):
            while parent[i] != i:
                parent[i] = parent[parent[i]]
                i = parent[i]
            return i

        tree = STRtree([p for _, p in cells])
        for i, (si, pi) in enumerate(cells):
            for j in tree.query(pi, predicate="intersects"):
                sj, pj = cells[int(j)]
                if abs(si - sj) == 1 and pi.intersection(pj).area >= MIN_WELD_AREA:
                    parent[find(i)] = find(int(j))
        groups = {find(i) for i in range(len(cells))}
        if len(groups) > 1:
            main = find(0)
            sheet, poly = next(c for i, c in enumerate(cells) if find(i) != main)
            p = poly.representative_point()
            raise PlanError(
                f"body '{body}' (parts {', '.join(parts)}) cannot come out as one piece: its material in "
                f"sheet {sheet} at {fmt_point(p.x, p.y)} does not overlap the rest in the sheet above or "
                f"below; move the parts so they overlap, or loosen them"
            )


def _settings(material, machine, default: Process):
    """The material's process numbers and how to find both profiles again (name, or path)."""
    from pathlib import Path

    from .profiles import load_machine, load_material

    def ref(given, profile) -> str:
        # a user's own file is recorded by path, so job.save() and pens can reload it
        if given is not None and (isinstance(given, Path) or str(given).endswith(".toml")):
            return str(Path(given).resolve())
        return profile.name

    mat = load_material(material or "default")
    mach = load_machine(machine or "default")
    return mat.process, ref(material, mat), ref(machine, mach), {}


def plan(
    maps: list[SheetMap],
    process: Process,
    stages: str | list[list[int]] = "auto",
    requests: list[WeldRequest] = (),
    max_rounds: int | None = None,
):
    """Ops, stages and warnings for the design ``maps``.

    Args:
        stages: ``"auto"`` (fewest stages that pass), ``"incremental"`` (one per sheet),
            or explicit stages as lists of the sheets each adds, bottom first.
    """
    from .simulate import simulate

    n = len(maps)
    if stages == "incremental":
        breaks = set(range(n - 1))
    elif stages == "auto":
        breaks = set()
    elif isinstance(stages, (list, tuple)):
        breaks = _breaks_from(stages, n)
    else:
        raise PlanError(f"stages must be 'auto', 'incremental' or a list of sheet groups, got {stages!r}")
    fixed = stages != "auto"
    reasons: dict[int, str] = {}
    for _ in range((max_rounds or n) + 1):
        stage_list = _stages(breaks, n, reasons)
        ops, hints = _plan_stages(maps, process, stage_list, requests)
        new = {h.sheet: h.reason for h in hints if h.sheet not in breaks and h.sheet < n - 1}
        if new and not fixed:
            breaks |= set(new)
            reasons.update(new)
            continue
        outcome = simulate(maps, ops, stage_list, process)
        if outcome.ok:
            _describe_removals(maps, stage_list)
            return ops, stage_list, [p.message for p in outcome.warnings]
        trapped = {}
        for p in outcome.errors:
            if p.kind == "trapped surplus" and p.sheet is not None and p.sheet < n - 1 and p.sheet not in breaks:
                trapped[p.sheet] = f"surplus in sheet {p.sheet} at {fmt_point(*p.location)} would be trapped"
        if trapped and not fixed:
            breaks |= set(trapped)
            reasons.update(trapped)
            continue
        if not fixed and len(breaks) < n - 1:
            # no problem points at a sheet: try one more break anywhere, then one stage per sheet
            found = _one_more_break(maps, process, breaks, reasons, requests)
            extra = {found} if found is not None else set(range(n - 1)) - breaks
            breaks |= extra
            reasons.update({s: f"no plan passes with sheet {s + 1} on while sheet {s} is cut" for s in extra})
            continue
        lines = [p.message for p in outcome.errors] + [h.reason for h in hints]
        err = PlanError("no plan passes verify:\n  " + "\n  ".join(dict.fromkeys(lines)))
        err.attempt = (ops, stage_list, outcome)  # the last plan tried, for inspection
        raise err
    raise PlanError("planning did not converge")  # pragma: no cover


def _one_more_break(maps, process, breaks: set[int], reasons: dict, requests) -> int | None:
    """The lowest sheet after which one more stage break makes the job pass, if any does."""
    from .simulate import simulate

    for candidate in sorted(set(range(len(maps) - 1)) - breaks):
        stage_list = _stages(breaks | {candidate}, len(maps), reasons)
        ops, hints = _plan_stages(maps, process, stage_list, requests)
        if not [h for h in hints if h.sheet not in breaks | {candidate}] and simulate(maps, ops, stage_list, process).ok:
            return candidate
    return None


def _breaks_from(groups, n: int) -> set[int]:
    flat = [s for g in groups for s in g]
    if sorted(flat) != list(range(n)) or flat != sorted(flat):
        raise PlanError(f"explicit stages must list sheets 0..{n - 1} once each, bottom first: got {groups!r}")
    out, top = set(), -1
    for g in groups[:-1]:
        top += len(g)
        out.add(top)
    return out


def _stages(breaks: set[int], n: int, reasons: dict[int, str]) -> list[Stage]:
    """Stages that end after each sheet in ``breaks`` (and after the top sheet)."""
    out, lo = [], 0
    for idx, top in enumerate(sorted(breaks) + [n - 1]):
        what = f"sheet {lo}" if lo == top else f"sheets {lo}-{top}"
        if idx == 0:
            instr = f"Lay {what} on the bed, bottom first, aligned to the origin corner."
        else:
            instr = f"Lay {what} on top, aligned with the sheets below."
        out.append(Stage(idx, list(range(0, top + 1)), instr, reasons.get(lo - 1, "") if idx else ""))
        lo = top + 1
    return out


def _describe_removals(maps: list[SheetMap], stages: list[Stage]) -> None:
    """Say what surplus to take out before each later stage (loose surplus with no body above)."""
    for prev, stage in zip(stages, stages[1:]):
        items = []
        for sheet in prev.sheets:
            for r in maps[sheet].regions:
                if r.label is not None:
                    continue
                covered = any(
                    rr.label is not None and rr.polygon.intersection(r.polygon).area > MIN_WELD_AREA
                    for j in range(sheet + 1, prev.top + 1)
                    for rr in maps[j].regions
                )
                if covered or r.polygon.area >= 0.5 * maps[sheet].width * maps[sheet].height:
                    continue
                p = r.polygon.representative_point()
                items.append(f"sheet {sheet} at {fmt_point(p.x, p.y)} ({r.polygon.area:.0f} mm^2)")
        removal = "Remove the loose surplus" + (": " + "; ".join(items) if items else "") + ". "
        why = f" (Why a new stage: {stage.reason}.)" if stage.reason else ""
        stage.instructions = removal + stage.instructions + why


# ----------------------------------------------------------------------------------------
# one pass over all stages


def _plan_stages(maps: list[SheetMap], process: Process, stages: list[Stage], requests=()):
    """Ops for every stage in turn, and the hints of sheets that should end a stage."""
    ops: list[Op] = []
    hints: list[Hint] = []
    lo = 0
    for stage in stages:
        sp = _StagePlanner(maps, process, stage, first_new=lo, next_id=len(ops), requests=requests).run()
        ops += sp.ops
        hints += sp.hints
        lo = stage.top + 1
    return ops, hints


class _StagePlanner:
    """Plans one stage: the sheets ``first_new .. top`` are new; lower sheets were cut before."""

    def __init__(self, maps: list[SheetMap], process: Process, stage: Stage, first_new: int, next_id: int, requests=()):
        self.maps = maps
        self.requests = [r for r in requests if first_new <= r.interface + 1 <= stage.top]
        self.process = process
        self.stage = stage
        self.top = stage.top
        self.first_new = first_new
        self.next_id = next_id
        self.sheets = list(range(0, self.top + 1))
        self._void = self._removed_surplus()
        self._trees = [STRtree([r.polygon for r in m.regions]) for m in maps[: self.top + 1]]

    # -- labels -------------------------------------------------------------------
    def _removed_surplus(self) -> list:
        """Per old sheet: the surplus a user takes out between stages (no body above it)."""
        out = []
        for j in range(self.first_new):
            above = unary_union([maps_geom for i in range(j + 1, self.first_new) for maps_geom in self._bodies(i)])
            surplus = self.maps[j].geometry(None)
            out.append(surplus.difference(above) if not above.is_empty else surplus)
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

    # -- the arrangement ----------------------------------------------------------
    def arrangement(self, weld_lines: list[tuple[LineString, int]]) -> list[Segment]:
        lines = []
        for i in range(self.first_new, self.top + 1):
            for b in self.maps[i].boundaries():
                lines.extend(b.geometry.geoms)
        lines += [ln for ln, _ in weld_lines]
        if not lines:
            return []
        noded = shapely.set_precision(unary_union([shapely.set_precision(ln, GRID) for ln in lines]), GRID)
        pieces = [g for g in getattr(noded, "geoms", [noded]) if g.length > 1e-9]
        weld_tree = STRtree([ln for ln, _ in weld_lines]) if weld_lines else None
        segments = []
        for piece in pieces:
            mid, lp, rp = _samples(piece)
            left = tuple(self.label(i, lp) for i in self.sheets)
            right = tuple(self.label(i, rp) for i in self.sheets)
            weld_at = None
            if weld_tree is not None:
                for j in weld_tree.query(mid, predicate="dwithin", distance=1e-4):
                    weld_at = weld_lines[int(j)][1]
            seg = Segment(piece, left, right, weld_at)
            if not seg.required and weld_at is None:
                continue  # a boundary of an old sheet only, or between surplus and void
            segments.append(_oriented(seg))
        self._near(segments)
        return segments

    def _near(self, segments: list[Segment]) -> None:
        """Every label a fusion on each side of each segment can reach, per sheet.

        One sample in the middle would miss a region that only comes near the segment
        (a circle tangent to it, a corner at its end), and a weld fuses whatever its melt
        strip touches.
        """
        if segments:
            junctions = _nodes(segments)
            half = self.process.kerf / 2
            lines = [s.line for s in segments]
            for seg, left, right in zip(segments, *self.near(lines, None, junctions)):
                seg.near_left, seg.near_right = left, right
            moved = [i for i, s in enumerate(segments) if self._offset_expected(s)]
            if moved:
                shifted, _ = self.near([lines[i] for i in moved], [half] * len(moved), junctions)
                for i, left in zip(moved, shifted):
                    segments[i].shifted_left = left

    def _offset_expected(self, s: Segment) -> bool:
        """Will the laid path move right of this segment (body left, surplus right at its depth)?"""
        req = [i for i in s.required if i >= self.first_new]
        if not req:
            return False
        k = min(req)
        return s.right[k] is None and s.left[k] is not None and s.left[k] is not VOID

    def near(self, lines: list[LineString], shifts=None, junctions: set = frozenset()) -> tuple[list[tuple], list[tuple]]:
        """Per line, left and right: a tuple (one per sheet) of the labels within a fusion's reach."""
        sides = []
        for geoms in _side_strips(lines, NEAR, shifts, junctions, reach=NEAR + self.process.kerf / 2):
            found = [[set() for _ in self.sheets] for _ in lines]
            # sheets cut in an earlier stage carry half a kerf of surplus on each part,
            # which stayed with the part when the surplus around it was taken out
            widened = shapely.buffer(geoms, self.process.kerf / 2) if self.first_new else geoms
            for sheet in self.sheets:
                regions = self.maps[sheet].regions
                probe = widened if sheet < self.first_new else geoms
                idx, reg = self._trees[sheet].query(probe, predicate="intersects")
                if len(idx) == 0:
                    continue
                areas = shapely.area(shapely.intersection(probe[idx], [regions[j].polygon for j in reg]))
                for i, j, area in zip(idx, reg, areas):
                    if area > NEAR * 1e-3:
                        found[i][sheet].add(regions[j].label)
            sides.append([self._as_present(f, g) for f, g in zip(found, geoms)])
        return sides[0], sides[1]

    def _as_present(self, sets: list[set], strip) -> tuple:
        """Label sets per sheet, with surplus of old sheets that was taken out read as void."""
        p = strip.representative_point() if not strip.is_empty else None
        res = []
        for sheet, labs in enumerate(sets):
            if sheet < self.first_new and labs <= {None} and p is not None:
                labs = {self.label(sheet, p)}
            res.append(frozenset(labs) if labs else frozenset({None}))
        return tuple(res)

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
        return _lowest_unwanted(self.fusion_sets(s, side), self.fused(s))

    def surviving(self, s: Segment, side: str) -> list[tuple[str, int]]:
        """(body, interface) fusions that stay after this side's release."""
        u = self.lowest_unwanted(s, side)
        near = self.fusion_sets(s, side)
        return [
            (next(iter(near[i])), i)
            for i in self.fused(s)
            if (u is None or i < u) and _fusion(near[i], near[i + 1]) == "wanted"
        ]

    # -- welds --------------------------------------------------------------------
    def overlaps(self) -> list[tuple[str, int, Polygon]]:
        """Every connected overlap of one body between sheet i and i+1, i+1 new in this stage."""
        out = []
        for i in range(max(self.first_new - 1, 0), self.top):
            lower, upper = self.maps[i], self.maps[i + 1]
            for body in sorted({r.label for r in upper.regions if r.label is not None}):
                shared = lower.geometry(body).intersection(upper.geometry(body))
                for poly in polygons(shared):
                    if poly.area >= MIN_WELD_AREA and not poly.buffer(-self.process.kerf / 2).is_empty:
                        out.append((body, i, poly))
        return out

    def coverage(self, segments: list[Segment], overlaps) -> set[int]:
        """Indices of overlaps that some surviving fusion welds."""
        if not overlaps:
            return set()
        tree = STRtree([p for _, _, p in overlaps])
        covered = set()
        for s in segments:
            mid, lp, rp = _samples(s.line)
            for side, p in (("left", lp), ("right", rp)):
                for body, i in self.surviving(s, side):
                    for j in tree.query(p, predicate="intersects"):
                        b, ii, _ = overlaps[int(j)]
                        if b == body and ii == i:
                            covered.add(int(j))
        return covered

    def conversions(self, segments: list[Segment], overlaps, uncovered: set[int]) -> set[int]:
        """Boundary cuts that become welds: those on the edge of an unwelded overlap."""
        out = set()
        if not uncovered:
            return out
        tree = STRtree([overlaps[j][2] for j in sorted(uncovered)])
        index = sorted(uncovered)
        for idx, s in enumerate(segments):
            if s.kind != "cut" or s.k < max(1, self.first_new):
                continue
            mid, lp, rp = _samples(s.line)
            for side, p in (("left", lp), ("right", rp)):
                near, i = self.fusion_sets(s, side, weld=True), s.k - 1
                if _fusion(near[i], near[i + 1]) != "wanted":
                    continue
                for j in tree.query(p, predicate="intersects"):
                    body, ii, _ = overlaps[index[int(j)]]
                    if ii == i and near[i] == {body}:
                        out.add(idx)
        return out

    def interior_welds(self, overlaps, uncovered: set[int]) -> list[tuple[LineString, int]]:
        return [(_weld_path(overlaps[j][2], self.process), overlaps[j][1] + 1) for j in sorted(uncovered)]

    # -- the whole stage ----------------------------------------------------------
    def run(self) -> StagePlan:
        overlaps = self.overlaps()
        segments = self.arrangement([])
        self.decide(segments, set())
        uncovered = set(range(len(overlaps))) - self.coverage(segments, overlaps)
        convert = self.conversions(segments, overlaps, uncovered)
        self.decide(segments, convert)
        uncovered = set(range(len(overlaps))) - self.coverage(segments, overlaps)
        weld_lines = [wl for wl in self.interior_welds(overlaps, uncovered) if wl[0] is not None]
        weld_lines += self.spirals(segments)
        if weld_lines:
            segments = self.arrangement(weld_lines)
            self.decide(segments, set())
            base_uncovered = set(range(len(overlaps))) - self.coverage(segments, overlaps)
            convert = self.conversions(segments, overlaps, base_uncovered)
            self.decide(segments, convert)
        self.segments = segments
        return self.emit(segments)

    def spirals(self, segments: list[Segment]) -> list[tuple[LineString, int]]:
        """Spiral welds for the welds asked for: always with ``spiral``, else where too short."""
        out = []
        for req in self.requests:
            have = self.weld_length(segments, req)
            if not req.spiral and have >= req.min_length:
                continue
            line = _spiral(req.region, req.min_length - have if not req.spiral else 0.0, self.process)
            if line is not None:
                out.append((line, req.interface + 1))
        return out

    def weld_length(self, segments: list[Segment], req: WeldRequest) -> float:
        """How much surviving weld the segments lay inside a requested region."""
        zone = req.region.buffer(NEAR)
        total = 0.0
        for s in segments:
            for side in ("left", "right"):
                if (req.body, req.interface) in self.surviving(s, side):
                    total += s.line.intersection(zone).length
        return total

    def emit(self, segments: list[Segment]) -> StagePlan:
        """Merge segments into ops: parents (deepest first, inner before outer), releases, heals."""
        groups: dict[tuple, list[Segment]] = {}
        for s in segments:
            key = (s.kind, s.k, _offset_sign(s), self.lowest_unwanted(s, "left"), self.lowest_unwanted(s, "right"))
            groups.setdefault(key, []).append(s)
        nodes = _nodes(segments)
        paths = [(key, path) for key, members in groups.items() for path in _merge([m.line for m in members], nodes)]
        paths.sort(key=lambda t: (t[0][1], _enclosed_area(t[1]), t[1].bounds, str(t[0])))
        half = self.process.kerf / 2
        trees: dict[tuple, STRtree] = {}
        parents, laid_paths, releases, hints, heal_pieces = [], [], [], [], []
        for key, path in paths:
            kind, k, sign, ul, ur = key
            laid = _offset_path(path, sign * half, nodes) if sign else path
            op = self._op(kind, k, laid, note=_note(kind, k))
            parents.append(op)
            laid_paths.append(laid)
            members = _members(path, groups[key], trees, key)
            for m in members:
                for j, body in self._severed_bodies(m):
                    if j == self.top:
                        heal_pieces.append((m.line, len(parents) - 1))
                    elif m.weld_at is None:  # an interior weld is open: it weakens, never splits
                        mid = m.line.interpolate(0.5, normalized=True)
                        hints.append(
                            Hint(
                                j,
                                f"sheet {j} would need healing under sheet {self.top} at "
                                f"{fmt_point(mid.x, mid.y)} (body '{body}'): split the job into two "
                                f"stages or make sheet {j + 1} surplus there",
                            )
                        )
        for op, (key, _) in zip(parents, paths):
            for side, u in (("left", key[3]), ("right", key[4])):
                if u is None:
                    continue
                rel = _offset(op, self.process.release_offset * (1 if side == "left" else -1))
                if rel is not None:
                    releases.append(
                        self._op("release", u + 1, rel, side=side, parent=op.id, note=f"release {side} of op {op.id}")
                    )
        heals = self._heals(parents, laid_paths, heal_pieces)
        return StagePlan(parents + releases + heals, hints)

    def _severed_bodies(self, m: Segment):
        """(sheet, body) where the op on ``m`` severs one body through and through: a heal is owed."""
        for j in range(m.k, self.top + 1):
            a, b = m.left[j], m.right[j]
            if a == b and a is not None and a is not VOID and j not in m.required:
                yield j, a

    def _heals(self, parents: list[Op], paths: list[LineString], pieces) -> list[Op]:
        by_parent: dict[int, list[LineString]] = {}
        for line, pi in pieces:
            by_parent.setdefault(pi, []).append(line)
        out = []
        for pi in sorted(by_parent):
            path = paths[pi]
            intervals = [_interval(path, line) for line in by_parent[pi]]
            for a, b in _merge_intervals(intervals):
                piece = _sub(path, a, b)
                if piece is None or piece.length < 1e-6:
                    continue
                closed = abs((b - a) - path.length) < 1e-6 and _is_ring(path)
                pts = list(piece.coords)
                if closed:
                    pts = pts[:-1]
                out.append(
                    Op(
                        self.next_id + 0,
                        self.stage.index,
                        "heal",
                        self.top,
                        [(round(x, 6), round(y, 6)) for x, y in pts],
                        closed=closed,
                        side="left",
                        parent=parents[pi].id,
                        note=f"heal sheet {self.top} along op {parents[pi].id}",
                    )
                )
                self.next_id += 1
        return out

    def _op(self, kind: str, sheet: int, path: LineString, side=None, parent=None, note="") -> Op:
        pts = list(path.coords)
        closed = _is_ring(path)
        if closed:
            pts = pts[:-1]
        op = Op(
            self.next_id,
            self.stage.index,
            kind,
            sheet,
            [(round(x, 6), round(y, 6)) for x, y in pts],
            closed=closed,
            side=side,
            parent=parent,
            note=note,
        )
        self.next_id += 1
        return op


# ----------------------------------------------------------------------------------------
# geometry helpers


def _side_strips(lines: list[LineString], width: float, shifts=None, junctions: set = frozenset(), reach: float = 0.0):
    """The bands a fusion on each side of each line can touch.

    Left: from ``shift`` right of the line to ``width`` left of it; right: from the line to
    ``width + shift`` right of it. ``shift`` is how far the laid path moves right of the
    design line (kerf compensation): its left melt strip then lies on the design's right.
    An end at a junction also reaches ``reach`` all round, on both sides: there the laid
    path turns back to the junction and its melt touches every cell meeting there. Closed
    lines are banded as polygons (GEOS's single-sided buffer does not tell their sides apart).
    """
    left, right = [], []
    for i, line in enumerate(lines):
        shift = shifts[i] if shifts is not None else 0.0
        if _is_ring(line):
            poly = Polygon(line.coords)
            inside = lambda d: poly.difference(poly.buffer(-d)) if d > 0 else Polygon()  # noqa: E731
            outside = lambda d: poly.buffer(d).difference(poly) if d > 0 else Polygon()  # noqa: E731
            if shapely.is_ccw(line):  # left is inside
                lb, rb = shapely.union(inside(width), outside(shift)), outside(width + shift)
            else:
                lb, rb = shapely.union(outside(width), inside(shift)), inside(width + shift)
        else:
            side = lambda d: line.buffer(d, single_sided=True, cap_style="flat") if d else Polygon()  # noqa: E731
            lb, rb = shapely.union(side(width), side(-shift)), side(-(width + shift))
            ends = [Point(c).buffer(reach) for c in (line.coords[0], line.coords[-1]) if _key(c) in junctions]
            if ends:
                caps = shapely.union_all(ends)
                lb, rb = shapely.union(lb, caps), shapely.union(rb, caps)
        left.append(lb)
        right.append(rb)
    return np.array(left, dtype=object), np.array(right, dtype=object)


def _lowest_unwanted(near: tuple, interfaces: range) -> int | None:
    return next((i for i in interfaces if _fusion(near[i], near[i + 1]) == "unwanted"), None)


def _fusion(lower: frozenset, upper: frozenset) -> str:
    """'wanted' (one body on both sheets), 'harmless' (only surplus, or nothing) or 'unwanted'."""
    lower, upper = lower - {VOID}, upper - {VOID}  # nothing joins what was taken out
    if not lower or not upper or (lower | upper) <= {None}:
        return "harmless"
    if len(lower) == 1 and lower == upper:
        return "wanted"
    return "unwanted"


def _samples(line: LineString) -> tuple[Point, Point, Point]:
    """The middle of a segment's longest edge, and points just left and right of it.

    The longest edge keeps the samples away from vertices, where left and right of a
    corner would read the wrong cells.
    """
    coords = list(line.coords)
    (x0, y0), (x1, y1) = max(zip(coords, coords[1:]), key=lambda e: math.dist(*e))
    seg = math.dist((x0, y0), (x1, y1))
    mx, my = (x0 + x1) / 2, (y0 + y1) / 2
    if seg == 0:
        return Point(mx, my), Point(mx, my), Point(mx, my)
    nx, ny = -(y1 - y0) / seg, (x1 - x0) / seg
    d = min(SAMPLE, seg / 4)
    return Point(mx, my), Point(mx + d * nx, my + d * ny), Point(mx - d * nx, my - d * ny)


def _oriented(s: Segment) -> Segment:
    """Orient a segment so that, in its lowest required sheet, the body is on the left.

    Between two bodies the alphabetically first is on the left; this makes the side of
    kerf compensation and the grouping key independent of how shapely noded the line.
    """
    req = s.required
    k = min(req) if req else (s.weld_at or 0)
    a, b = s.left[k], s.right[k]
    flip = (a is None and b is not None) or (a is not None and b is not None and a is not VOID and b is not VOID and str(b) < str(a))
    if flip:
        return Segment(LineString(list(s.line.coords)[::-1]), s.right, s.left, s.weld_at)
    return s


def _offset_sign(s: Segment) -> int:
    """-1: move right (surplus is right of an oriented segment in sheet k), 0: stay on the line."""
    if s.kind == "weld" and s.weld_at is not None and not s.required:
        return 0
    a, b = s.left[s.k], s.right[s.k]
    if b is None and a is not None and a is not VOID:
        return -1
    return 0


def _merge(lines: list[LineString], nodes: set) -> list[LineString]:
    """Join segments head to tail into paths, but never through a junction of the arrangement.

    A path ends at every junction, so its kerf offset can reconnect there (``_offset_path``).
    """
    merged = linemerge(lines, directed=True)
    out = []
    for line in getattr(merged, "geoms", [merged]):
        coords = list(line.coords)
        cuts = [i for i, c in enumerate(coords[1:-1], 1) if (round(c[0], 6), round(c[1], 6)) in nodes]
        if _is_ring(line) and cuts:
            coords = coords[cuts[0] :] + coords[1 : cuts[0] + 1]  # start the ring at a junction
            cuts = [i for i, c in enumerate(coords[1:-1], 1) if (round(c[0], 6), round(c[1], 6)) in nodes]
        start = 0
        for i in cuts + [len(coords) - 1]:
            out.append(LineString(coords[start : i + 1]))
            start = i
    return out


def _members(path: LineString, segments: list[Segment], trees: dict, key) -> list[Segment]:
    """The segments a merged path was made of."""
    if key not in trees:
        trees[key] = STRtree([m.line for m in segments])
    zone = shapely.prepared.prep(path.buffer(1e-6))
    return [segments[int(i)] for i in trees[key].query(path) if zone.covers(segments[int(i)].line)]


def _key(c) -> tuple[float, float]:
    return (round(c[0], 6), round(c[1], 6))


def _nodes(segments: list[Segment]) -> set[tuple[float, float]]:
    """Arrangement vertices where three or more segment ends meet, or open ends: junctions."""
    count: dict[tuple[float, float], int] = {}
    for s in segments:
        for c in (s.line.coords[0], s.line.coords[-1]):
            count[_key(c)] = count.get(_key(c), 0) + 1
    return {k for k, v in count.items() if v != 2}


def _is_ring(line: LineString) -> bool:
    c = line.coords
    return len(c) > 3 and abs(c[0][0] - c[-1][0]) < 1e-9 and abs(c[0][1] - c[-1][1]) < 1e-9


def _offset_path(path: LineString, d: float, nodes: set) -> LineString:
    """``path`` moved ``d`` to its left (negative: right).

    A closed path that passes no junction is offset as a ring. Any other path meets other
    paths at its ends, offset differently or not at all; joining its ends back to their
    original points keeps the cut linework closed, so no piece leaks through.
    """
    start, end = path.coords[0], path.coords[-1]
    if _is_ring(path) and (round(start[0], 6), round(start[1], 6)) not in nodes:
        poly = Polygon(path.coords)
        ccw = poly.exterior.is_ccw
        grown = polygons(poly.buffer(-d if ccw else d, join_style="round", quad_segs=4))
        if not grown or grown[0].area < 0.5 * poly.area:
            return path  # a hole narrower than the kerf: cut on the line, the kerf clears it
        ring = grown[0].exterior
        line = LineString(ring.coords)
        if shapely.is_ccw(line) != ccw:  # keep the direction of travel, so sides keep their meaning
            line = LineString(list(line.coords)[::-1])
        return _rotate_to(line, path.coords[0])
    moved = path.offset_curve(d, join_style="round", quad_segs=4)
    parts = list(getattr(moved, "geoms", [moved]))
    parts = [p for p in parts if not p.is_empty]
    if not parts:
        return path
    moved = max(parts, key=lambda p: p.length)
    coords = list(moved.coords)
    # keep the original direction (GEOS keeps it for offset_curve in shapely 2)
    if Point(coords[0]).distance(Point(start)) > Point(coords[-1]).distance(Point(start)):
        coords.reverse()
    # every open path ends where another path goes on (a junction, or a change of
    # setting): both run back to the shared end point, so the kerf-offset linework stays closed
    return LineString([tuple(start)] + coords + [tuple(end)])


def _offset(op: Op, d: float) -> LineString | None:
    """A release path: the parent's laid path moved ``d`` to its left."""
    line = LineString(list(op.points) + ([op.points[0]] if op.closed else []))
    if op.closed:
        return _offset_path(line, d, set())
    moved = line.offset_curve(d, join_style="mitre", mitre_limit=4.0)
    parts = [p for p in getattr(moved, "geoms", [moved]) if not p.is_empty]
    if not parts:
        return None
    out = max(parts, key=lambda p: p.length)
    if Point(out.coords[0]).distance(Point(line.coords[0])) > Point(out.coords[-1]).distance(Point(line.coords[0])):
        out = LineString(list(out.coords)[::-1])
    return out


def _rotate_to(ring_line: LineString, start) -> LineString:
    coords = list(ring_line.coords)[:-1]
    i = min(range(len(coords)), key=lambda j: (coords[j][0] - start[0]) ** 2 + (coords[j][1] - start[1]) ** 2)
    coords = coords[i:] + coords[:i]
    return LineString(coords + [coords[0]])


def _enclosed_area(path: LineString) -> float:
    if _is_ring(path):
        return Polygon(path.coords).area
    return path.convex_hull.area


def _note(kind: str, k: int) -> str:
    return f"{kind} from sheet {k} up" if kind == "cut" else f"weld sheet {k} to sheet {k - 1}"


def _weld_path(overlap: Polygon, process: Process) -> LineString | None:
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


def _interval(path: LineString, line: LineString) -> tuple[float, float]:
    """Where ``line`` (a piece of the design linework) lies along the laid ``path``, as distances.

    On a closed path the interval may run past the end (b > length): it wraps.
    """
    L = path.length
    a = path.project(Point(line.coords[0]))
    b = path.project(Point(line.coords[-1]))
    if not _is_ring(path):
        return (min(a, b), max(a, b))
    if _is_ring(line) or abs(line.length - L) < 1e-3 * max(L, 1.0) and abs(a - b) < 1e-6:
        return (0.0, L)
    m = path.project(line.interpolate(0.5, normalized=True))
    lo, hi = min(a, b), max(a, b)
    return (lo, hi) if lo <= m <= hi else (hi, lo + L)


MIN_PITCH = 1.0
"""Closest spacing (mm) of a spiral weld's turns: their melt zones stay apart."""


def _spiral(region: Polygon, length: float, process: Process) -> LineString | None:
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


def _merge_intervals(intervals: Iterable[tuple[float, float]]) -> list[tuple[float, float]]:
    out: list[list[float]] = []
    for a, b in sorted(intervals):
        if out and a <= out[-1][1] + 1e-6:
            out[-1][1] = max(out[-1][1], b)
        else:
            out.append([a, b])
    return [(a, b) for a, b in out]


def _sub(path: LineString, a: float, b: float) -> LineString | None:
    L = path.length
    if b <= L + 1e-9:
        return substring(path, a, min(b, L))
    first = list(substring(path, a, L).coords)
    second = list(substring(path, 0.0, b - L).coords)
    return LineString(first + second[1:])
