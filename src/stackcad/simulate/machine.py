"""The machine: what each op does to the stack (sever lines, fusion strips, releases, heals)."""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass, field

import numpy as np
import shapely
import shapely.ops
from shapely import STRtree
from shapely.geometry import LineString, Point, Polygon, box
from shapely.ops import substring

from ..errors import fmt_point
from ..model.geometry import distances_past, interpolated, nearest_within, tangent_stations
from ..model.sheetmap import SheetMap, design_memo
from ..process.constants import Process
from ..process.ops import KINDS, Op, Stage
from .outcome import Piece

SIDES = ("left", "right")


FUSION_WIDTH = 0.05
"""Width of a fusion strip: the melt zone beside a path, well under a kerf."""


_CLEAR = 0.005
"""A strip keeps this far from its own path and ends, so that a cell across the path, or
past its end, can only touch the strip, never overlap it."""


_HEAL_TOL = 1e-3
"""A heal zone reaches this far across its path (to take in the healed sever itself) and
stops this short of its ends (so that a sever crossing there is not taken in)."""


TINY = 1e-4
"""Area (mm²) below which an overlap is rounding noise, not material."""


GRID = 1e-6
"""Sever lines are noded on this grid, so that coincident paths of two ops merge exactly."""


NEAR = 1e-5
"""Distance within which a noded line piece is taken to lie on an original sever."""


@dataclass
class Fusion:
    """One side of a cut or weld: the strip it welds at interfaces ``low .. top-1``."""

    op: Op
    side: str
    low: int
    top: int
    strip: Polygon
    releases: list[tuple[int, Polygon]] = field(default_factory=list)
    """(m, zone) of each release on this side: no fusion in the zone from interface m-1 up."""
    _left: dict = field(default_factory=dict, repr=False)

    def at(self, interface: int) -> Polygon | None:
        """The strip that still welds ``interface``: what no release has taken away."""
        if not self.low <= interface < self.top:
            return None
        which = tuple(k for k, (m, _) in enumerate(self.releases) if m - 1 <= interface)
        if which not in self._left:
            zones = [self.releases[k][1] for k in which]
            strip = self.strip.difference(shapely.union_all(zones)) if zones else self.strip
            self._left[which] = None if strip.area <= TINY else strip
        return self._left[which]


