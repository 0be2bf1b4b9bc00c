"""Crank and link: a crank arm turning on an axle drives a link through a crank pin (a horse toy's legs).

Built from two ``axle_with_cover`` joints, so it follows their rules:

    sheet s-1   the base the bearing axle is fixed to
    sheet s     the crank arm, turning on the bearing axle
    sheet s+1   the bearing's cover, and a boss welded to the arm
    sheet s+2   the link, turning on the crank pin (welded to the boss)
    sheet s+3   the crank pin's head

The link lies two sheets above the arm so it can sweep over the bearing's cover; the boss
passes the cover at ``throw``, which must clear the cover's rim. The boss and the crank
pin are separate parts, so the crank pin's weld is the scissors' case: a pin welded to
the part below, the link turning around it (a pin through two sheets with a loose link
around its upper half and surplus around its lower half is not planned well, see the
masters docs). The link's far end has
an eye (``link_end``) for the joint that guides it: a pin on a leg, a slider. Its stroke
along the link is ``2 x throw``. The surplus in sheet s+1 between the arm and the link
lies over the base, so the planner takes it out between stages (it says so).
"""

from __future__ import annotations

from dataclasses import dataclass

from stackcad import Stack, suggest_keywords

from .axles import RIM, AxleWithCover, axle_with_cover
from .base import (
    Layout,
    ParameterError,
    Placed,
    PointLike,
    at_least,
    degrees,
    free_name,
    kerf_of,
    need_sheet,
    point,
    polar,
    size_or_none,
    span,
    stadium,
)

CLEAR = 1.0
"""mm between the crank pin's boss and the bearing's cover as it passes."""
BOSS_RIM = 2.0
"""mm the boss under the crank pin reaches beyond the pin."""


@dataclass(kw_only=True)
class CrankAndLink(Placed):
    """A crank arm (part ``arm``, with its ``boss``) and a link (part ``link``) on two axles with covers.

    Attributes:
        bearing: the arm's axle with cover (fixed to the base).
        crank_pin: the link's axle with cover (fixed to the arm's boss).
        throw: crank radius, mm.
        link_length: from the crank pin to the far eye, mm.
        link_end: centre of the link's far eye, (x, y) mm, at the drawn crank angle.
        end_hole: radius of the far eye's hole, mm (0: none).
        stroke: travel of the far end along the link, ``2 x throw``, mm.
    """

    bearing: AxleWithCover
    crank_pin: AxleWithCover
    throw: float
    link_length: float
    link_end: tuple[float, float]
    end_hole: float
    stroke: float


