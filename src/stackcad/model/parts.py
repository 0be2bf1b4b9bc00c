"""Sheets, parts and bodies as records, and shapes in: build123d and CadQuery objects, and
the colours of an assembly's solids."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Union

from ..errors import (
    BodyError,
    PartError,
)

SheetsLike = Union[int, tuple[int, int]]
"""``1`` is sheet 1 alone; ``(0, 2)`` is sheets 0 to 2 inclusive."""


class StackWarning(UserWarning):
    """A stack the paper's process may not handle well (thin sheets, tall stacks)."""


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
