"""The stack picture: the sheets as slabs, assembled or moved apart, seen from the front and
above."""

from __future__ import annotations

import math

from shapely.geometry import Polygon
from shapely.geometry.polygon import orient

from .style import SURPLUS_COLOUR, Drawing, View, darker, polygon_patch, polys


class Exploded:
    """Sheets as slabs moved apart on the page, seen from the front (origin corner) and above.

    Each sheet is drawn at its true height and then shifted by ``step`` on the page per
    sheet index: straight up for wide stacks, up and to the right for tall ones or many
    sheets, whichever keeps the picture closest to a landscape page. Sheets are drawn
    bottom first, so a higher sheet hides what lies under it, as it would in the stack.
    """

    TARGET = 1.5
    """Width / height the exploded view aims at."""

    def __init__(self, d: Drawing, view: View, assembled: bool = False):
        self.d = d
        self.assembled = assembled
        # the sheets are drawn as the stock around the bodies, not the whole work area
        self.box = _stock(d.sheet_maps)
        self.w, self.h = self.box[2] - self.box[0], self.box[3] - self.box[1]
        az = view.azimuth
        if az is None:
            ratio = max(self.w, self.h) / min(self.w, self.h)
            az = 30.0 if ratio < 1.6 else 24.0 if ratio < 2.6 else 16.0
        self.az, self.el = math.radians(az), math.radians(view.elevation)
        self.step = (0.0, 0.0)
        self.stage_of: dict[int, int] = {}
        if d.job is not None and len(d.job.stages) > 1:
            for s in d.job.stages:
                for i in s.sheets:
                    self.stage_of.setdefault(i, s.index)
        if assembled or len(d.sheet_maps) == 1:
            return
        from shapely.affinity import translate

        (u0, u1), (v0, v1) = self._bounds()
        pw, ph = u1 - u0, v1 - v0
        k = len(d.sheet_maps) - 1
        e = view.explode
        options = [(0.0, 0.58), (0.2, 0.5), (0.35, 0.42), (0.5, 0.32), (0.62, 0.22)]
        if e is not None:
            options = [(0.0, e)]
        top = Polygon([self.project(x, y, 0.0) for x, y in self.corners()])

        def shown(opt) -> float:
            """How much of a sheet the next one leaves in view."""
            return 1 - top.intersection(translate(top, opt[0] * pw, opt[1] * ph)).area / top.area

        def misfit(opt) -> float:
            w, h = pw * (1 + k * opt[0]), ph * (1 + k * opt[1])
            return abs(math.log(w / h / self.TARGET)) + (2.0 if shown(opt) < 0.5 else 0.0)

        fu, fv = min(options, key=misfit)
        self.step = (fu * pw, fv * ph)

    def z_of(self, i: int) -> tuple[float, float]:
        m = self.d.sheet_maps[i]
        return m.z, m.z + m.thickness

    def project(self, x: float, y: float, z: float, i: int = 0) -> tuple[float, float]:
        """Page coordinates of (x, y, z) in sheet ``i``."""
        ca, sa = math.cos(self.az), math.sin(self.az)
        x1 = x * ca - y * sa
        y1 = x * sa + y * ca
        return x1 + i * self.step[0], y1 * math.sin(self.el) + z * math.cos(self.el) + i * self.step[1]

    def depth(self, x: float, y: float) -> float:
        """Larger is farther from the eye."""
        return x * math.sin(self.az) + y * math.cos(self.az)

    def extent(self) -> tuple[float, float]:
        (umin, umax), (vmin, vmax) = self._limits()
        return umax - umin, vmax - vmin

    def corners(self) -> list[tuple[float, float]]:
        x0, y0, x1, y1 = self.box
        return [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]

    def _bounds(self):
        pts = [
            self.project(x, y, z, i)
            for i, m in enumerate(self.d.sheet_maps)
            for x, y in self.corners()
            for z in self.z_of(i)
        ]
        us, vs = [p[0] for p in pts], [p[1] for p in pts]
        return (min(us), max(us)), (min(vs), max(vs))

    def _limits(self):
        (u0, u1), (v0, v1) = self._bounds()
        pad = 0.02 * max(u1 - u0, v1 - v0)
        labels = 0.0 if self.assembled else 0.17 * (u1 - u0) / (1 + 0.5 * self.step[0] / max(self.w, 1e-9))
        return (u0 - pad - labels, u1 + pad), (v0 - pad, v1 + pad)

    def draw(self, ax, colours: dict[str, str]) -> None:
        from matplotlib.collections import PatchCollection
        from shapely.geometry import box

        simplify = max(self.w, self.h) / 2000
        stock = box(*self.box)
        for i, m in enumerate(self.d.sheet_maps):
            z0, z1 = self.z_of(i)
            walls, tops = [], []
            for r in m.regions:
                if self.assembled and r.label is None:
                    continue  # the object as it comes out: no surplus
                face = _face_style(r.label, colours)
                geom = r.polygon if r.label is not None else r.polygon.intersection(stock)
                for poly in polys(geom.simplify(simplify, preserve_topology=True)):
                    poly = orient(poly, 1.0)
                    walls += [(key, strip, face, shade) for strip, shade, key in self._walls(poly, z0, z1, i)]
                    tops.append((poly, face))
            patches = [polygon_patch([strip], _wall_style(face, shade)) for _, strip, face, shade in sorted(walls, key=lambda w: -w[0])]
            # surplus tops first: body tops are opaque and must stay crisp
            for poly, face in sorted(tops, key=lambda t: t[1]["body"]):
                rings = [self._ring(poly.exterior.coords, z1, i)] + [self._ring(h.coords, z1, i) for h in poly.interiors]
                patches.append(polygon_patch(rings, face))
            coll = PatchCollection(patches, match_original=True, zorder=10 + i)
            coll.set_gid(f"assembled-sheet-{i}" if self.assembled else f"sheet-{i}")
            ax.add_collection(coll)
            if self.assembled:
                continue
            # the sheet's label beside its leftmost corner
            u, v = min(self.project(x, y, (z0 + z1) / 2, i) for x, y in self.corners())
            label = f"sheet {i}  {m.thickness:g} mm"
            if i in self.stage_of:
                label += f"\nstage {self.stage_of[i] + 1}"
            ax.annotate(
                label, (u, v), xytext=(-5, 0), textcoords="offset points", ha="right", va="center",
                fontsize=8, color="#333333", zorder=100, linespacing=1.3,
                bbox={"boxstyle": "round,pad=0.2", "facecolor": "white", "edgecolor": "none", "alpha": 0.8},
            )
        (umin, umax), (vmin, vmax) = self._limits()
        ax.set_xlim(umin, umax)
        ax.set_ylim(vmin, vmax)
        ax.set_aspect("equal")
        ax.axis("off")

    def _ring(self, coords, z: float, i: int) -> list[tuple[float, float]]:
        return [self.project(x, y, z, i) for x, y in coords]

    def _walls(self, poly: Polygon, z0: float, z1: float, i: int):
        """Strips of the visible side walls of a region: (page polygon, shade, depth)."""
        eye = (-math.sin(self.az), -math.cos(self.az))  # toward the viewer, in the work plane
        light = (-0.6, -0.8)
        out = []
        for ring in [poly.exterior, *poly.interiors]:
            pts = list(ring.coords)[:-1]
            n = len(pts)
            if n < 3:
                continue
            info = []
            for k in range(n):
                (x0, y0), (x1, y1) = pts[k], pts[(k + 1) % n]
                L = math.hypot(x1 - x0, y1 - y0)
                if L == 0:
                    info.append(None)
                    continue
                nx, ny = (y1 - y0) / L, -(x1 - x0) / L  # outward: material lies left of travel
                if nx * eye[0] + ny * eye[1] <= 1e-9:
                    info.append(None)
                    continue
                lit = max(0.0, nx * light[0] + ny * light[1])
                info.append(round(lit * 4) / 4)
            # start the walk at an edge that begins a run, so runs do not wrap around
            start = next((k for k in range(n) if info[k] != info[k - 1]), 0)
            k, done = start, 0
            while done < n:
                shade = info[k]
                run = [k]
                k, done = (k + 1) % n, done + 1
                while done < n and info[k] == shade:
                    run.append(k)
                    k, done = (k + 1) % n, done + 1
                if shade is None:
                    continue
                chain = [pts[j] for j in run] + [pts[(run[-1] + 1) % n]]
                top = [self.project(x, y, z1, i) for x, y in chain]
                bottom = [self.project(x, y, z0, i) for x, y in reversed(chain)]
                key = sum(self.depth(x, y) for x, y in chain) / len(chain)
                out.append((top + bottom, shade, key))
        return out


