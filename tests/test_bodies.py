"""Bodies: touching parts weld by default; loosen, weld, and the colour rule change that."""

from __future__ import annotations

import pytest
from build123d import Box, Color, Compound, Pos, Rectangle

from stackcad import Stack
from stackcad.errors import BodyError, PartError
from stackcad.model.parts import Body, StackWarning


@pytest.fixture
def stack():
    return Stack(sheets=3, thickness=3, size=(100, 60))


def rect(stack, x0, y0, x1, y1, sheets, name):
    return stack.extrude(Pos((x0 + x1) / 2, (y0 + y1) / 2) * Rectangle(x1 - x0, y1 - y0), sheets=sheets, name=name)


def groups(stack) -> list[tuple[str, ...]]:
    return [b.parts for b in stack.bodies]


# -- default welding ----------------------------------------------------------------------


def test_area_overlap_across_adjacent_sheets_welds(stack):
    rect(stack, 10, 10, 30, 30, 0, "base")
    rect(stack, 25, 25, 45, 45, 1, "top")  # 5 x 5 mm over the base
    assert stack.touching() == [("base", "top")]
    assert stack.bodies == [Body("base", ("base", "top"))]


def test_shared_boundary_inside_one_sheet_welds(stack):
    rect(stack, 10, 10, 30, 30, 1, "left")
    rect(stack, 30, 20, 50, 40, 1, "right")  # x = 30 shared for y 20..30
    assert stack.touching() == [("left", "right")]
    assert groups(stack) == [("left", "right")]
    # one body: one region in the sheet map, the two rectangles' union
    m = stack.sheet_map(1)
    assert m.labels == ["left", None]
    assert m.area("left") == pytest.approx(800)
    assert len([r for r in m.regions if r.label == "left"]) == 1


def test_touching_only_at_a_point_does_not_weld(stack):
    rect(stack, 10, 10, 30, 30, 0, "a")
    rect(stack, 30, 30, 50, 50, 0, "b")  # corner to corner at (30, 30)
    assert stack.touching() == []
    assert groups(stack) == [("a",), ("b",)]


def test_edge_contact_across_adjacent_sheets_does_not_weld(stack):
    rect(stack, 10, 10, 30, 30, 0, "a")
    rect(stack, 30, 10, 50, 30, 1, "b")  # they share only the line x = 30 in plan, no area
    assert stack.touching() == []


def test_two_sheets_apart_does_not_weld(stack):
    rect(stack, 10, 10, 30, 30, 0, "low")
    rect(stack, 10, 10, 30, 30, 2, "high")  # same outline, sheet 1 empty between them
    assert stack.touching() == []
    assert groups(stack) == [("low",), ("high",)]


def test_a_part_spanning_sheets_welds_in_each(stack):
    rect(stack, 10, 10, 30, 30, (0, 1), "post")
    rect(stack, 20, 20, 40, 40, 2, "cap")  # over the post's top sheet
    rect(stack, 30, 10, 50, 20, 0, "foot")  # beside it in sheet 0
    assert stack.touching() == [("cap", "post"), ("foot", "post")]
    assert groups(stack) == [("post", "cap", "foot")]


def test_weld_chains_make_one_body_named_after_the_first_part(stack):
    rect(stack, 10, 10, 20, 20, 0, "a")
    rect(stack, 15, 15, 25, 25, 1, "b")
    rect(stack, 20, 20, 30, 30, 2, "c")  # touches b, not a
    rect(stack, 70, 10, 80, 20, 0, "alone")
    assert stack.bodies == [Body("a", ("a", "b", "c")), Body("alone", ("alone",))]
    assert stack.body_of("c").name == "a"
    assert stack.sheet_map(2).labels == ["a", None]


# -- loosen ---------------------------------------------------------------------------------


def test_loosen_a_pair(stack):
    a = rect(stack, 10, 10, 30, 30, 0, "a")
    b = rect(stack, 20, 20, 40, 40, 1, "b")
    stack.loosen(a, b)  # by the shapes extrude returned
    assert groups(stack) == [("a",), ("b",)]
    assert stack.touching() == [("a", "b")]  # still touching, just not welded
    assert stack.sheet_map(1).labels == ["b", None]


