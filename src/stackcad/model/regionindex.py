"""A spatial index of one sheet's regions in which every query touches small polygons.

A sheet's surplus is one polygon with a hole per part, so a point or strip tested against
it costs in proportion to the number of parts, and a compile that asks once per part grows
with their square. The index answers from small polygons instead:

- points: the regions whose boxes hold the point, tested as prepared polygons (GEOS indexes
  a prepared polygon's edges, so one test costs O(log n) in its vertices);
- areas: each region cut into pieces of at most ``PIECE_COORDS`` coordinates, halving the
  larger side of a piece's box until it is small enough (a k-d split: it follows where the
  vertices are, dense downtown or sparse at the edge of a plate), the pieces in an STRtree.
  An overlap's area with a region is the sum of its areas with the region's pieces (most
  of them need no overlay: a piece holds the probe whole, or only touches it; and where the
  regions tile their box, as a sheet's do, a probe inside it that overlaps pieces of one
  region only lies in that region: its whole area, whichever pieces it crosses).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import shapely
from shapely import STRtree
from shapely.geometry import Polygon, box

PIECE_COORDS = 64
"""Coordinates a piece may have; a region with no more stays whole."""

_MIN_SIDE = 1e-3
"""A piece's box is not halved below this side (mm): a cluster of vertices closer than that
stays in one piece, however many."""


TILE_SLACK = 1e-5
"""Area (mm²) by which disjoint regions may fall short of their box and still tile it: a
tenth of the least overlap a fusion's reach counts (``stackcad.plan.arrangement``)."""


