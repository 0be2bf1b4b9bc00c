"""The job picture: every stage from above, its ops coloured by kind over the bodies'
footprints; in the panel of each stage after a break, the pieces to take out before it
(what the simulation lifts out, hatched; the one that forces the break darker), numbered
as in the stage's steps."""

from __future__ import annotations

import math

from shapely.geometry.polygon import orient

from ..process.ops import KINDS
from .style import OP_COLOURS, OP_STYLE, REMOVE_COLOUR, Drawing, polygon_patch, polys


class Toolpaths:
    """Each stage from above, in a grid (left to right, then down), ops coloured by kind."""

    TARGET = 2.0
    """Width / height the grid of stages aims at."""

    def __init__(self, d: Drawing):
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
        lifted = removals(job)
        backdrop = []
        for st in job.stages:
            dx, dy = self.offset(st.index)
            backdrop.append(
                Rectangle((dx, dy), self.w, self.h, facecolor="#f7f8fa", edgecolor="#9aa5b1", linewidth=0.6)
            )
            for b in self.d.bodies:
                geom = unary_union([maps[i].geometry(b) for i in st.sheets])
                for poly in polys(geom):
                    poly = orient(poly.simplify(simplify * 4, preserve_topology=True), 1.0)
                    rings = [[(x + dx, y + dy) for x, y in poly.exterior.coords]]
                    rings += [[(x + dx, y + dy) for x, y in h.coords] for h in poly.interiors]
                    backdrop.append(
                        polygon_patch(rings, {"facecolor": colours[b], "edgecolor": "none", "alpha": 0.2, "body": 1})
                    )
            n_ops = len(job.ops_in(st.index))
            what = f"sheet {st.sheets[0]}" if len(st.sheets) == 1 else f"sheets {st.sheets[0]}-{st.sheets[-1]}"
            taken = lifted.get(st.index, [])
            first = f"; remove {len(taken)} piece{'s' if len(taken) != 1 else ''} first" if taken else ""
            ax.text(
                dx, dy + self.h + 0.25 * self.title, f"stage {st.index + 1}: {what}, {n_ops} ops{first}",
                fontsize=9, color="#333333", va="bottom", ha="left",
            )
        coll = PatchCollection(backdrop, match_original=True, zorder=1)
        coll.set_gid("toolpath-backdrop")
        ax.add_collection(coll)
        removal = self._removals(ax, lifted, simplify)
        handles = []
        for kind in KINDS:
            ops = [op for op in job.ops if op.kind == kind]
            segs = []
            for op in ops:
                dx, dy = self.offset(op.stage)
                line = op.line.simplify(simplify)
                segs.append([(x + dx, y + dy) for x, y in line.coords])
            style = dict(OP_STYLE[kind])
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
        handles += removal  # the removals' swatch last, after the op kinds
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
        if lifted:
            leg.legend_handles[-1].set_gid("legend-remove")

    def _removals(self, ax, lifted: dict, simplify: float) -> list:
        """Hatch the pieces to take out before each stage in its panel, numbered in step
        order; a legend handle for them, or none."""
        from matplotlib.collections import PatchCollection
        from matplotlib.patches import Patch
        from shapely.ops import unary_union

        if not lifted:
            return []
        for index, pieces in lifted.items():
            dx, dy = self.offset(index)
            patches = []
            for number, (piece, forces) in enumerate(pieces, start=1):
                style = {
                    "facecolor": REMOVE_COLOUR, "edgecolor": REMOVE_COLOUR, "alpha": 0.55 if forces else 0.25,
                    "hatch": "////", "linewidth": 1.0 if forces else 0.6,
                }
                for poly in polys(unary_union([cell for _, cell in piece.cells])):
                    poly = orient(poly.simplify(simplify, preserve_topology=True), 1.0)
                    rings = [[(x + dx, y + dy) for x, y in poly.exterior.coords]]
                    rings += [[(x + dx, y + dy) for x, y in h.coords] for h in poly.interiors]
                    patches.append(polygon_patch(rings, style))
                x, y = piece.location
                ax.text(x + dx, y + dy, str(number), fontsize=7, color="#7a0000", ha="center", va="center", zorder=6)
            coll = PatchCollection(patches, match_original=True, zorder=1.5)
            coll.set_gid(f"remove-stage-{index + 1}")
            ax.add_collection(coll)
        return [Patch(facecolor=REMOVE_COLOUR, edgecolor=REMOVE_COLOUR, alpha=0.4, hatch="////",
                      label="take out before the stage (darker: why it breaks)")]


def removals(job) -> dict[int, list]:
    """Per stage index after a break, the pieces the simulation lifts out before it, in
    order, each with whether it forces the break (from the stage's ``remove``). Simulates
    the job: only a job of several stages has any."""
    stages = sorted(job.stages, key=lambda s: s.index)
    if len(stages) < 2:
        return {}
    outcome = job.simulate()
    out: dict[int, list] = {}
    for before, stage in zip(stages, stages[1:]):
        flags = [bool(r.get("forces_break")) for r in stage.remove]
        taken = outcome.lifted_after(before.index)
        if len(flags) != len(taken):
            flags = [False] * len(taken)
        if taken:
            out[stage.index] = [(lift.piece, forces) for lift, forces in zip(taken, flags)]
    return out
