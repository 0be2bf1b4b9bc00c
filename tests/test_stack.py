"""The stack DSL: sheets, thicknesses, warnings, and parts snapped to sheet boundaries."""

from __future__ import annotations

import itertools
import math
import warnings

import pytest
from build123d import Box, BuildSketch, Circle, Locations, Plane, Pos, Rectangle

from stackcad import Stack, StackError
from stackcad.errors import BodyError, PartError
from stackcad.model.parts import StackWarning

UNEQUAL = [2.0, 3.0, 5.0, 1.5]
TOPS = [0.0, 2.0, 5.0, 10.0, 11.5]  # cumulative sums of UNEQUAL, by hand


@pytest.fixture
def unequal():
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # 1.5 mm sheets and an 11.5 mm stack are fine
        return Stack(thickness=UNEQUAL, size=(100, 60))


# -- sheets -------------------------------------------------------------------------


def test_one_thickness_for_every_sheet():
    stack = Stack(sheets=3, thickness=2.8, size=(200, 50))
    assert [s.thickness for s in stack.sheets] == [2.8, 2.8, 2.8]
    assert stack.boundaries == pytest.approx([0, 2.8, 5.6, 8.4])
    assert stack.height_mm == pytest.approx(8.4)
    assert (stack.width, stack.height) == (200, 50)
    assert stack.center == (100, 25)


def test_defaults_are_three_3mm_sheets_on_200_by_50():
    stack = Stack()
    assert stack.thicknesses == [3.0, 3.0, 3.0]
    assert (stack.width, stack.height) == (200, 50)


def test_thickness_per_sheet_bottom_first(unequal):
    assert len(unequal.sheets) == 4  # the count follows the list
    assert unequal.thicknesses == UNEQUAL
    assert [s.index for s in unequal.sheets] == [0, 1, 2, 3]
    assert [s.z for s in unequal.sheets] == TOPS[:-1]
    assert [s.top for s in unequal.sheets] == TOPS[1:]
    assert unequal.boundaries == TOPS


def test_thickness_list_with_matching_sheet_count():
    stack = Stack(sheets=4, thickness=UNEQUAL)
    assert stack.boundaries == TOPS


def test_thickness_list_of_the_wrong_length_is_an_error():
    with pytest.raises(StackError, match="3 thicknesses given for 2 sheets: give one per sheet"):
        Stack(sheets=2, thickness=[3, 3, 3])


def test_thin_sheet_warns_but_builds():
    with pytest.warns(StackWarning, match=r"sheet 1 is 0\.8 mm thick"):
        stack = Stack(thickness=[3, 0.8, 3])
    assert stack.thicknesses == [3, 0.8, 3]
    stack.extrude(Pos(50, 25) * Rectangle(10, 10), sheets=1, name="thin")
    assert stack.part("thin").sheets == range(1, 2)


