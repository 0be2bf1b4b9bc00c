"""B-rep faces -> per-sheet footprints of one part.

A part is a prism stack: its horizontal faces lie on sheet boundaries and its side faces
are vertical. Walking the horizontal faces bottom-up gives the cross-section in every
sheet (a downward-facing face starts material, an upward-facing one ends it), without
meshing and without boolean sections; the vertical faces' bottom edges give the exact
outline edges (lines, arcs, splines) kept for output.
"""

from __future__ import annotations

import bisect
from dataclasses import dataclass, field

from shapely.geometry import Polygon, box
from shapely.ops import unary_union

from ..errors import PartError, fmt_point
from .geometry import TOUCH, clean, edge_points, face_polygon, polygons
from .sheetmap import ExactEdge, Region, SheetMap

FIT_HINT = "or stair-step it with fit='mid' ('inside', 'outside'): stack.add(..., fit=), import_step(..., fit=), build --fit"


def not_prism(message: str) -> PartError:
    """The PartError for a solid that is not a prism on the sheets (a side face that is not
    vertical, a flat face inside a sheet), marked so ``stack.add(..., fit=)`` stair-steps it
    instead; its type stays PartError, as every refusal of a part's shape is."""
    error = PartError(message)
    error.not_prism = True
    return error

NORMAL_TOL = 1e-6
"""|n_z| below this is vertical, above 1 - this is horizontal."""


@dataclass
class PartSlices:
    """Where a part lies in the stack."""

    lo: int
    hi: int
    footprints: dict[int, object]  # sheet -> shapely (Multi)Polygon
    edges: dict[int, list[ExactEdge]] = field(default_factory=dict)
    stairs: tuple | None = None  # stair-stepped: (TriMesh, label, fit), for what it lost


def slice_part(name: str, shape, boundaries: list[float], tolerance: float, snap: float) -> PartSlices:
    """Footprints of ``shape`` per sheet; ``boundaries`` are the sheet boundary heights z_0..z_n.

    A compound of several solids is sliced solid by solid and the footprints united, so
    solids that overlap (a compound is not fused) do not cancel each other's faces.
    """
    solids = list(shape.solids()) if hasattr(shape, "solids") else []
    if len(solids) > 1:
        slices = [slice_part(name, solid, boundaries, tolerance, snap) for solid in solids]
        sheets = sorted({k for sl in slices for k in sl.footprints})
        footprints = {k: clean(unary_union([sl.footprints[k] for sl in slices if k in sl.footprints])) for k in sheets}
        edges: dict[int, list[ExactEdge]] = {}
        for sl in slices:
            for k, es in sl.edges.items():
                edges.setdefault(k, []).extend(es)
        return PartSlices(sheets[0], sheets[-1], footprints, edges)
    levels: dict[int, list[tuple[int, object]]] = {}  # boundary index -> [(+1 down / -1 up, polygon)]
    side_faces = []
    faces = list(shape.faces())
    if not faces:
        raise PartError(f"part '{name}' is empty: it has no faces; check the booleans that made it")
    for face in faces:
        kind, nz = _orientation(face)
        if kind == "vertical":  # most faces: their centre (a surface integral) is not needed
            side_faces.append(face)
            continue
        c = face.center()
        if kind == "horizontal":
            b = _boundary_index(c.Z, boundaries, snap)
            if b is None:
                sheet = _sheet_at(c.Z, boundaries)
                raise (not_prism if sheet is not None else PartError)(
                    f"part '{name}' has a horizontal face at z = {c.Z:.3f} mm inside sheet {sheet} "
                    f"(sheet boundaries {boundaries[sheet]:.3f} and {boundaries[sheet + 1]:.3f}) at "
                    f"{fmt_point(c.X, c.Y)}: snap it to a sheet boundary, e.g. build it with "
                    f"stack.extrude(sketch, sheets=...), {FIT_HINT}"
                    if sheet is not None
                    else f"part '{name}' has a horizontal face at z = {c.Z:.3f} mm at {fmt_point(c.X, c.Y)}, "
                    f"outside the stack (0 .. {boundaries[-1]:.3f} mm): move it into the stack"
                )
            levels.setdefault(b, []).append((1 if nz < 0 else -1, face_polygon(face, tolerance)))
        else:
            sheet = _sheet_at(c.Z, boundaries)
            where = f"sheet {sheet}" if sheet is not None else f"z = {c.Z:.2f} mm"
            raise not_prism(
                f"part '{name}' has a {kind} side face in {where} at {fmt_point(c.X, c.Y)}: "
                f"laser cuts are vertical, so side faces must be vertical (remove the taper, "
                f"chamfer or fillet on edges that are not vertical, {FIT_HINT})"
            )
    if not levels:
        raise PartError(f"part '{name}' has no horizontal faces{_where(shape, boundaries)}: give it a flat "
                        f"top and bottom on sheet boundaries, e.g. build it with stack.extrude(sketch, sheets=...)")

    footprints: dict[int, object] = {}
    current = Polygon()
    order = sorted(levels)
    for b in order:
        ups = unary_union([p for s, p in levels[b] if s < 0])
        downs = unary_union([p for s, p in levels[b] if s > 0])
        current = clean(current.difference(ups).union(downs))
        nxt = order[order.index(b) + 1] if b != order[-1] else b
        for sheet in range(b, nxt):
            if not current.is_empty:
                footprints[sheet] = current
    if not footprints:
        raise PartError(f"part '{name}' is empty{_where(shape, boundaries)}: its faces enclose no material; "
                        f"check the booleans that made it")
    lo, hi = min(footprints), max(footprints)
    return PartSlices(lo, hi, footprints, _side_edges(name, side_faces, boundaries, tolerance, snap))


