"""Features narrower than the kerf (docs/process.md, Outcome; issue 12, item 6): compile refuses a
gap between two bodies, a hole or slot in a body and a sliver of a body thinner than the kerf,
per sheet, with its place and size; an edge two bodies share directly is the kerf's running
clearance, not a gap. ``allow_subkerf = true`` in the material profile makes them warnings."""

from __future__ import annotations

import re
from importlib import resources

import pytest
from build123d import Circle, Pos, Rectangle
from click.testing import CliRunner

from stackcad import Stack, StackError
from stackcad.errors import PlanError
from stackcad.machine.profiles import load_material

KERF = 0.2  # acrylic-3mm, the shipped profile of 3 mm sheets


def rect(stack, x0, y0, x1, y1, name, sheets=0):
    return stack.extrude(Pos((x0 + x1) / 2, (y0 + y1) / 2) * Rectangle(x1 - x0, y1 - y0), sheets=sheets, name=name)


def two_blocks(gap: float, sheets: int = 1) -> Stack:
    """Two bodies side by side, ``gap`` mm apart along x = 40 (y 10..40), through every sheet."""
    stack = Stack(sheets=sheets, thickness=3, size=(100, 60), name="blocks")
    every = tuple(range(sheets)) if sheets > 1 else 0
    rect(stack, 10, 10, 40, 40, "left", every)
    rect(stack, 40 + gap, 10, 70, 40, "right", every)
    return stack


def refusal(stack: Stack, **kw) -> str:
    with pytest.raises(PlanError) as e:
        stack.compile(**kw)
    assert isinstance(e.value, StackError)
    return str(e.value)


def places(msg: str) -> list[tuple[float, float]]:
    return [(float(x), float(y)) for x, y in re.findall(r"\((-?\d+\.\d), (-?\d+\.\d)\)", msg)]


def test_two_bodies_a_twentieth_apart_are_refused_naming_both_the_sheet_the_place_and_the_size():
    msg = refusal(two_blocks(0.05))
    assert "'left'" in msg and "'right'" in msg, msg
    assert re.search(r"\bsheet 0\b", msg), msg
    assert "0.05 mm" in msg and "0.2 mm kerf" in msg, msg
    # the place lies in the gap, between the blocks
    assert any(39.9 <= x <= 40.2 and 10 <= y <= 40 for x, y in places(msg)), msg
    assert "widen the gap to at least 0.2 mm" in msg and "make the parts touch" in msg, msg


def test_the_gap_is_refused_in_every_sheet_it_crosses():
    msg = refusal(two_blocks(0.05, sheets=2))
    assert re.search(r"\bsheet 0\b", msg) and re.search(r"\bsheet 1\b", msg), msg


def test_a_tenth_mm_hole_in_a_plate_is_refused():
    stack = Stack(sheets=1, thickness=3, size=(100, 60), name="pinhole")
    stack.extrude(Pos(30, 30) * Rectangle(40, 40) - Pos(30, 30) * Circle(0.05), sheets=0, name="plate")
    msg = refusal(stack)
    assert "hole" in msg and "'plate'" in msg and re.search(r"\bsheet 0\b", msg), msg
    assert (30.0, 30.0) in places(msg), msg
    assert "widen it to at least 0.2 mm" in msg, msg


def test_a_narrow_slot_cut_into_a_plate_is_refused():
    stack = Stack(sheets=1, thickness=3, size=(100, 60), name="slot")
    stack.extrude(Pos(30, 30) * Rectangle(40, 40) - Pos(30, 15) * Rectangle(0.1, 10), sheets=0, name="plate")
    msg = refusal(stack)
    assert "slot" in msg and "'plate'" in msg and "0.1 mm" in msg, msg
    assert any(29.9 <= x <= 30.1 and 10 <= y <= 20 for x, y in places(msg)), msg


def test_a_tenth_mm_wide_body_sliver_is_refused():
    stack = Stack(sheets=1, thickness=3, size=(100, 60), name="sliver")
    stack.extrude(Pos(30, 30) * Rectangle(40, 40) + Pos(55, 30) * Rectangle(10, 0.1), sheets=0, name="plate")
    msg = refusal(stack)
    assert "sliver" in msg and "'plate'" in msg and "0.1 mm" in msg and re.search(r"\bsheet 0\b", msg), msg
    assert any(50 <= x <= 60 and 29.9 <= y <= 30.1 for x, y in places(msg)), msg
    assert "make it at least 0.2 mm wide" in msg, msg


