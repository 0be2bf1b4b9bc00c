"""Slicing B-rep solids into per-sheet region maps: areas, labels, exact edges, partitions.

Reference values are computed by hand from the primitives' dimensions, never by the
code under test. Curves are discretised into inscribed chords with a sagitta of at most
the stack's ``tolerance``, so a convex curve of length L loses at most L * tolerance of
area (each chord's segment fits in a chord x sagitta rectangle) and a hole loses at most
as much of its area.
"""

from __future__ import annotations

import math

import pytest
from build123d import Circle, Ellipse, Face, Line, Pos, Rectangle, SlotOverall, Spline, Wire
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from shapely.geometry import Polygon, box

from stackcad import Stack
from stackcad.model.parts import Body
from stackcad.model.sheetmap import OUTSIDE

# -- the scissors, by hand ---------------------------------------------------------------
# examples/scissors.py: ring = annulus r 15 / 9.5 at (32, 25); shank = 50 x 12 at (70, 25),
# i.e. x 45..95, y 19..31; blade = the hexagon below; axle r 4 at (112, 25); cover 18 x 10.
TOL = 0.01  # the scissors' stack uses the default tolerance
W, H = 200.0, 50.0
BLADE = [(92, 19), (118, 18), (192, 24.2), (192, 25.4), (118, 31.5), (92, 31)]


def shoelace(pts) -> float:
    return 0.5 * abs(sum(x0 * y1 - x1 * y0 for (x0, y0), (x1, y1) in zip(pts, pts[1:] + pts[:1])))


def _ring_shank_overlap() -> float:
    """Area of the r = 15 disc (centre 32, 25) right of x = 45 and within |y - 25| <= 6.

    With u = x - 32 from 13 to 15: the strip is full (12 mm) until the circle's half-height
    sqrt(225 - u^2) drops below 6 at u1 = sqrt(189), then it is 2 sqrt(225 - u^2).
    """
    r, u1 = 15.0, math.sqrt(15**2 - 6**2)

    def prim(u):  # antiderivative of sqrt(r^2 - u^2)
        return (u * math.sqrt(r * r - u * u) + r * r * math.asin(u / r)) / 2

    return 12 * (u1 - 13) + 2 * (prim(r) - prim(u1))


ANNULUS = math.pi * (15**2 - 9.5**2)
SHANK = 50 * 12
BLADE_AREA = shoelace(BLADE)  # 875.4
SHANK_BLADE = 3 * 12  # x 92..95: the blade's edges lie outside y 19..31 there, so the overlap is the full strip
OUTLINE = ANNULUS + SHANK + BLADE_AREA - _ring_shank_overlap() - SHANK_BLADE  # the ring never reaches the blade
RING_HOLE = math.pi * 9.5**2
AXLE = math.pi * 4**2
# lengths of the curved outline in sheet 0: the outer circle less the arc inside the shank
# (half-angle asin(6/15)), and the hole circle
OUTER_ARC = 15 * (2 * math.pi - 2 * math.asin(6 / 15))
HOLE_ARC = 2 * math.pi * 9.5


def test_hand_computed_outline_matches_shapely_at_high_resolution():
    # the same primitives with 4096 segments per quarter circle: a cross-check of the numbers above
    from shapely.geometry import Point

    ring = Point(32, 25).buffer(15, quad_segs=4096).difference(Point(32, 25).buffer(9.5, quad_segs=4096))
    outline = ring.union(box(45, 19, 95, 31)).union(Polygon(BLADE))
    assert BLADE_AREA == pytest.approx(875.4)
    assert outline.area == pytest.approx(OUTLINE, abs=1e-4)


def test_scissors_sheet0_is_the_bottom_blade_and_surplus(scissors):
    m = scissors.sheet_map(0)
    assert (m.index, m.z, m.thickness, m.width, m.height) == (0, 0.0, 2.8, W, H)
    assert m.labels == ["bottom_blade", None]
    blade = m.area("bottom_blade")
    # inscribed chords: the outer arc loses area, the hole gains it back, each within L * tolerance
    assert OUTLINE - OUTER_ARC * TOL <= blade <= OUTLINE + HOLE_ARC * TOL
    assert m.area(None) == pytest.approx(W * H - blade, abs=1e-6)
    # surplus: the sheet around the blade, and the finger hole (its own region)
    surplus = sorted((r.polygon.area for r in m.regions if r.is_surplus), reverse=True)
    assert len(surplus) == 2
    assert RING_HOLE - HOLE_ARC * TOL <= surplus[1] <= RING_HOLE
    outer = W * H - OUTLINE - RING_HOLE
    assert surplus[0] == pytest.approx(outer, abs=(OUTER_ARC + HOLE_ARC) * TOL)
    assert len([r for r in m.regions if r.label == "bottom_blade"]) == 1


