"""SVG in: an Inkscape (or any editor's) drawing as a Stack.

The page is the work area, in mm (the document's ``width``/``height`` units and its
``viewBox`` honoured; user units without a unit are CSS px, 96 to the inch), drawn the way
the editor shows it: y is flipped so the page's bottom-left corner is the origin. Every
transform is applied; arcs and Béziers become polylines within the stack's chordal
tolerance.

- **Sheets** by Inkscape layer (``sheets_by="layer"``): the bottom layer is sheet 0, the
  next sheet 1...; or, when the layers are labelled ``sheet 2`` / ``sheets 1-3``, by label
  (a sub-layer's label overrides its parent's). A drawing with no layers is one sheet.
  Hidden layers are left out. ``sheets_by="attribute"`` reads ``data-sheets="2"`` or
  ``"1-3"`` from the element or the nearest group around it.
- **Shapes.** A filled shape is the region its fill paints (``fill-rule`` nonzero or
  evenodd: a path with a hole is a face with a hole). A shape with no fill (outlines for
  the laser) must be closed; its outlines join the other unfilled outlines of its layer and
  colour, a contour inside another being a hole. Within one layer a later shape covers an
  earlier one, as the editor paints it.
- **Bodies** by colour (fill, else stroke): each element is a part named after its id;
  parts of different colours are loose from each other, parts of one colour weld where
  they touch (the paper's rule).
"""

from __future__ import annotations

import io
import math
import re
import warnings
import xml.etree.ElementTree as ET
from pathlib import Path

from ..errors import DrawingError, fmt_num, fmt_point
from ..model.parts import StackWarning
from ..process.limits import Limits, fmt_count, how
from .shapes import (Budget, Item, build, check_overlaps, check_ring, fill_region, nested_regions, paint, parse_sheets,
                     span_text)

SVG_NS = "http://www.w3.org/2000/svg"
INKSCAPE_NS = "http://www.inkscape.org/namespaces/inkscape"
PX = 25.4 / 96
"""mm per CSS px."""
_LENGTH = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*(px|mm|cm|in|pt|pc|q)?\s*$", re.IGNORECASE)
_MM = {"px": PX, "mm": 1.0, "cm": 10.0, "in": 25.4, "pt": 25.4 / 72, "pc": 25.4 / 6, "q": 0.25}
"""mm per unit of a length (CSS units)."""
_AUTO_ID = "stackcad-auto-"
_NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")
XLINK_HREF = "{http://www.w3.org/1999/xlink}href"
DRAWN = {"path": "d", "polyline": "points", "polygon": "points"}
"""Elements whose points are listed in an attribute (counted before the drawing is parsed)."""


