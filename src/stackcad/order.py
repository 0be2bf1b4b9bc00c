"""Path order within pens: less travel and no doubled cuts, under the same process.

The pen order is the process's (``stackcad.pens``: cuts and welds deepest first, releases
after their parents, heal cuts after everything else, defocused passes last) and stays as
it is. ``order_ops`` chooses, inside every pen, which path runs when, where each closed
path starts and which way each open path runs:

1. Doubled cuts (``merge_overlaps``): where two paths of one pen (one kind, one depth) run
   along the same straight piece, or one path runs back over itself, one of them gives it
   up. The one that gives it up has no releases or heals of its own and the one that
   keeps it has no releases, so every sever and fusion stays where it was (a release
   takes away its parent's fusion only, so the kept fusion must not be released less).
   Releases merge only with releases of the same parent and side, heals only with heals
   that close the same side of the gap.
2. Precedence (``enclosures``): PROCESS.md cuts inner contours before the contour that
   encloses them, within one setting. A contour is any ring of the pen's linework (a
   closed path, or open paths that meet): polygonising the pen's paths gives faces, and
   every ring bounding a face (outside or hole) or a group of faces encloses the paths
   inside it, which run before every path along the ring. The rings are nested or apart,
   never crossing, so this is acyclic.
3. Greedy nearest neighbour from where the previous pen of the set ended (the origin for
   the first), over a k-d tree of every entry (any vertex of a closed path, either end of
   an open one), taking only paths whose inner contours are done (vpype's ``linesort``).
4. Local search: 2-opt (run a stretch of paths backwards) and Or-opt (move one to three
   paths elsewhere, either way round) under the precedence, over each path's nearest
   neighbours; then the best entries for the sequence by dynamic programming; repeated
   while it gains. The planner's own order (changed only where the precedence needs it)
   is improved the same way, and the shorter wins.
5. The job's time as ``stackcad.timing`` estimates it (every pen set from the origin) is
   compared with the planner's order (merged too): if it got worse, the planner's order
   stays. What was saved and merged is logged and returned.

Sides. Reversing an open path swaps its left and right. A heal's side is its own (the side
of its offset cut), so a reversed heal swaps its side. A release's side is its parent's
(PROCESS.md: "offset to side of the parent's path"), so a reversed cut or weld swaps the
side of its releases, while a release path itself may run either way. A closed path keeps
its direction and only starts at another vertex. A heal's two passes (offset cut, then
defocused pass) come from one op, so they share one order: the heal-cut pen decides it.
"""

from __future__ import annotations

import dataclasses
import heapq
import logging
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Sequence

import numpy as np

from .ops import Op
from .pens import PASS_KINDS

if TYPE_CHECKING:
    from .job import Job
    from .pens import PenSet

log = logging.getLogger(__name__)

TOL = 1e-5
"""mm: points closer than this coincide; overlaps shorter than this are not doubled cuts."""
NEIGHBOURS = 8
"""Paths each path considers as new neighbours in the local search."""
SMALL = 12
"""Pens of up to this many paths consider every path a neighbour."""
ROUNDS = 4
"""Local search and entry choice alternate at most this many times per pen."""
_MERGED = ("cut", "weld", "release", "heal-defocus")
"""Pen kinds whose toolpaths are their ops' points, so ops can give up doubled pieces (a
heal's offset cut follows its points, so the heal-defocus pen speaks for both passes)."""
Point = tuple[float, float]


@dataclass(frozen=True)
class Merge:
    """Op ``op`` no longer cuts ``length`` mm that op ``kept`` cuts in the same pen."""

    op: int
    kept: int
    length: float


