"""Ratchet and pawl: a loose sawtooth wheel and a pawl on a flexure beam, cut in one sheet.

Design rules:

- The wheel has ``teeth`` sawteeth between the root radius ``R - depth`` and the tip
  radius ``R``: a radial face, then a straight slope down to the next tooth. It turns
  freely counterclockwise (the slopes lift the pawl) and is stopped clockwise (a radial face
  meets the pawl's tip).
- The pawl is one part: an anchor pad, a cantilever beam that passes ``BEAM_GAP`` outside
  the tip circle, and a tip that hangs into a notch ``gap`` clear of both flanks (wider
  than a kerf, so both cuts stay in the gap). The beam points away from the stopping load,
  so a stopped wheel pulls it in tension rather than buckling it.
- To let a tooth pass, the tip lifts ``depth + gap``: a cantilever of length ``l`` and
  width ``w`` then sees ``sigma = 3 E w d / (2 l^2)`` and presses with
  ``F = E t w^3 d / (4 l^3)``; the beam must be long enough to keep sigma under the
  allowable stress.
- The pawl welds to what it touches (its anchor to the base below, a frame beside it), so
  nothing of its body may lie under or over the beam and tip: ``keepout(sheet - 1)`` and
  ``keepout(sheet + 1)`` are that region.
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
    at_least,
    degrees,
    free_name,
    kerf_of,
    place,
    point,
    positive,
    size_or_none,
    span,
    whole,
)
from .springs import ALLOWABLE_STRESS, MARGIN, MODULUS

MAX_TEETH = 200
"""The most teeth a ratchet wheel takes (200 build in about four seconds)."""
BEAM_GAP = 1.0
"""mm between the tip circle and the pawl's beam."""
FRAME_GAP = 1.0


def _polygon(shapely_polygon):
    from build123d import Polygon

    return Polygon(*list(shapely_polygon.exterior.coords)[:-1], align=None)


class RatchetPlan:
    """The 2D plan of a ratchet wheel (about the origin) and its pawl (over the notch at +y).

    Args:
        teeth: number of teeth, at least 6.
        radius: tip radius, mm.
        depth: tooth depth, mm.
        bore: radius of the wheel's centre hole, mm (0: none).
        gap: clearance between pawl tip and teeth, mm.
        beam_length: length of the pawl's beam from the anchor to the tip, mm.
        beam_width: width of the beam, mm.
        anchor: side of the square anchor pad, mm.
        thickness: sheet thickness, mm.
        modulus: Young's modulus, MPa. Defaults to 3200.

    Attributes:
        wheel, pawl: build123d Faces.
        root_radius: ``radius - depth``, mm.
        lift: how far the tip must rise to let a tooth pass, mm.
        lift_stress: beam stress at that lift, MPa.
        pawl_force: radial force of the pawl at that lift, N.
        swept: shapely region the beam and tip move in (wheel frame).
        anchor_box: shapely square of the anchor pad.
    """

    def __init__(self, teeth: int, radius: float, depth: float, bore: float, gap: float,
                 beam_length: float, beam_width: float, anchor: float, thickness: float,
                 modulus: float = MODULUS):
        from shapely.geometry import Point as SPoint
        from shapely.geometry import Polygon, box
        from shapely.ops import unary_union

        self.teeth, self.radius, self.depth, self.bore, self.gap = teeth, radius, depth, bore, gap
        self.beam_length, self.beam_width, self.anchor = beam_length, beam_width, anchor
        self.root_radius = radius - depth
        step = 2 * math.pi / teeth
        pts = []
        for i in range(teeth):
            a = math.pi / 2 + i * step  # tooth 0's radial face on +y: the notch under the pawl
            pts += [(self.root_radius * math.cos(a), self.root_radius * math.sin(a)),
                    (radius * math.cos(a), radius * math.sin(a))]
        wheel = Polygon(pts)
        if bore:
            wheel = wheel.difference(SPoint(0, 0).buffer(bore, 256))
        self.wheel_polygon = wheel

        y_b = radius + BEAM_GAP
        w = beam_width
        tip_width = min(0.6 * radius * math.sin(step), 3.0)
        zone = box(gap, self.root_radius - 1, tip_width, y_b + 1e-3)
        tip = zone.difference(Polygon(pts).buffer(gap, 64))
        tip = max(getattr(tip, "geoms", [tip]), key=lambda g: g.area)
        beam = box(-beam_length, y_b, tip_width, y_b + w)
        pad = box(-beam_length - anchor, y_b + w - anchor, -beam_length, y_b + w)
        self.pawl_polygon = unary_union([tip, beam, pad]).simplify(0)
        self.anchor_box = pad
        self.lift = depth + gap
        arm = beam_length + tip_width / 2
        self.lift_stress = 3 * modulus * w * self.lift / (2 * arm**2)
        self.pawl_force = modulus * thickness * w**3 * self.lift / (4 * arm**3)
        self.swept = box(-beam_length, self.root_radius - 1, tip_width + 1, y_b + w + self.lift + 1)
        self.wheel = _polygon(Polygon(pts))
        if bore:
            from build123d import Circle

            self.wheel = (self.wheel - Circle(bore)).faces()[0]
        self.pawl = _polygon(self.pawl_polygon)


