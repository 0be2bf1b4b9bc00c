"""Rack and pinion: a loose involute pinion meshing with a loose rack held in a guide.

The rack's form is bd_warehouse's ``RackGearPlan`` (straight flanks at the pressure angle,
the pitch line at the rack's reference height); the pinion is a ``GearPlan``. The kerf
rules of ``gears`` apply: the flanks' normal gap is ``kerf + 0.05`` mm in the designed
position, the backlash is shared between pinion and rack (the rack's teeth are thinned by
moving each flank along the pitch line), and the pitch line sits ``r_p + spread`` from the
pinion's centre. One pinion turn moves the rack ``pi m z`` mm.

The guide is a rail behind the rack (sharing its back edge: the kerf is the sliding
clearance) and a cover strip in the sheet above that laps over the rack's back band; the
rail welds to the parts under it, and to host frames that touch it. Rail and cover stop
short of the rack's ends so no end lies over another. The rack's outline runs partly
under the cover and partly under open air, so the planner cuts the rack's sheet before
the cover's sheet is laid on (it adds the stage break itself).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from stackcad import Stack, suggest_keywords

from .base import (
    Layout,
    ParameterError,
    Placed,
    PointLike,
    SheetsLike,
    degrees,
    free_name,
    kerf_of,
    need_sheet,
    place,
    point,
    positive,
    whole,
)
from .gears import (
    FRAME_GAP,
    MARGIN,
    SpurGear,
    check_backlash,
    check_gear,
    default_backlash,
    gear_result,
    gear_spec,
    lay_gear,
    min_backlash,
)

MAX_RACK_TEETH = 60
"""The most teeth a rack takes: 50 build in about five seconds, 100 in over ten (bd_warehouse's rack
is a boolean per tooth)."""
GUIDE_INSET = 1.0
"""mm the guide's rail and cover stop short of each end of the rack (in its designed place)."""


class RackPlan:
    """The 2D plan of a rack about its pitch line (y = 0), teeth up, centred on x = 0, thinned for backlash.

    Args:
        module: mm.
        teeth: number of teeth, at least 2.
        pressure_angle: degrees. Defaults to 20.
        backlash: tooth thickness removed at the pitch line, mm. Defaults to 0.
        base_height: material below the tooth roots, mm. Defaults to 2 x module.

    Attributes:
        pitch: tooth pitch ``pi m``, mm.
        pitch_length: ``teeth x pitch``, mm.
        addendum, dedendum, base_height: mm.
        tooth_thickness: at the pitch line, ``pitch / 2 - backlash``, mm.
        back: y of the rack's back edge, mm (negative).
        face: the build123d Face.
    """

    def __init__(self, module: float, teeth: int, pressure_angle: float = 20.0, backlash: float = 0.0,
                 base_height: float | None = None, *, master: str = "RackPlan"):
        from bd_warehouse.gear import RackGearPlan
        from build123d import Pos

        self.module, _, self.pressure_angle = check_gear(module, 6, pressure_angle, master)
        self.teeth = whole("rack_teeth", teeth, 2, master, "a rack needs at least 2 teeth", maximum=MAX_RACK_TEETH)
        self.backlash = check_backlash(backlash, master)
        if self.backlash > math.pi * self.module / 4:  # more would thin the teeth to under half their thickness
            raise ParameterError(
                f"{master}: backlash={self.backlash:g} mm takes more than half of each tooth "
                f"({math.pi * self.module / 2:.2f} mm thick at the pitch line): make backlash at most "
                f"{math.pi * self.module / 4:.2f} mm, or module larger"
            )
        self.base_height = 2 * self.module if base_height is None else positive("base_height", base_height, master)
        plan = RackGearPlan(self.module, teeth, self.pressure_angle, base_height=self.base_height)
        self.pitch = plan.pitch
        self.pitch_length = plan.pitch_length
        self.addendum = plan.addendum
        self.dedendum = plan.dedendum
        self.tooth_thickness = self.pitch / 2 - self.backlash
        self.back = -self.dedendum - self.base_height
        b = self.backlash / 2
        face = (Pos(b, 0) * plan) & (Pos(-b, 0) * plan) if b else plan
        self.face = face.faces()[0]