class Machine:
    """The stack while the laser runs: sever lines per sheet, fusions, lifted-out void."""

    def __init__(self, sheet_maps: list[SheetMap], process: Process):
        self.maps = {m.index: m for m in sheet_maps}
        self.process = process
        self.severs: dict[int, list[tuple[int, LineString]]] = defaultdict(list)
        self.fusions: list[Fusion] = []
        self._sides: dict[tuple[int, str], list[Fusion]] = defaultdict(list)  # fusions by (op id, side)
        self.void: dict[int, list[Polygon]] = defaultdict(list)
        self.ran: dict[int, Op] = {}
        self.reach: dict[int, range] = {}  # sheets each cut or weld went through
        self.evaporated: dict[int, list[tuple[int, LineString]]] = defaultdict(list)  # release lines per sheet
        # what an op makes of its own path (its fusion strips, a release's zone and sliver, a
        # heal's zone and keep-out below), and a sheet's cells from its severs, depend on those
        # alone: kept per design, for the plans a compile weighs and their simulations, which
        # run most ops alike and cut most sheets alike
        self._memo = design_memo(list(sheet_maps), ("simulation", process)) if sheet_maps else {}

    def kept(self, key: tuple, make):
        """``make()``, worked out once per design for what ``key`` names."""
        if key not in self._memo:
            self._memo[key] = make()
        return self._memo[key]

    def _kept(self, what: str, ops: tuple[Op, ...], make):
        """``kept`` for what an op makes of the paths of ``ops``."""
        return self.kept((what, *((op.closed, op.side, tuple(op.points)) for op in ops)), make)

    def run(self, op: Op, stage: Stage) -> str | None:
        """Apply ``op`` in ``stage``; if it cannot run, return why instead."""
        reason = self._refusal(op, stage)
        if reason is None:
            effect = {
                "cut": self._cut, "weld": self._cut, "release": self._release, "heal": self._heal
            }[op.kind]
            effect(op, stage.top)
            self.ran[op.id] = op
        return reason

    def lift(self, piece: Piece) -> None:
        """The user takes ``piece`` out: its material is void for the rest of the job."""
        for sheet, poly in piece.cells:
            self.void[sheet].append(poly)

    def healed_zones(self, sheet: int) -> list[Polygon]:
        """The zones of the heals run in ``sheet``: a healed gap is bridged, nothing of it lost."""
        reach = self.process.heal_offset + self.process.kerf
        return [_path(op).buffer(reach) for op in self.ran.values() if op.kind == "heal" and op.sheet == sheet]

    def material(self, cells: list[Polygon], sheet: int) -> Polygon:
        """``cells`` of ``sheet`` as the laser leaves them: less every kerf that stays open (a
        sever's, an evaporated release's), but not where a heal bridged it nor along the
        severs an op declares (an interior weld's cut inside its body)."""
        if not cells:
            return Polygon()
        half = self.process.kerf / 2
        lines = [line for op_id, line in self.severs[sheet]
                 if not self.declares(op_id, sheet) and line.length > half / 2]  # not heal specks
        lines += [line for _, line in self.evaporated[sheet]]
        kerfs = shapely.union_all([line.buffer(half, cap_style="flat") for line in lines]) if lines else Polygon()
        healed = self.healed_zones(sheet)
        if healed:
            kerfs = kerfs.difference(shapely.union_all(healed))
        return shapely.union_all(cells).difference(kerfs)

    def declares(self, op_id: int, sheet: int) -> bool:
        """Whether op ``op_id`` severs ``sheet`` on purpose: only an axle spiral may
        (docs/process.md, Outcome), whatever else an op says of itself."""
        op = self.ran[op_id]
        return sheet in op.declared_severs and is_spiral(op)

    def _cut(self, op: Op, top: int) -> None:
        line = _path(op)
        self.reach[op.id] = range(op.sheet, top + 1)
        for sheet in self.reach[op.id]:
            self.severs[sheet].append((op.id, line))
        low = op.sheet if op.kind == "cut" else op.sheet - 1
        if low < top:
            strips = self._kept("fusion strips", (op,), lambda: [
                _band(_trim(line, _CLEAR), side, _CLEAR, FUSION_WIDTH) for side in SIDES])
            for side, strip in zip(SIDES, strips):
                fusion = Fusion(op, side, low, top, strip)
                self.fusions.append(fusion)
                self._sides[op.id, side].append(fusion)

    def _release(self, op: Op, top: int) -> None:
        # Where the parent cut, the release's own sever merges with the parent's kerf, so
        # it adds no line; the sliver between them evaporates, and with it the parent's
        # fusion on that side. Sheets laid on after the parent's stage it really severs.
        if len(op.points) >= 2:
            line = _path(op)
            for sheet in range(op.sheet, top + 1):
                self.evaporated[sheet].append((op.id, line))
                if sheet not in self.reach[op.parent]:
                    self.severs[sheet].append((op.id, line))
            zone = self._kept("release zone", (op,), lambda: _release_zone(line, self.process.release_offset))
        else:  # no path given: the release runs along the whole parent
            zone = box(-1e9, -1e9, 1e9, 1e9)
        for fusion in self._sides.get((op.parent, op.side), ()):
            fusion.releases.append((op.sheet, zone))

    def _heal(self, op: Op, top: int) -> None:
        # The zone stops half a tolerance short of the heal's ends, the severs are split a
        # whole tolerance short: what lies between the splits is inside, what crosses at
        # the ends is outside.
        zone, caps = self._kept("heal zone", (op,), lambda: _heal_zone(_path(op), op.side, self.process.heal_offset))
        self.severs[op.sheet] = _erase(self.severs[op.sheet], zone, caps)

    def _refusal(self, op: Op, stage: Stage) -> str | None:
        """Why ``op`` cannot run as given (docs/process.md's parameter rules), or None."""
        if op.kind not in KINDS:
            return f"unknown kind {op.kind!r}"
        if op.sheet not in stage.sheets:
            return f"sheet {op.sheet} is not in the stack in stage {stage.index + 1}"
        if op.kind in ("release", "heal") and op.side not in SIDES:
            return f"a {op.kind} needs side 'left' or 'right', not {op.side!r}"
        if op.kind != "release" and len(op.points) < 2:
            return "its path has fewer than two points"
        if op.kind == "weld" and op.sheet < 1:
            return "a weld needs sheet >= 1 (the upper sheet of the welded interface)"
        if op.kind == "heal" and op.sheet != stage.top:
            return (
                f"sheet {op.sheet} is not the top sheet of stage {stage.index + 1}: sheet "
                f"{stage.top} lies on it and takes the defocused heat; heal it in a stage "
                f"where sheet {op.sheet} is on top"
            )
        if op.kind == "release":
            return self._release_refusal(op)
        if op.kind == "heal":
            return self._heal_refusal(op)
        return None

    def _heal_refusal(self, op: Op) -> str | None:
        """A heal needs its sliver (docs/process.md, heal): sheet material on its side, within
        the heal offset, that no release has evaporated. Where a release took it, the heal's
        cut and defocused pass close nothing. The gap must be no wider than the profile's
        ``heal_max_gap``, and the defocused pass keeps ``heal_keepout_below`` from every loose
        part's kerf in the sheets below."""
        d = self.process.heal_offset / 2
        samples = _side_samples(_path(op), op.side, d)
        at = np.array(samples, dtype=object)
        for release_id, line in self.evaporated[op.sheet]:
            if (shapely.distance(line, at) < d - 1e-3).any():
                return (
                    f"its sliver on the {op.side} is gone: release {release_id} evaporated it, so the "
                    f"heal has nothing to bend over the gap; heal from the other side"
                )
        below = lambda: self._below_refusal(op, samples)
        return self._gap_refusal(op) or self._kept(f"keep-out below sheet {op.sheet}", (op,), below)

    def _gap_refusal(self, op: Op) -> str | None:
        """The gap a heal bridges: its cut's kerf, widened by any release kerf that runs beside
        it on the other side (the two kerfs merge into one gap)."""
        p = self.process
        line = _path(op)
        other = "right" if op.side == "left" else "left"
        spacing, reach = 0.1, p.kerf + 1e-3
        stations = None  # worked out once a release comes near
        widest, by, at = p.kerf, None, None
        for release_id, rel in self.evaporated[op.sheet]:
            if not shapely.dwithin(rel, line, reach):
                continue
            # a release whose kerf reaches the cut's kerf, on the side away from the sliver,
            # running beside it for a kerf's length at least (one crossing it widens nothing)
            stations = _stations(line, p.kerf, spacing) if stations is None else stations
            close, gaps, nearest = nearest_within(rel, stations, reach)
            sides = _sides_of(line, nearest)
            beside = [(float(g), stations[k]) for k, g, side in zip(close.tolist(), gaps, sides) if side == other]
            if len(beside) * spacing < 2 * p.kerf:
                continue
            d, m = max(beside, key=lambda t: t[0])
            if p.kerf + d > widest + 1e-6:
                widest, by, at = p.kerf + d, release_id, m
        if by is None or widest <= p.heal_max_gap + 1e-6:
            return None
        return (
            f"near {fmt_point(at.x, at.y)} it would bridge a {widest:.2f} mm gap (its cut's kerf and "
            f"release {by}'s beside it, on its {other}), wider than heal_max_gap, {p.heal_max_gap:g} mm "
            f"(one kerf unless calibrated: the paper's heal closes one cut); measure what a heal bridges "
            f"with `stackcad calibrate heal`, or lay sheet {op.sheet} on in a later stage than the cut"
        )

    def _below_refusal(self, op: Op, samples: list[Point]) -> str | None:
        """The defocused spot heats the sheets below too: it keeps ``heal_keepout_below`` from
        the kerf of every loose part (a body other than the healed one) in them."""
        keep = self.process.heal_keepout_below
        healed_map = self.maps.get(op.sheet)
        healed = {healed_map.label_at(p.x, p.y) for p in samples} if healed_map is not None else set()
        line = _path(op)
        for sheet in sorted((i for i in self.maps if i < op.sheet), reverse=True):
            for region in self.maps[sheet].regions:
                if region.label is None or region.label in healed:
                    continue
                gap = region.polygon.boundary.distance(line)
                if gap < keep - 1e-6:
                    near = _nearest(line, region.polygon.boundary)
                    return (
                        f"its defocused pass near {fmt_point(near.x, near.y)} would come {gap:.2f} mm from the "
                        f"kerf of loose part '{region.label}' in sheet {sheet} below, nearer than "
                        f"heal_keepout_below, {keep:g} mm (an assumption unless calibrated: the heat could weld "
                        f"the part in place); measure it with `stackcad calibrate heal`, move the parts apart "
                        f"there, or lay sheet {op.sheet} on in a later stage than the cut"
                    )
        return None

    def _release_refusal(self, op: Op) -> str | None:
        parent = self.ran.get(op.parent) if op.parent is not None else None
        if parent is None:
            return f"its parent op {op.parent} has not run before it"
        if parent.kind not in ("cut", "weld"):
            return f"its parent op {parent.id} is a {parent.kind}, not a cut or weld"
        lowest = parent.sheet + (1 if parent.kind == "cut" else 0)
        if op.sheet < lowest:
            return f"a release of {parent.kind} {parent.id} needs sheet >= {lowest}"
        if len(op.points) >= 2:
            lies, width, at = self._kept("sliver", (op, parent), lambda: _sliver(op, parent, self.process.kerf))
            if lies is not None and lies != op.side:
                return f"it lies on the {lies} of {parent.kind} {parent.id} but says {op.side}"
            if width > SLIVER_MAX * self.process.kerf:
                return (
                    f"the sliver between it and {parent.kind} {parent.id} is {width:.2f} mm wide near "
                    f"({at[0]:.1f}, {at[1]:.1f}), more than {SLIVER_MAX:g} kerfs: its middle is out of both "
                    f"kerfs' reach and does not evaporate; run the release into that corner"
                )
        return None