def _stock(maps) -> tuple[float, float, float, float]:
    """The box the pictures show of each sheet: every body's material, and a margin."""
    bounds = [r.polygon.bounds for m in maps for r in m.regions if r.label is not None]
    w, h = maps[0].width, maps[0].height
    if not bounds:
        return (0.0, 0.0, w, h)
    x0, y0 = min(b[0] for b in bounds), min(b[1] for b in bounds)
    x1, y1 = max(b[2] for b in bounds), max(b[3] for b in bounds)
    margin = max(3.0, 0.06 * max(x1 - x0, y1 - y0))
    return (max(0.0, x0 - margin), max(0.0, y0 - margin), min(w, x1 + margin), min(h, y1 + margin))


def _face_style(label, colours) -> dict:
    if label is None:
        return {"facecolor": SURPLUS_COLOUR, "edgecolor": "#8795a3", "alpha": 0.22, "linewidth": 0.35, "body": 0}
    c = colours[label]
    return {"facecolor": c, "edgecolor": darker(c, 0.55), "alpha": 1.0, "linewidth": 0.45, "body": 1}


def _wall_style(face: dict, shade: float) -> dict:
    c = darker(face["facecolor"], 0.62 + 0.25 * shade)
    if face["body"]:
        return {"facecolor": c, "edgecolor": c, "alpha": 1.0, "linewidth": 0.3, "body": 1}
    return {"facecolor": c, "edgecolor": "none", "alpha": 0.3, "linewidth": 0.0, "body": 0}
