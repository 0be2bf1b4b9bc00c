"""Errors that point at the user's line: a weld request that cannot be made names the request
and the model line that made it; a mistyped keyword of the DSL, the importers or the masters
says "did you mean"; the CLI prints warnings as its own one-line warnings; an SVG's XML
error names the hand-written cause; a gradient fill says which colour it was imported as."""

from __future__ import annotations

import inspect
from pathlib import Path

import pytest
from build123d import Pos, Rectangle
from click.testing import CliRunner

import stackcad
from stackcad import Stack, StackError
from stackcad.cli import EXIT_ERROR, main
from stackcad.errors import DrawingError, KeywordError, PlanError
from stackcad.masters import axle_with_cover
from stackcad.model.parts import StackWarning

HERE = Path(__file__).name


def line_after(frame) -> str:
    """``file:line`` of the line after the one calling this: where the call under test is."""
    return f"{HERE}:{frame.f_lineno + 1}"


def test_a_weld_between_parts_apart_names_the_request_and_its_line():
    stack = Stack(sheets=2, thickness=3, size=(100, 60), name="apart")
    left = stack.extrude(Pos(20, 30) * Rectangle(20, 20), sheets=0, name="left")
    right = stack.extrude(Pos(70, 30) * Rectangle(20, 20), sheets=1, name="right")
    where = line_after(inspect.currentframe())
    stack.weld(left, right)
    with pytest.raises(PlanError) as e:
        stack.compile()
    text = str(e.value)
    assert text.split(": ", 1)[0].endswith(where)
    assert "stack.weld('left', 'right') cannot be made" in text and "sheet 1 at (70.0, 30.0)" in text
    assert "move the parts so that one lies on the other" in text and "loosen" not in text
    assert [site[:2] for site in stack.weld_sites()] == [("left", "right")]
    stack.loosen(left, right)  # the weld withdrawn: nothing left to name
    assert stack.weld_sites() == []


@pytest.mark.parametrize(
    ("call", "says"),
    [
        (lambda: Stack(sheets=2, thicknes=3), "Stack() takes no keyword 'thicknes': did you mean 'thickness'?"),
        (lambda: Stack(sheets=2).extrude(Rectangle(5, 5), sheet=0), "Stack.extrude() takes no keyword 'sheet': did you mean 'sheets'?"),
        (lambda: Stack(sheets=2).compile(materal="acrylic-3mm"), "Stack.compile() takes no keyword 'materal': did you mean 'material'?"),
        (lambda: axle_with_cover(Stack(sheets=3), (50, 25), radus=4), "axle_with_cover() takes no keyword 'radus': did you mean 'radius'?"),
        (lambda: stackcad.import_svg("x.svg", thicknes=3), "import_svg() takes no keyword 'thicknes': did you mean 'thickness'?"),
        (lambda: Stack(sheets=2).weld("a", "b", zzz=1), "Stack.weld() takes no keyword 'zzz': it takes strength, spiral"),
    ],
    ids=["Stack", "extrude", "compile", "master", "import_svg", "no-close-match"],
)
def test_a_mistyped_keyword_says_did_you_mean_at_the_callers_line(call, says):
    with pytest.raises(KeywordError) as e:
        call()
    assert isinstance(e.value, TypeError) and isinstance(e.value, StackError)  # either except catches it
    where, message = str(e.value).split(": ", 1)
    assert Path(where.rsplit(":", 1)[0]).name == HERE and message == says


def test_other_type_errors_pass_through_unchanged():
    with pytest.raises(TypeError) as e:
        Stack(2, 3, (10, 10), 4)  # too many positional arguments: no keyword to suggest
    assert not isinstance(e.value, KeywordError)


def drawing(tmp_path, body: str) -> Path:
    path = tmp_path / "drawn.svg"
    path.write_text(f'<svg xmlns="http://www.w3.org/2000/svg" width="100mm" height="60mm" viewBox="0 0 100 60">\n{body}\n</svg>\n')
    return path


def test_the_cli_prints_import_warnings_as_its_own_lines(tmp_path):
    svg = drawing(tmp_path, '<rect id="plate" x="10" y="10" width="80" height="40" fill="#ff0000"/>'
                            '<text id="label" x="20" y="30">hi</text>')
    result = CliRunner().invoke(main, ["verify", str(svg)])
    lines = [line for line in result.output.splitlines() if "warning" in line.lower()]
    assert lines == ["stackcad: warning: drawn.svg: text 'label' is not imported: turn it into a path "
                     "(Inkscape: Path > Object to Path)"]
    assert "svg.py" not in result.output and "warnings.warn" not in result.output


def test_an_svg_comment_with_two_dashes_is_named_as_the_cause(tmp_path):
    svg = drawing(tmp_path, '<!-- base -- the plate -->\n<rect x="1" y="1" width="5" height="5"/>')
    with pytest.raises(DrawingError, match=r"a comment holds '--' at line 2 \(XML allows no '--' inside"):
        stackcad.import_svg(svg)
    out = CliRunner().invoke(main, ["build", str(svg), "-o", str(tmp_path / "out")])
    assert out.exit_code == EXIT_ERROR and "a comment holds '--' at line 2" in out.output
    bare = drawing(tmp_path, '<rect id="a&b" x="1" y="1" width="5" height="5"/>')
    with pytest.raises(DrawingError, match=r"a bare '&' at line 2, column \d+ \(write &amp;\)"):
        stackcad.import_svg(bare)


def test_a_gradient_fill_warns_with_the_colour_used(tmp_path):
    svg = drawing(tmp_path, '<defs><linearGradient id="g"><stop offset="0" stop-color="#f00"/></linearGradient></defs>'
                            '<rect id="plate" x="10" y="10" width="80" height="40" fill="url(#g)"/>')
    with pytest.warns(StackWarning, match=r"element 'plate' is filled with a gradient or pattern \(url\(#g\)\): "
                                          r"imported as colour #000000"):
        stack = stackcad.import_svg(svg)
    assert [p.name for p in stack.parts] == ["plate"]
