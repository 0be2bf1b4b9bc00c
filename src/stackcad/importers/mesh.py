"""Meshes in: STL (binary and ASCII), 3MF, OBJ and PLY as a Stack, stair-stepped by ``fit``.

Each object is one body: a 3MF or OBJ object, or each connected piece of an STL or PLY (a
shell inside another, facing inwards, is that one's cavity, not a body of its own). Bodies stay
loose from each other, as different colours do in a drawing, unless ``stack.weld`` joins
them. Without a stack, the sheets are equal sheets of ``thickness`` from the bottom of the
mesh to its top, and the work area is its plan grown by ``margin``. trimesh reads the file;
sections go straight from its triangles to shapely (``stackcad.model.stairs``).

A file is refused, naming the file, the object and the place, when it is empty or not a
mesh, holds NaN or infinite coordinates, more than :data:`MAX_FACES` triangles or more than
:data:`MAX_BYTES` bytes, an object with no volume, or an open object trimesh cannot close
(a closed one is taken with a warning that says it was repaired).
"""

from __future__ import annotations

import math
import warnings
from pathlib import Path

import numpy as np

from ..errors import DrawingError, StackError, fmt_point
from ..model.parts import MAX_SHEETS, MAX_SIZE, StackWarning
from .shapes import MARGIN, part_names, work_area

MESHES = (".stl", ".3mf", ".obj", ".ply")
"""Suffixes read as meshes."""
MAX_FACES = 2_000_000
"""Most triangles a mesh may have. A million take about 0.8 GB at peak to read and section
(benchmarks/bench_mesh.py), so this bounds memory near 1.6 GB; decimate a larger mesh first."""
MAX_BYTES = 400_000_000
"""Largest mesh file read (an ASCII STL of 2 million triangles is about 400 MB)."""
MIN_VOLUME = 1e-3
"""mm^3: an object enclosing less is flat or empty."""


