"""Flexure springs: a serpentine cut in one sheet, e.g. the return spring of a pinball plunger.

Design rules:

- The spring is a meander of ``beams`` parallel beams (``span`` long, ``width`` wide,
  ``gap`` apart) joined alternately at their ends, between an anchor pad and a shuttle pad.
  Pulling the shuttle along the spring's axis bends every beam into an S (both ends
  guided), so with acrylic's modulus ``E`` (3.2 GPa) and the sheet thickness ``t``:

      stiffness  k = E t w^3 / (N l^3)          (N beams, free length l = span - width)
      stress     sigma = 3 E w (d / N) / l^2    at a travel d
      max travel d_max = sigma_allow N l^2 / (3 E w)

  The connectors and pads are taken as rigid, so the estimate is on the stiff side (about
  10-20 % for the default proportions).
- The spring is one part that welds to what it touches: a host frame at the anchor pad's
  back edge (``spring.host(frame)``), the moving part at the shuttle's front edge. Its
  pocket (``clearance``) reaches ``max_travel`` ahead of the shuttle.
- A part welds to every part of its own body it overlaps in the sheet above or below, so
  nothing of the spring's body may lie under or over its beams and shuttle:
  ``spring.keepout(sheet - 1)`` and ``keepout(sheet + 1)`` are that region. Loose parts may
  lie there.
- Beams are at least three kerfs wide; gaps are wider than a kerf (kerf + 0.05 mm at least),
  so each beam's cut stays in its gap.
"""

from __future__ import annotations

from dataclasses import dataclass

from stackcad import Stack, suggest_keywords

from .base import (
    Layout,
    ParameterError,
    Placed,
    PointLike,
    at_least,
    degrees,
    free_name,
    kerf_of,
    place,
    point,
    polar,
    positive,
    span,
    whole,
)

MAX_BEAMS = 100
"""The most beams a spring takes (100 build in about a second; 500 in six)."""
MODULUS = 3200.0
"""Young's modulus of cast acrylic, MPa (N/mm^2)."""
ALLOWABLE_STRESS = 25.0
"""MPa: about a quarter of cast acrylic's flexural strength (~100 MPa), for repeated flexing."""
MARGIN = 0.05


class FlexurePlan:
    """The 2D plan of a serpentine spring: the anchor's back edge on x = 0, the axis along +x.

    Args:
        beams: number of beams, at least 1.
        span: beam length across the axis, mm.
        width: beam width, mm.
        gap: gap between beams (and around the spring, in its pocket), mm.
        pad: length of the anchor and shuttle pads along the axis, mm.
        thickness: sheet thickness, mm.
        modulus: Young's modulus, MPa. Defaults to 3200 (acrylic).
        allowable_stress: bending stress allowed at full travel, MPa. Defaults to 25.

    Attributes:
        length: from the anchor's back edge to the shuttle's front edge, mm.
        free_length: bending length of each beam, ``span - width``, mm.
        stiffness: axial stiffness, N/mm.
        max_travel: travel at ``allowable_stress``, mm.
        face: the build123d Face.
    """

    def __init__(self, beams: int, span: float, width: float, gap: float, pad: float, thickness: float,
                 modulus: float = MODULUS, allowable_stress: float = ALLOWABLE_STRESS):
        self.beams, self.span, self.width, self.gap, self.pad = beams, span, width, gap, pad
        self.thickness, self.modulus, self.allowable_stress = thickness, modulus, allowable_stress
        self.free_length = span - width
        self.length = 2 * pad + 2 * gap + beams * width + (beams - 1) * gap
        n, w, l_f, E = beams, width, self.free_length, modulus
        self.stiffness = E * thickness * w**3 / (n * l_f**3)
        self.max_travel = allowable_stress * n * l_f**2 / (3 * E * w)
        self.face = self._face()

    def force_at(self, travel: float) -> float:
        """Spring force (N) at a travel (mm) of the shuttle."""
        return self.stiffness * travel

    def stress_at(self, travel: float) -> float:
        """Peak bending stress (MPa) in the beams at a travel (mm)."""
        return 3 * self.modulus * self.width * (travel / self.beams) / self.free_length**2

    def _face(self):
        from build123d import Polygon
        from shapely.geometry import box
        from shapely.ops import unary_union

        w, g, h, p = self.width, self.gap, self.span / 2, self.pad
        xs = [p + g + i * (w + g) for i in range(self.beams)]
        rects = [box(0, -h, p, h)]  # anchor pad
        rects += [box(x, -h, x + w, h) for x in xs]
        rects.append(box(xs[0] - g, -h, xs[0] + w, -h + w))  # anchor to beam 0, at the bottom
        for i in range(self.beams - 1):
            y0 = h - w if i % 2 == 0 else -h
            rects.append(box(xs[i], y0, xs[i + 1] + w, y0 + w))
        end = xs[-1] + w + g
        rects.append(box(end, -h, end + p, h))  # shuttle pad
        # beam i joins beam i+1 at the top when i is even, so the last beam's free end is at
        # the bottom for an even count (beam 0's is at the top: its bottom holds the anchor)
        y0 = -h if self.beams % 2 == 0 else h - w
        rects.append(box(xs[-1], y0, end, y0 + w))
        outline = unary_union(rects)
        return Polygon(*list(outline.exterior.coords)[:-1], align=None)