def _sliver(release: Op, parent: Op, kerf: float) -> tuple[str | None, float, tuple]:
    """(the side of ``parent`` the release lies on, and ``_widest_gap`` between them)."""
    line = _path(release)
    lies = _side_of(_path(parent), line.interpolate(0.5, normalized=True))
    return (lies, *_widest_gap(line, _path(parent), 4 * kerf, SLIVER_MAX * kerf))


def is_spiral(op: Op) -> bool:
    """Whether an op's path is an axle spiral (docs/process.md): open, turning one way only, in
    smooth steps, at least half a turn, and opening out (the curvature at one end's third at
    most 0.8 of the other's: path order may run it either way). A ring, closed or with a
    gap, turns evenly or at corners."""
    if op.closed or len(op.points) < 8:
        return False
    c = np.asarray(op.points, dtype=float)
    d = np.diff(c, axis=0)
    step = np.hypot(d[:, 0], d[:, 1])
    if (step <= 0).any():
        return False
    heading = np.arctan2(d[:, 1], d[:, 0])
    turn = (np.diff(heading) + np.pi) % (2 * np.pi) - np.pi
    if not (np.all(turn > 0) or np.all(turn < 0)) or np.abs(turn).max() > np.radians(30):
        return False
    if abs(turn.sum()) < np.pi - 1e-6:
        return False
    third = len(turn) // 3
    length = (step[:-1] + step[1:]) / 2
    first = abs(turn[:third].sum()) / length[:third].sum()
    last = abs(turn[-third:].sum()) / length[-third:].sum()
    return min(first, last) <= 0.8 * max(first, last)


