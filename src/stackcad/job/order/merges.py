"""Doubled cuts: where two paths of one pen run along the same piece, one gives it up (step 1
of the order package docstring)."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Sequence

import numpy as np

from ...process.ops import Op, rounded
from ..pens import PASS_KINDS
from .precedence import TOL, Point

if TYPE_CHECKING:
    from ..pens import PenSet


MERGED_KINDS = ("cut", "weld", "release", "heal-defocus")
"""Pen kinds whose toolpaths are their ops' points, so ops can give up doubled pieces (a
heal's offset cut follows its points, so the heal-defocus pen speaks for both passes)."""


@dataclass(frozen=True)
class Merge:
    """Op ``op`` no longer cuts ``length`` mm that op ``kept`` cuts in the same pen."""

    op: int
    kept: int
    length: float


def merge_overlaps(ops: list[Op], sets: list["PenSet"]) -> tuple[list[Op], list[Merge], list[Merge]]:
    """Ops without doubled cuts inside one pen; what was merged; what stays doubled (by
    the ids given: an op that splits keeps its id for its first piece).

    An op that gives up the middle of its path becomes several ops (the first keeps its
    id, the others take new ids right after it); one that gives up all of it goes.
    """
    children = {op.parent for op in ops if op.parent is not None}
    released = {op.parent for op in ops if op.kind == "release" and op.parent is not None}
    by_id = {op.id: op for op in ops}
    removed: dict[int, dict[int, list[tuple[float, float]]]] = {}  # op -> segment -> mm intervals
    kept_by: dict[int, int] = {}  # op -> the op it first gives a piece up to
    doubled: dict[tuple[int, int], float] = {}
    for pen_set in sets:
        for pen in pen_set.pens:
            if pen.kind not in MERGED_KINDS:
                continue
            for later, earlier, same_way in _overlaps([(t.op, t.points, t.closed) for t in pen.paths]):
                alike = _alike(pen.kind, by_id[later[0]], by_id[earlier[0]], same_way)
                # the later copy goes, unless releases depend on it; then the earlier one
                for (x, segment, lo, hi), (k, *_) in ((later, earlier), (earlier, later)):
                    if alike and x not in children and k not in released:
                        removed.setdefault(x, {}).setdefault(segment, []).append((lo, hi))
                        kept_by.setdefault(x, k)
                        break
                else:
                    x, k, length = later[0], earlier[0], later[3] - later[2]
                    doubled[x, k] = doubled.get((x, k), 0.0) + length
    out: list[Op] = []
    next_id = max((op.id for op in ops), default=-1) + 1
    for op in ops:
        if op.id not in removed:
            out.append(op)
            continue
        for n, piece in enumerate(cut_out(op.points, op.closed, removed[op.id])):
            if n:
                op_id, next_id = next_id, next_id + 1
            else:
                op_id = op.id
            pts = rounded(piece)
            out.append(dataclasses.replace(op, id=op_id, points=pts, closed=False))
    merged = [Merge(x, kept_by[x], sum(hi - lo for r in removed[x].values() for lo, hi in _union(r))) for x in sorted(removed)]
    return out, merged, _merges(doubled)


def _alike(kind: str, a: Op, b: Op, same_way: bool) -> bool:
    """Do two ops of one pen do the same where they overlap? Cuts and welds do; releases of
    one parent on one side do (each takes away its own parent's fusion); heals do when they
    close the same side of the gap (sides are relative to each op's direction)."""
    if kind == "release":
        return a.parent == b.parent and a.side == b.side
    if kind == "heal-defocus":
        return (a.side == b.side) == same_way
    return True


def _merges(found: dict[tuple[int, int], float]) -> list[Merge]:
    return [Merge(x, k, length) for (x, k), length in sorted(found.items())]


def _union(intervals: list[tuple[float, float]]) -> list[tuple[float, float]]:
    """Overlapping intervals joined, in order."""
    out: list[tuple[float, float]] = []
    for lo, hi in sorted(intervals):
        if out and lo <= out[-1][1]:
            out[-1] = (out[-1][0], max(out[-1][1], hi))
        else:
            out.append((lo, hi))
    return out


def doubled_cuts(sets: list["PenSet"], kinds: Sequence[str] = PASS_KINDS) -> list[Merge]:
    """Every piece of path that one pen (of ``kinds``) runs twice: the check behind
    ``merge_overlaps``. Each is listed as the later op giving it up to the earlier."""
    found: dict[tuple[int, int], float] = {}
    for pen_set in sets:
        for pen in pen_set.pens:
            if pen.kind not in kinds:
                continue
            for (x, _, lo, hi), (k, *_), _ in _overlaps([(t.op, t.points, t.closed) for t in pen.paths]):
                found[x, k] = found.get((x, k), 0.0) + hi - lo
    return _merges(found)


