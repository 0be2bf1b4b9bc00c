"""Checks of the design before planning: what no plan can make."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

from shapely import STRtree, maximum_inscribed_circle
from shapely.geometry import Point, box
from shapely.ops import unary_union

from ..errors import PlanError, fmt_point
from ..model.geometry import polygons
from ..model.sheetmap import SheetMap
from ..process.constants import Process
from .arrangement import MIN_WELD_AREA

if TYPE_CHECKING:
    from ..model.parts import Part


def check_connected(
    maps: list[SheetMap], bodies: dict[str, list[str]], process: Process,
    parts: Sequence[Part] = (), welds: Sequence[tuple[str, str, str]] = (),
) -> None:
    """Refuse a body whose material falls apart in the design: no weld can join it. A
    ``stack.weld`` request among ``welds`` (part, part, the user's line) that joins the parts
    of two such pieces is named, with its line."""
    for body, members in bodies.items():
        cells = [(m.index, p) for m in maps for p in polygons(m.geometry(body))]
        if len(cells) < 2:
            continue
        parent = list(range(len(cells)))

        def find(i):
            while parent[i] != i:
                parent[i] = parent[parent[i]]
                i = parent[i]
            return i

        tree = STRtree([p for _, p in cells])
        for i, (si, pi) in enumerate(cells):
            for j in tree.query(pi, predicate="intersects"):
                sj, pj = cells[int(j)]
                if abs(si - sj) == 1 and pi.intersection(pj).area >= MIN_WELD_AREA:
                    parent[find(i)] = find(int(j))
        groups = {find(i) for i in range(len(cells))}
        if len(groups) > 1:
            main = find(0)
            sheet, poly = next(c for i, c in enumerate(cells) if find(i) != main)
            p = poly.representative_point()
            apart = f"its material in sheet {sheet} at {fmt_point(p.x, p.y)} does not overlap the rest in the sheet above or below"
            request = _weld_apart(cells, find, [q for q in parts if q.name in members], welds)
            if request:
                a, b, site = request
                raise PlanError(
                    f"{site}: stack.weld('{a}', '{b}') cannot be made: body '{body}' (parts {', '.join(members)}) "
                    f"would not come out as one piece, {apart}; move the parts so that one lies on the other "
                    f"in adjacent sheets (at least {MIN_WELD_AREA:g} mm^2 of overlap), or drop the weld"
                )
            raise PlanError(
                f"body '{body}' (parts {', '.join(members)}) cannot come out as one piece: {apart}; "
                f"move the parts so they overlap, or loosen them"
            )


def _weld_apart(cells, find, parts: Sequence[Part], welds: Sequence[tuple[str, str, str]]):
    """The first weld request whose two parts lie in different pieces of ``cells``, or None."""
    names = {q.name for q in parts}
    group: dict[str, int] = {}
    for q in parts:
        sheet, fp = min(q.footprints.items(), key=lambda kv: kv[0])
        point = fp.representative_point()
        group[q.name] = next((find(i) for i, (s, c) in enumerate(cells) if s == sheet and c.buffer(1e-6).covers(point)), -1)
    return next(((a, b, site) for a, b, site in welds if a in names and b in names and group[a] != group[b]), None)


MITRE_LIMIT = 10.0
"""Mitre limit of the opening that finds thin parts: corners sharper than about 11 degrees
(2 asin(1 / limit)) lose their tip to it and count as slivers; blunter ones are kept whole."""

SEAM = 1.5
"""Features at most this many chordal tolerances wide are seams between outlines discretised
on different chords, not design features (slicing merges the ones a single body touches)."""


def check_subkerf(
    maps: list[SheetMap], bodies: dict[str, list[str]], process: Process, tolerance: float, allow: bool = False
) -> list[str]:
    """Refuse the features of the design narrower than the kerf (docs/process.md, Outcome).

    Per sheet: surplus thinner than the kerf between body material (a gap between two
    bodies, a hole or slot in one), and body material thinner than the kerf (a sliver).
    An edge two bodies share directly is no feature: the kerf is its running clearance.
    With ``allow`` (the material's ``allow_subkerf``) the messages are returned as
    warnings instead of raised.
    """
    kerf = process.kerf
    if kerf <= 2 * SEAM * tolerance:  # nothing between a seam and the kerf
        return []
    found = [f for m in maps for f in _sheet_features(m, bodies, kerf, tolerance)]
    if not found or allow:
        return found
    shown = found[:12]
    more = f"\n  ... and {len(found) - len(shown)} more" if len(found) > len(shown) else ""
    raise PlanError(
        f"{len(found)} feature(s) of the design are narrower than the {kerf:g} mm kerf, so the laser "
        f"cannot make them as designed (set allow_subkerf = true in the material profile to accept "
        f"them with a warning):\n  " + "\n  ".join(shown) + more
    )


def _sheet_features(m: SheetMap, bodies: dict[str, list[str]], kerf: float, tolerance: float) -> list[str]:
    geoms = {label: m.geometry(label) for label in m.labels if label is not None}
    # outside the sheet counts as surplus: a body near the sheet's edge makes no gap there
    frame = box(-2 * kerf, -2 * kerf, m.width + 2 * kerf, m.height + 2 * kerf).difference(m.work_area)
    surplus = unary_union([r.polygon for r in m.regions if r.is_surplus] + [frame])
    out = []
    for region in polygons(surplus):
        for width, at, thin in _thin_parts(region, kerf, tolerance):
            near = _touching(thin, geoms, tolerance)
            place, size = fmt_point(*at), _mm(width)
            if len(near) >= 2:
                names = " and ".join(_name(b, bodies) for b in near)
                out.append(
                    f"sheet {m.index}: the gap between bodies {names} at {place} is {size} mm wide, narrower "
                    f"than the {kerf:g} mm kerf: each cut's kerf would eat into the other body; widen the gap "
                    f"to at least {kerf:g} mm, or make the parts touch (share the edge)"
                )
            elif near:
                kind = "hole" if thin.area >= region.area - tolerance**2 else "slot"
                out.append(
                    f"sheet {m.index}: a {kind} in body {_name(near[0], bodies)} at {place} is {size} mm wide, "
                    f"narrower than the {kerf:g} mm kerf: it would come out about {_mm(width + kerf)} mm wide; "
                    f"widen it to at least {kerf:g} mm, or close it"
                )
    for label, geom in geoms.items():
        for region in polygons(geom):
            for width, at, thin in _thin_parts(region, kerf, tolerance):
                others = [b for b in _touching(thin, geoms, tolerance) if b != label]
                merge = f", or merge it into {' or '.join(_name(b, bodies) for b in others)}" if others else ""
                out.append(
                    f"sheet {m.index}: body {_name(label, bodies)} has a sliver {_mm(width)} mm wide at "
                    f"{fmt_point(*at)}, thinner than the {kerf:g} mm kerf: the cuts beside it would burn it away; "
                    f"make it at least {kerf:g} mm wide, or remove it{merge}"
                )
    return out


def _thin_parts(poly, kerf: float, tolerance: float):
    """(width, place, polygon) of every part of ``poly`` thinner than ``kerf``.

    Candidates are what a mitre opening (shrink by half the kerf, grow back) removes. A
    candidate is real when it is wider than a seam and a disc of (about) the kerf's diameter in
    ``poly`` cannot cover it at its middle or at its widest point: the mitre opening also
    drops specks next to corners whose short edges vanish when shrunk, which such discs cover.
    """
    half = (kerf - tolerance) / 2  # a gap within the chordal tolerance of the kerf is the kerf
    opened = poly.buffer(-half, join_style="mitre", mitre_limit=MITRE_LIMIT).buffer(
        half, join_style="mitre", mitre_limit=MITRE_LIMIT
    )
    speck = (SEAM * tolerance) ** 2
    if abs(poly.area - opened.area) <= speck:  # it dropped nothing bigger (fast: no overlay of near-equal shapes)
        return
    for thin in polygons(poly.difference(opened)):
        if thin.area <= speck:
            continue
        line = maximum_inscribed_circle(thin, tolerance / 10)
        width = 2 * line.length
        if width <= SEAM * tolerance:
            continue
        for at in (thin.representative_point(), Point(line.coords[0])):
            # every disc of that diameter holding ``at`` lies in this window
            covered = poly.intersection(at.buffer(1.2 * kerf).envelope).buffer(-half).buffer(half)
            if covered.is_empty or covered.distance(at) > tolerance:
                yield width, (at.x, at.y), thin
                break


def _touching(thin, geoms: dict, tolerance: float) -> list[str]:
    """Bodies that border ``thin`` along more than a seam's length, in name order."""
    near = thin.buffer(tolerance / 10)
    out = []
    for body, geom in geoms.items():
        if geom.intersects(near):
            local = geom.intersection(near.envelope).buffer(tolerance / 10)
            if thin.boundary.intersection(local).length > SEAM * tolerance:
                out.append(body)
    return sorted(out)


def _name(body: str, bodies: dict[str, list[str]]) -> str:
    parts = bodies.get(body, [body])
    return f"'{body}'" if list(parts) == [body] else f"'{body}' (parts {', '.join(parts)})"


def _mm(x: float) -> str:
    return f"{round(x, 2):g}"
