"""What the drawing importers share: sheet names, closed contours into regions (fill rules and
nesting), part names, and the drawing's shapes into a Stack (one part per element, bodies
by colour).

A drawing becomes *items*: one per element (an SVG element, a DXF outer contour) with the
sheets it spans, its colour and its region in mm. ``build`` turns them into parts of a
``Stack``: extruded over their sheets, parts of different colours loosened from each other
(the paper's rule: same colour welds where it touches, a different colour is loose).
"""

from __future__ import annotations

import math
import re
import warnings
from dataclasses import dataclass, field

from shapely import set_precision
from shapely.geometry import LinearRing, MultiPolygon, Polygon
from shapely.ops import polygonize, unary_union
from shapely.validation import explain_validity

from ..errors import DrawingError, StackError, fmt_point
from ..model.geometry import TOUCH, polygon_face, polygons
from ..model.parts import StackWarning, place_of
from ..process.limits import Limits, fmt_count, over

GRID = 1e-6
"""Coordinates of imported regions are snapped to this grid (mm), as the model's are."""

_SHEETS = re.compile(r"^\s*(?:sheets?\s*)?(\d+)\s*(?:(?:-|–|\.\.|to)\s*(\d+))?\s*$", re.IGNORECASE)
_WORD = re.compile(r"^\s*sheets?\b", re.IGNORECASE)


def parse_sheets(text: str | None, bare: bool = False) -> tuple[int, int] | None:
    """``"sheet 2"`` -> (2, 2), ``"sheets 1-3"`` -> (1, 3); with ``bare`` also ``"2"`` and ``"1-3"``.

    None when the text names no sheet; a DrawingError-worthy range (3-1) gives None too.
    """
    if text is None:
        return None
    if not bare and not _WORD.match(text):
        return None
    m = _SHEETS.match(text)
    if not m:
        return None
    lo = int(m.group(1))
    hi = int(m.group(2)) if m.group(2) is not None else lo
    return (lo, hi) if lo <= hi else None


def span_text(span: tuple[int, int]) -> str:
    lo, hi = span
    return f"sheet {lo}" if lo == hi else f"sheets {lo}-{hi}"


@dataclass
class Item:
    """One element of a drawing: its region (mm), the sheets it spans, its colour."""

    name: str  # the element's id or handle, unsanitised
    span: tuple[int, int]
    colour: str
    region: object  # shapely (Multi)Polygon
    where: str  # "layer 'base', element 'plate'" for messages
    order: int = 0
    extra: dict = field(default_factory=dict)


class Budget:
    """The points a drawing's outlines have used so far, against the ``vertices`` limit, and
    each coordinate against ``coordinate_mm`` (a NaN or infinite one refused by name)."""

    def __init__(self, limits: Limits, file: str) -> None:
        self.limits, self.file, self.used = limits, file, 0

    def take(self, points, where: str) -> None:
        """Count ``points`` ((x, y) or (x, y, z), mm) and check each; DrawingError naming ``where``."""
        import numpy as np

        self.used += len(points)
        self.limits.check("vertices", self.used, self.file, DrawingError,
                          f"{fmt_count(self.used)} points of outlines (at {where.split(': ', 1)[-1]})")
        self.place(points, where)

    def place(self, points, where: str) -> None:
        """DrawingError naming ``where`` unless every point is finite and within ``coordinate_mm``."""
        import numpy as np

        a = np.asarray(points, dtype=float).reshape(len(points), -1) if len(points) else np.zeros((0, 2))
        far = self.limits["coordinate_mm"]
        bad = ~(np.abs(a) <= far).all(axis=1)
        if bad.any():
            x, y = (float(v) for v in a[int(np.argmax(bad))][:2])
            if not (np.isfinite(x) and np.isfinite(y)):
                raise DrawingError(
                    f"{where} has a point at {fmt_point(x, y)}, which is not a finite number: "
                    f"correct the number in the file, or delete the element"
                )
            dist = max(abs(x), abs(y))
            raise DrawingError(over(
                "coordinate_mm", dist, far, where,
                f"a point at {fmt_point(x, y)} lies {fmt_count(dist)} mm from the origin, which",
            ) + "; or move the drawing near the origin, in mm")


