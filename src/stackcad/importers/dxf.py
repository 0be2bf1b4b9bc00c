"""DXF in: a CAD drawing's closed outlines as a Stack.

- **Sheets** by layer: a layer named ``sheet 0`` or ``sheets 1-2`` (``sheet_0`` too), or
  the mapping ``layers={"base": 0, "lid": (1, 2)}``. Layers that are off or frozen are
  left out.
- **Outlines**: closed LWPOLYLINE and POLYLINE (bulges are arcs), CIRCLE, full ELLIPSE,
  closed SPLINE, and chains of LINE, ARC, open polylines, elliptic arcs and splines whose
  ends meet (within the stack's tolerance); blocks (INSERT) are exploded. Curves become
  polylines within the stack's chordal tolerance. A closed outline inside another of the
  same layer and colour is a hole.
- **Bodies** by colour (true colour, else ACI; BYLAYER takes the layer's): each outer
  outline is a part named ``<layer>.<handle>``; parts of different colours are loose from
  each other, parts of one colour weld where they touch.
- **Units**: ``$INSUNITS`` (mm when unitless). There is no page: the drawing's bounding
  box grown by ``margin`` is the work area, its lower-left corner the origin.
"""

from __future__ import annotations

import math
import re
import warnings
from pathlib import Path

from shapely.affinity import translate

from ..errors import DrawingError, fmt_num, fmt_point
from ..model.parts import StackWarning
from ..process.limits import Limits, fmt_count, how
from .shapes import (MARGIN, Budget, Item, build, check_overlaps, check_ring, nested_regions, parse_sheets, span_text,
                     work_area)

MM_PER_UNIT = {
    0: 1.0, 1: 25.4, 2: 304.8, 4: 1.0, 5: 10.0, 6: 1000.0, 8: 25.4e-6, 9: 0.0254, 10: 914.4, 13: 1e-3, 14: 100.0,
    21: 1200 / 3937 * 1000, 22: 1000 / 39.37,
}
"""mm per drawing unit, by $INSUNITS code (0, unitless, is taken as mm)."""
OUTLINES = ("LWPOLYLINE", "POLYLINE", "CIRCLE", "ARC", "LINE", "ELLIPSE", "SPLINE")
REQUIRED = {
    "CIRCLE": (("center", 10), ("radius", 40)),
    "ARC": (("center", 10), ("radius", 40), ("start_angle", 50), ("end_angle", 51)),
    "LINE": (("start", 10), ("end", 11)),
    "ELLIPSE": (("center", 10), ("major_axis", 11), ("ratio", 40)),
    "INSERT": (("name", 2), ("insert", 10)),
}
"""Entity -> the (attribute, group code) it cannot be drawn without: ezdxf fills a missing one
with a default (a circle at (0, 0), of radius 1), which would cut the wrong part."""


