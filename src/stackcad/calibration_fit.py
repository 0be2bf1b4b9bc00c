"""Fitting the speed model to calibration measurements (least squares, in log space).

The model is stackcad's own (:mod:`stackcad.speed`, the code ``compile`` runs): a weld at
height ``n`` cuts through ``n`` equal sheets of thickness ``t`` and ``f`` (the weld depth,
30 %) of the next, so for equal sheets the recursion ``S_{n+1} = S_n ** (a*t + b)`` gives

    ln S = ln S_1(t) * e(t) ** (n + f - 1),        e(t) = a*t + b.

``S_1`` is the single-sheet speed of one thickness, so every measured thickness has its
own ``S_1``; ``a`` and ``b`` are shared. With one thickness only ``e(t)`` is determined
(``a`` and ``b`` are not separable): the fit then keeps ``a`` from the base profile and
fits ``b`` (that is, the exponent ``e = a*t + b``), and says so.

Residuals are ``ln(measured) - ln(model)``: relative errors in speed, which is how both
measurement scatter and the pattern's ladder steps (ratios) behave. Taking logs once more,
``ln ln S = ln ln S_1 + (n + f - 1) ln e`` is a straight line per thickness, which gives
the starting point; ``scipy.optimize.least_squares`` (trust region, analytic Jacobian)
then fits the log residuals. Uncertainties come from the Jacobian at the solution,
``cov = s^2 (J^T J)^-1`` with ``s^2`` the residual variance, as ``curve_fit`` computes it.
"""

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

from .calibration_data import CalibrationError, Measurements, MeasurementsLike, as_measurements
from .speed import SpeedModel, exponent, uniform_log_speed, uniform_speed

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from .profiles import Material

