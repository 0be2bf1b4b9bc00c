"""Job time: the estimate by hand, the m:ss format, and the bounds' building blocks
against brute force (closest pairs between point sets, spanning trees, exact chains)."""

from __future__ import annotations

import dataclasses
import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import box

from stackcad.job import Job
from stackcad.job.pens import Toolpath
from stackcad.job.timing import (
    chain_bound,
    closest_pairs,
    fmt_time,
    move_time,
    nearest_moves,
    spanning_tree,
    travel_bound,
)
from stackcad.machine.profiles import load_machine
from stackcad.model.sheetmap import Region, SheetMap
from stackcad.process.ops import Op, Stage

# max_speed 2000: the pen's 20 mm/s is a whole 0.1 % step, so it runs as asked.
MACHINE = dataclasses.replace(load_machine("uls-vls3.50"), max_speed=2000.0, travel_speed=500.0, acceleration=3000.0, pierce_time=0.5)


def one_square_job() -> Job:
    """A 10 mm square cut out of one sheet at (10, 10)..(20, 20), its pen held at 20 mm/s."""
    sheet = SheetMap(0, 0.0, 3.0, 100.0, 60.0, [Region(None, box(0, 0, 100, 60))])
    square = Op(0, 0, "cut", 0, [(10.0, 10.0), (20.0, 10.0), (20.0, 20.0), (10.0, 20.0)], closed=True)
    return Job("square", [sheet], {}, [Stage(0, [0])], [square], extras={"speed_overrides": {"0": 20.0}})


def test_one_square_by_hand():
    # travel: origin to (10, 10) is sqrt(200) = 14.142 mm; reaching 500 mm/s takes
    #   500^2 / 3000 = 83.3 mm, so the move is triangular: 2 * sqrt(14.142 / 3000) = 0.13732 s
    # cut: 40 mm at 20 mm/s; 20^2 / 3000 = 0.133 mm of ramp, so trapezoidal:
    #   40 / 20 + 20 / 3000 = 2.00667 s
    # pierce: one path, 0.5 s
    travel = 2 * math.sqrt(math.sqrt(200) / 3000)
    cutting = 40 / 20 + 20 / 3000
    t = one_square_job().timing(MACHINE).total
    assert (t.travel, t.cutting, t.pierce) == pytest.approx((travel, cutting, 0.5))
    assert t.seconds == pytest.approx(0.137317 + 2.006667 + 0.5, abs=1e-6)
    assert t.travel_mm == pytest.approx(math.sqrt(200))
    # one path: the shortest way in is the way taken, so the bound is the estimate
    assert t.bound_travel_mm == pytest.approx(t.travel_mm) and t.bound == pytest.approx(t.seconds)
    assert one_square_job().estimate(MACHINE) == pytest.approx(t.seconds)
    assert fmt_time(t.seconds) == "0:03"


def test_report_and_extras_show_the_time():
    job = one_square_job()
    job.machine = "uls-vls3.50"
    assert "time on uls-vls3.50: 0:02 (cutting 0:02, travel 0:00, pierce 0:00)" in job.report(verify=False)
    figures = job.timing().to_dict()
    assert figures["machine"] == "uls-vls3.50" and figures["stages"][0]["stage"] == 0
    assert figures["seconds"] == figures["stages"][0]["seconds"] == round(job.estimate(), 1)


@pytest.mark.parametrize("seconds, text", [(0, "0:00"), (59.4, "0:59"), (59.6, "1:00"), (91.4, "1:31"), (3725, "62:05")])
def test_m_ss(seconds, text):
    assert fmt_time(seconds) == text


def test_move_time_is_trapezoidal_and_triangular_when_short():
    assert move_time(0, 100, 1000) == 0
    assert move_time(10, 100, 1000) == pytest.approx(10 / 100 + 100 / 1000)  # ramp is exactly 10 mm
    assert move_time(2.5, 100, 1000) == pytest.approx(2 * math.sqrt(2.5 / 1000))
    assert move_time(5, 100, 1000) < move_time(10, 100, 1000)


# -- the bounds' building blocks ------------------------------------------------------------

coord = st.integers(0, 12).map(float)  # a coarse grid: duplicates, collinear points, ties
point_set = st.lists(st.tuples(coord, coord), min_size=1, max_size=5).map(np.array)


def brute_set_distance(p: np.ndarray, q: np.ndarray) -> float:
    return float(np.min(np.hypot(*(p[:, None, :] - q[None, :, :]).transpose(2, 0, 1))))


