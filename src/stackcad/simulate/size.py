"""Designed size: where a release trims a body, the part comes out smaller than drawn.

A release evaporates the sliver beside its parent (docs/process.md, release): on the far side of
the parent's kerf from the part that stays at size. Where that sliver is a body's material
in its sheet, the body loses it: its edge moves in by up to the release offset plus the
release's own half kerf. The planner avoids that where it can (a pin gets the paper's spiral
instead of a welded circle); where the design leaves no choice (two bodies of adjacent sheets
sharing an outline, where the cut that makes the lower one fuses the upper one to it), the
job still passes, and this names the body, the depth and the length, and what to change.
"""

from __future__ import annotations

import numpy as np
import shapely
from shapely.geometry import LineString, Point

from ..errors import fmt_point
from ..model.geometry import tangent_stations
from ..model.sheetmap import SheetMap
from ..process.ops import Op
from .machine import Machine
from .outcome import UNDERSIZE, Problem

STATION = 1.0
"""Spacing (mm) of the samples along a release."""

TOLERANCE = 0.05
"""Trims shallower than this (mm) are within the machine's own repeatability: not reported."""


def trims(machine: Machine, sheet_maps: list[SheetMap], breaks: frozenset[int] = frozenset()) -> list[Problem]:
    """One warning per (release, sheet, body) whose evaporated sliver is a body's material;
    ``breaks``: the sheets the job's stages end with, which the advice keeps."""
    maps = {m.index: m for m in sheet_maps}
    half = machine.process.kerf / 2
    reach = machine.process.release_offset + 2 * half + TOLERANCE
    found = []
    for sheet, lines in sorted(machine.evaporated.items()):
        sheet_map = maps.get(sheet)
        if sheet_map is None:
            continue
        outlines: dict[str, object] = {}  # body -> its outline in this sheet, made once ("": which are bodies)
        healed = machine.healed_zones(sheet)
        for op_id, line in lines:
            op = machine.ran[op_id]
            parent = machine.ran.get(op.parent)
            if parent is not None:  # op.side is the parent's side: read it along the parent's travel
                line = along(line, parent.line)
            trimmed = _trimmed(line, op.side, half, sheet_map, healed, reach, outlines)
            for body, (depth, length, where) in sorted(trimmed.items()):
                found.append(_problem(op, machine.ran.get(op.parent), sheet, len(maps), breaks, body, depth, length, where))
    return found


def _trimmed(line: LineString, side: str, half: float, sheet_map: SheetMap, healed, reach: float, outlines) -> dict:
    """body -> (deepest trim, trimmed length, deepest point) along one release in one sheet:
    sampled every STATION mm at the far edge of its kerf."""
    line = _from_lowest(line)  # the same stations however path ordering turned or reversed it
    n = max(int(line.length / STATION), 1)
    at = line.length * (np.arange(n) + 0.5) / n
    a, b, m = tangent_stations(line, at)
    t = b - a
    t /= np.maximum(np.hypot(t[:, 0], t[:, 1]), 1e-12)[:, None]
    sign = 1.0 if side == "left" else -1.0
    edges = shapely.points(m + half * sign * np.column_stack([-t[:, 1], t[:, 0]]))  # the kerf's far edge
    regions = sheet_map.region_index.regions_at(edges)
    if "" not in outlines:  # per region: is it a body's? ([-1]: off the sheet)
        outlines[""] = np.array([r.label is not None for r in sheet_map.regions] + [False])
    keep = outlines[""][regions]
    for zone in healed:
        keep &= ~shapely.contains(zone, edges)
    out: dict[str, tuple] = {}
    kept = np.flatnonzero(keep)
    labels = [sheet_map.regions[regions[k]].label for k in kept]
    for label in dict.fromkeys(labels):
        if label not in outlines:
            outlines[label] = sheet_map.geometry(label).boundary
        ks = kept[[lab == label for lab in labels]]
        depths = shapely.distance(outlines[label], edges[ks])
        # deeper in, the release runs through the body, not along its edge: a sever (healed
        # or reported as one), not a change of size
        ok = (depths >= TOLERANCE) & (depths <= reach)
        if not ok.any():
            continue
        ks, depths = ks[ok], depths[ok]
        xy = shapely.get_coordinates(edges[ks])
        # the deepest point, ties (as printed) to the lowest, then to the first: one place for one trim
        # numpy's rounding, as round() of a numpy float is; lexsort is stable: the first of equals
        j = int(np.lexsort((np.round(xy[:, 1], 1), np.round(xy[:, 0], 1), -np.round(depths, 2)))[0])
        out[label] = (float(depths[j]), sum([line.length / n] * len(ks)), edges[ks[j]])  # summed as it was
    return out


def along(line: LineString, parent) -> LineString:
    """``line`` run the way ``parent`` runs (path order may reverse a release, not its side)."""
    coords = shapely.get_coordinates(line)
    if len(coords) < 2 or parent.length == 0:
        return line
    if line.is_closed and parent.is_closed and len(coords) >= 4:
        # GEOS's orientation of each ring as it stands, without building polygons of them
        same = shapely.is_ccw(shapely.linearrings(coords)) == shapely.is_ccw(
            shapely.linearrings(shapely.get_coordinates(parent))
        )
        return line if same else LineString(coords[::-1])
    mid = line.length / 2
    a, b = line.interpolate(max(mid - 1e-3, 0.0)), line.interpolate(min(mid + 1e-3, line.length))
    s = parent.project(line.interpolate(mid))
    c, d = parent.interpolate(max(s - 1e-3, 0.0)), parent.interpolate(min(s + 1e-3, parent.length))
    dot = (b.x - a.x) * (d.x - c.x) + (b.y - a.y) * (d.y - c.y)
    return line if dot >= 0 else LineString(coords[::-1])


def _from_lowest(line: LineString) -> LineString:
    """A closed line started at its lowest vertex (x, then y)."""
    coords = shapely.get_coordinates(line)
    if len(coords) < 4 or (coords[0] != coords[-1]).any():
        return line
    ring = coords[:-1]
    i = int(np.lexsort((ring[:, 1], ring[:, 0]))[0])  # stable: the first of equal vertices
    return LineString(np.vstack([ring[i:], ring[:i], ring[i : i + 1]]))


def _problem(op: Op, parent: Op | None, sheet: int, sheets: int, breaks, body: str, depth: float, length: float, where: Point):
    what = f"{parent.kind} {parent.id}" if parent is not None else f"op {op.parent}"
    earlier = ""  # a stage break under the sheet, unless the job has one there already
    if sheet - 1 not in breaks:
        tops = sorted(set(breaks) | {sheet - 1}) + [sheets - 1]
        stages = [list(range(lo + 1, top + 1)) for lo, top in zip([-1] + tops, tops)]
        earlier = (f", or cut the sheets under it in an earlier stage (end a stage with sheet {sheet - 1}: "
                   f"compile(stages={stages}), or --stages incremental)")
    return Problem(
        UNDERSIZE,
        "warning",
        (body,),
        sheet,
        (where.x, where.y),
        f"body '{body}' in sheet {sheet} comes out up to {depth:.2f} mm smaller than designed along "
        f"{length:.0f} mm near {fmt_point(where.x, where.y)}: release {op.id} frees it from what {what} fused "
        f"to it, and trims it; to keep it at size, let its outline differ from the part under it by at least "
        f"a kerf there{earlier}",
    )
