"""Stair-stepping: a triangle mesh cut at heights into shapely footprints, one per sheet.

A solid that is not a prism on the sheets (a fillet, a sphere, a mesh from a model
library) becomes a stair of prisms: each sheet gets one footprint from the solid's sections
inside that sheet, chosen by ``fit``:

- ``"mid"``: the section at the sheet's mid-height;
- ``"inside"``: the common part of the sections over the sheet's height (never material
  the solid lacks: a cavity or bore stays at least as large);
- ``"outside"``: their union (never lacks material the solid has: a pin stays whole).

``inside`` and ``outside`` take :data:`SAMPLES` sections per sheet, evenly from just above
its bottom to just below its top, the mid-height one among them, so
inside <= mid <= outside holds exactly; between two samples the surface can stray by its
slope times the sample spacing.

Sections come straight from the triangles (numpy, all heights at once): each triangle
that crosses a height gives a segment between two crossing edges, segments chain into
rings through the edges they share, and rings nest into polygons by even-odd depth. No
OCCT shape is made per triangle or per section.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import shapely
from shapely.geometry import MultiPolygon, Polygon
from shapely.ops import unary_union

from ..errors import PartError
from ..process.progress import advance, step
from .geometry import GRID, TOUCH, clean

FITS = ("mid", "inside", "outside")
"""The ways a sheet's footprint is taken from the sections inside it."""
SAMPLES = 9
"""Sections per sheet for ``inside``/``outside`` and for measuring the deviation (odd: one
at mid-height)."""
EDGE = 1e-4
"""mm: the end samples sit this far inside the sheet, so a flat face on a boundary counts
for the sheet it bounds, not for both."""
SAME = 0.05
"""mm: a sheet's footprint that strays no further than this from the one below takes that
one's outline, so the planner cuts both in one pass as it does a prism's (a mesh's mirrored
sections, e.g. a torus's above and below its middle, differ by their facets)."""
MERGE = 1e-6
"""mm: vertices closer than this are one (OCCT tessellates each face with its own copy of
the shared edges' points)."""