def brute_tree(sets: list[np.ndarray]) -> float:
    """Prim's algorithm over the set distances."""
    inside, total = {0}, 0.0
    while len(inside) < len(sets):
        d, j = min((brute_set_distance(sets[i], sets[j]), j) for i in inside for j in range(len(sets)) if j not in inside)
        inside.add(j)
        total += d
    return total


@settings(max_examples=60, deadline=None)
@given(st.lists(point_set, min_size=2, max_size=7))
def test_closest_pairs_hold_every_nearest_set_and_the_tree(sets):
    a, b, w = closest_pairs(sets)
    assert np.all(a != b)
    best = np.full(len(sets), np.inf)
    np.minimum.at(best, a, w)
    for i, s in enumerate(sets):
        others = np.concatenate([t for j, t in enumerate(sets) if j != i])
        assert best[i] == pytest.approx(brute_set_distance(s, others))
    assert spanning_tree(sets) == pytest.approx(brute_tree(sets))


@settings(max_examples=30, deadline=None)
@given(st.lists(point_set, min_size=2, max_size=7))
def test_qhull_stands_in_where_geos_gives_up(sets):
    """GEOS triangulates the points; where it raises, Qhull's joggled triangulation gives the
    same closest pairs and tree."""
    from unittest import mock

    import shapely

    found = closest_pairs(sets)
    with mock.patch.object(shapely, "delaunay_triangles", side_effect=shapely.errors.GEOSException("gave up")) as geos:
        again = closest_pairs(sets)
        tree = spanning_tree(sets)
    assert geos.called == (len(np.unique(np.concatenate(sets), axis=0)) > 8)  # fewer: every pair, no triangulation
    best, best_again = np.full(len(sets), np.inf), np.full(len(sets), np.inf)
    np.minimum.at(best, found[0], found[2])
    np.minimum.at(best_again, again[0], again[2])
    assert best_again == pytest.approx(best)
    assert tree == pytest.approx(brute_tree(sets))


def path(points, closed) -> Toolpath:
    return Toolpath(0, tuple(map(tuple, points)), closed)


paths = st.tuples(point_set, st.booleans()).map(lambda t: path(t[0], t[1] and len(t[0]) >= 3))


def brute_travel(groups) -> float:
    """The least travel over every order within each group, start vertex and direction."""
    best = math.inf
    for orders in itertools.product(*(itertools.permutations(g) for g in groups)):
        runs = [p for order in orders for p in order]
        options = [
            [(q, q) for q in p.points] if p.closed else [(p.points[0], p.points[-1]), (p.points[-1], p.points[0])]
            for p in runs
        ]
        for choice in itertools.product(*options):
            here, total = (0.0, 0.0), 0.0
            for enter, leave in choice:
                total += math.dist(here, enter)
                here = leave
            best = min(best, total)
    return best


@settings(max_examples=40, deadline=None)
@given(st.lists(st.lists(paths, min_size=1, max_size=2), min_size=1, max_size=3).filter(lambda g: sum(map(len, g)) <= 4))
def test_bounds_against_brute_force(groups):
    best = brute_travel(groups)
    assert chain_bound(groups) == pytest.approx(best)  # groups this small are run through exactly
    bound, nearest = travel_bound(groups)
    assert bound <= best + 1e-9 and nearest.sum() <= best + 1e-9
    assert len(nearest) == sum(map(len, groups))


def test_large_groups_are_bounded_not_solved():
    ring = [(0.0, 0.0), (8.0, 0.0), (8.0, 8.0), (0.0, 8.0)]
    grid = [path([(x + 12 * i, y + 12 * j) for x, y in ring], True) for i in range(3) for j in range(3)]
    bound, nearest = travel_bound([grid])
    assert nearest_moves([grid]).sum() == pytest.approx(nearest.sum())
    # in a row of squares each entered and left at one corner, moves alternate 4 and 12 mm
    # (8 on average); the relaxations see only the 4 mm gaps
    assert 8 * 4 <= bound <= 9 * 8


def test_points_on_one_line_and_repeated():
    # many collinear points (a straight cut's vertices): the tree is the line's length
    line = [np.array([[x, 2.0 * x]]) for x in range(20)]
    assert spanning_tree(line) == pytest.approx(19 * math.sqrt(5))
    # two sets sharing a point are 0 apart; the others join on
    sets = [np.array([[0.0, 0.0], [5.0, 5.0]]), np.array([[5.0, 5.0]]), np.array([[5.0, 9.0]])]
    assert spanning_tree(sets * 4) == pytest.approx(4.0)
