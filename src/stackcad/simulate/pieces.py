"""Cells and pieces: the sheets' material after the severs, joined by the fusions that remain."""

from __future__ import annotations

from collections import defaultdict
from itertools import product

import numpy as np
import shapely
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from shapely import STRtree
from shapely.geometry import LineString, Polygon

from ..model.sheetmap import SheetMap
from .machine import GRID, TINY, Fusion, Machine, line_parts
from .outcome import Piece

_CORE = 1e-3
"""Shapes overlap where one reaches this deep into the other (see Partition)."""


class Design:
    """The sheet maps, with each label's zone: its regions shrunk by about a kerf.

    docs/process.md judges labels away from the design's boundaries: kerf compensation leaves a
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
            if sheet not in self._trees:
                self._trees[sheet] = STRtree(zones)
            ci, zi = self._trees[sheet].query(cores)
            real = _intersect(cores[ci], zones[zi])
            for c, z in zip(ci[real], zi[real]):
                found[c][labels[z]].append(z)
        return [frozenset(_confirmed(cores[c], held, zones)) for c, held in enumerate(found)]

    def region_labels_at(self, sheet: int, points: np.ndarray) -> list:
        """The design label strictly inside a region at each point (_NOWHERE on a boundary)."""
        regions = self.maps[sheet].regions
        out: list = [_NOWHERE] * len(points)
        if len(points) and regions:
            index = self.maps[sheet].region_index  # prepared regions: a point costs O(log n) in the surplus
            pi, ri = index.tree.query(points)
            inside = shapely.contains(index.prepared[ri], points[pi])
            for p, r in zip(pi[inside], ri[inside]):
                out[p] = regions[r].label
        return out

    def body_bits(self, sheet: int, line: LineString) -> list[LineString]:
        """The bits of ``line`` inside or along the body regions of ``sheet``."""
        regions = self.maps[sheet].regions
        index = self.maps[sheet].region_index
        bits = []
        for r in index.tree.query(line):
            if regions[r].label is not None and index.prepared[r].intersects(line):
                bits += list(line_parts(line.intersection(regions[r].polygon)))
        return bits


def _confirmed(core: Polygon, held: dict, zones: np.ndarray):
    """The labels of ``held`` (label -> zone indices) that share real area with ``core``."""
    if len(held) < 2:
        return held.keys()
    area = {label: sum(core.intersection(zones[z]).area for z in zs) for label, zs in held.items()}
    return [label for label in held if area[label] > TINY]


def _zone(poly: Polygon, kerf: float):
    # A region thinner than two kerfs is judged closer to its edges rather than not at all.
    for inset in (kerf, kerf / 4):
        zone = poly.buffer(-inset)
        if zone.area > TINY:
            return zone
    return Polygon()


_NOWHERE = object()


class Partition:
    """Cells of the sheets present, the strips that join them, and the pieces they form.

    Two shapes *overlap* where one meets the other's core, the cell shrunk by _CORE:
    rounding slivers left by noding never reach a core, and a strip that runs along the
    far side of a sever only touches the cell there.
    """

    def __init__(self, machine: Machine, design: Design, sheets: list[int]):
        self.machine, self.design, self.sheets = machine, design, sorted(sheets)
        sheet_of, geoms, cores, self.labels = [], [], [], []
        for s in self.sheets:
            # a sheet's cells, their cores and labels follow from its severs and void alone
            key = ("sheet cells", s, tuple(shapely.to_wkb([line for _, line in machine.severs[s]]).tolist()),
                   tuple(shapely.to_wkb(machine.void[s]).tolist()) if machine.void[s] else ())
            cells, core, held = machine.kept(key, lambda s=s: _cells_of(machine, design, s))
            sheet_of += [s] * len(cells)
            geoms += list(cells)
            cores += list(core)
            self.labels += held
        self.sheet_of = np.array(sheet_of, dtype=int)
        self.geoms = np.array(geoms, dtype=object)
        self.cores = np.array(cores, dtype=object)
        self.trees = {s: self._tree(s) for s in self.sheets}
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

    def _links(self) -> list[tuple[int, int, Fusion, int]]:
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


def _cells_of(machine: Machine, design: Design, sheet: int) -> tuple[np.ndarray, np.ndarray, list[frozenset]]:
    """(cells, their cores, prepared, and the labels each holds) of ``sheet`` as the machine left it."""
    cells = _sheet_cells(machine, sheet)
    cores = _prepared(shapely.buffer(cells, -_CORE))
    return cells, cores, design.labels_of(sheet, cores)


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


def _sheet_cells(machine: Machine, sheet: int) -> np.ndarray:
    """Material cells of a sheet: faces of its sever lines, less void, less evaporated slivers."""
    area = machine.maps[sheet].work_area
    lines = np.array([line for _, line in machine.severs[sheet]], dtype=object)
    lines = np.append(shapely.intersection(lines, area), area.boundary)
    noded = shapely.union_all(lines, grid_size=GRID)
    faces = shapely.get_parts(shapely.polygonize(line_parts(noded)))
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
    """A cell narrower than the release offset evaporates (docs/process.md, "Outcome: pieces").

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
        (a, b) for a, b in product(below, above) if inside[a].intersection(inside[b]).area > TINY
    ]


def _piece_key(piece: Piece):
    x, y = piece.location
    return (piece.is_surplus, piece.bodies, piece.sheets, round(y, 6), round(x, 6))
