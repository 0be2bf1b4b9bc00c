"""The process model, executed: which pieces come out of the machine.

``simulate`` runs a job's operations over the sheets' region maps under the rules of
PROCESS.md and compares what comes out with the design. It shares no reasoning with the
planner, only the rules:

- A cut or weld leaves a *sever line* in every sheet it goes through. Lines have no width:
  the kerf is already accounted for by the cut path's offset into the surplus. A sheet's
  material falls into *cells*, the faces of its sever lines; a dangling open sever cuts
  nothing out.
- A fusion is a thin *strip* next to its path on one side at one interface. It joins the
  cells of the two sheets whose parts inside the strip overlap. A release takes its
  parent's strips away on its side, from interface ``m-1`` up.
- A heal erases the sever lines of its sheet (the top one) inside its zone.
- Pieces are the connected components of cells joined by strips. Between stages the user
  lifts out every surplus piece that nothing lies on; its material is void from then on.

Where PROCESS.md leaves room, these are the readings:

- A release's ``side`` is the side of its *parent's* path (PROCESS.md: "offset to side of
  the parent's path"); a release path that lies on the other side is an invalid op. A
  release without a path releases the whole parent on that side; one with a path only
  along that path, so partial releases work. In sheets the parent never went through
  (laid on in a later stage) a release is a real cut and severs.
- A heal erases a sever only where the sever, noded with all others, lies wholly inside
  the heal zone: parallel severs within the heal offset go, a crossing sever keeps all
  but its bit between the healed line and a parallel one.
- A cell evaporates when what lies more than half the release offset from its edges is
  mere specks (a 0.2 mm sliver ring keeps ~1e-3 mm² at its outer corners).
- An unwanted sever is an error, not a warning, where it cuts the body apart.
"""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass, field
from itertools import product

import numpy as np
import shapely
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from shapely import STRtree
from shapely.geometry import LineString, Point, Polygon, box
from shapely.ops import substring

from .errors import fmt_point
from .ops import KINDS, Op, Stage
from .process import DEFAULT_PROCESS, Process
from .sheetmap import SheetMap

SPLIT_BODY = "split body"
STUCK = "stuck"
TRAPPED = "trapped surplus"
UNWANTED_SEVER = "unwanted sever"
INVALID_OP = "invalid op"
PROBLEM_KINDS = (SPLIT_BODY, STUCK, TRAPPED, UNWANTED_SEVER, INVALID_OP)

SIDES = ("left", "right")

FUSION_WIDTH = 0.05
"""Width of a fusion strip: the melt zone beside a path, well under a kerf."""
_CLEAR = 0.005
"""A strip keeps this far from its own path and ends, so that a cell across the path, or
past its end, can only touch the strip, never overlap it."""
_HEAL_TOL = 1e-3
"""A heal zone reaches this far across its path (to take in the healed sever itself) and
stops this short of its ends (so that a sever crossing there is not taken in)."""
_TINY = 1e-4
"""Area (mm²) below which an overlap is rounding noise, not material."""
_CORE = 1e-3
"""Shapes overlap where one reaches this deep into the other (see _Partition)."""
_GRID = 1e-6
"""Sever lines are noded on this grid, so that coincident paths of two ops merge exactly."""
_NEAR = 1e-5
"""Distance within which a noded line piece is taken to lie on an original sever."""
_STATION = 1.0
"""Spacing (mm) of the samples that look for unwanted severs along a line."""


# -- results --------------------------------------------------------------------------


@dataclass
class Piece:
    """One rigid piece that comes out of the machine: connected cells of one or more sheets."""

    index: int
    labels: tuple[str | None, ...]
    """Body names it holds (sorted), then ``None`` if it holds surplus. Material of no
    label at all (offcuts narrower than two kerfs) counts as surplus."""
    cells: list[tuple[int, Polygon]]
    """(sheet, polygon) of each cell, in the work-plane frame."""

    @property
    def bodies(self) -> tuple[str, ...]:
        return tuple(label for label in self.labels if label is not None)

    @property
    def is_surplus(self) -> bool:
        return not self.bodies

    @property
    def sheets(self) -> tuple[int, ...]:
        return tuple(sorted({sheet for sheet, _ in self.cells}))

    @property
    def area(self) -> float:
        """Material area summed over its sheets (mm²)."""
        return sum(poly.area for _, poly in self.cells)

    @property
    def location(self) -> tuple[float, float]:
        """A point inside its largest cell."""
        _, poly = max(self.cells, key=lambda cell: cell[1].area)
        p = poly.representative_point()
        return (p.x, p.y)

    def describe(self) -> str:
        what = " + ".join(_name(label) for label in self.labels)
        return f"{what} in {_sheets_text(self.sheets)} near {fmt_point(*self.location)}"


