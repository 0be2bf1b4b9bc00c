"""Involute spur gears and meshing pairs, cut in one or more sheets.

The tooth form is bd_warehouse's ``SpurGearPlan`` (true involute flanks from the base
circle ``r_b = m z cos(alpha) / 2``, addendum ``m``, dedendum ``1.25 m``); this module adds
backlash, bores, placement and meshing. Design rules:

- Two gears are two bodies: the laser must cut the gap between their flanks, and a cut
  removes a kerf. The planner moves each gear's cut half a kerf into the gap, so the gap
  must be wider than one kerf or each cut bites the other gear. The flanks' *normal* gap
  in the designed (centred) position is therefore ``kerf + MARGIN``, which is a circular
  backlash at the pitch circle of ``j = 2 (kerf + MARGIN) / cos(alpha)`` (0.53 mm for a
  0.2 mm kerf and 20 degrees): the backlash comes from the kerf.
- Backlash is made by thinning the teeth: each flank is turned about the gear's axis
  towards the tooth's middle, so it stays an involute of the same base circle; the tooth
  thickness at the pitch circle becomes ``pi m / 2 - backlash`` (``backlash`` is the share
  one gear gives up).
- A pair sits at the centre distance ``a = m (z1 + z2) / 2 + spread``. ``spread`` is zero
  unless the tip clearance ``0.25 m`` is under ``kerf + MARGIN`` (modules below ~1 mm);
  then it makes up the difference and takes its share of the backlash
  (``2 spread tan(alpha)``) off the thinning.
- The driver's tooth 0 points at the driven gear, whose tooth space faces it.
- A host frame around a gear leaves ``clearance`` free: the tip circle plus ``frame_gap``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from stackcad import Stack, suggest_keywords

from .base import (
    MAX_MM,
    Layout,
    ParameterError,
    Placed,
    PointLike,
    SheetsLike,
    between,
    degrees,
    free_name,
    kerf_of,
    place,
    point,
    polar,
    positive,
    size_or_none,
    span,
    whole,
)

MARGIN = 0.05
"""mm the flanks' normal gap exceeds the kerf, so the two gears' cuts never touch."""
MIN_TEETH = 6
MAX_TEETH = 120
"""The most teeth a gear takes: 150 build in a few seconds; from about 180 bd_warehouse's involute
plan fails (disconnected edges), and past that the teeth are finer than a kerf at any size that fits."""
MIN_WALL = 1.5
"""mm of material a bore leaves below the tooth roots."""
FRAME_GAP = 1.0
"""mm between a gear's tip circle and a host frame around it."""


def min_backlash(kerf: float, pressure_angle: float) -> float:
    """The smallest circular backlash (mm) at which a pair's flank gap is one kerf wide."""
    return 2 * kerf / math.cos(math.radians(pressure_angle))


def default_backlash(kerf: float, pressure_angle: float) -> float:
    """A pair's circular backlash (mm) whose flank gap is ``kerf + MARGIN``."""
    return 2 * (kerf + MARGIN) / math.cos(math.radians(pressure_angle))


def involute(angle: float) -> float:
    """inv(a) = tan(a) - a, radians."""
    return math.tan(angle) - angle