def test_scissors_sheet1_is_the_top_blade_around_the_axle(scissors):
    m0, m1 = scissors.sheet_map(0), scissors.sheet_map(1)
    assert m1.labels == ["bottom_blade", "top_blade", None]
    axle = m1.area("bottom_blade")  # the axle belongs to the bottom blade's body
    assert AXLE - 2 * math.pi * 4 * TOL <= axle < AXLE
    # the same outline less the axle hole; the axle fills the hole exactly, so surplus is sheet 0's
    assert m1.area("top_blade") == pytest.approx(m0.area("bottom_blade") - axle, abs=1e-6)
    assert m1.area(None) == pytest.approx(m0.area(None), abs=1e-6)
    assert sum(r.polygon.area for r in m1.regions) == pytest.approx(W * H, abs=1e-6)


def test_scissors_sheet2_is_the_cover(scissors):
    m = scissors.sheet_map(2)
    assert m.labels == ["bottom_blade", None]
    assert m.area("bottom_blade") == pytest.approx(18 * 10, abs=1e-9)
    assert m.area(None) == pytest.approx(W * H - 180, abs=1e-9)
    (cover,) = [r for r in m.regions if r.label == "bottom_blade"]
    assert cover.polygon.bounds == pytest.approx((103, 20, 121, 30))


def test_scissors_bodies(scissors):
    assert scissors.bodies == [
        Body("bottom_blade", ("bottom_blade", "axle", "cover")),
        Body("top_blade", ("top_blade",)),
    ]
    assert scissors.body_of("cover").name == "bottom_blade"
    assert scissors.touching() == [
        ("axle", "bottom_blade"),  # axle over the blade: area across adjacent sheets
        ("axle", "cover"),
        ("axle", "top_blade"),  # shared circle inside sheet 1
        ("bottom_blade", "top_blade"),
        ("cover", "top_blade"),
    ]


@pytest.mark.parametrize(
    "sheet,x,y,label",
    [
        (0, 70, 25, "bottom_blade"),  # shank
        (0, 32, 25, None),  # finger hole
        (0, 5, 5, None),
        (1, 112, 25, "bottom_blade"),  # the axle
        (1, 112, 30, "top_blade"),  # around it
        (1, 150, 24.5, "top_blade"),
        (2, 112, 25, "bottom_blade"),  # the cover
        (2, 70, 25, None),
    ],
)
def test_scissors_labels_at_points(scissors, sheet, x, y, label):
    assert scissors.sheet_map(sheet).label_at(x, y) == label


def test_label_outside_the_work_area(scissors):
    assert scissors.sheet_map(0).label_at(250, 25) is OUTSIDE


def test_scissors_exact_edges(scissors):
    m0, m1 = scissors.sheet_map(0), scissors.sheet_map(1)
    curved0 = sorted((e.part, e.kind, e.center, e.radius) for e in m0.edges if e.kind != "line")
    assert curved0 == [
        ("bottom_blade", "arc", pytest.approx((32, 25)), pytest.approx(15)),
        ("bottom_blade", "circle", pytest.approx((32, 25)), pytest.approx(9.5)),
    ]
    circles1 = sorted((e.part, e.center, e.radius) for e in m1.edges if e.kind == "circle")
    assert circles1 == [
        ("axle", pytest.approx((112, 25)), pytest.approx(4)),
        ("top_blade", pytest.approx((32, 25)), pytest.approx(9.5)),
        ("top_blade", pytest.approx((112, 25)), pytest.approx(4)),
    ]
    # the shank's long sides are exact straight segments
    lines = {tuple(sorted(e.points)) for e in m0.edges if e.kind == "line"}
    assert ((92.0, 19.0), (118.0, 18.0)) in lines