def import_dxf(path, stack=None, thickness=3.0, *, layers: dict | None = None, name: str | None = None,
               margin: float = MARGIN, limits: dict | None = None):
    """Read a DXF drawing into a Stack (made, or ``stack`` added to), and return it.

    Args:
        path: the .dxf file.
        stack: a Stack to add the parts to, in the drawing's own coordinates (mm). Defaults
            to a new Stack round the drawing, one sheet per sheet its layers name.
        thickness: sheet thickness in mm for a new Stack, one for all or one per sheet.
        layers: layer name -> sheet (``0``), span (``(1, 2)``) or ``"sheets 1-2"``; layers not
            in it are read by name (``sheet 0``, ``sheets 1-2``).
        name: the new Stack's name (default: the file's stem); with ``stack``, a prefix for
            the part names.
        margin: mm of sheet round the drawing in a new Stack. Defaults to 5.
        limits: input limits raised for this file, e.g. ``{"dxf_entities": 200_000}``
            (``stackcad.process.limits``). Defaults to None: the limits in force.

    Raises:
        DrawingError: the file, the layer and the entity's handle, and what to change; or the
        input limit the file exceeds, its count and how to raise it.
    """
    import ezdxf

    path = Path(path)
    file = path.name
    if not path.is_file():
        raise DrawingError(f"{path}: no such file")
    limits = Limits(limits)
    limits.file(path, DrawingError)
    _records(path, file, limits)
    try:
        doc = ezdxf.readfile(str(path))
    except (OSError, ezdxf.DXFError) as e:
        why = " ".join(str(e).split())
        raise DrawingError(f"{file}: not readable as DXF ({type(e).__name__}: {why}): save it again as DXF") from e
    code = int(doc.header.get("$INSUNITS", 0) or 0)
    if code not in MM_PER_UNIT:
        from ezdxf.units import decode

        raise DrawingError(
            f"{file}: the drawing's units ($INSUNITS {code}, '{decode(code) if 0 <= code <= 24 else '?'}') are not "
            f"lengths stackcad cuts in: set them to mm (AutoCAD: UNITS, insertion scale Millimeters) and scale the "
            f"drawing to mm"
        )
    scale = MM_PER_UNIT[code]
    tolerance = stack.tolerance if stack is not None else 0.01
    _expanded(doc, file, limits)
    pieces, skipped = _pieces(doc, file, scale, tolerance, Budget(limits, file))
    if skipped:
        warnings.warn(
            f"{file}: not imported: " + ", ".join(f"{n} {k}" for k, n in sorted(skipped.items()))
            + " (only closed outlines are: LWPOLYLINE, POLYLINE, CIRCLE, ELLIPSE, SPLINE, or LINE/ARC chains)",
            StackWarning,
            stacklevel=2,
        )
    spans = _spans({p["layer"] for p in pieces}, layers or {}, file, stack)
    groups: dict[tuple[str, str], list] = {}
    for p in pieces:
        groups.setdefault((p["layer"], p["colour"]), []).append(p)
    items: list[Item] = []
    for (layer, colour), group in groups.items():
        rings = _rings(group, file, layer, tolerance)
        where = {owner: w for _, owner, w in rings}
        regions = nested_regions([(r, owner) for r, owner, _ in rings], lambda o: where[o])
        for owner, region in regions.items():
            items.append(Item(f"{layer}.{owner}", spans[layer], colour, region, where[owner], len(items)))
    if not items:
        raise DrawingError(
            f"{file}: no closed outlines in the model space: draw closed polylines or circles (or LINE/ARC chains "
            f"whose ends meet) on layers named 'sheet 0', 'sheets 1-2'..."
        )
    sheets = max(it.span[1] for it in items) + 1
    size = None
    if stack is None:
        x0 = min(it.region.bounds[0] for it in items)
        y0 = min(it.region.bounds[1] for it in items)
        x1 = max(it.region.bounds[2] for it in items)
        y1 = max(it.region.bounds[3] for it in items)
        (dx, dy), size = work_area((x0, y0, x1, y1), margin)
        for it in items:
            it.region = translate(it.region, dx, dy)
    check_overlaps(items, "dxf")
    prefix = f"{name}." if (name and stack is not None) else ""
    return build(items, stack, sheets=sheets, thickness=thickness, size=size, name=name or path.stem, prefix=prefix)


_RECORD = re.compile(rb"(?m)^ *0\r?\n[A-Z_]")
"""A record of a DXF file: group code 0 and the record's type (a value line is never followed
by a type, so a value of 0 is not counted)."""
OVERHEAD = 10_000
"""Records a file holds besides its entities: tables, block headers, objects (a new drawing has some 200)."""


def _records(path: Path, file: str, limits: Limits) -> None:
    """DrawingError if the file holds more records than ``dxf_entities`` allows (plus the
    tables' and objects' ``OVERHEAD``), counted in the text before ezdxf reads it (which takes
    about a minute and gigabytes for a million entities)."""
    data = path.read_bytes()
    if data.startswith(b"AutoCAD Binary DXF"):
        return
    n = sum(1 for _ in _RECORD.finditer(data))
    limit = limits["dxf_entities"]
    if n > limit + OVERHEAD:
        limits.check("dxf_entities", n - OVERHEAD, file, DrawingError, f"{fmt_count(n)} records (entities, tables, objects)")