# -- contours into regions -------------------------------------------------------------


def check_ring(points: list[tuple[float, float]], where: str, fix: str) -> LinearRing | None:
    """A closed contour as a shapely ring; None if it encloses no area; a DrawingError if it crosses itself."""
    pts = _dedupe(points)
    if len(pts) < 3:
        return None
    ring = LinearRing(pts)
    if not ring.is_simple:
        at = _crossing(ring)
        raise DrawingError(f"{where} crosses itself{at}: {fix}")
    if Polygon(ring).area <= TOUCH * TOUCH:
        return None
    return ring


def _crossing(ring: LinearRing) -> str:
    why = explain_validity(Polygon(ring))
    m = re.search(r"\[\s*([-0-9.eE+]+)\s+([-0-9.eE+]+)\s*\]", why)
    return f" at {fmt_point(float(m.group(1)), float(m.group(2)))}" if m else ""


def _dedupe(points):
    out = []
    for p in points:
        if not out or math.hypot(p[0] - out[-1][0], p[1] - out[-1][1]) > GRID:
            out.append((float(p[0]), float(p[1])))
    if len(out) > 1 and math.hypot(out[0][0] - out[-1][0], out[0][1] - out[-1][1]) <= GRID:
        out.pop()
    return out


def fill_region(rings: list[LinearRing], rule: str):
    """The region SVG paints for these contours under ``rule`` ('nonzero' or 'evenodd').

    The contours cut the plane into faces; a face is filled when the winding number of the
    contours around it is non-zero (nonzero) or odd (evenodd).
    """
    if not rings:
        return Polygon()
    if len(rings) == 1:
        return _snap(Polygon(rings[0]))
    filled = [Polygon(r) for r in rings]
    signs = [1 if r.is_ccw else -1 for r in rings]
    faces = polygonize(unary_union([r for r in rings]))
    keep = []
    for face in faces:
        if face.is_empty or face.area <= 0:
            continue
        p = face.representative_point()
        w = sum(s for poly, s in zip(filled, signs) if poly.contains(p))
        if (w % 2 == 1) if rule == "evenodd" else (w != 0):
            keep.append(face)
    return _snap(unary_union(keep))


def nested_regions(rings: list[tuple[LinearRing, str]], where_of) -> dict[str, object]:
    """Contours of one layer and colour, a contour inside another a hole: {owner: region}.

    Each face of the result belongs to the owner of its outer contour (the smallest contour
    around it). Contours that cross are refused: which side is inside would be a guess.
    Pairs are found by an STRtree and the contours combined in a balanced tree, so a layer of
    many outlines costs about n log n, not n^2.
    """
    from shapely import STRtree, symmetric_difference

    every = [(Polygon(r), owner) for r, owner in rings]
    tree = STRtree([poly for poly, _ in every])
    kept: set[int] = set()
    for i, (poly, owner) in enumerate(every):
        twin = next((int(j) for j in sorted(tree.query(poly)) if j in kept and _twins(every[j][0], poly)), None)
        if twin is not None:  # a contour drawn twice (common in DXF): once is meant
            warnings.warn(f"{where_of(owner)} repeats {where_of(every[twin][1])}: imported once", StackWarning, stacklevel=3)
            continue
        kept.add(i)
    polys = [every[i] for i in sorted(kept)]
    tree = STRtree([poly for poly, _ in polys])
    for i, (a, oa) in enumerate(polys):
        for j in sorted(tree.query(a)):
            if j <= i:
                continue
            b, ob = polys[j]
            if not a.boundary.intersects(b.boundary):
                continue
            shared = a.intersection(b).area
            if shared > TOUCH and shared < min(a.area, b.area) - TOUCH:
                p = a.boundary.intersection(b.boundary)
                c = p.representative_point() if not p.is_empty else place_of(a)
                raise DrawingError(
                    f"{where_of(oa)} and {where_of(ob)} cross at {fmt_point(c.x, c.y)}: closed outlines of one "
                    f"layer and colour must be side by side or one inside the other (a hole); "
                    f"join them into one outline or give one another colour or layer"
                )
    layer = [poly for poly, _ in polys] or [Polygon()]
    while len(layer) > 1:  # even-odd: each face inside an odd number of contours
        pairs = [symmetric_difference(layer[k], layer[k + 1]) for k in range(0, len(layer) - 1, 2)]
        layer = pairs + ([layer[-1]] if len(layer) % 2 else [])
    out: dict[str, list] = {}
    for face in polygons(_snap(layer[0])):
        p = face.representative_point()
        around = [int(j) for j in tree.query(p, predicate="within")]
        k = min(around, key=lambda j: (polys[j][0].area, j)) if around else 0
        out.setdefault(polys[k][1], []).append(face)
    return {o: _snap(unary_union(fs)) for o, fs in out.items()}


