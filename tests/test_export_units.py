"""Unit conversions to controllers' units, and arcs recovered from polylines."""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st
from test_export_jobs import circle

from stackcad.export.arcs import MAX_SAGITTA, Arc, Line, segments
from stackcad.export.units import effective_speed, mils, mm_per_min, num, per_mille, s_value, speed_percent


# -- conversions, against values worked out by hand -----------------------------
def test_speed_to_percent_of_max_and_mm_per_min():
    assert speed_percent(8.2273, 2032) == pytest.approx(0.404887, abs=1e-6)  # 8.2273 / 2032 x 100
    assert per_mille(speed_percent(8.2273, 2032)) == 4  # the .las tenths of a percent
    assert per_mille(speed_percent(28.3, 2032)) == 14  # 1.3927 % -> 13.9 -> 14
    assert effective_speed(28.3, 2032) == pytest.approx(28.448)  # 14 / 1000 x 2032
    assert mm_per_min(8.2273) == pytest.approx(493.638)
    assert mm_per_min(40) == 2400


def test_per_mille_is_bounded():
    assert per_mille(100) == 1000 and per_mille(150) == 1000
    assert per_mille(0.01) == 1  # never "speed 0"


def test_mm_to_mils():
    assert mils(3.0) == 118  # 3 / 0.0254 = 118.11
    assert mils(9.0) == 354  # 354.33
    assert mils(12.0) == 472  # 472.44
    assert mils(-3.0) == -118


def test_power_to_s_range():
    assert s_value(100, 1000) == 1000
    assert s_value(60, 1000) == 600
    assert s_value(60, 255) == 153  # 153.0
    assert s_value(30, 255) == 76  # 76.5 rounds to the even 76
    assert per_mille(100.0) == 1000 and per_mille(62.5) == 625


def test_numbers_are_short_and_stable():
    assert [num(1.5), num(12.0), num(-0.00001), num(0.0254), num(1 / 3)] == ["1.5", "12", "0", "0.0254", "0.3333"]
    assert num(2.0 / 3.0, 2) == "0.67"


# -- arcs ------------------------------------------------------------------------
def test_a_discretised_circle_is_one_full_arc():
    (arc,) = segments(circle(30, 30, 10, 64), closed=True)
    assert isinstance(arc, Arc)
    assert arc.sweep == pytest.approx(2 * math.pi) and arc.radius == pytest.approx(10)
    assert arc.center == pytest.approx((30, 30))
    assert [abs(q.sweep) <= math.pi / 2 + 1e-12 for q in arc.quarters()] == [True] * 4


def test_polygons_stay_polygons():
    square = [(0, 0), (10, 0), (10, 10), (0, 10)]
    assert all(isinstance(s, Line) for s in segments(square, closed=True))
    hexagon = circle(0, 0, 5, 6)  # corners 0.67 mm off the circle: a hexagon, not a circle
    assert len(segments(hexagon, closed=True)) == 6


def test_lines_and_arcs_mixed():
    corner = [(10 + 2 * math.sin(a * math.pi / 16), 2 - 2 * math.cos(a * math.pi / 16)) for a in range(1, 9)]
    segs = segments([(0, 0), (10, 0), *corner, (12, 10)], closed=False)
    assert [type(s) for s in segs] == [Line, Arc, Line]
    assert segs[1].sweep == pytest.approx(math.pi / 2) and segs[1].radius == pytest.approx(2)
    clockwise = segments(list(reversed(circle(0, 0, 3, 40))), closed=True)
    assert clockwise[0].sweep == pytest.approx(-2 * math.pi)


def test_bulge_and_beziers():
    (arc,) = segments(circle(0, 0, 50, 400), closed=True)
    quarter = arc.quarters()[0]
    assert quarter.bulge == pytest.approx(math.tan(math.pi / 8))
    curves = arc.beziers(tolerance=1e-3)
    assert len(curves) > 4  # 90-degree cubics err by 2.7e-4 x r = 0.014 mm at r = 50
    for p0, c1, c2, p3 in curves:
        for t in (0.25, 0.5, 0.75):
            x = (1 - t) ** 3 * p0[0] + 3 * (1 - t) ** 2 * t * c1[0] + 3 * (1 - t) * t**2 * c2[0] + t**3 * p3[0]
            y = (1 - t) ** 3 * p0[1] + 3 * (1 - t) ** 2 * t * c1[1] + 3 * (1 - t) * t**2 * c2[1] + t**3 * p3[1]
            assert abs(math.hypot(x, y) - 50) <= 1e-3


@given(
    cx=st.floats(-100, 100),
    cy=st.floats(-100, 100),
    r=st.floats(1, 200),
    start=st.floats(0, 2 * math.pi),
    sweep=st.floats(0.3, 6.0),
    ccw=st.booleans(),
)
def test_sampled_arcs_come_back_exact(cx, cy, r, start, sweep, ccw):
    sign = 1 if ccw else -1
    step = 2 * math.acos(1 - MAX_SAGITTA / 2 / r)  # chords well within the sagitta limit
    n = max(4, math.ceil(sweep / step) + 1)
    pts = [(cx + r * math.cos(start + sign * sweep * i / (n - 1)), cy + r * math.sin(start + sign * sweep * i / (n - 1))) for i in range(n)]
    (arc,) = segments(pts, closed=False)
    assert arc.sweep == pytest.approx(sign * sweep, abs=1e-6)
    assert arc.radius == pytest.approx(r, abs=1e-3) and arc.end == pts[-1]
