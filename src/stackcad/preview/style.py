"""The look of the pictures: colours per body and op kind, the view, and shared drawing helpers."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Sequence

from shapely.geometry import Polygon

PALETTE: tuple[str, ...] = (
    "#4878d0",  # blue
    "#ee854a",  # orange
    "#6acc64",  # green
    "#d65f5f",  # red
    "#956cb4",  # purple
    "#d5bb67",  # sand
    "#dc7ec0",  # pink
    "#82c6e2",  # sky
    "#8c613c",  # brown
    "#797979",  # grey
)
"""Body colours, given out in the order the bodies were made (then round again)."""


OP_COLOURS: dict[str, str] = {
    "cut": "#1b1b1b",
    "weld": "#d62728",
    "release": "#1f77b4",
    "heal": "#2ca02c",
}
"""Toolpath colour per operation kind."""


SURPLUS_COLOUR = "#b8c4d0"
"""Surplus (faint, see-through in the exploded view)."""


REMOVE_COLOUR = "#d0342c"
"""Pieces to take out at a stage break (hatched, in the toolpath panel of the next stage)."""


OP_STYLE: dict[str, dict[str, Any]] = {
    # heals are wide halos under their parent cut; releases dashed over their parent
    "heal": {"linewidths": 3.2, "alpha": 0.55, "zorder": 2},
    "cut": {"linewidths": 0.8, "alpha": 1.0, "zorder": 3},
    "weld": {"linewidths": 1.3, "alpha": 1.0, "zorder": 4},
    "release": {"linewidths": 0.7, "alpha": 1.0, "zorder": 5, "linestyles": (0, (2.5, 1.5))},
}


@dataclass(frozen=True)
class View:
    """How the exploded view looks at the stack.

    Args:
        azimuth: turn of the work plane about z, degrees; 0 looks straight along +y with x
            to the right, 45 is the classic isometric corner view. Defaults to None: 30 for
            squarish stacks, less for long ones (16 for the scissors), so they stay readable.
        elevation: angle of the eye above the work plane, degrees (isometric: 35.26).
            Defaults to 50, a little steeper than isometric: flat objects read better.
        explode: how far each sheet moves up the page from the one below, as a fraction
            of a sheet's height on the page: 0 stacks them as they are, 1 shows each sheet
            whole. Defaults to None: chosen with a sideways shift too, so that the picture
            stays close to landscape.
    """

    azimuth: float | None = None
    elevation: float = 50.0
    explode: float | None = None


@dataclass
class Drawing:
    name: str
    sheet_maps: list
    bodies: list[str]
    parts: dict[str, list[str]]
    job: Any = None


def body_colours(bodies: Sequence[str]) -> dict[str, str]:
    """The colour of each body: ``PALETTE`` in the given order."""
    return {b: PALETTE[i % len(PALETTE)] for i, b in enumerate(bodies)}


def polygon_patch(rings: list[list[tuple[float, float]]], style: dict):
    from matplotlib.patches import PathPatch
    from matplotlib.path import Path as MPath

    verts, codes = [], []
    for ring in rings:
        if len(ring) < 3:
            continue
        if ring[0] == ring[-1]:
            ring = ring[:-1]
        verts += list(ring) + [ring[0]]
        codes += [MPath.MOVETO] + [MPath.LINETO] * (len(ring) - 1) + [MPath.CLOSEPOLY]
    kw = {k: v for k, v in style.items() if k != "body"}
    return PathPatch(MPath(verts, codes), **kw)


def darker(colour: str, f: float) -> str:
    from matplotlib.colors import to_hex, to_rgb

    r, g, b = to_rgb(colour)
    return to_hex((r * f, g * f, b * f))


def body_label(body: str, parts: dict[str, list[str]]) -> str:
    others = [p for p in parts.get(body, []) if p != body]
    if not others:
        return body
    listed = f"{body} (+ {', '.join(others)})"
    if len(others) <= 3 and len(listed) <= 44:
        return listed
    return f"{body} (+ {len(others)} parts)"


def polys(geom) -> list[Polygon]:
    if geom.is_empty:
        return []
    if isinstance(geom, Polygon):
        return [geom]
    return [g for g in getattr(geom, "geoms", []) if isinstance(g, Polygon) and not g.is_empty]
