"""Pictures of stacks and jobs: an exploded view of the sheets and the toolpaths of each stage.

A ``Stack`` or a ``Job`` displays itself in Jupyter through these functions, the CLI's
``stackcad build --preview out/x.png`` calls ``save_preview``, and
``scripts/make_readme_images.py`` makes the README's pictures with it.

- The **assembled view** and the **exploded view** look at the stack from the front and
  above (an axonometric view, the origin corner nearest). In the exploded view each sheet
  is a slab moved off the one below it; each body has its own colour from ``PALETTE`` (in
  the order the bodies were made), surplus is faint and see-through, and a legend names
  the bodies. The assembled view shows the bodies only: what comes out of the machine.
- The **toolpath view** (jobs only) shows every stage from above, the ops coloured by
  kind (``OP_COLOURS``) over a faint footprint of the bodies.

The SVG is reproducible: the same job gives the same bytes (fixed hash salt, text kept
as text, no date). It has one ``<g id="sheet-N">`` group per sheet and one
``<g id="op-KIND">`` group per operation kind, and the legends' swatches carry
``legend-body-N`` and ``legend-op-KIND``, so tools and tests can find them.

matplotlib is imported lazily (Agg, no pyplot and no global state): ``import stackcad``
stays fast and nothing here opens a window.
"""

from __future__ import annotations

import io
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Sequence

from shapely.geometry import Polygon
from shapely.geometry.polygon import orient

from .ops import KINDS

PALETTE: tuple[str, ...] = (
    "#4878d0",  # blue
    "#ee854a",  # orange
    "#6acc64",  # green
    "#d65f5f",  # red
    "#956cb4",  # purple
    "#d5bb67",  # sand
    "#dc7ec0",  # pink
    "#82c6e2",  # sky
    "#8c613c",  # brown
    "#797979",  # grey
)
"""Body colours, given out in the order the bodies were made (then round again)."""

OP_COLOURS: dict[str, str] = {
    "cut": "#1b1b1b",
    "weld": "#d62728",
    "release": "#1f77b4",
    "heal": "#2ca02c",
}
"""Toolpath colour per operation kind."""

SURPLUS_COLOUR = "#b8c4d0"
"""Surplus (faint, see-through in the exploded view)."""

_OP_STYLE: dict[str, dict[str, Any]] = {
    # heals are wide halos under their parent cut; releases dashed over their parent
    "heal": {"linewidths": 3.2, "alpha": 0.55, "zorder": 2},
    "cut": {"linewidths": 0.8, "alpha": 1.0, "zorder": 3},
    "weld": {"linewidths": 1.3, "alpha": 1.0, "zorder": 4},
    "release": {"linewidths": 0.7, "alpha": 1.0, "zorder": 5, "linestyles": (0, (2.5, 1.5))},
}
_SVG_SALT = "stackcad"
_WIDTH_IN = 9.0
"""Figure width in inches; heights follow the drawing."""
_LEGEND_IN = 2.4
"""Width of the toolpath legend, inches."""


@dataclass(frozen=True)
class View:
    """How the exploded view looks at the stack.

    Args:
        azimuth: turn of the work plane about z, degrees; 0 looks straight along +y with x
            to the right, 45 is the classic isometric corner view. Defaults to None: 30 for
            squarish stacks, less for long ones (16 for the scissors), so they stay readable.
        elevation: angle of the eye above the work plane, degrees (isometric: 35.26).
            Defaults to 50, a little steeper than isometric: flat objects read better.
        explode: how far each sheet moves up the page from the one below, as a fraction
            of a sheet's height on the page: 0 stacks them as they are, 1 shows each sheet
            whole. Defaults to None: chosen with a sideways shift too, so that the picture
            stays close to landscape.
    """

    azimuth: float | None = None
    elevation: float = 50.0
    explode: float | None = None


# -- what is drawn ----------------------------------------------------------------------


@dataclass
class _Design:
    name: str
    sheet_maps: list
    bodies: list[str]
    parts: dict[str, list[str]]
    job: Any = None


