"""Unit conversions to controllers' own units, and the one way numbers are written.

Each conversion is exact arithmetic followed by one rounding, done here so that every
writer and the settings table agree on the value the machine will really run. Pens arrive
already on the machine's steps (stackcad.job.pens.deliver), so the rounding gives back
the pen's own speed and power.
"""

from __future__ import annotations

import math

MM_PER_INCH = 25.4


def num(value: float, places: int = 4) -> str:
    """A number as short fixed-point text: ``1.5``, ``12``, never ``-0`` or ``1e-05``.

    Fixed places make files byte-identical across platforms and runs.
    """
    text = f"{value:.{places}f}".rstrip("0").rstrip(".")
    return "0" if text in ("-0", "") else text


def speed_percent(speed: float, max_speed: float) -> float:
    """mm/s as a percentage of the machine's 100 % speed."""
    return 100.0 * speed / max_speed


def per_mille(percent: float) -> int:
    """A percentage in tenths of a percent, 0..1000 (ULS ``PenPowers``/``PenSpeedsCips``).

    Rounded to the nearest step, at least 1 so a slow pen never becomes "speed 0".
    """
    return max(1, min(1000, round(percent * 10.0)))


def mm_per_min(speed: float) -> float:
    """mm/s to mm/min (G-code ``F``)."""
    return speed * 60.0


def mils(mm: float) -> int:
    """mm to whole mils (1/1000 inch), rounded to the nearest (ULS ``PenZDisp``)."""
    return round(mm / MM_PER_INCH * 1000.0)


def s_value(power: float, s_max: int) -> int:
    """Power in percent to a G-code ``S`` word on a 0..``s_max`` scale, rounded to the nearest."""
    return round(power / 100.0 * s_max)


def effective_speed(speed: float, max_speed: float) -> float:
    """The mm/s a percent-speed controller really runs for a requested ``speed``."""
    return per_mille(speed_percent(speed, max_speed)) / 1000.0 * max_speed


def relative_error(actual: float, wanted: float) -> float:
    """``|actual - wanted| / wanted``."""
    return math.fabs(actual - wanted) / wanted