def _twins(a: Polygon, b: Polygon) -> bool:
    return abs(a.area - b.area) <= TOUCH and a.symmetric_difference(b).area <= TOUCH


def _snap(geom):
    geom = set_precision(geom, GRID)
    ps = polygons(geom)
    return MultiPolygon(ps) if len(ps) != 1 else ps[0]


# -- names -------------------------------------------------------------------------------

_UNSAFE = re.compile(r"[^A-Za-z0-9_.-]+")


def part_names(raw: list[str], taken: set[str], fallback: str = "part") -> list[str]:
    """Sanitised, unique part names in order: runs of other characters become ``_``; a
    repeated name gets ``-2``, ``-3``... Names already in ``taken`` are avoided too."""
    used = set(taken)
    out = []
    for i, r in enumerate(raw):
        base = re.sub("_+", "_", _UNSAFE.sub("_", str(r or ""))).strip("_.") or f"{fallback}{i + 1}"
        name, k = base, 2
        while name in used:
            name, k = f"{base}-{k}", k + 1
        used.add(name)
        out.append(name)
    return out


# -- into a Stack -------------------------------------------------------------------------


def paint(items: list[Item]) -> list[Item]:
    """Painter's order among items of the same span: a later item covers an earlier one
    (as the editor draws them). Items covered entirely are dropped with a warning."""
    out = []
    # bottom first; of equal orders the one given first paints last, as before
    items = [it for _, it in sorted(enumerate(items), key=lambda k_it: (k_it[1].order, -k_it[0]))]
    regions = [it.region for it in items]
    above: dict[int, list[int]] = {}
    for i, j in _near_pairs(items):  # only later items whose boxes meet this one's can cover it
        if items[i].span == items[j].span:
            above.setdefault(i, []).append(j)
    for i in reversed(range(len(items))):
        item = items[i]
        over = [regions[j] for j in above.get(i, ())]
        visible = item.region if not over else _snap(item.region.difference(unary_union(over)))
        if visible.is_empty or visible.area <= TOUCH:
            warnings.warn(f"{item.where} is hidden behind later shapes: nothing of it is imported", StackWarning, stacklevel=3)
            continue
        item.region = visible
        out.append(item)
    return sorted(out, key=lambda it: it.order)


def check_overlaps(items: list[Item], what: str) -> None:
    """Items on shared sheets must not overlap (unless ``paint`` resolved them: same span)."""
    for i, j in _near_pairs(items):
        a, b = items[i], items[j]
        lo, hi = max(a.span[0], b.span[0]), min(a.span[1], b.span[1])
        if lo > hi or (a.span == b.span and what == "svg"):
            continue
        shared = a.region.intersection(b.region)
        if shared.area > TOUCH:
            p = place_of(shared)
            raise DrawingError(
                f"{a.where} ({span_text(a.span)}) and {b.where} ({span_text(b.span)}) overlap in sheet {lo} at "
                f"{fmt_point(p.x, p.y)} ({shared.area:.2f} mm^2): parts in one sheet must not share area; "
                f"cut one out of the other, or move it to another layer"
            )


