"""Path order within pens: the process's precedence holds, nothing is cut twice or lost,
travel never grows and never drops below its bound; brute force on tiny jobs."""

from __future__ import annotations

import dataclasses
import itertools
import math

import pytest
import shapely
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from shapely.geometry import LineString, box

from stackcad.job import Job
from stackcad.job.order import Merge, doubled_cuts, enclosures, merge_overlaps, order_ops, violations
from stackcad.job.order.merges import cut_out as _cut_out
from stackcad.job.timing import job_time
from stackcad.model.sheetmap import Region, SheetMap
from stackcad.process.ops import Op, Stage

TOP = 2  # three sheets, one stage


def sheets() -> list[SheetMap]:
    return [SheetMap(i, 3.0 * i, 3.0, 120.0, 120.0, [Region(None, box(0, 0, 120, 120))]) for i in range(TOP + 1)]


def job_of(ops: list[Op]) -> Job:
    return Job("random", sheets(), {}, [Stage(0, list(range(TOP + 1)))], ops)


def square(x: float, y: float, size: float) -> list[tuple[float, float]]:
    return [(x, y), (x + size, y), (x + size, y + size), (x, y + size)]


shapes = st.one_of(
    st.tuples(st.just("square"), st.integers(0, 10), st.integers(0, 10), st.integers(1, 6)),
    st.tuples(st.just("line"), st.lists(st.tuples(st.integers(0, 20), st.integers(0, 20)), min_size=2, max_size=4, unique=True)),
)


def geometry(shape) -> tuple[list[tuple[float, float]], bool]:
    if shape[0] == "square":
        _, x, y, size = shape
        return square(10.0 * x, 10.0 * y, 10.0 * size), True
    return [(5.0 * x, 5.0 * y) for x, y in shape[1]], False


@st.composite
def jobs(draw, max_ops: int = 12, heals: bool = True):
    """Random one-stage jobs: cuts and welds (squares nest and share edges), releases of
    them on either side, heals of the top sheet."""
    ops: list[Op] = []
    for i in range(draw(st.integers(1, max_ops))):
        parents = [o for o in ops if o.kind in ("cut", "weld")]
        kinds = ["cut", "weld"] + (["release"] if parents else []) + (["heal"] if parents and heals else [])
        kind = draw(st.sampled_from(kinds))
        points, closed = geometry(draw(shapes))
        parent = side = None
        if kind == "cut":
            sheet = draw(st.integers(0, TOP))
        elif kind == "weld":
            sheet = draw(st.integers(1, TOP))
        else:
            p = draw(st.sampled_from(parents))
            parent, side = p.id, draw(st.sampled_from(["left", "right"]))
            low = p.sheet + (1 if p.kind == "cut" else 0)
            sheet = TOP if kind == "heal" else draw(st.integers(min(low, TOP), TOP))
        ops.append(Op(i, 0, kind, sheet, points, closed, side, parent))
    return job_of(ops)


def pens(job: Job) -> list[tuple[str, list[Op]]]:
    """Each pen's label and ops, in run order."""
    by_id = {op.id: op for op in job.ops}
    return [(p.label, [by_id[k] for k in dict.fromkeys(t.op for t in p.paths)]) for s in job.pen_plan() for p in s.pens]


def linework(ops: list[Op]):
    return shapely.union_all([LineString(list(o.points) + ([o.points[0]] if o.closed else [])) for o in ops], grid_size=1e-6)


def same_path(before: Op, after: Op) -> str | None:
    """How ``after`` runs ``before``'s path: "same", "rotated", "reversed", or None."""
    if after.points == before.points:
        return "same"
    if before.closed:
        n = len(before.points)
        return "rotated" if any(after.points == before.points[k:] + before.points[:k] for k in range(n)) else None
    return "reversed" if after.points == before.points[::-1] else None


