"""Sheets, parts and bodies as records, and shapes in: build123d and CadQuery objects, and
the colours of an assembly's solids."""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass
from typing import Union

import numpy as np

from ..errors import (
    BodyError,
    PartError,
    StackDefinitionError,
    StackError,
)

SheetsLike = Union[int, tuple[int, int]]
"""``1`` is sheet 1 alone; ``(0, 2)`` is sheets 0 to 2 inclusive."""


class StackWarning(UserWarning):
    """A stack the paper's process may not handle well (thin sheets, tall stacks)."""


# -- the numbers a model gives: checked where they enter ---------------------------------

MAX_SHEETS = 100
"""Most sheets a Stack may have: the planner's time grows fast with the sheets (300 take
over a minute), and no laser focuses through more."""
MAX_THICKNESS = 100.0
"""mm: thickest sheet a Stack takes (a material profile refuses any over its stack height)."""
MAX_SIZE = 10_000.0
"""mm: widest work area a Stack takes (no laser bed is larger; the bed check comes at save)."""
MAX_STRENGTH = 1e9
"""N: most a weld may be asked to hold. A spiral over a whole 600 x 300 mm bed holds 3e5 N;
the planner refuses what an overlap cannot carry, naming the most it does, and this bound
keeps the numbers it computes with sane."""


def number(
    value,
    what: str,
    where: str,
    *,
    high: float,
    low: float = 0.0,
    above: bool = True,
    unit: str = "mm",
    fix: str,
    error: type[StackError],
) -> float:
    """``value`` as a float if it is a real number (not a string or a bool) in range, else
    ``error`` in the one form every input check has: ``<where>: <what> must be <the
    allowed range>, got <value>: <what to change>``. The range is ``low < v <= high``
    (``above``) or ``low <= v <= high``."""
    ok = isinstance(value, numbers.Real) and not isinstance(value, bool)
    v = float(value) if ok else math.nan
    if not (math.isfinite(v) and (v > low if above else v >= low) and v <= high):
        raise error(f"{where}: {what} must be {allowed(low, high, above, unit)}, got {shown(value)}: {fix}")
    return v


def stack_numbers(sheets, thickness, size, tolerance, snap) -> tuple[list[float], float, float, float, float]:
    """``Stack(...)``'s numbers checked (see :func:`number`): the thickness of every sheet,
    the work area's width and height, the tolerance and the snap."""
    where = "Stack"
    if isinstance(thickness, (str, bytes)) or not (
        isinstance(thickness, numbers.Real) or hasattr(thickness, "__iter__")
    ):
        raise StackDefinitionError(
            f"{where}: thickness must be {allowed(0.0, MAX_THICKNESS, True, 'mm')}, or a list of them, one per "
            f"sheet bottom first, got {shown(thickness)}: give e.g. thickness=3 or thickness=[3, 3, 2]"
        )
    one = isinstance(thickness, numbers.Real)
    given = None if one else list(thickness)
    if sheets is None:
        sheets = 3 if one else len(given)
    many = isinstance(sheets, numbers.Integral) and sheets > MAX_SHEETS
    whole(sheets, "sheets", where, low=1, high=MAX_SHEETS, error=StackDefinitionError,
          fix=f"give at most {MAX_SHEETS} sheets: split the object into stacks" if many else "give at least one sheet")
    thicknesses = [thickness] * sheets if one else given
    if len(thicknesses) != sheets:
        raise StackDefinitionError(
            f"{len(thicknesses)} thicknesses given for {sheets} sheets: give one per sheet, bottom first"
        )
    thicknesses = [
        number(t, f"the thickness of sheet {i}", where, high=MAX_THICKNESS, error=StackDefinitionError,
               fix="give every sheet a positive thickness in mm (3 for 3 mm acrylic)")
        for i, t in enumerate(thicknesses)
    ]
    try:
        if isinstance(size, (str, bytes)):
            raise TypeError
        width, height = size
    except (TypeError, ValueError):
        raise StackDefinitionError(
            f"{where}: size must be the work area's (width, height) in mm, got {shown(size)}: give e.g. size=(200, 50)"
        ) from None
    width, height = (
        number(v, f"the work area's {axis} (size)", where, high=MAX_SIZE, error=StackDefinitionError,
               fix=f"give size=(width, height) in mm, each positive and at most {MAX_SIZE:g}")
        for v, axis in ((width, "width"), (height, "height"))
    )
    tolerance = number(tolerance, "tolerance", where, low=1e-4, high=1.0, above=False, error=StackDefinitionError,
                       fix="it is the chordal tolerance of curves, mm; leave it out for 0.01")
    snap = number(snap, "snap", where, low=0.0, high=0.1, above=False, error=StackDefinitionError,
                  fix="it is how far a face may sit from a sheet boundary, mm; leave it out for 0.001")
    return thicknesses, width, height, tolerance, snap