def test_circle_edge_is_exact_and_its_polygon_within_tolerance():
    stack = Stack(sheets=2, thickness=3, size=(100, 60))
    stack.extrude(Pos(40, 30) * Circle(10), sheets=(0, 1), name="disc")
    for sheet in (0, 1):
        m = stack.sheet_map(sheet)
        (edge,) = m.edges
        assert (edge.part, edge.kind) == ("disc", "circle")
        assert edge.center == pytest.approx((40, 30), abs=1e-9)
        assert edge.radius == pytest.approx(10, abs=1e-12)
        # every point on the circle, every chord's sagitta within the tolerance
        pts = edge.points
        assert pts[0] == pytest.approx(pts[-1])
        assert all(math.dist(p, (40, 30)) == pytest.approx(10, abs=1e-9) for p in pts)
        mids = [((a[0] + b[0]) / 2, (a[1] + b[1]) / 2) for a, b in zip(pts, pts[1:])]
        assert min(math.dist(p, (40, 30)) for p in mids) >= 10 - stack.tolerance
        area = m.area("disc")
        assert math.pi * 100 - 2 * math.pi * 10 * stack.tolerance <= area < math.pi * 100


@pytest.mark.parametrize("tolerance", [0.1, 0.01, 0.001])
def test_circle_area_follows_the_stated_tolerance(tolerance):
    stack = Stack(sheets=1, thickness=3, size=(100, 60), tolerance=tolerance)
    stack.extrude(Pos(40, 30) * Circle(10), sheets=0, name="disc")
    deficit = math.pi * 100 - stack.sheet_map(0).area("disc")
    assert 0 < deficit <= 2 * math.pi * 10 * tolerance


def test_rotated_axle_fills_its_hole_exactly():
    # a circle's vertices depend only on its centre and radius, not on where its edge starts
    from build123d import Rot

    stack = Stack(sheets=1, thickness=3, size=(100, 60))
    stack.extrude(Pos(50, 30) * Rectangle(40, 30) - Pos(50, 30) * Circle(4), sheets=0, name="plate")
    stack.extrude(Pos(50, 30) * Rot(0, 0, 7) * Circle(4), sheets=0, name="axle")
    assert stack.touching() == [("axle", "plate")]
    stack.loosen("axle", "plate")
    m = stack.sheet_map(0)
    assert m.area("plate") + m.area("axle") == pytest.approx(1200, abs=1e-9)
    assert m.area(None) == pytest.approx(6000 - 1200, abs=1e-9)
    assert len(m.regions) == 3


def test_arcs_lines_ellipses_and_splines_keep_their_kind():
    stack = Stack(sheets=1, thickness=3, size=(100, 60))
    stack.extrude(Pos(30, 30) * Ellipse(20, 10), sheets=0, name="ellipse")
    stack.extrude(Pos(75, 30) * SlotOverall(30, 10), sheets=0, name="slot")
    spline = Spline((60, 5), (70, 12), (80, 5))
    stack.extrude(Face(Wire([spline, Line((80, 5), (60, 5))])), sheets=0, name="hump")
    kinds = {}
    for e in stack.sheet_map(0).edges:
        kinds.setdefault(e.part, []).append(e.kind)
    assert kinds["ellipse"] == ["ellipse"]
    assert sorted(kinds["slot"]) == ["arc", "arc", "line", "line"]
    assert sorted(kinds["hump"]) == ["bspline", "line"]
    arcs = sorted((e.center, e.radius) for e in stack.sheet_map(0).edges if e.kind == "arc")
    assert arcs == [(pytest.approx((65, 30)), pytest.approx(5)), (pytest.approx((85, 30)), pytest.approx(5))]
    # the ellipse's polygon: inscribed, within perimeter * tolerance of pi * a * b
    a, b = 20, 10
    perimeter = math.pi * (3 * (a + b) - math.sqrt((3 * a + b) * (a + 3 * b)))  # Ramanujan
    area = stack.sheet_map(0).area("ellipse")
    assert math.pi * a * b - perimeter * stack.tolerance <= area < math.pi * a * b
    # the slot: a 20 x 10 rectangle and two half discs of r = 5
    slot = 20 * 10 + math.pi * 25
    assert slot - 2 * math.pi * 5 * stack.tolerance <= stack.sheet_map(0).area("slot") < slot


def test_edges_appear_in_every_sheet_a_part_spans():
    stack = Stack(sheets=3, thickness=3, size=(100, 60))
    stack.extrude(Pos(50, 30) * Rectangle(20, 10), sheets=(0, 2), name="post")
    for sheet in range(3):
        edges = stack.sheet_map(sheet).edges
        assert len(edges) == 4 and {e.kind for e in edges} == {"line"}
        corners = {p for e in edges for p in e.points}
        assert corners == {(40.0, 25.0), (60.0, 25.0), (60.0, 35.0), (40.0, 35.0)}