@dataclass(frozen=True)
class Ordering:
    """What ``order_ops`` did.

    Attributes:
        ops: the job's ops in their new order (new Op objects; the job is not changed).
        travel_before: mm of travel in the planner's order.
        travel_after: mm of travel in the new order (equal when the planner's order stayed).
        merged: doubled cuts given up.
        doubled: doubled cuts kept because both copies are needed: releases depend on
            them, they release different parents, or they heal a gap from either side.
    """

    ops: list[Op]
    travel_before: float
    travel_after: float
    merged: tuple[Merge, ...] = ()
    doubled: tuple[Merge, ...] = ()

    def to_dict(self) -> dict:
        """The ``extras["order"]`` entry of job.json."""
        return {
            "travel_before_mm": round(self.travel_before, 1),
            "travel_after_mm": round(self.travel_after, 1),
            "merged": [{"op": m.op, "kept": m.kept, "mm": round(m.length, 4)} for m in self.merged],
            "doubled": [{"op": m.op, "kept": m.kept, "mm": round(m.length, 4)} for m in self.doubled],
        }


def optimise(job: "Job") -> "Job":
    """Order ``job``'s paths and merge its doubled cuts in place (see the module docstring);
    record what was done in ``job.extras["order"]`` and the time estimate on the job's
    machine in ``job.extras["time"]``. A job the pens cannot express stays as it is."""
    from .errors import StackError
    from .timing import job_time

    try:
        result = order_ops(job)
    except StackError as e:  # e.g. a pen faster than the machine: export will say so
        log.warning("paths not ordered: %s", e)
        return job
    job.ops = result.ops
    job.extras = {**job.extras, "order": result.to_dict(), "time": job_time(job).to_dict()}
    return job


def order_ops(job: "Job", machine=None, material=None) -> Ordering:
    """The ops of ``job`` with doubled cuts merged and paths ordered inside every pen.

    ``machine`` and ``material`` (profiles, names or paths; default: the job's) decide the
    pens and where pen sets start; the order holds on any machine.

    Raises:
        StackError: the pens cannot express the job (see ``stackcad.pens.pen_plan``).
    """
    from .profiles import as_machine
    from .timing import run_time, travel_mm

    machine = as_machine(machine, job.machine)

    def plan(ops: list[Op]) -> list["PenSet"]:
        return dataclasses.replace(job, ops=ops).pen_plan(machine, material)

    def measure(ops: list[Op]) -> tuple[float, float]:
        times = [run_time(s, machine, bound=False) for s in plan(ops)]
        return sum(t.seconds for t in times), sum(t.travel_mm for t in times)

    sets = plan(job.ops)
    before = sum(travel_mm(s) for s in sets)
    merged_ops, merged, doubled = merge_overlaps(job.ops, sets)
    merged_sets = plan(merged_ops) if merged else sets
    if merged:  # what stays doubled, by the ids it now has
        doubled = doubled_cuts(merged_sets, _MERGED)
    ordered, planned = _order(merged_ops, merged_sets)  # planned: the planner's order, grouped by pen
    (t_ordered, after), (t_planned, travel_planned) = measure(ordered), measure(planned)
    if t_ordered > t_planned + 1e-9:
        ordered, after = planned, travel_planned
        log.info("path order: kept the planner's order (%.0f mm of travel)", after)
    else:
        saved = 100 * (before - after) / before if before > 0 else 0.0
        log.info("path order: travel %.0f mm -> %.0f mm (%.0f %% less)", before, after, saved)
    if merged:
        log.info("merged %d doubled cuts (%.3f mm cut once instead of twice)", len(merged), sum(m.length for m in merged))
    return Ordering(ordered, before, after, tuple(merged), tuple(doubled))


# -- doubled cuts ----------------------------------------------------------------------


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
            if pen.kind not in _MERGED:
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
        for n, piece in enumerate(_cut_out(op.points, op.closed, removed[op.id])):
            if n:
                op_id, next_id = next_id, next_id + 1
            else:
                op_id = op.id
            pts = [(round(x, 6), round(y, 6)) for x, y in piece]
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
    tree = shapely.STRtree(shapely.linestrings(np.stack([a, b], axis=1)))
    s, t = tree.query(tree.geometries, predicate="dwithin", distance=TOL)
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


def _cut_out(points: Sequence[Point], closed: bool, removed: dict[int, list[tuple[float, float]]]) -> list[list[Point]]:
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


# -- precedence ------------------------------------------------------------------------


