"""Per-sheet region maps: the design as the planner and the simulator see it.

A SheetMap partitions the work area of one sheet into regions, each labelled with a body
name or ``None`` for surplus. It is plain shapely data (no build123d), so a job read back
from ``job.json`` carries the same maps.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Iterator, Sequence

import numpy as np
import shapely
from shapely.geometry import LineString, MultiLineString, Point, Polygon, box
from shapely.ops import unary_union

from .regionindex import RegionIndex

SURPLUS = None
"""Label of material that belongs to no body."""


@dataclass(frozen=True)
class Region:
    """One connected cell of a sheet: a body's material or surplus."""

    label: str | None
    polygon: Polygon

    @property
    def is_surplus(self) -> bool:
        return self.label is None


@dataclass(frozen=True)
class ExactEdge:
    """A B-rep edge of a part's outline in a sheet, kept exact for output."""

    part: str
    kind: str  # "line", "arc", "circle", "spline", ...
    points: tuple[tuple[float, float], ...]  # discretised at the stack's tolerance
    center: tuple[float, float] | None = None
    radius: float | None = None


@dataclass(frozen=True)
class Boundary:
    """Linework where two different labels meet in one sheet."""

    labels: tuple[str | None, str | None]
    geometry: MultiLineString


@dataclass(frozen=True)
class WeldRequest:
    """A weld the user asked for between two parts at one interface (``stack.weld(..., strength=)``).

    ``interface`` i joins sheet i and i+1; ``region`` is where the two parts overlap there;
    the planner welds at least ``min_length`` mm inside it, adding a spiral if boundary
    welds fall short, and always when ``spiral`` is set.
    """

    body: str
    interface: int
    region: Polygon
    min_length: float = 0.0
    spiral: bool | None = None
    """True: always a spiral; False: never; None: where the planner finds it a pin."""
    parts: tuple[str, str] = ("", "")
    site: str = ""
    """Where the request was made: the user's ``file:line`` (and the master on the way)."""


@dataclass
class SheetMap:
    """The regions of sheet ``index`` (``z`` .. ``z + thickness``) over the work area."""

    index: int
    z: float
    thickness: float
    width: float
    height: float
    regions: list[Region]
    edges: list[ExactEdge] = field(default_factory=list)
    _index: RegionIndex | None = field(default=None, init=False, repr=False, compare=False)
    _boundaries: list | None = field(default=None, init=False, repr=False, compare=False)
    _grown: dict = field(default_factory=dict, init=False, repr=False, compare=False)
    derived: dict = field(default_factory=dict, init=False, repr=False, compare=False)
    """What later steps work out from this map alone (the labels near a fusion strip,
    ``plan.arrangement``, keyed by the half kerf), and, on a design's top map, what they work
    out from several of its maps (``design_memo``): kept as long as the map lives, so the
    plans and estimates a compile weighs over the same maps each read it."""

    @property
    def work_area(self) -> Polygon:
        return box(0.0, 0.0, self.width, self.height)

    @property
    def labels(self) -> list[str | None]:
        """Distinct labels present, bodies first (sorted), then surplus if any."""
        bodies = sorted({r.label for r in self.regions if r.label is not None})
        return bodies + ([None] if any(r.is_surplus for r in self.regions) else [])

    def area(self, label: str | None) -> float:
        return sum(r.polygon.area for r in self.regions if r.label == label)

    def geometry(self, label: str | None):
        """Union of the regions with this label."""
        return unary_union([r.polygon for r in self.regions if r.label == label])

    @property
    def region_index(self) -> RegionIndex:
        """The regions' spatial index (``regions`` in order), built on first use."""
        if self._index is None:
            self._index = RegionIndex([r.polygon for r in self.regions], disjoint=True)
        return self._index

    def grown_index(self, d: float) -> tuple[RegionIndex, list[str]]:
        """The bodies' regions grown by ``d`` mm, indexed, and their labels; built once per
        ``d`` (every stage and plan over this sheet once it is cut asks)."""
        if d not in self._grown:
            bodies = [r for r in self.regions if r.label is not None]
            self._grown[d] = (RegionIndex([r.polygon.buffer(d) for r in bodies]), [r.label for r in bodies])
        return self._grown[d]

    def label_at(self, x: float, y: float) -> str | None | object:
        """Label of the region containing (x, y); ``OUTSIDE`` off the work area."""
        region = self.region_at(Point(x, y))
        return OUTSIDE if region is None else region.label

    def labels_at(self, points) -> list:
        """``label_at`` of each of ``points`` (shapely Points), asked at once."""
        found = self.region_index.regions_at(np.asarray(points, dtype=object))
        return [OUTSIDE if i < 0 else self.regions[i].label for i in found]

    def region_at(self, p: Point) -> Region | None:
        """The region containing ``p`` (None off the work area)."""
        i = self.region_index.region_at(p)
        return None if i is None else self.regions[i]

    def boundaries(self) -> list[Boundary]:
        """Where different labels meet, one entry per label pair (the sheet's edge excluded);
        worked out once (every stage plan and the job's time bound ask)."""
        if self._boundaries is None:
            self._boundaries = self._find_boundaries()
        return list(self._boundaries)

    def _find_boundaries(self) -> list[Boundary]:
        by_label: dict = {}
        for r in self.regions:
            by_label.setdefault(r.label, []).append(r.polygon)
        merged = {lab: unary_union(polys) for lab, polys in by_label.items()}
        order = sorted(merged, key=lambda s: (s is None, s or ""))
        out = []
        for i, a in enumerate(order):
            for b in order[i + 1 :]:
                shared = merged[a].boundary.intersection(merged[b].boundary)
                lines = _lines(shared)
                if lines:
                    out.append(Boundary((a, b), MultiLineString(lines)))
        return out

    def __iter__(self) -> Iterator[Region]:
        return iter(self.regions)


class _Outside:
    def __repr__(self) -> str:
        return "OUTSIDE"


OUTSIDE = _Outside()


def _lines(geom) -> list[LineString]:
    """The 1-D parts of a shapely result, merged into maximal lines."""
    parts: list[LineString] = []
    stack = [geom]
    while stack:
        g = stack.pop()
        if g.is_empty:
            continue
        if isinstance(g, LineString):
            if g.length > 0:
                parts.append(g)
        elif hasattr(g, "geoms"):
            stack.extend(g.geoms)
    if not parts:
        return []
    # as shapely.ops.linemerge, without a copy of every line through Python (9x faster)
    merged = shapely.line_merge(shapely.multilinestrings(parts))
    return list(merged.geoms) if hasattr(merged, "geoms") else [merged]


def design_memo(maps: Sequence[SheetMap], name) -> dict:
    """A dict for what ``name`` works out from ``maps`` (a design's, bottom first), kept on the
    top one: the plans and estimates a compile weighs over the same maps share it. Keyed by
    the maps' ids and holding the maps, so no other map can take one's id while it lives."""
    key = (name, tuple(map(id, maps)))
    if key not in maps[-1].derived:
        maps[-1].derived[key] = (tuple(maps), {})
    return maps[-1].derived[key][1]