@dataclass(frozen=True)
class Problem:
    """One way the outcome differs from the design."""

    kind: str
    """One of PROBLEM_KINDS."""
    severity: str
    """"error" (the job fails) or "warning" (the job passes, a body is weakened)."""
    bodies: tuple[str, ...]
    sheet: int | None
    location: tuple[float, float] | None
    message: str

    def __str__(self) -> str:
        return f"{self.severity}: {self.message}"


@dataclass
class Outcome:
    """What comes out of the machine, compared with the design."""

    pieces: list[Piece]
    problems: list[Problem]
    removed: list[tuple[int, str]] = field(default_factory=list)
    """(stage index, description) of each surplus piece lifted out after that stage."""

    @property
    def ok(self) -> bool:
        """Every body is one clean piece, no surplus is stuck or trapped, every op ran."""
        return not self.errors

    @property
    def errors(self) -> list[Problem]:
        return [p for p in self.problems if p.severity == "error"]

    @property
    def warnings(self) -> list[Problem]:
        return [p for p in self.problems if p.severity == "warning"]

    def pieces_of(self, body: str) -> list[Piece]:
        return [p for p in self.pieces if body in p.bodies]

    def piece_of(self, body: str) -> Piece:
        """The piece that holds ``body``; LookupError unless exactly one does."""
        found = self.pieces_of(body)
        if len(found) != 1:
            raise LookupError(f"body {body!r} is in {len(found)} pieces, not one")
        return found[0]

    def summary(self) -> str:
        """What comes out, piece by piece, then what was removed and what is wrong."""
        if self.ok:
            head = f"OK: {len(self.pieces)} pieces come out"
        else:
            head = f"FAILS: {len(self.errors)} error(s)"
        if self.warnings:
            head += f", {len(self.warnings)} warning(s)"
        lines = [head]
        lines += [f"  piece {p.index}: {p.describe()}, {p.area:.1f} mm²" for p in self.pieces]
        lines += [f"  removed after stage {stage}: {what}" for stage, what in self.removed]
        lines += [f"  {p.severity} ({p.kind}): {p.message}" for p in self.problems]
        return "\n".join(lines)

    def __str__(self) -> str:
        return self.summary()


# -- entry point ----------------------------------------------------------------------


def simulate(
    sheet_maps: list[SheetMap],
    ops: list[Op],
    stages: list[Stage],
    process: Process = DEFAULT_PROCESS,
) -> Outcome:
    """Run ``ops`` stage by stage over the sheets and judge the pieces that come out."""
    stages = sorted(stages, key=lambda s: s.index) or [Stage(0, [m.index for m in sheet_maps])]
    machine = _Machine(sheet_maps, process)
    design = _Design(sheet_maps, process.kerf)
    removed: list[tuple[int, str]] = []
    known = {s.index for s in stages}
    by_id = {op.id: op for op in ops}
    problems = [
        _invalid(op, "its stage does not exist", by_id)
        for op in ops if op.stage not in known
    ]
    for n, stage in enumerate(stages):
        for op in (op for op in ops if op.stage == stage.index):
            reason = machine.run(op, stage)
            if reason:
                problems.append(_invalid(op, reason, by_id))
        if n < len(stages) - 1:
            part = _Partition(machine, design, stage.sheets)
            for piece in part.liftable():
                machine.lift(piece)
                removed.append((stage.index, piece.describe()))
    part = _Partition(machine, design, stages[-1].sheets)
    problems += _Judge(part, machine, design).problems()
    return Outcome(part.pieces, problems, removed)


# -- the machine: what the laser does to the stack ------------------------------------


@dataclass
class _Fusion:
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
            self._left[which] = None if strip.area <= _TINY else strip
        return self._left[which]