def import_svg(path, stack=None, thickness=3.0, sheets_by: str = "layer", name: str | None = None, *,
               limits: dict | None = None):
    """Read an SVG drawing into a Stack (made, or ``stack`` added to), and return it.

    Args:
        path: the .svg file.
        stack: a Stack to add the drawing's parts to; its sheets must hold every layer's.
            Defaults to a new Stack: the page as work area, one sheet per layer.
        thickness: sheet thickness in mm for a new Stack, one for all or one per sheet.
        sheets_by: ``"layer"`` (Inkscape layers, bottom first, or labelled ``sheet N`` /
            ``sheets N-M``) or ``"attribute"`` (``data-sheets`` on elements or groups).
        name: the new Stack's name (default: the file's stem); with ``stack``, a prefix for
            the part names.
        limits: input limits raised for this file, e.g. ``{"svg_elements": 50_000}``
            (``stackcad.process.limits``). Defaults to None: the limits in force.

    Raises:
        DrawingError: the file, the layer and the element, and what to change; or the input
        limit the file exceeds, its count and how to raise it.
    """
    import svgelements as se

    path = Path(path)
    file = path.name
    if sheets_by not in ("layer", "attribute"):
        raise DrawingError(f"{file}: sheets_by must be 'layer' or 'attribute', got {sheets_by!r}")
    limits = Limits(limits)
    data, own, sizes = _read(path, limits)
    try:
        svg = se.SVG.parse(io.BytesIO(data), reify=True, ppi=96)
    except Exception as e:  # svgelements raises whatever its parsers raise
        raise DrawingError(f"{file}: cannot read the SVG ({type(e).__name__}: {e}): save it again as plain SVG") from e
    if not (svg.width > 0 and svg.height > 0):
        raise DrawingError(
            f"{file}: the page has no size ({fmt_num(svg.width, 1)} x {fmt_num(svg.height, 1)} px): set its width "
            f"and height in mm"
        )
    # the page in mm from the file's own lengths (svgelements rounds its mm to px factor)
    page = tuple(mm if mm is not None else px * PX for mm, px in zip(sizes, (svg.width, svg.height)))
    scale = (page[0] / svg.width, page[1] / svg.height)
    tolerance = stack.tolerance if stack is not None else 0.01
    far = limits["coordinate_mm"]
    if not all(0 < v <= far for v in page):
        raise DrawingError(
            f"{file}: the page is {fmt_num(page[0], 1)} x {fmt_num(page[1], 1)} mm, not a size a laser's bed has "
            f"(finite, at most coordinate_mm = {fmt_count(far)}): set its width and height in mm"
        )
    budget = Budget(limits, file)
    found = _walk(svg, own, file, se)
    spans, sheets = _sheets(found, file, sheets_by)
    if stack is not None:
        n = len(stack.sheets)
        for f, s in zip(found, spans):
            if s is not None and s[1] >= n:
                raise DrawingError(
                    f"{f['where']} is on {span_text(s)}, but the stack has sheets 0..{n - 1}: "
                    f"rename its layer (or data-sheets) to a sheet of the stack, or give the stack more sheets"
                )
    items, outlines = [], {}
    for order, (f, s) in enumerate(zip(found, spans)):
        items.extend(_item(f, s, order, page[1], scale, tolerance, se, outlines, budget))
    for (s, colour), rings in outlines.items():
        where = {owner: w for _, owner, w, _ in rings}
        orders = {owner: o for _, owner, _, o in rings}
        regions = nested_regions([(r, owner) for r, owner, _, _ in rings], lambda o: where[o])
        items.extend(Item(o, s, colour, reg, where[o], orders[o]) for o, reg in regions.items())
    items = paint(items)
    if not items:
        raise DrawingError(
            f"{file}: no closed shapes: draw filled shapes or closed outlines (a path ending in 'z'); "
            f"text must be turned into paths (Inkscape: Path > Object to Path)"
        )
    check_overlaps(items, "svg")
    prefix = f"{name}." if (name and stack is not None) else ""
    return build(items, stack, sheets=sheets, thickness=thickness, size=page, name=name or path.stem, prefix=prefix)


# -- the file --------------------------------------------------------------------------


def _read(path: Path, limits: Limits) -> tuple[bytes, dict[str, dict], list[float | None]]:
    """The document with an id on every element (so svgelements' tree maps back to the
    elements' own attributes, which it merges with inherited ones), {id: own attributes},
    and the page's width and height in mm (None where not given); the input limits checked
    on the XML tree, before svgelements expands it."""
    file = path.name
    if not path.is_file():
        raise DrawingError(f"{path}: no such file")
    limits.file(path, DrawingError)
    try:
        tree = ET.parse(path)
    except ET.ParseError as e:
        raise DrawingError(
            f"{file}: not readable as SVG (XML error: {e}): {_xml_cause(path, e.position)}save or export the drawing as SVG again"
        ) from e
    root = tree.getroot()
    if root.tag != f"{{{SVG_NS}}}svg":
        raise DrawingError(f"{file}: the root element is <{root.tag}>, not <svg>: export the drawing as SVG")
    _expanded(root, file, limits)
    sizes: list[float | None] = []
    for attr in ("width", "height"):
        value = root.get(attr)
        m = _LENGTH.match(value) if value is not None else None
        sizes.append(float(m.group(1)) * _MM[(m.group(2) or "px").lower()] if m else None)
        if value is not None and not m:
            raise DrawingError(
                f"{file}: the page {attr} '{value}' has units stackcad does not know: give it in mm, cm, in, pt, pc "
                f"or px (Inkscape: File > Document Properties > Custom size, units mm)"
            )
    if root.get("viewBox") is None and (root.get("width") is None or root.get("height") is None):
        raise DrawingError(f"{file}: the page has no size: give the <svg> a width and height in mm, or a viewBox")
    own: dict[str, dict] = {}
    seen: set[str] = set()
    for k, el in enumerate(root.iter()):
        ident = el.get("id")
        if ident is None or ident in seen:
            el.set("id", f"{_AUTO_ID}{k}")
            el.set("data-stackcad-id", ident or "")
        seen.add(el.get("id"))
        own[el.get("id")] = {
            "tag": el.tag.rsplit("}", 1)[-1],
            "id": ident,
            "layer": el.get(f"{{{INKSCAPE_NS}}}groupmode") == "layer",
            "label": el.get(f"{{{INKSCAPE_NS}}}label") or ident,
            "sheets": el.get("data-sheets"),
        }
    return ET.tostring(root), own, sizes