@dataclass
class TriMesh:
    """A closed triangle mesh: vertices (n, 3) mm, faces (m, 3) vertex indices, and each
    face's label (the body, or the solid, it belongs to)."""

    vertices: np.ndarray
    faces: np.ndarray
    labels: np.ndarray
    _edges: tuple | None = field(default=None, repr=False)

    @classmethod
    def of(cls, vertices, faces, labels=None) -> "TriMesh":
        """A mesh with coincident vertices merged and degenerate faces dropped."""
        v = np.asarray(vertices, dtype=float).reshape(-1, 3)
        f = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
        lab = np.zeros(len(f), dtype=np.int64) if labels is None else np.asarray(labels, dtype=np.int64)
        first, inverse = _unique_rows(np.round(v / MERGE).astype(np.int64))
        f = inverse[f]
        keep = (f[:, 0] != f[:, 1]) & (f[:, 1] != f[:, 2]) & (f[:, 2] != f[:, 0])
        return cls(v[first], f[keep], lab[keep])

    @property
    def edges(self) -> tuple[np.ndarray, np.ndarray]:
        """The unique edges (e, 2), and each face's three edge ids (m, 3): edge k joins
        corners k and k + 1."""
        if self._edges is None:
            pairs = np.sort(self.faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1)
            keys, inverse = np.unique(pairs[:, 0] * len(self.vertices) + pairs[:, 1], return_inverse=True)
            unique = np.stack([keys // len(self.vertices), keys % len(self.vertices)], axis=1)
            self._edges = (unique, inverse.reshape(-1, 3))
        return self._edges

    def volumes(self) -> dict[int, float]:
        """Enclosed volume per label, mm^3 (signed tetrahedra from the origin)."""
        t = self.vertices[self.faces]
        vol = np.einsum("ij,ij->i", t[:, 0], np.cross(t[:, 1], t[:, 2])) / 6.0
        out = np.bincount(self.labels, weights=vol)
        return {int(k): abs(float(out[k])) for k in np.unique(self.labels)}


def is_mesh(shape) -> bool:
    """A triangle mesh (``vertices`` and ``faces`` arrays), not a B-rep (whose are methods)."""
    return hasattr(shape, "vertices") and hasattr(shape, "faces") and not callable(shape.faces)


CHUNK = 2_000_000
"""(face, height) crossings sectioned together: the arrays stay bounded, and progress moves."""


def _unique_rows(rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(index of each distinct row's first copy, each row's distinct-row number), rows
    ordered lexicographically (``np.unique(axis=0)``, without its slow structured view)."""
    if len(rows) == 0:
        return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
    order = np.lexsort(rows.T[::-1])
    s = rows[order]
    new = np.concatenate([[True], (s[1:] != s[:-1]).any(axis=1)])
    group = np.cumsum(new) - 1
    inverse = np.empty(len(rows), dtype=np.int64)
    inverse[order] = group
    return order[new], inverse


def sections(mesh: TriMesh, heights) -> list[dict[int, object]]:
    """The section at each height: {label: shapely (Multi)Polygon}, labels with no area left
    out. Long work goes in chunks of about :data:`CHUNK` crossings, each a step of progress."""
    heights = np.asarray(heights, dtype=float)
    order = np.argsort(heights, kind="stable")
    h = heights[order]
    out: list[dict[int, object]] = [{} for _ in heights]
    if len(mesh.faces) == 0 or len(h) == 0:
        return out
    fz = mesh.vertices[:, 2][mesh.faces]
    # a face crosses h when its lowest corner is below and its highest at or above
    lo = np.searchsorted(h, fz.min(axis=1), side="right")
    hi = np.searchsorted(h, fz.max(axis=1), side="right")
    per = np.bincount(lo, minlength=len(h) + 1)[: len(h)] - np.bincount(hi, minlength=len(h) + 1)[: len(h)]
    load = np.cumsum(np.cumsum(per))  # crossings up to each height
    cuts = [0]
    while cuts[-1] < len(h):
        done = load[cuts[-1] - 1] if cuts[-1] else 0
        cuts.append(max(cuts[-1] + 1, int(np.searchsorted(load, done + CHUNK, side="right"))))
        cuts[-1] = min(cuts[-1], len(h))
    chunks = list(zip(cuts, cuts[1:]))
    with step(f"sectioning {len(mesh.faces):,} triangles at {len(h)} heights", total=len(h)) if len(chunks) > 1 or len(h) > 40 else _quiet():
        for k0, k1 in chunks:
            for k, geoms in _sections(mesh, fz, h, np.maximum(lo, k0), np.minimum(hi, k1)).items():
                out[order[k]] = geoms
            advance(k1 - k0)
    return out


class _quiet:
    def __enter__(self):
        return None

    def __exit__(self, *exc):
        return False


def _sections(mesh: TriMesh, fz, h, lo, hi) -> dict[int, dict[int, object]]:
    """{height index: {label: geometry}} for the faces' crossings of heights lo..hi-1."""
    edges, face_edges = mesh.edges
    face, hidx = _ranges(lo, hi)
    if len(face) == 0:
        return {}
    below = fz[face] < h[hidx, None]  # (crossings, 3): corner below the plane
    after = np.roll(below, -1, axis=1)  # edge k joins corners k and k + 1
    enter = np.argmax(below & ~after, axis=1)  # the edge the winding crosses upwards
    leave = np.argmax(~below & after, axis=1)
    n_h = len(h)
    ea = face_edges[face, enter] * n_h + hidx
    eb = face_edges[face, leave] * n_h + hidx
    nodes, inv = np.unique(np.concatenate([ea, eb]), return_inverse=True)
    a, b = inv[: len(face)], inv[len(face) :]
    e, hn = nodes // n_h, nodes % n_h
    p, q = mesh.vertices[edges[e, 0]], mesh.vertices[edges[e, 1]]
    t = ((h[hn] - p[:, 2]) / (q[:, 2] - p[:, 2]))[:, None]
    xy = np.round((p[:, :2] + t * (q[:, :2] - p[:, :2])) / GRID) * GRID
    node_label = np.empty(len(nodes), dtype=np.int64)
    node_label[a] = mesh.labels[face]
    node_label[b] = mesh.labels[face]
    by: dict[tuple[int, int], list] = {}
    for ring in _rings(a, b, len(nodes)):
        if len(ring) >= 3:
            first = ring[0]
            by.setdefault((int(hn[first]), int(node_label[first])), []).append(xy[ring])
    out: dict[int, dict[int, object]] = {}
    for (k, label), rs in sorted(by.items()):
        geom = _even_odd(rs)
        if not geom.is_empty and geom.area > TOUCH:
            out.setdefault(k, {})[label] = geom
    return out


def _ranges(lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(row, j) for every j in lo[row]..hi[row]-1, vectorised."""
    counts = np.maximum(hi - lo, 0)
    rows = np.repeat(np.arange(len(lo)), counts)
    starts = np.repeat(lo - np.cumsum(counts) + counts, counts)
    return rows, starts + np.arange(len(rows))


def _rings(a: np.ndarray, b: np.ndarray, n: int) -> list[np.ndarray]:
    """Closed chains of nodes from segments a[i] -> b[i]. In a closed, consistently wound
    mesh every node starts one segment and ends one, so ``next`` is a permutation and its
    cycles are found by pointer doubling; otherwise chains are walked one node at a time."""
    nxt = np.full(n, -1, dtype=np.int64)
    nxt[a] = b
    if len(a) != n or (nxt < 0).any() or np.bincount(b, minlength=n).max() != 1:
        return _walk(a, b, n)
    label = np.arange(n)
    jump = nxt.copy()
    for _ in range(max(1, int(np.ceil(np.log2(n))) + 1)):
        label = np.minimum(label, label[jump])
        jump = jump[jump]
    # rank on each cycle: cut it before its smallest node, then count steps to the end
    ends = nxt == label
    dist = np.where(ends, 0, 1)
    jump = np.where(ends, np.arange(n), nxt)
    for _ in range(max(1, int(np.ceil(np.log2(n))) + 1)):
        dist = dist + np.where(jump == np.arange(n), 0, dist[jump])
        jump = jump[jump]
    order = np.lexsort((-dist, label))
    split = np.flatnonzero(np.diff(label[order])) + 1
    return np.split(order, split)


def _walk(a: np.ndarray, b: np.ndarray, n: int) -> list[np.ndarray]:
    """Chains of nodes from undirected segments; a node on more or fewer than two (an open
    or non-manifold mesh) ends its chain."""
    deg = np.bincount(np.concatenate([a, b]), minlength=n)
    ends = np.concatenate([a, b])
    other = np.concatenate([b, a])
    nb = other[np.argsort(ends, kind="stable")]
    start = np.concatenate([[0], np.cumsum(deg)[:-1]])
    first = nb[start].tolist()
    second = np.where(deg >= 2, nb[np.minimum(start + 1, len(nb) - 1)], -1).tolist()
    seen = bytearray(n)
    rings = []
    for s in range(n):
        if seen[s]:
            continue
        ring = [s]
        seen[s] = 1
        prev, cur = -1, s
        while True:
            f, g = first[cur], second[cur]
            nxt = f if f != prev else g
            if nxt < 0 or seen[nxt]:
                break
            seen[nxt] = 1
            ring.append(nxt)
            prev, cur = cur, nxt
        rings.append(np.asarray(ring))
    return rings


def _even_odd(rings: list[np.ndarray]):
    """Polygons from closed rings (on the grid) by nesting depth: even depth an outline,
    odd a hole. A valid result is kept as it is; only an invalid one is repaired."""
    if len(rings) == 1:
        return _valid(Polygon(rings[0]))
    polys = shapely.polygons([shapely.linearrings(r) for r in rings])
    pts = shapely.points([r[0] for r in rings])
    tree = shapely.STRtree(polys)
    inner, outer = tree.query(pts, predicate="within")
    keep = inner != outer
    inner, outer = inner[keep], outer[keep]
    depth = np.bincount(inner, minlength=len(rings))
    parts = []
    for i in np.flatnonzero(depth % 2 == 0):
        holes = inner[(outer == i) & (depth[inner] == depth[i] + 1)]
        parts.append(Polygon(rings[i], [rings[j] for j in holes]))
    return _valid(MultiPolygon(parts) if len(parts) > 1 else parts[0])


def _valid(geom):
    return geom if geom.is_valid else clean(geom)


def sample_heights(z0: float, z1: float, fit: str) -> np.ndarray:
    """The heights a sheet from z0 to z1 is sectioned at for ``fit``."""
    if fit == "mid":
        return np.array([(z0 + z1) / 2])
    edge = min(EDGE, (z1 - z0) / 4)
    return np.linspace(z0 + edge, z1 - edge, SAMPLES)


def footprints(mesh: TriMesh, boundaries: list[float], fit: str, tolerance: float) -> dict[int, dict[int, object]]:
    """{label: {sheet: footprint}} of a mesh on sheets with these boundaries, by ``fit``."""
    if fit not in FITS:
        raise PartError(f"fit must be one of {', '.join(map(repr, FITS))}, got {fit!r}")
    z = mesh.vertices[:, 2]
    zmin, zmax = float(z.min()), float(z.max())
    sheets = [k for k in range(len(boundaries) - 1) if boundaries[k + 1] > zmin and boundaries[k] < zmax]
    per = [sample_heights(boundaries[k], boundaries[k + 1], fit) for k in sheets]
    if not per:
        return {}
    cut = sections(mesh, np.concatenate(per))
    out: dict[int, dict[int, object]] = {}
    at = 0
    for k, hs in zip(sheets, per):
        got = cut[at : at + len(hs)]
        at += len(hs)
        for label in {lab for s in got for lab in s}:
            fp = _combine([s.get(label) for s in got], fit)
            if fp is None or fp.is_empty:
                continue
            fp = clean(shapely.simplify(fp, tolerance / 2, preserve_topology=True))
            if fp.area > TOUCH:
                below = out.get(label, {}).get(k - 1)
                out.setdefault(label, {})[k] = below if below is not None and _same(fp, below, fit) else fp
    return out


def _same(fp, below, fit: str) -> bool:
    """Whether ``below`` may stand for ``fp``: within :data:`SAME` of it everywhere, and for
    ``inside`` (``outside``) no larger (smaller), so the fit's promise holds."""
    if abs(fp.area - below.area) > SAME * max(fp.length, below.length):
        return False
    if shapely.hausdorff_distance(fp.boundary, below.boundary) > SAME:
        return False
    if fit == "inside":
        return below.difference(fp).area <= 1e-6
    if fit == "outside":
        return fp.difference(below).area <= 1e-6
    return True


def _combine(geoms: list, fit: str):
    if fit == "mid":
        return geoms[0]
    if fit == "outside":
        return clean(unary_union([g for g in geoms if g is not None]))
    if any(g is None for g in geoms):
        return None
    acc = geoms[0]
    for g in geoms[1:]:
        acc = acc.intersection(g)
    return clean(acc)


@dataclass(frozen=True)
class Loss:
    """What stair-stepping lost of one body: volumes (mm^3) and the largest horizontal
    distance (mm) between the stair's sides and the solid's surface."""

    volume: float
    original: float
    deviation: float

    @property
    def change(self) -> float:
        """Volume change, per cent of the original."""
        return 100.0 * (self.volume - self.original) / self.original if self.original else 0.0

    def describe(self, name: str) -> str:
        return (
            f"{name}: {self.volume:,.0f} of {self.original:,.0f} mm³ ({self.change:+.1f} %), "
            f"sides within {self.deviation:.2f} mm of the surface"
        )

    def to_dict(self) -> dict:
        return {
            "volume_mm3": round(float(self.volume), 3),
            "original_mm3": round(float(self.original), 3),
            "change_percent": round(float(self.change), 3),
            "deviation_mm": round(float(self.deviation), 4),
        }


def loss(mesh: TriMesh, label: int | None, fps: dict[int, object], boundaries: list[float]) -> Loss:
    """How far a label's stair (``fps``: sheet -> footprint) is from the mesh's solid
    (``label`` None: all the mesh's solids, united)."""
    vols = mesh.volumes()
    original = sum(vols.values()) if label is None else vols.get(label, 0.0)
    volume = sum(fp.area * (boundaries[k + 1] - boundaries[k]) for k, fp in fps.items())
    worst = 0.0
    sheets = sorted(fps)
    per = [sample_heights(boundaries[k], boundaries[k + 1], "inside") for k in sheets]
    cut = sections(mesh, np.concatenate(per)) if per else []
    at = 0
    for k, hs in zip(sheets, per):
        edge = fps[k].boundary
        for s in cut[at : at + len(hs)]:
            g = s.get(label) if label is not None else (clean(unary_union(list(s.values()))) if s else None)
            if g is not None and not g.is_empty:
                worst = max(worst, shapely.hausdorff_distance(edge, g.boundary))
        at += len(hs)
    return Loss(volume, original, worst)


def losses(bodies, parts: dict, boundaries: list[float]) -> list[dict]:
    """``extras["fit"]``: per body with stair-stepped parts, what they lost together."""
    out = []
    for body in bodies:
        stepped = [parts[n] for n in body.parts if parts[n].stairs is not None]
        if not stepped:
            continue
        got = [loss(p.stairs[0], p.stairs[1], p.footprints, boundaries) for p in stepped]
        total = Loss(sum(g.volume for g in got), sum(g.original for g in got), max(g.deviation for g in got))
        fits = sorted({p.stairs[2] for p in stepped})
        out.append({"body": body.name, "parts": [p.name for p in stepped], "fit": "/".join(fits),
                    **total.to_dict(), "text": total.describe(body.name)})
    return out


GRID_STEP = 0.25
"""mm: the heights adaptive sheets are planned on (sections every quarter millimetre)."""


def adaptive_sheets(mesh: TriMesh, stock, most: int) -> list[float]:
    """Thicknesses, bottom up, from ``stock``, for at most ``most`` sheets over the mesh's
    height: the plan whose worst sheet strays least from the mesh, found by bisecting that
    bound. For each bound, sheets are laid bottom up, each the thickest of ``stock`` whose
    mid-height section stays within the bound of every section inside it, else the thinnest.
    """
    stock = sorted({float(t) for t in stock}, reverse=True)
    z = mesh.vertices[:, 2]
    z0, height = float(z.min()), float(z.max() - z.min())
    grid = z0 + (np.arange(int(np.ceil(height / GRID_STEP))) + 0.5) * GRID_STEP
    cut = sections(mesh, grid)
    shapes = [clean(unary_union(list(s.values()))) if s else None for s in cut]
    near: dict[tuple[int, int], float] = {}

    def apart(i: int, j: int) -> float:
        """Horizontal distance between the sections at grid heights i and j."""
        key = (min(i, j), max(i, j))
        if key not in near:
            a, b = shapes[key[0]], shapes[key[1]]
            if a is None or b is None:
                other = a if b is None else b
                near[key] = 0.0 if other is None else math.sqrt(other.area / math.pi)
            else:
                near[key] = shapely.hausdorff_distance(a.boundary, b.boundary)
        return near[key]

    def stray(bottom: float, t: float) -> float:
        lo = int(np.clip(round((bottom - z0) / GRID_STEP), 0, len(grid)))
        hi = int(np.clip(round((bottom + t - z0) / GRID_STEP), lo + 1, len(grid)))
        mid = int(np.clip((lo + hi) // 2, 0, len(grid) - 1))
        return max((apart(mid, k) for k in range(lo, min(hi, len(grid)))), default=0.0)

    def lay(bound: float) -> list[float]:
        out, at = [], z0
        while at < z0 + height - 1e-6 and len(out) <= most:
            t = next((t for t in stock if stray(at, t) <= bound), stock[-1])
            out.append(t)
            at += t
        return out

    low, high = 0.0, float(np.linalg.norm(np.ptp(mesh.vertices, axis=0)))  # no section strays further
    best = lay(high)  # the thickest stock throughout: the fewest sheets there can be
    for _ in range(30):
        bound = (low + high) / 2
        plan = lay(bound)
        if len(plan) <= most:
            best, high = plan, bound
        else:
            low = bound
    return best