# 30 random jobs a run (80 took a minute of the suite and found nothing the first 30 did not)
@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(jobs())
def test_order_keeps_the_process(job):
    result = order_ops(job)
    ordered = dataclasses.replace(job, ops=result.ops)
    assert violations(ordered) == []
    # the pens run in the same order, each over the same linework
    before, after = pens(job), pens(ordered)
    assert [label for label, _ in before] == [label for label, _ in after]
    for (label, old), (_, new) in zip(before, after):
        assert shapely.symmetric_difference(linework(old), linework(new), grid_size=1e-6).length < 1e-4, label
    # nothing is cut twice by one pen, unless both copies are needed (heal cuts are offsets
    # of the heal gaps, which are checked: offsets of two gaps may touch at a mitred corner)
    kept = {frozenset((m.op, m.kept)) for m in result.doubled}
    kinds = ("cut", "weld", "release", "heal-defocus")
    assert {frozenset((m.op, m.kept)) for m in doubled_cuts(ordered.pen_plan(), kinds)} <= kept
    # each op keeps its path, rotated or reversed, and reversals swap the right sides
    merged = {m.op for m in result.merged}
    old_by_id = {op.id: op for op in job.ops}
    new_by_id = {op.id: op for op in result.ops}
    assert len(new_by_id) == len(result.ops)
    assert set(old_by_id) - merged <= set(new_by_id)
    for k, new in new_by_id.items():
        old = old_by_id.get(k)
        if old is None or k in merged:
            continue
        how = same_path(old, new)
        assert how is not None
        assert (new.kind, new.sheet, new.parent) == (old.kind, old.sheet, old.parent)
        if new.kind == "heal":
            assert (new.side == old.side) == (how != "reversed")
        if new.kind == "release":
            parent_reversed = same_path(old_by_id[old.parent], new_by_id[old.parent]) == "reversed"
            assert (new.side == old.side) != parent_reversed
    # time never grows (unless merging split a path, or the given order broke the
    # precedence and so was no option); travel never beats its bound
    time = job_time(ordered).total
    valid = not any("encloses" in v for v in violations(job))
    assert result.merged or not valid or time.seconds <= job_time(job).total.seconds + 1e-9
    assert time.travel_mm == pytest.approx(result.travel_after)
    assert time.bound_travel_mm <= time.travel_mm + 1e-6 and time.bound <= time.seconds + 1e-9


@settings(max_examples=5, deadline=None)
@given(jobs())
def test_order_is_deterministic(job):
    assert order_ops(job).ops == order_ops(job).ops


def least_travel(runs, start=(0.0, 0.0)) -> float:
    """The least travel through ``runs`` in this order, over every start vertex and direction
    (each path's options one by one: the best way to reach each of its exits so far)."""
    reach = {start: 0.0}
    for t in runs:
        options = [(q, q) for q in t.points] if t.closed else [(t.points[0], t.points[-1]), (t.points[-1], t.points[0])]
        after: dict = {}
        for enter, leave in options:
            cost = min(c + math.dist(here, enter) for here, c in reach.items())
            after[leave] = min(cost, after.get(leave, math.inf))
        reach = after
    return min(reach.values())


def brute_force(job: Job) -> float:
    """The least travel of the job's pen plan over every order of each pen's paths, start
    vertex and direction (precedence ignored, so never more than any valid order)."""
    return sum(
        min(
            least_travel([t for order in orders for t in order])
            for orders in itertools.product(*(itertools.permutations(p.paths) for p in pen_set.pens))
        )
        for pen_set in job.pen_plan()
    )


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(jobs(max_ops=7, heals=False))
def test_tiny_jobs_the_optimum_lies_between_the_bound_and_our_order(job):
    result = order_ops(job)
    ordered = dataclasses.replace(job, ops=result.ops)
    optimum = brute_force(ordered)
    bound = job_time(ordered).total.bound_travel_mm
    assert bound <= optimum + 1e-6
    assert optimum <= result.travel_after + 1e-6


def test_planner_order_stays_when_ordering_cannot_gain():
    # two squares, the inner one first, entered at their corners nearest the origin
    job = job_of([Op(0, 0, "cut", 0, square(20, 20, 10), True), Op(1, 0, "cut", 0, square(10, 10, 40), True)])
    result = order_ops(job)
    assert result.ops == job.ops and result.travel_after == pytest.approx(result.travel_before)


