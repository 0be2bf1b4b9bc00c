"""Every master in use: its example stack compiles, verifies, and comes out as designed.

For each master the moving parts come out as pieces of their own (holding nothing else),
the fixed parts in one piece with the host they are fixed to, and nothing is stuck or
trapped (``outcome.ok``). The compiled examples are shared by the module (a compile takes
0.2-2 s).
"""

from __future__ import annotations

import math

import pytest
from conftest import master_example
from shapely.geometry import Point, Polygon
from stackcad.masters import catalogue
from stackcad.masters.base import footprint
from stackcad.masters.examples import EXAMPLES

# master -> (roles that come out loose, {fixed role: host part it is welded to})
DESIGN = {
    "axle_with_cover": (["top_lever"], {"axle": "bottom_lever", "cover": "bottom_lever"}),
    "pin_joint": (["link_a", "link_b"], {"pin": "ground", "head": "ground"}),
    "spur_gear": (["gear"], {}),
    "gear_pair": (["driver", "driven"], {}),
    "rack_and_pinion": (["pinion", "rack"], {"rail": "base", "cover": "base"}),
    "slider_in_rail": (["block"], {"rail": "base", "cover_left": "base", "cover_right": "base"}),
    "flexure_spring": ([], {"spring": "frame"}),
    "ratchet_and_pawl": (["wheel"], {"pawl": "base"}),
    "crank_and_link": (["arm", "link"], {}),
}


@pytest.fixture(scope="session")
def compiled():
    """``compiled(name)``: a master example's stack, placed master, job and outcome (shared, read only)."""

    def get(name):
        built = master_example(name)
        return built.stack, built.placed, built.job, built.outcome

    return get


def test_every_master_has_an_example_and_a_design():
    names = [m.name for m in catalogue()]
    assert sorted(names) == sorted(EXAMPLES) == sorted(DESIGN)


@pytest.mark.parametrize("name", list(DESIGN))
def test_example_compiles_and_verifies(compiled, name):
    stack, placed, job, outcome = compiled(name)
    assert outcome.ok, outcome
    assert not [p for p in outcome.problems if p.kind in ("stuck", "trapped surplus", "split body")]


def _role_part(stack, placed, role):
    """The stack part name of a master's role, or of a host part named ``role``."""
    if role in placed.parts:
        return stack.part(placed.parts[role]).name
    return stack.part(role).name


@pytest.mark.parametrize("name", list(DESIGN))
def test_moving_parts_come_out_loose_and_fixed_parts_welded(compiled, name):
    stack, placed, job, outcome = compiled(name)
    loose, fixed = DESIGN[name]
    bodies = {b.name for b in stack.bodies}
    for role in loose:
        body = stack.body_of(_role_part(stack, placed, role)).name
        (piece,) = outcome.pieces_of(body)
        assert piece.bodies == (body,), f"{role} comes out with {piece.bodies}"
    for role, host in fixed.items():
        part, host_part = _role_part(stack, placed, role), stack.part(host).name
        body = stack.body_of(part).name
        assert body == stack.body_of(host_part).name, f"{role} is not welded to {host}"
        (piece,) = outcome.pieces_of(body)
        assert piece.bodies == (body,)
    # every body of the design comes out as exactly one piece of its own
    for body in bodies:
        assert len(outcome.pieces_of(body)) == 1


def test_axle_is_welded_with_a_spiral_inside_it(compiled):
    stack, axle, job, outcome = compiled("axle_with_cover")
    assert axle.spiral
    inside = Point(axle.center).buffer(axle.radius - 1e-6)
    spirals = [op for op in job.ops if op.kind == "weld" and not op.closed and op.sheet == axle.sheets[0]]
    assert spirals, [(op.kind, op.sheet, op.closed) for op in job.ops]
    assert all(inside.contains(Point(p)) for op in spirals for p in op.points)
    # the circle's weld holds about 1.47 N per mm
    assert axle.weld_length == pytest.approx(2 * math.pi * axle.radius)
    assert axle.holding_force == pytest.approx(axle.weld_length * 1.47)


