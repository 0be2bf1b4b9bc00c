"""The whole picture of a Stack or a Job (assembled, exploded, toolpaths) and how it is
saved: SVG with the same bytes for the same job, or PNG."""

from __future__ import annotations

import io
from pathlib import Path

from .job import Toolpaths
from .stack import Exploded
from .style import SURPLUS_COLOUR, Drawing, View, body_colours, body_label, darker

_SVG_SALT = "stackcad"
WIDTH_IN = 9.0
"""Figure width in inches; heights follow the drawing."""
LEGEND_IN = 2.4
"""Width of the toolpath legend, inches."""


# -- what is drawn ----------------------------------------------------------------------


def _design(obj) -> Drawing:
    """The picture's input from a Stack or a Job."""
    from ..job.job import Job
    from ..model.stack import Stack

    if isinstance(obj, Job):
        return Drawing(obj.name, list(obj.sheet_maps), list(obj.bodies), dict(obj.bodies), obj)
    if isinstance(obj, Stack):
        bodies = obj.bodies
        return Drawing(obj.name, obj.sheet_maps(), [b.name for b in bodies], {b.name: list(b.parts) for b in bodies})
    raise TypeError(f"can only draw a Stack or a Job, got {type(obj).__name__}")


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

    ex = Exploded(d, view)
    whole = Exploded(d, View(view.azimuth, view.elevation, explode=0.0), assembled=True)
    share = 0.38  # of the width, for the assembled view and the legend of bodies
    (ew, eh), (aw, ah) = ex.extent(), whole.extent()
    legend_h = 0.22 * (len(d.bodies) + 2)
    top_h = max(eh / ew * WIDTH_IN * (1 - share), ah / aw * WIDTH_IN * share + legend_h, 2.0)
    heights = [top_h]
    if toolpaths:
        tp = Toolpaths(d)
        tw, th = tp.extent()
        # the panel's height at the width left beside its legend, capped so tall stacks stay short
        heights.append(min(th / tw * (WIDTH_IN - LEGEND_IN), 0.55 * WIDTH_IN * max(1, tp.n ** 0.5)) + 0.4)
    total = sum(heights) + 0.8
    fig = Figure(figsize=(WIDTH_IN, total))
    fig.patch.set_facecolor("white")
    gs = fig.add_gridspec(
        len(heights), 1, height_ratios=heights, left=0.01, right=0.99, top=1 - 0.7 / total, bottom=0.01, hspace=0.08
    )
    top = gs[0].subgridspec(1, 2, width_ratios=[share, 1 - share], wspace=0.02)
    left = top[0].subgridspec(2, 1, height_ratios=[ah / aw * WIDTH_IN * share, max(top_h - ah / aw * WIDTH_IN * share, 0.3)], hspace=0.0)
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
        row = gs[1].subgridspec(1, 2, width_ratios=[WIDTH_IN - LEGEND_IN, LEGEND_IN], wspace=0.0)
        tp.draw(fig.add_subplot(row[0]), colours)
    return fig


def _body_legend(ax, d: "Drawing", colours: dict[str, str]) -> None:
    from matplotlib.patches import Patch

    handles = [
        Patch(facecolor=colours[b], edgecolor=darker(colours[b], 0.6), linewidth=0.6, label=body_label(b, d.parts))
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
    from ..errors import StackError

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
    from ..errors import StackError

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


def _title(d: Drawing) -> str:
    n = len(d.sheet_maps)
    t = ", ".join(f"{m.thickness:g}" for m in d.sheet_maps)
    if len({m.thickness for m in d.sheet_maps}) == 1:
        t = f"{d.sheet_maps[0].thickness:g}"
    return f"{d.name}: {n} sheet{'s' if n != 1 else ''} of {t} mm, {len(d.bodies)} bod{'ies' if len(d.bodies) != 1 else 'y'}"
