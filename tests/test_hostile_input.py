"""Hostile drawings and job files (issue 26 items 1-2, issue 27 items 2-3): each input limit
refuses a file over it quickly, naming the limit, the count and how to raise it; malformed
files (nesting thousands deep, NaN and 1e300 coordinates, blocks that insert themselves,
10,000-digit integers, a STEP file that crashes OCCT's reader) give located errors, never an
internal one. Every case is generated here, small, with the limit lowered where the default
would need a large file."""

from __future__ import annotations

import json
import time
import warnings

import ezdxf
import pytest
from click.testing import CliRunner

from stackcad import import_dxf, import_step, import_svg
from stackcad.cli import main
from stackcad.errors import DrawingError, JobFormatError, fmt_point
from stackcad.job.job import Job
from stackcad.process.limits import DEFAULTS, LimitError, Limits, raised

SVG = ('<svg xmlns="http://www.w3.org/2000/svg" xmlns:xlink="http://www.w3.org/1999/xlink" width="100mm" '
       'height="100mm" viewBox="0 0 100 100">{}</svg>')
SQUARE = '<rect x="10" y="10" width="10" height="10" fill="red"/>'


@pytest.fixture(autouse=True)
def quiet():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        yield


def refused(error, call, *says):
    """``call()`` raises ``error`` within 5 s, its message holding every one of ``says``."""
    start = time.perf_counter()
    with pytest.raises(error) as e:
        call()
    assert time.perf_counter() - start < 5
    for s in says:
        assert s in str(e.value), str(e.value)
    assert "Traceback" not in str(e.value)
    return str(e.value)


def svg(tmp_path, body: str, name: str = "d.svg"):
    path = tmp_path / name
    path.write_text(SVG.format(body))
    return path


def dxf(tmp_path, build, name: str = "d.dxf"):
    doc = ezdxf.new()
    doc.header["$INSUNITS"] = 4
    build(doc)
    path = tmp_path / name
    doc.saveas(path)
    return path


def how(name: str, value) -> list[str]:
    return [f"input limit {name} = ", f"limits={{'{name}': {value}}}", f"--limit {name}={value}"]


# -- SVG ------------------------------------------------------------------------------------


def test_a_use_bomb_is_counted_not_built(tmp_path):
    defs = ['<rect id="a0" width="1" height="1" fill="red"/>']
    for k in range(1, 9):  # ten uses of ten uses... of a square: 10^8 squares
        defs.append(f'<g id="a{k}">' + f'<use xlink:href="#a{k - 1}"/>' * 10 + "</g>")
    path = svg(tmp_path, "<defs>" + "".join(defs) + '</defs><use xlink:href="#a8"/>')
    msg = refused(DrawingError, lambda: import_svg(path), "d.svg: 469,135,793 SVG elements", *how("svg_elements", 469135793))
    assert "20,000" in msg


def test_svg_elements_and_vertices_limits(tmp_path):
    path = svg(tmp_path, "".join(f'<rect x="{i % 9 * 11}" y="{i // 9 * 11}" width="10" height="10" fill="red"/>'
                                 for i in range(60)))
    refused(DrawingError, lambda: import_svg(path, limits={"svg_elements": 50}), "61 SVG elements", *how("svg_elements", 61))
    refused(DrawingError, lambda: import_svg(path, limits={"vertices": 100}), "244 points", *how("vertices", 244))
    with raised({"svg_elements": 50}):  # what the CLI's --limit does
        refused(DrawingError, lambda: import_svg(path), "61 SVG elements")
    line = '<path d="M 10 10 ' + "L 20 20 L 10 20 " * 200 + 'z" fill="none" stroke="red"/>'
    refused(DrawingError, lambda: import_svg(svg(tmp_path, line), limits={"vertices": 300}), "over the input limit vertices")


def test_svg_nested_thousands_deep_is_located(tmp_path):
    path = svg(tmp_path, "<g>" * 5000 + SQUARE + "</g>" * 5000)
    refused(DrawingError, lambda: import_svg(path), "d.svg: <rect> lies 5002 levels deep", "depth = 64",
            "limits={'depth': 5002}")


def test_a_use_of_its_own_group_is_refused(tmp_path):
    path = svg(tmp_path, f'<g id="g">{SQUARE}<use xlink:href="#g"/></g>')
    refused(DrawingError, lambda: import_svg(path), "d.svg: <use> refers to element <g id='g'>, which holds that <use>")