def test_axle_turns_with_the_kerf_as_running_clearance(compiled):
    stack, axle, job, outcome = compiled("axle_with_cover")
    top = stack.part("top_lever").footprints[axle.sheets[0]]
    (hole,) = top.interiors
    assert math.sqrt(Polygon(hole).area / math.pi) == pytest.approx(axle.radius, abs=0.01)
    assert axle.running_clearance == pytest.approx(job.process.kerf)
    assert axle.turning == ["top_lever"]


def test_pin_joint_links_are_loose_from_each_other(compiled):
    stack, pin, job, outcome = compiled("pin_joint")
    assert pin.links == ["link_a", "link_b"]
    a, b = (stack.body_of(n).name for n in pin.links)
    assert a != b
    assert stack.body_of(pin.parts["pin"]).name == stack.body_of("ground").name


def test_gear_sits_in_its_frame_with_a_gap(compiled):
    stack, gear, job, outcome = compiled("spur_gear")
    frame = stack.part("frame").footprints[gear.sheets[0]]
    teeth = stack.part(gear.parts["gear"]).footprints[gear.sheets[0]]
    assert frame.distance(teeth) == pytest.approx(1.0, abs=0.02)  # frame_gap
    assert stack.body_of("frame").name == stack.body_of("base").name


def test_flexure_has_nothing_of_its_body_under_its_beams(compiled):
    stack, spring, job, outcome = compiled("flexure_spring")
    body = spring.body()
    below = stack.sheet_map(spring.sheets[0] - 1).geometry(body)
    moving = footprint(spring.keepout(spring.sheets[0] - 1))
    assert below.intersection(moving).area < 1e-3
    # the frame welds to the anchor pad only: one piece, and the slots come out
    (piece,) = outcome.pieces_of(body)
    assert piece.bodies == (body,)


def test_ratchet_pawl_clears_the_wheel_and_its_base_is_cut_away(compiled):
    stack, ratchet, job, outcome = compiled("ratchet_and_pawl")
    s = ratchet.sheets[0]
    wheel = stack.part(ratchet.parts["wheel"]).footprints[s]
    pawl = stack.part(ratchet.parts["pawl"]).footprints[s]
    assert wheel.distance(pawl) == pytest.approx(job.process.kerf + 0.05, abs=0.01)
    base = stack.part("base").footprints[s - 1]
    assert base.intersection(footprint(ratchet.keepout(s - 1))).area < 1e-3
    assert ratchet.lift_stress < 25


def test_crank_link_runs_over_the_bearing_cover(compiled):
    stack, crank, job, outcome = compiled("crank_and_link")
    s = crank.sheets[0]
    assert crank.bearing.sheets == (s, s) and crank.crank_pin.sheets == (s + 2, s + 2)
    arm_body = crank.body("arm")
    assert stack.body_of(crank.crank_pin.parts["axle"]).name == arm_body
    assert stack.body_of(crank.bearing.parts["axle"]).name == stack.body_of("base").name
    assert crank.stroke == pytest.approx(2 * crank.throw)
    assert math.dist(crank.link_end, crank.crank_pin.center) == pytest.approx(crank.link_length)


def test_floating_pin_is_a_rivet_every_link_turns_on():
    from build123d import Pos, Rectangle
    from stackcad.masters import pin_joint

    from stackcad import Stack

    stack = Stack(sheets=4, thickness=3.0, size=(90, 40))
    pin = pin_joint(stack, (30, 20), floating=True)
    a = pin.host(Pos(50, 20) * Rectangle(50, 10), sheets=1, name="a")
    b = pin.host(Pos(40, 20) * Rectangle(30, 12), sheets=2, name="b")
    assert set(pin.parts) == {"pin", "head", "head_below"} and pin.below == []
    outcome = stack.compile().verify()
    assert outcome.ok, outcome
    names = {stack.body_of(p).name for p in (a, b, pin.parts["pin"])}
    assert len(names) == 3
    for body in names:
        (piece,) = outcome.pieces_of(body)
        assert piece.bodies == (body,)
