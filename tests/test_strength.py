"""A strength asked for is kept, or refused: ``stack.weld(a, b, strength=N)`` welds at least
N newtons between the parts (outline welds plus a spiral), and an N their overlap cannot
carry is a StackError that says how much it can."""

from __future__ import annotations

import math
import re

import pytest
from build123d import Pos, Rectangle

from stackcad import Stack
from stackcad.errors import BodyError, PlanError


def plate_and_boss(strength=None) -> Stack:
    stack = Stack(sheets=2, thickness=3, size=(60, 40), name="boss")
    plate = stack.extrude(Pos(30, 20) * Rectangle(50, 30), sheets=0, name="plate")
    boss = stack.extrude(Pos(30, 20) * Rectangle(10, 10), sheets=1, name="boss")
    if strength is not None:
        stack.weld(plate, boss, strength=strength)
    return stack


def test_a_strength_the_overlap_can_carry_is_delivered():
    job = plate_and_boss(strength=100).compile()
    assert job.verify().ok
    (joint,) = [j for j in job.joints() if j.kind == "weld"]
    assert joint.strength_n(job.process) >= 100


@pytest.mark.parametrize("asked", [500, 1e9])
def test_a_strength_the_overlap_cannot_carry_is_refused(asked):
    """The issue's case: 500 N on a 10 x 10 mm boss delivered 185 N, silently."""
    with pytest.raises(PlanError) as err:
        plate_and_boss(strength=asked).compile()
    text = str(err.value)
    assert "'plate' (sheet 0) and 'boss' (sheet 1)" in text and f"{asked:g} N asked" in text
    most = float(re.search(r"carries at most (\d+) N", text).group(1))
    # the 40 mm outline and a 1 mm pitch spiral out to r = 4.5: about 40 + pi 4.5^2 mm of weld
    by_hand = (40 + math.pi * 4.5**2) * 1.47
    assert most == pytest.approx(by_hand, rel=0.25) and most < asked
    assert "make the overlap larger" in text and re.search(r"\(\d+\.\d+, \d+\.\d+\)", text)


@pytest.mark.parametrize("bad", [math.inf, math.nan, 0, -5, "100"])
def test_a_strength_that_is_no_force_is_refused_where_it_is_given(bad):
    stack = plate_and_boss()
    with pytest.raises(BodyError, match="finite positive force in N"):
        stack.weld("plate", "boss", strength=bad)


def test_the_report_shows_asked_against_delivered():
    job = plate_and_boss(strength=100).compile()
    (entry,) = job.extras["weld_requests"]
    assert entry["parts"] == ["plate", "boss"] and entry["sheets"] == [0, 1]
    assert entry["asked_n"] == pytest.approx(100) and entry["delivered_n"] >= 100
    assert entry["delivered_n"] == pytest.approx(entry["mm"] * 1.47, rel=1e-3)
    text = job.report()
    assert f"'plate' to 'boss', sheets 0-1: 100 N asked, {entry['delivered_n']:.0f} N delivered" in text


def test_an_interior_weld_counts_its_path_once():
    """Both sides of an interior weld are the same body: its length is path length, not
    twice it (the paper's 1470 kPa is over a 1 mm wide path)."""
    job = plate_and_boss(strength=100).compile()
    spiral = next(op for op in job.ops if op.kind == "weld" and op.declared_severs)
    (joint,) = [j for j in job.joints() if j.kind == "weld"]
    outline = sum(op.length for op in job.ops if op.kind == "weld" and not op.declared_severs)
    assert joint.length <= outline + spiral.length + 1e-6


def test_verify_fails_when_the_ops_no_longer_give_the_strength():
    """The spiral added for 100 N is needed: without it the pieces still hold together, but
    with 58 N, so verify says so (it judges strength asked, not only pieces)."""
    import dataclasses

    job = plate_and_boss(strength=100).compile()
    assert job.verify().ok
    spiral = next(op for op in job.ops if op.kind == "weld" and op.declared_severs)
    weaker = dataclasses.replace(job, ops=[op for op in job.ops if op is not spiral])
    (weak,) = [p for p in weaker.verify().errors if p.kind == "weak weld"]
    assert "between 'plate' and 'boss' (sheets 0-1)" in weak.message and "not the 100 N asked" in weak.message


def test_the_report_lists_healed_length_left_on_visible_faces():
    """A heal in the top sheet shows on the finished face; the horse's flank ring weld is
    healed along about 263 mm of its top sheet."""

    from stackcad.job.report import visible_heals

    from conftest import example

    job = example("horse").job
    top = len(job.sheet_maps) - 1
    heals = sum(op.length for op in job.ops if op.kind == "heal" and op.sheet == top)
    assert visible_heals(job) == {top: pytest.approx(heals)}
    assert f"sheet {top}: {heals:.0f} mm" in job.report()