def test_loosen_many_loosens_every_pair(stack):
    rect(stack, 10, 10, 30, 30, 0, "a")
    rect(stack, 20, 20, 40, 40, 1, "b")
    rect(stack, 30, 30, 50, 50, 2, "c")
    rect(stack, 40, 30, 60, 50, 1, "d")  # touches b (shared edge x = 40) and c (area)
    stack.loosen("a", "b", "c")
    assert groups(stack) == [("a",), ("b", "c", "d")]  # b-d and d-c still weld (parts in added order)


def test_loosen_one_part_from_everything_it_touches(stack):
    rect(stack, 10, 10, 30, 30, 0, "a")
    rect(stack, 20, 20, 40, 40, 1, "hub")
    rect(stack, 30, 30, 50, 50, 2, "c")
    rect(stack, 40, 30, 60, 50, 1, "d")  # touches hub and c
    rect(stack, 30, 5, 45, 25, 0, "e")  # touches a (edge x = 30) and hub (area)
    stack.loosen("hub")
    assert groups(stack) == [("a", "e"), ("hub",), ("c", "d")]


def test_loosen_one_part_holds_for_parts_added_later(stack):
    rect(stack, 10, 10, 30, 30, 1, "free")
    stack.loosen("free")
    rect(stack, 10, 10, 30, 30, 0, "below")
    rect(stack, 30, 10, 50, 30, 0, "beside")  # beside "below", under "free" only along a line
    assert groups(stack) == [("free",), ("below", "beside")]


def test_loosen_one_part_drops_its_forced_welds(stack):
    rect(stack, 10, 10, 20, 20, 0, "a")
    rect(stack, 70, 10, 80, 20, 0, "b")
    stack.weld("a", "b")
    stack.loosen("a")
    assert groups(stack) == [("a",), ("b",)]


def test_loosen_needs_known_parts(stack):
    rect(stack, 10, 10, 20, 20, 0, "a")
    with pytest.raises(BodyError, match="no part named 'ghost'"):
        stack.loosen("a", "ghost")
    with pytest.raises(BodyError, match="no part named 'ghost'"):
        stack.loosen("ghost")


# -- weld -------------------------------------------------------------------------------------


def test_weld_even_if_not_touching(stack):
    rect(stack, 10, 10, 20, 20, 0, "left")
    rect(stack, 70, 10, 80, 20, 2, "right")
    assert stack.touching() == []
    stack.weld("left", "right")
    assert stack.bodies == [Body("left", ("left", "right"))]
    assert stack.sheet_map(2).labels == ["left", None]


def test_weld_undoes_loosen(stack):
    rect(stack, 10, 10, 30, 30, 0, "a")
    rect(stack, 20, 20, 40, 40, 1, "b")
    stack.loosen("a", "b")
    stack.weld("a", "b")
    assert groups(stack) == [("a", "b")]
    stack.loosen("b")
    stack.weld("b", "a")
    assert groups(stack) == [("a", "b")]


def test_weld_needs_two_parts(stack):
    rect(stack, 10, 10, 20, 20, 0, "a")
    with pytest.raises(BodyError, match="stack.weld needs at least two parts, got 1"):
        stack.weld("a")


# -- the colour rule --------------------------------------------------------------------------


def coloured(x, y, z, colour, size=(10, 10, 3)):
    b = Pos(x, y, z) * Box(*size)
    b.color = Color(colour)
    return b


def test_same_colour_welds_different_colours_stay_loose(stack):
    red1 = coloured(20, 20, 1.5, "red")
    blue = coloured(30, 20, 1.5, "blue")  # shares x = 25 with red1
    red2 = coloured(20, 20, 4.5, "red")  # on top of red1
    red3 = coloured(80, 40, 7.5, "red")  # touches nothing
    added = stack.add(Compound(children=[red1, blue, red2, red3]), name="toy", bodies_by="color")
    assert [p.name for p in stack.parts] == ["toy.0", "toy.1", "toy.2", "toy.3"]
    assert len(added) == 4 and stack.part(added[1]).name == "toy.1"
    assert stack.bodies == [Body("toy.0", ("toy.0", "toy.2", "toy.3")), Body("toy.1", ("toy.1",))]
    m = stack.sheet_map(0)
    assert m.labels == ["toy.0", "toy.1", None]
    assert m.area("toy.0") == pytest.approx(100) and m.area("toy.1") == pytest.approx(100)