def test_sheet_map_boundaries_between_labels():
    stack = Stack(sheets=1, thickness=3, size=(100, 60))
    stack.extrude(Pos(30, 30) * Rectangle(20, 20), sheets=0, name="a")
    stack.extrude(Pos(50, 30) * Rectangle(20, 20), sheets=0, name="b")
    stack.loosen("a", "b")
    by_pair = {b.labels: b.geometry.length for b in stack.sheet_map(0).boundaries()}
    assert by_pair[("a", "b")] == pytest.approx(20)  # the shared side x = 40
    assert by_pair[("a", None)] == pytest.approx(60)
    assert by_pair[("b", None)] == pytest.approx(60)


# -- the region maps partition the work area (property) -------------------------------

SIZE = (60.0, 40.0)


@st.composite
def placed_rectangles(draw):
    """Up to 6 rectangles on a 0.5 mm grid, each over a run of sheets, disjoint where they share a sheet."""
    n_sheets = draw(st.integers(1, 3))
    rects = []
    for _ in range(draw(st.integers(1, 6))):
        x0 = draw(st.integers(0, 110)) / 2
        y0 = draw(st.integers(0, 70)) / 2
        w = draw(st.integers(1, int((SIZE[0] - x0) * 2))) / 2
        h = draw(st.integers(1, int((SIZE[1] - y0) * 2))) / 2
        lo = draw(st.integers(0, n_sheets - 1))
        hi = draw(st.integers(lo, n_sheets - 1))
        new = box(x0, y0, x0 + w, y0 + h)
        clash = any(
            new.intersection(old).area > 0 for (olo, ohi, old) in rects if olo <= hi and lo <= ohi
        )
        if not clash:  # touching is allowed (they weld), overlapping is not
            rects.append((lo, hi, new))
    return n_sheets, rects


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(placed_rectangles())
def test_regions_partition_the_work_area(case):
    n_sheets, rects = case
    stack = Stack(sheets=n_sheets, thickness=3, size=SIZE)
    for i, (lo, hi, r) in enumerate(rects):
        x0, y0, x1, y1 = r.bounds
        stack.extrude(Pos((x0 + x1) / 2, (y0 + y1) / 2) * Rectangle(x1 - x0, y1 - y0), sheets=(lo, hi), name=f"r{i}")
    work = box(0, 0, *SIZE)
    body_of = {p: b.name for b in stack.bodies for p in b.parts}
    for m in stack.sheet_maps():
        polys = [r.polygon for r in m.regions]
        assert sum(p.area for p in polys) == pytest.approx(SIZE[0] * SIZE[1], abs=1e-6)
        for i, a in enumerate(polys):
            assert a.is_valid and a.area > 0
            assert a.difference(work).area == pytest.approx(0, abs=1e-9)
            for b in polys[i + 1 :]:
                assert a.intersection(b).area == pytest.approx(0, abs=1e-9)
        # each body's material in this sheet is exactly its parts' rectangles
        expected: dict = {}
        for i, (lo, hi, r) in enumerate(rects):
            if lo <= m.index <= hi:
                label = body_of[f"r{i}"]
                expected[label] = expected.get(label, 0.0) + r.area
        assert {lab: m.area(lab) for lab in m.labels if lab is not None} == pytest.approx(expected, abs=1e-9)
        assert m.area(None) == pytest.approx(SIZE[0] * SIZE[1] - sum(expected.values()), abs=1e-6)


@pytest.mark.parametrize("tilt, kind", [(0, "vertical"), (30, "filleted or curved"), (90, "filleted or curved")])
def test_a_cylinder_s_side_is_vertical_only_with_a_vertical_axis(tilt, kind):
    """A cylindrical face is read off its axis where that is vertical (a bore, a round part),
    and sampled otherwise: the same verdict as nine normals sampled over it."""
    from build123d import Box, Cylinder, GeomType, Rot

    from stackcad.model.slicing import NORMAL_TOL, _orientation

    for solid in (Rot(tilt, 0, 0) * Cylinder(5, 10), Rot(tilt, 0, 0) * (Box(12, 12, 10) - Cylinder(2, 10))):
        for face in solid.faces().filter_by(GeomType.CYLINDER):
            sampled = [face.normal_at(u, v).Z for u in (0.1, 0.5, 0.9) for v in (0.1, 0.5, 0.9)]
            assert _orientation(face)[0] == kind
            assert (kind == "vertical") == all(abs(z) < NORMAL_TOL for z in sampled)
