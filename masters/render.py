"""Pictures of a stack: a top view of each sheet, its parts coloured by body (matplotlib).

Used by ``stackcad masters show`` and ``scripts/render_masters.py``. The SVG output is
reproducible: no date, fixed ids.
"""

from __future__ import annotations

import textwrap
from pathlib import Path

from stackcad import Stack

from .base import ParameterError

SURPLUS = "#f4f4f0"
EDGE = "#333333"
PALETTE = [
    "#4e79a7", "#f28e2b", "#59a14f", "#e15759", "#b07aa1",
    "#76b7b2", "#edc948", "#ff9da7", "#9c755f", "#bab0ac",
]
"""Tableau 10: one colour per body, in the order the stack lists its bodies."""


def body_colours(stack: Stack) -> dict[str, str]:
    """Body name -> colour, stable for a given stack."""
    return {b.name: PALETTE[i % len(PALETTE)] for i, b in enumerate(stack.bodies)}


def render(stack: Stack, path: str | Path, *, title: str | None = None, notes: list[str] | None = None) -> Path:
    """Write a top view of every sheet of ``stack`` to ``path`` (.svg or .png by its suffix).

    Args:
        stack: the stack to draw.
        path: output file; its suffix picks the format.
        title: heading. Defaults to the stack's name.
        notes: lines printed under the heading (e.g. derived dimensions). Defaults to none.

    Returns:
        The path written.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import PathPatch, Patch
    from matplotlib.path import Path as MPath

    path = Path(path)
    fmt = path.suffix.lower().lstrip(".")
    if fmt not in ("svg", "png"):
        raise ParameterError(f"render: cannot draw {path.name}: give a file name ending in .svg or .png")
    colours = body_colours(stack)
    maps = stack.sheet_maps()
    n = len(maps)
    cols = min(n, 3)
    rows = (n + cols - 1) // cols
    panel_w = 3.4
    panel_h = panel_w * stack.height / stack.width + 0.3
    heading = textwrap.wrap((title or stack.name).replace("``", ""), 90)
    lines = heading + textwrap.wrap(", ".join(notes or []), 110)
    head = 0.2 + 0.17 * len(lines)
    foot = 0.35
    fig_h = rows * panel_h + head + foot
    fig, axes = plt.subplots(rows, cols, figsize=(panel_w * cols, fig_h), squeeze=False)
    for ax in axes.flat:
        ax.set_axis_off()
    for m in maps:
        ax = axes.flat[m.index]
        ax.set_axis_on()
        ax.set_xlim(0, stack.width)
        ax.set_ylim(0, stack.height)
        ax.set_aspect("equal")
        ax.set_xticks([])
        ax.set_yticks([])
        ax.set_title(f"sheet {m.index}", fontsize=8, pad=3)
        for region in sorted(m.regions, key=lambda r: (r.label is not None, r.label or "")):
            fill = SURPLUS if region.label is None else colours[region.label]
            ax.add_patch(PathPatch(_mpath(region.polygon, MPath), facecolor=fill, edgecolor=EDGE, linewidth=0.3))
    handles = [Patch(facecolor=c, edgecolor=EDGE, linewidth=0.3, label=b) for b, c in colours.items()]
    handles.append(Patch(facecolor=SURPLUS, edgecolor=EDGE, linewidth=0.3, label="surplus"))
    fig.legend(handles=handles, loc="lower center", ncol=min(len(handles), 5), fontsize=7, frameon=False)
    for i, line in enumerate(lines):
        fig.text(0.5, 1 - (0.1 + 0.17 * (i + 0.5)) / fig_h, line, ha="center", va="center",
                 fontsize=9 if i < len(heading) else 7.5, weight="bold" if i < len(heading) else "normal")
    fig.subplots_adjust(left=0.02, right=0.98, top=1 - head / fig_h, bottom=foot / fig_h, wspace=0.06, hspace=0.25)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    with matplotlib.rc_context({"svg.hashsalt": "stackcad", "svg.fonttype": "none"}):
        fig.savefig(tmp, format=fmt, dpi=150, metadata={"Date": None} if fmt == "svg" else {"Software": None})
    plt.close(fig)
    tmp.replace(path)
    return path


def derived(placed, limit: int = 8) -> list[str]:
    """``name = value`` for a placed master's derived numbers (its dataclass fields), for captions."""
    from dataclasses import fields

    skip = {"stack", "name", "center", "sheets", "parts", "keepouts"}
    out = []
    for f in fields(placed):
        value = getattr(placed, f.name)
        if f.name in skip or isinstance(value, bool):
            continue
        if isinstance(value, float):
            out.append(f"{f.name} = {value:.3f}")
        elif isinstance(value, int):
            out.append(f"{f.name} = {value}")
    return out[:limit]


def _mpath(polygon, MPath):
    """A shapely polygon (with holes) as a matplotlib Path."""
    verts, codes = [], []
    for ring in [polygon.exterior, *polygon.interiors]:
        pts = list(ring.coords)
        verts += pts
        codes += [MPath.MOVETO] + [MPath.LINETO] * (len(pts) - 2) + [MPath.CLOSEPOLY]
    return MPath(verts, codes)