@pytest.mark.parametrize(("body", "says"), [
    ('<rect x="10" y="10" width="1e400" height="10" fill="red"/>', "element 'rect1' has a point at (inf, 90.0), which is not a finite number"),
    ('<path id="p" d="M 10 10 L 1e309 10 L 20 20 z" fill="red"/>', "element 'p' has a point at (inf, 90.0)"),
    ('<path id="p" d="M 10 10 L 1.75e300 10 L 20 20 z" fill="red"/>', "element 'p': a point at (1.75e+300, 90.0) lies 1.75e+300 mm from the origin"),
])
def test_svg_numbers_that_are_no_coordinates(tmp_path, body, says):
    refused(DrawingError, lambda: import_svg(svg(tmp_path, body)), "d.svg: " + says)


def test_a_huge_page_is_no_bed(tmp_path):
    path = tmp_path / "p.svg"
    path.write_text('<svg xmlns="http://www.w3.org/2000/svg" width="1e300mm" height="100mm">' + SQUARE + "</svg>")
    refused(DrawingError, lambda: import_svg(path), "p.svg: the page is 1e+300 x 100.0 mm")


def test_file_size_limit(tmp_path):
    path = svg(tmp_path, SQUARE + "<!--" + "x" * 2_100_000 + "-->")
    refused(DrawingError, lambda: import_svg(path, limits={"file_mb": 2}), "d.svg: 2.1 MB", *how("file_mb", 3))
    step = tmp_path / "d.step"
    step.write_text("ISO-10303-21;\n/*" + "x" * 2_100_000 + "*/\nEND-ISO-10303-21;\n")
    refused(DrawingError, lambda: import_step(step, limits={"file_mb": 2}), "d.step: 2.1 MB", *how("file_mb", 3))


# -- DXF ------------------------------------------------------------------------------------


def test_a_block_bomb_is_counted_not_built(tmp_path):
    def build(doc):
        doc.blocks.new("b0").add_circle((0, 0), 1, dxfattribs={"layer": "sheet 0"})
        for k in range(1, 8):
            block = doc.blocks.new(f"b{k}")
            for i in range(10):
                block.add_blockref(f"b{k - 1}", (i * 3, 0))
        doc.modelspace().add_blockref("b7", (0, 0))

    path = dxf(tmp_path, build)
    refused(DrawingError, lambda: import_dxf(path), "d.dxf: 10,000,000 entities", *how("dxf_entities", 10000000))


def test_block_depth_and_entities_limits(tmp_path):
    def nested(doc):
        doc.blocks.new("b0").add_circle((0, 0), 1, dxfattribs={"layer": "sheet 0"})
        for k in range(1, 6):
            doc.blocks.new(f"b{k}").add_blockref(f"b{k - 1}", (0, 0))
        doc.modelspace().add_blockref("b5", (10, 10))

    path = dxf(tmp_path, nested)
    refused(DrawingError, lambda: import_dxf(path, limits={"depth": 4}), "blocks are inserted 5 deep ('b5' > 'b4'",
            "limits={'depth': 5}")
    assert len(import_dxf(path).parts) == 1

    def many(doc):
        for i in range(40):
            doc.modelspace().add_circle((i * 5, 0), 2, dxfattribs={"layer": "sheet 0"})

    refused(DrawingError, lambda: import_dxf(dxf(tmp_path, many, "m.dxf"), limits={"dxf_entities": 30}),
            "m.dxf: 40 entities", *how("dxf_entities", 40))


def test_too_many_records_are_refused_before_ezdxf_reads_them(tmp_path):
    """Counted in the text (ezdxf takes about a minute for a million entities)."""
    path = tmp_path / "big.dxf"
    record = "  0\nLINE\n  8\nsheet 0\n 10\n0.0\n 20\n0.0\n 11\n1.0\n 21\n1.0\n"
    path.write_text("  0\nSECTION\n  2\nENTITIES\n" + record * 70_000 + "  0\nENDSEC\n  0\nEOF\n")
    refused(DrawingError, lambda: import_dxf(path), "big.dxf: 70,003 records", "dxf_entities = 50,000")


@pytest.mark.parametrize("loop", ["self", "mutual"])
def test_blocks_that_insert_themselves(tmp_path, loop):
    def build(doc):
        a = doc.blocks.new("a")
        a.add_circle((0, 0), 1, dxfattribs={"layer": "sheet 0"})
        if loop == "self":
            a.add_blockref("a", (5, 0))
        else:
            a.add_blockref("b", (5, 0))
            doc.blocks.new("b").add_blockref("a", (0, 5))
        doc.modelspace().add_blockref("a", (10, 10))

    says = "'a' > 'a'" if loop == "self" else "'a' > 'b' > 'a'"
    refused(DrawingError, lambda: import_dxf(dxf(tmp_path, build)), "d.dxf: block 'a' inserts itself (" + says)


