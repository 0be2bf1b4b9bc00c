"""Every numeric parameter of every master in the catalogue refuses bad numbers (issue 26 item
6, issue 27 item 5): NaN, infinities and strings always, zero and negatives unless they mean
something (an angle, "none"), each with a StackError naming the parameter, before any geometry
is built. The sweep walks ``catalogue()`` and the signatures, so a new master is covered
without more code. The counts (teeth, beams) have maxima that build in seconds."""

from __future__ import annotations

import inspect
import math
import numbers

import pytest
from stackcad.masters import base
from stackcad.masters.catalogue import catalogue

from stackcad import Stack, StackError

BAD = {"nan": math.nan, "inf": math.inf, "-inf": -math.inf, "negative": -3, "zero": 0, "string": "3"}
NEVER = ("nan", "inf", "-inf", "string")
"""Values no number parameter takes; zero and negatives may mean something (an angle, none)."""
AT = (100.0, 100.0)


class Checked(Exception):
    """The master got through its parameter checks to laying out its parts."""


def _numeric(p: inspect.Parameter) -> bool:
    if isinstance(p.default, numbers.Real) and not isinstance(p.default, bool):
        return True
    if isinstance(p.default, tuple) and p.default and all(isinstance(v, numbers.Real) for v in p.default):
        return True
    text = str(p.annotation)
    return p.default is None and ("float" in text or "int" in text) and "Sheets" not in text


def _sweep(m):
    """(parameter, slot, bad) for every number of master ``m``: slot 0/1 of a point or pair."""
    for p in inspect.signature(m.function).parameters.values():
        if p.name in ("stack", "name") or not (p.name == "at" or _numeric(p)):
            continue
        for slot in [0, 1] if p.name == "at" or isinstance(p.default, tuple) else [None]:
            for bad in BAD:
                yield p, slot, bad


def _value(p: inspect.Parameter, slot, bad):
    if slot is None:
        return BAD[bad]
    given = list(AT if p.name == "at" else p.default)
    given[slot] = BAD[bad]
    return tuple(given)


def plate() -> Stack:
    """Five sheets over a base plate in sheet 0, for a master to be fixed to."""
    from build123d import Pos, Rectangle

    stack = Stack(sheets=5, thickness=3.0, size=(200, 200))
    stack.extrude(Pos(100, 100) * Rectangle(190, 190), sheets=0, name="base")
    return stack


@pytest.fixture
def checked_only(monkeypatch):
    """Stop every master where its parts are laid out: no geometry is built past the checks."""

    def stop(self, *args, **kwargs):
        raise Checked(args[1] if len(args) > 1 else "")

    monkeypatch.setattr(base.Layout, "__init__", stop)


@pytest.mark.parametrize("master", catalogue(), ids=lambda m: m.name)
def test_every_number_parameter_refuses_bad_numbers(checked_only, master):
    stack = plate()
    wrong = []
    for param, slot, bad in _sweep(master):
        kwargs = {param.name: _value(param, slot, bad)}
        at = kwargs.pop("at", AT)
        shown = f"{param.name}{'' if slot is None else f'[{slot}]'}={bad}"
        try:
            master.function(stack, at, **kwargs)
        except Checked:
            if bad in NEVER:
                wrong.append(f"{shown}: taken")
            continue
        except StackError as e:  # a value that is fine may still fail to fit the stack (PlacementError)
            if (bad in NEVER or isinstance(e, base.ParameterError)) and not (
                param.name in str(e) and str(e).startswith(f"{master.name}: ")
            ):
                wrong.append(f"{shown}: {e}")
        else:
            wrong.append(f"{shown}: no error")
        assert [p.name for p in stack.parts] == ["base"], shown  # refused before a part was added
    assert not wrong, wrong


def test_the_sweep_covers_every_master_and_its_counts():
    cases = {(m.name, p.name) for m in catalogue() for p, _, _ in _sweep(m)}
    assert {m for m, _ in cases} == {m.name for m in catalogue()}
    for counted in (("spur_gear", "teeth"), ("gear_pair", "teeth"), ("rack_and_pinion", "rack_teeth"),
                    ("ratchet_and_pawl", "teeth"), ("flexure_spring", "beams"), ("spur_gear", "module"),
                    ("axle_with_cover", "at"), ("gear_pair", "bores")):
        assert counted in cases, counted


MAXIMA = [  # (master, parameter, the largest count it takes, how a value is given)
    ("spur_gear", "teeth", 120, lambda v: v),
    ("gear_pair", "teeth", 120, lambda v: (v, 12)),
    ("rack_and_pinion", "teeth", 120, lambda v: v),
    ("rack_and_pinion", "rack_teeth", 60, lambda v: v),
    ("ratchet_and_pawl", "teeth", 200, lambda v: v),
    ("flexure_spring", "beams", 100, lambda v: v),
]


@pytest.mark.parametrize(("name", "param", "most", "given"), MAXIMA, ids=lambda x: x if isinstance(x, str) else None)
def test_counts_have_maxima(checked_only, name, param, most, given):
    master = next(m for m in catalogue() if m.name == name)
    with pytest.raises(Checked):
        master.function(plate(), AT, **{param: given(most)})
    for over in (most + 1, 100_000):
        with pytest.raises(base.ParameterError, match=rf"^{name}: {param} must be a whole number from \d+ to {most}, "
                                                       rf"got {over}: make {param} smaller"):
            master.function(plate(), AT, **{param: given(over)})


def test_a_gear_at_its_maximum_builds_in_seconds():
    """The largest gear builds (the reason for the maximum: from about 180 teeth bd_warehouse fails)."""
    from stackcad.masters.gears import MAX_TEETH, GearPlan

    plan = GearPlan(1.0, MAX_TEETH)
    assert plan.face.area > 0


def test_the_command_line_refuses_a_count_over_its_maximum(tmp_path):
    from click.testing import CliRunner

    from stackcad.cli import main

    result = CliRunner().invoke(main, ["masters", "show", "spur_gear", "-o", str(tmp_path / "g.svg"), "-p", "teeth=100000"])
    assert result.exit_code == 2, result.output
    assert "spur_gear: teeth must be a whole number from 6 to 120, got 100000" in result.output
    assert "internal error" not in result.output
    assert not (tmp_path / "g.svg").exists()