def import_mesh(path, stack=None, *, thickness: float | str = 3.0, fit: str = "mid", scale: float = 1.0,
                name: str | None = None, margin: float = MARGIN, stock=(2.0, 3.0, 5.0), sheets: int | None = None):
    """Read a mesh file into a Stack (made, or ``stack`` added to), and return it.

    Args:
        path: a .stl, .3mf, .obj or .ply file, in mm.
        stack: a Stack to add the bodies to, where the file puts them. Defaults to a new one.
        thickness: for a new Stack, its sheets' thickness, mm, or ``"adaptive"``: a thickness
            from ``stock`` for each sheet, bottom up, thin where the sections change fast and
            thick where they do not (``stackcad.model.stairs.adaptive_sheets``). Defaults to 3.
        fit: how each sheet is taken from the mesh's sections in it: "mid", "inside" or
            "outside" (``Stack.add``). Defaults to "mid".
        scale: multiplies every coordinate (0.1 for a file in cm... 25.4 for inches). Defaults to 1.
        name: the new Stack's name (default: the file's stem); with ``stack``, a prefix for
            the part names.
        margin: mm of sheet round the mesh in a new Stack. Defaults to 5.
        stock: with ``thickness="adaptive"``, the thicknesses one can buy, mm; each needs a
            material profile (a shipped one: 2, 3 and 5 mm acrylic). Defaults to (2, 3, 5).
        sheets: with ``thickness="adaptive"``, the most sheets to use. Defaults to as many as
            uniform sheets of the middle stock thickness take.

    Raises:
        DrawingError: the file cannot be read, or an object in it is bad (see the module);
        StackError subclasses from ``stack.add``, each naming the file.
    """
    from ..model.stack import Stack

    path = Path(path)
    file = path.name
    scale = _positive(scale, "scale", file, "give the factor to mm, e.g. --scale 25.4 for a file in inches")
    objects = read_mesh(path)
    for _, m in objects:
        m.apply_scale(scale)
    lo = np.min([m.bounds[0] for _, m in objects], axis=0)
    hi = np.max([m.bounds[1] for _, m in objects], axis=0)
    if stack is None:
        adaptive = thickness == "adaptive"
        if adaptive:
            stock = _stock(stock, file)
            thickness = sorted(stock)[len(stock) // 2]
        thickness = _positive(thickness, "thickness", file, "give the sheets' thickness in mm, e.g. --thickness 3")
        (dx, dy), size = work_area((lo[0], lo[1], hi[0], hi[1]), margin)
        if max(size) > MAX_SIZE:
            raise DrawingError(f"{file}: the mesh is {size[0]:g} x {size[1]:g} mm with its margin, larger than any "
                               f"laser bed ({MAX_SIZE:g} mm): give --scale (the file may be in µm or 0.001 m)")
        height = hi[2] - lo[2]
        # sheets that get material: a top sheet whose mid-height (mid) or whole height (inside)
        # is above the mesh would stay empty
        per = height / thickness
        n = max(1, math.floor(per + 1e-6) if fit == "inside" else math.floor(per + 0.5) if fit == "mid" else math.ceil(per - 1e-6))
        if n > MAX_SHEETS:
            raise DrawingError(f"{file}: the mesh is {height:g} mm tall, {n} sheets of {thickness:g} mm, more than "
                               f"{MAX_SHEETS}: give thicker sheets or --scale it down")
        for _, m in objects:
            m.apply_translation((dx, dy, -lo[2]))
        layers = [thickness] * n
        if adaptive:
            layers = _adaptive(objects, stock, n if sheets is None else sheets, file)
        stack = Stack(thickness=layers, size=size, name=name or path.stem)
        prefix = ""
    else:
        prefix = f"{name}." if name else ""
    names = part_names([prefix + label for label, _ in objects], {p.name for p in stack.parts}, fallback="body")
    try:
        for (_, m), part in zip(objects, names):
            stack.add(m, name=part, fit=fit)
    except StackError as e:
        raise type(e)(f"{file}: {e}") from e
    if len(names) > 1:
        stack.loosen(*names)
    return stack


def read_mesh(path: Path) -> list[tuple[str, object]]:
    """(name, trimesh.Trimesh) per body of a mesh file, each closed, finite and with volume."""
    import trimesh

    file = path.name
    if not path.is_file():
        raise DrawingError(f"{path}: no such file")
    kind = path.suffix.lower()
    if kind not in MESHES:
        raise DrawingError(f"{file}: not a mesh file ({', '.join(MESHES)})")
    size = path.stat().st_size
    if size == 0:
        raise DrawingError(f"{file}: the file is empty: export the mesh again")
    if size > MAX_BYTES:
        raise DrawingError(f"{file}: {size / 1e6:.0f} MB, more than the {MAX_BYTES / 1e6:.0f} MB read: "
                           f"decimate the mesh to at most {MAX_FACES:,} triangles")
    if kind == ".stl":
        _stl_count(path, size)
    if kind == ".3mf":
        import lxml.etree  # noqa: F401  (trimesh reads 3MF's XML with it: a missing lxml fails here, named)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            extra = {"split_objects": True, "group_material": False} if kind == ".obj" else {}
            scene = trimesh.load_scene(str(path), file_type=kind[1:], process=False, **extra)
    except Exception as e:  # trimesh raises many kinds for a bad file
        raise DrawingError(f"{file}: not readable as {kind[1:].upper()} ({type(e).__name__}: {e}): export it again") from e
    raw = []
    for node in sorted(scene.graph.nodes_geometry):
        transform, geom = scene.graph[node]
        m = scene.geometry.get(geom)
        if isinstance(m, trimesh.Trimesh) and len(m.faces):
            raw.append((str(node), m, transform))
    faces = sum(len(m.faces) for _, m, _ in raw)
    if not raw:
        raise DrawingError(f"{file}: no triangles in the file: export the object as a mesh of triangles")
    if faces > MAX_FACES:
        raise DrawingError(f"{file}: {faces:,} triangles, more than {MAX_FACES:,}: decimate the mesh first")
    out = []
    for node, m, transform in raw:
        pieces = kind in (".stl", ".ply")  # no objects in the format: its connected pieces are the bodies
        node = path.stem if len(raw) == 1 and pieces else node
        v = np.asarray(m.vertices, dtype=float)
        bad = ~np.isfinite(v).all(axis=1)
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise DrawingError(f"{file}: object '{node}' has {int(bad.sum())} vertices that are not finite numbers "
                               f"(the first, vertex {i}, is ({', '.join(f'{c:g}' for c in v[i])})): export it again")
        if not np.allclose(transform, np.eye(4)):
            m.apply_transform(transform)
        m.merge_vertices()  # in place: a second copy of a million faces would double the peak
        m.update_faces(m.nondegenerate_faces())
        with np.errstate(invalid="ignore", divide="ignore"):  # trimesh's centre of mass of a flat mesh
            out += _bodies(m, node, file, pieces)
        m._cache.clear()  # its adjacency and edges: hundreds of MB for a million faces
    del raw, scene
    # only vertices and faces go on: trimesh's caches (adjacency, edges) would stay with each part
    return [(label, trimesh.Trimesh(b.vertices, b.faces, process=False)) for label, b in out]


def _stl_count(path: Path, size: int) -> None:
    """A binary STL's triangle count, from its header, against MAX_FACES before reading."""
    with path.open("rb") as f:
        head = f.read(84)
    if len(head) == 84 and not head[:5].lower() == b"solid":
        n = int.from_bytes(head[80:84], "little")
        if n > MAX_FACES:
            raise DrawingError(f"{path.name}: {n:,} triangles, more than {MAX_FACES:,}: decimate the mesh first")
        if 84 + 50 * n != size:
            raise DrawingError(f"{path.name}: a binary STL of {n:,} triangles should be {84 + 50 * n:,} bytes, "
                               f"it is {size:,}: the file is cut short or not an STL; export it again")


def _bodies(m, name: str, file: str, split: bool) -> list[tuple[str, object]]:
    """An object's bodies: itself, or (an STL) each connected piece, inward shells given to
    the piece around them as cavities; each checked closed and with volume."""
    import trimesh

    if not split or _pieces(m) == 1:
        pieces = [m]
    else:  # repairs are _closed's, and said
        pieces = list(m.split(only_watertight=False, repair=False))
        del m
    for piece in pieces:
        if not piece.is_winding_consistent:
            trimesh.repair.fix_winding(piece)
    outer = [p for p in pieces if p.volume >= 0 or not _inside_any(p, pieces)]
    voids = [p for p in pieces if not any(p is o for o in outer)]
    for p in outer:
        if p.volume < 0:
            p.invert()
    out = []
    for i, p in enumerate(outer):
        mine = [v for v in voids if _host(v, outer) is p]
        body = trimesh.util.concatenate([p, *mine]) if mine else p
        label = name if len(outer) == 1 else f"{name}.{i}"
        out.append((label, _closed(body, label, file)))
    return out


def _pieces(m) -> int:
    """How many pieces a mesh falls into, joined through shared vertices: cheaper than
    trimesh's edge adjacency for a million faces (pieces that touch at a vertex count as one)."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    f = m.faces
    a = np.concatenate([f[:, 0], f[:, 1]])
    b = np.concatenate([f[:, 1], f[:, 2]])
    n = len(m.vertices)
    graph = coo_matrix((np.ones(len(a), dtype=np.int8), (a, b)), shape=(n, n))
    used = np.zeros(n, dtype=bool)
    used[f.ravel()] = True
    count, labels = connected_components(graph, directed=False)
    return len(np.unique(labels[used]))


def _inside_any(p, pieces) -> bool:
    return _host(p, [q for q in pieces if q is not p and q.volume > 0]) is not None


def _host(p, hosts):
    """The smallest of ``hosts`` whose box holds ``p``'s box, if any."""
    lo, hi = p.bounds
    around = [q for q in hosts if q is not p and (q.bounds[0] <= lo).all() and (q.bounds[1] >= hi).all()]
    return min(around, key=lambda q: q.volume, default=None)


def _closed(m, label: str, file: str):
    """``m`` closed (repaired where trimesh can, with a warning), or a DrawingError."""
    import trimesh

    if not m.is_watertight:
        open_edges = _open_edges(m)
        trimesh.repair.fill_holes(m)
        trimesh.repair.fix_winding(m)
        if not m.is_watertight:
            left = _open_edges(m)
            x, y, z = m.vertices[left[0][0]] if len(left) else m.centroid
            raise DrawingError(
                f"{file}: object '{label}' is open and trimesh cannot close it ({len(open_edges)} edges border one "
                f"triangle, one at {fmt_point(x, y)}, z = {z:.2f} mm): close it in the modeller (make it solid, "
                f"or fill its holes) and export it again"
            )
        warnings.warn(f"{file}: object '{label}' was open ({len(open_edges)} edges bordered one triangle): "
                      f"its holes were filled; check its shape in the picture", StackWarning, stacklevel=5)
    if abs(m.volume) < MIN_VOLUME:
        x, y, _ = m.bounds.mean(axis=0)
        raise DrawingError(f"{file}: object '{label}' at {fmt_point(x, y)} encloses no volume "
                           f"({abs(m.volume):.3g} mm³): it is flat or a bare surface; export a solid")
    return m


def _open_edges(m) -> np.ndarray:
    """The edges (vertex pairs) that border only one triangle."""
    import trimesh

    return m.edges_sorted[trimesh.grouping.group_rows(m.edges_sorted, require_count=1)]


def _stock(stock, file: str) -> list[float]:
    """The stock thicknesses, each with a shipped material profile, or a DrawingError naming those without."""
    from ..errors import ProfileError
    from ..machine.profiles import material_for

    try:
        given = sorted({_positive(t, "a stock thickness", file, "give e.g. stock=(2, 3, 5)") for t in stock})
    except TypeError:
        raise DrawingError(f"{file}: stock must be the sheet thicknesses one can buy, mm, e.g. (2, 3, 5)") from None
    missing = []
    for t in given:
        try:
            material_for(t)
        except ProfileError:
            missing.append(f"{t:g} mm")
    if missing or not given:
        raise DrawingError(
            f"{file}: no material profile for stock {', '.join(missing) or '(none given)'}: adaptive sheets need "
            f"one per thickness (shipped: 2, 3 and 5 mm acrylic); leave the thickness out, or add a profile "
            f"(docs/profiles.md)"
        )
    return given


def _adaptive(objects, stock: list[float], most: int, file: str) -> list[float]:
    from ..model.stairs import TriMesh, adaptive_sheets

    v = np.vstack([m.vertices for _, m in objects])
    base = np.cumsum([0] + [len(m.vertices) for _, m in objects[:-1]])
    f = np.vstack([m.faces + b for (_, m), b in zip(objects, base)])
    if not isinstance(most, int) or isinstance(most, bool) or not 1 <= most <= MAX_SHEETS:
        raise DrawingError(f"{file}: sheets must be a whole number from 1 to {MAX_SHEETS}, got {most!r}")
    return adaptive_sheets(TriMesh.of(v, f), stock, most)


def _positive(value, what: str, file: str, fix: str) -> float:
    ok = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value) and value > 0
    if not ok:
        raise DrawingError(f"{file}: {what} must be a finite positive number, got {value!r}: {fix}")
    return float(value)