def test_touching_loose_parts_sharing_an_edge_are_accepted():
    stack = Stack(sheets=1, thickness=3, size=(100, 60), name="lever")
    rect(stack, 10, 10, 40, 40, "host")
    stack.loosen(rect(stack, 40, 15, 60, 30, "lever"))
    assert len(stack.bodies) == 2
    job = stack.compile()
    assert not [w for w in job.warnings if "kerf" in w]
    assert job.verify().ok


def test_an_axle_loose_in_a_hole_of_its_own_radius_is_accepted():
    stack = Stack(sheets=1, thickness=3, size=(100, 60), name="axle")
    stack.extrude(Pos(30, 30) * Rectangle(40, 40) - Pos(30, 30) * Circle(5), sheets=0, name="host")
    stack.loosen(stack.extrude(Pos(30, 30) * Circle(5), sheets=0, name="axle"))
    stack.compile()


def test_an_axle_with_a_clearance_narrower_than_the_kerf_is_refused():
    stack = Stack(sheets=1, thickness=3, size=(100, 60), name="axle")
    stack.extrude(Pos(30, 30) * Rectangle(40, 40) - Pos(30, 30) * Circle(5.05), sheets=0, name="host")
    stack.loosen(stack.extrude(Pos(30, 30) * Circle(5), sheets=0, name="axle"))
    msg = refusal(stack)
    assert "'axle' and 'host'" in msg and "0.05 mm" in msg, msg


@pytest.mark.parametrize("gap", [0.3, KERF])
def test_a_gap_of_the_kerf_or_more_is_accepted(gap):
    job = two_blocks(gap).compile()
    assert not [w for w in job.warnings if "kerf" in w]


def test_a_body_near_the_sheet_edge_makes_no_gap():
    stack = Stack(sheets=1, thickness=3, size=(100, 60), name="edge")
    rect(stack, 0.05, 10, 40, 40, "edgy")
    stack.compile()


def allow_profile(tmp_path, allow: str = "true"):
    text = (resources.files("stackcad.machine.profiles") / "materials" / "acrylic-3mm.toml").read_text()
    assert "allow_subkerf = false" in text
    path = tmp_path / "lenient.toml"
    path.write_text(text.replace("allow_subkerf = false", f"allow_subkerf = {allow}"))
    return path


def test_allow_subkerf_turns_the_refusal_into_a_listed_warning(tmp_path):
    path = allow_profile(tmp_path)
    assert load_material(path).allow_subkerf and not load_material("acrylic-3mm").allow_subkerf
    job = two_blocks(0.05).compile(material=path)
    (warning,) = [w for w in job.warnings if "kerf" in w]
    assert "'left'" in warning and "'right'" in warning and "0.05 mm" in warning and "sheet 0" in warning
    assert warning in job.report()


def test_allow_subkerf_must_be_a_boolean(tmp_path):
    from stackcad.errors import ProfileError

    with pytest.raises(ProfileError, match="allow_subkerf"):
        load_material(allow_profile(tmp_path, '"yes"'))


def test_allow_subkerf_survives_the_profile_writer(tmp_path):
    from stackcad.machine.profiles.writer import material_toml

    mine = load_material(allow_profile(tmp_path))
    again = tmp_path / "again.toml"
    again.write_text(material_toml(mine))
    assert load_material(again).allow_subkerf


def test_a_refused_build_writes_no_files(tmp_path):
    from stackcad.cli import main

    model = tmp_path / "model.py"
    model.write_text(
        "from build123d import Pos, Rectangle\n"
        "from stackcad import Stack\n"
        "stack = Stack(sheets=1, thickness=3, size=(100, 60), name='blocks')\n"
        "stack.extrude(Pos(25, 25) * Rectangle(30, 30), sheets=0, name='left')\n"
        "stack.extrude(Pos(55.05, 25) * Rectangle(30, 30), sheets=0, name='right')\n"
    )
    out = tmp_path / "out"
    result = CliRunner().invoke(main, ["build", str(model), "-o", str(out)])
    assert result.exit_code == 2, result.output
    assert "narrower than the 0.2 mm kerf" in result.output and "'left'" in result.output
    assert not out.exists()