class _Machine:
    """The stack while the laser runs: sever lines per sheet, fusions, lifted-out void."""

    def __init__(self, sheet_maps: list[SheetMap], process: Process):
        self.maps = {m.index: m for m in sheet_maps}
        self.process = process
        self.severs: dict[int, list[tuple[int, LineString]]] = defaultdict(list)
        self.fusions: list[_Fusion] = []
        self.void: dict[int, list[Polygon]] = defaultdict(list)
        self.ran: dict[int, Op] = {}
        self.reach: dict[int, range] = {}  # sheets each cut or weld went through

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

    def _cut(self, op: Op, top: int) -> None:
        line = _path(op)
        self.reach[op.id] = range(op.sheet, top + 1)
        for sheet in self.reach[op.id]:
            self.severs[sheet].append((op.id, line))
        low = op.sheet if op.kind == "cut" else op.sheet - 1
        if low < top:
            strip_path = _trim(line, _CLEAR)
            for side in SIDES:
                strip = _band(strip_path, side, _CLEAR, FUSION_WIDTH)
                self.fusions.append(_Fusion(op, side, low, top, strip))

    def _release(self, op: Op, top: int) -> None:
        # Where the parent cut, the release's own sever merges with the parent's kerf, so
        # it adds no line; the sliver between them evaporates, and with it the parent's
        # fusion on that side. Sheets laid on after the parent's stage it really severs.
        if len(op.points) >= 2:
            line = _path(op)
            for sheet in range(op.sheet, top + 1):
                if sheet not in self.reach[op.parent]:
                    self.severs[sheet].append((op.id, line))
            # Mitred, so that at a corner the zone still reaches the parent's strip.
            reach = self.process.release_offset + 2 * FUSION_WIDTH
            # round ends: the release melts around its tip too, where the parent turns
            # back to a junction (kerf-offset paths end in a short leg to their junction)
            zone = line.buffer(reach, cap_style="round", join_style="mitre")
        else:  # no path given: the release runs along the whole parent
            zone = box(-1e9, -1e9, 1e9, 1e9)
        for fusion in self.fusions:
            if fusion.op.id == op.parent and fusion.side == op.side:
                fusion.releases.append((op.sheet, zone))

    def _heal(self, op: Op, top: int) -> None:
        # The zone stops half a tolerance short of the heal's ends, the severs are split a
        # whole tolerance short: what lies between the splits is inside, what crosses at
        # the ends is outside.
        line = _path(op)
        reach = self.process.heal_offset + _HEAL_TOL
        zone = _band(_trim(line, _HEAL_TOL / 2), op.side, -_HEAL_TOL, reach)
        caps = _end_caps(_trim(line, _HEAL_TOL), op.side, -2 * _HEAL_TOL, reach + _HEAL_TOL)
        self.severs[op.sheet] = _erase(self.severs[op.sheet], zone, caps)

    def _refusal(self, op: Op, stage: Stage) -> str | None:
        """Why ``op`` cannot run as given (PROCESS.md's parameter rules), or None."""
        if op.kind not in KINDS:
            return f"unknown kind {op.kind!r}"
        if op.sheet not in stage.sheets:
            return f"sheet {op.sheet} is not in the stack in stage {stage.index}"
        if op.kind in ("release", "heal") and op.side not in SIDES:
            return f"a {op.kind} needs side 'left' or 'right', not {op.side!r}"
        if op.kind != "release" and len(op.points) < 2:
            return "its path has fewer than two points"
        if op.kind == "weld" and op.sheet < 1:
            return "a weld needs sheet >= 1 (the upper sheet of the welded interface)"
        if op.kind == "heal" and op.sheet != stage.top:
            return (
                f"sheet {op.sheet} is not the top sheet of stage {stage.index}: sheet "
                f"{stage.top} lies on it and takes the defocused heat; heal it in a stage "
                f"where sheet {op.sheet} is on top"
            )
        if op.kind == "release":
            return self._release_refusal(op)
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
            lies = _side_of(_path(parent), _path(op).interpolate(0.5, normalized=True))
            if lies is not None and lies != op.side:
                return f"it lies on the {lies} of {parent.kind} {parent.id} but says {op.side}"
        return None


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
    pieces = _line_parts(shapely.union_all(list(lines[near]) + caps, grid_size=_GRID))
    pieces = pieces[~shapely.covers(zone, pieces)]
    tree = STRtree(lines[near])
    for piece in pieces:
        owners = tree.query(piece.interpolate(0.5, normalized=True), "dwithin", _NEAR)
        if len(owners):  # else the piece is a bit of a cap, not a sever
            kept.append((tagged[int(owners.min())][0], piece))
    return kept


# -- the design, as the judge reads it ------------------------------------------------


class _Design:
    """The sheet maps, with each label's zone: its regions shrunk by about a kerf.

    PROCESS.md judges labels away from the design's boundaries: kerf compensation leaves a
    half-kerf sliver of surplus on every part by design.
    """

    def __init__(self, sheet_maps: list[SheetMap], kerf: float):
        self.maps = {m.index: m for m in sheet_maps}
        self.zones: dict[int, tuple[np.ndarray, list]] = {}
        for m in sheet_maps:
            zones = [(_zone(r.polygon, kerf), r.label) for r in m.regions]
            zones = [(z, label) for z, label in zones if not z.is_empty]
            shapes = _prepared(np.array([z for z, _ in zones], dtype=object))
            self.zones[m.index] = (shapes, [label for _, label in zones])
        self.bodies = sorted({r.label for m in sheet_maps for r in m.regions} - {None})
        self._trees: dict[int, STRtree] = {}

    def labels_of(self, sheet: int, cores: np.ndarray) -> list[frozenset]:
        """The labels each cell (given by its core) holds: the zones it meets.

        A cell meeting several labels is rare and damning (it is stuck), so each of those
        is confirmed by the area they share, in case a core only touches a zone.
        """
        zones, labels = self.zones[sheet]
        found: list[dict] = [defaultdict(list) for _ in cores]
        if len(zones) and len(cores):
            ci, zi = STRtree(zones).query(cores)
            real = _intersect(cores[ci], zones[zi])
            for c, z in zip(ci[real], zi[real]):
                found[c][labels[z]].append(z)
        return [frozenset(_confirmed(cores[c], held, zones)) for c, held in enumerate(found)]

    def region_labels_at(self, sheet: int, points: np.ndarray) -> list:
        """The design label strictly inside a region at each point (_NOWHERE on a boundary)."""
        regions = self.maps[sheet].regions
        out: list = [_NOWHERE] * len(points)
        if len(points) and regions:
            pi, ri = self._regions(sheet).query(points, predicate="within")
            for p, r in zip(pi, ri):
                out[p] = regions[r].label
        return out

    def body_bits(self, sheet: int, line: LineString) -> list[LineString]:
        """The bits of ``line`` inside or along the body regions of ``sheet``."""
        regions = self.maps[sheet].regions
        bits = []
        for r in self._regions(sheet).query(line, predicate="intersects"):
            if regions[r].label is not None:
                bits += list(_line_parts(line.intersection(regions[r].polygon)))
        return bits

    def _regions(self, sheet: int) -> STRtree:
        if sheet not in self._trees:
            self._trees[sheet] = STRtree([r.polygon for r in self.maps[sheet].regions])
        return self._trees[sheet]


