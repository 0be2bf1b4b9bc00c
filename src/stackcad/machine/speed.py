"""The speed model: how fast the laser may move to cut or weld through a stack.

docs/process.md ("Settings (speed model)") and the paper fix the power at 100 % and set the
depth by speed alone, with the recursion

    S_{n+1} = S_n ** (a * t + b)

where ``S_1`` is the speed (mm/s) that cuts one sheet, ``S_n`` the speed that cuts ``n``
sheets from the top down, and ``t`` the thickness (mm) of sheet ``n+1``, the next one
down. Taking logarithms, ``ln S_{n+1} = e(t) * ln S_n`` with ``e(t) = a*t + b``: each
further sheet multiplies ``ln S`` by its exponent. So

    ln S_n = ln S_1 * prod_{i=2..n} e(t_i)

which is what every function here evaluates, vectorised with numpy. For a stack of equal
sheets that is the closed form ``S_n = S_1 ** (e(t) ** (n - 1))``, valid for fractional
``n`` too; :func:`uniform_speed` evaluates it with broadcasting, which is what a
least-squares fit of ``s1, a, b`` needs (the calibration code uses these same functions).

Welds go through ``n`` sheets and a fraction ``f`` (30 %) of the next. The recursion only
defines whole sheets; we interpolate in the recursion's own terms, applying the next
sheet's exponent ``f`` times: ``ln S = ln S_n * e(t_{n+1}) ** f``. For equal sheets this is
exactly the closed form at ``n + f``, so welds and cuts lie on one smooth curve. When a
material profile holds measured weld speeds (the paper's calibration squares, 1..6 sheets
high), those win over the model for the heights they cover.

The recursion is not unit-free: with exponents below 1 it converges to 1 mm/s, whatever
the material, so ``S_1`` must be above 1 mm/s and the parameters only make sense in mm/s.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray


def exponent(t: ArrayLike, a: ArrayLike, b: ArrayLike) -> NDArray[np.float64]:
    """The recursion's exponent ``a*t + b`` for a sheet of thickness ``t`` (mm)."""
    return np.asarray(a, dtype=float) * np.asarray(t, dtype=float) + np.asarray(b, dtype=float)


def cut_speeds(thicknesses: Sequence[float], s1: float, a: float, b: float) -> NDArray[np.float64]:
    """Speeds (mm/s) that cut through the top 1, 2, .., n sheets.

    Args:
        thicknesses: sheet thicknesses in mm, **top sheet first**, going down.
        s1: speed that cuts the top sheet alone.
        a, b: the recursion's parameters (``a`` per mm).

    Returns:
        An array of ``len(thicknesses)`` speeds, falling with depth.
    """
    t = np.asarray(thicknesses, dtype=float)
    if t.ndim != 1 or t.size == 0:
        raise ValueError("thicknesses must be a non-empty list, top sheet first")
    # ln S_n = ln S_1 * cumulative product of the exponents of sheets 2..n.
    factors = np.concatenate(([1.0], np.cumprod(exponent(t[1:], a, b))))
    return np.exp(np.log(s1) * factors)


def speed_through(
    thicknesses: Sequence[float],
    s1: float,
    a: float,
    b: float,
    below: float | None = None,
    fraction: float = 0.0,
) -> float:
    """Speed (mm/s) that cuts through all ``thicknesses`` and ``fraction`` of a sheet ``below``.

    Args:
        thicknesses: the sheets cut through, top first.
        s1, a, b: the speed model.
        below: thickness of the next sheet down, which is cut into by ``fraction``.
        fraction: share of ``below`` cut into (a weld's 30 %); 0 for a plain cut.
    """
    log_s = float(np.log(cut_speeds(thicknesses, s1, a, b)[-1]))
    if fraction:
        if below is None:
            raise ValueError("a partial sheet needs the thickness of the sheet below")
        log_s *= float(exponent(below, a, b)) ** fraction
    return float(np.exp(log_s))