def test_dxf_nan_and_far_coordinates_are_located(tmp_path):
    def nan(doc):
        doc.modelspace().add_lwpolyline([(0, 0), (10, 0), (float("nan"), 10)], close=True, dxfattribs={"layer": "sheet 0"})

    def far(doc):
        doc.modelspace().add_circle((1.75e300, 0), 5, dxfattribs={"layer": "sheet 0"})

    refused(DrawingError, lambda: import_dxf(dxf(tmp_path, nan)), "d.dxf: layer 'sheet 0', LWPOLYLINE",
            "has a point at (nan, 10.0), which is not a finite number")
    msg = refused(DrawingError, lambda: import_dxf(dxf(tmp_path, far, "f.dxf")), "f.dxf: layer 'sheet 0', CIRCLE",
                  "(1.75e+300, 0.0)", "coordinate_mm = 1,000,000")
    assert len(msg) < 600


def test_a_minsert_array_is_every_copy(tmp_path):
    def build(doc):
        doc.blocks.new("c").add_circle((0, 0), 2, dxfattribs={"layer": "sheet 0"})
        doc.modelspace().add_blockref("c", (5, 5)).grid(size=(3, 3), spacing=(10, 10))

    path = dxf(tmp_path, build)
    stack = import_dxf(path, margin=0)
    centres = sorted((round(p.footprints[0].centroid.x, 3), round(p.footprints[0].centroid.y, 3)) for p in stack.parts)
    assert centres == [(2 + 10 * c, 2 + 10 * r) for c in range(3) for r in range(3)]  # moved by the margin: 3 mm
    refused(DrawingError, lambda: import_dxf(path, limits={"dxf_entities": 8}), "9 entities")


def test_every_outline_kind_is_complete_as_written(tmp_path):
    def build(doc):
        m = doc.modelspace()
        m.add_polyline2d([(0, 0), (10, 0), (10, 10), (0, 10)], close=True, dxfattribs={"layer": "sheet 0"})
        m.add_lwpolyline([(20, 0), (30, 0), (30, 10)], close=True, dxfattribs={"layer": "sheet 0"})
        m.add_spline([(40, 0), (45, 5), (50, 0), (45, -5), (40, 0)], dxfattribs={"layer": "sheet 0", "color": 1})
        m.add_ellipse((70, 0), major_axis=(5, 0), ratio=0.5, dxfattribs={"layer": "sheet 0"})

    assert len(import_dxf(dxf(tmp_path, build)).parts) == 4


def _circle_dxf(tmp_path, change) -> object:
    path = dxf(tmp_path, lambda doc: doc.modelspace().add_circle((40, 25), 5, dxfattribs={"layer": "sheet 0"}))
    text = path.read_text()
    at = text.index("AcDbCircle")
    path.write_text(text[:at] + change(text[at:at + 60]) + text[at + 60:])
    return path


def test_a_circle_missing_its_radius_is_refused_with_handle_and_line(tmp_path):
    path = _circle_dxf(tmp_path, lambda s: s.replace(" 40\n5.0\n", "", 1))
    lines = path.read_text().splitlines()
    start = next(i for i in range(0, len(lines) - 1, 2) if lines[i].strip() == "0" and lines[i + 1] == "CIRCLE") + 1
    handle = lines[start + 2]
    refused(DrawingError, lambda: import_dxf(path), f"d.dxf: CIRCLE {handle} (line {start}) lacks radius (group code 40)")


@pytest.mark.parametrize(("change", "says"), [
    (lambda s: s.replace(" 10\n40.0", " 1O\n40.0", 1), 'Invalid group code " 1O " at line'),
    (lambda s: s.replace("\n40.0\n", "\n4x.0\n", 1), "Invalid floating point values near line"),
    (lambda s: s.replace(" 10\n40.0\n 20\n25.0\n 30\n0.0\n", "", 1), "lacks center (group code 10)"),
    (lambda s: s.replace(" 10\n40.0", "  1\n40.0", 1), "lacks center (group code 10)"),  # x under another code
])
def test_unreadable_group_codes_are_never_built_at_defaults(tmp_path, change, says):
    refused(DrawingError, lambda: import_dxf(_circle_dxf(tmp_path, change)), "d.dxf: ", says)


# -- STEP -----------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def step_text() -> str:
    from pathlib import Path

    return (Path(__file__).resolve().parents[1] / "examples" / "dial.step").read_text()


def test_a_step_file_that_crashes_the_reader_is_a_drawing_error(tmp_path, step_text):
    path = tmp_path / "loop.step"
    path.write_text(step_text.replace("#11 = AXIS2_PLACEMENT_3D('',#12,#13,#14);", "#11 = AXIS2_PLACEMENT_3D('',#11,#13,#14);"))
    with pytest.raises(DrawingError, match=r"^loop.step: OCCT's STEP reader crashed reading this file \(SIGSEGV\)"):
        import_step(path)
    result = CliRunner().invoke(main, ["build", str(path)])
    assert result.exit_code == 2 and "stackcad: error: loop.step: OCCT's STEP reader crashed" in result.output