@suggest_keywords
def crank_and_link(
    stack: Stack,
    at: PointLike,
    *,
    sheet: int = 1,
    throw: float = 12.0,
    link_length: float = 40.0,
    crank_angle: float = 0.0,
    link_angle: float = 0.0,
    axle_radius: float = 3.0,
    pin_radius: float = 2.0,
    arm_width: float = 10.0,
    link_width: float = 8.0,
    end_hole: float = 2.0,
    below=None,
    name: str | None = None,
    kerf: float | None = None,
) -> CrankAndLink:
    """Place a crank arm on an axle and a link driven by its crank pin.

    Args:
        stack: the Stack to place it on (it needs sheets ``sheet - 1`` to ``sheet + 3``).
        at: centre of the crank's axle, (x, y) mm, or a placed master.
        sheet: the crank arm's sheet. Defaults to 1.
        throw: crank radius (axle to crank pin), mm. Defaults to 12.0.
        link_length: crank pin to the link's far eye, mm. Defaults to 40.0.
        crank_angle: direction from the axle to the crank pin as drawn, degrees. Defaults to 0.
        link_angle: direction from the crank pin to the far eye, degrees. Defaults to 0.
        axle_radius: the crank axle's radius, mm. Defaults to 3.0.
        pin_radius: the crank pin's radius, mm. Defaults to 2.0.
        arm_width: width of the crank arm, mm. Defaults to 10.0.
        link_width: width of the link, mm. Defaults to 8.0.
        end_hole: radius of the hole in the far eye, mm (0: none), at least the kerf. Defaults to 2.0.
        below: the part(s) the crank axle is fixed to in sheet ``sheet - 1``. Defaults to those there.
        name: the arm's name; the link is ``name.link``, the axles ``name.bearing`` and
            ``name.crank_pin``. Defaults to "crank" (numbered).
        kerf: the laser's kerf, mm. Defaults to ``stack.process.kerf`` (0.2).

    Returns:
        CrankAndLink: parts ``arm``, ``boss`` and ``link``; ``clearance`` is the disc the arm
        sweeps (``keepout`` gives the boss's and the head's); the link's sweep depends on
        what guides its far end.
    """
    from build123d import Circle, Pos

    master = "crank_and_link"
    center = point(at, master)
    k = kerf_of(stack, kerf, master)
    crank_angle = degrees("crank_angle", crank_angle, master)
    link_angle = degrees("link_angle", link_angle, master)
    if isinstance(sheet, bool) or not isinstance(sheet, int):
        raise ParameterError(f"{master}: sheet must be one sheet index, got {sheet!r}")
    s, _ = span(stack, sheet, "sheet", master)
    need_sheet(stack, s - 1, "the base the crank axle is fixed to", "sheet", sheet, master)
    need_sheet(stack, s + 3, "the crank pin's head, three sheets above the arm,", "sheet", sheet, master)
    ra = at_least("axle_radius", axle_radius, 2 * k, master, f"the cut takes kerf/2 (kerf {k:g} mm) off it")
    rp = at_least("pin_radius", pin_radius, 2 * k, master, f"the cut takes kerf/2 (kerf {k:g} mm) off it")
    cover = ra + RIM
    boss = rp + BOSS_RIM
    t = at_least("throw", throw, cover + boss + CLEAR, master,
                 f"the crank pin's boss (radius {boss:g} mm) must pass the bearing's cover (radius {cover:g} mm) "
                 f"with {CLEAR:g} mm to spare")
    aw = at_least("arm_width", arm_width, 2 * (rp + RIM), master, "the arm must hold the crank pin's head rim")
    lw = at_least("link_width", link_width, 2 * (rp + 1.5), master, "the link's eye needs 1.5 mm of wall round the pin")
    hole = size_or_none("end_hole", end_hole, k, master, f"a hole narrower than the kerf ({k:g} mm) is burnt away")
    if hole > lw / 2 - 1.0:
        raise ParameterError(
            f"{master}: end_hole={hole:g} mm leaves the eye less than 1 mm of wall (link_width {lw:g} mm): make "
            f"end_hole at most {lw / 2 - 1:g} mm, or link_width larger"
        )
    ll = at_least("link_length", link_length, lw + 2, master, "the link's eyes must not overlap")

    pin_at = polar(center, t, crank_angle)
    end_at = polar(pin_at, ll, link_angle)
    name = free_name(stack, name, "crank", ["link", "boss", "bearing", "crank_pin"], master)
    layout = Layout(stack, name, master)
    layout.part("arm", stadium(center, pin_at, aw / 2) - Pos(*center) * Circle(ra), (s, s), main=True)
    layout.part("boss", Pos(*pin_at) * Circle(boss), (s + 1, s + 1))
    link = stadium(pin_at, end_at, lw / 2) - Pos(*pin_at) * Circle(rp)
    if hole:
        link = link - Pos(*end_at) * Circle(hole)
    layout.part("link", link, (s + 2, s + 2))
    layout.check()  # before the bearing goes on, so a misfit leaves the stack as it was
    bearing = axle_with_cover(stack, center, radius=ra, sheets=s, below=below, cover_size=2 * cover,
                              name=f"{name}.bearing", kerf=k)
    parts = layout.commit()
    stack.weld(parts["arm"], parts["boss"])
    crank_pin = axle_with_cover(stack, pin_at, radius=rp, sheets=s + 2, below=parts["boss"],
                                cover_size=2 * (rp + RIM), name=f"{name}.crank_pin", kerf=k)
    def sweep(radius: float):
        return Pos(*center) * Circle(t + radius + 1.0)

    # the arm, the boss and the crank pin's head sweep discs; the link's sweep depends on its guide
    keepouts = {s: sweep(aw / 2), s + 1: sweep(boss), s + 3: sweep(rp + RIM)}
    return CrankAndLink(
        stack=stack,
        name=name,
        center=center,
        sheets=(s, s),
        parts=parts,
        keepouts=keepouts,
        bearing=bearing,
        crank_pin=crank_pin,
        throw=t,
        link_length=ll,
        link_end=end_at,
        end_hole=hole,
        stroke=2 * t,
    )