def _design(obj) -> _Design:
    """The picture's input from a Stack or a Job."""
    from .job import Job
    from .stack import Stack

    if isinstance(obj, Job):
        return _Design(obj.name, list(obj.sheet_maps), list(obj.bodies), dict(obj.bodies), obj)
    if isinstance(obj, Stack):
        bodies = obj.bodies
        return _Design(obj.name, obj.sheet_maps(), [b.name for b in bodies], {b.name: list(b.parts) for b in bodies})
    raise TypeError(f"can only draw a Stack or a Job, got {type(obj).__name__}")


def body_colours(bodies: Sequence[str]) -> dict[str, str]:
    """The colour of each body: ``PALETTE`` in the given order."""
    return {b: PALETTE[i % len(PALETTE)] for i, b in enumerate(bodies)}


# -- public entry points ----------------------------------------------------------------


def figure(obj, *, toolpaths: bool | None = None, view: View | None = None):
    """A matplotlib Figure of a Stack or a Job.

    The top row shows the object assembled (left, over the legend of its bodies) and
    exploded into its sheets (right); a Job adds the toolpaths of every stage below.

    Args:
        obj: a Stack or a Job.
        toolpaths: add the toolpath view of each stage. Defaults to True for a Job.
        view: the exploded view's angles. Defaults to ``View()``.
    """
    from matplotlib.figure import Figure

    d = _design(obj)
    view = view or View()
    if toolpaths is None:
        toolpaths = d.job is not None
    if toolpaths and d.job is None:
        raise TypeError("toolpaths need a compiled Job: call stack.compile() first")
    colours = body_colours(d.bodies)

    ex = _Exploded(d, view)
    whole = _Exploded(d, View(view.azimuth, view.elevation, explode=0.0), assembled=True)
    share = 0.38  # of the width, for the assembled view and the legend of bodies
    (ew, eh), (aw, ah) = ex.extent(), whole.extent()
    legend_h = 0.22 * (len(d.bodies) + 2)
    top_h = max(eh / ew * _WIDTH_IN * (1 - share), ah / aw * _WIDTH_IN * share + legend_h, 2.0)
    heights = [top_h]
    if toolpaths:
        tp = _Toolpaths(d)
        tw, th = tp.extent()
        # the panel's height at the width left beside its legend, capped so tall stacks stay short
        heights.append(min(th / tw * (_WIDTH_IN - _LEGEND_IN), 0.55 * _WIDTH_IN * max(1, tp.n ** 0.5)) + 0.4)
    total = sum(heights) + 0.8
    fig = Figure(figsize=(_WIDTH_IN, total))
    fig.patch.set_facecolor("white")
    gs = fig.add_gridspec(
        len(heights), 1, height_ratios=heights, left=0.01, right=0.99, top=1 - 0.7 / total, bottom=0.01, hspace=0.08
    )
    top = gs[0].subgridspec(1, 2, width_ratios=[share, 1 - share], wspace=0.02)
    left = top[0].subgridspec(2, 1, height_ratios=[ah / aw * _WIDTH_IN * share, max(top_h - ah / aw * _WIDTH_IN * share, 0.3)], hspace=0.0)
    ax_a = fig.add_subplot(left[0])
    whole.draw(ax_a, colours)
    ax_a.set_title("assembled", fontsize=9, color="#555555")
    ax_l = fig.add_subplot(left[1])
    ax_l.axis("off")
    _body_legend(ax_l, d, colours)
    ax = fig.add_subplot(top[1])
    ex.draw(ax, colours)
    ax.set_title("exploded: sheet by sheet, bottom first", fontsize=9, color="#555555")
    fig.suptitle(_title(d), x=0.01, y=1 - 0.12 / total, ha="left", va="top", fontsize=12, fontweight="bold")
    if toolpaths:
        row = gs[1].subgridspec(1, 2, width_ratios=[_WIDTH_IN - _LEGEND_IN, _LEGEND_IN], wspace=0.0)
        tp.draw(fig.add_subplot(row[0]), colours)
    return fig


