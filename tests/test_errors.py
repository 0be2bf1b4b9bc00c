"""Bad input: a specific StackError whose message names the part, the sheet and the place
(x, y) with one decimal, and says what to change; the stack is unchanged afterwards.

Also runs tests/cases/*.py: each case file's ``# expect:`` line says what running it (and
slicing every Stack it defines) gives: ``<Error> | fragment | ...``, ``ok``, ``no Stack``
or ``SyntaxError | ...``. The CLI's tests read the same lines.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import pytest
from build123d import Axis, Box, Circle, Cylinder, GeomType, Plane, Pos, Rectangle, chamfer, extrude, fillet
from conftest import CASES, run_model

import stackcad.errors as errors
from stackcad import Stack, StackError
from stackcad.errors import BodyError, OverlapError, PartError, SketchError, StackDefinitionError

PLACE = re.compile(r"\((-?\d+\.\d), (-?\d+\.\d)\)")


def places(msg: str) -> list[tuple[float, float]]:
    """Every (x, y) with one decimal in a message."""
    return [(float(x), float(y)) for x, y in PLACE.findall(msg)]


def check(msg: str, *, part: str | None = None, sheet: int | None = None, at=None, do: str) -> None:
    """The message names the part, the sheet, a place (exactly ``at``, or inside the box ``at``), and what to do."""
    if part is not None:
        assert f"'{part}'" in msg, msg
    if sheet is not None:
        assert re.search(rf"\bsheet {sheet}\b", msg), msg
    if at is not None:
        found = places(msg)
        assert found, f"no (x, y) with one decimal in: {msg}"
        if len(at) == 2:
            assert tuple(at) in found, msg
        else:  # a box (x0, y0, x1, y1) the named place must lie in
            x0, y0, x1, y1 = at
            assert any(x0 <= x <= x1 and y0 <= y <= y1 for x, y in found), msg
    assert do in msg, msg


def rect(stack, x0, y0, x1, y1, sheets, name):
    return stack.extrude(Pos((x0 + x1) / 2, (y0 + y1) / 2) * Rectangle(x1 - x0, y1 - y0), sheets=sheets, name=name)


@pytest.fixture
def stack():
    s = Stack(sheets=3, thickness=3, size=(100, 50), name="errs")
    rect(s, 10, 10, 30, 30, (0, 1), "base")
    rect(s, 60, 10, 80, 30, 2, "lid")
    return s


@pytest.fixture
def unchanged(stack, stack_state):
    """Asserts, after the test body, that the stack is as the fixture built it."""
    before = stack_state(stack)
    yield stack
    assert stack_state(stack) == before
    assert [p.name for p in stack.parts] == ["base", "lid"]


def test_every_error_is_a_stack_error():
    for cls in (StackDefinitionError, PartError, OverlapError, SketchError, BodyError):
        assert issubclass(cls, StackError)
    assert issubclass(OverlapError, PartError) and issubclass(SketchError, PartError)
    assert errors.fmt_point(1.25, -3.0) == "(1.2, -3.0)"


# -- overlapping parts ------------------------------------------------------------------------


def test_overlap_names_both_parts_the_sheet_and_the_place(unchanged):
    with pytest.raises(OverlapError) as e:
        rect(unchanged, 25, 20, 45, 40, 1, "arm")  # overlaps base over x 25..30, y 20..30
    check(str(e.value), part="arm", sheet=1, at=(27.5, 25.0), do="make them disjoint")
    assert "'base'" in str(e.value) and "50.00 mm^2" in str(e.value)
    with pytest.raises(BodyError):
        unchanged.part("arm")  # not registered


def test_overlap_only_in_the_top_sheet_of_a_span(unchanged):
    with pytest.raises(OverlapError) as e:
        rect(unchanged, 70, 20, 90, 40, (1, 2), "riser")  # clear of base in sheet 1, into lid in sheet 2
    check(str(e.value), part="riser", sheet=2, at=(70, 20, 80, 30), do="put them on different sheets")
    assert "'lid'" in str(e.value)


def test_touching_is_not_overlapping(stack):
    rect(stack, 30, 10, 50, 30, 0, "neighbour")  # shares x = 30 with base
    assert [p.name for p in stack.parts] == ["base", "lid", "neighbour"]


# -- outside the work area ------------------------------------------------------------------


@pytest.mark.parametrize(
    "box,sheet,inside",
    [
        ((90, 20, 110, 30), 0, (100, 20, 110, 30)),  # past x = 100
        ((-6, 35, 4, 45), 1, (-6, 35, 0, 45)),  # left of x = 0
        ((40, 45, 50, 55), 2, (40, 50, 50, 55)),  # above y = 50
    ],
)
def test_outside_the_work_area(unchanged, box, sheet, inside):
    with pytest.raises(PartError) as e:
        rect(unchanged, *box, sheet, "stray")
    check(str(e.value), part="stray", sheet=sheet, at=inside, do="move it inside (0, 0)..(100, 50)")
    assert "100 x 50 mm work area" in str(e.value)


def test_added_shape_outside_the_stack_height(unchanged):
    with pytest.raises(PartError) as e:
        unchanged.add(Pos(50, 25, 13.5) * Box(10, 10, 3), name="floating")  # z 12..15, stack is 9 tall
    check(str(e.value), part="floating", at=(50.0, 25.0), do="move it into the stack")
    assert "outside the stack (0 .. 9.000 mm)" in str(e.value)


# -- not snapped -----------------------------------------------------------------------------


def test_top_face_inside_a_sheet(unchanged):
    with pytest.raises(PartError) as e:
        unchanged.add(Pos(50, 25, 2.5) * Box(10, 10, 5), name="tall")  # z 0..5: top inside sheet 1
    check(str(e.value), part="tall", sheet=1, at=(50.0, 25.0), do="snap it to a sheet boundary")
    assert "z = 5.000 mm" in str(e.value) and "(sheet boundaries 3.000 and 6.000)" in str(e.value)


def test_bottom_face_inside_a_sheet_of_unequal_sheets():
    s = Stack(thickness=[2, 3, 5, 1.5], size=(100, 50))
    with pytest.raises(PartError) as e:
        s.add(Pos(40, 20, 5.5) * Box(10, 10, 9), name="offset")  # z 1..10: bottom inside sheet 0
    check(str(e.value), part="offset", sheet=0, at=(40.0, 20.0), do="stack.extrude(sketch, sheets=...)")
    assert "z = 1.000 mm" in str(e.value) and "(sheet boundaries 0.000 and 2.000)" in str(e.value)
    assert s.parts == []


def test_snap_tolerance_is_honoured():
    s = Stack(sheets=2, thickness=3, size=(100, 50))
    s.add(Pos(40, 20, 1.5 + 2e-4) * Box(10, 10, 3), name="close")  # within snap = 1e-3
    assert (s.part("close").lo, s.part("close").hi) == (0, 0)
    with pytest.raises(PartError, match="z = 0.005 mm inside sheet 0"):  # its bottom, found first
        s.add(Pos(60, 20, 1.5 + 5e-3) * Box(10, 10, 3), name="off")


# -- side faces that are not vertical -----------------------------------------------------------


def test_tapered_side_faces(unchanged):
    wedge = Pos(0, 0, 6) * extrude(Pos(50, 25) * Rectangle(10, 10), amount=3, taper=5)  # sheet 2
    with pytest.raises(PartError) as e:
        unchanged.add(wedge, name="wedge")
    check(str(e.value), part="wedge", sheet=2, at=(44, 19, 56, 31), do="remove the taper")
    assert "tapered side face" in str(e.value)


def test_chamfered_top_edges(unchanged):
    block = Pos(50, 25, 4.5) * Box(10, 10, 3)  # sheet 1
    with pytest.raises(PartError) as e:
        unchanged.add(chamfer(block.edges().group_by(Axis.Z)[-1], length=0.5), name="bevel")
    check(str(e.value), part="bevel", sheet=1, at=(44, 19, 56, 31), do="chamfer")
    assert "chamfered side face" in str(e.value)


def test_filleted_top_edges(unchanged):
    block = Pos(50, 25, 1.5) * Box(10, 10, 3)
    with pytest.raises(PartError) as e:
        unchanged.add(fillet(block.edges().group_by(Axis.Z)[-1], radius=1), name="pebble")
    check(str(e.value), part="pebble", sheet=0, at=(44, 19, 56, 31), do="fillet")
    assert "filleted" in str(e.value) and "side faces must be vertical" in str(e.value)


def test_a_cone_is_tapered(unchanged):
    from build123d import Cone

    with pytest.raises(PartError) as e:
        unchanged.add(Pos(50, 25, 1.5) * Cone(5, 4, 3), name="cone")
    check(str(e.value), part="cone", sheet=0, at=(44, 19, 56, 31), do="remove the taper")
    assert "tapered side face" in str(e.value)


# -- empty stack ------------------------------------------------------------------------------


def test_empty_stack_has_no_sheet_maps():
    s = Stack(sheets=2, thickness=3, name="nothing")
    for call in (lambda: s.sheet_map(0), s.sheet_maps, s.summary):
        with pytest.raises(StackDefinitionError) as e:
            call()
        assert "stack 'nothing' has no parts: add some with stack.extrude(...) or stack.add(...)" in str(e.value)
    assert s.bodies == [] and s.touching() == []


def test_empty_part(unchanged):
    with pytest.raises(PartError) as e:
        unchanged.add(Pos(50, 25, 1.5) * Box(10, 10, 3) - Pos(50, 25, 1.5) * Box(12, 12, 4), name="void")
    assert "'void' is empty" in str(e.value) and "check the booleans" in str(e.value)


# -- the stack's own numbers -------------------------------------------------------------------


@pytest.mark.parametrize(
    "kwargs,sheet,text",
    [
        (dict(sheets=2, thickness=0), 0, "thickness of sheet 0 must be a finite positive number of mm, at most 100, got 0:"),
        (dict(sheets=2, thickness=-3), 0, "got -3:"),
        (dict(thickness=[3, 3, -0.5]), 2, "got -0.5:"),
        (dict(thickness=[3, math.nan]), 1, "got nan:"),
    ],
)
def test_non_positive_thickness(kwargs, sheet, text):
    with pytest.raises(StackDefinitionError) as e:
        Stack(**kwargs)
    check(str(e.value), sheet=sheet, do="give every sheet a positive thickness")
    assert text in str(e.value)


@pytest.mark.parametrize("sheets", [0, -2, 2.5, True, "3"])
def test_bad_sheet_count(sheets):
    with pytest.raises(StackDefinitionError) as e:
        Stack(sheets=sheets, thickness=3)
    check(str(e.value), do="give at least one sheet")
    assert f"got {sheets!r}" in str(e.value)


def test_empty_thickness_list():
    with pytest.raises(StackDefinitionError, match="got 0: give at least one sheet"):
        Stack(thickness=[])


@pytest.mark.parametrize("size", [(0, 50), (100, -1)])
def test_bad_work_area(size):
    with pytest.raises(StackDefinitionError, match=r"work area's (width|height) \(size\) must be a finite positive"):
        Stack(size=size)


def test_bad_tolerance():
    with pytest.raises(StackDefinitionError, match="tolerance must be a finite number of mm from 0.0001 to 1, got 0"):
        Stack(tolerance=0)


# -- sketches ---------------------------------------------------------------------------------


def test_sketch_not_horizontal(unchanged):
    with pytest.raises(SketchError) as e:
        unchanged.extrude(Plane.YZ * Pos(30, 2) * Rectangle(10, 2), sheets=(1, 2), name="fin")
    check(str(e.value), part="fin", at=(0.0, 30.0), do="draw it on Plane.XY")
    assert "on sheets 1-2" in str(e.value) and "not horizontal" in str(e.value)


def test_sketch_tilted_a_little_is_not_horizontal(unchanged):
    tilted = Plane.XY.rotated((2, 0, 0)) * Pos(50, 25) * Rectangle(10, 10)
    with pytest.raises(SketchError) as e:
        unchanged.extrude(tilted, sheets=0, name="tilt")
    check(str(e.value), part="tilt", sheet=0, at=(44, 19, 56, 31), do="draw it on Plane.XY")


def test_sketch_not_planar(unchanged):
    side = (Pos(50, 25, 0) * Cylinder(5, 3)).faces().filter_by(GeomType.CYLINDER)[0]
    with pytest.raises(SketchError) as e:
        unchanged.extrude(side, sheets=2, name="drum")
    check(str(e.value), part="drum", sheet=2, at=(44, 19, 56, 31), do="draw it on Plane.XY")
    assert "not planar" in str(e.value)


def test_sketch_faces_at_two_heights(unchanged):
    from build123d import Sketch

    two = Sketch([(Pos(40, 25) * Rectangle(4, 4)).face(), (Pos(60, 25, 2) * Rectangle(4, 4)).face()])
    with pytest.raises(SketchError) as e:
        unchanged.extrude(two, sheets=0, name="split")
    check(str(e.value), part="split", sheet=0, at=(38, 23, 62, 27), do="keep them in one plane")


def test_extrude_something_that_is_not_a_sketch(unchanged):
    with pytest.raises(SketchError, match=r"part 'wire': stack.extrude needs a Sketch or Face, got int"):
        unchanged.extrude(42, sheets=0, name="wire")


def test_add_something_that_is_not_a_shape(unchanged):
    with pytest.raises(PartError, match=r"part 'junk': cannot add a str: give a build123d shape or a CadQuery object"):
        unchanged.add("box", name="junk")


# -- names --------------------------------------------------------------------------------------


def test_name_used_twice_by_extrude(unchanged):
    with pytest.raises(PartError) as e:
        unchanged.extrude(Pos(50, 25) * Circle(5), sheets=0, name="base")
    check(str(e.value), part="base", at=(20.0, 20.0), do="give each part its own name")
    assert "used twice" in str(e.value) and "sheets 0-1" in str(e.value)
    assert unchanged.part("base").footprints[0].bounds == (10, 10, 30, 30)  # the first 'base' is kept


def test_name_used_twice_by_add(unchanged):
    with pytest.raises(PartError) as e:
        unchanged.add(Pos(50, 25, 1.5) * Box(4, 4, 3), name="lid")
    check(str(e.value), part="lid", sheet=2, at=(70.0, 20.0), do="give each part its own name")


def test_name_used_twice_within_a_colour_compound(stack, stack_state):
    from build123d import Compound

    rect(stack, 40, 40, 45, 45, 0, "kit.1")
    before = stack_state(stack)
    kids = Compound(children=[Pos(50, 25, 1.5) * Box(4, 4, 3), Pos(60, 25, 1.5) * Box(4, 4, 3)])
    with pytest.raises(PartError) as e:
        stack.add(kids, name="kit", bodies_by="color")
    check(str(e.value), part="kit.1", sheet=0, at=(42.5, 42.5), do="give each part its own name")
    assert stack_state(stack) == before  # kit.0 was not added either


# -- sheets out of range --------------------------------------------------------------------


@pytest.mark.parametrize("sheets", [3, -1, (2, 1), (0, 3), (-1, 0)])
def test_sheets_out_of_range(unchanged, sheets):
    with pytest.raises(PartError) as e:
        unchanged.extrude(Pos(50, 25) * Rectangle(10, 10), sheets=sheets, name="ghost")
    check(str(e.value), part="ghost", at=(50.0, 25.0), do="choose sheets between 0 and 2")
    assert f"sheets={sheets!r} is not in this stack, which has sheets 0..2" in str(e.value)


@pytest.mark.parametrize("sheets", ["ab", (0, 1, 2), 1.5, None, True])
def test_sheets_not_an_index_or_pair(unchanged, sheets):
    with pytest.raises(PartError) as e:
        unchanged.extrude(Pos(50, 25) * Rectangle(10, 10), sheets=sheets, name="ghost")
    check(str(e.value), part="ghost", at=(50.0, 25.0), do="give e.g. sheets=0 or sheets=(0, 2)")


# -- the model-file cases ---------------------------------------------------------------------

CASE_FILES = sorted(CASES.glob("*.py"))


def expectation(path: Path) -> list[str]:
    line = next(l for l in path.read_text().splitlines() if l.startswith("# expect:"))
    return [f.strip() for f in line.removeprefix("# expect:").split("|")]


def test_there_is_a_case_per_failure_mode():
    names = {p.stem for p in CASE_FILES}
    assert names >= {
        "overlap", "outside_work_area", "not_snapped", "tapered", "chamfered", "filleted", "empty_stack",
        "bad_thickness", "zero_sheets", "not_horizontal", "not_planar", "name_twice", "syntax_error",
        "no_stack", "sheets_out_of_range", "ok_two_sheets", "typo_keyword", "weld_apart",
    }  # fmt: skip


@pytest.mark.parametrize("path", CASE_FILES, ids=[p.stem for p in CASE_FILES])
def test_case_file(path):
    kind, *fragments = expectation(path)
    if kind == "SyntaxError":
        with pytest.raises(SyntaxError) as e:
            compile(path.read_text(), str(path), "exec")
        assert f"line {e.value.lineno}" in fragments
        return

    def build():
        ns = run_model(path)
        stacks = [v for v in ns.values() if isinstance(v, Stack)]
        for s in stacks:
            s.sheet_maps()
            if kind == "PlanError":  # what no plan can make is found at compile
                s.compile()
        return stacks

    if kind == "no Stack":
        assert build() == []
    elif kind == "ok":
        (s,) = build()
        names = fragments[0].removeprefix("bodies ").split(", ")
        assert [b.name for b in s.bodies] == names
    else:
        with pytest.raises(getattr(errors, kind)) as e:
            build()
        assert type(e.value).__name__ == kind
        msg = str(e.value)
        for f in fragments:
            assert f in msg, f"{f!r} not in {msg!r}"


def test_ok_two_sheets_regions():
    (s,) = [v for v in run_model(CASES / "ok_two_sheets.py").values() if isinstance(v, Stack)]
    m0, m1 = s.sheet_maps()
    assert m0.labels == ["plate", None] and m0.area("plate") == pytest.approx(2400)
    assert m1.labels == ["plate", "tile", None]
    assert m1.area("plate") == pytest.approx(600) and m1.area("tile") == pytest.approx(100)
    assert m1.area(None) == pytest.approx(6000 - 700)