def _stations(line: LineString, end: float, spacing: float = 0.5) -> np.ndarray:
    """Points along ``line`` every ``spacing`` mm, none within ``end`` of its ends (an array
    of Points, interpolated at once)."""
    usable = line.length if line.is_closed else line.length - 2 * end
    if usable <= 0:
        return np.array([line.interpolate(0.5, normalized=True)], dtype=object)
    n = max(1, int(usable / spacing))
    start = 0.0 if line.is_closed else end
    return shapely.points(interpolated(line, start + usable * (np.arange(n) + 0.5) / n))


def _nearest(line, p):
    """The point of ``line`` nearest to ``p`` (a point or geometry)."""
    return shapely.ops.nearest_points(line, p)[0]


SLIVER_MAX = 1.5
"""Widest a release's sliver may get, in kerfs, and still evaporate. Up to one kerf the two
kerfs meet everywhere in it; a right angle's mitre leaves the corner's diagonal 1.41 kerfs
long, a speck well under half a kerf between the kerfs, taken to melt with them (an
assumption: no calibration measures it). A sharp inside corner (a pawl's tip, a sawtooth's
root) an offset cannot follow leaves more."""


def _widest_gap(release: LineString, parent: LineString, reach: float, within: float = 0.0, step: float = 0.05):
    """(width, point): the farthest a release gets from its parent, or the parent from the
    release beside it, within ``reach`` (a sharp inside corner an offset cannot follow),
    sampled every ``step``. Gaps up to ``within`` are not measured (a point inside the
    other line's buffer by ``within`` is that near): the width is exact only above it."""
    rel = np.asarray(shapely.segmentize(release, step).coords)
    d = distances_past(rel, parent, within)
    par = np.asarray(shapely.segmentize(parent, step).coords)
    e = distances_past(par, release, within)
    beside = e < reach  # farther, the parent is elsewhere (a partial release, its far side)
    if not release.is_closed:  # past the release's ends the parent goes on alone
        ends = np.asarray(release.coords)[[0, -1]]
        to_end = np.min(np.hypot(*(par[:, None, :] - ends[None]).transpose(2, 0, 1)), axis=1)
        maybe = beside & (e > 0) & (to_end <= e + 1e-9)  # nearest at an end: it may lie past it
        at = np.full(len(par), release.length / 2)
        at[maybe] = shapely.line_locate_point(release, shapely.points(par[maybe]))
        beside &= (at > 1e-6) & (at < release.length - 1e-6)
    e = np.where(beside, e, 0.0)
    i, j = int(np.argmax(d)), int(np.argmax(e))
    return (float(d[i]), tuple(rel[i])) if d[i] >= e[j] else (float(e[j]), tuple(par[j]))


