"""Slider in a rail: a loose block that slides along a channel, held down by covers.

Design rules:

- The rail is a frame around the channel, in the block's sheet; it shares the block's long
  edges and its back end, so the kerf (0.2 mm) is the sliding clearance. The channel runs
  ``travel`` mm ahead of the block and ends at a stop.
- Two cover strips in the sheet above lie on the rail's long sides and lap ``lip`` mm over
  the block, along the block's rest position only: the channel ahead of it is open above,
  so its surplus can be taken out. The block stays held while ``travel < length``.
- The rail welds to whatever it touches below and beside it (a base, a frame); the covers
  weld to the rail; the block is loose from all of them.
- Every outline of the block runs under a cover on one stretch and under open air on
  another, so the planner cuts the block's sheet before the covers' sheet is laid on (it
  puts in the stage break itself and says why).
"""

from __future__ import annotations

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
    need_sheet,
    place,
    point,
    polar,
    positive,
    span,
)


@dataclass(kw_only=True)
class SliderInRail(Placed):
    """A block (part ``block``) in a rail (part ``rail``) under two covers (``cover_left``, ``cover_right``).

    Attributes:
        length, width: the block's size, mm (along and across the travel).
        travel: how far the block slides ahead of its rest position, mm.
        angle: direction of travel, degrees.
        front: centre of the block's front face at rest, (x, y) mm: attach a plunger or spring there.
        hold: how far the covers lap over the block, mm.
    """

    length: float
    width: float
    travel: float
    angle: float
    front: tuple[float, float]
    hold: float


@suggest_keywords
def slider_in_rail(
    stack: Stack,
    at: PointLike,
    *,
    length: float = 30.0,
    width: float = 10.0,
    travel: float = 15.0,
    sheets: SheetsLike = 1,
    angle: float = 0.0,
    rail_width: float = 5.0,
    lip: float = 2.0,
    name: str | None = None,
) -> SliderInRail:
    """Place a block that slides in a rail, held down by covers in the sheet above.

    Args:
        stack: the Stack to place it on.
        at: centre of the block at rest, (x, y) mm, or a placed master.
        length: block length along the travel, mm. Defaults to 30.0.
        width: block width across the travel, mm. Defaults to 10.0.
        travel: how far the block can slide forward, mm, less than ``length``. Defaults to 15.0.
        sheets: the block's (and rail's) sheets. Defaults to 1.
        angle: direction of travel, degrees counterclockwise from +x. Defaults to 0.
        rail_width: width of the rail frame around the channel, mm. Defaults to 5.0.
        lip: how far each cover laps over the block, mm, less than half the width.
            Defaults to 2.0.
        name: the block's name; the others are ``name.rail``, ``name.cover_left``,
            ``name.cover_right``. Defaults to "slider" (numbered).

    Returns:
        SliderInRail: ``clearance`` is the rail's outer outline (a host frame touches the rail).
    """
    from build123d import Pos, Rectangle

    master = "slider_in_rail"
    center = point(at, master)
    angle = degrees("angle", angle, master)
    L = positive("length", length, master)
    W = positive("width", width, master)
    t = positive("travel", travel, master)
    rw = positive("rail_width", rail_width, master)
    lp = positive("lip", lip, master)
    if t >= L:
        raise ParameterError(
            f"{master}: travel={t:g} mm is not less than length={L:g} mm: the block would slide out from under "
            f"its covers; make travel shorter than {L:g} mm or the block longer"
        )
    if lp >= W / 2:
        raise ParameterError(
            f"{master}: lip={lp:g} mm covers the whole block (width {W:g} mm): make lip less than {W / 2:g} mm"
        )
    lo, hi = span(stack, sheets, "sheets", master)
    need_sheet(stack, hi + 1, "the covers above the block", "sheets", sheets, master)

    # block frame: x along the travel, block centred at the origin at rest
    channel = Pos(t / 2, 0) * Rectangle(L + t, W)
    outer = Pos(t / 2, 0) * Rectangle(L + t + 2 * rw, W + 2 * rw)
    rail = outer - channel
    block = Rectangle(L, W)
    strips = {
        side: Pos(-rw / 2, sign * (W / 2 + rw - (rw + lp) / 2)) * Rectangle(L + rw, rw + lp)
        for side, sign in (("cover_left", 1), ("cover_right", -1))
    }

    name = free_name(stack, name, "slider", ["rail", *strips], master)
    layout = Layout(stack, name, master)
    layout.part("block", place(block, center, angle), (lo, hi), main=True)
    layout.part("rail", place(rail, center, angle), (lo, hi), loose=False)
    for side, strip in strips.items():
        layout.part(side, place(strip, center, angle), (hi + 1, hi + 1))
    parts = layout.commit()
    stack.weld(parts["rail"], parts["cover_left"], parts["cover_right"])
    keep = place(outer, center, angle)
    keepouts = {s: keep for s in range(lo, hi + 1)}
    keepouts[hi + 1] = place(strips["cover_left"], center, angle) + place(strips["cover_right"], center, angle)
    return SliderInRail(
        stack=stack,
        name=name,
        center=center,
        sheets=(lo, hi),
        parts=parts,
        keepouts=keepouts,
        length=L,
        width=W,
        travel=t,
        angle=angle,
        front=polar(center, L / 2, angle),
        hold=lp,
    )
