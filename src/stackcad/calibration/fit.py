"""Fitting the speed model to calibration measurements (least squares, in log space).

The model is stackcad's own (:mod:`stackcad.machine.speed`, the code ``compile`` runs): a weld at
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

import math
import statistics
from pathlib import Path
from typing import TYPE_CHECKING, Sequence

import numpy as np

from ..machine.speed import exponent, uniform_log_speed
from .data import CalibrationError, Measurements, MeasurementsLike, as_measurements
from .result import CalibrationFit, Residual, listed, nearest_material, s1_name

if TYPE_CHECKING:

    from ..machine.profiles import Material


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
        data: a measurement CSV path (see :mod:`stackcad.calibration.data`), or rows.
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

    from ..machine.profiles import as_material

    ms = as_measurements(data)
    thicknesses = ms.thicknesses
    base_given = base is not None
    base_m = as_material(base) if base_given else nearest_material(statistics.median(m.thickness for m in ms))
    depth = base_m.weld_depth if weld_depth is None else float(weld_depth)
    if not 0.0 <= depth < 1.0:
        raise CalibrationError(f"weld depth must lie in [0, 1), got {depth:g}")
    notes: list[str] = []
    if ms.skipped:
        notes.append(f"{len(ms.skipped)} row(s) without a speed skipped (lines {listed(ms.skipped)})")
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
    names = tuple(s1_name(t) for t in thicknesses) + (("a",) if fit_a else ()) + ("b",)
    if len(ms) < len(names):
        raise CalibrationError(
            f"{ms.source}: {len(ms)} measurements (lines {listed([m.line for m in ms])}) cannot determine "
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
        # stackcad.machine.speed's own closed form: the same code compile evaluates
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
            lines = listed([m.line for m in ms.at(th)])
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
            f"(now {listed(thicknesses)} mm)"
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
                f"{ms.source}: the {th:g} mm measurements (lines {listed([m.line for m in rows])}) are all at height "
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


MIN_HEIGHTS = 2
"""Distinct heights each thickness needs: one height cannot tell ``S_1`` from the exponent."""


__all__ = ["fit", "MIN_HEIGHTS"]