def _expanded(root, file: str, limits: Limits) -> None:
    """DrawingError if the drawing, with every ``<use>`` expanded as svgelements will expand
    it, is nested deeper than ``depth``, holds more elements than ``svg_elements`` or more
    listed points than ``vertices``, or has a ``<use>`` that copies an element around itself.
    Counted per element once (a "use bomb" of ten uses of ten uses... is counted, not built)."""
    deepest = limits["depth"]
    walk, worst = [(root, 1)], (0, root)
    while walk:  # the tree's own depth first, without recursion (a tree thousands deep)
        el, d = walk.pop()
        worst = max(worst, (d, el), key=lambda w: w[0])
        walk.extend((c, d + 1) for c in el)
    if worst[0] > deepest:
        raise DrawingError(_too_deep(file, worst[1], worst[0], deepest))
    ids: dict[str, object] = {}
    for el in root.iter():
        ids.setdefault(el.get("id"), el)
    memo: dict[int, tuple[int, int, int]] = {}
    inside: set[int] = set()

    def count(el, depth: int) -> tuple[int, int, int]:
        """(elements, points, levels) of ``el`` expanded; ``depth`` levels lie above it."""
        key = id(el)
        if key in inside:
            raise DrawingError(
                f"{file}: <use> refers to element {_name(el)}, which holds that <use> itself: an endless copy; "
                f"point the <use> at another element"
            )
        if key not in memo:
            if depth > deepest:
                raise DrawingError(_too_deep(file, el, depth, deepest))
            inside.add(key)
            tag = el.tag.rsplit("}", 1)[-1] if isinstance(el.tag, str) else ""
            n, pts, levels = 1, len(_NUMBER.findall(el.get(DRAWN[tag], ""))) // 2 if tag in DRAWN else 4, 0
            kids = list(el)
            if tag == "use":
                target = ids.get((el.get("href") or el.get(XLINK_HREF) or "").lstrip("#"))
                kids += [target] if target is not None else []
            for kid in kids:
                kn, kp, kl = count(kid, depth + 1)
                n, pts, levels = n + kn, pts + kp, max(levels, kl)
            inside.discard(key)
            memo[key] = (n, pts, levels + 1)
        n, pts, levels = memo[key]
        if depth + levels - 1 > deepest:
            raise DrawingError(_too_deep(file, el, depth + levels - 1, deepest))
        return memo[key]

    n, pts, _ = count(root, 1)
    limits.check("svg_elements", n, file, DrawingError, f"{fmt_count(n)} SVG elements (each <use> counted as what it copies)")
    limits.check("vertices", pts, file, DrawingError, f"{fmt_count(pts)} points of outlines")


def _name(el) -> str:
    tag = el.tag.rsplit("}", 1)[-1] if isinstance(el.tag, str) else "?"
    return f"<{tag} id='{el.get('id')}'>" if el.get("id") else f"<{tag}>"


def _too_deep(file: str, el, depth: int, limit: float) -> str:
    return (
        f"{file}: {_name(el)} lies {depth} levels deep (groups, layers and <use> copies), over the input limit "
        f"depth = {fmt_count(limit)}: ungroup the drawing (Inkscape: Object > Ungroup), or {how('depth', depth)}"
    )