def test_inner_contours_first_and_travel_saved():
    # outer square listed first, a far square, then the inner one: the inner must come first
    outer, far, inner = square(0, 0, 50), square(100, 100, 10), square(20, 20, 10)
    job = job_of([Op(0, 0, "cut", 0, outer, True), Op(1, 0, "cut", 0, far, True), Op(2, 0, "cut", 0, inner, True)])
    assert violations(job) == ["op 2 runs after op 0, whose contour encloses it (cut sheets 0-2)"]
    result = order_ops(job)
    assert [op.id for op in result.ops] == [2, 0, 1] and result.travel_after < result.travel_before


# -- enclosures -------------------------------------------------------------------------------


def test_enclosures():
    outer, inner, apart = (square(0, 0, 30), True), (square(10, 10, 5), True), (square(50, 0, 5), True)
    assert enclosures([outer, inner, apart]) == [(1, 0)]
    # an outline in three open pieces (as the planner splits it at junctions) encloses too
    pieces = [([(0, 0), (30, 0), (30, 30)], False), ([(30, 30), (0, 30)], False), ([(0, 30), (0, 0)], False)]
    assert enclosures([inner, *pieces]) == [(0, 1), (0, 2), (0, 3)]
    # a chord across a square splits it, and still lies inside its outline; a slot from the
    # edge too; a path crossing the outline does not
    chord = ([(0, 15), (30, 15)], False)
    assert enclosures([outer, chord]) == [(1, 0)]
    assert enclosures([outer, ([(0, 15), (10, 15)], False)]) == [(1, 0)]
    assert enclosures([outer, ([(20, 15), (40, 15)], False)]) == []
    # nested three deep: each ring before the ring around it
    assert set(enclosures([outer, (square(5, 5, 20), True), inner])) == {(1, 0), (2, 0), (2, 1)}



def _lines(paths):
    import numpy as np

    return np.array([LineString(list(p) + ([p[0]] if c else [])) for p, c in paths], dtype=object), np.array(
        [c for _, c in paths], dtype=bool
    )


def test_enclosures_of_paths_apart_are_what_noding_the_pen_finds():
    """Where every path is a contour by itself (none within ``APART`` of another), the pairs
    come from the closed paths' polygons alone; 400 random pens of rings and open paths,
    nested, apart or crossing: wherever that shortcut answers, noding and polygonising the
    pen gives the same pairs, and it declines wherever paths meet."""
    import random

    from stackcad.job.order.precedence import _apart, _noded

    rng = random.Random(1)
    answered = declined = 0
    for _ in range(400):
        paths = []
        for _ in range(rng.randint(2, 12)):
            cx, cy, r = rng.uniform(0, 50), rng.uniform(0, 50), rng.uniform(0.5, 15)
            if rng.random() < 0.6:
                k = rng.randint(3, 24)
                ring = [(cx + r * math.cos(2 * math.pi * t / k), cy + r * math.sin(2 * math.pi * t / k)) for t in range(k)]
                paths.append((ring, True))
            else:
                paths.append(([(cx, cy), (cx + r, cy + rng.uniform(-r, r)), (cx + r, cy + r)], False))
        lines, closed = _lines(paths)
        found = _apart(lines, closed)
        if found is None:
            declined += 1
            continue
        answered += 1
        assert found == _noded(lines) == enclosures(paths)
    assert answered > 50 and declined > 50
    # touching paths (an outline in pieces) are noded
    pieces = [([(0, 0), (30, 0), (30, 30)], False), ([(30, 30), (0, 30)], False), ([(0, 30), (0, 0)], False)]
    assert _apart(*_lines(pieces)) is None
    nested = [(square(0, 0, 30), True), (square(10, 10, 5), True), ([(1, 1), (2, 2)], False)]
    assert _apart(*_lines(nested)) == [(1, 0), (2, 0)]


# -- doubled cuts -----------------------------------------------------------------------------


def test_cut_out_splits_and_joins():
    line = [(0.0, 0.0), (10.0, 0.0), (10.0, 10.0)]
    assert _cut_out(line, False, {0: [(2.0, 4.0)]}) == [[(0.0, 0.0), (2.0, 0.0)], [(4.0, 0.0), (10.0, 0.0), (10.0, 10.0)]]
    assert _cut_out(line, False, {1: [(0.0, 10.0)]}) == [[(0.0, 0.0), (10.0, 0.0)]]
    ring = square(0.0, 0.0, 10.0)
    # taking out the middle of the second side leaves one open path through the ring's start
    assert _cut_out(ring, True, {1: [(4.0, 6.0)]}) == [[(10.0, 6.0), (10.0, 10.0), (0.0, 10.0), (0.0, 0.0), (10.0, 0.0), (10.0, 4.0)]]
    assert _cut_out(ring, True, {k: [(0.0, 10.0)] for k in range(4)}) == []