def _erase(severs: list[tuple[int, LineString]], zone: Polygon, caps: list[LineString]):
    """The sever lines left after a heal closes whatever lies inside its zone.

    The lines that reach the zone are noded together (and split where the zone ends), so
    a parallel sever inside the zone goes with the healed one, while a sever that crosses
    the zone keeps every bit outside it.
    """
    lines = np.array([line for _, line in severs], dtype=object)
    near = shapely.intersects(zone, lines) if len(lines) else np.zeros(0, dtype=bool)
    if not near.any():
        return severs
    kept = [sever for sever, hit in zip(severs, near) if not hit]
    tagged = [sever for sever, hit in zip(severs, near) if hit]
    pieces = line_parts(shapely.union_all(list(lines[near]) + caps, grid_size=GRID))
    pieces = pieces[~shapely.covers(zone, pieces)]
    tree = STRtree(lines[near])
    for piece in pieces:
        owners = tree.query(piece.interpolate(0.5, normalized=True), "dwithin", NEAR)
        if len(owners):  # else the piece is a bit of a cap, not a sever
            kept.append((tagged[int(owners.min())][0], piece))
    return kept


def _path(op: Op) -> LineString:
    """An op's path as a LineString (closed paths end where they start)."""
    pts = list(op.points)
    if op.closed and len(pts) >= 3 and pts[0] != pts[-1]:
        pts.append(pts[0])
    return shapely.linestrings(np.asarray(pts, dtype=float)) if len(pts) >= 2 else LineString(pts)


def _trim(line: LineString, d: float) -> LineString:
    """``line`` without ``d`` at each end (closed lines have no ends)."""
    if line.is_closed or line.length <= 2 * d:
        return line
    return substring(line, d, line.length - d)


def _band(line: LineString, side: str, near: float, far: float) -> Polygon:
    """The band between offsets ``near`` and ``far`` to ``side`` of a path, flat at its ends.

    A negative ``near`` reaches across the path.
    """
    if line.is_closed and len(line.coords) >= 4:
        # shapely's single-sided offsets misbehave on closed lines: offset the polygon.
        poly = shapely.make_valid(Polygon(line.coords))
        inward = (side == "left") == Polygon(line.coords).exterior.is_ccw
        sign = -1.0 if inward else 1.0
        return poly.buffer(sign * near).symmetric_difference(poly.buffer(sign * far))
    sign = 1.0 if side == "left" else -1.0
    middle = shapely.offset_curve(line, sign * (near + far) / 2)
    return middle.buffer((far - near) / 2, cap_style="flat")


def _release_zone(line: LineString, offset: float) -> Polygon:
    """Where a release along ``line`` takes its parent's fusion away."""
    # Mitred, so that at a corner the zone still reaches the parent's strip.
    reach = offset + 2 * FUSION_WIDTH
    # round ends: the release melts around its tip too, where the parent turns
    # back to a junction (kerf-offset paths end in a short leg to their junction)
    # (and round too where the line turns back: a mitre folds back on itself at a
    # spur's tip, leaving a notch; at gentler turns the mitre holds the round)
    zone = line.buffer(reach, cap_style="round", join_style="mitre")
    if _turns_back(line):
        zone = shapely.union(zone, line.buffer(reach, cap_style="round", join_style="round"))
    return zone