class GearPlan:
    """The 2D plan of an involute spur gear about the origin, tooth 0 on +x, thinned for backlash.

    Built on bd_warehouse's ``SpurGearPlan``: its involute flanks are turned towards each
    tooth's middle by ``backlash / (2 r_p)`` radians and joined by new tip and root arcs.

    Args:
        module: pitch diameter per tooth, mm.
        teeth: number of teeth, at least 6.
        pressure_angle: degrees. Defaults to 20.
        backlash: circular tooth thickness removed at the pitch circle, mm. Defaults to 0.
        bore: radius of the centre hole, mm (0: none). Defaults to 0.

    Attributes:
        pitch_radius, base_radius, addendum_radius, root_radius: mm, as in bd_warehouse.
        tooth_thickness: circular thickness at the pitch circle, ``pi m / 2 - backlash``, mm.
        tip_thickness: circular thickness at the tip circle, mm.
        face: the build123d Face.
    """

    def __init__(
        self,
        module: float,
        teeth: int,
        pressure_angle: float = 20.0,
        backlash: float = 0.0,
        bore: float = 0.0,
        *,
        master: str = "GearPlan",
    ):
        from bd_warehouse.gear import SpurGearPlan

        self.module, self.teeth, self.pressure_angle = check_gear(module, teeth, pressure_angle, master)
        self.backlash = check_backlash(backlash, master)
        plan = SpurGearPlan(self.module, teeth, self.pressure_angle, align=None)
        self.pitch_radius = plan.pitch_radius
        self.base_radius = plan.base_radius
        self.addendum_radius = plan.addendum_radius
        self.root_radius = plan.root_radius
        self.tooth_thickness = math.pi * self.module / 2 - self.backlash
        self.tip_thickness = self.tooth_thickness_at(self.addendum_radius)
        if self.tip_thickness <= 0.1 * self.module:
            raise ParameterError(
                f"{master}: backlash={self.backlash:g} mm leaves teeth {self.tip_thickness:.2f} mm thick at the "
                f"tip: give a backlash between 0 and {self._max_backlash():.2f} mm, or a larger module"
            )
        self.bore_radius = bore = size_or_none("bore", bore, 0.0, master, "the radius of the centre hole")
        if bore and bore > self.root_radius - MIN_WALL:
            raise ParameterError(
                f"{master}: bore={bore:g} mm leaves less than {MIN_WALL:g} mm under the tooth roots "
                f"(root radius {self.root_radius:.2f} mm): make bore at most "
                f"{self.root_radius - MIN_WALL:.2f} mm or use more teeth"
            )
        self.face = self._thinned(plan)
        if bore:
            from build123d import Circle

            self.face = (self.face - Circle(self.bore_radius)).faces()[0]

    def tooth_thickness_at(self, radius: float) -> float:
        """Circular tooth thickness (mm) at ``radius`` (between the base and tip circles) by the involute formula."""
        return _thickness(self.tooth_thickness, self.pitch_radius, self.base_radius, self.pressure_angle, radius)

    def _max_backlash(self) -> float:
        """The backlash at which the tip is 0.1 module thick."""
        full = _thickness(math.pi * self.module / 2, self.pitch_radius, self.base_radius, self.pressure_angle,
                          self.addendum_radius)
        return (full - 0.1 * self.module) * self.pitch_radius / self.addendum_radius

    def _thinned(self, plan):
        """Rebuild ``plan``'s outline with each flank turned towards its tooth's middle."""
        from build123d import Axis, Edge, Face, GeomType, Vector, Wire

        step = 2 * math.pi / self.teeth
        delta = math.degrees(self.backlash / (2 * self.pitch_radius))
        flanks: dict[tuple[int, int], list] = {}
        for e in plan.edges():
            if e.geom_type == GeomType.CIRCLE:
                continue  # tip and root arcs are rebuilt between the turned flanks
            c = e.center()
            a = math.atan2(c.Y, c.X)
            k = round(a / step) % self.teeth
            off = math.remainder(a - k * step, 2 * math.pi)
            side = -1 if off < 0 else 1  # -1: the tooth's clockwise flank
            flanks.setdefault((k, side), []).append(e.rotate(Axis.Z, -side * delta) if delta else e)

        def ends(edges):
            pts = [v for e in edges for v in e.vertices()]
            radius = [math.hypot(v.X, v.Y) for v in pts]
            return pts[radius.index(min(radius))], pts[radius.index(max(radius))]

        def arc(p, q, radius, angle):
            mid = Vector(radius * math.cos(angle), radius * math.sin(angle))
            return Edge.make_three_point_arc(Vector(p.X, p.Y), mid, Vector(q.X, q.Y))

        edges = []
        for k in range(self.teeth):
            lo, up = flanks[(k, -1)], flanks[(k, 1)]
            lo_root, lo_tip = ends(lo)
            up_root, up_tip = ends(up)
            next_root, _ = ends(flanks[((k + 1) % self.teeth, -1)])
            edges += lo
            edges.append(arc(lo_tip, up_tip, self.addendum_radius, k * step))
            edges += up
            edges.append(arc(up_root, next_root, self.root_radius, (k + 0.5) * step))
        face = Face(Wire(edges))
        return -face if face.normal_at().Z < 0 else face