class RegionIndex:
    """Point and area queries on ``polygons`` (the regions of one sheet, in their order);
    ``disjoint``: their interiors do not overlap (a sheet's regions)."""

    def __init__(self, polygons: Sequence[Polygon], disjoint: bool = False):
        self.polygons = np.array(list(polygons), dtype=object)
        self.disjoint = disjoint
        self.tree = STRtree(self.polygons)
        """The regions' boxes."""
        self.box: tuple[float, float, float, float] | None = None
        """The box the regions tile, if they do."""
        if disjoint and len(self.polygons):
            x0, y0, x1, y1 = shapely.total_bounds(self.polygons).tolist()
            if abs((x1 - x0) * (y1 - y0) - float(shapely.area(self.polygons).sum())) <= TILE_SLACK:
                self.box = (x0, y0, x1, y1)
        self._prepared = False
        self._pieces: np.ndarray | None = None
        self._owner: np.ndarray | None = None
        self._piece_tree: STRtree | None = None

    def region_at(self, point) -> int | None:
        """Index of a region that the point (a shapely Point) intersects, or None.

        The first such region in the tree's order, as ``STRtree.query(point, predicate=
        "intersects")`` lists them: on a boundary between regions, the answer of a tree of
        the whole regions, whichever that is.
        """
        for i in self.tree.query(point):
            if self.prepared[i].intersects(point):
                return int(i)
        return None

    def regions_at(self, points: np.ndarray) -> np.ndarray:
        """``region_at`` of each of ``points`` (shapely Points), -1 for None."""
        out = np.full(len(points), -1, dtype=int)
        pi, ri = self.tree.query(points)  # by point, each point's regions in the tree's order
        hit = shapely.intersects(self.prepared[ri], points[pi])
        pi, ri = pi[hit], ri[hit]
        _, first = np.unique(pi, return_index=True)
        out[pi[first]] = ri[first]
        return out

    @property
    def prepared(self) -> np.ndarray:
        """The regions, prepared: a predicate with one of them as the first argument
        costs O(log n) in its vertices."""
        if not self._prepared:
            shapely.prepare(self.polygons)
            self._prepared = True
        return self.polygons

    def overlap_areas(self, probes: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(probe, region, area)`` for every probe and region whose interiors or boundaries
        meet, with the area they share (0 where they only touch; and, among disjoint regions,
        where another piece holds the probe whole: what it shares with the rest is none)."""
        pieces, owner, tree = self._split()
        pi, qi = tree.query(probes, predicate="intersects")
        if len(pi) == 0:
            empty = np.zeros(0, dtype=int)
            return empty, empty, np.zeros(0)
        # most pairs need no overlay: a piece holds the probe whole, or only touches it
        areas = shapely.area(probes[pi])
        whole = shapely.contains(pieces[qi], probes[pi])
        rest = np.flatnonzero(~whole)
        if self.disjoint:  # the other pieces a held probe meets, it only touches
            held = np.isin(pi[rest], pi[whole])
            areas[rest[held]] = 0.0
            rest = rest[~held]
        touch = shapely.touches(pieces[qi[rest]], probes[pi[rest]])
        areas[rest[touch]] = 0.0
        rest = rest[~touch]
        if self.box is not None and len(rest):
            rest = self._within_one(probes, pi[whole], pi, qi, rest, areas)
        areas[rest] = shapely.area(shapely.intersection(probes[pi[rest]], pieces[qi[rest]]))
        n = len(self.polygons)
        key, inverse = np.unique(pi * n + owner[qi], return_inverse=True)
        total = np.zeros(len(key))
        np.add.at(total, inverse, areas)
        return key // n, key % n, total

    def _within_one(self, probes, held, pi, qi, rest, areas) -> np.ndarray:
        """``rest`` (the pairs that overlap in part) less those of the probes that lie in one
        region: inside the box the regions tile, overlapping pieces of that region only (any
        other piece they meet, they only touch) and held whole by none (``held``). Such a probe's
        area is all that region's: its first pair keeps the probe's area (``areas``), the others 0."""
        probe, owner = pi[rest], self._owner[qi[rest]]
        groups, first, group = np.unique(probe, return_index=True, return_inverse=True)
        lo, hi = np.full(len(groups), len(self.polygons)), np.full(len(groups), -1)
        np.minimum.at(lo, group, owner)
        np.maximum.at(hi, group, owner)
        x0, y0, x1, y1 = self.box
        b = shapely.bounds(probes[groups])
        inside = (b[:, 0] >= x0) & (b[:, 1] >= y0) & (b[:, 2] <= x1) & (b[:, 3] <= y1)
        alone = ((lo == hi) & inside & ~np.isin(groups, held))[group]
        areas[rest[alone & (np.arange(len(rest)) != first[group])]] = 0.0
        return rest[~alone]

    def _split(self) -> tuple[np.ndarray, np.ndarray, STRtree]:
        if self._piece_tree is None:
            pieces, owner = [], []
            for i, poly in enumerate(self.polygons):
                parts = split(poly)
                pieces += parts
                owner += [i] * len(parts)
            self._pieces = np.array(pieces, dtype=object)
            self._owner = np.array(owner, dtype=int)
            self._piece_tree = STRtree(self._pieces)
            shapely.prepare(self._pieces)
        return self._pieces, self._owner, self._piece_tree


def split(poly: Polygon, limit: int = PIECE_COORDS) -> list[Polygon]:
    """``poly`` cut into polygons of at most ``limit`` coordinates that cover it exactly
    (their union is ``poly``, their interiors disjoint), by halving the larger side of the box."""
    out: list[Polygon] = []
    todo = [poly]
    while todo:
        piece = todo.pop()
        x0, y0, x1, y1 = piece.bounds
        wide, tall = x1 - x0, y1 - y0
        if shapely.get_num_coordinates(piece) <= limit or max(wide, tall) < _MIN_SIDE:
            out.append(piece)
            continue
        if wide >= tall:
            halves = [(x0, y0, x0 + wide / 2, y1), (x0 + wide / 2, y0, x1, y1)]
        else:
            halves = [(x0, y0, x1, y0 + tall / 2), (x0, y0 + tall / 2, x1, y1)]
        for half in halves:
            todo += [g for g in shapely.get_parts(_clipped(piece, half)) if g.geom_type == "Polygon" and not g.is_empty]
    return out


def _clipped(poly: Polygon, rect: tuple[float, float, float, float]):
    """``poly`` within ``rect``: GEOS's rectangle clip, 10-13 times faster than an overlay
    (air_hockey's table, 1,517 coordinates round 68 holes), and the overlay where the clip
    comes out invalid, as GEOS allows it to."""
    clipped = shapely.clip_by_rect(poly, *rect)
    return clipped if shapely.is_valid(clipped) else shapely.intersection(poly, box(*rect))