@dataclass(kw_only=True)
class Flexure(Placed):
    """A serpentine spring (part ``spring``) in one sheet.

    Attributes:
        plan: the FlexurePlan (stiffness, max_travel, force_at, stress_at).
        stiffness: N/mm.
        max_travel: mm at the allowable stress.
        anchor: middle of the anchor pad's back edge, (x, y) mm: a host frame touches it there.
        end: middle of the shuttle's front edge, (x, y) mm: the moving part attaches there.
        angle: direction of the spring's axis, degrees.
    """

    plan: FlexurePlan
    stiffness: float
    max_travel: float
    anchor: tuple[float, float]
    end: tuple[float, float]
    angle: float


@suggest_keywords
def flexure_spring(
    stack: Stack,
    at: PointLike,
    *,
    sheet: int = 1,
    angle: float = 0.0,
    beams: int = 8,
    span: float = 24.0,
    width: float = 1.2,
    gap: float = 2.0,
    pad: float = 4.0,
    modulus: float = MODULUS,
    allowable_stress: float = ALLOWABLE_STRESS,
    name: str | None = None,
    kerf: float | None = None,
) -> Flexure:
    """Place a serpentine flexure spring in one sheet, anchored at ``at``, its axis along ``angle``.

    Args:
        stack: the Stack to place it on.
        at: middle of the anchor pad's back edge, (x, y) mm, or a placed master.
        sheet: the spring's sheet. Defaults to 1.
        angle: direction from the anchor to the shuttle, degrees. Defaults to 0.
        beams: number of beams, at least 1. Defaults to 8.
        span: beam length across the axis, mm, at least 4 x width. Defaults to 24.0.
        width: beam width, mm, at least 3 x kerf. Defaults to 1.2.
        gap: gap between beams and around the spring, mm, at least kerf + 0.05. Defaults to 2.0.
        pad: length of the anchor and shuttle pads, mm. Defaults to 4.0.
        modulus: Young's modulus, MPa. Defaults to 3200 (cast acrylic).
        allowable_stress: bending stress allowed at ``max_travel``, MPa. Defaults to 25.
        name: the spring's name. Defaults to "spring" (numbered).
        kerf: the laser's kerf, mm. Defaults to ``stack.process.kerf`` (0.2).

    Returns:
        Flexure: ``clearance`` is the pocket around it, ``max_travel`` long ahead of the
        shuttle; keep the spring's body out of ``keepout(sheet - 1)`` and ``keepout(sheet + 1)``.
    """
    from build123d import Pos, Rectangle

    master = "flexure_spring"
    origin = point(at, master)
    angle = degrees("angle", angle, master)
    k = kerf_of(stack, kerf, master)
    n = whole("beams", beams, 1, master, "a spring needs at least one beam", maximum=MAX_BEAMS)
    w = at_least("width", width, 3 * k, master, f"a beam narrower than three kerfs ({k:g} mm each) is cut away")
    g = at_least("gap", gap, k + MARGIN, master, f"the gap between beams must be wider than the kerf ({k:g} mm)")
    sp = at_least("span", span, 4 * w, master, "the beams must be at least four widths long to bend")
    pd = positive("pad", pad, master)
    E = positive("modulus", modulus, master)
    sa = positive("allowable_stress", allowable_stress, master)
    lo, _ = span_of(stack, sheet, master)
    plan = FlexurePlan(n, sp, w, g, pd, stack.sheets[lo].thickness, E, sa)

    L, h = plan.length, sp / 2 + g
    ahead = L + max(g, plan.max_travel)  # room for the shuttle to travel forward
    pocket = Pos(ahead / 2, 0) * Rectangle(ahead, 2 * h)
    moving = Pos((pd + ahead) / 2, 0) * Rectangle(ahead - pd, 2 * h)
    name = free_name(stack, name, "spring", [], master)
    layout = Layout(stack, name, master)
    layout.part("spring", place(plan.face, origin, angle), (lo, lo), main=True, loose=False)
    parts = layout.commit()
    keepouts = {lo: place(pocket, origin, angle)}
    for s in (lo - 1, lo + 1):
        if 0 <= s < len(stack.sheets):
            keepouts[s] = place(moving, origin, angle)
    return Flexure(
        stack=stack,
        name=name,
        center=origin,
        sheets=(lo, lo),
        parts=parts,
        keepouts=keepouts,
        plan=plan,
        stiffness=plan.stiffness,
        max_travel=plan.max_travel,
        anchor=origin,
        end=polar(origin, L, angle),
        angle=angle,
    )


def span_of(stack: Stack, sheet: int, master: str) -> tuple[int, int]:
    """One sheet, checked: ``span`` with the parameter named ``sheet``."""
    if isinstance(sheet, bool) or not isinstance(sheet, int):
        raise ParameterError(f"{master}: sheet must be one sheet index, got {sheet!r}")
    return span(stack, sheet, "sheet", master)