def _overlaps(paths: list[tuple[int, Sequence[Point], bool]]):
    """Collinear overlaps between the straight pieces of ``paths`` (op id, points, closed),
    a path with itself included.

    Yields one pair per overlap, the piece later in run order first, each as
    ``(op, segment, lo, hi)`` (the overlap is ``lo..hi`` mm from the start of segment
    ``segment`` of op ``op``), and whether the two pieces run the same way.
    """
    import shapely

    a, b, owner, index = [], [], [], []
    for rank, (op, pts, closed) in enumerate(paths):
        p = np.asarray(pts, dtype=float).reshape(-1, 2)
        q = np.vstack([p[1:], p[:1]]) if closed else p[1:]
        a.append(p[: len(q)])
        b.append(q)
        owner += [rank] * len(q)
        index += range(len(q))
    if not owner:
        return
    a, b = np.concatenate(a), np.concatenate(b)
    # candidates by the segments' boxes alone, grown by TOL: a collinear overlap longer than
    # TOL lies within TOL of both segments, so ``_shared`` finds every pair GEOS's ``dwithin``
    # finds, without a distance per pair (most pairs are adjacent pieces of one path, meeting
    # at a vertex), nor a geometry per segment (boxes are made faster than lines)
    lo, hi = np.minimum(a, b) - TOL, np.maximum(a, b) + TOL
    boxes = shapely.box(lo[:, 0], lo[:, 1], hi[:, 0], hi[:, 1])
    s, t = shapely.STRtree(boxes).query(boxes)
    s, t = s[s < t], t[s < t]  # t is later in run order
    lo_s, hi_s = _shared(a[s], b[s], a[t], b[t])
    hit = hi_s - lo_s > TOL
    s, t, lo_s, hi_s = s[hit], t[hit], lo_s[hit], hi_s[hit]
    lo_t, hi_t = _shared(a[t], b[t], a[s], b[s])
    same_way = np.einsum("ij,ij->i", b[s] - a[s], b[t] - a[t]) > 0
    for i, j, li, hi, lj, hj, same in zip(s, t, lo_s, hi_s, lo_t, hi_t, same_way):
        yield (
            (paths[owner[j]][0], index[j], float(lj), float(hj)),
            (paths[owner[i]][0], index[i], float(li), float(hi)),
            bool(same),
        )


def _shared(a: np.ndarray, b: np.ndarray, c: np.ndarray, d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Where segments ``c-d`` lie along segments ``a-b``, collinear: ``lo..hi`` in mm from
    ``a`` (``hi <= lo`` where they do not overlap or are not collinear)."""
    u = b - a
    length = np.hypot(u[:, 0], u[:, 1])
    unit = u / np.where(length > 0, length, 1.0)[:, None]

    def along(p):
        r = p - a
        return r[:, 0] * unit[:, 0] + r[:, 1] * unit[:, 1], np.abs(r[:, 0] * unit[:, 1] - r[:, 1] * unit[:, 0])

    tc, dc = along(c)
    td, dd = along(d)
    lo = np.maximum(0.0, np.minimum(tc, td))
    hi = np.minimum(length, np.maximum(tc, td))
    on_line = (dc < TOL) & (dd < TOL) & (length > TOL)
    return lo, np.where(on_line, hi, lo)


def cut_out(points: Sequence[Point], closed: bool, removed: dict[int, list[tuple[float, float]]]) -> list[list[Point]]:
    """The pieces of a path left after taking out ``removed`` (segment -> mm intervals)."""
    pts = [tuple(map(float, p)) for p in points]
    if closed:
        pts.append(pts[0])
    pieces: list[list[Point]] = []
    current: list[Point] = []
    for k, (p, q) in enumerate(zip(pts, pts[1:])):
        length = math.dist(p, q)

        def at(t: float) -> Point:
            f = t / length if length > 0 else 0.0
            return (p[0] + f * (q[0] - p[0]), p[1] + f * (q[1] - p[1]))

        t = 0.0
        for lo, hi in _union(removed.get(k, [])):
            if lo > t + TOL:
                current = current or [at(t)]
                current.append(at(lo))
            if len(current) > 1:
                pieces.append(current)
            current, t = [], hi
        if length - t > TOL:
            current = current or [at(t)]
            current.append(q)
    if len(current) > 1:
        pieces.append(current)
    if closed and len(pieces) > 1 and pieces[0][0] == pts[0] and pieces[-1][-1] == pts[0]:
        pieces[0] = pieces.pop() + pieces[0][1:]  # the ring's start was kept: join across it
    return [piece for piece in pieces if sum(math.dist(u, v) for u, v in zip(piece, piece[1:])) > TOL]