def enclosures(paths: Sequence[tuple[Sequence[Point], bool]]) -> list[tuple[int, int]]:
    """``(inner, outer)`` index pairs of one pen's paths: ``inner`` lies inside a contour that
    ``outer`` is part of, so it runs first (see the module docstring)."""
    import shapely
    from shapely.geometry import LineString, Polygon

    lines = np.array(
        [LineString(list(p) + ([p[0]] if closed else [])) for p, closed in paths], dtype=object
    )
    if len(lines) < 2:
        return []
    faces = [f for f in shapely.get_parts(shapely.polygonize(shapely.get_parts(shapely.union_all(lines)))) if f.area > TOL]
    if not faces:
        return []
    rings = [f.exterior for f in faces] + [h for f in faces for h in f.interiors]
    rings += [g.exterior for g in shapely.get_parts(shapely.union_all(faces))]
    seen, pairs = set(), set()
    tree = shapely.STRtree(lines)
    for ring in rings:
        key = shapely.normalize(Polygon(ring)).wkb
        if key in seen:
            continue
        seen.add(key)
        fill = Polygon(ring)
        near = tree.query(fill, predicate="intersects")
        if len(near) < 2:
            continue
        along = shapely.length(shapely.intersection(lines[near], ring.buffer(TOL))) > 10 * TOL
        inside = shapely.covers(fill.buffer(TOL), lines[near]) & ~along
        pairs.update((int(i), int(o)) for i in near[inside] for o in near[along])
    return sorted(pairs)


def violations(job: "Job", machine=None, material=None) -> list[str]:
    """Where ``job.ops`` breaks PROCESS.md's order rules; empty when it keeps them all.

    Checked: every release after its parent; every heal after every cut, weld and release
    of its stage (so after every sever it can close); cuts and welds of a stage deepest
    first; inside each pen, inner contours before the contours enclosing them.
    """
    at = {op.id: n for n, op in enumerate(job.ops)}
    by_id = {op.id: op for op in job.ops}
    top = {s.index: s.top for s in job.stages}
    thickness = {m.index: m.thickness for m in job.sheet_maps}
    out = []
    for op in job.ops:
        if op.kind == "release" and (op.parent not in at or at[op.parent] > at[op.id]):
            out.append(f"release {op.id} runs before its parent {op.parent}")
    for stage in job.stages:
        ops = job.ops_in(stage.index)
        last_heal = max((at[o.id] for o in ops if o.kind != "heal"), default=-1)
        out += [f"heal {o.id} runs before op {job.ops[last_heal].id}" for o in ops if o.kind == "heal" and at[o.id] < last_heal]
        depths = []
        for o in ops:
            if o.kind in ("cut", "weld"):
                d = sum(thickness[i] for i in range(o.sheet, top[stage.index] + 1))
                d += job.process.weld_depth * thickness[o.sheet - 1] if o.kind == "weld" else 0.0
                if depths and d > depths[-1][1] + 1e-9:
                    out.append(f"{o.kind} {o.id} ({d:g} mm deep) runs after {depths[-1][0]} ({depths[-1][1]:g} mm)")
                depths.append((o.id, d))
    for pen_set in job.pen_plan(machine, material):
        for pen in pen_set.pens:
            ids = list(dict.fromkeys(t.op for t in pen.paths))
            for i, o in enclosures([(by_id[k].points, by_id[k].closed) for k in ids]):
                if at[ids[i]] > at[ids[o]]:
                    out.append(f"op {ids[i]} runs after op {ids[o]}, whose contour encloses it ({pen.label})")
    return out


# -- ordering --------------------------------------------------------------------------


class _Path:
    """One op to place in a pen: its points, and its entry and exit for a choice.

    A closed path's choice is the vertex it starts (and ends) at; an open path's is 0
    (as given) or 1 (reversed).
    """

    def __init__(self, op: Op):
        self.op = op
        self.points = np.asarray(op.points, dtype=float).reshape(-1, 2)
        self.closed = op.closed and len(op.points) >= 3
        self.choices = len(self.points) if self.closed else 2
        self.centre = tuple(self.points.mean(axis=0))
        self.radius = float(np.hypot(*(self.points - self.centre).T).max())

    def enter(self, c: int) -> Point:
        p = self.points[c if self.closed else -c]
        return (float(p[0]), float(p[1]))

    def leave(self, c: int) -> Point:
        p = self.points[c if self.closed else c - 1]
        return (float(p[0]), float(p[1]))

    def entries(self) -> np.ndarray:
        return self.points if self.closed else self.points[[0, -1]]