@pytest.mark.parametrize(("text", "says"), [
    (lambda t: t[: len(t) // 2], "not readable STEP: it ends before END-ISO-10303-21; (cut short?)"),
    (lambda t: "hello\n" * 40, "not readable STEP: it does not begin with ISO-10303-21;"),
    (lambda t: "ISO-10303-21;\nHEADER;\ngarbage garbage;\nEND-ISO-10303-21;\n", "not readable STEP (line 4: Incorrect syntax"),
])
def test_truncated_or_garbage_step_is_not_readable_step(tmp_path, step_text, text, says):
    path = tmp_path / "bad.step"
    path.write_text(text(step_text))
    with pytest.raises(DrawingError) as e:  # (the last is read by a child process: not timed)
        import_step(path)
    assert str(e.value).startswith("bad.step: " + says), str(e.value)


# -- job.json -------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def job_text() -> str:
    from test_export_jobs import demo_job

    return demo_job().to_json()


def test_job_limits_ops_vertices_and_size(job_text):
    d = json.loads(job_text)
    d["ops"] = [dict(d["ops"][0], id=i) for i in range(60)]
    text = json.dumps(d)
    refused(JobFormatError, lambda: Job.from_json(text, limits={"ops": 50}), "job.json: 60 ops", *how("ops", 60))
    d["ops"][0]["points"] = [[1.0, 2.0]] * 1000
    refused(JobFormatError, lambda: Job.from_json(json.dumps(d), limits={"vertices": 999}), "points (ops and regions)",
            "over the input limit vertices")
    refused(JobFormatError, lambda: Job.from_json(json.dumps(d), limits={"file_mb": 0.01}), "MB of JSON", "file_mb")


def test_a_job_nested_thousands_deep_is_located(job_text):
    text = job_text.rstrip()[:-1] + ', "extras": {"x": ' + "[" * 5000 + "]" * 5000 + "}}"
    line = text[: text.index("[" * 64)].count("\n") + 1
    refused(JobFormatError, lambda: Job.from_json(text), f"job.json: line {line}: arrays and objects nested more than 64 deep")
    text = job_text.rstrip()[:-1] + ', "extras": {"x": ' + "[" * 100 + "]" * 100 + "}}"
    refused(JobFormatError, lambda: Job.from_json(text), "extras is nested more than 64 levels deep", "limits={'depth': 101}")


def test_a_ten_thousand_digit_integer_is_located(job_text):
    text = job_text.replace('"index": 0', '"index": ' + "9" * 10_000, 1)
    line = text[: text.index("9" * 100)].count("\n") + 1
    refused(JobFormatError, lambda: Job.from_json(text), f"job.json: line {line}: a whole number of 10,000 digits")


def test_a_far_coordinate_prints_rounded(job_text):
    d = json.loads(job_text)
    d["ops"][0]["points"][0] = [1.75e300, 2.0]
    msg = refused(JobFormatError, lambda: Job.from_json(json.dumps(d)), "ops[0].points[0][0]", "got 1.75e+300")
    assert len(msg) < 200


# -- the limits themselves -------------------------------------------------------------------


def test_the_limits_keyword_and_option_are_checked():
    with pytest.raises(LimitError, match="no input limit called 'svg_element': did you mean 'svg_elements'"):
        Limits({"svg_element": 5})
    with pytest.raises(LimitError, match="the limit ops must be a positive number, got -1"):
        Limits({"ops": -1})
    with pytest.raises(LimitError, match="the limit depth can be raised to 200 at most"):
        Limits({"depth": 1000})
    result = CliRunner().invoke(main, ["build", "m.py", "--limit", "ops"])
    assert result.exit_code == 2 and "give NAME=NUMBER" in result.output
    assert Limits()["ops"] == DEFAULTS["ops"]


def test_the_command_line_raises_a_limit(tmp_path):
    path = svg(tmp_path, SQUARE + '<rect x="30" y="10" width="10" height="10" fill="red"/>')
    low = CliRunner().invoke(main, ["verify", str(path), "--limit", "svg_elements=2"])
    assert low.exit_code == 2, low.output
    assert "3 SVG elements" in low.output and "--limit svg_elements=3" in low.output
    assert "internal error" not in low.output
    assert Limits()["svg_elements"] == DEFAULTS["svg_elements"]  # the option held for that command only


def test_messages_print_huge_numbers_rounded():
    assert fmt_point(1.75e300, float("nan")) == "(1.75e+300, nan)"
    assert fmt_point(12.345, -3) == "(12.3, -3.0)"