def _walk(svg, own: dict, file: str, se) -> list[dict]:
    """The drawing's shapes in painting order, each with its layers and data-sheets."""
    found: list[dict] = []
    top_layers: list[str] = []
    counts: dict[str, int] = {}

    def visit(node, layers: tuple, sheets_attr):
        for e in node:
            info = own.get(getattr(e, "id", None), {})
            here_layers = layers + (info["label"],) if info.get("layer") else layers
            if info.get("layer") and not layers:
                top_layers.append(info["label"])
            here_sheets = info.get("sheets") if info.get("sheets") is not None else sheets_attr
            if isinstance(e, (se.Group, se.Use)):
                visit(e, here_layers, here_sheets)
            elif isinstance(e, se.Shape):
                tag = info.get("tag") or type(e).__name__.lower()
                counts[tag] = counts.get(tag, 0) + 1
                ident = info.get("id") or f"{tag}{counts[tag]}"
                where = f"{file}: " + (f"layer '{here_layers[-1]}', " if here_layers else "") + f"element '{ident}'"
                found.append(
                    {"element": e, "id": ident, "layers": here_layers, "sheets": here_sheets, "where": where,
                     "top_index": len(top_layers) - 1}
                )
            elif isinstance(e, (se.Text, se.Image)):
                what = "text" if isinstance(e, se.Text) else "image"
                ident = info.get("id") or what
                warnings.warn(
                    f"{file}: {what} '{ident}' is not imported: "
                    + ("turn it into a path (Inkscape: Path > Object to Path)" if what == "text" else "trace it into paths"),
                    StackWarning,
                    stacklevel=4,
                )

    visit(svg, (), None)
    for f in found:
        f["layer_count"] = len(top_layers)
    return found


def _sheets(found: list[dict], file: str, sheets_by: str) -> tuple[list[tuple[int, int]], int]:
    """The span of every shape, and the number of sheets the drawing asks for."""
    spans = []
    if sheets_by == "attribute":
        for f in found:
            s = parse_sheets(f["sheets"], bare=True)
            if s is None:
                has = f"has data-sheets='{f['sheets']}', which names no sheet" if f["sheets"] is not None else (
                    "has no data-sheets attribute (on it or on a group around it)"
                )
                raise DrawingError(f"{f['where']} {has}: give it data-sheets=\"0\" or a range such as \"0-2\"")
            spans.append(s)
        return spans, max((s[1] for s in spans), default=0) + 1
    labelled = any(parse_sheets(label) for f in found for label in f["layers"])
    count = max((f["layer_count"] for f in found), default=0)
    for f in found:
        if not f["layers"]:
            if count:
                raise DrawingError(
                    f"{f['where']} lies outside every layer: move it into a layer "
                    f"(Inkscape: Layer > Move Selection to Layer...)"
                )
            spans.append((0, 0))
            continue
        if labelled:
            s = next((parse_sheets(label) for label in reversed(f["layers"]) if parse_sheets(label)), None)
            if s is None:
                raise DrawingError(
                    f"{f['where']}: the layer '{f['layers'][-1]}' names no sheet, while other layers do: rename "
                    f"it 'sheet N' or 'sheets N-M' (Inkscape: Layer > Rename Layer), or name no layer after sheets "
                    f"to take them bottom first"
                )
            spans.append(s)
        else:
            spans.append((f["top_index"], f["top_index"]))
    sheets = max((s[1] for s in spans), default=0) + 1
    return spans, max(sheets, 1 if labelled else count or 1)


def _xml_cause(path: Path, position: tuple[int, int]) -> str:
    """The hand-edited mistake at the parser's ``(line, column)``, said with its fix, if it
    is a common one: ``--`` inside a comment, a bare ``&``."""
    row, col = position
    lines = path.read_text(encoding="utf-8", errors="replace").splitlines()
    if not 0 < row <= len(lines):
        return ""
    line = lines[row - 1]
    before = "\n".join(lines[: row - 1] + [line[:col]])
    if before.rfind("<!--") > before.rfind("-->") and "--" in line[max(col - 2, 0) : col + 2]:
        return f"a comment holds '--' at line {row} (XML allows no '--' inside <!-- -->): remove or space the dashes, or "
    amp = line.rfind("&", 0, col + 1)  # the parser stops at the '&', or after the name that follows it
    if amp >= 0 and (amp == col or line[amp + 1 : col].replace("#", "").isalnum()):
        return f"a bare '&' at line {row}, column {amp} (write &amp;), or "
    return ""


def _plain_fill(e, where: str, colour: str) -> None:
    """Warn when the fill is a gradient or a pattern (``url(#...)``): it is imported as one
    colour, which decides the body; say which."""
    fill = str(e.values.get("fill", ""))
    if fill.strip().startswith("url("):
        warnings.warn(
            f"{where} is filled with a gradient or pattern ({fill.strip()}): imported as colour {colour}, "
            f"which decides its body; give it a plain fill to choose", StackWarning, stacklevel=5,
        )


# -- shapes ------------------------------------------------------------------------------


