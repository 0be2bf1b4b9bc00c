"""Pictures: PNG and SVG previews of stacks and jobs (stackcad.preview).

The SVG is read back with svgelements: one group per sheet and per operation kind, and
the colours drawn are the colours in the legends.
"""

from __future__ import annotations

import pytest
from build123d import Pos, Rectangle
from svgelements import SVG, Shape

from stackcad import Job, Stack, StackError
from stackcad.preview import OP_COLOURS, PALETTE, body_colours, save_preview, to_png, to_svg
from stackcad.process.ops import KINDS


@pytest.fixture(scope="module")
def scissors_job():
    from conftest import example

    return example("scissors").job


@pytest.fixture(scope="module")
def box_job():
    """A closed box: two stages (the surplus inside is taken out before the lid goes on)."""
    stack = Stack(sheets=3, thickness=3, size=(100, 100), name="box")
    stack.extrude(Pos(50, 50) * Rectangle(60, 60), sheets=0, name="floor")
    stack.extrude(Pos(50, 50) * (Rectangle(60, 60) - Rectangle(40, 40)), sheets=1, name="wall")
    stack.extrude(Pos(50, 50) * Rectangle(60, 60), sheets=2, name="lid")
    job = stack.compile()
    assert len(job.stages) == 2
    return job


@pytest.fixture(scope="module")
def scissors_svg(scissors_job, tmp_path_factory):
    path = tmp_path_factory.mktemp("preview") / "scissors.svg"
    save_preview(scissors_job, path)
    return path


def _shapes(svg, gid):
    group = svg.get_element_by_id(gid)
    assert group is not None, f"no <g id={gid!r}>"
    return [e for e in group.select() if isinstance(e, Shape)]


def _rgb(colour) -> str | None:
    if colour is None or colour.value is None:
        return None
    return colour.hex[:7].lower()


def test_svg_has_a_group_per_sheet_and_per_op_kind(scissors_job, scissors_svg):
    text = scissors_svg.read_text(encoding="utf-8")
    svg = SVG.parse(str(scissors_svg))
    for i in range(len(scissors_job.sheet_maps)):
        assert text.count(f'id="sheet-{i}"') == 1
        assert _shapes(svg, f"sheet-{i}")
    for kind in KINDS:
        assert text.count(f'id="op-{kind}"') == 1
    used = {op.kind for op in scissors_job.ops}
    for kind in used:
        paths = _shapes(svg, f"op-{kind}")
        assert len(paths) == sum(1 for op in scissors_job.ops if op.kind == kind)


def test_svg_colours_match_the_legends(scissors_job, scissors_svg):
    svg = SVG.parse(str(scissors_svg))
    for kind in KINDS:
        (swatch,) = _shapes(svg, f"legend-op-{kind}")
        assert _rgb(swatch.stroke) == OP_COLOURS[kind]
        for path in _shapes(svg, f"op-{kind}"):
            assert _rgb(path.stroke) == _rgb(swatch.stroke)
    colours = body_colours(list(scissors_job.bodies))
    for k, body in enumerate(scissors_job.bodies):
        (swatch,) = _shapes(svg, f"legend-body-{k}")
        assert _rgb(swatch.fill) == colours[body] == PALETTE[k]
        # the body's colour fills its regions in every sheet it has material in
        for m in scissors_job.sheet_maps:
            fills = {_rgb(s.fill) for s in _shapes(svg, f"sheet-{m.index}")}
            assert (colours[body] in fills) == (m.area(body) > 0), (body, m.index)


def test_svg_is_reproducible(scissors_job, tmp_path):
    a, b = tmp_path / "a.svg", tmp_path / "b.svg"
    save_preview(scissors_job, a)
    save_preview(scissors_job, b)
    assert a.read_bytes() == b.read_bytes()
    assert b"<dc:date>" not in a.read_bytes()


def test_png_by_suffix(scissors_job, tmp_path):
    path = save_preview(scissors_job, tmp_path / "sub" / "scissors.png")
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not list(path.parent.glob(".*.tmp"))


def test_unknown_suffix_is_an_error_and_writes_nothing(scissors_job, tmp_path):
    with pytest.raises(StackError, match=".png or .svg"):
        save_preview(scissors_job, tmp_path / "scissors.jpg")
    assert not list(tmp_path.iterdir())


def test_stages_share_one_group_per_kind(box_job):
    text = to_svg(box_job)
    for kind in KINDS:
        assert text.count(f'id="op-{kind}"') == 1
    assert "stage 1: sheets 0-1" in text and "stage 2: sheets 0-2" in text
    for i in range(3):
        assert text.count(f'id="sheet-{i}"') == 1


def test_a_stack_draws_without_toolpaths(scissors_job):
    stack = Stack(sheets=2, thickness=3, size=(60, 40), name="tiles")
    stack.extrude(Pos(20, 20) * Rectangle(20, 20), sheets=0, name="tile")
    stack.extrude(Pos(20, 20) * Rectangle(10, 10), sheets=1, name="knob")
    text = stack._repr_svg_()
    assert 'id="sheet-0"' in text and 'id="sheet-1"' in text
    assert 'id="op-cut"' not in text


def test_jupyter_reprs(scissors_job):
    text = scissors_job._repr_svg_()
    assert text.lstrip().startswith("<?xml") and 'id="op-weld"' in text
    assert Stack(sheets=1)._repr_svg_() is None  # nothing to draw: the text repr stands


def test_a_job_read_back_from_json_draws_the_same(scissors_job):
    again = Job.from_json(scissors_job.to_json())
    assert to_svg(again) == to_svg(scissors_job)


def test_to_png_returns_bytes(scissors_job):
    assert to_png(scissors_job, dpi=40)[:4] == b"\x89PNG"