def _body_legend(ax, d: "_Design", colours: dict[str, str]) -> None:
    from matplotlib.patches import Patch

    handles = [
        Patch(facecolor=colours[b], edgecolor=_darker(colours[b], 0.6), linewidth=0.6, label=_body_label(b, d.parts))
        for b in d.bodies
    ]
    handles.append(Patch(facecolor=SURPLUS_COLOUR, edgecolor="#8795a3", alpha=0.45, linewidth=0.6, label="surplus"))
    leg = ax.legend(
        handles=handles, loc="upper left", bbox_to_anchor=(0.02, 1.0), frameon=False, fontsize=8,
        title="bodies (each comes out as one piece)", title_fontsize=8.5, alignment="left",
    )
    gids = [f"legend-body-{k}" for k in range(len(d.bodies))] + ["legend-surplus"]
    for h, gid in zip(leg.legend_handles, gids):
        h.set_gid(gid)


def to_svg(obj, **kwargs) -> str:
    """The picture as SVG text, the same bytes for the same job."""
    buf = io.BytesIO()
    _save(figure(obj, **kwargs), buf, "svg")
    return buf.getvalue().decode("utf-8")


def to_png(obj, dpi: int = 150, **kwargs) -> bytes:
    """The picture as PNG bytes."""
    buf = io.BytesIO()
    _save(figure(obj, **kwargs), buf, "png", dpi=dpi)
    return buf.getvalue()


def save_preview(job_or_stack, path: str | Path, **kwargs) -> Path:
    """Write the picture of a Job (or a Stack) to ``path``: PNG or SVG, by its suffix.

    The file is written under a temporary name and renamed, so a failure leaves nothing.
    Returns the path written.
    """
    from .errors import StackError

    path = Path(path)
    fmt = path.suffix.lower().lstrip(".")
    if fmt not in ("png", "svg"):
        raise StackError(f"preview {path}: give a .png or .svg file name, not '{path.suffix or 'no suffix'}'")
    path.parent.mkdir(parents=True, exist_ok=True)
    fig = figure(job_or_stack, **kwargs)
    tmp = path.with_name(f".{path.name}.tmp")
    try:
        with open(tmp, "wb") as f:
            _save(fig, f, fmt)
        tmp.replace(path)
    finally:
        tmp.unlink(missing_ok=True)
    return path


def repr_svg(obj) -> str | None:
    """For ``_repr_svg_``: the SVG, or None (the text repr) when there is nothing to draw."""
    from .errors import StackError

    try:
        return to_svg(obj)
    except StackError:
        return None


def _save(fig, target, fmt: str, dpi: int = 150) -> None:
    import matplotlib

    from matplotlib.backends.backend_agg import FigureCanvasAgg

    FigureCanvasAgg(fig)
    rc = {"svg.hashsalt": _SVG_SALT, "svg.fonttype": "none", "font.family": "DejaVu Sans"}
    with matplotlib.rc_context(rc):
        if fmt == "svg":
            meta = {"Date": None, "Creator": "stackcad"}
        else:
            meta = {"Software": "stackcad"}
        fig.savefig(target, format=fmt, dpi=dpi, metadata=meta, bbox_inches="tight", pad_inches=0.15)


def _title(d: _Design) -> str:
    n = len(d.sheet_maps)
    t = ", ".join(f"{m.thickness:g}" for m in d.sheet_maps)
    if len({m.thickness for m in d.sheet_maps}) == 1:
        t = f"{d.sheet_maps[0].thickness:g}"
    return f"{d.name}: {n} sheet{'s' if n != 1 else ''} of {t} mm, {len(d.bodies)} bod{'ies' if len(d.bodies) != 1 else 'y'}"


# -- the exploded view ------------------------------------------------------------------


