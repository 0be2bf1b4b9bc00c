"""The vector simulator against an independent brute-force raster one.

The raster simulator below knows nothing of simulate.py: it reads docs/process.md's table
straight onto a grid of 0.05 mm cells. Severs block the grid edges along a path; a fusion
links the cells of two sheets that lie within a strip width of the path on its side; a
release drops its parent's links on its side from interface ``m-1`` up; a heal unblocks the
edges along its path in the top sheet. Pieces are flood-filled connected components.

Cases are random axis-aligned rectangles (bodies) and cut/weld/release/heal ops along
rectangle boundaries or grid lines, all on a 1 mm grid so that nothing is finer than the
raster can resolve. Both simulators must put the same design regions together.
"""

from __future__ import annotations

from collections import Counter

import numpy as np
import shapely
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from shapely.geometry import box
from simhelpers import Ops, offset_path, one_stage, sheet

from stackcad.process import DEFAULT_PROCESS
from stackcad.simulate import simulate

SIZE = 16  # mm, square work area
STEP = 0.05  # mm, raster cell
N = round(SIZE / STEP)
KERF = DEFAULT_PROCESS.kerf
STRIP = 0.05  # a fusion reaches this far from its path


# -- the raster simulator ---------------------------------------------------------------


def segments(points, closed):
    """Directed segments of a path."""
    pts = list(points) + ([points[0]] if closed else [])
    return list(zip(pts[:-1], pts[1:]))


class Raster:
    """Sheets as grids of cells with blocked edges, and vertical links between them."""

    def __init__(self, n_sheets: int):
        self.n = n_sheets
        self.cut_x = np.zeros((n_sheets, N, N - 1), bool)  # blocks cell (r, c) | (r, c+1)
        self.cut_y = np.zeros((n_sheets, N - 1, N), bool)  # blocks cell (r, c) | (r+1, c)
        self.welds: list[dict] = []  # one per op side: op, side, cells, interfaces
        centre = (np.arange(N) + 0.5) * STEP
        self.x, self.y = np.meshgrid(centre, centre)  # [row, col]

    def run(self, op, top):
        if op.kind in ("cut", "weld"):
            for s in range(op.sheet, top + 1):
                self.sever(op.points, op.closed, s, True)
            low = op.sheet if op.kind == "cut" else op.sheet - 1
            for side in ("left", "right"):
                cells = self.strip(op.points, op.closed, side)
                self.welds.append(dict(op=op.id, side=side, cells=cells, at=set(range(low, top))))
        elif op.kind == "release":
            for w in self.welds:
                if w["op"] == op.parent and w["side"] == op.side:
                    w["at"] = {i for i in w["at"] if i < op.sheet - 1}
        elif op.kind == "heal":
            self.sever(op.points, op.closed, op.sheet, False)

    def sever(self, points, closed, s, blocked):
        for (x0, y0), (x1, y1) in segments(points, closed):
            if y0 == y1:
                j, (c0, c1) = round(y0 / STEP), sorted((round(x0 / STEP), round(x1 / STEP)))
                if 0 < j < N:
                    self.cut_y[s, j - 1, c0:c1] = blocked
            else:
                i, (r0, r1) = round(x0 / STEP), sorted((round(y0 / STEP), round(y1 / STEP)))
                if 0 < i < N:
                    self.cut_x[s, r0:r1, i - 1] = blocked

    def depth_and_gap(self, x0, y0, x1, y1):
        """How deep each cell centre lies inside the rectangle, and how far outside it."""
        depth = np.minimum.reduce([self.x - x0, x1 - self.x, self.y - y0, y1 - self.y])
        dx = np.maximum(np.maximum(x0 - self.x, self.x - x1), 0)
        dy = np.maximum(np.maximum(y0 - self.y, self.y - y1), 0)
        return depth, np.hypot(dx, dy)

    def strip(self, points, closed, side):
        """Cells within STRIP of the path on ``side``."""
        if closed:  # a rectangle
            xs, ys = [p[0] for p in points], [p[1] for p in points]
            depth, gap = self.depth_and_gap(min(xs), min(ys), max(xs), max(ys))
            if (side == "left") == shapely.is_ccw(shapely.linearrings(points)):
                return (depth > 0) & (depth < STRIP)
            return (gap > 0) & (gap < STRIP)
        (x0, y0), (x1, y1) = points
        length = np.hypot(x1 - x0, y1 - y0)
        tx, ty = (x1 - x0) / length, (y1 - y0) / length
        along = (self.x - x0) * tx + (self.y - y0) * ty
        across = ((self.x - x0) * -ty + (self.y - y0) * tx) * (1 if side == "left" else -1)
        return (0 < along) & (along < length) & (0 < across) & (across < STRIP)

    def components(self) -> np.ndarray:
        """Piece number of every cell, [sheet, row, col]."""
        ids = np.arange(self.n * N * N).reshape(self.n, N, N)
        pairs = [
            (ids[:, :, :-1][~self.cut_x], ids[:, :, 1:][~self.cut_x]),
            (ids[:, :-1, :][~self.cut_y], ids[:, 1:, :][~self.cut_y]),
        ]
        for w in self.welds:
            for i in w["at"]:
                pairs.append((ids[i][w["cells"]], ids[i + 1][w["cells"]]))
        a = np.concatenate([p[0] for p in pairs])
        b = np.concatenate([p[1] for p in pairs])
        graph = coo_matrix((np.ones(len(a)), (a, b)), shape=(ids.size, ids.size))
        return connected_components(graph, directed=False)[1].reshape(self.n, N, N)

    def regions(self, rects) -> np.ndarray:
        """Design region of each cell more than a kerf from every region boundary, else -1."""
        out = np.full((self.n, N, N), -1)
        for s, rs in enumerate(rects):
            free = self.depth_and_gap(0, 0, SIZE, SIZE)[0] > KERF
            for k, r in enumerate(rs):
                depth, gap = self.depth_and_gap(*r)
                out[s][depth > KERF] = k
                free &= gap > KERF
            out[s][free] = len(rs)  # the surplus: one region around the rectangles
        return out