def test_shared_edge_is_cut_once():
    # two cuts of one pen share x = 10, y = 0..5; the later one gives its copy up and splits
    first = Op(0, 0, "cut", 0, square(0.0, 0.0, 10.0), True)
    second = Op(1, 0, "cut", 0, [(10.0, 5.0), (10.0, -5.0), (20.0, -5.0), (20.0, 20.0), (10.0, 20.0), (10.0, 10.0)])
    job = job_of([first, second])
    ops, merged, doubled = merge_overlaps(job.ops, job.pen_plan())
    assert merged == [Merge(1, 0, pytest.approx(5.0))] and doubled == []
    assert [op.id for op in ops] == [0, 1] and ops[0] == first
    assert ops[1].points == [(10.0, 0.0), (10.0, -5.0), (20.0, -5.0), (20.0, 20.0), (10.0, 20.0), (10.0, 10.0)]
    assert doubled_cuts(dataclasses.replace(job, ops=ops).pen_plan()) == []
    assert linework(ops).equals(linework(job.ops))


def test_a_path_in_the_middle_of_another_splits_it():
    long = Op(0, 0, "weld", 1, [(0.0, 0.0), (30.0, 0.0)])
    middle = Op(1, 0, "weld", 1, [(10.0, 0.0), (20.0, 0.0), (20.0, 10.0)])
    job = job_of([middle, long])  # the long one runs later and gives up 10..20
    ops, merged, _ = merge_overlaps(job.ops, job.pen_plan())
    assert merged == [Merge(0, 1, pytest.approx(10.0))]
    assert [(op.id, op.points) for op in ops] == [
        (1, middle.points), (0, [(0.0, 0.0), (10.0, 0.0)]), (2, [(20.0, 0.0), (30.0, 0.0)])
    ]


def test_copies_that_releases_need_stay():
    parent = Op(0, 0, "cut", 0, [(0.0, 0.0), (10.0, 0.0)])
    again = Op(1, 0, "cut", 0, [(5.0, 0.0), (15.0, 0.0)])
    for released in (0, 1):  # a released copy keeps its fusion apart from the other's
        release = Op(2, 0, "release", 1, [(0.0, 0.2), (10.0, 0.2)], side="left", parent=released)
        job = job_of([parent, again, release])
        ops, merged, doubled = merge_overlaps(job.ops, job.pen_plan())
        assert merged == [] and [(m.op, m.kept) for m in doubled] == [(1, 0)] and ops == job.ops


def test_releases_merge_only_for_one_parent_and_side():
    a, b = Op(0, 0, "cut", 0, square(0, 0, 10), True), Op(1, 0, "cut", 0, square(0, 0, 10), True)
    job = job_of([a, b])
    for parent, side, merges in ((0, "left", True), (1, "left", False), (0, "right", False)):
        r1 = Op(2, 0, "release", 1, square(1, 1, 8), True, "left", 0)
        r2 = Op(3, 0, "release", 1, square(1, 1, 8), True, side, parent)
        ops, merged, doubled = merge_overlaps([a, b, r1, r2], dataclasses.replace(job, ops=[a, b, r1, r2]).pen_plan())
        assert (merged == [Merge(3, 2, pytest.approx(32.0))]) == merges
        assert ((3, 2) in [(m.op, m.kept) for m in doubled]) != merges


def test_scissors_compile_ordered(scissors):
    job = scissors.compile()
    assert job.verify().ok and violations(job) == []
    order = job.extras["order"]
    assert order["travel_after_mm"] <= order["travel_before_mm"]
    assert job.extras["time"]["seconds"] == pytest.approx(job.estimate(), abs=0.05)
    again = Job.from_json(job.to_json())
    assert again.extras["order"] == order and "path order: travel" in again.report(verify=False)