class _Exploded:
    """Sheets as slabs moved apart on the page, seen from the front (origin corner) and above.

    Each sheet is drawn at its true height and then shifted by ``step`` on the page per
    sheet index: straight up for wide stacks, up and to the right for tall ones or many
    sheets, whichever keeps the picture closest to a landscape page. Sheets are drawn
    bottom first, so a higher sheet hides what lies under it, as it would in the stack.
    """

    TARGET = 1.5
    """Width / height the exploded view aims at."""

    def __init__(self, d: _Design, view: View, assembled: bool = False):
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
                for poly in _polys(geom.simplify(simplify, preserve_topology=True)):
                    poly = orient(poly, 1.0)
                    walls += [(key, strip, face, shade) for strip, shade, key in self._walls(poly, z0, z1, i)]
                    tops.append((poly, face))
            patches = [_polygon_patch([strip], _wall_style(face, shade)) for _, strip, face, shade in sorted(walls, key=lambda w: -w[0])]
            # surplus tops first: body tops are opaque and must stay crisp
            for poly, face in sorted(tops, key=lambda t: t[1]["body"]):
                rings = [self._ring(poly.exterior.coords, z1, i)] + [self._ring(h.coords, z1, i) for h in poly.interiors]
                patches.append(_polygon_patch(rings, face))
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
    return {"facecolor": c, "edgecolor": _darker(c, 0.55), "alpha": 1.0, "linewidth": 0.45, "body": 1}


def _wall_style(face: dict, shade: float) -> dict:
    c = _darker(face["facecolor"], 0.62 + 0.25 * shade)
    if face["body"]:
        return {"facecolor": c, "edgecolor": c, "alpha": 1.0, "linewidth": 0.3, "body": 1}
    return {"facecolor": c, "edgecolor": "none", "alpha": 0.3, "linewidth": 0.0, "body": 0}


def _polygon_patch(rings: list[list[tuple[float, float]]], style: dict):
    from matplotlib.patches import PathPatch
    from matplotlib.path import Path as MPath

    verts, codes = [], []
    for ring in rings:
        if len(ring) < 3:
            continue
        if ring[0] == ring[-1]:
            ring = ring[:-1]
        verts += list(ring) + [ring[0]]
        codes += [MPath.MOVETO] + [MPath.LINETO] * (len(ring) - 1) + [MPath.CLOSEPOLY]
    kw = {k: v for k, v in style.items() if k != "body"}
    return PathPatch(MPath(verts, codes), **kw)


def _darker(colour: str, f: float) -> str:
    from matplotlib.colors import to_hex, to_rgb

    r, g, b = to_rgb(colour)
    return to_hex((r * f, g * f, b * f))


def _body_label(body: str, parts: dict[str, list[str]]) -> str:
    others = [p for p in parts.get(body, []) if p != body]
    if not others:
        return body
    listed = f"{body} (+ {', '.join(others)})"
    if len(others) <= 3 and len(listed) <= 44:
        return listed
    return f"{body} (+ {len(others)} parts)"


# -- the toolpath view ------------------------------------------------------------------