@dataclass(kw_only=True)
class RackAndPinion(Placed):
    """A pinion (part ``pinion``) driving a rack (part ``rack``) in a guide (parts ``rail``, ``cover``).

    Attributes:
        pinion: the pinion as a SpurGear (place its axle at it).
        rack: the RackPlan (about its pitch line, before placing).
        pitch_line_distance: from the pinion's centre to the rack's pitch line, mm.
        travel_per_turn: rack travel per pinion revolution, ``pi m z``, mm.
        backlash: total circular backlash, mm.
        normal_gap: the flanks' gap along the line of action, mm.
        angle: the rack's direction, degrees.
    """

    pinion: SpurGear
    rack: RackPlan
    pitch_line_distance: float
    travel_per_turn: float
    backlash: float
    normal_gap: float
    angle: float


@suggest_keywords
def rack_and_pinion(
    stack: Stack,
    at: PointLike,
    *,
    module: float = 1.5,
    teeth: int = 12,
    rack_teeth: int = 14,
    pressure_angle: float = 20.0,
    sheets: SheetsLike | None = None,
    angle: float = 0.0,
    bore: float | None = None,
    base_height: float = 4.0,
    guide: bool = True,
    rail_width: float = 4.0,
    lip: float = 2.0,
    travel: float | None = None,
    backlash: float | None = None,
    name: str | None = None,
    kerf: float | None = None,
) -> RackAndPinion:
    """Place a pinion and the rack it drives, with a guide that holds the rack on its far side.

    In the rack's frame (``angle`` = 0) the rack runs along +x under the pinion, teeth up.

    Args:
        stack: the Stack to place it on.
        at: centre of the pinion, (x, y) mm, or a placed master (an axle: its radius is the bore).
        module: mm. Defaults to 1.5.
        teeth: pinion teeth, at least 6. Defaults to 12.
        rack_teeth: rack teeth, at least 2. Defaults to 14.
        pressure_angle: degrees, 10..30. Defaults to 20.
        sheets: sheets of pinion and rack. Defaults to those of ``at`` when it is a master, else 0.
        angle: direction the rack runs in, degrees; the rack lies to its right. Defaults to 0.
        bore: pinion bore radius, mm (0: none), at least 2 x kerf. Defaults to the radius of ``at`` when it
            is an axle, else 0.
        base_height: rack material behind the tooth roots, mm. Defaults to 4.0.
        guide: add the rail and cover strip. Defaults to True.
        rail_width: width of the rail and of the cover strip's part over it, mm. Defaults to 4.0.
        lip: how far the cover strip laps over the rack's back band, mm, less than
            ``base_height``. Defaults to 2.0.
        travel: how far the rack may move each way, mm (host frames leave that free).
            Defaults to half the rack's pitch length.
        backlash: total circular backlash, mm, at least ``2 kerf / cos(pressure_angle)``.
            Defaults to ``2 (kerf + 0.05) / cos(pressure_angle)``.
        name: the pinion's name; the others are ``name.rack``, ``name.rail``, ``name.cover``.
            Defaults to "pinion" (numbered).
        kerf: the laser's kerf, mm. Defaults to ``stack.process.kerf`` (0.2).

    Returns:
        RackAndPinion: parts ``pinion``, ``rack`` (and ``rail``, ``cover``).
    """
    from build123d import Circle, Pos, Rectangle

    master = "rack_and_pinion"
    k = kerf_of(stack, kerf, master)
    module, teeth, pressure_angle = check_gear(module, teeth, pressure_angle, master)
    whole("rack_teeth", rack_teeth, 2, master, "a rack needs at least 2 teeth", maximum=MAX_RACK_TEETH)
    angle = degrees("angle", angle, master)
    if not isinstance(guide, bool):
        raise ParameterError(f"{master}: guide must be True or False, got {guide!r}: give guide=False for no guide")
    alpha = math.radians(pressure_angle)
    spread = max(0.0, k + MARGIN - 0.25 * module)
    j = default_backlash(k, pressure_angle) if backlash is None else positive("backlash", backlash, master)
    if j < min_backlash(k, pressure_angle) - 1e-9:
        raise ParameterError(
            f"{master}: backlash={j:g} mm leaves the flanks closer than the {k:g} mm kerf: make backlash at "
            f"least {min_backlash(k, pressure_angle):.2f} mm"
        )
    thin = max(0.0, (j - 2 * spread * math.tan(alpha)) / 2)
    spec = gear_spec(stack, at, module, teeth, pressure_angle, sheets, bore, thin, k, master)
    lo, hi = spec["sheets"]
    bh = positive("base_height", base_height, master)
    if guide:
        need_sheet(stack, hi + 1, "the guide's cover strip above the rack", "sheets", (lo, hi), master)
        rw = positive("rail_width", rail_width, master)
        lp = positive("lip", lip, master)
        if lp > bh - 0.5:
            raise ParameterError(
                f"{master}: lip={lp:g} mm reaches the rack's teeth (base_height {bh:g} mm): make lip at most {bh - 0.5:g} mm"
            )
    rack = RackPlan(module, rack_teeth, pressure_angle, thin, bh, master=master)
    center = point(at, master)
    d = module * teeth / 2 + spread
    shift = rack.pitch / 2 if rack_teeth % 2 else 0.0  # a tooth space under the pinion's tooth 0
    L = rack.pitch_length
    run = L / 2 if travel is None else positive("travel", travel, master)

    def local(sketch):
        return place(sketch, center, angle)

    name = free_name(stack, name, "pinion", ["rack", "rail", "cover"], master)
    layout = Layout(stack, name, master)
    plan = lay_gear(layout, "pinion", spec, center, angle - 90, main=True)
    layout.part("rack", local(Pos(shift, -d) * rack.face), (lo, hi))
    back = -d + rack.back
    keep = Pos(0, (back + (-d + rack.addendum + FRAME_GAP)) / 2) * Rectangle(L + 2 * run, rack.addendum + FRAME_GAP - rack.back)
    keepouts = {s: local(keep) + place(Circle(plan.addendum_radius + FRAME_GAP), center) for s in range(lo, hi + 1)}
    if guide:
        # ends short of the rack's, the cover's short of the rail's: no end lies over another
        rail = Pos(shift, back - rw / 2) * Rectangle(L - 2 * GUIDE_INSET, rw)
        strip = Pos(shift, back - rw / 2 + lp / 2) * Rectangle(L - 4 * GUIDE_INSET, rw + lp)
        layout.part("rail", local(rail), (lo, hi), loose=False)
        layout.part("cover", local(strip), (hi + 1, hi + 1))
        keepouts[hi + 1] = local(strip)
        for s in range(lo, hi + 1):
            keepouts[s] = keepouts[s] + local(rail)
    parts = layout.commit()
    if guide:
        stack.weld(parts["rail"], parts["cover"])  # the cover is loosened from the rack, not from its rail
    pinion = gear_result(stack, name, {"gear": parts["pinion"]}, spec, plan, center, angle - 90, FRAME_GAP, master)
    return RackAndPinion(
        stack=stack,
        name=name,
        center=center,
        sheets=(lo, hi),
        parts=parts,
        keepouts=keepouts,
        pinion=pinion,
        rack=rack,
        pitch_line_distance=d,
        travel_per_turn=math.pi * module * teeth,
        backlash=j,
        normal_gap=j * math.cos(alpha) / 2,
        angle=angle,
    )