def slice_fitted(name: str, shape, boundaries: list[float], tolerance: float, snap: float, fit: str | None) -> PartSlices:
    """:func:`slice_part`, and for a solid that is not a prism, with ``fit`` given, its stair
    (``stackcad.model.stairs``): a prism is taken exactly, whatever ``fit`` says."""
    from .stairs import FITS, TriMesh, is_mesh

    if fit is not None and fit not in FITS:
        raise PartError(f"part '{name}': fit must be one of {', '.join(map(repr, FITS))} or None, got {fit!r}")
    if is_mesh(shape):
        if fit is None:
            raise PartError(f"part '{name}' is a triangle mesh: give fit='mid' ('inside', 'outside') to stair-step it")
        return stair_part(name, TriMesh.of(shape.vertices, shape.faces), None, boundaries, tolerance, fit)
    try:
        return slice_part(name, shape, boundaries, tolerance, snap)
    except PartError as e:
        if fit is None or not getattr(e, "not_prism", False):
            raise
    return stair_part(name, tessellated(shape, tolerance), None, boundaries, tolerance, fit)


def stair_part(name: str, mesh, label: int | None, boundaries, tolerance, fit, fps=None) -> PartSlices:
    """A part's slices from a mesh's stair: the faces of ``label`` (None: all, united);
    ``fps`` are its footprints if already taken (``stairs.footprints``)."""
    from .stairs import footprints

    if fps is None:
        got = footprints(mesh, boundaries, fit, tolerance)
        fps = {}
        for per in got.values():
            for k, fp in per.items():
                fps.setdefault(k, []).append(fp)
        fps = {k: clean(unary_union(v)) for k, v in sorted(fps.items())}
    if not fps:
        z = mesh.vertices[:, 2]
        raise PartError(
            f"part '{name}' leaves nothing on the sheets with fit='{fit}' (it spans z = {z.min():.3f} to "
            f"{z.max():.3f} mm, the stack 0 to {boundaries[-1]:.3f} mm): make it at least one sheet thick, "
            f"move it into the stack, or use fit='outside'"
        )
    return PartSlices(min(fps), max(fps), fps, {}, (mesh, label, fit))


def tessellated(shape, tolerance: float):
    """A build123d shape's triangles as a TriMesh, each solid its own label (a compound's
    solids may overlap; each is sectioned on its own and the sections united)."""
    from .stairs import TriMesh

    verts, faces, labels, base = [], [], [], 0
    for i, solid in enumerate(shape.solids() if hasattr(shape, "solids") else [shape]):
        vs, ts = solid.tessellate(tolerance, 0.2)
        verts.extend((v.X, v.Y, v.Z) for v in vs)
        faces.extend((a + base, b + base, c + base) for a, b, c in ts)
        labels.extend([i] * len(ts))
        base += len(vs)
    return TriMesh.of(verts, faces, labels)


def _orientation(face) -> tuple[str, float]:
    """'horizontal', 'vertical', or why not ('tapered', 'chamfered', 'filleted'), and n_z."""
    if face.geom_type.name == "PLANE":
        nz = face.normal_at().Z
        if abs(nz) > 1 - NORMAL_TOL:
            return "horizontal", nz
        if abs(nz) < NORMAL_TOL:
            return "vertical", nz
        return ("chamfered" if abs(nz) > 0.5 else "tapered"), nz
    if face.geom_type.name == "CYLINDER" and abs(_cylinder_axis_z(face)) > 1 - NORMAL_TOL:
        return "vertical", 0.0  # a bore or a round part's side: every normal is level
    samples = [face.normal_at(u, v).Z for u in (0.1, 0.5, 0.9) for v in (0.1, 0.5, 0.9)]
    if all(abs(z) < NORMAL_TOL for z in samples):
        return "vertical", 0.0
    kind = "tapered" if face.geom_type.name == "CONE" else "filleted or curved"
    return kind, max(samples, key=abs)


def _cylinder_axis_z(face) -> float:
    """The z of a cylindrical face's axis direction, read off its surface (nine normals
    sampled through build123d cost a round part's slicing a tenth of its compile)."""
    from OCP.BRepAdaptor import BRepAdaptor_Surface

    return BRepAdaptor_Surface(face.wrapped).Cylinder().Axis().Direction().Z()