def _order(ops: list[Op], sets: list["PenSet"]) -> tuple[list[Op], list[Op]]:
    """``ops`` stage by stage, pen by pen: each pen's paths in the best order found, and
    (second) in their order in ``ops`` wherever the precedence allows it."""
    by_id = {op.id: op for op in ops}
    placed: dict[int, Op] = {}  # as they will run: rotated, reversed
    order: list[int] = []
    planned: list[int] = []
    reversed_ids: set[int] = set()
    for pen_set in sets:
        here: Point = (0.0, 0.0)
        for pen in pen_set.pens:
            ids = list(dict.fromkeys(t.op for t in pen.paths))
            best, given = _order_pen([by_id[k] for k in ids if k not in placed], here)
            for op, choice in best:
                placed[op.id] = _run_as(op, choice)
                order.append(op.id)
                reversed_ids.update([op.id] if not op.closed and choice else [])
            planned += [op.id for op in given]
            position = {k: n for n, k in enumerate(order)}
            last = placed[max(ids, key=position.__getitem__)]  # a pen of placed ops runs them as placed
            here = last.points[0] if last.closed else last.points[-1]
    unplaced = [op for op in ops if op.id not in placed]  # ops no pen runs (none, normally)
    ordered = [
        dataclasses.replace(op, side=_other(op.side)) if op.kind == "release" and op.parent in reversed_ids else op
        for op in (placed[k] for k in order)
    ]
    return ordered + unplaced, [by_id[k] for k in planned] + unplaced


def _run_as(op: Op, choice: int) -> Op:
    """``op`` started at vertex ``choice`` (closed), or reversed if ``choice`` is 1 (open)."""
    if op.closed:
        return dataclasses.replace(op, points=op.points[choice:] + op.points[:choice]) if choice else op
    if not choice:
        return op
    side = _other(op.side) if op.kind == "heal" else op.side
    return dataclasses.replace(op, points=op.points[::-1], side=side)


def _other(side: str | None) -> str | None:
    return {"left": "right", "right": "left"}.get(side, side)


def _order_pen(ops: list[Op], start: Point) -> tuple[list[tuple[Op, int]], list[Op]]:
    """The ops of one pen in the best run order found from ``start``, each with its choice
    (see ``_Path``); and the given order, changed only where the precedence needs it."""
    if not ops:
        return [], []
    n = len(ops)
    pairs = enclosures([(op.points, op.closed) for op in ops])
    succ: list[list[int]] = [[] for _ in range(n)]
    pred: list[list[int]] = [[] for _ in range(n)]
    for i, o in pairs:
        succ[i].append(o)
        pred[o].append(i)
    given = _earliest_first(succ, pred)
    if given is None:  # rounding can make rings cross; keep the given order then
        log.warning("path order: contours of op %d cross; its pen keeps the planner's order", ops[0].id)
        return [(op, 0) for op in ops], list(ops)
    paths = [_Path(op) for op in ops]
    starts = [_greedy(paths, start, succ, pred), (given, [0] * n)]
    _, seq, choice = min((_Tour(paths, start, seq, c, succ, pred).improved() for seq, c in starts), key=lambda t: t[0])
    return [(ops[i], choice[i]) for i in seq], [ops[i] for i in given]


def _earliest_first(succ: list[list[int]], pred: list[list[int]]) -> list[int] | None:
    """A topological order that always takes the earliest ready index; None on a cycle."""
    waiting = [len(p) for p in pred]
    ready = [i for i, w in enumerate(waiting) if not w]
    heapq.heapify(ready)
    out = []
    while ready:
        i = heapq.heappop(ready)
        out.append(i)
        for s in succ[i]:
            waiting[s] -= 1
            if not waiting[s]:
                heapq.heappush(ready, s)
    return out if len(out) == len(succ) else None


