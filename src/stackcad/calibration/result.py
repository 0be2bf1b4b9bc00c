"""The result of a calibration fit: the parameters with their standard errors, the
residuals, the material profile it writes and the plot of measured against fitted speeds."""

from __future__ import annotations

import dataclasses
import io
import math
import os
import statistics
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Sequence

import numpy as np

from ..machine.speed import SpeedModel, exponent, uniform_speed
from .data import CalibrationError, Measurements

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from ..machine.profiles import Material


@dataclass(frozen=True)
class Residual:
    """How far the fitted model is from one measurement.

    Attributes:
        line: the CSV line of the measurement.
        thickness: mm.
        height: sheets welded through.
        measured: mm/s.
        predicted: the fitted model's weld speed, mm/s.
    """

    line: int
    thickness: float
    height: int
    measured: float
    predicted: float

    @property
    def log(self) -> float:
        """``ln(measured / predicted)``: what the fit minimises the squares of."""
        return math.log(self.measured / self.predicted)

    @property
    def percent(self) -> float:
        """``100 * (measured / predicted - 1)``."""
        return 100.0 * (self.measured / self.predicted - 1.0)


@dataclass(frozen=True)
class CalibrationFit:
    """The fitted speed model and how well it fits.

    Attributes:
        measurements: the data fitted.
        s1: single-sheet speed (mm/s) per measured thickness (mm).
        a: exponent slope, per mm (fixed from ``base`` when ``a_fitted`` is False).
        b: exponent intercept.
        a_fitted: whether ``a`` was fitted (two thicknesses or more) or kept from ``base``.
        weld_depth: the share of the next sheet a weld cuts into, as fitted (from ``base``).
        base: the profile that supplied the fixed numbers (weld depth; ``a`` when kept).
        names: the fitted parameters, in the order of ``covariance``: ``"s1[<t>]"`` per
            thickness, then ``"a"`` (if fitted) and ``"b"``.
        covariance: covariance of the fitted parameters in their own units (mm/s for
            ``s1``), from the Jacobian at the solution.
        residuals: one per measurement, in file order.
        dof: degrees of freedom (measurements minus fitted parameters).
        evaluations: model evaluations the optimiser used.
        warnings: things the user should know (skipped rows, parameters the data hardly
            determines, a kept ``a``).
    """

    measurements: Measurements
    s1: dict[float, float]
    a: float
    b: float
    a_fitted: bool
    weld_depth: float
    base: "Material"
    names: tuple[str, ...]
    covariance: np.ndarray
    residuals: tuple[Residual, ...]
    dof: int
    evaluations: int
    warnings: tuple[str, ...] = ()
    base_given: bool = field(default=False, repr=False)

    # -- parameters ----------------------------------------------------------------
    @property
    def params(self) -> dict[str, float]:
        """Every parameter by name: ``"s1[<t>]"`` per thickness (mm/s), ``"a"`` (per mm), ``"b"``."""
        out = {s1_name(t): v for t, v in self.s1.items()}
        out.update(a=self.a, b=self.b)
        return out

    @property
    def stderr(self) -> dict[str, float]:
        """One standard error per entry of ``params``; 0 for a kept ``a``, NaN with no degrees of freedom."""
        err = dict(zip(self.names, np.sqrt(np.diag(self.covariance)).tolist()))
        return {name: err.get(name, 0.0) for name in self.params}

    def exponent(self, thickness: float) -> float:
        """The fitted exponent ``a*t + b`` for sheets of ``thickness`` mm."""
        return float(exponent(thickness, self.a, self.b))

    def exponent_stderr(self, thickness: float) -> float:
        """Standard error of :meth:`exponent`, with the correlation of ``a`` and ``b``."""
        grad = np.array([thickness if n == "a" else 1.0 if n == "b" else 0.0 for n in self.names])
        return float(np.sqrt(grad @ self.covariance @ grad))

    @property
    def rms(self) -> float:
        """Root mean square of the log residuals (about a relative error in speed)."""
        return float(np.sqrt(np.mean([r.log**2 for r in self.residuals])))

    # -- predictions -----------------------------------------------------------------
    def predict(self, thickness: float, height: float, s1: float | None = None) -> float:
        """Weld speed (mm/s) at ``height`` sheets of ``thickness`` mm, from stackcad.machine.speed.

        ``s1`` defaults to the fitted ``S_1`` of that thickness (it must be a measured one).
        """
        return float(uniform_speed(height + self.weld_depth, thickness, self._s1(thickness, s1), self.a, self.b))

    def speed_model(self, thickness: float | None = None, weld_speeds: Sequence[float] = ()) -> SpeedModel:
        """The :class:`~stackcad.machine.speed.SpeedModel` a profile of ``thickness`` mm gets.

        Raises:
            CalibrationError: the fitted exponent does not make speed fall at that thickness.
        """
        t = self._thickness(thickness)
        try:
            return SpeedModel(s1=self.s1[t], a=self.a, b=self.b, thickness=t, weld_speeds=tuple(weld_speeds))
        except ValueError as exc:
            raise CalibrationError(f"the fitted model cannot make a profile for {t:g} mm sheets: {exc}") from None

    # -- outputs ---------------------------------------------------------------------
    def material(
        self,
        thickness: float | None = None,
        *,
        name: str = "fitted-acrylic",
        base: "Material | str | Path | None" = None,
        measured_weld_speeds: bool = False,
        source: str = "",
    ) -> "Material":
        """A material profile with the fitted speed model; the other keys from a base profile.

        Args:
            thickness: which measured thickness the profile is for. Defaults to the only
                one; required when the data holds several.
            name: the profile's name.
            base: supplies kerf, heal, limits, air, ... Defaults to the fit's base if one
                was given, else the shipped acrylic profile nearest in thickness.
            measured_weld_speeds: also store the measured speeds per height (the geometric
                mean of repeats, heights 1, 2, ... without a gap) as ``weld_speeds``, which
                compile then prefers to the model for those heights.
            source: recorded as the profile's ``source``.
        """
        t = self._thickness(thickness)
        base_m = self._base_for(t, base)
        welds = self._measured_welds(t) if measured_weld_speeds else ()
        speed = self.speed_model(t, welds)
        err = self.stderr
        a_text = f"a = {self.a:.4g} " + (
            f"+- {err['a']:.2g} per mm" if self.a_fitted else f"per mm (kept from {self.base.name}, not fitted)"
        )
        note = (
            f"Fitted by stackcad from {len(self.residuals)} weld measurements in {self.measurements.source} "
            f"(thicknesses {listed(self.s1)} mm, weld depth {self.weld_depth:g}): "
            f"s1 = {self.s1[t]:.4g} +- {err[s1_name(t)]:.2g} mm/s, {a_text}, "
            f"b = {self.b:.4g} +- {err['b']:.2g}; RMS residual {100 * self.rms:.1f} % of speed. "
            f"{'Weld speeds per height: measured. ' if welds else ''}"
            f"Kerf, heal, release, limits and air from {base_m.name} (not calibrated by this fit)."
        )
        return dataclasses.replace(
            base_m,
            name=name,
            description=f"{base_m.description or base_m.name}, speeds calibrated for {t:g} mm sheets",
            thickness=t,
            speed=speed,
            weld_depth=self.weld_depth,
            calibrated=True,
            note=note,
            source=source,
        )

    def profile_text(self, path: str | Path, thickness: float | None = None, **options) -> str:
        """The TOML text :meth:`to_profile` writes (nothing is written)."""
        from ..machine.profiles.writer import material_toml

        path = Path(path)
        material = self.material(thickness, name=options.pop("name", None) or path.stem, source=str(path), **options)
        return material_toml(material, header=self._header(material.thickness))

    def to_profile(self, path: str | Path, thickness: float | None = None, **options) -> Path:
        """Write a material profile that ``load_material(path)`` and ``stack.compile(material=path)`` read.

        Takes the options of :meth:`material`; ``name`` defaults to the file's stem. The
        file is written whole or not at all. Returns the path.
        """
        path = Path(path)
        write_atomic(path, self.profile_text(path, thickness, **options).encode("utf-8"))
        return path

    def figure(self) -> "Figure":
        """Measured against fitted weld speeds per thickness (the paper's Figure 15), with residuals."""
        return figure(self)

    def plot(self, path: str | Path | None = None) -> "Figure":
        """:meth:`figure`, also written to ``path`` (format from its suffix: .png, .svg, .pdf)."""
        fig = self.figure()
        if path is not None:
            path = Path(path)
            write_atomic(path, figure_bytes(fig, path.suffix))
        return fig

    def summary(self) -> str:
        """The parameters with their standard errors, then every measurement's residual."""
        ms = self.measurements
        heights = sorted({r.height for r in self.residuals})
        err = self.stderr
        out = [
            f"Fit of {len(self.residuals)} measurements from {ms.source}: thickness {listed(self.s1)} mm, "
            f"heights {heights_text(heights)}, weld depth {self.weld_depth:g} of the next sheet",
        ]
        rows = [(s1_name(t), f"{v:.4g}", f"+- {err[s1_name(t)]:.2g}", "mm/s") for t, v in self.s1.items()]
        if self.a_fitted:
            rows.append(("a", f"{self.a:.4g}", f"+- {err['a']:.2g}", "per mm"))
        else:
            rows.append(("a", f"{self.a:.4g}", "", f"per mm (kept from {self.base.name}, not fitted)"))
        rows.append(("b", f"{self.b:.4g}", f"+- {err['b']:.2g}", ""))
        width = [max(len(r[i]) for r in rows) for i in range(3)]
        for n, v, e, unit in rows:
            out.append(f"  {n.ljust(width[0])} = {v.rjust(width[1])} {e.ljust(width[2])} {unit}".rstrip())
        exps = ", ".join(
            f"{t:g} mm {self.exponent(t):.4f} +- {self.exponent_stderr(t):.2g}" for t in self.s1
        )
        out.append(f"  exponent a*t + b: {exps}")
        out.append(
            f"  RMS residual {100 * self.rms:.1f} % of speed, {self.dof} degrees of freedom, "
            f"{self.evaluations} model evaluations"
        )
        out += [f"  note: {w}" for w in self.warnings]
        out.append("Residuals (measured against fitted weld speed)")
        table = [("line", "thickness mm", "height", "measured mm/s", "fitted mm/s", "residual")]
        table += [
            (str(r.line), f"{r.thickness:g}", str(r.height), f"{r.measured:.2f}", f"{r.predicted:.2f}", f"{_signed(r.percent)} %")
            for r in self.residuals
        ]
        width = [max(len(row[i]) for row in table) for i in range(len(table[0]))]
        out += ["  " + "  ".join(c.rjust(w) for c, w in zip(row, width)) for row in table]
        return "\n".join(out)

    def __str__(self) -> str:
        return self.summary()

    # -- helpers ---------------------------------------------------------------------
    def _thickness(self, thickness: float | None) -> float:
        if thickness is None:
            if len(self.s1) == 1:
                return next(iter(self.s1))
            raise CalibrationError(
                f"the data holds {listed(self.s1)} mm sheets: say which thickness the profile is for "
                f"(thickness=..., or --thickness on the command line)"
            )
        for t in self.s1:
            if math.isclose(t, float(thickness), rel_tol=1e-9, abs_tol=1e-9):
                return t
        raise CalibrationError(
            f"no measurements at {float(thickness):g} mm, so no S_1 for it: the data holds {listed(self.s1)} mm"
        )

    def _s1(self, thickness: float, s1: float | None) -> float:
        return float(s1) if s1 is not None else self.s1[self._thickness(thickness)]

    def _base_for(self, thickness: float, base) -> "Material":
        from ..machine.profiles import as_material

        if base is not None:
            return as_material(base)
        return self.base if self.base_given else nearest_material(thickness)

    def _measured_welds(self, thickness: float) -> tuple[float, ...]:
        by_height: dict[int, list[float]] = {}
        for m in self.measurements.at(thickness):
            by_height.setdefault(m.height, []).append(m.speed)
        out = []
        n = 1
        while n in by_height:
            out.append(statistics.geometric_mean(by_height[n]))
            n += 1
        return tuple(out)

    def _header(self, thickness: float) -> list[str]:
        lines = [
            f"Material profile fitted by stackcad calibrate fit ({thickness:g} mm sheets).",
            "S_(n+1) = S_n ** (a*t + b); a weld at height n runs at S_1 ** ((a*t + b) ** (n + depth - 1)).",
            "",
        ]
        lines += self.summary().splitlines()
        return lines


