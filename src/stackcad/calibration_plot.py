"""The calibration plot: measured against fitted weld speeds (the paper's Figure 15).

Drawn on a bare :class:`matplotlib.figure.Figure` with the Agg canvas, never through
pyplot, so it works without a display and leaves a notebook's backend alone.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from .speed import uniform_speed

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from .calibration_fit import CalibrationFit


def figure(fit: "CalibrationFit") -> "Figure":
    """Speed against height per thickness (measured points, fitted curve) over the residuals."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.ticker import FuncFormatter

    fig = Figure(figsize=(7.0, 6.0), layout="constrained")
    FigureCanvasAgg(fig)
    top, bottom = fig.subplots(2, 1, sharex=True, height_ratios=(3, 1))
    colours = [f"C{i}" for i in range(10)]
    heights = [r.height for r in fit.residuals]
    grid = np.linspace(1.0, max(heights), 200)
    err = fit.stderr
    for i, (t, s1) in enumerate(fit.s1.items()):
        colour = colours[i % len(colours)]
        rows = [r for r in fit.residuals if r.thickness == t]
        curve = uniform_speed(grid + fit.weld_depth, t, s1, fit.a, fit.b)
        label = f"{t:g} mm: $S_1$ = {s1:.3g} ± {err[f's1[{t:g}]']:.2g} mm/s"
        top.plot(grid, curve, color=colour, lw=1.5, label=f"{label} (fit)")
        top.plot([r.height for r in rows], [r.measured for r in rows], "o", color=colour, mfc="none", label=f"{t:g} mm measured")
        bottom.plot([r.height for r in rows], [r.percent for r in rows], "o", color=colour)
    top.set_yscale("log")
    top.yaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
    # label the minor ticks 2, 3 and 5 of each decade only, so they do not crowd
    top.yaxis.set_minor_formatter(FuncFormatter(lambda v, _: f"{v:g}" if f"{v:.0e}"[0] in "235" else ""))
    top.set_ylabel("fastest welding speed (mm/s)")
    a_text = f"a = {fit.a:.4g} ± {err['a']:.2g} /mm" if fit.a_fitted else f"a = {fit.a:.4g} /mm (kept)"
    top.set_title(
        f"Weld speed $S_{{n+1}} = S_n^{{a t + b}}$: {a_text}, b = {fit.b:.4g} ± {err['b']:.2g}", fontsize=10
    )
    top.legend(fontsize=8)
    top.grid(True, which="both", alpha=0.3)
    bottom.axhline(0.0, color="0.4", lw=0.8)
    bottom.set_xlabel(f"weld height n (sheets welded through, plus {fit.weld_depth:g} of the next)")
    bottom.set_ylabel("residual (%)")
    bottom.set_xticks(range(1, max(heights) + 1))
    bottom.grid(True, alpha=0.3)
    return fig


__all__ = ["figure"]
