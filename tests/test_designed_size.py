"""Parts at their designed size, and interior welds no longer than the strength asked.

- An axle ringed by a loose part (a *pin*) is welded by the paper's spiral, its circle cut:
  no release trims the bore, so the clearance is one kerf. ``spiral=False`` keeps the
  circle weld, and verify warns that its release trims the part round it.
- A release that must trim a body is a warning naming the body, sheet, depth and length.
- An interior weld sized to a strength asked is a few dashes of the inset ring, each needed.

(The examples' simulated outlines are compared with their designs in test_examples.py.)
"""

from __future__ import annotations

import json
import re

import pytest
from build123d import Circle, Pos, Rectangle
from shapely.geometry import Point

from stackcad import Stack
from stackcad.simulate import UNDERSIZE


def pivot(spiral=None) -> Stack:
    """A plate (sheet 0), a lever turning on an axle (sheet 1), the axle's cover (sheet 2)."""
    stack = Stack(sheets=3, thickness=3, size=(100, 60), name="pivot")
    stack.extrude(Pos(50, 30) * Rectangle(90, 50), sheets=0, name="plate")
    hole = Pos(30, 30) * Circle(4)
    lever = stack.extrude(Pos(45, 30) * Rectangle(50, 14) - hole, sheets=1, name="lever")
    axle = stack.extrude(hole, sheets=1, name="axle")
    stack.extrude(Pos(30, 30) * Circle(6), sheets=2, name="cover")
    stack.loosen(lever)
    if spiral is not None:
        stack.weld(axle, "plate", spiral=spiral)
    return stack


def drawer_box(strength=None) -> Stack:
    stack = Stack(sheets=4, thickness=3, size=(100, 80), name="drawer_box")
    stack.extrude(Pos(50, 40) * Rectangle(80, 60), sheets=0, name="bottom")
    stack.extrude(Pos(50, 40) * (Rectangle(80, 60) - Rectangle(60, 40)), sheets=(1, 2), name="walls")
    stack.loosen(stack.extrude(Pos(50, 40) * Rectangle(50, 30), sheets=1, name="drawer"))
    # overhanging the walls, so only an inset ring (or its dashes) inside the overlap welds it
    stack.extrude(Pos(50, 40) * Rectangle(90, 70), sheets=3, name="lid")
    if strength is not None:
        stack.weld("walls", "lid", strength=strength)
    return stack


def _bore(outcome):
    """The lever's bore as made (the largest piece of its material in sheet 1, its one hole)."""
    made = outcome.material("lever", 1)
    (hole,) = max(getattr(made, "geoms", [made]), key=lambda g: g.area).interiors
    return hole


def _undersize(outcome):
    return [p for p in outcome.warnings if p.kind == UNDERSIZE]


def test_a_pin_gets_the_papers_spiral_and_its_bore_keeps_its_size():
    job = pivot().compile()
    outcome = job.verify()
    assert outcome.ok, outcome.problems
    (spiral,) = [op for op in job.ops if op.kind == "weld" and op.sheet == 1]  # the cover's ring welds sheet 2
    assert not spiral.closed and spiral.sheet == 1 and "spiral" in spiral.note
    circle = next(op for op in job.ops if op.kind == "cut" and op.sheet == 1 and op.closed and op.length < 30)
    assert not [op for op in job.ops if op.kind == "release" and op.parent == circle.id and op.sheet == 1]
    assert not _undersize(outcome)
    # the lever's bore, as made: the axle's radius plus half a kerf, all round
    bore = _bore(outcome)
    radii = [Point(p).distance(Point(30, 30)) for p in bore.coords]
    assert min(radii) == pytest.approx(4 + job.process.kerf / 2, abs=0.01)
    assert max(radii) == pytest.approx(4 + job.process.kerf / 2, abs=0.01)