def test_colour_of_a_sub_assembly_reaches_its_solids(stack):
    left = coloured(20, 20, 1.5, "green")
    right = coloured(30, 20, 1.5, "green")
    group = Compound(children=[left, right])
    group.color = Color("orange")  # the group's colour does not override its children's
    other = Compound(children=[coloured(30, 20, 4.5, "blue"), Pos(50, 20, 1.5) * Box(10, 10, 3)])
    other.color = Color("green")  # the uncoloured box takes its parent's green
    stack.add(Compound(children=[group, other]), name="asm", bodies_by="color")
    assert groups(stack) == [("asm.0", "asm.1", "asm.3"), ("asm.2",)]


def test_uncoloured_children_all_weld_with_a_warning(stack):
    plain = Compound(children=[Pos(20, 20, 1.5) * Box(10, 10, 3), Pos(80, 20, 1.5) * Box(10, 10, 3)])
    with pytest.warns(StackWarning, match="none of its 2 solids has a colour"):
        stack.add(plain, name="p", bodies_by="color")
    assert groups(stack) == [("p.0", "p.1")]


def test_compound_from_a_list_loses_colours(stack):
    # Compound([a, b]) keeps no children, so the colours are gone: stackcad says so
    red, blue = coloured(20, 20, 1.5, "red"), coloured(60, 20, 1.5, "blue")
    assert Compound([red, blue]).children == ()
    with pytest.warns(StackWarning, match=r"Compound\(children=\[\.\.\.\]\)"):
        stack.add(Compound([red, blue]), name="lost", bodies_by="color")


def test_colour_rule_can_be_overridden(stack):
    stack.add(Compound(children=[coloured(20, 20, 1.5, "red"), coloured(30, 20, 1.5, "blue")]), "c", bodies_by="color")
    stack.weld("c.0", "c.1")
    assert groups(stack) == [("c.0", "c.1")]


def test_colour_rule_adds_all_children_or_none(stack, stack_state):
    rect(stack, 60, 10, 80, 30, 0, "plate")
    before = stack_state(stack)
    bad = Compound(children=[coloured(20, 20, 1.5, "red"), coloured(70, 20, 1.5, "blue")])  # overlaps plate
    with pytest.raises(PartError, match=r"'plate' and 'bad\.1' overlap in sheet 0"):
        stack.add(bad, name="bad", bodies_by="color")
    assert stack_state(stack) == before
    stack.add(Compound(children=[coloured(20, 20, 1.5, "red")]), name="bad", bodies_by="color")
    assert [p.name for p in stack.parts] == ["plate", "bad.0"]


def test_colour_rule_children_may_not_overlap_each_other(stack, stack_state):
    before = stack_state(stack)
    twins = Compound(children=[coloured(20, 20, 1.5, "red"), coloured(25, 20, 1.5, "red")])
    with pytest.raises(PartError, match=r"'t\.0' and 't\.1' overlap in sheet 0"):
        stack.add(twins, name="t", bodies_by="color")
    assert stack_state(stack) == before


def test_bodies_by_only_knows_color(stack):
    with pytest.raises(BodyError, match="bodies_by must be 'color', got 'label'"):
        stack.add(Pos(20, 20, 1.5) * Box(10, 10, 3), name="x", bodies_by="label")
    assert stack.parts == []


def test_kernel_solids_drop_colour():
    # pins the build123d behaviour the colour rule works around (stack._coloured_solids)
    red = coloured(20, 20, 1.5, "red")
    comp = Compound(children=[red])
    assert comp.children[0].color is not None
    assert all(s.color is None for s in comp.solids())


def test_colour_rule_on_a_moved_assembly(stack):
    # build123d keeps children relative to their parent: Pos(...) * assembly moves only the root
    inner = Compound(children=[coloured(10, 10, 1.5, "red"), coloured(10, 20, 1.5, "green")])
    outer = Compound(children=[Pos(0, 20, 3) * inner, coloured(20, 10, 1.5, "red")])
    stack.add(Pos(30, 0, 0) * outer, name="asm", bodies_by="color")
    spans = [(p.name, p.lo, p.footprints[p.lo].bounds) for p in stack.parts]
    assert spans == [
        ("asm.0", 1, (35, 25, 45, 35)),  # red, moved by (0, 20, 3) then (30, 0, 0)
        ("asm.1", 1, (35, 35, 45, 45)),  # green
        ("asm.2", 0, (45, 5, 55, 15)),  # red
    ]
    assert groups(stack) == [("asm.0", "asm.2"), ("asm.1",)]