def whole(value, what: str, where: str, *, low: int, high: int, fix: str, error: type[StackError]) -> int:
    """``value`` if it is a whole number (not a bool) from ``low`` to ``high``, else ``error``
    in the form of :func:`number`."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or not low <= value <= high:
        raise error(f"{where}: {what} must be a whole number from {low} to {high}, got {shown(value)}: {fix}")
    return int(value)


def allowed(low: float, high: float, above: bool, unit: str) -> str:
    """The allowed range, in words: ``a finite positive number of mm, at most 100``."""
    noun = "force in N" if unit == "N" else f"number of {unit}"
    if above and low == 0:
        return f"a finite positive {noun}, at most {high:g}"
    if above:
        return f"a finite {noun} above {low:g} and at most {high:g}"
    return f"a finite {noun} from {low:g} to {high:g}"


def shown(value) -> str:
    """A value as a message shows it: numbers with ``:g`` (``1e+12``, ``nan``), others by repr."""
    if isinstance(value, numbers.Real) and not isinstance(value, (bool, numbers.Integral)):
        return f"{float(value):g}"
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


@dataclass(frozen=True)
class Sheet:
    index: int
    z: float
    thickness: float

    @property
    def top(self) -> float:
        return self.z + self.thickness


@dataclass
class Part:
    """A named part: its build123d shape and where it lies in the stack."""

    name: str
    shape: object
    lo: int
    hi: int
    footprints: dict  # sheet -> shapely geometry
    edges: dict  # sheet -> [ExactEdge]
    stairs: tuple | None = None  # stair-stepped (fit=): (TriMesh, label or None for all, fit)

    @property
    def sheets(self) -> range:
        return range(self.lo, self.hi + 1)


@dataclass(frozen=True)
class Body:
    """Parts that come out as one rigid piece."""

    name: str
    parts: tuple[str, ...]


PartRef = Union[str, Part, object]


def place_of(geom):
    """The point a message names for an area: its centroid, or a point inside it if that lies outside."""
    c = geom.centroid
    return c if geom.contains(c) else geom.representative_point()


def span(p: Part) -> str:
    return span_of(p.lo, p.hi)


def span_of(lo: int, hi: int) -> str:
    return f"sheet {lo}" if lo == hi else f"sheets {lo}-{hi}"


def coloured_solids(shape, name: str) -> list[tuple[object, object]]:
    """(solid, colour) for each solid of ``shape``, in order, placed where ``shape`` puts it.

    ``Compound.solids()`` returns fresh wrappers without ``color``, so the colours are read
    from the ``children`` tree: a solid takes its nearest coloured ancestor's colour. The
    children keep their coordinates relative to their parent (``Pos(...) * assembly`` moves
    only the root), so the geometry comes from ``shape.solids()``, whose depth-first order
    is the children's.
    """
    colours: list[tuple[float, object]] = []  # (volume, colour) per leaf solid, depth first

    def walk(node, inherited) -> None:
        colour = getattr(node, "color", None) or inherited
        kids = list(getattr(node, "children", None) or ())
        if kids:
            for kid in kids:
                walk(kid, colour)
        else:
            colours.extend((solid.volume, colour) for solid in node.solids())

    walk(shape, None)
    solids = list(shape.solids())
    if len(solids) != len(colours) or any(
        abs(s.volume - v) > 1e-6 * max(1.0, v) for s, (v, _) in zip(solids, colours)
    ):
        raise BodyError(
            f"part '{name}': cannot tell which solid has which colour "
            f"({len(solids)} solids, {len(colours)} in the children tree): build the compound with "
            f"Compound(children=[...]) and colour each child"
        )
    return [(s, c) for s, (_, c) in zip(solids, colours)]


def colour_key(colour) -> tuple | None:
    if colour is None:
        return None
    try:
        return tuple(round(float(c), 3) for c in tuple(colour))
    except TypeError:
        return (str(colour),)


def as_build123d(shape, name: str | None):
    """build123d shapes pass through; CadQuery objects are re-wrapped via their OCP shape."""
    import build123d as bd

    if isinstance(shape, bd.Shape):
        return shape
    vals = getattr(shape, "vals", None)  # a CadQuery Workplane: take its solids
    if callable(vals):
        objs = [o for o in vals() if hasattr(o, "wrapped")]
        if not objs:
            raise PartError(f"part '{name or '?'}': the Workplane holds no solids")
        wrapped = [bd.Solid(o.wrapped) if o.wrapped.ShapeType().name == "TopAbs_SOLID" else bd.Shape.cast(o.wrapped) for o in objs]
        return wrapped[0] if len(wrapped) == 1 else bd.Compound(wrapped)
    from OCP.TopoDS import TopoDS_Shape

    wrapped = getattr(shape, "wrapped", None)
    if isinstance(wrapped, TopoDS_Shape):
        return bd.Compound.cast(wrapped) if hasattr(bd.Compound, "cast") else bd.Shape.cast(wrapped)
    raise PartError(
        f"part '{name or '?'}': cannot add a {type(shape).__name__}: give a build123d shape or a CadQuery object"
    )


class FootprintBoxes:
    """The bounding boxes of the parts' footprints, one row per (part, sheet), in a growing array."""

    def __init__(self) -> None:
        self.rows = np.zeros((0, 5))  # sheet, min x, min y, max x, max y
        self.names: list[str] = []
        self.count = 0

    def add(self, part: Part) -> None:
        for sheet, fp in part.footprints.items():
            if self.count == len(self.rows):
                self.rows = np.vstack([self.rows, np.zeros((max(16, len(self.rows)), 5))])
            self.rows[self.count] = (sheet, *fp.bounds)
            self.names.append(part.name)
            self.count += 1

    def meeting(self, part: Part) -> set[str]:
        """Names of the parts with a box that meets one of ``part``'s in the same sheet."""
        rows, out = self.rows[: self.count], set()
        for sheet, fp in part.footprints.items():
            x0, y0, x1, y1 = fp.bounds
            hit = (rows[:, 0] == sheet) & (rows[:, 1] <= x1) & (rows[:, 3] >= x0) & (rows[:, 2] <= y1) & (rows[:, 4] >= y0)
            out.update(self.names[i] for i in np.flatnonzero(hit))
        return out
