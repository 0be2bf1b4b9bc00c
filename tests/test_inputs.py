"""Every number is checked where it enters (issue 13, item 2): a real number (not a string or
a bool), finite, in range, or a StackError in one form, ``<where>: <what> must be <range>,
got <value>: <what to change>``. No input makes stackcad compute for minutes: a huge number
is refused, not computed."""

from __future__ import annotations

import math
import re
import time
from importlib import resources
from pathlib import Path

import pytest
from build123d import Circle, Pos, Rectangle, Sketch
from click.testing import CliRunner

from stackcad import Stack, StackError
from stackcad.errors import BodyError, PartError, ProfileError, SketchError, StackDefinitionError
from stackcad.machine.profiles import load_machine, load_material
from stackcad.masters import axle_with_cover, pin_joint, spur_gear
from stackcad.masters.base import MasterError

BAD = {"inf": math.inf, "-inf": -math.inf, "nan": math.nan, "zero": 0, "negative": -3, "huge": 1e12, "string": "3"}
QUICK = 5.0  # seconds: a refusal is immediate (with room for a loaded machine)


def refused(error, call, *fragments):
    """``call()`` raises ``error`` within QUICK seconds; its message holds every fragment."""
    t0 = time.perf_counter()
    with pytest.raises(error) as e:
        call()
    assert time.perf_counter() - t0 < QUICK
    for f in fragments:
        assert f in str(e.value), str(e.value)
    return str(e.value)


def one_form(msg: str) -> None:
    """``<where>: <what> must be <range>, got <value>: <what to change>``."""
    assert re.search(r"^[^:]+: .+ must be .+, got .+: \S", msg), msg


# -- Stack(...) ---------------------------------------------------------------------------
STACK_PARAMS = {  # parameter -> (kwargs for a value, what the message names, values that are fine)
    "sheets": (lambda v: dict(sheets=v), "sheets", ()),
    "thickness": (lambda v: dict(sheets=2, thickness=v), "the thickness of sheet 0", ()),
    "thickness[1]": (lambda v: dict(thickness=[3, v]), "the thickness of sheet 1", ()),
    "size[0]": (lambda v: dict(size=(v, 50)), "the work area's width", ()),
    "size[1]": (lambda v: dict(size=(100, v)), "the work area's height", ()),
    "tolerance": (lambda v: dict(tolerance=v), "tolerance", ()),
    "snap": (lambda v: dict(snap=v), "snap", ("zero",)),
}


@pytest.mark.parametrize("bad", BAD)
@pytest.mark.parametrize("param", STACK_PARAMS)
def test_stack_numbers(param, bad):
    kwargs, what, fine = STACK_PARAMS[param]
    if bad in fine:
        Stack(**kwargs(BAD[bad]))
        return
    if param == "thickness" and bad == "string":  # a string is no number, nor a list of them
        what = "thickness must be a finite positive number of mm, at most 100, or a list of them"
    msg = refused(StackDefinitionError, lambda: Stack(**kwargs(BAD[bad])), f"Stack: {what}")
    one_form(msg)
    assert re.search(r"(from|at most) [\d.e+-]+", msg), msg  # the allowed range


def test_the_issues_stacks():
    refused(StackDefinitionError, lambda: Stack(thickness=float("inf")), "got inf")  # hung in build123d
    refused(StackDefinitionError, lambda: Stack(thickness=[3, math.inf]), "sheet 1")  # wrote Infinity
    msg = refused(StackDefinitionError, lambda: Stack(thickness="12"), "got '12'")  # 2 sheets of 1 and 2 mm
    assert "thickness=[3, 3, 2]" in msg
    refused(StackDefinitionError, lambda: Stack(size=(math.nan, 50)), "got nan")
    refused(StackDefinitionError, lambda: Stack(size=(math.inf, 50)), "got inf")  # was "outside the inf x 50"
    refused(StackDefinitionError, lambda: Stack(thickness=[3, True]), "got True")
    refused(StackDefinitionError, lambda: Stack(size="ab"), "(width, height)")
    refused(StackDefinitionError, lambda: Stack(sheets=500), "give at most 100 sheets")
    refused(StackDefinitionError, lambda: Stack(name=""), "name must be a non-empty string")


def test_good_numbers_of_other_types_still_work():
    import numpy as np

    s = Stack(sheets=np.int64(2), thickness=[np.float64(3), 2], size=(np.float32(100), 60))
    assert s.thicknesses == [3.0, 2.0] and s.width == 100.0
    assert Stack(thickness=(x for x in (3, 3))).thicknesses == [3.0, 3.0]  # any iterable


# -- stack.extrude, stack.weld ------------------------------------------------------------
@pytest.fixture
def stack():
    s = Stack(sheets=3, thickness=3, size=(100, 50))
    s.extrude(Pos(50, 25) * Rectangle(40, 20), sheets=0, name="plate")
    s.extrude(Pos(50, 25) * Rectangle(10, 10), sheets=1, name="boss")
    return s


