"""The judge: pieces against the design (docs/process.md, Outcome: pieces)."""

from __future__ import annotations

from collections import defaultdict
from itertools import product

import numpy as np
import shapely
from shapely.geometry import LineString, Polygon

from ..errors import fmt_point
from ..process.ops import Op
from .machine import NEAR, TINY, Fusion, Machine
from .outcome import (
    DECLARED_SEVER,
    INVALID_OP,
    SPLIT_BODY,
    STUCK,
    TRAPPED,
    UNWANTED_SEVER,
    Piece,
    Problem,
    label_order,
    name_of,
    names,
    sheets_text,
)
from .pieces import Design, Partition

_STATION = 1.0
"""Spacing (mm) of the samples that look for unwanted severs along a line."""


class Judge:
    """Compares the pieces with the design (docs/process.md, "Outcome: pieces")."""

    def __init__(self, part: Partition, machine: Machine, design: Design):
        self.part, self.machine, self.design = part, machine, design
        self.holding: dict[str, list[Piece]] = defaultdict(list)
        for piece in part.pieces:
            for body in piece.bodies:
                self.holding[body].append(piece)
        self.culprit: dict[int, tuple] = {}  # piece -> first link joining two labels in it
        self.fusions: dict[int, set] = defaultdict(set)  # piece -> (op id, side) of all such links
        for link in part.links:
            a, b = link[0], link[1]
            if part.labels[a] != part.labels[b]:
                self.culprit.setdefault(int(part.piece_of_cell[a]), link)
                self.fusions[int(part.piece_of_cell[a])].add((link[2].op.id, link[2].side))

    def problems(self, kinds: frozenset[str] | None = None) -> list[Problem]:
        """Every problem of the pieces, or only those of ``kinds`` (the rest not looked for)."""
        wanted = lambda kind: kinds is None or kind in kinds
        found = []
        if wanted(SPLIT_BODY):
            for body in self.design.bodies:
                found += self._split(body)
        for piece in self.part.pieces:
            if len(piece.labels) > 1 and wanted(STUCK):
                found.append(self._stuck(piece))
            elif len(piece.labels) <= 1 and piece.is_surplus and wanted(TRAPPED):
                found += self._trapped(piece)
        if wanted(UNWANTED_SEVER) or wanted(DECLARED_SEVER):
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
        what = names(piece.labels)
        sheet, where, how = self._stuck_cause(piece)
        return Problem(
            STUCK, "error", piece.bodies, sheet, where, f"{what} come out stuck together: {how}",
            tuple(sorted(self.fusions.get(piece.index, ()))),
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
        return piece.sheets[0], (x, y), f"in {sheets_text(piece.sheets)} near {fmt_point(x, y)}"

    def _shared_cell(self, c: int) -> tuple[int, tuple[float, float], str]:
        """(sheet, place, sentence) for a cell holding two labels: halfway between their zones."""
        part, sheet = self.part, int(self.part.sheet_of[c])
        first, second = sorted(part.labels[c], key=label_order)[:2]
        zones, labels = self.design.zones[sheet]
        held = [
            part.geoms[c].intersection(shapely.union_all(zones[[l == label for l in labels]]))
            for label in (first, second)
        ]
        p = shapely.shortest_line(*held).interpolate(0.5, normalized=True)
        return sheet, (p.x, p.y), (
            f"nothing severs {name_of(first)} from {name_of(second)} in sheet {sheet} "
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
        # the break goes under the lowest sheet of body material over it, never after the top
        covering = min(
            (s for k in self.part.above[piece.index] if pieces[k].bodies for s in pieces[k].sheets if s > piece.sheets[0]),
            default=piece.sheets[-1] + 1,
        )
        return [
            Problem(
                TRAPPED, "error", bodies, piece.sheets[0], (x, y),
                f"surplus in {sheets_text(piece.sheets)} near {fmt_point(x, y)} is trapped: "
                f"{names(over)} lies above it and {names(under)} below; add a stage break "
                f"after sheet {covering - 1} so it can be taken out before sheet {covering} goes on",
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

        Both sides are sampled about a kerf away from the line, every _STATION along it, and
        right beside it: a line round a design hole narrower than the kerf has the body a
        kerf off on both sides, but the hole right inside it.
        """
        bits = self.design.body_bits(sheet, line)
        mids, (left, right), (beside_left, beside_right), step = _flanks(
            bits, self.machine.process.kerf, across=(None, _BESIDE)
        )
        if not len(mids):
            return None
        m = len(mids)  # the four rows of samples located at once
        labels = self.design.region_labels_at(sheet, np.concatenate([left, right, beside_left, beside_right]))
        on_left, on_right, near_left, near_right = (labels[k * m : (k + 1) * m] for k in range(4))
        same = np.array([
            a == b == c == d and isinstance(a, str) for a, b, c, d in zip(on_left, on_right, near_left, near_right)
        ])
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
        where = f"{names(bodies)} in sheet {sheet} along {g['length']:.1f} mm near {fmt_point(x, y)}"
        if self.machine.declares(op_id, sheet) and not g["splits"]:
            return Problem(
                DECLARED_SEVER, "declared", bodies, sheet, (x, y),
                f"{op.kind} {op.id} cuts {where} on purpose (an axle spiral)",
            )
        # docs/process.md: a crack fails even where the body stays in one piece
        how = "and cuts it apart" if g["splits"] else "and leaves it cracked"
        if sheet in op.declared_severs and not g["splits"]:
            return Problem(
                UNWANTED_SEVER, "error", bodies, sheet, (x, y),
                f"{op.kind} {op.id} severs {where} and leaves it cracked: the job declares that sever on "
                f"purpose, but only an axle spiral may sever its body, and op {op.id} is no spiral (an "
                f"interior ring's cut through a sheet that stays part of the body is a crack); compile the "
                f"model again, which heals it or welds elsewhere",
            )
        return Problem(
            UNWANTED_SEVER, "error", bodies, sheet, (x, y),
            f"{op.kind} {op.id} severs {where} {how}; heal it with sheet {sheet} on top, or cut at "
            f"another depth or stage",
        )


def _separation(main: list[tuple[int, Polygon]], other: list[tuple[int, Polygon]]):
    """(sheet, place, sentence) saying where two pieces of one body come apart."""
    for (s, a), (t, b) in product(main, other):
        if s == t and a.distance(b) < NEAR:
            shared = a.boundary.intersection(b.boundary)
            p = shared.representative_point() if not shared.is_empty else a.representative_point()
            return s, (p.x, p.y), f"it is severed in sheet {s} near {fmt_point(p.x, p.y)}"
    for (s, a), (t, b) in product(main, other):
        if abs(s - t) == 1:
            overlap = a.intersection(b)
            if overlap.area > TINY:
                p = overlap.representative_point()
                lo = min(s, t)
                return lo, (p.x, p.y), (
                    f"sheets {lo} and {lo + 1} are not welded together near {fmt_point(p.x, p.y)}"
                )
    s, b = other[0]
    p = b.representative_point()
    return s, (p.x, p.y), f"its part in sheet {s} near {fmt_point(p.x, p.y)} is on its own"


def _fused_here(part: Partition, a: int, b: int, fusion: Fusion, interface: int):
    """(sheet, place, sentence) for a strip that joins two differently labelled cells."""
    strip = fusion.at(interface)
    p = strip.intersection(part.geoms[a]).intersection(part.geoms[b]).representative_point()
    op = fusion.op

    def what(c: int) -> str:
        return names(sorted(part.labels[c], key=label_order)) or "an offcut"

    return interface, (p.x, p.y), (
        f"{op.kind} {op.id} welds {what(a)} in sheet {interface} to {what(b)} in sheet "
        f"{interface + 1} near {fmt_point(p.x, p.y)} on its {fusion.side} side; release that side"
    )


_BESIDE = 1e-3
"""mm: the distance of the samples right beside a sever line."""


def _flanks(bits: list[LineString], offset: float, across=(None,)):
    """Stations every _STATION along ``bits`` (those at least ``offset`` long): (midpoints,
    per distance in ``across`` (None: ``offset``) the points that far to their left and
    right, the length each station stands for). One pass for every distance: the stations
    are the same."""
    bits = np.array([bit for bit in bits if bit.length >= offset], dtype=object)  # shorter: a clipped corner
    length = shapely.length(bits)
    n = np.maximum(1, np.ceil(length / _STATION)).astype(int)
    of = np.repeat(np.arange(len(bits)), n)  # every bit's stations interpolated at once
    at = (np.arange(n.sum()) - np.repeat(np.cumsum(n) - n, n) + 0.5) * length[of] / n[of]
    line = bits[of]
    before = shapely.line_interpolate_point(line, np.maximum(at - 1e-3, 0))
    after = shapely.line_interpolate_point(line, np.minimum(at + 1e-3, length[of]))
    t = shapely.get_coordinates(after) - shapely.get_coordinates(before)
    t /= np.linalg.norm(t, axis=1, keepdims=True)
    mid = shapely.get_coordinates(shapely.line_interpolate_point(line, at))
    sides = []
    for d in across:
        normal = np.column_stack([-t[:, 1], t[:, 0]]) * (offset if d is None else d)
        sides.append((shapely.points(mid + normal), shapely.points(mid - normal)))
    return (shapely.points(mid), *sides, (length / n)[of])


def invalid_op(op: Op, reason: str, ops: dict[int, Op]) -> Problem:
    path = op.points or (ops[op.parent].points if op.parent in ops else [])
    where = tuple(path[0]) if path else None
    near = f" near {fmt_point(*where)}" if where else ""
    return Problem(
        INVALID_OP, "error", (), op.sheet, where,
        f"{op.kind} {op.id} in sheet {op.sheet}{near} cannot run: {reason}",
    )
