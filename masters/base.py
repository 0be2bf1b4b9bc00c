"""What every master shares: its errors, its result (``Placed``) and the checks it runs first.

A master checks everything it can before it adds a single part (parameters, sheets, the
work area, overlaps with the parts already on the stack), so a master that raises leaves
the stack as it was. Only stackcad's public API is used: ``Stack`` and its methods,
``stack.parts`` (each with its per-sheet ``footprints``), ``stack.process`` and
``StackError``.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, field
from typing import Iterable, Union

from stackcad import Stack, StackError, suggest_keywords

Point = tuple[float, float]
SheetsLike = Union[int, tuple[int, int]]
"""``1`` is sheet 1 alone; ``(1, 2)`` is sheets 1 to 2 inclusive (as in ``Stack.extrude``)."""

CHECK_INSET = 0.05
"""mm: a new part must reach this far into an existing one to count as overlapping it in the
pre-check (closer calls are left to the Stack's own exact check)."""


class MasterError(StackError):
    """A master cannot be placed as asked; the message says which parameter to change."""


class ParameterError(MasterError, ValueError):
    """A parameter is out of range: too few teeth, a radius under the kerf, a cover smaller than its axle."""


class PlacementError(MasterError):
    """The master does not fit the stack: outside the work area, on a sheet that does not exist,
    on top of another part, or with nothing to be fixed to."""


PointLike = Union[Point, "Placed"]
"""An (x, y) point in mm, or a placed master (its ``center``): ``spur_gear(stack, at=axle)``."""


@dataclass(kw_only=True)
class Placed:
    """A master placed on a stack: the parts it added and what hosts must leave free.

    Attributes:
        stack: the Stack it was placed on.
        name: the master's name; its main part has this name, the others ``name.role``.
        center: its reference point (x, y), mm: the axis of a joint or a gear.
        sheets: (first, last) sheet of its host sheets, where ``clearance`` applies.
        parts: role -> the build123d Part ``stack.extrude`` returned, e.g. ``{"axle": ..., "cover": ...}``.
        keepouts: sheet -> the Sketch that host parts in that sheet must leave free.
    """

    stack: Stack
    name: str
    center: Point
    sheets: tuple[int, int]
    parts: dict[str, object]
    keepouts: dict[int, object] = field(repr=False)

    @property
    def clearance(self):
        """The Sketch a host in the master's host sheets subtracts: ``outline - m.clearance``."""
        return self.keepout(*self.sheets)

    def keepout(self, first: int, last: int | None = None):
        """The Sketch host parts in sheets ``first..last`` must leave free (None: nothing to leave).

        Args:
            first: a sheet index.
            last: the last sheet of a range. Defaults to ``first``.
        """
        last = first if last is None else last
        found = [self.keepouts[s] for s in range(first, last + 1) if s in self.keepouts]
        if not found:
            return None
        out = found[0]
        for k in found[1:]:
            out = out + k
        return out

    @suggest_keywords
    def host(self, sketch, sheets: SheetsLike | None = None, name: str | None = None):
        """Extrude a host part around this master: ``sketch`` minus the keepout, related as the master needs.

        Args:
            sketch: the host's outline (a build123d Sketch or Face), e.g. a blade or a frame.
            sheets: sheets of the host. Defaults to the master's host sheets.
            name: the host's name. Defaults to ``stack.extrude``'s.

        Returns:
            The build123d Part ``stack.extrude`` returned.
        """
        lo, hi = span(self.stack, sheets if sheets is not None else self.sheets, "sheets", self.name)
        cut = self.keepout(lo, hi)
        shape = sketch - cut if cut is not None else sketch
        if not list(shape.faces()):
            raise ParameterError(
                f"{self.name}.host: the host outline lies wholly inside the master's keepout: draw it larger"
            )
        part = self.stack.extrude(shape, sheets=(lo, hi), name=name)
        self._relate(part)
        self._name_body(part)
        return part

    def _relate(self, part) -> None:
        """Set a new host's welded/loose relations; by default a host welds to what it touches."""

    def _name_body(self, part) -> None:
        """A host welded to the master's own parts names their body (a base, a frame), which
        would otherwise take the name of whichever part came first: the pin, say."""
        ours = {self.stack.part(p).name for p in self.parts.values()}
        if self.stack.body_of(part).name in ours:
            self.stack.name_body(part, self.stack.part(part).name)

    def body(self, role: str | None = None) -> str:
        """The name of the body (weld group) the part ``role`` belongs to (default: the main part)."""
        return self.stack.body_of(self.parts[role or self.main_role]).name

    @property
    def main_role(self) -> str:
        return next(iter(self.parts))


# -- parameter checks -----------------------------------------------------------------


MAX_MM = 10_000.0
"""mm: the longest length a master takes (the widest work area a Stack takes)."""
MAX_KERF = 5.0
"""mm: the widest kerf a master designs clearances for."""


def _real(value) -> float | None:
    """``value`` as a float if it is a real number (not a string or a bool), else None."""
    if isinstance(value, numbers.Real) and not isinstance(value, bool):
        return float(value)
    return None


def _shown(value) -> str:
    if isinstance(value, numbers.Real) and not isinstance(value, (bool, numbers.Integral)):
        return f"{float(value):g}"
    return repr(value)


def between(name: str, value: float, low: float, high: float, master: str, fix: str, *, unit: str = "mm",
            above: bool = False) -> float:
    """``value`` as a float, or ParameterError naming ``name`` unless it is a real number (not a
    string or a bool), finite, with ``low <= value <= high`` (``low < value`` when ``above``).

    Every number check of the masters ends here, so each message has the form of every input
    check: ``<master>: <name> must be <the allowed range>, got <value>: <fix>``.
    """
    v = _real(value)
    if v is None or not (math.isfinite(v) and (low < v if above else low <= v) and v <= high):
        if above and low == 0:
            allowed = f"a finite positive number of {unit}, at most {high:g}"
        else:
            allowed = f"a finite number of {unit} from {low:g} to {high:g}"
        raise ParameterError(f"{master}: {name} must be {allowed}, got {_shown(value)}: {fix}")
    return v


def positive(name: str, value: float, master: str, hint: str = "", *, high: float = MAX_MM) -> float:
    """``value`` as a float, or ParameterError naming ``name`` unless it is a real number
    with 0 < value <= ``high`` (mm)."""
    fix = hint.lstrip(": ;,") if hint else f"give {name} in mm"
    return between(name, value, 0.0, high, master, fix, above=True)


def at_least(name: str, value: float, minimum: float, master: str, why: str) -> float:
    """ParameterError naming ``name`` unless ``value >= minimum``; ``why`` says what the minimum is."""
    v = positive(name, value, master, f"make {name} at least {minimum:.3g} mm ({why})")
    if v < minimum - 1e-9:
        raise ParameterError(f"{master}: {name}={v:g} mm is too small: {why}; make {name} at least {minimum:.3g} mm")
    return v


def size_or_none(name: str, value: float, minimum: float, master: str, why: str) -> float:
    """A size where 0 means none (a hole, a bore): 0.0, or at least ``minimum`` mm, or ParameterError."""
    v = between(name, value, 0.0, MAX_MM, master, f"give 0 for none, or at least {minimum:.3g} mm ({why})")
    if 0 < v < minimum - 1e-9:
        raise ParameterError(
            f"{master}: {name}={v:g} mm is too small: {why}; make {name} at least {minimum:.3g} mm, or 0 for none"
        )
    return v


def whole(name: str, value: int, minimum: int, master: str, why: str, maximum: int = 100_000) -> int:
    """ParameterError naming ``name`` unless ``value`` is a whole number from ``minimum`` to ``maximum``."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise ParameterError(
            f"{master}: {name} must be a whole number from {minimum} to {maximum}, got {_shown(value)}: {why}"
        )
    if value < minimum:
        raise ParameterError(f"{master}: {name}={value} is too few: {why}; make {name} at least {minimum}")
    if value > maximum:
        raise ParameterError(
            f"{master}: {name} must be a whole number from {minimum} to {maximum}, got {value}: make {name} smaller"
        )
    return int(value)


def degrees(name: str, value: float, master: str) -> float:
    """``value`` in degrees, a finite real number from -3600 to 3600 (ten turns), or ParameterError."""
    return between(name, value, -3600.0, 3600.0, master, "give the angle in degrees counterclockwise, e.g. 30",
                   unit="degrees")


def kerf_of(stack: Stack, kerf: float | None, master: str) -> float:
    """The kerf to design clearances for: ``kerf`` or the stack's process kerf (0.2 mm by default)."""
    return positive(
        "kerf", stack.process.kerf if kerf is None else kerf, master,
        "give the laser's kerf in mm, or leave it out for the stack's", high=MAX_KERF,
    )


def point(at: PointLike, master: str) -> Point:
    """(x, y) of a point or of a placed master's ``center``: real numbers, finite, within
    the largest work area (a point outside this stack's is refused when the parts are laid out)."""
    if isinstance(at, Placed):
        return at.center
    coords = None
    if not isinstance(at, (str, bytes)) and hasattr(at, "__iter__"):
        coords = [_real(v) for v in at]
    if coords is None or len(coords) != 2 or any(c is None for c in coords):
        raise ParameterError(
            f"{master}: at must be an (x, y) point in mm or a placed master, got {_shown(at)}: give e.g. at=(50, 25)"
        )
    if not all(math.isfinite(c) and -MAX_MM <= c <= MAX_MM for c in coords):
        raise ParameterError(
            f"{master}: at must be an (x, y) point of finite numbers of mm from {-MAX_MM:g} to {MAX_MM:g}, "
            f"got {_shown(at)}: give a point inside the work area"
        )
    return (coords[0], coords[1])


def span(stack: Stack, sheets: SheetsLike, param: str, master: str) -> tuple[int, int]:
    """``sheets`` as (first, last); PlacementError unless both exist in ``stack``."""
    n = len(stack.sheets)
    parsed = Stack.sheet_span(sheets)
    if parsed is None:
        raise ParameterError(
            f"{master}: {param} must be a sheet index from 0 to {n - 1} or a (first, last) pair of them, "
            f"got {_shown(sheets)}: give e.g. {param}=1"
        )
    lo, hi = parsed
    if not (0 <= lo <= hi < n):
        raise PlacementError(
            f"{master}: {param}={sheets!r} is not in this stack, which has sheets 0..{n - 1}: "
            f"choose sheets between 0 and {n - 1}, first <= last"
        )
    return lo, hi


def need_sheet(stack: Stack, sheet: int, what: str, param: str, value, master: str) -> int:
    """PlacementError unless ``sheet`` exists: ``what`` (e.g. "the cover above") needs it."""
    n = len(stack.sheets)
    if not 0 <= sheet < n:
        where = "above" if sheet >= n else "below"
        fix = f"lower {param}" if sheet >= n else f"raise {param}"
        raise PlacementError(
            f"{master}: {what} needs sheet {sheet}, which does not exist (the stack has sheets 0..{n - 1}): "
            f"with {param}={value!r} there is no sheet {where}; {fix} or add a sheet"
        )
    return sheet


def free_name(stack: Stack, name: str | None, default: str, roles: Iterable[str], master: str) -> str:
    """``name``, or ``default`` (numbered if taken); PlacementError if a given name clashes."""
    taken = {p.name for p in stack.parts}

    def clash(base: str) -> bool:
        return base in taken or any(f"{base}.{r}" in taken for r in roles)

    if name is not None:
        if clash(name):
            raise PlacementError(f"{master}: name={name!r} is taken by a part on the stack: give another name")
        return name
    i, base = 1, default
    while clash(base):
        i += 1
        base = f"{default}{i}"
    return base


def parts_at(stack: Stack, sketch, sheet: int) -> list[str]:
    """Names of the stack's parts whose material in ``sheet`` lies under ``sketch`` (mm^2 > 0.5)."""
    if not 0 <= sheet < len(stack.sheets):
        return []
    fp = footprint(sketch, stack.tolerance)
    out = []
    for p in stack.parts:
        g = p.footprints.get(sheet)
        if g is not None and g.intersection(fp).area > 0.5:
            out.append(p.name)
    return out


# -- laying out the parts -------------------------------------------------------------


@dataclass
class _Planned:
    role: str
    name: str
    sketch: object
    sheets: tuple[int, int]
    loose: bool


class Layout:
    """The parts a master is about to add, checked together before any is added.

    ``layout.part(role, sketch, sheets)`` plans a part; ``layout.commit()`` checks them all
    against the work area and the stack's parts, then extrudes them in order, loosens
    every part planned with ``loose=True`` from everything it touches (``stack.loosen(p)``)
    and returns role -> Part. The master then welds what must hold together.
    """

    def __init__(self, stack: Stack, name: str, master: str, at_param: str = "at"):
        self.stack = stack
        self.name = name
        self.master = master
        self.at_param = at_param
        self.planned: list[_Planned] = []

    def part(self, role: str, sketch, sheets: tuple[int, int], *, main: bool = False, loose: bool = True) -> None:
        name = self.name if main else f"{self.name}.{role}"
        self.planned.append(_Planned(role, name, sketch, sheets, loose))

    def check(self) -> None:
        """PlacementError if a planned part leaves the work area or overlaps a part on the stack."""
        self._check_inside()
        self._check_overlaps()

    def commit(self) -> dict[str, object]:
        """Check, then extrude every planned part (loosening the loose ones); role -> Part."""
        self.check()
        parts = {}
        for p in self.planned:
            parts[p.role] = self.stack.extrude(p.sketch, sheets=p.sheets, name=p.name)
        for p in self.planned:
            if p.loose:
                self.stack.loosen(parts[p.role])
        return parts

    def _check_inside(self) -> None:
        w, h = self.stack.width, self.stack.height
        for p in self.planned:
            bb = p.sketch.bounding_box()
            # (how far past the edge, which edge, which way to move)
            over = [
                (-bb.min.X, "left", "right"),
                (bb.max.X - w, "right", "left"),
                (-bb.min.Y, "bottom", "up"),
                (bb.max.Y - h, "top", "down"),
            ]
            by, edge, move = max(over)
            if by > 1e-6:
                raise PlacementError(
                    f"{self.master} '{self.name}': its part '{p.name}' reaches {by:.1f} mm past the {edge} edge "
                    f"of the {w:g} x {h:g} mm work area: move {self.at_param} at least {by:.1f} mm {move} "
                    f"(or make the master smaller)"
                )

    def _check_overlaps(self) -> None:
        tol = self.stack.tolerance
        mine = [(p, footprint(p.sketch, tol).buffer(-CHECK_INSET)) for p in self.planned]
        for i, (p, fp) in enumerate(mine):
            for q, fq in mine[:i]:
                if _share_sheets(p.sheets, q.sheets) and fp.intersection(fq).area > 1e-3:
                    raise PlacementError(  # pragma: no cover - a master's own layout bug
                        f"{self.master} '{self.name}': its parts '{q.name}' and '{p.name}' overlap"
                    )
            for other in self.stack.parts:
                for sheet in range(p.sheets[0], p.sheets[1] + 1):
                    g = other.footprints.get(sheet)
                    if g is None:
                        continue
                    shared = g.intersection(fp)
                    if shared.area > 1e-3:
                        c = shared.representative_point()
                        raise PlacementError(
                            f"{self.master} '{self.name}': its part '{p.name}' would overlap part "
                            f"'{other.name}' in sheet {sheet} at ({c.x:.1f}, {c.y:.1f}): place the master "
                            f"before that part and extrude the part from `outline - master.clearance`, "
                            f"or move {self.at_param}"
                        )


def _share_sheets(a: tuple[int, int], b: tuple[int, int]) -> bool:
    return a[0] <= b[1] and b[0] <= a[1]


# -- 2D helpers -------------------------------------------------------------------------


def footprint(sketch, tolerance: float = 0.01):
    """A build123d Sketch/Face as a shapely (Multi)Polygon, edges discretised to ``tolerance``."""
    from shapely.geometry import Polygon
    from shapely.ops import unary_union

    polys = []
    for face in sketch.faces():
        outer = [(v.X, v.Y) for v in face.outer_wire().positions(deflection=tolerance)]
        holes = [[(v.X, v.Y) for v in w.positions(deflection=tolerance)] for w in face.inner_wires()]
        polys.append(Polygon(outer, holes).buffer(0))
    return unary_union(polys)


def place(sketch, at: Point, angle: float = 0.0, master: str | None = None):
    """``sketch`` (drawn about the origin) rotated by ``angle`` degrees, then moved to ``at``.

    ``angle`` is checked (:func:`degrees`); the message names ``master``, by default the
    master whose function called this one (its ``master`` or ``layout.master``).
    """
    from build123d import Pos, Rot

    turn = degrees("its angle (angle= or rotation=)", angle, master or _calling_master())
    return Pos(at[0], at[1]) * (Rot(Z=turn) * sketch if turn else sketch)


def _calling_master() -> str:
    """The name of the master being placed: the ``master`` (or ``layout.master``) of the
    nearest calling frame that has one."""
    import sys

    frame = sys._getframe(2)
    for _ in range(4):
        if frame is None:
            break
        local = frame.f_locals
        name = local.get("master") or getattr(local.get("layout"), "master", None)
        if isinstance(name, str):
            return name
        frame = frame.f_back
    return "the master"


def polar(at: Point, radius: float, angle: float) -> Point:
    """The point ``radius`` mm from ``at`` in the direction ``angle`` (degrees, counterclockwise from +x)."""
    a = math.radians(angle)
    return (at[0] + radius * math.cos(a), at[1] + radius * math.sin(a))


def stadium(a: Point, b: Point, radius: float):
    """A bar with round ends of ``radius`` from point ``a`` to point ``b`` (a link, a lever)."""
    from build123d import Circle, Pos, Rectangle, Rot

    length = math.dist(a, b)
    angle = math.degrees(math.atan2(b[1] - a[1], b[0] - a[0]))
    mid = ((a[0] + b[0]) / 2, (a[1] + b[1]) / 2)
    body = Pos(*mid) * Rot(Z=angle) * Rectangle(length, 2 * radius)
    return body + Pos(*a) * Circle(radius) + Pos(*b) * Circle(radius)