def build(items: list[Item], stack, *, sheets: int, thickness, size: tuple[float, float], name: str, prefix: str = ""):
    """Extrude ``items`` into ``stack`` (made when None: ``sheets`` sheets of ``thickness``,
    work area ``size``), one part per item, and loosen parts of different colours."""
    import build123d as bd

    from ..model.stack import Stack

    if stack is None:
        if isinstance(thickness, (list, tuple)) and len(thickness) != sheets:
            raise DrawingError(
                f"{name}: {len(thickness)} thicknesses given for the drawing's {sheets} sheets: give one per sheet, "
                f"bottom first, or one for all"
            )
        stack = Stack(sheets=sheets, thickness=thickness, size=size, name=name)
    _fits(items, stack)
    taken = {p.name for p in stack.parts}
    names = part_names([prefix + it.name for it in items], taken)
    for item, part in zip(items, names):
        faces = [polygon_face(p) for p in polygons(item.region)]
        sketch = faces[0] if len(faces) == 1 else bd.Sketch(faces)
        try:
            stack.extrude(sketch, sheets=item.span, name=part)
        except StackError as e:  # outside the work area, over a part already in the stack...
            raise type(e)(f"{item.where.split(':')[0]}: {e}") from e
    for i, j in _near_pairs(items):  # parts whose boxes do not meet cannot touch: no pair to loosen
        if items[i].colour != items[j].colour:
            stack.loosen(names[i], names[j])
    return stack


def _near_pairs(items: list[Item]) -> list[tuple[int, int]]:
    """(i, j), i < j, in order, of the items whose bounding boxes meet (an STRtree, so a
    drawing of many items is not checked pair by pair)."""
    from shapely import STRtree, box

    boxes = [box(*it.region.bounds).buffer(TOUCH, join_style="mitre") for it in items]
    tree = STRtree(boxes)
    return [(i, int(j)) for i, b in enumerate(boxes) for j in sorted(tree.query(b)) if j > i]


def _fits(items: list[Item], stack) -> None:
    """Every item inside the work area and clear of the stack's parts, checked before any is
    added (so a drawing that does not fit leaves a given stack as it was)."""
    from shapely.geometry import box

    area = box(0, 0, stack.width, stack.height).buffer(stack.snap)
    for item in items:
        outside = item.region.difference(area)
        if outside.area > TOUCH:
            p = place_of(outside)
            raise DrawingError(
                f"{item.where} lies outside the {stack.width:g} x {stack.height:g} mm work area at "
                f"{fmt_point(p.x, p.y)}: move it inside (0, 0)..({stack.width:g}, {stack.height:g}), or give the stack a larger size"
            )
        for part in stack.parts:
            for sheet in range(max(item.span[0], part.lo), min(item.span[1], part.hi) + 1):
                fp = part.footprints.get(sheet)
                shared = item.region.intersection(fp) if fp is not None else None
                if shared is None:
                    continue
                if shared.area > TOUCH:
                    p = place_of(shared)
                    raise DrawingError(
                        f"{item.where} overlaps the stack's part '{part.name}' in sheet {sheet} at "
                        f"{fmt_point(p.x, p.y)} ({shared.area:.2f} mm^2): move it, or cut one out of the other"
                    )


MARGIN = 5.0
"""mm of sheet left round a drawing that has no page (DXF, STEP), so its outline is cut."""


def work_area(bounds: tuple[float, float, float, float], margin: float) -> tuple[tuple[float, float], tuple[float, float]]:
    """(shift, size) for a drawing without a page: its bounding box grown by ``margin`` on
    every side is the work area, whose lower-left corner is the origin."""
    x0, y0, x1, y1 = bounds
    if not margin >= 0:
        raise DrawingError(f"margin must be a distance >= 0 mm, got {margin!r}")
    return (margin - x0, margin - y0), (x1 - x0 + 2 * margin, y1 - y0 + 2 * margin)