def raster_partition(rects, ops, top) -> Counter:
    raster = Raster(len(rects))
    for op in ops:
        raster.run(op, top)
    comp, region = raster.components(), raster.regions(rects)
    sheet_of = np.broadcast_to(np.arange(len(rects))[:, None, None], comp.shape)
    held = region >= 0
    found: dict[int, set] = {}
    for c, s, k in set(zip(comp[held].tolist(), sheet_of[held].tolist(), region[held].tolist())):
        found.setdefault(c, set()).add((s, k))
    return Counter(frozenset(v) for v in found.values())


# -- the vector simulator, read the same way --------------------------------------------


def vector_partition(maps, outcome) -> Counter:
    zones = {m.index: [r.polygon.buffer(-KERF) for r in m.regions] for m in maps}
    found = Counter()
    for piece in outcome.pieces:
        held = {
            (s, k)
            for s, cell in piece.cells
            for k, zone in enumerate(zones[s])
            if cell.intersection(zone).area > 1e-4
        }
        if held:
            found[frozenset(held)] += 1
    return found


def design(rects, labels):
    maps = [
        sheet(s, *[(labels[s][k], box(*r)) for k, r in enumerate(rs)], width=SIZE, height=SIZE)
        for s, rs in enumerate(rects)
    ]
    assert all(sum(r.is_surplus for r in m.regions) == 1 for m in maps)
    return maps


def check(rects, labels, ops: Ops):
    top = len(rects) - 1
    maps = design(rects, labels)
    outcome = simulate(maps, ops.ops, one_stage(len(rects)))
    # random heals may land on the side a release evaporated (they close nothing), bridge a
    # gap wider than heal_max_gap or heat a loose part below: refused, and left out of both
    refused = [p for p in outcome.problems if p.kind == "invalid op"]
    why = ("sliver", "heal_max_gap", "heal_keepout_below")
    assert all(p.message.startswith("heal ") and any(w in p.message for w in why) for p in refused), outcome.summary()
    dropped = {int(p.message.split()[1]) for p in refused}
    kept = [op for op in ops.ops if op.id not in dropped]
    vector, raster = vector_partition(maps, outcome), raster_partition(rects, kept, top)
    assert vector == raster, (
        f"\nvector {sorted(map(sorted, vector))}\nraster {sorted(map(sorted, raster))}\n{outcome}"
    )


# -- random cases -----------------------------------------------------------------------


def ring(x0, y0, x1, y1, ccw):
    pts = [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]
    return pts if ccw else pts[::-1]


def clear_of(r, others) -> bool:
    grown = box(*r).buffer(1, join_style="mitre")
    return not any(grown.intersects(box(*o)) for o in others)


