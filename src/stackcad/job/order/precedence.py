"""Precedence inside a pen: inner contours run before the contour that encloses them (step 2
of the order package docstring)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Sequence

import numpy as np

if TYPE_CHECKING:
    from ..job import Job


def enclosures(paths: Sequence[tuple[Sequence[Point], bool]]) -> list[tuple[int, int]]:
    """``(inner, outer)`` index pairs of one pen's paths: ``inner`` lies inside a contour that
    ``outer`` is part of, so it runs first (see the module docstring)."""
    from shapely.geometry import LineString

    lines = np.array(
        [LineString(np.asarray(list(p) + ([p[0]] if closed else []), dtype=float)) for p, closed in paths], dtype=object
    )
    if len(lines) < 2:
        return []
    closed = np.array([c for _, c in paths], dtype=bool)
    apart = _apart(lines, closed)
    return apart if apart is not None else _noded(lines)


APART = 1e-3
"""mm: paths at least this far from each other are contours each by itself (``_apart``)."""


def _apart(lines: np.ndarray, closed: np.ndarray) -> list[tuple[int, int]] | None:
    """``enclosures`` where no two paths come within ``APART`` of each other and each is
    simple (a closed one a ring, an open one with its ends apart): every contour is then one
    closed path, and the paths inside its polygon run first. What ``_noded`` finds there,
    without noding the pen; None elsewhere, and where a face might be no larger than ``TOL``
    (a path's polygon less all those inside it is never more than its face)."""
    import shapely

    counts = shapely.get_num_coordinates(lines)
    if (counts[closed] < 4).any() or not shapely.is_simple(lines).all():
        return None
    tree = shapely.STRtree(lines)
    a, b = tree.query(lines, predicate="dwithin", distance=APART)
    if (a != b).any():
        return None
    opened = lines[~closed]
    first, last = (shapely.get_coordinates(shapely.get_point(opened, k)) for k in (0, -1))
    if (np.hypot(*(first - last).T) < APART).any():
        return None
    rings = np.flatnonzero(closed)
    if not len(rings):
        return []
    fills = shapely.polygons(shapely.linearrings(shapely.get_coordinates(lines[rings]), indices=np.repeat(np.arange(len(rings)), counts[rings])))
    outer, inner = tree.query(fills, predicate="covers")
    outer = rings[outer]
    inner, outer = inner[inner != outer], outer[inner != outer]
    area = np.zeros(len(lines))
    area[rings] = shapely.area(fills)
    inside = np.zeros(len(lines))
    np.add.at(inside, outer, area[inner])
    if (area[rings] - inside[rings] <= TOL).any():
        return None
    return sorted(set(zip(inner.tolist(), outer.tolist())))


def _noded(lines: np.ndarray) -> list[tuple[int, int]]:
    """``enclosures`` of any linework: the pen's paths noded and polygonised into faces."""
    import shapely
    from shapely.geometry import Polygon

    faces = [f for f in shapely.get_parts(shapely.polygonize(shapely.get_parts(shapely.union_all(lines)))) if f.area > TOL]
    if not faces:
        return []
    rings = [f.exterior for f in faces] + [h for f in faces for h in f.interiors]
    rings += [g.exterior for g in shapely.get_parts(shapely.union_all(faces))]
    seen, pairs = set(), set()
    tree = shapely.STRtree(lines)
    for ring in rings:
        key = shapely.normalize(Polygon(ring)).wkb
        if key in seen:
            continue
        seen.add(key)
        fill = Polygon(ring)
        near = tree.query(fill, predicate="intersects")
        if len(near) < 2:
            continue
        along = shapely.length(shapely.intersection(lines[near], ring.buffer(TOL))) > 10 * TOL
        inside = shapely.covers(fill.buffer(TOL), lines[near]) & ~along
        pairs.update((int(i), int(o)) for i in near[inside] for o in near[along])
    return sorted(pairs)


def violations(job: "Job", machine=None, material=None) -> list[str]:
    """Where ``job.ops`` breaks docs/process.md's order rules; empty when it keeps them all.

    Checked: every release after its parent; every heal after every cut, weld and release
    of its stage (so after every sever it can close); cuts and welds of a stage deepest
    first; inside each pen, inner contours before the contours enclosing them.
    """
    at = {op.id: n for n, op in enumerate(job.ops)}
    by_id = {op.id: op for op in job.ops}
    top = {s.index: s.top for s in job.stages}
    thickness = {m.index: m.thickness for m in job.sheet_maps}
    out = []
    for op in job.ops:
        if op.kind == "release" and (op.parent not in at or at[op.parent] > at[op.id]):
            out.append(f"release {op.id} runs before its parent {op.parent}")
    for stage in job.stages:
        ops = job.ops_in(stage.index)
        last_heal = max((at[o.id] for o in ops if o.kind != "heal"), default=-1)
        out += [f"heal {o.id} runs before op {job.ops[last_heal].id}" for o in ops if o.kind == "heal" and at[o.id] < last_heal]
        depths = []
        for o in ops:
            if o.kind in ("cut", "weld"):
                d = sum(thickness[i] for i in range(o.sheet, top[stage.index] + 1))
                d += job.process.weld_depth * thickness[o.sheet - 1] if o.kind == "weld" else 0.0
                if depths and d > depths[-1][1] + 1e-9:
                    out.append(f"{o.kind} {o.id} ({d:g} mm deep) runs after {depths[-1][0]} ({depths[-1][1]:g} mm)")
                depths.append((o.id, d))
    for pen_set in job.pen_plan(machine, material):
        for pen in pen_set.pens:
            ids = list(dict.fromkeys(t.op for t in pen.paths))
            for i, o in enclosures([(by_id[k].points, by_id[k].closed) for k in ids]):
                if at[ids[i]] > at[ids[o]]:
                    out.append(f"op {ids[i]} runs after op {ids[o]}, whose contour encloses it ({pen.label})")
    return out


TOL = 1e-5
"""mm: points closer than this coincide; overlaps shorter than this are not doubled cuts."""


Point = tuple[float, float]
