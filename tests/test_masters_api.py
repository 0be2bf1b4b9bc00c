"""The masters' API: public imports only, documented parameters, placement rules, clear errors, the CLI."""

from __future__ import annotations

import ast
import inspect
from pathlib import Path

import pytest
import stackcad.masters as masters
from build123d import Circle, Pos, Rectangle
from click.testing import CliRunner
from conftest import state
from stackcad.masters import (
    MasterError,
    ParameterError,
    PlacementError,
    axle_with_cover,
    catalogue,
    crank_and_link,
    flexure_spring,
    pin_joint,
    ratchet_and_pawl,
    slider_in_rail,
    spur_gear,
)

from stackcad import Stack, StackError
from stackcad.cli import main

MASTERS_DIR = Path(masters.__file__).resolve().parent
PUBLIC = {"Stack", "StackError", "Process", "suggest_keywords"}


# -- written only with stackcad's public API -------------------------------------------


@pytest.mark.parametrize("path", sorted(MASTERS_DIR.glob("*.py")), ids=lambda p: p.name)
def test_masters_import_only_the_public_api(path):
    tree = ast.parse(path.read_text(), filename=str(path))
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                assert not alias.name.startswith("stackcad"), f"{path.name}:{node.lineno} imports {alias.name}"
        elif isinstance(node, ast.ImportFrom):
            where = f"{path.name}:{node.lineno}"
            if node.level == 0 and (node.module or "").startswith("stackcad"):
                assert node.module == "stackcad", f"{where} imports the private module {node.module}"
                assert {a.name for a in node.names} <= PUBLIC, f"{where} imports {[a.name for a in node.names]}"
            assert node.level <= 1, f"{where} reaches out of masters/ with a relative import"


def test_masters_are_importable_by_name():
    for m in catalogue():
        assert getattr(masters, m.name) is m.function
        assert m.name in masters.__all__


@pytest.mark.parametrize("entry", catalogue(), ids=lambda m: m.name)
def test_every_parameter_is_documented_with_its_default(entry):
    doc = inspect.getdoc(entry.function)
    assert "Returns:" in doc and entry.summary.endswith(".")
    for p in entry.parameters(hidden={"stack"}):
        assert p.doc, f"{entry.name}: parameter {p.name} has no docstring entry"
        if not p.required:
            assert "Defaults to" in p.doc, f"{entry.name}: {p.name} does not say its default"
    assert any("mm" in p.doc for p in entry.parameters())


# -- placement: keepouts, hosts, composition -------------------------------------------


@pytest.fixture
def stack():
    s = Stack(sheets=3, thickness=3, size=(100, 60), name="m")
    s.extrude(Pos(50, 30) * Rectangle(90, 50), sheets=0, name="base")
    return s


def test_a_failed_master_leaves_the_stack_as_it_was(stack):
    axle_with_cover(stack, (30, 30))
    before = state(stack)
    with pytest.raises(PlacementError, match="overlap part 'axle'"):
        spur_gear(stack, (30, 30), sheets=1)  # no bore: it would sit on the axle
    with pytest.raises(PlacementError, match="name='axle' is taken"):
        axle_with_cover(stack, (70, 30), name="axle")
    assert state(stack) == before


def test_host_turns_around_the_axle(stack):
    axle = axle_with_cover(stack, (50, 30))
    lever = axle.host(Pos(50, 30) * Rectangle(60, 12), name="lever")
    assert stack.body_of(lever).name == "lever"
    assert stack.body_of(axle.parts["cover"]).name == stack.body_of("base").name
    assert stack.part(lever).footprints[1].interiors  # the axle's hole


def test_axle_fixed_later_through_host():
    s = Stack(sheets=3, thickness=3, size=(60, 40))
    axle = axle_with_cover(s, (30, 20), below=())
    assert axle.below == []
    base = axle.host(Pos(30, 20) * Rectangle(50, 30), sheets=0, name="base")
    assert axle.below == ["base"] and s.body_of(base).name == s.body_of(axle.parts["axle"]).name