def _greedy(paths: list[_Path], start: Point, succ, pred) -> tuple[list[int], list[int]]:
    """Nearest neighbour: from ``start``, always the nearest entry of a path whose
    predecessors have run. Returns the sequence and each path's choice."""
    entries = [p.entries() for p in paths]
    sizes = np.array([len(e) for e in entries])
    first = np.concatenate([[0], np.cumsum(sizes)])
    owner = np.repeat(np.arange(len(paths)), sizes)
    choice = np.concatenate([np.arange(len(e)) for e in entries])
    index = _Nearest(np.concatenate(entries))
    waiting = [len(p) for p in pred]
    for i, w in enumerate(waiting):
        if not w:
            index.add(range(first[i], first[i + 1]))
    here, seq, chosen = start, [], [0] * len(paths)
    for _ in paths:
        j = index.nearest(here)
        i = int(owner[j])
        index.remove(range(first[i], first[i + 1]))
        seq.append(i)
        chosen[i] = int(choice[j])
        here = paths[i].leave(chosen[i])
        for s in succ[i]:
            waiting[s] -= 1
            if not waiting[s]:
                index.add(range(first[s], first[s + 1]))
    return seq, chosen


class _Nearest:
    """The nearest of a changing set of points: a k-d tree over a snapshot, rebuilt when
    half of its points are gone, plus the points added since, searched directly."""

    def __init__(self, points: np.ndarray):
        self.points = points
        self.alive = np.zeros(len(points), bool)
        self.in_tree = np.zeros(len(points), bool)
        self.tree = None
        self.ids = np.zeros(0, int)
        self.live = 0  # alive points in the tree
        self.added: list[int] = []

    def add(self, ids) -> None:
        ids = list(ids)
        self.alive[ids] = True
        self.added += ids

    def remove(self, ids) -> None:
        ids = list(ids)
        self.live -= int(self.in_tree[ids].sum())
        self.alive[ids] = False
        self.in_tree[ids] = False

    def nearest(self, q: Point) -> int:
        """The alive point nearest ``q`` (there must be one)."""
        from scipy.spatial import cKDTree

        self.added = [i for i in self.added if self.alive[i] and not self.in_tree[i]]
        if self.tree is None or 2 * self.live < len(self.ids) or len(self.added) > max(32, self.live):
            self.ids = np.flatnonzero(self.alive)
            self.tree = cKDTree(self.points[self.ids])
            self.in_tree[:] = False
            self.in_tree[self.ids] = True
            self.live, self.added = len(self.ids), []
        best, found = math.inf, -1
        k = 8
        while self.live:
            d, idx = self.tree.query(q, k=min(k, len(self.ids)))
            hits = [(dd, self.ids[ii]) for dd, ii in zip(np.atleast_1d(d), np.atleast_1d(idx)) if self.in_tree[self.ids[ii]]]
            if hits:
                best, found = hits[0]
                break
            k *= 4
        if self.added:
            extra = np.array(self.added)
            d = np.hypot(*(self.points[extra] - q).T)
            if d.min() < best:
                found = int(extra[int(np.argmin(d))])
        return int(found)


