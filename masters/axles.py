"""Rotary joints: the paper's axle with cover, and a pin joint for linkages.

Design rules (LaserStacker, Figures 2-4 and 10):

- The part that turns shares the axle's circle: its hole *is* the axle's outline. The
  planner cuts that shared edge on the line, so the kerf (0.2 mm by default) is the
  running clearance, and no ring of surplus is left between axle and hole (it would be
  trapped between the part below and the cover above).
- The axle is welded to the part below it and to its cover; the turning part is loose
  from all three. As in the paper, its circle is cut and a spiral cut inside the axle welds
  it over its whole area (``stack.weld(..., spiral=True)``). ``spiral=False`` welds the
  circle into the sheet below instead (``weld_length``, ``holding_force``): that weld also
  fuses the turning part, and the release that frees it trims its bore by the release
  offset (verify warns of it), so the running clearance grows from one kerf to two.
- A cover overhangs the axle by a rim (at least ``MIN_RIM``) so the turning part cannot
  lift off.
- A pin joint carries several links, one per sheet, each loose from the pin and from the
  others; the pin is fixed to the part below, or (``floating=True``) is a rivet with a head
  below and above that every link turns on.
- A part in the sheet below that is added later through ``host`` is what the pin is fixed
  to; a part in the pin's sheets added through ``host`` turns on it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Sequence, Union

from stackcad import Stack, suggest_keywords

from .base import (
    Layout,
    ParameterError,
    Placed,
    PlacementError,
    PointLike,
    SheetsLike,
    at_least,
    footprint,
    free_name,
    kerf_of,
    need_sheet,
    parts_at,
    place,
    point,
    positive,
    span,
)

MIN_RIM = 1.0
"""mm a cover or head must reach beyond its axle all round to hold the turning part."""
RIM = 3.0
"""mm a default cover or head reaches beyond its axle."""

CoverLike = Union[str, object]
"""``"circle"``, ``"square"`` or a build123d Sketch drawn about the origin."""


def cover_sketch(cover: CoverLike, size, radius: float, master: str):
    """The cover outline about the origin: a circle or square of ``size`` mm, or a Sketch as given."""
    from build123d import Circle, Rectangle

    if not isinstance(cover, str):
        if not hasattr(cover, "faces") or not list(cover.faces()):
            raise ParameterError(f"{master}: cover must be 'circle', 'square' or a build123d Sketch, got {cover!r}")
        shape = cover
    else:
        size = 2 * (radius + RIM) if size is None else size
        if cover == "circle":
            shape = Circle(positive("cover_size", size, master) / 2)
        elif cover == "square":
            s = positive("cover_size", size, master)
            shape = Rectangle(s, s)
        else:
            raise ParameterError(f"{master}: cover={cover!r} is not a cover shape: use 'circle', 'square' or a Sketch")
    need = footprint(Circle(radius + MIN_RIM))
    if not footprint(shape).buffer(1e-3).contains(need):
        given = f"cover_size={size:g} mm" if isinstance(cover, str) else "the cover sketch"
        raise ParameterError(
            f"{master}: {given} does not cover the axle (diameter {2 * radius:g} mm) with a rim of "
            f"{MIN_RIM:g} mm: make cover_size at least {2 * (radius + MIN_RIM):g} mm"
            + ("" if isinstance(cover, str) else " across, centred on the origin")
        )
    return shape


@dataclass(kw_only=True)
class Pivot(Placed):
    """A pin fixed to the part(s) below it and to a cap above; hosts turn around it.

    Attributes:
        radius: pin radius, mm.
        running_clearance: radial play of a turning host, mm: the kerf.
        below: names of the parts the pin is welded to (none for a floating pin).
        turning: names of the hosts extruded with ``host`` in the pin's sheets: each is loose
            from the pin, its cap, the parts below and every other turning host. A host in the
            sheet below is what the pin is fixed to: it is welded to the pin.
        weld_length: length of the pin's circle, mm: its weld into the sheet below with
            ``spiral=False``. Otherwise the circle is cut and a spiral inside it welds the
            pin (the job's report gives that weld's length and strength).
        holding_force: what the circle's weld would hold in shear, N (weld strength x length).
        spiral: True: the pin is welded to the part below with a spiral inside it; False: along
            its circle; None: the planner's choice (a spiral: a pin is ringed by loose parts).
    """

    radius: float
    running_clearance: float
    below: list[str]
    weld_length: float
    holding_force: float
    spiral: bool | None = None
    turning: list[str] = field(default_factory=list)

    def _relate(self, part) -> None:
        record = self.stack.part(part)
        lo, hi = self.sheets
        if record.lo <= hi and record.hi >= lo:
            for fixed in [*self.parts.values(), *self.below, *self.turning]:
                self.stack.loosen(part, fixed)
            self.turning.append(record.name)
        elif record.hi == lo - 1:
            self.stack.weld(part, self.parts[self.main_role], spiral=self.spiral)
            self.below.append(record.name)


@dataclass(kw_only=True)
class AxleWithCover(Pivot):
    """The paper's axle with cover: parts ``axle`` and ``cover``; ``clearance`` is the axle's circle."""


@dataclass(kw_only=True)
class PinJoint(Pivot):
    """A pin joint: parts ``pin`` and ``head`` (and ``head_below`` when floating); links turn on it."""

    @property
    def links(self) -> list[str]:
        """Names of the links on the pin (its turning hosts)."""
        return self.turning


@suggest_keywords
def axle_with_cover(
    stack: Stack,
    at: PointLike,
    *,
    radius: float | None = None,
    sheets: SheetsLike | None = None,
    below: Sequence | object | None = None,
    cover: CoverLike = "circle",
    cover_size: float | None = None,
    angle: float = 0.0,
    spiral: bool = True,
    name: str | None = None,
    kerf: float | None = None,
) -> AxleWithCover:
    """Place the paper's axle with cover: a rotary joint for a part that turns around it.

    The axle fills ``sheets`` at ``at``; it is welded to the part(s) under it in the sheet
    below and to a cover in the sheet above. Extrude the turning part with
    ``axle.host(outline, name=...)``: its hole is the axle's circle, and the kerf is the
    running clearance. A master placed at the axle (``spur_gear(stack, at=axle)``) turns
    on it without further ado.

    Args:
        stack: the Stack to place it on.
        at: centre of the axle, (x, y) mm, or a placed master (a gear to turn on it).
        radius: axle radius, mm, at least 2 x kerf. Defaults to the bore of the gear at
            ``at``, else 4.0.
        sheets: the sheets the axle passes through (the turning part's). Defaults to the
            sheets of the master at ``at``, else 1.
        below: part(s) (shape or name) the axle is welded to in the sheet below. Defaults to
            every part already there under the axle (there must be one). Give ``()`` to add it
            later with ``axle.host(sketch, sheets=<sheet below>)``, which welds it.
        cover: cover shape: "circle", "square", or a build123d Sketch about the origin.
            Defaults to "circle".
        cover_size: cover diameter (circle) or side (square), mm. Defaults to 2 x (radius + 3).
        angle: rotation of the cover, degrees counterclockwise. Defaults to 0.
        spiral: weld the axle to the part below with a spiral inside it, its circle cut: the
            paper's axle weld (``stack.weld(..., spiral=True)``). False welds the circle
            instead, whose release trims the turning part's bore (verify warns). Defaults to True.
        name: name of the axle part; the cover is ``name.cover``. Defaults to "axle" (numbered).
        kerf: the laser's kerf, mm. Defaults to ``stack.process.kerf`` (0.2).

    Returns:
        AxleWithCover: parts ``axle`` and ``cover``; ``clearance`` is the axle's circle.
    """
    master = "axle_with_cover"
    radius_checked, center, k, lo, hi = _common(stack, at, radius, 4.0, sheets, 1, kerf, master)
    need_sheet(stack, lo - 1, "the part the axle is fixed to, below it,", "sheets", sheets, master)
    need_sheet(stack, hi + 1, "the cover above the axle", "sheets", sheets, master)
    cap = place(cover_sketch(cover, cover_size, radius_checked, master), center, angle)
    return _pivot(
        AxleWithCover, stack, master, name, "axle", ("axle", "cover"), center, radius_checked, k, (lo, hi),
        below=below, caps={"cover": (cap, hi + 1)}, spiral=spiral,
    )


@suggest_keywords
def pin_joint(
    stack: Stack,
    at: PointLike,
    *,
    radius: float | None = None,
    sheets: SheetsLike | None = None,
    below: Sequence | object | None = None,
    floating: bool = False,
    head_size: float | None = None,
    name: str | None = None,
    kerf: float | None = None,
) -> PinJoint:
    """Place a pin joint through several sheets: each link in those sheets turns on it on its own.

    The pin fills ``sheets`` with a round head above. It is welded to the link (or any part)
    under it in the sheet below, or, with ``floating=True``, to a second head there, which
    makes it a rivet that every link turns on. Extrude each link with
    ``pin.host(outline, sheets=s, name=...)``: links are loose from the pin and from each
    other. Links that lie over each other's outlines need a heal below the head's sheet, so
    the planner puts in a stage break (it says why); a floating pin's lower head is cut
    under the first link, which then needs one too.

    Args:
        stack: the Stack to place it on.
        at: centre of the pin, (x, y) mm, or a placed master.
        radius: pin radius, mm, at least 2 x kerf. Defaults to the bore of the master at
            ``at``, else 2.5.
        sheets: the sheets the turning links lie in, (first, last). Defaults to the sheets
            of the master at ``at``, else (1, 2).
        below: part(s) the pin is welded to in the sheet below. Defaults to every part already
            there under the pin (there must be one); ``()``: added later with ``pin.host``.
            Not used when ``floating``.
        floating: put a second head below instead of fixing the pin. Defaults to False.
        head_size: diameter of the head(s), mm. Defaults to 2 x (radius + 3).
        name: name of the pin; heads are ``name.head`` (and ``name.head_below``). Defaults to
            "pin" (numbered).
        kerf: the laser's kerf, mm. Defaults to ``stack.process.kerf`` (0.2).

    Returns:
        PinJoint: parts ``pin``, ``head`` (and ``head_below``); ``clearance`` is the pin's circle.
    """
    from build123d import Circle

    master = "pin_joint"
    r, center, k, lo, hi = _common(stack, at, radius, 2.5, sheets, (1, 2), kerf, master)
    what = "the pin's lower head" if floating else "the part the pin is fixed to, below it,"
    need_sheet(stack, lo - 1, what, "sheets", sheets, master)
    need_sheet(stack, hi + 1, "the pin's head above", "sheets", sheets, master)
    size = 2 * (r + RIM) if head_size is None else positive("head_size", head_size, master)
    if size / 2 < r + MIN_RIM - 1e-9:
        raise ParameterError(
            f"{master}: head_size={size:g} mm does not cover the pin (diameter {2 * r:g} mm) with a rim of "
            f"{MIN_RIM:g} mm: make head_size at least {2 * (r + MIN_RIM):g} mm"
        )
    head = place(Circle(size / 2), center)
    caps = {"head": (head, hi + 1)}
    if floating:
        caps["head_below"] = (head, lo - 1)
    return _pivot(
        PinJoint, stack, master, name, "pin", ("pin", *caps), center, r, k, (lo, hi),
        below=() if floating else below, caps=caps,
    )


def _common(stack: Stack, at, radius, default_radius, sheets, default_sheets, kerf, master: str):
    """Centre, kerf, radius and sheets, the defaults taken from the master at ``at`` if any."""
    center = point(at, master)
    if radius is None:
        radius = getattr(at, "bore_radius", 0.0) or default_radius
    if sheets is None:
        sheets = at.sheets if isinstance(at, Placed) else default_sheets
    k = kerf_of(stack, kerf, master)
    r = at_least(
        "radius", radius, 2 * k, master,
        f"the cut takes kerf/2 (kerf {k:g} mm) off it and its weld needs material inside it",
    )
    lo, hi = span(stack, sheets, "sheets", master)
    return r, center, k, lo, hi


def _pivot(cls, stack, master, name, default, roles, center, r, k, sheets, *, below, caps, spiral=None):
    """Lay out a pin in ``sheets`` with ``caps`` (role -> (sketch, sheet)), fix it, return ``cls``."""
    from build123d import Circle

    lo, hi = sheets
    pin = place(Circle(r), center)
    fixed = [] if isinstance(below, tuple) and not below else _fixed_below(stack, below, pin, lo - 1, center, master, default)
    name = free_name(stack, name, default, roles[1:], master)
    layout = Layout(stack, name, master)
    layout.part(roles[0], pin, sheets, main=True)
    for role, (sketch, sheet) in caps.items():
        layout.part(role, sketch, (sheet, sheet))
    parts = layout.commit()
    stack.weld(*parts.values())
    if fixed:
        stack.weld(parts[roles[0]], *fixed, spiral=spiral)
    keepouts = {s: pin for s in range(lo, hi + 1)}
    keepouts.update({sheet: sketch for sketch, sheet in caps.values()})
    length = 2 * math.pi * r
    return cls(
        stack=stack,
        name=name,
        center=center,
        sheets=sheets,
        parts=parts,
        keepouts=keepouts,
        radius=r,
        running_clearance=k,
        below=fixed,
        weld_length=length,
        holding_force=length * stack.process.weld_strength_kpa * 1e-3 * stack.process.joint_width,
        spiral=spiral,
    )


def _fixed_below(stack: Stack, below, pin, sheet: int, center, master: str, noun: str) -> list[str]:
    """Names of the parts the pin welds to: ``below`` as given (checked), or those found under it."""
    if below is None:
        found = parts_at(stack, pin, sheet)
        if not found:
            raise PlacementError(
                f"{master}: nothing in sheet {sheet} under the {noun} at ({center[0]:.1f}, {center[1]:.1f}) "
                f"to fix it to: extrude the part below first, pass below=<part>, or pass below=() and add "
                f"it later with .host(sketch, sheets={sheet})"
            )
        return found
    refs = list(below) if isinstance(below, (list, tuple)) else [below]
    names = [stack.part(r).name for r in refs]
    under = set(parts_at(stack, pin, sheet))
    for n in names:
        if n not in under:
            raise ParameterError(
                f"{master}: below={n!r} has no material in sheet {sheet} under the {noun} at "
                f"({center[0]:.1f}, {center[1]:.1f}): move the master onto it, or name the part that is there"
            )
    return names