def _side_edges(name, faces, boundaries, tolerance, snap) -> dict[int, list[ExactEdge]]:
    """Exact outline edges per sheet: the bottom edge of each vertical face, for each sheet it spans."""
    out: dict[int, list[ExactEdge]] = {}
    for face in faces:
        z0, z1 = _z_range(face)
        lo = _boundary_index(z0, boundaries, snap)
        hi = _boundary_index(z1, boundaries, snap)
        if lo is None or hi is None:
            continue
        bottom = [e for e in face.edges() if abs(_z_range(e)[1] - z0) <= snap]
        for e in bottom:
            exact = _exact_edge(name, e, tolerance)
            for sheet in range(lo, hi):
                out.setdefault(sheet, []).append(exact)
    return out


def _z_range(shape) -> tuple[float, float]:
    """The lowest and highest z of a face or edge: its exact box, as build123d's
    ``bounding_box()`` makes it, without the vectors of a whole BoundBox (a fifth of slicing)."""
    from OCP.Bnd import Bnd_Box
    from OCP.BRepBndLib import BRepBndLib

    box = Bnd_Box()
    BRepBndLib.AddOptimal_s(shape.wrapped, box, False, False)  # no mesh: as bounding_box() clears it
    return box.CornerMin().Z(), box.CornerMax().Z()


def _exact_edge(name: str, edge, tolerance: float) -> ExactEdge:
    kind = edge.geom_type.name.lower()
    pts = tuple(edge_points(edge, tolerance))
    if kind == "circle":
        c = edge.arc_center
        return ExactEdge(name, "arc" if not edge.is_closed else "circle", pts, (c.X, c.Y), edge.radius)
    return ExactEdge(name, kind, pts)


def _where(shape, boundaries: list[float]) -> str:
    """' in sheet N at (x, y)' for a shape's bounding-box centre, or '' for a null shape."""
    try:
        c = shape.bounding_box().center()
    except Exception:  # a null shape has no box
        return ""
    sheet = _sheet_at(c.Z, boundaries)
    return (f" in sheet {sheet}" if sheet is not None else "") + f" at {fmt_point(c.X, c.Y)}"


def _boundary_index(z: float, boundaries: list[float], snap: float) -> int | None:
    i = bisect.bisect_left(boundaries, z - snap)
    if i < len(boundaries) and abs(boundaries[i] - z) <= snap:
        return i
    return None


def _sheet_at(z: float, boundaries: list[float]) -> int | None:
    if z < boundaries[0] or z > boundaries[-1]:
        return None
    return min(bisect.bisect_right(boundaries, z) - 1, len(boundaries) - 2)


def join_footprints(footprints: list, tolerance: float):
    """One body's footprints as one shape, closing cracks thinner than the chordal tolerance.

    Two parts' arcs along a shared seam are discretised on different chords; a plain union
    leaves a crack between them that would read as surplus reaching into the body.
    """
    if len(footprints) == 1:
        return footprints[0]
    grown = unary_union([fp.buffer(tolerance, join_style="mitre") for fp in footprints])
    return clean(grown.buffer(-tolerance, join_style="mitre"))


def sliver_owner(sliver, bodies: dict) -> str | None:
    """The body a sliver of surplus thinner than the chordal tolerance belongs to, if only one touches it."""
    touching = {b for b, geom in bodies.items() if sliver.boundary.intersection(geom).length > 0}
    return touching.pop() if len(touching) == 1 else None


def build_sheet_maps(sheets, parts, bodies, width: float, height: float, tolerance: float) -> list[SheetMap]:
    """Each sheet's regions: every body's footprints joined (seams closed at the chordal
    tolerance), and the rest of the work area as surplus."""
    body_of = {p: b.name for b in bodies for p in b.parts}
    area = box(0, 0, width, height)
    maps = []
    for sheet in sheets:
        by_body: dict[str, list] = {}
        edges = []
        for part in parts:
            fp = part.footprints.get(sheet.index)
            if fp is not None:
                by_body.setdefault(body_of[part.name], []).append(fp)
                edges.extend(part.edges.get(sheet.index, []))
        merged = {body: join_footprints(fps, tolerance).intersection(area) for body, fps in by_body.items()}
        used = unary_union(list(merged.values())) if merged else None
        rest = area.difference(used) if used is not None else area
        surplus = []
        for p in polygons(rest):
            if p.buffer(-tolerance).is_empty:  # a seam where two outlines' chords disagree
                owner = sliver_owner(p, merged)
                if owner is not None:
                    merged[owner] = merged[owner].union(p)
                    continue
            if p.area > TOUCH:
                surplus.append(p)
        regions = [Region(body, p) for body in sorted(merged) for p in polygons(merged[body])]
        regions += [Region(None, p) for p in surplus]
        maps.append(SheetMap(sheet.index, sheet.z, sheet.thickness, width, height, regions, edges))
    return maps
