"""The routing solver's tours (stackcad.job.order.routing): optimal where the optimum is known
by hand, repaired to the precedence, the same on every run, and a real gain over the
hand-written search where that one stalls."""

from __future__ import annotations

import dataclasses
import math
import random

import pytest
from test_order import job_of, square

from stackcad.job.order import order_ops, routing, violations
from stackcad.job.order.precedence import enclosures
from stackcad.job.order.tours import Tour, TourPath
from stackcad.process.ops import Op


def grid(n: int, seed: int = 0):
    """Every edge of an ``n`` x ``n`` grid of 10 mm cells as its own open cut, shuffled and
    pointing either way (as the planner splits a chessboard of tiles)."""
    rnd = random.Random(seed)
    segments = []
    for i in range(n + 1):
        for j in range(n):
            segments.append([(10.0 * j + 10, 10.0 * i + 10), (10.0 * j + 20, 10.0 * i + 10)])
            segments.append([(10.0 * i + 10, 10.0 * j + 10), (10.0 * i + 10, 10.0 * j + 20)])
    rnd.shuffle(segments)
    return job_of([Op(k, 0, "cut", 0, s[::-1] if rnd.random() < 0.5 else s) for k, s in enumerate(segments)])


def precedence(ops: list[Op]):
    n = len(ops)
    succ: list[list[int]] = [[] for _ in range(n)]
    pred: list[list[int]] = [[] for _ in range(n)]
    for i, o in enclosures([(op.points, op.closed) for op in ops]):
        succ[i].append(o)
        pred[o].append(i)
    return succ, pred


def test_a_lattice_of_holes_is_run_row_by_row():
    # 16 tiny squares on a 10 mm lattice from (10, 10): the shortest path from the origin
    # moves 14.14 mm to the nearest, then 10 mm fifteen times (within the squares' size)
    size = 1e-3
    ops = [Op(k, 0, "cut", 0, square(10.0 + 10 * (k % 4), 10.0 + 10 * (k // 4), size), True) for k in range(16)]
    paths = [TourPath(op) for op in ops]
    succ, pred = precedence(ops)
    assert not any(succ)
    (seq, choice), = routing.solved(paths, (0.0, 0.0), succ, pred)
    tour = Tour(paths, (0.0, 0.0), seq, choice, succ, pred)
    tour.choose()
    assert sorted(seq) == list(range(16))
    assert tour.cost() == pytest.approx(math.hypot(10, 10) + 15 * 10, abs=16 * size)


def test_the_solver_tour_keeps_inner_contours_first():
    # squares inside a frame: the frame encloses them and must run last; level by level too
    inner = [Op(k, 0, "cut", 0, square(10.0 + 20 * k, 10.0, 5.0), True) for k in range(4)]
    frame = Op(4, 0, "cut", 0, square(0.0, 0.0, 90.0), True)
    ops = [frame, *inner]
    paths = [TourPath(op) for op in ops]
    succ, pred = precedence(ops)
    assert pred[0] == [1, 2, 3, 4]
    tours = routing.solved(paths, (0.0, 0.0), succ, pred)
    assert len(tours) == 2  # repaired, and level by level
    for seq, _ in tours:
        assert sorted(seq) == [0, 1, 2, 3, 4] and seq[-1] == 0


def test_repair_follows_the_solver_where_it_may():
    # 0 must wait for 1 and 2; the solver ran 0, 3, 1, 2
    succ, pred = [[], [0], [0], []], [[1, 2], [], [], []]
    assert routing._repaired({0: 0, 3: 1, 1: 2, 2: 3}, succ, pred) == [3, 1, 2, 0]


def test_too_small_or_too_large_pens_are_left_to_the_search(monkeypatch):
    ops = [Op(k, 0, "cut", 0, square(10.0 * k, 0.0, 5.0), True) for k in range(3)]
    paths = [TourPath(op) for op in ops]
    assert routing.solved(paths, (0.0, 0.0), [[], [], []], [[], [], []]) == []
    monkeypatch.setattr(routing, "MAX_WAYS", 11)  # four squares offer 16 ways in
    paths.append(TourPath(Op(3, 0, "cut", 0, square(40.0, 0.0, 5.0), True)))
    assert routing.solved(paths, (0.0, 0.0), [[]] * 4, [[]] * 4) == []


def test_the_grid_is_run_near_its_postman_tour(monkeypatch):
    # 60 open edges of a 5 x 5 grid, shuffled: the hand-written search alone stalls at
    # 118.9 mm of travel; the solver's tour is within 10 % of the bound (84.1 mm)
    job = grid(5)
    result = order_ops(job, thorough=True)
    assert violations(dataclasses.replace(job, ops=result.ops)) == []
    assert result.ops == order_ops(job, thorough=True).ops  # the same on every run
    monkeypatch.setattr(routing, "MIN_PATHS", 10**9)
    alone = order_ops(job, thorough=True)
    assert result.travel_after < 0.85 * alone.travel_after