def _item(f: dict, span, order: int, page_height: float, scale, tolerance: float, se, outlines: dict,
          budget: Budget) -> list[Item]:
    """A filled shape's Item; an unfilled one's rings go to ``outlines`` by (span, colour)."""
    e, where = f["element"], f["where"]
    fill = getattr(e, "fill", None)
    stroke = getattr(e, "stroke", None)
    filled = fill is not None and fill.value is not None and not isinstance(e, se.SimpleLine)
    colour = fill.hex if filled else (stroke.hex if stroke is not None and stroke.value is not None else None)
    if colour is None:
        warnings.warn(f"{where} has neither fill nor stroke (it is invisible): not imported", StackWarning, stacklevel=4)
        return []
    if filled:
        _plain_fill(e, where, colour)
    rings = []
    for points, closed in _subpaths(e, page_height, scale, tolerance, se, budget, where):
        budget.take(points, where)
        if not closed and not filled:
            a, b = points[0], points[-1]
            raise DrawingError(
                f"{where} is an open path from {fmt_point(*a)} to {fmt_point(*b)}: close it "
                f"(Inkscape: select both end nodes and Path > Join, or end the path with 'z') or delete it"
            )
        ring = check_ring(points, where, "split it where it crosses (Path > Break Apart) or remove the loop")
        if ring is not None:
            rings.append(ring)
    if not rings:
        return []
    if filled:
        rule = str(e.values.get("fill-rule", "nonzero")).strip().lower()
        region = fill_region(rings, "evenodd" if rule == "evenodd" else "nonzero")
        return [Item(f["id"], span, colour, region, where, order)] if not region.is_empty else []
    outlines.setdefault((span, colour), []).extend((r, f["id"], where, order) for r in rings)
    return []


def _subpaths(e, page_height: float, scale: tuple[float, float], tolerance: float, se, budget: Budget, where: str):
    """(points in mm with y up, closed) for each subpath of a shape, curves within ``tolerance``;
    the shape's box checked against the coordinate limit first, and the points counted as
    the curves are flattened (so neither a far point nor a fine curve runs on)."""
    sx, sy = scale
    tol = tolerance / max(sx, sy)
    path = se.Path(e)
    box = path.bbox(transformed=True)
    if box is not None:
        budget.place([(box[0] * sx, page_height - box[3] * sy), (box[2] * sx, page_height - box[1] * sy)], where)
    cap = budget.limits["vertices"] - budget.used
    for sub in path.as_subpaths():
        pts, closed = [], False
        for seg in se.Path(sub).segments():
            if isinstance(seg, se.Move):
                pts = [seg.end]
            elif isinstance(seg, se.Close):
                closed = True
                if seg.end is not None:
                    pts.append(seg.end)
            elif isinstance(seg, se.Line):
                pts.append(seg.end)
            elif seg.end is not None:
                pts.extend(_flatten(seg, tol))
            if len(pts) > cap:
                budget.take(pts, where)
        if len(pts) < 2:
            continue
        mm = [(p.x * sx, page_height - p.y * sy) for p in pts]
        if not closed and math.hypot(mm[0][0] - mm[-1][0], mm[0][1] - mm[-1][1]) <= tolerance:
            closed = True
        yield mm, closed


def _flatten(seg, tol: float) -> list:
    """Points after the start of a curved segment, each chord within ``tol`` of the curve."""
    out: list = []
    n = 4
    ts = [i / n for i in range(n + 1)]
    ps = [seg.point(t) for t in ts]
    for k in range(n):
        _split(seg, ts[k], ts[k + 1], ps[k], ps[k + 1], tol, 0, out)
    return out


def _split(seg, a, b, pa, pb, tol, depth, out) -> None:
    m = (a + b) / 2
    pm = seg.point(m)
    err = max(_off(seg.point(a + (b - a) * q), pa, pb) for q in (0.25, 0.75))
    err = max(err, _off(pm, pa, pb))
    if err > tol and depth < 18:
        _split(seg, a, m, pa, pm, tol, depth + 1, out)
        _split(seg, m, b, pm, pb, tol, depth + 1, out)
    else:
        out.append(pb)


def _off(p, a, b) -> float:
    """Distance of point ``p`` from the chord a-b."""
    dx, dy = b.x - a.x, b.y - a.y
    length2 = dx * dx + dy * dy
    t = 0.0 if length2 == 0 else max(0.0, min(1.0, ((p.x - a.x) * dx + (p.y - a.y) * dy) / length2))
    return math.hypot(p.x - a.x - t * dx, p.y - a.y - t * dy)