def _thickness(pitch_thickness: float, pitch_radius: float, base_radius: float, pressure_angle: float,
               radius: float) -> float:
    """s(r) = r (s_p / r_p + 2 inv(alpha) - 2 inv(acos(r_b / r))): an involute tooth's thickness at ``radius``."""
    a_r = math.acos(min(1.0, base_radius / radius))
    return radius * (pitch_thickness / pitch_radius + 2 * involute(math.radians(pressure_angle)) - 2 * involute(a_r))


def check_gear(module: float, teeth: int, pressure_angle: float, master: str) -> tuple[float, int, float]:
    """(module, teeth, pressure_angle) checked, or ParameterError naming the parameter."""
    return (
        positive("module", module, master),
        whole("teeth", teeth, MIN_TEETH, master, f"an involute gear needs at least {MIN_TEETH} teeth to run",
              maximum=MAX_TEETH),
        between("pressure_angle", pressure_angle, 10, 30, master, "use 20 (standard) or 14.5", unit="degrees"),
    )


def check_backlash(backlash: float, master: str) -> float:
    """The tooth thickness a gear gives up at its pitch circle, 0 or more mm, or ParameterError."""
    return between("backlash", backlash, 0.0, MAX_MM, master,
                   "give the tooth thickness to take off at the pitch circle in mm, 0 or more")


def check_module(module: float, kerf: float, master: str) -> None:
    """The teeth must be coarse enough to cut: the tooth space at the root at least 4 kerfs."""
    if math.pi * module / 2 < 4 * kerf:
        raise ParameterError(
            f"{master}: module={module:g} mm gives teeth too fine for a {kerf:g} mm kerf: make module at least "
            f"{8 * kerf / math.pi:.2f} mm"
        )


@dataclass(kw_only=True)
class SpurGear(Placed):
    """A loose involute gear on the stack (part ``gear``).

    Attributes:
        module, teeth, pressure_angle: as given (mm, -, degrees).
        pitch_radius, base_radius, addendum_radius, root_radius: mm.
        tooth_thickness: at the pitch circle, ``pi m / 2 - backlash``, mm.
        backlash: circular thickness this gear gives up at the pitch circle, mm.
        bore_radius: radius of its hole, mm (0: none).
        rotation: angle of tooth 0 from +x, degrees.
        plan: the GearPlan (about the origin, unrotated).
    """

    module: float
    teeth: int
    pressure_angle: float
    pitch_radius: float
    base_radius: float
    addendum_radius: float
    root_radius: float
    tooth_thickness: float
    backlash: float
    bore_radius: float
    rotation: float
    plan: GearPlan


@suggest_keywords
def spur_gear(
    stack: Stack,
    at: PointLike,
    *,
    module: float = 1.5,
    teeth: int = 20,
    pressure_angle: float = 20.0,
    sheets: SheetsLike | None = None,
    bore: float | None = None,
    backlash: float | None = None,
    rotation: float = 0.0,
    frame_gap: float = FRAME_GAP,
    name: str | None = None,
    kerf: float | None = None,
) -> SpurGear:
    """Place a loose involute spur gear; on an axle when ``at`` is one (``at=axle``).

    Args:
        stack: the Stack to place it on.
        at: centre of the gear, (x, y) mm, or a placed master: an axle or pin makes the bore
            its radius and the sheets its sheets.
        module: mm of pitch diameter per tooth. Defaults to 1.5.
        teeth: number of teeth, at least 6. Defaults to 20.
        pressure_angle: degrees, 10..30. Defaults to 20.
        sheets: the gear's sheets. Defaults to those of ``at`` when it is a master, else 0.
        bore: radius of the centre hole, mm (0: none), at least 2 x kerf. Defaults to the radius of ``at`` when
            it is an axle or pin, else 0.
        backlash: circular thickness this gear gives up at the pitch circle, mm. Defaults to
            half a pair's kerf backlash, ``(kerf + 0.05) / cos(pressure_angle)``.
        rotation: angle of tooth 0 from +x, degrees. Defaults to 0.
        frame_gap: mm between the tip circle and a host frame (``clearance``). Defaults to 1.0.
        name: the gear's name. Defaults to "gear" (numbered).
        kerf: the laser's kerf, mm. Defaults to ``stack.process.kerf`` (0.2).

    Returns:
        SpurGear: part ``gear``; ``clearance`` is its tip circle plus ``frame_gap``.
    """
    master = "spur_gear"
    k = kerf_of(stack, kerf, master)
    rotation = degrees("rotation", rotation, master)
    frame_gap = positive("frame_gap", frame_gap, master)
    spec = gear_spec(stack, at, module, teeth, pressure_angle, sheets, bore, backlash, k, master)
    center = point(at, master)
    name = free_name(stack, name, "gear", [], master)
    layout = Layout(stack, name, master)
    plan = lay_gear(layout, "gear", spec, center, rotation, main=True)
    parts = layout.commit()
    return gear_result(stack, name, parts, spec, plan, center, rotation, frame_gap, master)


