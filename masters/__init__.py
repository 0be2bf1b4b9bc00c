"""stackcad master shapes: parametric mechanisms placed on a Stack (installed as ``stackcad.masters``).

Each master is a function ``master(stack, at, *, <dimensions in mm>, name=None, kerf=None)``
that adds its parts to the stack at once and returns a result object (a ``Placed``
dataclass) with the parts it added, its derived dimensions and what hosts must leave free::

    from build123d import Pos, Rectangle
    from stackcad import Stack
    from stackcad.masters import axle_with_cover, spur_gear

    stack = Stack(sheets=3, thickness=3, size=(80, 60))
    plate = Pos(40, 30) * Rectangle(74, 54)
    base = stack.extrude(plate, sheets=0, name="base")
    axle = axle_with_cover(stack, at=(40, 30), radius=4)   # welded to "base", cover in sheet 2
    gear = spur_gear(stack, at=axle, module=1.5, teeth=20)  # on the axle: bore 4, sheet 1
    frame = gear.host(plate, name="frame")                  # plate - gear.clearance, in sheet 1
    print(gear.pitch_radius, gear.base_radius)

The placement rules, the same for every master:

- ``at`` is an (x, y) point in mm, or a placed master: its ``center``, and the defaults it
  implies (a gear at an axle takes the axle's sheets and radius as its sheets and bore; an
  axle at a gear takes the gear's bore as its radius).
- Relations: a part that must come out as its own piece (an axle and its cover, a gear, a
  rack, a slider block, a crank arm) is loosened from everything it touches, now or later
  (``stack.loosen(part)``); the master then welds explicitly what must hold together: its
  own parts, and the parts it is fixed to (``below=``: by default the parts already on the
  stack under it). Fixed members (rails, springs, pawls) weld to what they touch, as any
  part does. ``result.body()`` names a part's body.
- Hosts: parts can neither overlap nor change once added, so a master is placed *before*
  the host parts around it, and a host leaves the master's ``clearance`` free: either
  ``result.host(sketch, sheets=..., name=...)``, which extrudes ``sketch - keepout`` and
  sets the host's relation (a blade around an axle turns: it is loosened from the axle, its
  cover, the part below and the other turning hosts; a plate in the sheet below an axle
  placed with ``below=()`` is welded to it), or ``stack.extrude(sketch - result.clearance)``
  and your own ``stack.weld``/``stack.loosen``. ``clearance`` is the keepout in the
  master's own sheets; ``keepout(sheet)`` gives it for any sheet (covers, or the pocket a
  flexure needs under it).
- Kerf: clearances between loose neighbours follow the laser's kerf (``kerf=``, by default
  ``stack.process.kerf``, 0.2 mm): a turning or sliding part shares its host's edge (the
  kerf is the running clearance), gears and pawls keep a gap of ``kerf + 0.05`` mm so both
  cuts fit in it.
- Checks first: parameters, sheets, the work area and overlaps are checked before any part
  is added; a bad value raises a ``ParameterError`` (naming the parameter and what to
  give), a misfit a ``PlacementError`` (both ``MasterError``, a ``StackError``), and the
  stack is left as it was.

Families (one module each): ``axles`` (axle_with_cover, pin_joint), ``gears`` (spur_gear,
gear_pair, GearPlan), ``racks`` (rack_and_pinion, RackPlan), ``sliders`` (slider_in_rail),
``springs`` (flexure_spring, FlexurePlan), ``ratchets`` (ratchet_and_pawl, RatchetPlan),
``linkages`` (crank_and_link). ``catalogue()`` lists them with their parameters;
``examples`` holds one small stack per master; ``render`` draws a stack's sheets.
"""

from __future__ import annotations

from .axles import AxleWithCover, PinJoint, Pivot, axle_with_cover, pin_joint
from .base import MasterError, ParameterError, Placed, PlacementError
from .catalogue import Master, Parameter, catalogue, master
from .gears import GearPair, GearPlan, SpurGear, gear_pair, spur_gear
from .linkages import CrankAndLink, crank_and_link
from .racks import RackAndPinion, RackPlan, rack_and_pinion
from .ratchets import RatchetAndPawl, RatchetPlan, ratchet_and_pawl
from .sliders import SliderInRail, slider_in_rail
from .springs import Flexure, FlexurePlan, flexure_spring

__all__ = [
    # masters
    "axle_with_cover",
    "pin_joint",
    "spur_gear",
    "gear_pair",
    "rack_and_pinion",
    "slider_in_rail",
    "flexure_spring",
    "ratchet_and_pawl",
    "crank_and_link",
    # results
    "Placed",
    "Pivot",
    "AxleWithCover",
    "PinJoint",
    "SpurGear",
    "GearPair",
    "RackAndPinion",
    "SliderInRail",
    "Flexure",
    "RatchetAndPawl",
    "CrankAndLink",
    # plans
    "GearPlan",
    "RackPlan",
    "FlexurePlan",
    "RatchetPlan",
    # errors
    "MasterError",
    "ParameterError",
    "PlacementError",
    # catalogue
    "Master",
    "Parameter",
    "catalogue",
    "master",
]