class _Tour:
    """A pen's paths in sequence, with a choice per path, and the moves that shorten it."""

    def __init__(self, paths: list[_Path], start: Point, seq: list[int], choice: list[int], succ, pred):
        self.paths, self.start = paths, start
        self.seq, self.choice = list(seq), list(choice)
        self.succ, self.pred = succ, pred
        self.constrained = any(succ)
        self.pos = [0] * len(seq)
        self._reindex(0, len(seq))
        self.ent = [p.enter(c) for p, c in zip(paths, self.choice)]
        self.ext = [p.leave(c) for p, c in zip(paths, self.choice)]

    # -- the tour ---------------------------------------------------------------------
    def cost(self) -> float:
        here, total = self.start, 0.0
        for i in self.seq:
            total += math.dist(here, self.ent[i])
            here = self.ext[i]
        return total

    def improved(self) -> tuple[float, list[int], list[int]]:
        """Local search and entry choice, alternated while they gain: (travel, seq, choice)."""
        cost = self.cost()
        for _ in range(ROUNDS):
            self.local_search()
            self.choose()
            new = self.cost()
            if new > cost - TOL:
                break
            cost = new
        return self.cost(), self.seq, self.choice

    def _set(self, i: int, c: int) -> None:
        self.choice[i] = c
        self.ent[i], self.ext[i] = self.paths[i].enter(c), self.paths[i].leave(c)

    def _flip(self, i: int) -> None:
        if not self.paths[i].closed:
            self._set(i, 1 - self.choice[i])

    def _reindex(self, lo: int, hi: int) -> None:
        for n in range(lo, hi):
            self.pos[self.seq[n]] = n

    def _before(self, n: int) -> Point:
        return self.ext[self.seq[n - 1]] if n > 0 else self.start

    def _after(self, n: int) -> Point | None:
        return self.ent[self.seq[n]] if n < len(self.seq) else None

    # -- moves ------------------------------------------------------------------------
    def local_search(self, passes: int = 20) -> None:
        """2-opt and Or-opt over nearest neighbours until no move gains (or ``passes`` sweeps)."""
        from scipy.spatial import cKDTree

        n = len(self.seq)
        if n < 2:
            return
        ends = [(i, p) for i in range(n) for p in dict.fromkeys((self.ent[i], self.ext[i]))]
        owner = np.array([i for i, _ in ends])
        tree = cKDTree(np.array([p for _, p in ends]))
        k = min(len(ends), 2 * NEIGHBOURS + 2)

        def near(points) -> list[int]:
            _, idx = tree.query(points, k=k)
            found = dict.fromkeys(int(owner[j]) for j in np.atleast_2d(idx).ravel())
            return list(found)

        if n <= SMALL:  # every path is a neighbour
            self.near = [[j for j in range(n) if j != i] for i in range(n)]
            self.near_start = list(range(n))
        else:
            self.near = [[j for j in near([self.ent[i], self.ext[i]]) if j != i][:NEIGHBOURS] for i in range(n)]
            self.near_start = near([self.start])[:NEIGHBOURS]
        # don't-look bits: a path is tried again only once a move has changed its neighbours
        self.active = [True] * n
        for _ in range(passes):
            gained = False
            for position in range(n):
                path = self.seq[position]
                if not self.active[path]:
                    continue
                if self._two_opt(position) or self._or_opt(position):
                    gained = True
                else:
                    self.active[path] = False
            if not gained:
                break

    def _wake(self, *positions: int) -> None:
        """Mark the paths at ``positions`` (and their neighbours in the sequence) to be tried again."""
        for p in positions:
            for q in (p - 1, p, p + 1):
                if 0 <= q < len(self.seq):
                    self.active[self.seq[q]] = True

    def _two_opt(self, i: int) -> bool:
        """Run positions ``i..j`` backwards, for ``j`` whose path ends near where ``i`` starts from."""
        P = self._before(i)
        first = self.seq[i]
        candidates = self.near[self.seq[i - 1]] if i > 0 else self.near_start
        for c in [first, *candidates]:
            j = self.pos[c]
            if j < i:
                continue
            N = self._after(j + 1)
            old = math.dist(P, self.ent[first]) + (math.dist(self.ext[c], N) if N else 0.0)
            new = math.dist(P, self.ext[c]) + (math.dist(self.ent[first], N) if N else 0.0)
            if new < old - TOL and self._can_reverse(i, j):
                self.seq[i : j + 1] = self.seq[i : j + 1][::-1]
                for m in self.seq[i : j + 1]:
                    self._flip(m)
                self._reindex(i, j + 1)
                self._wake(i, j)
                return True
        return False

    def _can_reverse(self, i: int, j: int) -> bool:
        """No precedence between two paths of positions ``i..j``."""
        if not self.constrained:
            return True
        return not any(i <= self.pos[s] <= j for m in self.seq[i : j + 1] for s in self.succ[m])

    def _or_opt(self, i: int) -> bool:
        """Move the one to three paths at position ``i`` next to a neighbour, either way
        round; a single closed path moves with the vertex best between its new neighbours."""
        n = len(self.seq)
        for length in (1, 2, 3):
            if i + length > n:
                break
            chain = self.seq[i : i + length]
            f, l = chain[0], chain[-1]
            P, N = self._before(i), self._after(i + length)
            gain = math.dist(P, self.ent[f]) + (math.dist(self.ext[l], N) - math.dist(P, N) if N else 0.0)
            ring = self.paths[f].points if length == 1 and self.paths[f].closed else None
            spots = set()
            for m in (*self.near[f], *self.near[l]):
                spots.update((self.pos[m], self.pos[m] - 1))  # after m, before m
            for q in sorted(spots):
                if i - 1 <= q <= i + length - 1:
                    continue
                A, B = self._before(q + 1), self._after(q + 1)
                base = math.dist(A, B) if B else 0.0
                if ring is not None:
                    path = self.paths[f]
                    near_a = math.dist(A, path.centre) - path.radius
                    near_b = math.dist(B, path.centre) - path.radius if B else 0.0
                    if near_a + near_b - base - gain > -TOL:
                        continue  # no vertex can gain here
                    via = np.hypot(*(ring - A).T) + (np.hypot(*(ring - B).T) if B else 0.0)
                    v = int(np.argmin(via))
                    if via[v] - base - gain < -TOL and self._can_move(i, 1, q, False):
                        self._set(f, v)
                        self._move(i, 1, q, False)
                        return True
                    continue
                for rev in (False, True):
                    head, tail = (self.ext[l], self.ent[f]) if rev else (self.ent[f], self.ext[l])
                    add = math.dist(A, head) + (math.dist(tail, B) if B else 0.0) - base
                    if add - gain < -TOL and self._can_move(i, length, q, rev):
                        self._move(i, length, q, rev)
                        return True
        return False

    def _can_move(self, i: int, length: int, q: int, rev: bool) -> bool:
        """Moving positions ``i..i+length-1`` after position ``q`` keeps the precedence."""
        if not self.constrained:
            return True
        chain = self.seq[i : i + length]
        if rev and any(s in chain for m in chain for s in self.succ[m]):
            return False
        if q > i:  # forward: nothing passed over may have to come after the chain
            return not any(i + length <= self.pos[s] <= q for m in chain for s in self.succ[m])
        return not any(q < self.pos[p] < i for m in chain for p in self.pred[m])

    def _move(self, i: int, length: int, q: int, rev: bool) -> None:
        chain = self.seq[i : i + length]
        if rev:
            chain = chain[::-1]
            for m in chain:
                self._flip(m)
        rest = self.seq[:i] + self.seq[i + length :]
        at = q + 1 if q < i else q + 1 - length
        self.seq = rest[:at] + chain + rest[at:]
        self._reindex(min(i, at), max(i + length, q + 1))
        gap = i if at > i else i + length  # where the chain was, in the new sequence
        self._wake(gap - 1, gap, *range(at, at + length))

    # -- entries --------------------------------------------------------------------------
    def choose(self, candidates: int = 64) -> None:
        """The best start vertex of each closed path and direction of each open one for the
        sequence as it stands: dynamic programming over the choices, exact among the
        ``candidates`` vertices per path nearest its neighbours (and its current one)."""
        here, cost = np.array([self.start]), np.zeros(1)
        steps = []
        for n, i in enumerate(self.seq):
            path = self.paths[i]
            if path.closed and path.choices > candidates:
                prev = np.array(self._before(n))
                nxt = self._after(n + 1)
                d = np.hypot(*(path.points - prev).T) + (np.hypot(*(path.points - np.array(nxt)).T) if nxt else 0.0)
                options = np.union1d(np.argpartition(d, candidates)[:candidates], [self.choice[i]])
            else:
                options = np.arange(path.choices)
            if path.closed:
                enter = leave = path.points[options]
            else:
                enter, leave = path.points[[0, -1]], path.points[[-1, 0]]
            total = cost[:, None] + np.hypot(here[:, None, 0] - enter[None, :, 0], here[:, None, 1] - enter[None, :, 1])
            back = np.argmin(total, axis=0)
            cost = total[back, np.arange(len(options))]
            here = leave
            steps.append((options, back))
        best = int(np.argmin(cost))
        for n in range(len(self.seq) - 1, -1, -1):
            options, back = steps[n]
            self._set(self.seq[n], int(options[best]))
            best = int(back[best])