@dataclass(kw_only=True)
class GearPair(Placed):
    """Two meshing gears (parts ``driver`` and ``driven``), each also a SpurGear of its own.

    Attributes:
        driver, driven: the two gears (SpurGear): place axles at them, e.g.
            ``axle_with_cover(stack, at=pair.driven, radius=pair.driven.bore_radius)``.
        center_distance: mm, ``m (z1 + z2) / 2 + spread``.
        spread: mm added to the standard centre distance for tip clearance.
        ratio: driven teeth / driver teeth (speed reduction).
        backlash: total circular backlash at the pitch circle, mm.
        normal_gap: the flanks' gap along the line of action in the designed position, mm.
    """

    driver: SpurGear
    driven: SpurGear
    center_distance: float
    spread: float
    ratio: float
    backlash: float
    normal_gap: float


@suggest_keywords
def gear_pair(
    stack: Stack,
    at: PointLike,
    *,
    module: float = 1.5,
    teeth: tuple[int, int] = (20, 12),
    pressure_angle: float = 20.0,
    sheets: SheetsLike | None = None,
    angle: float = 0.0,
    bores: tuple[float, float] = (4.0, 3.0),
    backlash: float | None = None,
    frame_gap: float = FRAME_GAP,
    name: str | None = None,
    kerf: float | None = None,
) -> GearPair:
    """Place two meshing gears at the right centre distance, with backlash from the kerf.

    Args:
        stack: the Stack to place it on.
        at: centre of the driver, (x, y) mm, or a placed master (an axle: its sheets).
        module: mm of pitch diameter per tooth. Defaults to 1.5.
        teeth: (driver, driven) teeth, each at least 6. Defaults to (20, 12).
        pressure_angle: degrees, 10..30. Defaults to 20.
        sheets: the gears' sheets. Defaults to those of ``at`` when it is a master, else 0.
        angle: direction from the driver to the driven gear, degrees. Defaults to 0 (+x).
        bores: (driver, driven) bore radii, mm (0: none), at least 2 x kerf. Defaults to (4.0, 3.0).
        backlash: total circular backlash at the pitch circle, mm, at least
            ``2 kerf / cos(pressure_angle)``. Defaults to ``2 (kerf + 0.05) / cos(pressure_angle)``.
        frame_gap: mm between each tip circle and a host frame (``clearance``). Defaults to 1.0.
        name: the pair's name; the parts are ``name.driver`` and ``name.driven``. Defaults to
            "gears" (numbered).
        kerf: the laser's kerf, mm. Defaults to ``stack.process.kerf`` (0.2).

    Returns:
        GearPair: parts ``driver`` and ``driven``; ``clearance`` covers both tip circles.
    """
    master = "gear_pair"
    k = kerf_of(stack, kerf, master)
    try:
        z1, z2 = teeth
    except (TypeError, ValueError):
        raise ParameterError(f"{master}: teeth must be a (driver, driven) pair, got {teeth!r}") from None
    try:
        b1, b2 = bores
    except (TypeError, ValueError):
        raise ParameterError(f"{master}: bores must be a (driver, driven) pair of radii, got {bores!r}") from None
    module, z1, pressure_angle = check_gear(module, z1, pressure_angle, master)
    z2 = check_gear(module, z2, pressure_angle, master)[1]
    angle = degrees("angle", angle, master)
    frame_gap = positive("frame_gap", frame_gap, master)
    alpha = math.radians(pressure_angle)
    spread = max(0.0, k + MARGIN - 0.25 * module)
    j = default_backlash(k, pressure_angle) if backlash is None else positive("backlash", backlash, master)
    if j < min_backlash(k, pressure_angle) - 1e-9:
        raise ParameterError(
            f"{master}: backlash={j:g} mm leaves a gap of {j * math.cos(alpha) / 2:.2f} mm between the flanks, "
            f"narrower than the {k:g} mm kerf, so each gear's cut would bite the other: make backlash at least "
            f"{min_backlash(k, pressure_angle):.2f} mm"
        )
    thin = max(0.0, (j - 2 * spread * math.tan(alpha)) / 2)
    a = module * (z1 + z2) / 2 + spread
    c1 = point(at, master)
    c2 = polar(c1, a, angle)
    spec1 = gear_spec(stack, at, module, z1, pressure_angle, sheets, b1, thin, k, master, "bores[0]")
    spec2 = gear_spec(stack, at, module, z2, pressure_angle, sheets, b2, thin, k, master, "bores[1]")
    rot1, rot2 = angle, angle + 180 + 180 / z2
    name = free_name(stack, name, "gears", ["driver", "driven"], master)
    layout = Layout(stack, name, master)
    plan1 = lay_gear(layout, "driver", spec1, c1, rot1)
    plan2 = lay_gear(layout, "driven", spec2, c2, rot2)
    parts = layout.commit()
    g1 = gear_result(stack, f"{name}.driver", {"gear": parts["driver"]}, spec1, plan1, c1, rot1, frame_gap, master)
    g2 = gear_result(stack, f"{name}.driven", {"gear": parts["driven"]}, spec2, plan2, c2, rot2, frame_gap, master)
    keepouts = {s: g1.keepouts[s] + g2.keepouts[s] for s in g1.keepouts}
    return GearPair(
        stack=stack,
        name=name,
        center=c1,
        sheets=g1.sheets,
        parts=parts,
        keepouts=keepouts,
        driver=g1,
        driven=g2,
        center_distance=a,
        spread=spread,
        ratio=z2 / z1,
        backlash=j,
        normal_gap=j * math.cos(alpha) / 2,
    )


