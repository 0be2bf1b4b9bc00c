"""Checks of the design before planning: what no plan can make."""

from __future__ import annotations

from shapely import STRtree

from ..errors import PlanError, fmt_point
from ..model.geometry import polygons
from ..model.sheetmap import SheetMap
from ..process.constants import Process
from .arrangement import MIN_WELD_AREA


def check_connected(maps: list[SheetMap], bodies: dict[str, list[str]], process: Process) -> None:
    """Refuse a body whose material falls apart in the design: no weld can join it."""
    for body, parts in bodies.items():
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
            raise PlanError(
                f"body '{body}' (parts {', '.join(parts)}) cannot come out as one piece: its material in "
                f"sheet {sheet} at {fmt_point(p.x, p.y)} does not overlap the rest in the sheet above or "
                f"below; move the parts so they overlap, or loosen them"
            )