SHEETS = {**BAD, "pair with inf": (0, math.inf), "pair with nan": (0, math.nan), "pair of strings": ("0", "1"),
          "float": 1.0, "bool": True, "triple": (0, 1, 2)}


@pytest.mark.parametrize("bad", SHEETS)
def test_extrude_sheets(stack, bad):
    if bad == "zero":
        stack.extrude(Pos(10, 10) * Rectangle(4, 4), sheets=0, name="ok")
        return
    refused(PartError, lambda: stack.extrude(Pos(10, 10) * Rectangle(4, 4), sheets=SHEETS[bad], name="p"), "part 'p'", "sheets")
    assert [p.name for p in stack.parts] == ["plate", "boss"]


@pytest.mark.parametrize("bad", [*BAD, "bool"])
def test_weld_strength(stack, bad):
    value = True if bad == "bool" else BAD[bad]
    msg = refused(BodyError, lambda: stack.weld("plate", "boss", strength=value), "stack.weld: strength", "force in N")
    one_form(msg)


def test_weld_spiral_must_be_a_bool(stack):
    refused(BodyError, lambda: stack.weld("plate", "boss", spiral="yes"), "spiral must be True, False or None")


def test_an_empty_sketch_says_it_is_empty(stack):
    empty = Pos(10, 10) * Rectangle(4, 4) - Pos(10, 10) * Rectangle(6, 6)
    msg = refused(SketchError, lambda: stack.extrude(empty, sheets=0, name="void"), "part 'void'", "empty sketch", "no faces")
    assert "needs a Sketch or Face" not in msg
    refused(SketchError, lambda: stack.extrude(Sketch(), sheets=0), "empty sketch (a Sketch with no faces)")


def test_a_part_of_another_stack_is_named(stack):
    other = Stack(sheets=3, thickness=3, size=(100, 50))
    blade = other.extrude(Pos(20, 20) * Rectangle(4, 4), sheets=0, name="blade")
    msg = refused(BodyError, lambda: stack.loosen(blade), "'blade' is not a part of this stack")
    assert "another Stack" in msg
    refused(BodyError, lambda: stack.part(Pos(1, 1) * Circle(1)), "is not a part of this stack: add it first")


def test_the_name_must_be_a_string(stack):
    refused(PartError, lambda: stack.extrude(Pos(10, 10) * Rectangle(4, 4), sheets=0, name=3), "name must be a non-empty string")


# -- masters --------------------------------------------------------------------------------
@pytest.fixture
def host():
    s = Stack(sheets=3, thickness=3, size=(100, 60))
    s.extrude(Pos(50, 30) * Rectangle(60, 40), sheets=0, name="base")
    return s


MASTER_PARAMS = {  # (master, parameter) -> (kwargs, values that are fine or fail only at placement)
    ("axle_with_cover", "radius"): (lambda v: dict(radius=v), ()),
    ("axle_with_cover", "cover_size"): (lambda v: dict(cover_size=v), ()),
    ("axle_with_cover", "kerf"): (lambda v: dict(kerf=v), ()),
    ("axle_with_cover", "angle"): (lambda v: dict(angle=v), ("zero", "negative")),
    ("axle_with_cover", "sheets"): (lambda v: dict(sheets=v), ()),
    ("axle_with_cover", "at[0]"): (lambda v: dict(at=(v, 30)), ()),
    ("axle_with_cover", "at[1]"): (lambda v: dict(at=(50, v)), ()),
    ("pin_joint", "radius"): (lambda v: dict(radius=v), ()),
    ("pin_joint", "head_size"): (lambda v: dict(head_size=v), ()),
    ("spur_gear", "module"): (lambda v: dict(module=v), ()),
    ("spur_gear", "teeth"): (lambda v: dict(teeth=v), ()),
    ("spur_gear", "rotation"): (lambda v: dict(rotation=v), ("zero", "negative")),
}
MASTERS = {"axle_with_cover": axle_with_cover, "pin_joint": pin_joint, "spur_gear": spur_gear}


@pytest.mark.parametrize("bad", BAD)
@pytest.mark.parametrize("which", MASTER_PARAMS, ids=lambda w: f"{w[0]}.{w[1]}")
def test_master_numbers(host, which, bad):
    master, param = which
    kwargs, fine = MASTER_PARAMS[which]
    args = {"at": (50, 30), **({"sheets": 1} if master != "spur_gear" else {"sheets": 1})}
    args.update(kwargs(BAD[bad]))
    place = MASTERS[master]
    before = [p.name for p in host.parts]
    if bad in fine:
        place(host, **args)
        return
    msg = refused(MasterError, lambda: place(host, **args), master)
    name = param.split("[")[0]
    assert name in msg, msg
    assert [p.name for p in host.parts] == before  # a master that raises adds nothing


