"""One small stack per master, showing it in use: the previews, ``stackcad masters show`` and
the tests build these.

Each ``<master>_example(**params)`` returns ``(stack, placed)``: a stack of 3 mm sheets
with the master placed on it with its defaults (``params`` override them) and the host
parts it needs, written the way a user's model script would be.
"""

from __future__ import annotations

from stackcad import Stack

from .axles import axle_with_cover, pin_joint
from .base import stadium
from .gears import gear_pair, spur_gear
from .linkages import crank_and_link
from .racks import rack_and_pinion
from .ratchets import ratchet_and_pawl
from .sliders import slider_in_rail
from .springs import flexure_spring


def _plate(cx: float, cy: float, w: float, h: float):
    from build123d import Pos, Rectangle

    return Pos(cx, cy) * Rectangle(w, h)


def _lever(a, b, width: float):
    return stadium(a, b, width / 2)


def axle_with_cover_example(**params):
    """A pair of levers like the paper's scissors: the top one turns on the axle."""
    stack = Stack(sheets=3, thickness=3.0, size=(120, 40), name="axle_with_cover")
    outline = _lever((15, 20), (105, 20), 14)
    stack.extrude(outline, sheets=0, name="bottom_lever")
    axle = axle_with_cover(stack, (60, 20), **params)
    axle.host(outline, name="top_lever")
    return stack, axle


def pin_joint_example(**params):
    """Two links on a pin fixed to a ground link below, a head on top."""
    stack = Stack(sheets=4, thickness=3.0, size=(120, 50), name="pin_joint")
    stack.extrude(_lever((15, 25), (45, 25), 16), sheets=0, name="ground")
    pin = pin_joint(stack, (45, 25), **params)
    pin.host(_lever((45, 25), (100, 40), 10), sheets=pin.sheets[0], name="link_a")
    if pin.sheets[1] > pin.sheets[0]:
        pin.host(_lever((45, 25), (100, 10), 10), sheets=pin.sheets[1], name="link_b")
    return stack, pin


def spur_gear_example(**params):
    """A gear turning on an axle fixed to a base plate, in a frame welded to the base."""
    stack = Stack(sheets=3, thickness=3.0, size=(80, 60), name="spur_gear")
    plate = _plate(40, 30, 74, 54)
    stack.extrude(plate, sheets=0, name="base")
    axle = axle_with_cover(stack, (40, 30), radius=4.0)
    gear = spur_gear(stack, axle, **params)
    gear.host(plate, name="frame")
    return stack, gear


def gear_pair_example(**params):
    """Two meshing gears, each on an axle fixed to the base."""
    stack = Stack(sheets=3, thickness=3.0, size=(90, 56), name="gear_pair")
    stack.extrude(_plate(45, 28, 84, 50), sheets=0, name="base")
    pair = gear_pair(stack, (32, 28), sheets=1, **params)
    for gear in (pair.driver, pair.driven):
        if gear.bore_radius:
            axle_with_cover(stack, gear, cover_size=2 * gear.bore_radius + 4)
    return stack, pair


def rack_and_pinion_example(**params):
    """A pinion on an axle drives a rack held by a rail and a cover strip."""
    stack = Stack(sheets=3, thickness=3.0, size=(90, 50), name="rack_and_pinion")
    stack.extrude(_plate(45, 25, 84, 44), sheets=0, name="base")
    axle = axle_with_cover(stack, (45, 32), radius=3.0)
    rp = rack_and_pinion(stack, axle, **params)
    return stack, rp


def slider_in_rail_example(**params):
    """A block in a rail on a base plate, held down by two cover strips."""
    stack = Stack(sheets=3, thickness=3.0, size=(90, 40), name="slider_in_rail")
    stack.extrude(_plate(45, 20, 84, 34), sheets=0, name="base")
    slider = slider_in_rail(stack, (35, 20), **params)
    return stack, slider


def flexure_spring_example(**params):
    """A serpentine spring in a frame, over a base with a pocket under its beams."""
    stack = Stack(sheets=2, thickness=3.0, size=(70, 44), name="flexure_spring")
    spring = flexure_spring(stack, (12, 22), **params)
    plate = _plate(35, 22, 64, 38)
    s = spring.sheets[0]
    if s >= 1:
        spring.host(plate, sheets=s - 1, name="base")
    spring.host(plate, name="frame")
    return stack, spring


def ratchet_and_pawl_example(**params):
    """A ratchet wheel on an axle, its pawl anchored to the base, which is cut away under the pawl."""
    stack = Stack(sheets=3, thickness=3.0, size=(80, 50), name="ratchet_and_pawl")
    axle = axle_with_cover(stack, (50, 20), radius=3.0, below=())
    ratchet = ratchet_and_pawl(stack, axle, **params)
    plate = _plate(40, 23, 74, 42)
    axle.host(plate - ratchet.keepout(0), sheets=0, name="base")
    return stack, ratchet


def crank_and_link_example(**params):
    """A crank on a base drives a link (a horse toy's leg drive)."""
    stack = Stack(sheets=5, thickness=3.0, size=(90, 40), name="crank_and_link")
    stack.extrude(_plate(38, 20, 64, 34), sheets=0, name="base")
    crank = crank_and_link(stack, (22, 20), **params)
    return stack, crank


EXAMPLES = {
    "axle_with_cover": axle_with_cover_example,
    "pin_joint": pin_joint_example,
    "spur_gear": spur_gear_example,
    "gear_pair": gear_pair_example,
    "rack_and_pinion": rack_and_pinion_example,
    "slider_in_rail": slider_in_rail_example,
    "flexure_spring": flexure_spring_example,
    "ratchet_and_pawl": ratchet_and_pawl_example,
    "crank_and_link": crank_and_link_example,
}
"""Master name -> its example builder."""