def _confirmed(core: Polygon, held: dict, zones: np.ndarray):
    """The labels of ``held`` (label -> zone indices) that share real area with ``core``."""
    if len(held) < 2:
        return held.keys()
    area = {label: sum(core.intersection(zones[z]).area for z in zs) for label, zs in held.items()}
    return [label for label in held if area[label] > _TINY]


def _zone(poly: Polygon, kerf: float):
    # A region thinner than two kerfs is judged closer to its edges rather than not at all.
    for inset in (kerf, kerf / 4):
        zone = poly.buffer(-inset)
        if zone.area > _TINY:
            return zone
    return Polygon()


_NOWHERE = object()


# -- the partition: cells and pieces --------------------------------------------------


class _Partition:
    """Cells of the sheets present, the strips that join them, and the pieces they form.

    Two shapes *overlap* where one meets the other's core, the cell shrunk by _CORE:
    rounding slivers left by noding never reach a core, and a strip that runs along the
    far side of a sever only touches the cell there.
    """

    def __init__(self, machine: _Machine, design: _Design, sheets: list[int]):
        self.machine, self.design, self.sheets = machine, design, sorted(sheets)
        sheet_of, geoms = [], []
        for s in self.sheets:
            cells = _sheet_cells(machine, s)
            sheet_of += [s] * len(cells)
            geoms += list(cells)
        self.sheet_of = np.array(sheet_of, dtype=int)
        self.geoms = np.array(geoms, dtype=object)
        self.cores = _prepared(shapely.buffer(self.geoms, -_CORE))
        self.trees = {s: self._tree(s) for s in self.sheets}
        self.labels: list[frozenset] = [frozenset()] * len(self.geoms)
        for s in self.sheets:
            idx = self.trees[s][1]
            for c, held in zip(idx, design.labels_of(s, self.cores[idx])):
                self.labels[c] = held
        self.links = self._links()
        self.pieces, self.piece_of_cell = self._pieces()
        self.above, self.below = self._stacking()

    def _tree(self, sheet: int) -> tuple[STRtree, np.ndarray]:
        idx = np.flatnonzero(self.sheet_of == sheet)
        return STRtree(self.cores[idx]), idx

    def cells_under(self, geoms: np.ndarray, sheet: int) -> tuple[np.ndarray, np.ndarray]:
        """(geom index, cell index) for every overlap of ``geoms`` with the cells of ``sheet``."""
        tree, idx = self.trees[sheet]
        gi, ci = tree.query(geoms)
        real = _intersect(geoms[gi], self.cores[idx[ci]])
        return gi[real], idx[ci[real]]

    def piece_at(self, sheet: int, points: np.ndarray) -> np.ndarray:
        """Index of the piece whose cell contains each point, -1 where there is none."""
        tree, idx = self.trees[sheet]
        out = np.full(len(points), -1)
        pi, ci = tree.query(points, predicate="within")
        out[pi] = self.piece_of_cell[idx[ci]]
        return out

    def cells_of(self, piece: Piece) -> np.ndarray:
        return np.flatnonzero(self.piece_of_cell == piece.index)

    def _links(self) -> list[tuple[int, int, _Fusion, int]]:
        """(lower cell, upper cell, fusion, interface) for each join a strip makes."""
        links = []
        present = set(self.sheets)
        for i in self.sheets:
            if i + 1 not in present:
                continue
            live = [(f, f.at(i)) for f in self.machine.fusions]
            live = [(f, strip) for f, strip in live if strip is not None]
            strips = _prepared(np.array([strip for _, strip in live], dtype=object))
            below = _by_first(self.cells_under(strips, i))
            above = _by_first(self.cells_under(strips, i + 1))
            for k in below.keys() & above.keys():
                pairs = _overlapping(strips[k], below[k], above[k], self.geoms)
                links += [(a, b, live[k][0], i) for a, b in pairs]
        return links

    def _pieces(self) -> tuple[list[Piece], np.ndarray]:
        """Connected components of the cells under the links, as Pieces in a stable order."""
        n = len(self.geoms)
        a = np.array([link[0] for link in self.links], dtype=int)
        b = np.array([link[1] for link in self.links], dtype=int)
        graph = coo_matrix((np.ones(len(a)), (a, b)), shape=(n, n))
        _, comp = connected_components(graph, directed=False)
        order = np.argsort(comp, kind="stable")
        members = np.split(order, np.flatnonzero(np.diff(comp[order])) + 1) if n else []
        found = [(self._piece(cells), cells) for cells in members]
        found.sort(key=lambda pc: _piece_key(pc[0]))
        piece_of_cell = np.empty(n, dtype=int)
        for index, (piece, cells) in enumerate(found):
            piece.index = index
            piece_of_cell[cells] = index
        return [piece for piece, _ in found], piece_of_cell

    def _piece(self, cells: np.ndarray) -> Piece:
        held = set().union(*(self.labels[c] for c in cells))
        bodies = sorted(label for label in held if label is not None)
        surplus = None in held or not bodies
        labels = tuple(bodies) + ((None,) if surplus else ())
        return Piece(-1, labels, [(int(self.sheet_of[c]), self.geoms[c]) for c in cells])

    def _stacking(self) -> tuple[dict[int, set[int]], dict[int, set[int]]]:
        """For each surplus piece, the other pieces with material above it and below it."""
        surplus = np.array([self.pieces[k].is_surplus for k in self.piece_of_cell], dtype=bool)
        above: dict[int, set[int]] = {p.index: set() for p in self.pieces if p.is_surplus}
        below: dict[int, set[int]] = {p.index: set() for p in self.pieces if p.is_surplus}
        for s, t in ((s, t) for s in self.sheets for t in self.sheets if s < t):
            low, high = self.trees[s][1], self.trees[t][1]
            li, hi = self.trees[t][0].query(self.cores[low])
            li, hi = low[li], high[hi]
            wanted = surplus[li] | surplus[hi]
            li, hi = li[wanted], hi[wanted]
            real = _intersect(self.cores[li], self.cores[hi])
            for a, b in zip(self.piece_of_cell[li[real]], self.piece_of_cell[hi[real]]):
                a, b = int(a), int(b)
                if a != b and a in above:
                    above[a].add(b)
                if a != b and b in below:
                    below[b].add(a)
        return above, below

    def liftable(self) -> list[Piece]:
        """Surplus pieces the user can lift out, top down, until nothing more comes free."""
        left = {p.index for p in self.pieces}
        lifted: list[Piece] = []
        while True:
            free = [self.pieces[k] for k in self.above if k in left and not (self.above[k] & left)]
            if not free:
                return lifted
            lifted += free
            left -= {p.index for p in free}