# -- profiles -------------------------------------------------------------------------------
PROFILES = resources.files("stackcad.machine.profiles")
OPTIONAL = {  # keys the shipped files leave out, with a good value, inserted to test them
    "materials": {"thickness_tolerance": 0.3, "heal.keepout": 0.6},
    "machines": {"min_power": 0.0, "pens.max_passes": 1},
}
ZERO_IS_FINE = {"kerf", "speed.a", "pierce_time", "manual_step_seconds", "min_power"}
NEGATIVE_IS_FINE = {"pens.z_sign"}
PROFILE_BAD = {**BAD, "huge": "1e12", "string": '"3"', "inf": "inf", "-inf": "-inf", "nan": "nan", "negative": "-1"}


def _keys(text: str) -> list[str]:
    section, out = "", []
    for line in text.splitlines():
        if m := re.match(r"\[(\w+)\]", line):
            section = m.group(1) + "."
        elif m := re.match(r"(\w+)\s*=\s*-?[\d.]+(e-?\d+)?\s*(#.*)?$", line):
            out.append(section + m.group(1))
    return out


def _with(text: str, dotted: str, value: str) -> str:
    section, key = dotted.rsplit(".", 1) if "." in dotted else ("", dotted)
    lines, current = text.splitlines(), ""
    for i, line in enumerate(lines):
        if m := re.match(r"\[(\w+)\]", line):
            if current == section:  # the key is not there: add it at the end of its table
                lines.insert(i, f"{key} = {value}")
                return "\n".join(lines) + "\n"
            current = m.group(1)
        elif current == section and re.match(rf"{key}\s*=", line):
            lines[i] = f"{key} = {value}"
            return "\n".join(lines) + "\n"
    if current == section:
        return text + f"\n{key} = {value}\n"
    return text + f"\n[{section}]\n{key} = {value}\n"


def _cases():
    for kind, name in (("materials", "acrylic-3mm"), ("machines", "uls-vls3.50"), ("machines", "grbl-z")):
        text = (PROFILES / kind / f"{name}.toml").read_text()
        for key in dict.fromkeys([*_keys(text), *OPTIONAL[kind]]):
            for bad in PROFILE_BAD:
                yield pytest.param(kind, name, key, bad, id=f"{name}:{key}={bad}")


@pytest.mark.parametrize(("kind", "name", "key", "bad"), list(_cases()))
def test_profile_numbers(tmp_path, kind, name, key, bad):
    text = (PROFILES / kind / f"{name}.toml").read_text()
    path = tmp_path / f"{name}.toml"
    path.write_text(_with(text, key, PROFILE_BAD[bad]))
    load = load_material if kind == "materials" else load_machine
    if (bad == "zero" and key in ZERO_IS_FINE) or (bad == "negative" and key in NEGATIVE_IS_FINE):
        load(path)
        return
    # speed.a and speed.b are checked together, as a speed curve that must fall with depth
    named = "'speed.a' and 'b'" if key == "speed.b" and bad in ("zero", "negative") else f"'{key}'"
    msg = refused(ProfileError, lambda: load(path), str(path), named)
    assert "must" in msg and "got" in msg


def test_the_shipped_profiles_and_the_test_copies_agree():
    text = (PROFILES / "materials" / "acrylic-3mm.toml").read_text()
    assert _with(text, "kerf", "0.2").count("kerf = 0.2") == 1
    for key, value in OPTIONAL["materials"].items():
        assert f"{key.split('.')[-1]} = {value}" in _with(text, key, str(value))


def test_a_nan_kerf_is_a_profile_error_not_a_geometry_error(tmp_path):
    text = (PROFILES / "materials" / "acrylic-3mm.toml").read_text()
    path = tmp_path / "nan-kerf.toml"
    path.write_text(_with(text, "kerf", "nan"))
    stack = Stack(sheets=2, thickness=3, size=(100, 50))
    stack.extrude(Pos(50, 25) * Rectangle(40, 20), sheets=0, name="plate")
    refused(ProfileError, lambda: stack.compile(material=path), "'kerf'", "got nan")


# -- through the command line ----------------------------------------------------------------
@pytest.mark.parametrize(
    ("line", "says"),
    [
        ('Stack(thickness=float("inf"), size=(100, 50))', "got inf"),
        ("Stack(thickness=[3, float('inf')], size=(100, 50))", "the thickness of sheet 1"),
        ('Stack(thickness="12", size=(100, 50))', "got '12'"),
        ('Stack(sheets=2, size=(float("nan"), 50))', "got nan"),
    ],
)
def test_the_command_line_says_what_to_change(tmp_path, line, says):
    from stackcad.cli.main import EXIT_ERROR, main

    model = tmp_path / "m.py"
    model.write_text(f"from stackcad import Stack\nstack = {line}\n")
    t0 = time.perf_counter()
    result = CliRunner().invoke(main, ["build", str(model), "-o", str(tmp_path / "out")])
    assert time.perf_counter() - t0 < 10
    assert result.exit_code == EXIT_ERROR and says in result.output and "internal" not in result.output
    assert not (tmp_path / "out").exists()


def test_errors_are_stack_errors():
    assert issubclass(MasterError, StackError) and issubclass(ProfileError, StackError)
    assert Path(__file__).exists()