def gear_spec(stack, at, module, teeth, pressure_angle, sheets, bore, backlash, kerf, master, bore_name="bore") -> dict:
    """The checked parameters of one gear (a dict), with defaults taken from ``at`` when it is a master;
    ``bore_name`` is how the caller's parameter names the bore (``bores[1]``)."""
    module, teeth, pressure_angle = check_gear(module, teeth, pressure_angle, master)
    check_module(module, kerf, master)
    if sheets is None:
        sheets = at.sheets if isinstance(at, Placed) else 0
    lo, hi = span(stack, sheets, "sheets", master)
    if bore is None:
        bore = getattr(at, "radius", 0.0) if isinstance(at, Placed) else 0.0
    bore = size_or_none(bore_name, bore, 2 * kerf, master, f"an axle through it needs a radius of 2 x kerf ({kerf:g} mm)")
    thin = check_backlash(backlash, master) if backlash is not None else default_backlash(kerf, pressure_angle) / 2
    return dict(module=module, teeth=teeth, pressure_angle=pressure_angle, sheets=(lo, hi), bore=bore, backlash=thin)


def lay_gear(layout: Layout, role: str, spec: dict, center, rotation: float, main: bool = False) -> GearPlan:
    """Plan one gear of ``spec`` on ``layout`` at ``center``, tooth 0 at ``rotation`` degrees."""
    plan = GearPlan(
        spec["module"], spec["teeth"], spec["pressure_angle"], spec["backlash"], spec["bore"], master=layout.master
    )
    layout.part(role, place(plan.face, center, rotation), spec["sheets"], main=main)
    return plan


def gear_result(stack, name, parts, spec, plan: GearPlan, center, rotation, frame_gap, master) -> SpurGear:
    from build123d import Circle

    gap = positive("frame_gap", frame_gap, master)
    ring = place(Circle(plan.addendum_radius + gap), center)
    lo, hi = spec["sheets"]
    return SpurGear(
        stack=stack,
        name=name,
        center=center,
        sheets=(lo, hi),
        parts=parts,
        keepouts={s: ring for s in range(lo, hi + 1)},
        module=plan.module,
        teeth=plan.teeth,
        pressure_angle=plan.pressure_angle,
        pitch_radius=plan.pitch_radius,
        base_radius=plan.base_radius,
        addendum_radius=plan.addendum_radius,
        root_radius=plan.root_radius,
        tooth_thickness=plan.tooth_thickness,
        backlash=plan.backlash,
        bore_radius=plan.bore_radius,
        rotation=rotation,
        plan=plan,
    )