def test_at_a_master_takes_its_centre(stack):
    axle = axle_with_cover(stack, (40, 30), radius=3)
    gear = spur_gear(stack, axle, teeth=14)
    assert gear.center == axle.center and gear.bore_radius == 3


def test_keepout_of_a_sheet_without_one_is_none(stack):
    axle = axle_with_cover(stack, (50, 30))
    assert axle.keepout(0) is None
    assert axle.keepout(1) is not None and axle.keepout(2) is not None


# -- bad parameters: a StackError subclass naming the parameter and what to give -------


def test_axle_radius_under_the_kerf(stack):
    with pytest.raises(ParameterError, match=r"radius=0.3 mm is too small: .*kerf.*make radius at least 0.4"):
        axle_with_cover(stack, (50, 30), radius=0.3)


def test_cover_smaller_than_the_axle(stack):
    with pytest.raises(ParameterError, match=r"cover_size=6 mm does not cover the axle .*at least 10"):
        axle_with_cover(stack, (50, 30), radius=4, cover_size=6)
    with pytest.raises(ParameterError, match="cover sketch does not cover the axle"):
        axle_with_cover(stack, (50, 30), radius=4, cover=Circle(3))


def test_cover_on_a_sheet_that_does_not_exist(stack):
    with pytest.raises(PlacementError, match=r"needs sheet 3, which does not exist .*sheets=2"):
        axle_with_cover(stack, (50, 30), sheets=2)
    with pytest.raises(PlacementError, match=r"sheets=5 is not in this stack"):
        spur_gear(stack, (50, 30), sheets=5)


def test_master_outside_the_work_area(stack):
    with pytest.raises(PlacementError, match=r"work area: move at at least \d+\.\d mm left"):
        axle_with_cover(stack, (98, 30))


def test_axle_with_nothing_below():
    s = Stack(sheets=3, thickness=3, size=(60, 40))
    with pytest.raises(PlacementError, match=r"nothing in sheet 0 under the axle at \(30.0, 20.0\)"):
        axle_with_cover(s, (30, 20))


def test_below_that_is_not_below():
    s = Stack(sheets=3, thickness=3, size=(60, 40))
    s.extrude(Pos(10, 10) * Rectangle(6, 6), sheets=0, name="corner")
    s.extrude(Pos(40, 20) * Rectangle(20, 20), sheets=0, name="plate")
    with pytest.raises(ParameterError, match=r"below='corner' has no material in sheet 0 under the axle at \(40.0, 20.0\)"):
        axle_with_cover(s, (40, 20), below="corner")


def test_pin_head_smaller_than_the_pin(stack):
    with pytest.raises(ParameterError, match="head_size=5 mm does not cover the pin"):
        pin_joint(stack, (50, 30), sheets=1, head_size=5)


def test_slider_travel_longer_than_the_block(stack):
    with pytest.raises(ParameterError, match="travel=40 mm is not less than length=30"):
        slider_in_rail(stack, (40, 30), travel=40)


def test_flexure_beam_narrower_than_three_kerfs(stack):
    with pytest.raises(ParameterError, match=r"width=0.4 mm is too small: .*make width at least 0.6"):
        flexure_spring(stack, (10, 30), width=0.4)


def test_pawl_beam_too_short(stack):
    with pytest.raises(ParameterError, match=r"beam_length=10 mm bends the pawl .*make beam_length at least"):
        ratchet_and_pawl(stack, (60, 25), beam_length=10)


def test_crank_throw_inside_the_bearing_cover():
    s = Stack(sheets=5, thickness=3, size=(80, 40))
    s.extrude(Pos(40, 20) * Rectangle(70, 30), sheets=0, name="base")
    with pytest.raises(ParameterError, match=r"throw=8 mm is too small: .*make throw at least 11"):
        crank_and_link(s, (20, 20), throw=8)
    with pytest.raises(PlacementError, match="needs sheet 5"):
        crank_and_link(s, (20, 20), sheet=2)