MIN_HEIGHTS = 2
"""Distinct heights each thickness needs: one height cannot tell ``S_1`` from the exponent."""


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
        out = {_s1_name(t): v for t, v in self.s1.items()}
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
        """Weld speed (mm/s) at ``height`` sheets of ``thickness`` mm, from stackcad.speed.

        ``s1`` defaults to the fitted ``S_1`` of that thickness (it must be a measured one).
        """
        return float(uniform_speed(height + self.weld_depth, thickness, self._s1(thickness, s1), self.a, self.b))

    def speed_model(self, thickness: float | None = None, weld_speeds: Sequence[float] = ()) -> SpeedModel:
        """The :class:`~stackcad.speed.SpeedModel` a profile of ``thickness`` mm gets.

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
            f"(thicknesses {_list(self.s1)} mm, weld depth {self.weld_depth:g}): "
            f"s1 = {self.s1[t]:.4g} +- {err[_s1_name(t)]:.2g} mm/s, {a_text}, "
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
        from .profiles.writer import material_toml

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
        from .calibration_plot import figure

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
            f"Fit of {len(self.residuals)} measurements from {ms.source}: thickness {_list(self.s1)} mm, "
            f"heights {_heights(heights)}, weld depth {self.weld_depth:g} of the next sheet",
        ]
        rows = [(_s1_name(t), f"{v:.4g}", f"+- {err[_s1_name(t)]:.2g}", "mm/s") for t, v in self.s1.items()]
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
                f"the data holds {_list(self.s1)} mm sheets: say which thickness the profile is for "
                f"(thickness=..., or --thickness on the command line)"
            )
        for t in self.s1:
            if math.isclose(t, float(thickness), rel_tol=1e-9, abs_tol=1e-9):
                return t
        raise CalibrationError(
            f"no measurements at {float(thickness):g} mm, so no S_1 for it: the data holds {_list(self.s1)} mm"
        )

    def _s1(self, thickness: float, s1: float | None) -> float:
        return float(s1) if s1 is not None else self.s1[self._thickness(thickness)]

    def _base_for(self, thickness: float, base) -> "Material":
        from .profiles import as_material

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


def fit(
    data: MeasurementsLike,
    *,
    base: "Material | str | Path | None" = None,
    weld_depth: float | None = None,
    fit_a: bool | None = None,
    max_evaluations: int | None = None,
) -> CalibrationFit:
    """Fit ``S_1`` (per thickness), ``a`` and ``b`` to measured weld speeds.

    Args:
        data: a measurement CSV path (see :mod:`stackcad.calibration_data`), or rows.
        base: the profile whose weld depth the model uses (and whose ``a`` is kept when
            ``a`` is not fitted). Defaults to the shipped acrylic profile nearest to the
            data's median thickness.
        weld_depth: share of the next sheet a weld cuts into. Defaults to the base's (0.3).
        fit_a: fit ``a`` (needs two thicknesses or more) or keep the base's. Defaults to
            fitting it whenever the data holds two thicknesses.
        max_evaluations: stop the optimiser after this many model evaluations (a fit
            stopped early did not converge and raises). Defaults to scipy's limit.

    Returns:
        The :class:`CalibrationFit`.

    Raises:
        MeasurementError: a malformed measurement file (the message names the line).
        CalibrationError: too few measurements for the parameters, a thickness measured at
            one height only, one thickness with ``fit_a=True``, a fit that does not
            converge, or fitted parameters that do not make speed fall with height.
    """
    from scipy.optimize import least_squares

    from .profiles import as_material

    ms = as_measurements(data)
    thicknesses = ms.thicknesses
    base_given = base is not None
    base_m = as_material(base) if base_given else nearest_material(statistics.median(m.thickness for m in ms))
    depth = base_m.weld_depth if weld_depth is None else float(weld_depth)
    if not 0.0 <= depth < 1.0:
        raise CalibrationError(f"weld depth must lie in [0, 1), got {depth:g}")
    notes: list[str] = []
    if ms.skipped:
        notes.append(f"{len(ms.skipped)} row(s) without a speed skipped (lines {_list(ms.skipped)})")
    if fit_a is None:
        fit_a = len(thicknesses) >= 2
    if fit_a and len(thicknesses) < 2:
        raise CalibrationError(
            f"{ms.source}: every measurement is of {thicknesses[0]:g} mm sheets, so a and b cannot be separated "
            f"(only the exponent a*t + b at {thicknesses[0]:g} mm is determined): measure a second thickness, "
            f"or keep a from the base profile (fit_a=False; --keep-a) and fit b alone"
        )
    if not fit_a:
        notes.append(
            f"a = {base_m.speed.a:g} per mm kept from {base_m.name}"
            + (": one thickness determines only the exponent a*t + b, so b was fitted" if len(thicknesses) < 2 else "")
        )
    names = tuple(_s1_name(t) for t in thicknesses) + (("a",) if fit_a else ()) + ("b",)
    if len(ms) < len(names):
        raise CalibrationError(
            f"{ms.source}: {len(ms)} measurements (lines {_list([m.line for m in ms])}) cannot determine "
            f"{len(names)} parameters ({', '.join(names)}): measure at least {len(names)} points, "
            f"at two heights or more per thickness"
        )
    _check_heights(ms)
    # the data as arrays; group index per row
    t = np.array([m.thickness for m in ms])
    q = np.array([m.height + depth - 1.0 for m in ms])  # the closed form's power of e
    y = np.log([m.speed for m in ms])
    group = np.array([thicknesses.index(m.thickness) for m in ms])
    n_s1 = len(thicknesses)
    a_kept = base_m.speed.a

    def unpack(x: np.ndarray) -> tuple[np.ndarray, float, float]:
        a = x[n_s1] if fit_a else a_kept
        return x[:n_s1], a, x[-1]

    def model(x: np.ndarray) -> np.ndarray:
        log_s1, a, b = unpack(x)
        # stackcad.speed's own closed form: the same code compile evaluates
        return uniform_log_speed(q + 1.0, t, log_s1[group], a, b)

    def residuals(x: np.ndarray) -> np.ndarray:
        with np.errstate(invalid="ignore", over="ignore"):
            r = y - model(x)
        return np.where(np.isfinite(r), r, 1e6)

    def jacobian(x: np.ndarray) -> np.ndarray:
        log_s1, a, b = unpack(x)
        e = np.maximum(exponent(t, a, b), 1e-12)
        L = log_s1[group]
        jac = np.zeros((len(y), len(x)))
        jac[np.arange(len(y)), group] = -(e**q)
        de = -L * q * e ** (q - 1.0)  # d residual / d e
        if fit_a:
            jac[:, n_s1] = de * t
        jac[:, -1] = de
        return jac

    x0 = _start(ms, thicknesses, q, y, group, fit_a, a_kept)
    lower = np.full(len(x0), -np.inf)
    lower[:n_s1] = 1e-9  # ln S_1 > 0: S_1 above the recursion's fixed point, 1 mm/s
    try:
        res = least_squares(
            residuals, x0, jac=jacobian, bounds=(lower, np.inf), method="trf", x_scale="jac",
            max_nfev=max_evaluations,
        )
    except ValueError as exc:  # an infeasible start or bad arguments: say so rather than crash
        raise CalibrationError(f"the fit could not start: {exc}") from None
    if not res.success or not np.all(np.isfinite(res.x)):
        raise CalibrationError(
            f"the fit did not converge after {res.nfev} model evaluations ({res.message}); nothing was written: "
            f"check the measurements for a wrong height or speed (see docs/calibration.md)"
        )
    log_s1, a, b = unpack(res.x)
    for th in thicknesses:
        e = float(exponent(th, a, b))
        if not 0.0 < e < 1.0:
            lines = _list([m.line for m in ms.at(th)])
            raise CalibrationError(
                f"the fitted exponent a*t + b is {e:.3f} at {th:g} mm: speeds must fall with height, so it must lie "
                f"in (0, 1); check the heights and speeds at {th:g} mm (lines {lines})"
            )
    cov_internal = _covariance(res.jac, res.fun, names)
    # to the parameters' own units: d s1 / d ln s1 = s1
    scale = np.concatenate((np.exp(log_s1), np.ones(len(names) - n_s1)))
    cov = cov_internal * np.outer(scale, scale)
    dof = len(y) - len(names)
    if dof == 0:
        notes.append("as many measurements as parameters: the fit passes through every point and the errors are unknown")
    err = dict(zip(names, np.sqrt(np.diag(cov))))
    if fit_a and np.isfinite(err["a"]) and err["a"] > abs(a):
        notes.append(
            f"a = {a:.3g} +- {err['a']:.2g} per mm is hardly determined: measure thicknesses further apart "
            f"(now {_list(thicknesses)} mm)"
        )
    predicted = np.exp(model(res.x))
    table = tuple(
        Residual(m.line, m.thickness, m.height, m.speed, float(p)) for m, p in zip(ms, predicted)
    )
    return CalibrationFit(
        measurements=ms,
        s1={th: float(np.exp(v)) for th, v in zip(thicknesses, log_s1)},
        a=float(a),
        b=float(b),
        a_fitted=fit_a,
        weld_depth=depth,
        base=base_m,
        names=names,
        covariance=cov,
        residuals=table,
        dof=dof,
        evaluations=int(res.nfev),
        warnings=tuple(notes),
        base_given=base_given,
    )


def _check_heights(ms: Measurements) -> None:
    """Each thickness needs two distinct heights: one height cannot tell S_1 from the exponent."""
    for th in ms.thicknesses:
        rows = ms.at(th)
        heights = sorted({m.height for m in rows})
        if len(heights) < MIN_HEIGHTS:
            raise CalibrationError(
                f"{ms.source}: the {th:g} mm measurements (lines {_list([m.line for m in rows])}) are all at height "
                f"{heights[0]}: S_1 and the exponent of a thickness need at least {MIN_HEIGHTS} heights; "
                f"add the other squares of the pattern"
            )


def _start(ms, thicknesses, q, y, group, fit_a: bool, a_kept: float) -> np.ndarray:
    """Starting point from the double-log line ``ln ln S = ln ln S_1 + q ln e`` per thickness."""
    log_s1, exps = [], []
    for j in range(len(thicknesses)):
        sel = group == j
        slope, intercept = np.polyfit(q[sel], np.log(y[sel]), 1)
        log_s1.append(float(np.exp(intercept)))
        exps.append(float(np.clip(np.exp(slope), 0.05, 0.995)))
    th = np.array(thicknesses)
    if fit_a:
        a0, b0 = np.polyfit(th, exps, 1)
        return np.array([*log_s1, a0, b0])
    return np.array([*log_s1, float(np.mean(np.array(exps) - a_kept * th))])


def _covariance(jac: np.ndarray, fun: np.ndarray, names: Sequence[str]) -> np.ndarray:
    """``s^2 (J^T J)^-1`` by SVD; refuses parameters the data cannot separate."""
    _, sv, vt = np.linalg.svd(jac, full_matrices=False)
    tol = np.finfo(float).eps * max(jac.shape) * sv[0]
    if sv[-1] <= tol:
        worst = names[int(np.argmax(np.abs(vt[-1])))]
        raise CalibrationError(
            f"the measurements cannot separate the parameters ({worst} is not determined): "
            f"measure more heights per thickness, or thicknesses further apart"
        )
    dof = len(fun) - len(names)
    s2 = float(fun @ fun) / dof if dof > 0 else math.nan
    return (vt.T / sv**2) @ vt * s2


# ----------------------------------------------------------------------------------------
# shared helpers


def nearest_material(thickness: float) -> "Material":
    """The shipped material profile whose thickness is nearest ``thickness`` (thinner on a tie)."""
    from .profiles import load_material, materials

    shipped = [load_material(name) for name in materials()]
    return min(shipped, key=lambda m: (abs(m.thickness - thickness), m.thickness))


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


def _s1_name(thickness: float) -> str:
    return f"s1[{thickness:g}]"


def _heights(heights: Sequence[int]) -> str:
    """``1-6`` for a run without gaps, else a list."""
    run = len(heights) > 2 and list(heights) == list(range(heights[0], heights[-1] + 1))
    return f"{heights[0]}-{heights[-1]}" if run else _list(heights)


def _list(values) -> str:
    values = list(values)
    text = ", ".join(f"{v:g}" if isinstance(v, float) else str(v) for v in values[:8])
    return text + (", ..." if len(values) > 8 else "")


__all__ = ["CalibrationFit", "Residual", "fit", "nearest_material"]
