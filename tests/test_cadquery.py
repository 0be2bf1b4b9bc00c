"""CadQuery shapes at the API boundary: re-wrapped as build123d, sliced like build123d shapes.

Needs the cadquery extra (build123d 0.12 + cadquery 2.8 on one OCP build).
"""

from __future__ import annotations

import math

import pytest

cq = pytest.importorskip("cadquery")

from build123d import Box, Cylinder, Pos, Rectangle  # noqa: E402

from stackcad import Stack  # noqa: E402
from stackcad.errors import PartError  # noqa: E402

pytestmark = pytest.mark.cadquery


def fresh():
    return Stack(sheets=3, thickness=3, size=(100, 50))


def regions(stack):
    """Per sheet: (label, area, polygon) sorted, to compare two stacks."""
    return [sorted(((r.label or "", round(r.polygon.area, 9)), r.polygon) for r in m.regions) for m in stack.sheet_maps()]


def same_maps(a, b):
    ra, rb = regions(a), regions(b)
    assert [[k for k, _ in sheet] for sheet in ra] == [[k for k, _ in sheet] for sheet in rb]
    for sa, sb in zip(ra, rb):
        for (_, pa), (_, pb) in zip(sa, sb):
            assert pa.symmetric_difference(pb).area == pytest.approx(0, abs=1e-9)


def test_workplane_box_slices_like_a_build123d_box():
    a, b = fresh(), fresh()
    a.add(cq.Workplane("XY").box(20, 10, 3, centered=(True, True, False)).translate((30, 25, 0)), name="box")
    b.add(Pos(30, 25, 1.5) * Box(20, 10, 3), name="box")
    same_maps(a, b)
    m = a.sheet_map(0)
    assert m.labels == ["box", None]
    assert m.area("box") == pytest.approx(200) and m.area(None) == pytest.approx(5000 - 200)
    assert a.part("box").footprints[0].bounds == (20, 20, 40, 30)
    assert a.sheet_map(1).labels == [None]


def test_box_over_two_sheets():
    a, b = fresh(), fresh()
    a.add(cq.Workplane("XY").box(20, 10, 6, centered=(True, True, False)).translate((30, 25, 3)), name="post")
    b.add(Pos(30, 25, 6) * Box(20, 10, 6), name="post")
    assert (a.part("post").lo, a.part("post").hi) == (1, 2)
    same_maps(a, b)


def test_cadquery_solid_and_shape_objects():
    s = fresh()
    solid = cq.Workplane("XY").box(10, 10, 3, centered=False).translate((5, 5, 0)).val()
    assert isinstance(solid, cq.Solid)
    s.add(solid, name="solid")
    s.add(cq.Solid.makeBox(10, 10, 3, cq.Vector(15, 5, 0)), name="made")
    assert s.part("solid").footprints[0].bounds == (5, 5, 15, 15)
    assert s.part("made").footprints[0].bounds == (15, 5, 25, 15)
    assert s.bodies[0].parts == ("solid", "made")  # they share x = 15: welded like any parts


def test_workplane_with_two_solids_is_one_part_of_two_regions():
    s = fresh()
    wp = cq.Workplane("XY").pushPoints([(20, 25), (60, 25)]).box(10, 10, 6, centered=(True, True, False))
    assert len(wp.solids().vals()) == 2
    s.add(wp, name="pair")
    rec = s.part("pair")
    assert sorted(rec.footprints) == [0, 1]
    for sheet in (0, 1):
        fp = rec.footprints[sheet]
        assert fp.geom_type == "MultiPolygon" and len(fp.geoms) == 2 and fp.area == pytest.approx(200)
        m = s.sheet_map(sheet)
        assert [r.label for r in m.regions if r.label] == ["pair", "pair"]
        assert m.area(None) == pytest.approx(5000 - 200)


def test_workplane_of_separate_objects():
    s = fresh()
    wp = cq.Workplane("XY").newObject(
        [cq.Solid.makeBox(10, 10, 3, cq.Vector(10, 10, 0)), cq.Solid.makeBox(10, 10, 3, cq.Vector(50, 10, 0))]
    )
    s.add(wp, name="two")
    assert s.part("two").footprints[0].area == pytest.approx(200)


def test_cadquery_cylinder_keeps_its_exact_circle():
    a, b = fresh(), fresh()
    a.add(cq.Workplane("XY").circle(8).extrude(3).translate((50, 25, 0)), name="disc")
    b.add(Pos(50, 25, 1.5) * Cylinder(8, 3), name="disc")
    (edge,) = a.sheet_map(0).edges
    assert (edge.kind, edge.center, edge.radius) == ("circle", pytest.approx((50, 25)), pytest.approx(8))
    same_maps(a, b)
    area = a.sheet_map(0).area("disc")
    assert math.pi * 64 - 2 * math.pi * 8 * a.tolerance <= area < math.pi * 64


def test_cadquery_and_build123d_parts_weld_and_loosen():
    s = fresh()
    s.add(cq.Workplane("XY").box(20, 20, 3, centered=False).translate((10, 10, 0)), name="cq_base")
    s.extrude(Pos(30, 20) * Rectangle(10, 10), sheets=1, name="bd_top")
    assert s.touching() == [("bd_top", "cq_base")]
    assert [b.parts for b in s.bodies] == [("cq_base", "bd_top")]
    s.loosen("cq_base", "bd_top")
    assert [b.parts for b in s.bodies] == [("cq_base",), ("bd_top",)]


def test_cadquery_tapered_extrusion_is_refused():
    s = fresh()
    with pytest.raises(PartError) as e:
        s.add(cq.Workplane("XY").center(50, 25).rect(10, 10).extrude(3, taper=10), name="draft")
    assert "part 'draft' has a tapered side face in sheet 0" in str(e.value)
    assert s.parts == []


def test_cadquery_box_not_snapped_is_refused():
    s = fresh()
    with pytest.raises(PartError, match=r"'low' has a horizontal face at z = 2\.000 mm inside sheet 0"):
        s.add(cq.Workplane("XY").box(10, 10, 2, centered=False).translate((40, 20, 0)), name="low")
    assert s.parts == []


def test_empty_workplane_is_refused():
    s = fresh()
    with pytest.raises(PartError, match="part 'nothing': the Workplane holds no solids"):
        s.add(cq.Workplane("XY"), name="nothing")


def test_round_trip_build123d_to_cadquery():
    # pins the bridge: a build123d solid's OCP shape becomes a CadQuery shape and back
    b = Pos(30, 25, 1.5) * Box(20, 10, 3)
    back = cq.Shape.cast(b.solids()[0].wrapped)
    assert back.Volume() == pytest.approx(600)
    s = fresh()
    s.add(back, name="back")
    assert s.part("back").footprints[0].area == pytest.approx(200)