def _copies(insert) -> int:
    """How many copies of its block an INSERT places: rows x columns of a MINSERT array, else 1."""
    return max(1, int(insert.dxf.get("row_count", 1) or 1)) * max(1, int(insert.dxf.get("column_count", 1) or 1))


def _expanded(doc, file: str, limits: Limits) -> None:
    """DrawingError if the model space, every INSERT expanded (a MINSERT's rows x columns
    times), holds more entities than ``dxf_entities``, nests blocks deeper than ``depth``, or
    has a block that inserts itself (directly or through others). Each block is counted
    once, so a "block bomb" (blocks inserting each other in a fan) is counted, not built."""
    deepest = limits["depth"]
    memo: dict[str, tuple[int, int]] = {}  # block -> (entities expanded, levels of blocks in it)
    lines: dict[str, int] = {}

    def too_deep(chain: tuple[str, ...]) -> DrawingError:
        return DrawingError(
            f"{file}: blocks are inserted {len(chain)} deep (" + " > ".join(f"'{b}'" for b in chain) + "), over "
            f"the input limit depth = {fmt_count(deepest)}: explode the nested blocks, or {how('depth', len(chain))}"
        )

    def count(entities, chain: tuple[str, ...]) -> tuple[int, int]:
        n, levels = 0, 0
        for e in entities:
            _complete(e, file, lines)
            if e.dxftype() != "INSERT":
                n += 1
                continue
            block = e.dxf.get("name", "")
            if block in chain:
                loop = " > ".join(f"'{b}'" for b in chain[chain.index(block):] + (block,))
                raise DrawingError(
                    f"{file}: block '{block}' inserts itself ({loop}, INSERT {e.dxf.get('handle', '?')}): an endless "
                    f"copy; explode or delete the INSERT inside the block (AutoCAD: BEDIT)"
                )
            if len(chain) + 1 > deepest:
                raise too_deep(chain + (block,))
            if block not in memo:
                content = doc.blocks.get(block)
                memo[block] = (0, 0) if content is None else count(content, chain + (block,))
            inside, below = memo[block]
            if len(chain) + 1 + below > deepest:  # counted before from higher up: as deep from here?
                raise too_deep(chain + (block,) + ("...",) * below)
            n, levels = n + _copies(e) * inside, max(levels, below + 1)
        return n, levels

    n, _ = count(doc.modelspace(), ())
    limits.check("dxf_entities", n, file, DrawingError,
                 f"{fmt_count(n)} entities in the model space (each block insert counted as what it copies)")


def _complete(e, file: str, lines: dict) -> None:
    """DrawingError naming the entity's handle and line if a group code it needs is missing
    (``lines``: handle -> line, filled from the file on the first error)."""
    kind = e.dxftype()
    missing = [f"{name} (group code {code})" for name, code in REQUIRED.get(kind, ()) if not e.dxf.hasattr(name)]
    if kind in ("LWPOLYLINE", "POLYLINE") and not len(e):
        missing.append("its vertices (group codes 10, 20)")
    if kind == "SPLINE" and not (e.control_point_count() or e.fit_point_count()):
        missing.append("its control or fit points (group codes 10, 11)")
    if missing:
        handle = e.dxf.get("handle", "?")
        line = _line_of(e.doc, handle, lines)
        raise DrawingError(
            f"{file}: {kind} {handle}" + (f" (line {line})" if line else "") + f" lacks {', '.join(missing)}: the "
            f"file is damaged or was written wrongly; redraw the entity, or save the drawing again from its CAD program"
        )


def _line_of(doc, handle: str, lines: dict) -> int | None:
    """The line of the DXF file where the entity with ``handle`` starts (its ``0`` tag), or None."""
    path = getattr(doc, "filename", None)
    if not lines and path:
        try:
            text = Path(path).read_text(encoding="utf-8", errors="replace").splitlines()
        except OSError:
            return None
        start = 0
        for i in range(0, len(text) - 1, 2):
            code = text[i].strip()
            if code == "0":
                start = i + 1
            elif code == "5":
                lines.setdefault(text[i + 1].strip(), start)
    return lines.get(handle)