def _prepared(geoms: np.ndarray) -> np.ndarray:
    shapely.prepare(geoms)
    return geoms


def _intersect(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Element-wise ``a[i]`` intersects ``b[i]``, the smaller tested against the larger.

    Prepared geometry makes the test cheap when the prepared one is the large one: a
    frame of surplus with hundreds of holes against a small cell.
    """
    if not len(a):
        return np.zeros(0, dtype=bool)
    swap = shapely.get_num_coordinates(a) < shapely.get_num_coordinates(b)
    return shapely.intersects(np.where(swap, b, a), np.where(swap, a, b))


def _sheet_cells(machine: _Machine, sheet: int) -> np.ndarray:
    """Material cells of a sheet: faces of its sever lines, less void, less evaporated slivers."""
    area = machine.maps[sheet].work_area
    lines = np.array([line for _, line in machine.severs[sheet]], dtype=object)
    lines = np.append(shapely.intersection(lines, area), area.boundary)
    noded = shapely.union_all(lines, grid_size=_GRID)
    faces = shapely.get_parts(shapely.polygonize(_line_parts(noded)))
    if machine.void[sheet]:
        faces = _minus(faces, machine.void[sheet])
    keep = [not _evaporated(f, machine.process.release_offset) for f in faces]
    return faces[np.array(keep, dtype=bool)] if len(faces) else faces


def _minus(faces: np.ndarray, void: list[Polygon]) -> np.ndarray:
    """``faces`` with the lifted-out material taken away."""
    tree = STRtree(void)
    out = []
    for face in faces:
        hit = tree.query(face, predicate="intersects")
        rest = face.difference(shapely.union_all([void[i] for i in hit])) if len(hit) else face
        out += [g for g in shapely.get_parts(rest) if g.geom_type == "Polygon"]
    return np.array(out, dtype=object)


def _evaporated(cell: Polygon, release_offset: float) -> bool:
    """A cell narrower than the release offset evaporates (PROCESS.md, "Outcome: pieces").

    Its core, what lies more than half the offset (and a little) from its edges, is empty
    or mere specks: outer corners of a sliver ring keep a core of ~1e-3 mm².
    """
    r = 0.525 * release_offset
    if cell.area > 4 * r * cell.length:  # too much area for a sliver: spare the buffer
        return False
    return cell.buffer(-r).area < r * r


def _by_first(hits: tuple[np.ndarray, np.ndarray]) -> dict[int, list[int]]:
    """Group (geom, cell) hits by geom."""
    grouped: dict[int, list[int]] = defaultdict(list)
    for g, c in zip(*hits):
        grouped[int(g)].append(int(c))
    return grouped


def _overlapping(strip: Polygon, below: list[int], above: list[int], geoms: np.ndarray):
    """Pairs of cells (lower, upper) whose parts inside ``strip`` overlap."""
    if len(below) == 1 and len(above) == 1:  # the common case: one cell each side
        return [(below[0], above[0])]
    box_ = strip.bounds
    inside = {c: strip.intersection(shapely.clip_by_rect(geoms[c], *box_)) for c in below + above}
    return [
        (a, b) for a, b in product(below, above) if inside[a].intersection(inside[b]).area > _TINY
    ]


def _piece_key(piece: Piece):
    x, y = piece.location
    return (piece.is_surplus, piece.bodies, piece.sheets, round(y, 6), round(x, 6))


# -- the judge: pieces against the design ---------------------------------------------


class _Judge:
    """Compares the pieces with the design (PROCESS.md, "Outcome: pieces")."""

    def __init__(self, part: _Partition, machine: _Machine, design: _Design):
        self.part, self.machine, self.design = part, machine, design
        self.holding: dict[str, list[Piece]] = defaultdict(list)
        for piece in part.pieces:
            for body in piece.bodies:
                self.holding[body].append(piece)
        self.culprit: dict[int, tuple] = {}  # piece -> first link joining two labels in it
        for link in part.links:
            a, b = link[0], link[1]
            if part.labels[a] != part.labels[b]:
                self.culprit.setdefault(int(part.piece_of_cell[a]), link)

    def problems(self) -> list[Problem]:
        found = []
        for body in self.design.bodies:
            found += self._split(body)
        for piece in self.part.pieces:
            if len(piece.labels) > 1:
                found.append(self._stuck(piece))
            elif piece.is_surplus:
                found += self._trapped(piece)
        for sheet in self.part.sheets:
            found += self._unwanted_severs(sheet)
        return found

    # split body
    def _split(self, body: str) -> list[Problem]:
        pieces = self.holding[body]
        if len(pieces) == 1:
            return []
        if not pieces:
            sheet, poly = self._design_region(body)
            where = poly.representative_point()
            return [
                Problem(
                    SPLIT_BODY, "error", (body,), sheet, (where.x, where.y),
                    f"body {body!r} does not come out: none of its material in sheet {sheet} "
                    f"near {fmt_point(where.x, where.y)} survives",
                )
            ]
        cells = [self._body_cells(p, body) for p in pieces]
        order = sorted(range(len(pieces)), key=lambda k: -sum(g.area for _, g in cells[k]))
        sheet, where, how = _separation(cells[order[0]], cells[order[1]])
        return [
            Problem(
                SPLIT_BODY, "error", (body,), sheet, where,
                f"body {body!r} falls into {len(pieces)} pieces: {how}",
            )
        ]

    def _body_cells(self, piece: Piece, body: str) -> list[tuple[int, Polygon]]:
        part = self.part
        cells = [c for c in part.cells_of(piece) if body in part.labels[c]]
        return [(int(part.sheet_of[c]), part.geoms[c]) for c in cells]

    def _design_region(self, body: str) -> tuple[int, Polygon]:
        maps = self.machine.maps.values()
        found = [(m.index, r.polygon) for m in maps for r in m.regions if r.label == body]
        return max(found, key=lambda f: f[1].area)

    # stuck
    def _stuck(self, piece: Piece) -> Problem:
        what = _names(piece.labels)
        sheet, where, how = self._stuck_cause(piece)
        return Problem(
            STUCK, "error", piece.bodies, sheet, where, f"{what} come out stuck together: {how}"
        )

    def _stuck_cause(self, piece: Piece) -> tuple[int, tuple[float, float], str]:
        """Where two labels meet in the piece: a cell holding both, or a strip joining them."""
        part = self.part
        for c in part.cells_of(piece):
            if len(part.labels[c]) > 1:
                return self._shared_cell(int(c))
        if piece.index in self.culprit:
            return _fused_here(part, *self.culprit[piece.index])
        x, y = piece.location
        return piece.sheets[0], (x, y), f"in {_sheets_text(piece.sheets)} near {fmt_point(x, y)}"

    def _shared_cell(self, c: int) -> tuple[int, tuple[float, float], str]:
        """(sheet, place, sentence) for a cell holding two labels: halfway between their zones."""
        part, sheet = self.part, int(self.part.sheet_of[c])
        first, second = sorted(part.labels[c], key=_label_order)[:2]
        zones, labels = self.design.zones[sheet]
        held = [
            part.geoms[c].intersection(shapely.union_all(zones[[l == label for l in labels]]))
            for label in (first, second)
        ]
        p = shapely.shortest_line(*held).interpolate(0.5, normalized=True)
        return sheet, (p.x, p.y), (
            f"nothing severs {_name(first)} from {_name(second)} in sheet {sheet} "
            f"near {fmt_point(p.x, p.y)}"
        )

    # trapped surplus
    def _trapped(self, piece: Piece) -> list[Problem]:
        pieces = self.part.pieces
        over = sorted({b for k in self.part.above[piece.index] for b in pieces[k].bodies})
        under = sorted({b for k in self.part.below[piece.index] for b in pieces[k].bodies})
        if not (over and under):
            return []
        x, y = piece.location
        bodies = tuple(sorted(set(over) | set(under)))
        return [
            Problem(
                TRAPPED, "error", bodies, piece.sheets[0], (x, y),
                f"surplus in {_sheets_text(piece.sheets)} near {fmt_point(x, y)} is trapped: "
                f"{_names(over)} lies above it and {_names(under)} below; add a stage break "
                f"after sheet {piece.sheets[-1]} so it can be taken out",
            )
        ]

    # unwanted severs
    def _unwanted_severs(self, sheet: int) -> list[Problem]:
        """Sever lines with one body on both sides in the design: one problem per op."""
        found: dict[int, dict] = {}
        for op_id, line in self.machine.severs[sheet]:
            hit = self._sever_through_body(sheet, line)
            if hit is None:
                continue
            g = found.setdefault(op_id, dict(bodies=set(), length=0.0, at=hit[2], splits=False))
            g["bodies"] |= hit[0]
            g["length"] += hit[1]
            g["splits"] |= hit[3]
        return [self._sever_problem(sheet, op_id, g) for op_id, g in found.items()]

    def _sever_through_body(self, sheet: int, line: LineString):
        """(bodies, length, place, cuts apart) where ``line`` has one body on both sides, or None.

        Both sides are sampled about a kerf away from the line, every _STATION along it.
        """
        bits = self.design.body_bits(sheet, line)
        mids, left, right, step = _flanks(bits, self.machine.process.kerf)
        if not len(mids):
            return None
        on_left = self.design.region_labels_at(sheet, left)
        on_right = self.design.region_labels_at(sheet, right)
        same = np.array([a == b and isinstance(a, str) for a, b in zip(on_left, on_right)])
        if not same.any():
            return None
        piece_l, piece_r = (self.part.piece_at(sheet, pts[same]) for pts in (left, right))
        apart = bool(((piece_l != piece_r) & (piece_l >= 0) & (piece_r >= 0)).any())
        bodies = {label for label, s in zip(on_left, same) if s}
        middle = mids[same][same.sum() // 2]
        return bodies, float(step[same].sum()), (middle.x, middle.y), apart

    def _sever_problem(self, sheet: int, op_id: int, g: dict) -> Problem:
        op = self.machine.ran[op_id]
        bodies = tuple(sorted(g["bodies"]))
        x, y = g["at"]
        apart = " and cuts it apart" if g["splits"] else ""
        return Problem(
            UNWANTED_SEVER, "error" if g["splits"] else "warning", bodies, sheet, (x, y),
            f"{op.kind} {op.id} severs {_names(bodies)} in sheet {sheet} along "
            f"{g['length']:.1f} mm near {fmt_point(x, y)}{apart}; heal it with sheet {sheet} "
            f"on top, or cut at another depth or stage",
        )


def _separation(main: list[tuple[int, Polygon]], other: list[tuple[int, Polygon]]):
    """(sheet, place, sentence) saying where two pieces of one body come apart."""
    for (s, a), (t, b) in product(main, other):
        if s == t and a.distance(b) < _NEAR:
            shared = a.boundary.intersection(b.boundary)
            p = shared.representative_point() if not shared.is_empty else a.representative_point()
            return s, (p.x, p.y), f"it is severed in sheet {s} near {fmt_point(p.x, p.y)}"
    for (s, a), (t, b) in product(main, other):
        if abs(s - t) == 1:
            overlap = a.intersection(b)
            if overlap.area > _TINY:
                p = overlap.representative_point()
                lo = min(s, t)
                return lo, (p.x, p.y), (
                    f"sheets {lo} and {lo + 1} are not welded together near {fmt_point(p.x, p.y)}"
                )
    s, b = other[0]
    p = b.representative_point()
    return s, (p.x, p.y), f"its part in sheet {s} near {fmt_point(p.x, p.y)} is on its own"


def _fused_here(part: _Partition, a: int, b: int, fusion: _Fusion, interface: int):
    """(sheet, place, sentence) for a strip that joins two differently labelled cells."""
    strip = fusion.at(interface)
    p = strip.intersection(part.geoms[a]).intersection(part.geoms[b]).representative_point()
    op = fusion.op

    def what(c: int) -> str:
        return _names(sorted(part.labels[c], key=_label_order)) or "an offcut"

    return interface, (p.x, p.y), (
        f"{op.kind} {op.id} welds {what(a)} in sheet {interface} to {what(b)} in sheet "
        f"{interface + 1} near {fmt_point(p.x, p.y)} on its {fusion.side} side; release that side"
    )


# -- geometry helpers -----------------------------------------------------------------


def _path(op: Op) -> LineString:
    """An op's path as a LineString (closed paths end where they start)."""
    pts = list(op.points)
    if op.closed and len(pts) >= 3 and pts[0] != pts[-1]:
        pts.append(pts[0])
    return LineString(pts)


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
    if line.distance(p) < _NEAR:
        return None
    if line.is_closed and len(line.coords) >= 4:
        ring = Polygon(line.coords)
        inside = ring.contains(p)
        return "left" if inside == ring.exterior.is_ccw else "right"
    s = line.project(p)
    d = min(1e-3, line.length / 2)
    a = line.interpolate(max(s - d, 0.0))
    b = line.interpolate(min(s + d, line.length))
    cross = (b.x - a.x) * (p.y - a.y) - (b.y - a.y) * (p.x - a.x)
    return "left" if cross > 0 else "right"


def _flanks(bits: list[LineString], offset: float):
    """Stations every _STATION along ``bits``: (midpoints, the points ``offset`` to their
    left and right, the length each station stands for)."""
    mids, left, right, step = [], [], [], []
    for bit in bits:
        if bit.length < offset:  # a corner clipped, or a crossing: no sever along a body
            continue
        n = max(1, int(np.ceil(bit.length / _STATION)))
        at = (np.arange(n) + 0.5) * bit.length / n
        before = shapely.line_interpolate_point(bit, np.maximum(at - 1e-3, 0))
        after = shapely.line_interpolate_point(bit, np.minimum(at + 1e-3, bit.length))
        t = shapely.get_coordinates(after) - shapely.get_coordinates(before)
        t /= np.linalg.norm(t, axis=1, keepdims=True)
        normal = np.column_stack([-t[:, 1], t[:, 0]]) * offset
        mid = shapely.get_coordinates(shapely.line_interpolate_point(bit, at))
        mids += list(shapely.points(mid))
        left += list(shapely.points(mid + normal))
        right += list(shapely.points(mid - normal))
        step += [bit.length / n] * n
    return (np.array(mids, dtype=object), np.array(left, dtype=object),
            np.array(right, dtype=object), np.array(step))


def _line_parts(geom) -> np.ndarray:
    """The LineStrings in a shapely result."""
    parts = shapely.get_parts(geom)
    lines = []
    for g in parts:
        if g.geom_type == "LineString" and g.length > 0:
            lines.append(g)
        elif g.geom_type in ("MultiLineString", "GeometryCollection"):
            lines += list(_line_parts(g))
    return np.array(lines, dtype=object)


def _label_order(label: str | None):
    return (label is None, label or "")


def _name(label: str | None) -> str:
    return "surplus" if label is None else f"body {label!r}"


def _names(labels, most: int = 3) -> str:
    """"body 'a' and surplus", "body 'a', body 'b', body 'c' and 4 more"."""
    names = [_name(label) for label in labels]
    if len(names) > most:
        names = names[:most] + [f"{len(names) - most} more"]
    return ", ".join(names[:-1]) + " and " + names[-1] if len(names) > 1 else "".join(names)


def _sheets_text(sheets) -> str:
    sheets = sorted(sheets)
    if len(sheets) == 1:
        return f"sheet {sheets[0]}"
    if sheets == list(range(sheets[0], sheets[-1] + 1)):
        return f"sheets {sheets[0]}-{sheets[-1]}"
    return "sheets " + ", ".join(map(str, sheets))


def _invalid(op: Op, reason: str, ops: dict[int, Op]) -> Problem:
    path = op.points or (ops[op.parent].points if op.parent in ops else [])
    where = tuple(path[0]) if path else None
    near = f" near {fmt_point(*where)}" if where else ""
    return Problem(
        INVALID_OP, "error", (), op.sheet, where,
        f"{op.kind} {op.id} in sheet {op.sheet}{near} cannot run: {reason}",
    )