@st.composite
def layouts(draw):
    """Per sheet, up to three rectangles >= 2 mm, 1 mm clear of each other and the edge."""
    rects, labels = [], []
    for _ in range(draw(st.integers(2, 3))):
        rs: list[tuple] = []
        for _ in range(draw(st.integers(0, 3))):
            x0, y0 = draw(st.integers(1, 12)), draw(st.integers(1, 12))
            x1 = min(x0 + draw(st.integers(2, 7)), SIZE - 1)
            y1 = min(y0 + draw(st.integers(2, 7)), SIZE - 1)
            if x1 - x0 >= 2 and y1 - y0 >= 2 and clear_of((x0, y0, x1, y1), rs):
                rs.append((x0, y0, x1, y1))
        rects.append(rs)
        labels.append([draw(st.sampled_from("ABC")) for _ in rs])
    return rects, labels


@st.composite
def paths(draw, drawn):
    """A design rectangle's outline, any rectangle on the grid, or an open grid segment."""
    choice = draw(st.sampled_from(["design", "rect", "segment"] if drawn else ["rect", "segment"]))
    if choice == "design":
        return ring(*draw(st.sampled_from(drawn)), draw(st.booleans())), True
    if choice == "rect":
        x0, y0 = draw(st.integers(0, 13)), draw(st.integers(0, 13))
        x1, y1 = x0 + draw(st.integers(1, SIZE - x0)), y0 + draw(st.integers(1, SIZE - y0))
        return ring(x0, y0, x1, y1, draw(st.booleans())), True
    a = draw(st.integers(0, SIZE - 1))
    b = draw(st.integers(a + 1, SIZE))
    a, b = (a, b) if draw(st.booleans()) else (b, a)
    at = draw(st.integers(1, SIZE - 1))
    return ([(a, at), (b, at)] if draw(st.booleans()) else [(at, a), (at, b)]), False


@st.composite
def jobs(draw):
    """A layout and up to seven valid ops over it, in one stage."""
    rects, labels = draw(layouts())
    top = len(rects) - 1
    ops = Ops()
    drawn = [r for rs in rects for r in rs]
    side = st.sampled_from(["left", "right"])
    for _ in range(draw(st.integers(1, 7))):
        kind = draw(st.sampled_from(["cut", "cut", "weld", "weld", "release", "heal"]))
        parents = [o for o in ops.ops if o.kind in ("cut", "weld")]
        if kind in ("cut", "weld"):
            points, closed = draw(paths(drawn))
            ops.add(kind, draw(st.integers(0 if kind == "cut" else 1, top)), points, closed)
        elif kind == "release" and parents:
            parent = draw(st.sampled_from(parents))
            lowest = parent.sheet + (1 if parent.kind == "cut" else 0)
            if lowest <= top:
                s = draw(side)
                pts = offset_path(parent.points, parent.closed, s, DEFAULT_PROCESS.release_offset)
                ops.add("release", draw(st.integers(lowest, top)), pts, parent.closed, s, parent.id)
        elif kind == "heal" and parents:
            parent = draw(st.sampled_from(parents))
            edge = draw(st.sampled_from(segments(parent.points, parent.closed)))
            ops.add("heal", top, list(edge), False, draw(side))
    return rects, labels, ops


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(jobs())
def test_vector_and_raster_agree(job):
    check(*job)


# -- a few fixed cases, so a failure has a plain reading ----------------------------------


def test_pyramid_agrees():
    rects, labels = [[(4, 4, 12, 12)], [(6, 6, 10, 10)]], [["p"], ["p"]]
    ops = Ops()
    base = ops.cut(0, ring(4, 4, 12, 12, True))
    ops.release(base, "left", 1)
    weld = ops.weld(1, ring(6, 6, 10, 10, True))
    ops.release(weld, "right", 1)
    check(rects, labels, ops)


def test_heal_and_crossing_agree():
    rects, labels = [[(2, 2, 14, 14)], [(2, 2, 14, 14)]], [["h"], ["h"]]
    ops = Ops()
    ops.cut(0, ring(2, 2, 14, 14, True))
    ops.cut(0, [(0, 8), (16, 8)], False)
    ops.cut(1, [(8, 0), (8, 16)], False)
    ops.heal(1, [(2, 8), (14, 8)], "left", closed=False)
    check(rects, labels, ops)