def _pieces(doc, file: str, scale: float, tolerance: float, budget: Budget) -> tuple[list[dict], dict[str, int]]:
    """Every outline entity as a polyline in mm: layer, colour, handle, points, closed."""
    from itertools import islice

    from ezdxf import path as dxfpath

    pieces: list[dict] = []
    skipped: dict[str, int] = {}
    off: dict[str, int] = {}

    def visit(entities, insert=None):
        for e in entities:
            kind = e.dxftype()
            layer = e.dxf.get("layer", "0")
            if insert is not None and layer == "0":
                layer = insert["layer"]
            table = doc.layers.get(layer) if doc.layers.has_entry(layer) else None
            if table is not None and (table.is_off() or table.is_frozen()):
                off[layer] = off.get(layer, 0) + 1
                continue
            handle = insert["handle"] if insert is not None else e.dxf.get("handle", "?")
            if kind == "INSERT":
                copies = list(e.multi_insert())  # a MINSERT's every row and column; a plain INSERT once
                for k, copy in enumerate(copies):  # each copy of a top-level array is a part of its own
                    own = f"{handle}.{k + 1}" if len(copies) > 1 and insert is None else handle
                    visit(copy.virtual_entities(), insert or {"layer": layer, "handle": own, "colour": _colour(e, doc, None)})
                continue
            if kind not in OUTLINES:
                skipped[kind] = skipped.get(kind, 0) + 1
                continue
            where = f"{file}: layer '{layer}', {kind} {handle}"
            try:
                path = dxfpath.make_path(e)
            except Exception as exc:  # ezdxf refuses degenerate entities its own way
                raise DrawingError(f"{where}: cannot follow its outline ({exc}): redraw it") from exc
            # its control points checked before it is flattened: a NaN or a point 1e300 mm out never ends
            budget.place([(v.x * scale, v.y * scale, v.z * scale) for v in path.control_vertices()], where)
            cap = int(budget.limits["vertices"] - budget.used) + 1
            pts = [(v.x * scale, v.y * scale, v.z * scale) for v in islice(path.flattening(tolerance / scale), cap)]
            budget.take(pts, where)
            if len(pts) < 2:
                continue
            zs = [p[2] for p in pts]
            if max(zs) - min(zs) > tolerance:
                raise DrawingError(
                    f"{where} is not flat in the XY plane (z from {fmt_num(min(zs), 2)} to {fmt_num(max(zs), 2)} mm): "
                    f"draw outlines in plan view (UCS World)"
                )
            xy = [(x, y) for x, y, _ in pts]
            closed = math.hypot(xy[0][0] - xy[-1][0], xy[0][1] - xy[-1][1]) <= tolerance
            colour = _colour(e, doc, insert["colour"] if insert is not None else None)
            pieces.append({"layer": layer, "colour": colour, "handle": handle, "kind": kind, "points": xy,
                           "closed": closed, "where": where})

    visit(doc.modelspace())
    for layer, n in sorted(off.items()):
        warnings.warn(f"{file}: layer '{layer}' is off or frozen: its {n} entities are not imported", StackWarning, stacklevel=3)
    return pieces, skipped


def _colour(e, doc, block_colour: str | None) -> str:
    """The entity's colour as '#rrggbb': its true colour, else its ACI (BYLAYER, BYBLOCK resolved)."""
    from ezdxf import colors

    if e.dxf.hasattr("true_color"):
        return "#%02x%02x%02x" % colors.int2rgb(e.dxf.true_color)
    aci = e.dxf.get("color", colors.BYLAYER)
    if aci == colors.BYBLOCK:
        if block_colour is not None:
            return block_colour
        aci = 7
    if aci == colors.BYLAYER:
        layer = e.dxf.get("layer", "0")
        table = doc.layers.get(layer) if doc.layers.has_entry(layer) else None
        if table is None:
            aci = 7
        elif table.dxf.hasattr("true_color"):
            return "#%02x%02x%02x" % colors.int2rgb(table.dxf.true_color)
        else:
            aci = abs(table.color)
    return "#%02x%02x%02x" % colors.aci2rgb(aci if 1 <= aci <= 255 else 7)