# ----------------------------------------------------------------------------------------
# the fit


# ----------------------------------------------------------------------------------------
# shared helpers


def figure_bytes(fig: "Figure", suffix: str) -> bytes:
    """``fig`` rendered (Agg) in the format of a file suffix such as ``.png``."""
    fmt = suffix.lstrip(".").lower() or "png"
    if fmt not in ("png", "svg", "pdf"):
        raise CalibrationError(f"cannot write a plot as .{fmt}: give a .png, .svg or .pdf file")
    buf = io.BytesIO()
    fig.savefig(buf, format=fmt, dpi=120, metadata={"Software": None} if fmt == "png" else {"Creator": None})
    return buf.getvalue()


def write_atomic(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file beside it: the file is whole or absent."""
    write_all({Path(path): data})


def write_all(files: dict[Path, bytes]) -> None:
    """Write several files all at once or not at all (as far as a file system allows).

    Every file is first written to a temporary name beside its target; only when all are
    on disk are they renamed into place, so a failure leaves no partial output.
    """
    pending: list[tuple[str, Path]] = []
    try:
        for path, data in files.items():
            path = Path(path)
            path.parent.mkdir(parents=True, exist_ok=True)
            fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
            pending.append((tmp, path))
            with os.fdopen(fd, "wb") as f:
                f.write(data)
        for tmp, path in pending:
            os.replace(tmp, path)
    finally:
        for tmp, _ in pending:
            Path(tmp).unlink(missing_ok=True)


def _signed(percent: float) -> str:
    """``+1.2`` / ``-0.4``; never ``-0.0``."""
    return f"{0.0 if abs(percent) < 0.05 else percent:+.1f}"


def s1_name(thickness: float) -> str:
    return f"s1[{thickness:g}]"


def listed(values) -> str:
    values = list(values)
    text = ", ".join(f"{v:g}" if isinstance(v, float) else str(v) for v in values[:8])
    return text + (", ..." if len(values) > 8 else "")


def figure(fit: CalibrationFit) -> "Figure":
    """The paper's Figure 15, speed against height per thickness (measured points, fitted curve) over the residuals."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.ticker import FuncFormatter

    # a bare Figure on the Agg canvas, never pyplot: no display needed, a notebook's backend untouched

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


__all__ = ["CalibrationFit", "Residual", "nearest_material"]


def nearest_material(thickness: float) -> "Material":
    """The shipped material profile whose thickness is nearest ``thickness`` (thinner on a tie)."""
    from ..machine.profiles import load_material, materials

    shipped = [load_material(name) for name in materials()]
    return min(shipped, key=lambda m: (abs(m.thickness - thickness), m.thickness))


def heights_text(heights: Sequence[int]) -> str:
    """``1-6`` for a run without gaps, else a list."""
    run = len(heights) > 2 and list(heights) == list(range(heights[0], heights[-1] + 1))
    return f"{heights[0]}-{heights[-1]}" if run else listed(heights)