def test_tall_stack_builds_without_a_warning():
    """Compile splits a stack taller than one op can cut into stages (test_depth_limit.py),
    so there is nothing for the user to do about its height."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        stack = Stack(sheets=5, thickness=5)
    assert stack.height_mm == 25


def test_stack_at_the_limits_does_not_warn():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        Stack(sheets=8, thickness=3)  # exactly 24 mm
        Stack(sheets=2, thickness=1.0)  # exactly 1 mm


def test_repr_and_summary(scissors):
    assert repr(scissors) == "Stack(sheets=3, thickness=[2.8, 2.8, 2.8], size=(200, 50), parts=4)"
    text = scissors.summary()
    assert "stack 'scissors': 3 sheets (2.8, 2.8, 2.8 mm), work area 200 x 50 mm" in text
    assert "bottom_blade [sheet 0]" in text and "cover [sheet 2]" in text
    assert "body 'top_blade': top_blade" in text
    assert "sheet 2: 2 regions (bottom_blade x1, surplus x1)" in text


# -- snapping -----------------------------------------------------------------------

SPANS = [(lo, hi) for lo, hi in itertools.combinations_with_replacement(range(4), 2)]


@pytest.mark.parametrize("lo,hi", SPANS)
def test_extrusion_lands_on_sheet_boundaries(unequal, lo, hi):
    sheets = lo if lo == hi else (lo, hi)
    part = unequal.extrude(Pos(50, 30) * Rectangle(20, 10), sheets=sheets, name="p")
    bb = part.bounding_box()
    assert bb.min.Z == pytest.approx(TOPS[lo], abs=1e-9)
    assert bb.max.Z == pytest.approx(TOPS[hi + 1], abs=1e-9)
    assert {v.Z for v in part.vertices()} == {TOPS[lo], TOPS[hi + 1]}  # exactly on the boundaries
    assert part.volume == pytest.approx(200 * (TOPS[hi + 1] - TOPS[lo]), rel=1e-9)
    rec = unequal.part("p")
    assert (rec.lo, rec.hi) == (lo, hi)
    assert list(rec.sheets) == list(range(lo, hi + 1))
    assert sorted(rec.footprints) == list(range(lo, hi + 1))
    assert all(fp.area == pytest.approx(200) for fp in rec.footprints.values())


def test_sheet_pair_spans_both_sheets(unequal):
    part = unequal.extrude(Pos(50, 30) * Circle(5), sheets=(1, 2), name="axle")
    bb = part.bounding_box()
    assert (bb.min.Z, bb.max.Z) == pytest.approx((2.0, 10.0))
    assert sorted(unequal.part("axle").footprints) == [1, 2]
    assert unequal.sheet_map(0).labels == [None]
    assert unequal.sheet_map(3).labels == [None]
    for i in (1, 2):
        assert unequal.sheet_map(i).labels == ["axle", None]


@pytest.mark.parametrize("plane", [Plane.XY, Plane.XY.offset(37.25), Plane.XY.offset(-4)])
def test_sketch_height_does_not_matter(unequal, plane):
    part = unequal.extrude(plane * Pos(50, 30) * Rectangle(20, 10), sheets=2, name="p")
    bb = part.bounding_box()
    assert (bb.min.Z, bb.max.Z) == pytest.approx((5.0, 10.0))
    assert (bb.min.X, bb.min.Y, bb.max.X, bb.max.Y) == pytest.approx((40, 25, 60, 35))


def test_downward_facing_sketch_extrudes_upward(unequal):
    # Plane.XY.reverse() has normal -Z (and flips y): the part still fills sheet 1 exactly
    sketch = Plane.XY.reverse() * Pos(50, -30) * Rectangle(20, 10)
    assert sketch.faces()[0].normal_at().Z == pytest.approx(-1)
    part = unequal.extrude(sketch, sheets=1, name="p")
    bb = part.bounding_box()
    assert (bb.min.Z, bb.max.Z) == pytest.approx((2.0, 5.0))
    assert unequal.part("p").footprints[1].bounds == pytest.approx((40, 25, 60, 35))
    assert part.volume == pytest.approx(600)


def test_builder_mode_sketch(unequal):
    with BuildSketch() as plan:
        with Locations((50, 30)):
            Rectangle(30, 20)
    unequal.extrude(plan.sketch, sheets=0, name="builder")
    assert unequal.part("builder").footprints[0].bounds == pytest.approx((35, 20, 65, 40))


def test_multi_face_sketch_is_one_part(unequal):
    two = Pos(20, 30) * Rectangle(10, 10) + Pos(80, 30) * Rectangle(10, 10)
    unequal.extrude(two, sheets=0, name="pair")
    fp = unequal.part("pair").footprints[0]
    assert fp.geom_type == "MultiPolygon" and fp.area == pytest.approx(200)
    assert unequal.sheet_map(0).labels == ["pair", None]
    assert unequal.sheet_map(0).area("pair") == pytest.approx(200)


def test_add_a_prism_placed_on_boundaries(unequal):
    box = Pos(50, 30, 6) * Box(20, 10, 8)  # z 2..10: sheets 1-2
    unequal.add(box, name="box")
    assert (unequal.part("box").lo, unequal.part("box").hi) == (1, 2)


def test_add_a_stepped_solid_gets_each_sheets_cross_section(unequal):
    # a T: a 40 x 20 flange in sheet 0 under a 10 x 10 stem in sheets 1-2, fused into one solid
    t = Pos(50, 30, 1) * Box(40, 20, 2) + Pos(50, 30, 6) * Box(10, 10, 8)
    assert len(t.solids()) == 1
    unequal.add(t, name="tee")
    fps = unequal.part("tee").footprints
    assert sorted(fps) == [0, 1, 2]
    assert fps[0].area == pytest.approx(800)
    assert fps[1].area == pytest.approx(100) and fps[2].area == pytest.approx(100)
    assert fps[1].bounds == pytest.approx((45, 25, 55, 35))


def test_add_a_solid_with_a_blind_pocket(unequal):
    # a 40 x 20 block over sheets 0-2 with a 10 x 10 pocket through sheets 1-2 from the top
    block = Pos(50, 30, 5) * Box(40, 20, 10) - Pos(50, 30, 7.5) * Box(10, 10, 5)
    unequal.add(block, name="cup")
    fps = unequal.part("cup").footprints
    assert fps[0].area == pytest.approx(800)
    assert fps[1].area == pytest.approx(800)  # pocket starts at z = 5, the top of sheet 1
    assert fps[2].area == pytest.approx(700) and len(fps[2].interiors) == 1


def test_add_a_compound_of_overlapping_solids(unequal):
    from build123d import Compound

    # not fused: a post over sheets 0-1 and a cap over sheets 1-2 that overlaps it in sheet 1
    both = Compound([Pos(20, 20, 2.5) * Box(10, 10, 5), Pos(22, 20, 6) * Box(10, 10, 8)])
    unequal.add(both, name="both")
    fps = unequal.part("both").footprints
    assert fps[0].bounds == (15, 15, 25, 25) and fps[0].area == pytest.approx(100)
    assert fps[1].bounds == (15, 15, 27, 25) and fps[1].area == pytest.approx(120)
    assert fps[2].bounds == (17, 15, 27, 25) and fps[2].area == pytest.approx(100)


def test_rounded_corners_in_plan_are_vertical_and_fine(unequal):
    from build123d import Axis, fillet

    box = Pos(50, 30, 1) * Box(20, 10, 2)
    rounded = fillet(box.edges().filter_by(Axis.Z), radius=2)
    unequal.add(rounded, name="rounded")
    fp = unequal.part("rounded").footprints[0]
    exact = 200 - (4 - math.pi) * 2**2  # four r = 2 corners: a square minus a quarter disc each
    # inscribed chords: within the chordal tolerance along the 2*pi*2 mm of arcs, and never more
    assert exact - 2 * math.pi * 2 * unequal.tolerance <= fp.area < exact


# -- names and lookups ----------------------------------------------------------------


def test_extrude_returns_the_labelled_build123d_part(unequal):
    part = unequal.extrude(Pos(50, 30) * Rectangle(20, 10), sheets=0, name="plate")
    assert part.label == "plate"
    assert unequal.part(part).name == "plate"
    assert unequal.part("plate") is unequal.part(unequal.part("plate"))
    assert [p.name for p in unequal.parts] == ["plate"]


def test_default_names_skip_names_in_use(unequal):
    unequal.extrude(Pos(10, 10) * Rectangle(4, 4), sheets=0)
    unequal.extrude(Pos(20, 10) * Rectangle(4, 4), sheets=0, name="part2")
    unequal.extrude(Pos(30, 10) * Rectangle(4, 4), sheets=0)
    assert [p.name for p in unequal.parts] == ["part1", "part2", "part3"]


def test_unknown_part_lookups_are_body_errors(unequal):
    unequal.extrude(Pos(10, 10) * Rectangle(4, 4), sheets=0, name="a")
    with pytest.raises(BodyError, match=r"no part named 'b' \(parts: a\)"):
        unequal.part("b")
    with pytest.raises(BodyError, match="not a part of this stack: add it first"):
        unequal.part(Pos(10, 10, 1) * Box(4, 4, 2))


def test_sheet_map_index_out_of_range(unequal):
    unequal.extrude(Pos(10, 10) * Rectangle(4, 4), sheets=0, name="a")
    with pytest.raises(StackError, match=r"sheet 4 does not exist: the stack has sheets 0\.\.3"):
        unequal.sheet_map(4)
    assert len(unequal.sheet_maps()) == 4


def test_extrude_needs_a_sketch(unequal):
    with pytest.raises(PartError, match="needs a Sketch or Face, got str"):
        unequal.extrude("circle", sheets=0, name="p")


def test_sheet_maps_follow_later_parts(unequal):
    unequal.extrude(Pos(10, 10) * Rectangle(4, 4), sheets=0, name="a")
    assert unequal.sheet_map(0).area("a") == pytest.approx(16)
    unequal.extrude(Pos(30, 10) * Rectangle(4, 4), sheets=0, name="b")
    m = unequal.sheet_map(0)  # the cache is dropped on every change
    assert m.labels == ["a", "b", None]
    assert m.area(None) == pytest.approx(6000 - 32)