def _spans(names: set[str], mapping: dict, file: str, stack) -> dict[str, tuple[int, int]]:
    """Each layer's sheets: from ``mapping``, else from its name; a DrawingError for a layer naming none."""
    out = {}
    for layer in sorted(names):
        given = mapping.get(layer)
        if given is not None:
            if isinstance(given, int) and not isinstance(given, bool):
                s = (given, given) if given >= 0 else None
            elif isinstance(given, str):
                s = parse_sheets(given, bare=True)
            else:
                try:
                    lo, hi = (int(v) for v in given)
                    s = (lo, hi) if 0 <= lo <= hi else None
                except (TypeError, ValueError):
                    s = None
            if s is None:
                raise DrawingError(f"{file}: layers={{{layer!r}: {given!r}}} names no sheet: give a sheet (0), a span ((1, 2)) or 'sheets 1-2'")
        else:
            s = parse_sheets(layer.replace("_", " "))
            if s is None:
                raise DrawingError(
                    f"{file}: layer '{layer}' names no sheet: rename it 'sheet 0' or 'sheets 0-2', or pass "
                    f"layers={{{layer!r}: 0}}"
                )
        if stack is not None and s[1] >= len(stack.sheets):
            raise DrawingError(
                f"{file}: layer '{layer}' is on {span_text(s)}, but the stack has sheets 0..{len(stack.sheets) - 1}: "
                f"map it to a sheet of the stack, or give the stack more sheets"
            )
        out[layer] = s
    return out


def _rings(group: list[dict], file: str, layer: str, tolerance: float) -> list[tuple[object, str, str]]:
    """Closed outlines of one layer and colour: (ring, owner handle, where); open pieces chained."""
    fix = "redraw it without the loop, or split it into outlines that do not cross"
    out = []
    open_pieces = []
    for p in group:
        if p["closed"]:
            ring = check_ring(p["points"], p["where"], fix)
            if ring is not None:
                out.append((ring, p["handle"], p["where"]))
        else:
            open_pieces.append(p)
    for chain in _chains(open_pieces, tolerance):
        pts = list(chain[0][1])
        for _, q in chain[1:]:
            pts.extend(q[1:])
        chain = [p for p, _ in chain]
        names = ", ".join(f"{q['kind']} {q['handle']}" for q in chain[:4]) + (
            f" and {len(chain) - 4} more" if len(chain) > 4 else ""
        )
        if math.hypot(pts[0][0] - pts[-1][0], pts[0][1] - pts[-1][1]) > tolerance:
            raise DrawingError(
                f"{file}: layer '{layer}': the outline through {names} is open: its ends at {fmt_point(*pts[0])} and "
                f"{fmt_point(*pts[-1])} do not meet: close the gap (snap the ends together, or JOIN them into one "
                f"closed polyline) or delete the stray pieces"
            )
        where = f"{file}: layer '{layer}', the outline of {names}" if len(chain) > 1 else chain[0]["where"]
        ring = check_ring(pts, where, fix)
        if ring is not None:
            out.append((ring, chain[0]["handle"], where))
    return out


def _chains(pieces: list[dict], tolerance: float) -> list[list[tuple[dict, list]]]:
    """Open pieces joined end to end into chains: [(piece, its points in chain order)]."""
    left = list(pieces)
    chains = []

    def near(a, b) -> bool:
        return math.hypot(a[0] - b[0], a[1] - b[1]) <= tolerance

    def take(point, at_end: bool):
        """A piece that continues the chain at ``point``, oriented to follow it (or precede it)."""
        for q in left:
            pts = q["points"]
            if near(pts[0] if at_end else pts[-1], point):
                left.remove(q)
                return q, list(pts)
            if near(pts[-1] if at_end else pts[0], point):
                left.remove(q)
                return q, list(pts[::-1])
        return None

    while left:
        first = left.pop(0)
        chain = [(first, list(first["points"]))]
        while not near(chain[0][1][0], chain[-1][1][-1]):
            nxt = take(chain[-1][1][-1], True)
            if nxt is None:
                break
            chain.append(nxt)
        while not near(chain[0][1][0], chain[-1][1][-1]):
            prev = take(chain[0][1][0], False)
            if prev is None:
                break
            chain.insert(0, prev)
        chains.append(chain)
    return chains