def uniform_speed(
    n: ArrayLike, t: ArrayLike, s1: ArrayLike, a: ArrayLike, b: ArrayLike
) -> NDArray[np.float64]:
    """Closed form for ``n`` equal sheets of thickness ``t``: ``s1 ** ((a*t + b) ** (n - 1))``.

    All arguments broadcast; ``n`` may be fractional (``n + 0.3`` is a weld through ``n``
    sheets). This is the model a calibration fit evaluates (through
    :func:`uniform_log_speed`).
    """
    return np.exp(uniform_log_speed(n, t, np.log(np.asarray(s1, dtype=float)), a, b))


def uniform_log_speed(
    n: ArrayLike, t: ArrayLike, log_s1: ArrayLike, a: ArrayLike, b: ArrayLike
) -> NDArray[np.float64]:
    """``ln`` of :func:`uniform_speed`, from ``ln S_1``: ``ln S_1 * (a*t + b) ** (n - 1)``.

    The calibration fit works in log space (a residual in ``ln S`` is a relative error in
    speed, which is how ladder steps and measurement noise behave), so it evaluates this
    directly. Broadcasts like :func:`uniform_speed`.
    """
    e = exponent(t, a, b)
    return np.asarray(log_s1, dtype=float) * e ** (np.asarray(n, dtype=float) - 1.0)


@dataclass(frozen=True)
class SpeedModel:
    """The speed model of one material: the recursion plus optional measured weld speeds.

    Attributes:
        s1: speed (mm/s) that cuts one sheet of the material's nominal thickness.
        a: exponent slope, per mm of the next sheet's thickness.
        b: exponent intercept.
        thickness: the nominal sheet thickness (mm) the numbers were measured on.
        weld_speeds: measured weld speeds (mm/s) through 1, 2, ... sheets above the
            welded interface; empty when not calibrated.
        tolerance: how far (as a fraction) a sheet may differ from ``thickness`` and
            still use ``weld_speeds`` (sheet stock varies about +-10 %).
    """

    s1: float
    a: float
    b: float
    thickness: float
    weld_speeds: tuple[float, ...] = ()
    tolerance: float = 0.1

    def __post_init__(self) -> None:
        if not self.s1 > 1.0:
            raise ValueError(f"s1 must be above 1 mm/s (the recursion's fixed point), got {self.s1}")
        e = float(exponent(self.thickness, self.a, self.b))
        if not 0.0 < e < 1.0:
            raise ValueError(
                f"a*t + b must lie in (0, 1) so speed falls with depth; got {e:.3f} at t = {self.thickness} mm"
            )
        if any(not v > 0 for v in self.weld_speeds):
            raise ValueError("weld speeds must be positive")

    def s1_for(self, top: float) -> float:
        """The single-sheet speed for a top sheet ``top`` mm thick: the depth a CO2 laser cuts
        follows the energy per mm, so speed x depth stays (a 2.8 mm sheet on a 3 mm profile
        is cut 3/2.8 faster, not with 7 % too much energy)."""
        return self.s1 * self.thickness / top

    def cut(self, thicknesses: Sequence[float]) -> float:
        """Speed (mm/s) that cuts through ``thicknesses`` (top first)."""
        return speed_through(thicknesses, self.s1_for(thicknesses[0]), self.a, self.b)

    def weld(self, thicknesses: Sequence[float], below: float, depth: float = 0.3) -> float:
        """Speed (mm/s) that cuts through ``thicknesses`` (top first) and ``depth`` of ``below``.

        A measured weld speed for ``len(thicknesses)`` sheets is used when every sheet
        involved is within ``tolerance`` of the nominal thickness; otherwise the model.
        """
        n = len(thicknesses)
        nominal = all(abs(t - self.thickness) <= self.tolerance * self.thickness for t in (*thicknesses, below))
        if n <= len(self.weld_speeds) and nominal:
            return self.weld_speeds[n - 1]
        return speed_through(thicknesses, self.s1_for(thicknesses[0]), self.a, self.b, below=below, fraction=depth)