@dataclass(kw_only=True)
class RatchetAndPawl(Placed):
    """A ratchet wheel (part ``wheel``, loose) and its pawl (part ``pawl``, fixed).

    Attributes:
        plan: the RatchetPlan.
        lift_stress: MPa in the pawl's beam as a tooth passes.
        pawl_force: N the pawl presses with as a tooth passes.
        pawl_angle: where around the wheel the pawl sits, degrees.
    """

    plan: RatchetPlan
    lift_stress: float
    pawl_force: float
    pawl_angle: float


@suggest_keywords
def ratchet_and_pawl(
    stack: Stack,
    at: PointLike,
    *,
    teeth: int = 12,
    radius: float = 12.0,
    depth: float = 2.5,
    sheets: SheetsLike | None = None,
    bore: float | None = None,
    pawl_angle: float = 90.0,
    beam_length: float = 26.0,
    beam_width: float = 1.2,
    anchor: float = 8.0,
    gap: float | None = None,
    modulus: float = MODULUS,
    allowable_stress: float = ALLOWABLE_STRESS,
    name: str | None = None,
    kerf: float | None = None,
) -> RatchetAndPawl:
    """Place a ratchet wheel (free counterclockwise) and a pawl on a flexure beam that stops it clockwise.

    Args:
        stack: the Stack to place it on.
        at: centre of the wheel, (x, y) mm, or a placed master (an axle: its radius is the bore).
        teeth: number of teeth, at least 6. Defaults to 12.
        radius: tip radius, mm. Defaults to 12.0.
        depth: tooth depth, mm, at most radius / 3. Defaults to 2.5.
        sheets: the sheets of wheel and pawl. Defaults to those of ``at`` when it is a master, else 1.
        bore: wheel bore radius, mm (0: none), at least 2 x kerf. Defaults to the radius of ``at`` when it
            is an axle, else 0.
        pawl_angle: where the pawl sits around the wheel, degrees. Defaults to 90 (on top).
        beam_length: pawl beam length, mm; long enough to flex by depth + gap. Defaults to 26.0.
        beam_width: pawl beam width, mm, at least 3 x kerf. Defaults to 1.2.
        anchor: side of the pawl's square anchor pad, mm. Defaults to 8.0.
        gap: clearance between the pawl's tip and the teeth, mm, more than the kerf.
            Defaults to kerf + 0.05.
        modulus: Young's modulus, MPa. Defaults to 3200 (cast acrylic).
        allowable_stress: MPa allowed in the beam as a tooth passes. Defaults to 25.
        name: the wheel's name; the pawl is ``name.pawl``. Defaults to "ratchet" (numbered).
        kerf: the laser's kerf, mm. Defaults to ``stack.process.kerf`` (0.2).

    Returns:
        RatchetAndPawl: ``clearance`` covers the wheel, the pawl's swing and its anchor; keep the
        pawl's body out of ``keepout(sheet - 1)`` / ``keepout(sheet + 1)``.
    """
    from build123d import Circle

    master = "ratchet_and_pawl"
    center = point(at, master)
    k = kerf_of(stack, kerf, master)
    z = whole("teeth", teeth, 6, master, "a ratchet needs at least 6 teeth to hold", maximum=MAX_TEETH)
    R = positive("radius", radius, master)
    h = positive("depth", depth, master)
    if h > R / 3:
        raise ParameterError(f"{master}: depth={h:g} mm is more than a third of radius={R:g} mm: make depth at most {R / 3:.2f} mm")
    g = at_least("gap", k + MARGIN if gap is None else gap, k + MARGIN, master, f"the pawl's cut and the wheel's must both fit in the gap (kerf {k:g} mm)")
    w = at_least("beam_width", beam_width, 3 * k, master, f"a beam narrower than three kerfs ({k:g} mm each) is cut away")
    bl = positive("beam_length", beam_length, master)
    an = at_least("anchor", anchor, 2 * w, master, "the anchor pad must be wider than the beam")
    if sheets is None:
        sheets = at.sheets if isinstance(at, Placed) else 1
    lo, hi = span(stack, sheets, "sheets", master)
    if bore is None:
        bore = getattr(at, "radius", 0.0) if isinstance(at, Placed) else 0.0
    bore = size_or_none("bore", bore, 2 * k, master, f"an axle through it needs a radius of 2 x kerf ({k:g} mm)")
    pawl_angle = degrees("pawl_angle", pawl_angle, master)
    if bore and bore > R - h - 1.5:
        raise ParameterError(f"{master}: bore={bore:g} mm leaves under 1.5 mm below the tooth roots: make bore at most {R - h - 1.5:.2f} mm")
    thickness = sum(stack.sheets[s].thickness for s in range(lo, hi + 1))
    plan = RatchetPlan(z, R, h, bore or 0.0, g, bl, w, an, thickness, positive("modulus", modulus, master))
    sa = positive("allowable_stress", allowable_stress, master)
    if plan.lift_stress > sa:
        need = math.sqrt(3 * modulus * w * plan.lift / (2 * sa))
        raise ParameterError(
            f"{master}: beam_length={bl:g} mm bends the pawl to {plan.lift_stress:.0f} MPa as a tooth passes "
            f"(allowed {sa:g} MPa): make beam_length at least {need:.1f} mm, or beam_width or depth smaller"
        )
    turn = pawl_angle - 90.0
    name = free_name(stack, name, "ratchet", ["pawl"], master)
    layout = Layout(stack, name, master)
    layout.part("wheel", place(plan.wheel, center, turn), (lo, hi), main=True)
    layout.part("pawl", place(plan.pawl, center, turn), (lo, hi), loose=False)
    parts = layout.commit()
    stack.loosen(parts["wheel"], parts["pawl"])
    swept = place(_polygon(plan.swept), center, turn)
    pad = place(_polygon(plan.anchor_box), center, turn)
    ring = place(Circle(R + FRAME_GAP), center)
    keepouts = {s: ring + swept + pad for s in range(lo, hi + 1)}
    for s in (lo - 1, hi + 1):
        if 0 <= s < len(stack.sheets):
            keepouts[s] = swept
    return RatchetAndPawl(
        stack=stack,
        name=name,
        center=center,
        sheets=(lo, hi),
        parts=parts,
        keepouts=keepouts,
        plan=plan,
        lift_stress=plan.lift_stress,
        pawl_force=plan.pawl_force,
        pawl_angle=pawl_angle,
    )