def _heal_zone(line: LineString, side: str, offset: float) -> tuple[Polygon, list[LineString]]:
    """(zone, end caps) of a heal along ``line``: what it closes (see ``Machine._heal``)."""
    reach = offset + _HEAL_TOL
    zone = _band(_trim(line, _HEAL_TOL / 2), side, -_HEAL_TOL, reach)
    caps = _end_caps(_trim(line, _HEAL_TOL), side, -2 * _HEAL_TOL, reach + _HEAL_TOL)
    return zone, caps


def _end_caps(line: LineString, side: str, near: float, far: float) -> list[LineString]:
    """Segments across ``line`` at its two ends, from offset ``near`` to ``far`` on ``side``."""
    if line.is_closed:
        return []
    sign = 1.0 if side == "left" else -1.0
    c = np.asarray(line.coords)
    caps = []
    for end, travel in ((c[0], c[1] - c[0]), (c[-1], c[-1] - c[-2])):
        left = np.array([-travel[1], travel[0]]) / np.linalg.norm(travel)
        caps.append(LineString([end + sign * near * left, end + sign * far * left]))
    return caps


def _side_of(line: LineString, p: Point) -> str | None:
    """Which side of ``line`` (direction of travel) the point lies on; None on the line."""
    return _sides_of(line, np.array([p], dtype=object))[0]


def _sides_of(line: LineString, points: np.ndarray) -> list[str | None]:
    """``_side_of`` each of ``points`` (an array of Points), asked of GEOS at once."""
    out: list[str | None] = [None] * len(points)
    off = np.flatnonzero(shapely.distance(line, points) >= NEAR)
    if not len(off):
        return out
    if line.is_closed and len(line.coords) >= 4:
        ring = Polygon(line.coords)
        ccw = ring.exterior.is_ccw
        for k, inside in zip(off.tolist(), shapely.contains(ring, points[off]).tolist()):
            out[k] = "left" if inside == ccw else "right"
        return out
    s = shapely.line_locate_point(line, points[off])
    d = min(1e-3, line.length / 2)
    a, b, _ = tangent_stations(line, s, d)
    q = shapely.get_coordinates(points[off])
    cross = (b[:, 0] - a[:, 0]) * (q[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (q[:, 0] - a[:, 0])
    for k, c in zip(off.tolist(), cross.tolist()):
        out[k] = "left" if c > 0 else "right"
    return out


def line_parts(geom) -> np.ndarray:
    """The LineStrings in a shapely result."""
    parts = shapely.get_parts(geom)
    lines = []
    for g in parts:
        if g.geom_type == "LineString" and g.length > 0:
            lines.append(g)
        elif g.geom_type in ("MultiLineString", "GeometryCollection"):
            lines += list(line_parts(g))
    return np.array(lines, dtype=object)


def _side_samples(line: LineString, side: str, d: float, stations: int = 5) -> list[Point]:
    """Points ``d`` to ``side`` of ``line`` at ``stations`` places along it, away from its ends."""
    sign = 1.0 if side == "left" else -1.0
    out = []
    a, b, m = tangent_stations(line, [line.length * (k + 0.5) / stations for k in range(stations)])
    for (ax, ay), (bx, by), (mx, my) in zip(a.tolist(), b.tolist(), m.tolist()):
        tx, ty = bx - ax, by - ay
        norm = float(np.hypot(tx, ty)) or 1.0
        out.append(Point(mx - sign * d * ty / norm, my + sign * d * tx / norm))
    return out


SHARP = 0.0
"""Cosine of the sharpest turn (90 degrees) at which a mitred zone still holds the round one."""


def _turns_back(line: LineString) -> bool:
    """Whether ``line`` turns by more than a right angle at a vertex (its closing one too)."""
    c = shapely.get_coordinates(line)
    d = np.diff(c, axis=0)
    if line.is_closed:  # buffered with a join there too
        d = np.vstack([d, d[:1]])
    d = d[np.hypot(d[:, 0], d[:, 1]) > 0]
    if len(d) < 2:
        return False
    dots = (d[:-1] * d[1:]).sum(axis=1)
    norms = np.hypot(d[:-1, 0], d[:-1, 1]) * np.hypot(d[1:, 0], d[1:, 1])
    return bool((dots < SHARP * norms - 1e-12).any())
