"""The regions' spatial index (stackcad.model.regionindex) answers as the whole regions do."""

from __future__ import annotations

import random

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely import STRtree
from shapely.geometry import Point, box
from shapely.ops import unary_union

from stackcad.model.regionindex import PIECE_COORDS, RegionIndex, split


def surplus_with_holes(n: int, seed: int = 1):
    """A 10 x 10 grid of cells, ``n`` of them with a round-ish building; the surplus around
    them one polygon with a hole per building (as a campus's sheet has it)."""
    rnd = random.Random(seed)
    area = box(0, 0, 120, 120)
    holes = [Point(6 + 12 * (i % 10), 6 + 12 * (i // 10)).buffer(rnd.uniform(2, 5), quad_segs=8) for i in range(n)]
    return area.difference(unary_union(holes)), holes


def test_split_covers_the_polygon_exactly_in_small_pieces():
    surplus, _ = surplus_with_holes(60)
    pieces = split(surplus)
    assert len(pieces) > 10
    assert all(shapely.get_num_coordinates(p) <= PIECE_COORDS for p in pieces)
    assert sum(p.area for p in pieces) == pytest.approx(surplus.area, rel=1e-12)
    assert unary_union(pieces).symmetric_difference(surplus).area < 1e-9
    # interiors apart: no two pieces share area
    tree = STRtree(pieces)
    a, b = tree.query(pieces, predicate="intersects")
    overlap = shapely.area(shapely.intersection(np.array(pieces)[a[a < b]], np.array(pieces)[b[a < b]]))
    assert overlap.sum() < 1e-9


def test_a_small_polygon_stays_whole():
    square = box(0, 0, 1, 1)
    assert split(square) == [square]


@settings(max_examples=40, deadline=None)
@given(st.lists(st.tuples(st.integers(0, 240), st.integers(0, 240)), min_size=1, max_size=30))
def test_region_at_is_the_whole_regions_first_hit(points):
    # half-millimetre grid points: many lie on a boundary between the surplus and a building,
    # where the answer must be the one a tree of the whole regions gives first
    surplus, holes = surplus_with_holes(30, seed=len(points))
    regions = [surplus, *holes]
    whole = STRtree(regions)
    index = RegionIndex(regions)
    pts = np.array([Point(x / 2, y / 2) for x, y in points], dtype=object)
    expected = [next(iter(whole.query(p, predicate="intersects")), None) for p in pts]
    assert [index.region_at(p) for p in pts] == expected
    assert list(index.regions_at(pts)) == [-1 if e is None else e for e in expected]


@pytest.mark.parametrize("disjoint", [False, True])
def test_overlap_areas_sum_the_pieces_to_the_whole(disjoint, monkeypatch):
    """And where the regions tile their box (``disjoint``, as a sheet's do), a probe inside it
    that overlaps one region's pieces only takes its whole area without an overlay."""
    surplus, holes = surplus_with_holes(60)
    regions = [surplus, *holes]
    rnd = random.Random(3)
    probes = np.array([box(x, y, x + rnd.uniform(0.1, 20), y + rnd.uniform(0.1, 20))
                       for x, y in ((rnd.uniform(-5, 120), rnd.uniform(-5, 120)) for _ in range(200))], dtype=object)
    probes = np.concatenate([probes, [box(x, 0.5, x + 30, 0.9) for x in range(0, 80, 7)]])  # along the edge: in the surplus
    index = RegionIndex(regions, disjoint=disjoint)
    assert (index.box is not None) == disjoint
    index.overlap_areas(probes[:1])  # the pieces made
    overlays = []
    real = shapely.intersection
    monkeypatch.setattr(shapely, "intersection", lambda a, b: overlays.append(len(a)) or real(a, b))
    pi, ri, areas = index.overlap_areas(probes)
    monkeypatch.undo()
    if disjoint:  # the strips along the edge cross pieces of the surplus only: none overlaid
        baseline = RegionIndex(regions)
        baseline.overlap_areas(probes[:1])
        monkeypatch.setattr(shapely, "intersection", lambda a, b: overlays.append(-len(a)) or real(a, b))
        baseline.overlap_areas(probes)
        monkeypatch.undo()
        assert 0 < overlays[0] <= -overlays[1] - 11
    got = {(int(p), int(r)): a for p, r, a in zip(pi, ri, areas)}
    for p, probe in enumerate(probes):
        for r, region in enumerate(regions):
            want = probe.intersection(region).area if probe.intersects(region) else None
            if want is None:
                assert (p, r) not in got
            else:
                assert got[p, r] == pytest.approx(want, abs=1e-9)