def test_spiral_false_keeps_the_circle_weld_and_warns_of_the_trimmed_bore():
    job = pivot(spiral=False).compile()
    outcome = job.verify()
    assert outcome.ok, outcome.problems
    (weld,) = [op for op in job.ops if op.kind == "weld" and op.sheet == 1]
    assert weld.closed and weld.sheet == 1
    (warning,) = _undersize(outcome)
    assert warning.bodies == ("lever",) and warning.sheet == 1
    depth = float(re.search(r"up to ([\d.]+) mm", warning.message)[1])
    # the release's far edge: its offset and half its kerf in from the circle (half a kerf of
    # it is the clearance the cut on the line leaves anyway)
    assert depth == pytest.approx(job.process.release_offset + job.process.kerf / 2, abs=0.02)
    assert "release" in warning.message and "earlier stage" in warning.message
    bore = _bore(outcome)
    radii = [Point(p).distance(Point(30, 30)) for p in bore.coords]
    assert max(radii) == pytest.approx(4 + job.process.kerf / 2 + job.process.release_offset, abs=0.02)


def test_spiral_must_be_true_false_or_none():
    with pytest.raises(Exception, match="spiral must be True, False or None"):
        pivot().weld("axle", "plate", spiral="yes")


def test_an_interior_weld_is_as_long_as_the_strength_asked():
    full = drawer_box().compile()
    sized = drawer_box(strength=60).compile()
    outcome = sized.verify()
    assert outcome.ok, outcome.problems
    rings = [op for op in full.ops if op.kind == "weld" and "ring" in op.note]
    dashes = [op for op in sized.ops if op.kind == "weld" and "ring" in op.note]
    assert len(rings) == 1 and len(dashes) == 4
    per_mm = sized.process.weld_strength_kpa * sized.process.joint_width * 1e-3
    assert sum(op.length for op in dashes) == pytest.approx(1.05 * 60 / per_mm, rel=0.02)
    (request,) = sized.extras["weld_requests"]
    assert request["delivered_n"] >= 60
    # less welding and less healing: the lid's scar is four short dashes, not a ring
    heals = [op for op in sized.ops if op.kind == "heal"]
    assert sum(op.length for op in heals) < 0.2 * rings[0].length
    assert sized.estimate() < full.estimate() - 15


def test_every_dash_is_needed():
    import dataclasses

    job = drawer_box(strength=60).compile()
    dash = next(op for op in job.ops if op.kind == "weld" and "ring" in op.note)
    heal = next(op for op in job.ops if op.kind == "heal" and op.parent == dash.id)
    ops = [op for op in job.ops if op.id not in (dash.id, heal.id)]
    outcome = dataclasses.replace(job, ops=ops).verify()
    assert not outcome.ok
    assert any(p.kind == "weak weld" for p in outcome.errors)


def test_the_scissors_top_blade_keeps_its_size_when_the_bottom_blade_is_cut_first():
    """Shared outlines: one stage trims the upper blade (a warning); the warning's advice works."""

    from conftest import example

    stack = example("scissors").stack
    warnings = _undersize(example("scissors").outcome)
    assert {p.bodies for p in warnings} == {("top_blade",)}
    # the advice keeps the cover's own break: [[0], [1, 2]] would heal the axle's cut in the
    # cover across the gap its release doubles, which the default profile does not allow
    (advice,) = {re.search(r"compile\(stages=(\[.*?\]\])\)", p.message).group(1) for p in warnings}
    assert advice == "[[0], [1], [2]]"
    outcome = stack.compile(stages=json.loads(advice)).verify()
    assert outcome.ok and not _undersize(outcome)


def test_the_advice_names_no_stage_break_the_job_already_has():
    """The horse's stand is trimmed 0.07 mm where the top sheet's weld meets it; its sheet 2
    is laid after sheet 1 already, so an earlier stage is no advice."""
    from conftest import example

    (warning,) = _undersize(example("horse").outcome)
    assert warning.bodies == ("stand",) and warning.sheet == 2
    assert warning.message.endswith("by at least a kerf there") and "compile(stages=" not in warning.message