class _Toolpaths:
    """Each stage from above, in a grid (left to right, then down), ops coloured by kind."""

    TARGET = 2.0
    """Width / height the grid of stages aims at."""

    def __init__(self, d: _Design):
        self.d = d
        self.job = d.job
        self.w, self.h = d.sheet_maps[0].width, d.sheet_maps[0].height
        self.n = len(self.job.stages)
        self.gap = 0.12 * max(self.w, self.h)
        self.title = 0.1 * max(self.h, 0.25 * self.w)  # room above each panel for its title

        def misfit(cols: int) -> float:
            w, h = self._size(cols)
            return abs(math.log(w / h / self.TARGET))

        self.cols = min(range(1, self.n + 1), key=misfit)

    def _size(self, cols: int) -> tuple[float, float]:
        rows = -(-self.n // cols)
        return cols * self.w + (cols - 1) * self.gap, rows * (self.h + self.title) + (rows - 1) * self.gap

    def offset(self, s: int) -> tuple[float, float]:
        row, col = divmod(s, self.cols)
        return col * (self.w + self.gap), -row * (self.h + self.title + self.gap)

    def extent(self) -> tuple[float, float]:
        return self._size(self.cols)

    def draw(self, ax, colours: dict[str, str]) -> None:
        from matplotlib.collections import LineCollection, PatchCollection
        from matplotlib.lines import Line2D
        from matplotlib.patches import Rectangle
        from shapely.ops import unary_union

        job = self.job
        maps = self.d.sheet_maps
        simplify = max(self.w, self.h) / 4000
        backdrop = []
        for st in job.stages:
            dx, dy = self.offset(st.index)
            backdrop.append(
                Rectangle((dx, dy), self.w, self.h, facecolor="#f7f8fa", edgecolor="#9aa5b1", linewidth=0.6)
            )
            for b in self.d.bodies:
                geom = unary_union([maps[i].geometry(b) for i in st.sheets])
                for poly in _polys(geom):
                    poly = orient(poly.simplify(simplify * 4, preserve_topology=True), 1.0)
                    rings = [[(x + dx, y + dy) for x, y in poly.exterior.coords]]
                    rings += [[(x + dx, y + dy) for x, y in h.coords] for h in poly.interiors]
                    backdrop.append(
                        _polygon_patch(rings, {"facecolor": colours[b], "edgecolor": "none", "alpha": 0.2, "body": 1})
                    )
            n_ops = len(job.ops_in(st.index))
            what = f"sheet {st.sheets[0]}" if len(st.sheets) == 1 else f"sheets {st.sheets[0]}-{st.sheets[-1]}"
            ax.text(
                dx, dy + self.h + 0.25 * self.title, f"stage {st.index + 1}: {what}, {n_ops} ops",
                fontsize=9, color="#333333", va="bottom", ha="left",
            )
        coll = PatchCollection(backdrop, match_original=True, zorder=1)
        coll.set_gid("toolpath-backdrop")
        ax.add_collection(coll)
        handles = []
        for kind in KINDS:
            ops = [op for op in job.ops if op.kind == kind]
            segs = []
            for op in ops:
                dx, dy = self.offset(op.stage)
                line = op.line.simplify(simplify)
                segs.append([(x + dx, y + dy) for x, y in line.coords])
            style = dict(_OP_STYLE[kind])
            lc = LineCollection(segs, colors=OP_COLOURS[kind], capstyle="round", joinstyle="round", **style)
            lc.set_gid(f"op-{kind}")
            ax.add_collection(lc)
            length = sum(op.length for op in ops)
            h = Line2D(
                [], [], color=OP_COLOURS[kind], linewidth=style["linewidths"], alpha=style["alpha"],
                linestyle=style.get("linestyles", "-"), solid_capstyle="round",
                label=f"{kind}: {len(ops)} path{'s' if len(ops) != 1 else ''}, {length:,.0f} mm",
            )
            handles.append(h)
        w_all, h_all = self.extent()
        pad = 0.02 * max(w_all, h_all)
        ax.set_xlim(-pad, w_all + pad)
        ax.set_ylim(self.h + self.title - h_all - pad, self.h + self.title + pad)
        ax.set_aspect("equal")
        ax.axis("off")
        ax.set_anchor("W")  # the legend follows the panel's right edge
        leg = ax.legend(
            handles=handles, loc="upper left", bbox_to_anchor=(1.02, 1.0), frameon=False, fontsize=8,
            title="toolpaths, by operation", title_fontsize=8.5, alignment="left", handlelength=2.6,
        )
        for h, kind in zip(leg.legend_handles, KINDS):
            h.set_gid(f"legend-op-{kind}")


def _polys(geom) -> list[Polygon]:
    if geom.is_empty:
        return []
    if isinstance(geom, Polygon):
        return [geom]
    return [g for g in getattr(geom, "geoms", []) if isinstance(g, Polygon) and not g.is_empty]