def test_errors_are_stack_errors():
    assert issubclass(ParameterError, MasterError) and issubclass(PlacementError, MasterError)
    assert issubclass(MasterError, StackError) and issubclass(ParameterError, ValueError)


# -- flexure numbers --------------------------------------------------------------------


def test_flexure_stiffness_from_beam_theory(stack):
    spring = flexure_spring(stack, (10, 30), sheet=1, beams=8, span=24, width=1.2)
    E, t, w, n, l = 3200.0, 3.0, 1.2, 8, 24 - 1.2
    assert spring.stiffness == pytest.approx(E * t * w**3 / (n * l**3))  # about 0.175 N/mm
    assert spring.plan.stress_at(spring.max_travel) == pytest.approx(25.0)
    assert spring.plan.force_at(5) == pytest.approx(5 * spring.stiffness)
    wide = flexure_spring(stack, (10, 30), sheet=2, beams=8, span=24, width=2.4)
    assert wide.stiffness / spring.stiffness == pytest.approx(8 * (l / (24 - 2.4)) ** 3)


# -- the CLI ----------------------------------------------------------------------------


def test_cli_lists_masters_with_defaults():
    result = CliRunner().invoke(main, ["masters"], terminal_width=200)
    assert result.exit_code == 0, result.output
    for m in catalogue():
        assert m.name in result.output
    assert "module" in result.output and "1.5" in result.output and "teeth" in result.output


@pytest.mark.parametrize("suffix", [".svg", ".png"])
def test_cli_shows_a_master(tmp_path, suffix):
    out = tmp_path / f"pin{suffix}"
    result = CliRunner().invoke(main, ["masters", "show", "slider_in_rail", "-o", str(out), "-p", "travel=10"])
    assert result.exit_code == 0, result.output
    assert "travel = 10.000" in result.output
    data = out.read_bytes()
    assert data.startswith(b"\x89PNG") if suffix == ".png" else b"<svg" in data[:2000]


def test_cli_show_errors():
    result = CliRunner().invoke(main, ["masters", "show", "nope", "-o", "x.svg"])
    assert result.exit_code == 2 and "no master called 'nope'" in result.output
    result = CliRunner().invoke(main, ["masters", "show", "spur_gear", "-o", "x.svg", "-p", "colour=3"])
    assert result.exit_code == 2 and "not a parameter" in result.output


# -- the docs ---------------------------------------------------------------------------

DOCS = Path(__file__).resolve().parent.parent / "docs"


def test_docs_show_every_master_with_its_preview_and_parameters():
    text = (DOCS / "masters.md").read_text()
    for m in catalogue():
        assert (DOCS / "masters" / f"{m.name}.svg").is_file(), f"run scripts/render_masters.py for {m.name}"
        assert f"](masters/{m.name}.svg)" in text
        section = text.split(f"### `{m.name}`", 1)[1].split("### ", 1)[0]
        for p in m.parameters(hidden={"stack"}):
            assert f"| `{p.name}` |" in section, f"docs/masters.md: {m.name} lacks {p.name}: rerun the script"


def test_docs_example_runs():
    text = (DOCS / "masters.md").read_text()
    code = text.split("```python\n", 1)[1].split("```", 1)[0]
    exec(compile(code, "docs/masters.md", "exec"), {})


def test_package_docstring_example_runs():
    doc = masters.__doc__
    lines = []
    for line in doc.split("::\n\n", 1)[1].splitlines():
        if line.strip() and not line.startswith("    "):
            break
        lines.append(line[4:])
    code = "\n".join(lines)
    ns: dict = {}
    exec(compile(code, "stackcad.masters.__doc__", "exec"), ns)
    assert ns["stack"].compile().verify().ok
