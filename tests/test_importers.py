"""Designs from the tools people draw in: SVG, DXF and STEP into a Stack.

The dial (examples/dial.svg, .dxf, .step; scripts/make_drawing_examples.py writes the DXF
and the STEP) is imported from each format and compared with the same dial modelled in
build123d directly: every sheet's regions, body by body, agree within the chordal
tolerance (symmetric difference area); each import compiles, verifies, and builds from
the command line. Then the features one by one, and the located errors for bad files.
"""

from __future__ import annotations

import math
import runpy
import warnings
from pathlib import Path

import pytest
from build123d import Align, Box, Circle, Color, Compound, Polygon, Pos, RectangleRounded, Sphere
from click.testing import CliRunner

import stackcad
from stackcad import Stack
from stackcad.cli import EXIT_ERROR, EXIT_OK, main
from stackcad.errors import BodyError, DrawingError, ModelFileError, PartError
from stackcad.model.parts import StackWarning

ROOT = Path(__file__).resolve().parent.parent
EXAMPLES = ROOT / "examples"
MAKE = runpy.run_path(str(ROOT / "scripts" / "make_drawing_examples.py"), run_name="make_drawing_examples")

TOL = 0.01  # the stack's chordal tolerance
MIN = (Align.MIN, Align.MIN, Align.MIN)


# -- the dial, modelled directly ------------------------------------------------------------


def dial_modelled() -> Stack:
    """The dial of examples/dial.svg in build123d, the way examples/scissors.py is written."""
    stack = Stack(sheets=3, thickness=3, size=(100, 70), name="dial")
    x0, y0, x1, y1 = MAKE["BASE"]
    centre = MAKE["CENTRE"]
    base = Pos((x0 + x1) / 2, (y0 + y1) / 2) * RectangleRounded(x1 - x0, y1 - y0, MAKE["CORNER"])
    stack.extrude(base - Pos(*MAKE["HANGER"][0]) * Circle(MAKE["HANGER"][1]), sheets=0, name="base")
    stack.extrude(Pos(*centre) * (Circle(MAKE["DIAL"]) - Circle(MAKE["AXLE"])), sheets=1, name="dial")
    stack.extrude(Pos(*centre) * Circle(MAKE["AXLE"]), sheets=1, name="axle")
    stack.extrude(Polygon(*MAKE["cap_corners"](), align=None), sheets=2, name="cap")
    stack.loosen("dial")
    return stack


@pytest.fixture(scope="module")
def modelled() -> Stack:
    return dial_modelled()


def differences(imported: Stack, modelled: Stack) -> dict[tuple[int, str | None], float]:
    """Symmetric difference area (mm^2) per sheet and label; imported bodies are matched to
    the modelled body they overlap most (the importers name bodies after the file)."""
    assert len(imported.sheets) == len(modelled.sheets)
    assert imported.thicknesses == pytest.approx(modelled.thicknesses)
    out = {}
    for i in range(len(modelled.sheets)):
        a, b = imported.sheet_map(i), modelled.sheet_map(i)
        for label in a.labels:
            ga = a.geometry(label)
            match = label if label is None else max(
                (lab for lab in b.labels if lab is not None), key=lambda lab: ga.intersection(b.geometry(lab)).area
            )
            out[(i, match)] = ga.symmetric_difference(b.geometry(match)).area
        assert {m for (s, m) in out if s == i} == set(b.labels), f"sheet {i}: labels {a.labels} vs {b.labels}"
    return out


def body_parts(stack: Stack) -> list[int]:
    return sorted(len(b.parts) for b in stack.bodies)


@pytest.fixture(scope="module")
def dial_files(tmp_path_factory) -> dict[str, Path]:
    """The dial in every format: the SVG from examples/, the DXF and STEP written afresh."""
    d = tmp_path_factory.mktemp("dial")
    return {
        "svg": EXAMPLES / "dial.svg",
        "dxf": MAKE["dial_dxf"](d / "dial.dxf"),
        "step": MAKE["dial_step"](d / "dial.step"),
    }


READERS = {"svg": stackcad.import_svg, "dxf": stackcad.import_dxf, "step": stackcad.import_step}


def bounds(modelled: Stack, per_mm: float) -> dict[tuple[int, str | None], float]:
    """mm^2 two outlines may differ by, per sheet and label: ``per_mm`` times the outline's length.

    SVG and DXF curves come in as polylines within TOL of the curve, and the model's own
    curves are sliced into polylines within TOL too (on other vertices): both lie in a band
    TOL wide inside the curve, so they differ by at most TOL per mm of outline. STEP keeps
    the exact B-rep, sliced as the model is: they agree but for rounding.
    """
    return {(i, lab): per_mm * m.geometry(lab).boundary.length for i, m in enumerate(modelled.sheet_maps()) for lab in m.labels}


@pytest.mark.parametrize("kind", ["svg", "dxf", "step"])
def test_the_dial_imports_as_the_dial_modelled_in_build123d(kind, dial_files, modelled):
    stack = READERS[kind](dial_files[kind])
    diffs = differences(stack, modelled)
    limit = bounds(modelled, 1e-5 if kind == "step" else TOL)
    assert all(diffs[k] <= limit[k] for k in diffs), {k: (round(diffs[k], 4), round(limit[k], 4)) for k in diffs}
    assert body_parts(stack) == body_parts(modelled) == [1, 3]  # the dial alone; base, axle and cap welded
    job = stack.compile()
    outcome = job.verify()
    assert outcome.ok, outcome
    assert {op.kind for op in job.ops} == {op.kind for op in modelled.compile().ops}


@pytest.mark.parametrize("kind", ["svg", "dxf", "step"])
def test_the_committed_examples_build_from_the_command_line(kind, tmp_path):
    out = tmp_path / "out"
    args = ["build", str(EXAMPLES / f"dial.{kind}"), "-o", str(out)] + (["--thickness", "3"] if kind != "step" else [])
    result = CliRunner().invoke(main, args)
    assert result.exit_code == EXIT_OK, result.output
    assert (out / "job.json").exists() and "verify: ok" in result.output
    assert CliRunner().invoke(main, ["verify", str(EXAMPLES / f"dial.{kind}")]).exit_code == EXIT_OK


def test_the_names_come_from_the_file(dial_files):
    assert [p.name for p in stackcad.import_svg(dial_files["svg"]).parts] == ["base", "dial", "axle", "cap"]
    assert [p.name for p in stackcad.import_step(dial_files["step"]).parts] == ["base_plate", "dial", "axle", "cap"]
    dxf = stackcad.import_dxf(dial_files["dxf"])
    assert all(p.name.startswith(("sheet_0.", "sheet_1.", "sheet_2.")) for p in dxf.parts)


# -- SVG ---------------------------------------------------------------------------------------

HEAD = (
    '<svg xmlns="http://www.w3.org/2000/svg" xmlns:inkscape="http://www.inkscape.org/namespaces/inkscape" '
    'width="{w}" height="{h}" viewBox="{vb}">'
)


def svg(tmp_path, body: str, w="100mm", h="60mm", vb="0 0 100 60", name="t.svg") -> Path:
    path = tmp_path / name
    path.write_text(HEAD.format(w=w, h=h, vb=vb) + body + "</svg>", encoding="utf-8")
    return path


def layer(label: str, body: str, extra: str = "") -> str:
    return f'<g inkscape:groupmode="layer" inkscape:label="{label}" id="{label.replace(" ", "_")}" {extra}>{body}</g>'


def test_units_and_viewbox_are_honoured(tmp_path):
    # 4 x 2 inches, 400 x 200 user units: a 100 x 50 unit rectangle is 25.4 x 12.7 mm
    path = svg(tmp_path, '<rect id="r" x="100" y="50" width="100" height="50"/>', w="4in", h="2in", vb="0 0 400 200")
    stack = stackcad.import_svg(path)
    assert (stack.width, stack.height) == pytest.approx((101.6, 50.8))
    fp = stack.part("r").footprints[0]
    # y flipped: the rectangle's top edge (y = 50 units, 12.7 mm down) is at 50.8 - 12.7 = 38.1 mm
    assert fp.bounds == pytest.approx((25.4, 25.4, 50.8, 38.1), abs=1e-6)
    # user units without width/height: CSS px, 96 to the inch
    px = stackcad.import_svg(svg(tmp_path, '<rect id="r" x="0" y="0" width="96" height="48"/>', w="96", h="96", vb="0 0 96 96"))
    assert px.part("r").footprints[0].area == pytest.approx(25.4 * 12.7, rel=1e-9)


def test_arcs_and_beziers_are_polylines_within_the_tolerance(tmp_path):
    body = '<circle id="c" cx="50" cy="30" r="20"/><path id="b" d="M 5 5 C 5 25 25 25 25 5 Z"/>'
    stack = stackcad.import_svg(svg(tmp_path, body))
    circle = stack.part("c").footprints[0]
    radii = [math.hypot(x - 50, y - 30) for x, y in circle.exterior.coords]
    assert max(radii) <= 20 + 1e-6 and min(radii) >= 20 - TOL  # vertices on it, sagitta within 0.01 mm
    assert 0 < math.pi * 400 - circle.area < 2 * math.pi * 20 * TOL
    coarse = Stack(sheets=1, thickness=3, size=(100, 60), tolerance=0.2)
    stackcad.import_svg(svg(tmp_path, body), stack=coarse)
    assert len(coarse.part("c").footprints[0].exterior.coords) < len(radii) / 3
    # the cubic arch's area, the integral of y dx: 7200 * integral of t^2 (1 - t)^2 = 240 mm^2;
    # its polyline lies inside it, within the tolerance (the arch is 42 mm long)
    assert 0 < 240 - stack.part("b").footprints[0].area < 42 * TOL


def test_fill_rules_make_holes(tmp_path):
    square = "M {0} {0} H {1} V {1} H {0} Z"
    same = square.format(10, 50) + " " + square.format(20, 40)  # both clockwise on screen
    reverse = square.format(10, 50) + " M 20 20 V 40 H 40 V 20 Z"  # the inner one the other way round
    areas = {}
    for key, d, rule in (("even", same, "evenodd"), ("nonzero", same, "nonzero"), ("reversed", reverse, "nonzero")):
        stack = stackcad.import_svg(svg(tmp_path, f'<path id="p" d="{d}" fill-rule="{rule}"/>'))
        fp = stack.part("p").footprints[0]
        areas[key] = (fp.area, len(fp.interiors))
    assert areas == {"even": (1200.0, 1), "nonzero": (1600.0, 0), "reversed": (1200.0, 1)}


def test_unfilled_outlines_nest_into_holes(tmp_path):
    # laser-style outlines: stroke only; the inner circle is a hole of the outer rectangle
    body = layer("sheet 0", '<rect id="plate" x="10" y="10" width="80" height="40" fill="none" stroke="#000"/>'
                 '<circle id="hole" cx="30" cy="30" r="5" fill="none" stroke="#000"/>'
                 '<circle id="disc" cx="70" cy="30" r="5" fill="none" stroke="#f00"/>')
    stack = stackcad.import_svg(svg(tmp_path, body))
    assert [p.name for p in stack.parts] == ["plate", "disc"]
    plate = stack.part("plate").footprints[0]
    # the hole, and the red disc drawn over the plate: later shapes cover earlier ones
    assert len(plate.interiors) == 2 and plate.area == pytest.approx(3200 - 2 * math.pi * 25, abs=2 * 2 * math.pi * 5 * TOL)
    # the red disc lies in the black plate, a different colour: loose, its own body
    assert sorted(b.parts for b in stack.bodies) == [("disc",), ("plate",)]


def test_later_shapes_cover_earlier_ones_in_a_layer(tmp_path):
    # a red puck drawn over a blue table: the table gets the puck's hole, the puck is loose
    body = layer("table", '<rect id="table" x="10" y="10" width="80" height="40" fill="#00f"/>'
                 '<circle id="puck" cx="50" cy="30" r="8" fill="#f00"/>'
                 '<circle id="rivet" cx="20" cy="20" r="3" fill="#00f"/>')
    stack = stackcad.import_svg(svg(tmp_path, body))
    table = stack.part("table").footprints[0]
    assert len(table.interiors) == 2  # the puck's and the rivet's
    assert sorted(b.parts for b in stack.bodies) == [("puck",), ("table", "rivet")]
    assert stack.compile().verify().ok


def test_layers_by_label_and_by_attribute(tmp_path):
    body = (layer("sheets 0-1", '<rect id="post" x="10" y="10" width="10" height="10"/>')
            + layer("sheet 2", '<rect id="lid" x="5" y="5" width="30" height="20"/>'
                    + layer("sheet 1", '<rect id="shelf" x="20" y="10" width="10" height="10"/>')))
    stack = stackcad.import_svg(svg(tmp_path, body))
    assert [(p.name, p.lo, p.hi) for p in stack.parts] == [("post", 0, 1), ("lid", 2, 2), ("shelf", 1, 1)]
    attrs = ('<g data-sheets="0-1"><rect id="post" x="10" y="10" width="10" height="10"/></g>'
             '<rect id="lid" data-sheets="2" x="5" y="5" width="30" height="20"/>')
    by_attr = stackcad.import_svg(svg(tmp_path, attrs), sheets_by="attribute")
    assert [(p.name, p.lo, p.hi) for p in by_attr.parts] == [("post", 0, 1), ("lid", 2, 2)]


def test_layers_bottom_first_hidden_ones_left_out(tmp_path):
    body = (layer("Layer 1", '<rect id="a" x="10" y="10" width="20" height="20"/>')
            + layer("notes", '<rect id="n" x="0" y="0" width="5" height="5"/>', 'style="display:none"')
            + layer("Layer 2", '<rect id="b" x="15" y="15" width="10" height="10"/>', 'transform="translate(5,0)"'))
    stack = stackcad.import_svg(svg(tmp_path, body), thickness=[3, 2])
    assert [(p.name, p.lo) for p in stack.parts] == [("a", 0), ("b", 1)]
    assert stack.thicknesses == [3, 2]
    assert stack.part("b").footprints[1].bounds == pytest.approx((20, 35, 30, 45))


def test_a_drawing_adds_to_a_given_stack(tmp_path):
    stack = Stack(sheets=3, thickness=3, size=(120, 80))
    stack.extrude(Pos(100, 60) * Circle(5), sheets=0, name="existing")
    path = svg(tmp_path, layer("sheet 1", '<rect id="r" x="10" y="10" width="20" height="20"/>'))
    assert stackcad.import_svg(path, stack=stack, name="drawn") is stack
    assert [p.name for p in stack.parts] == ["existing", "drawn.r"]
    # the page's bottom-left corner is the stack's origin: y = 60 - 30 .. 60 - 10
    assert stack.part("drawn.r").footprints[1].bounds == pytest.approx((10, 30, 30, 50))


def test_a_viewbox_off_the_origin_and_shapes_off_the_page(tmp_path):
    body = '<rect id="r" x="-10" y="-10" width="20" height="20"/>'
    stack = stackcad.import_svg(svg(tmp_path, body, vb="-50 -30 100 60"))
    assert stack.part("r").footprints[0].bounds == pytest.approx((40, 20, 60, 40))
    off = body + '<rect id="off" x="45" y="0" width="20" height="5"/>'
    with pytest.raises(DrawingError, match=r"t.svg: element 'off' lies outside the 100 x 60 mm work area at \(107.5, 27.5\)"):
        stackcad.import_svg(svg(tmp_path, off, vb="-50 -30 100 60"))


def test_a_drawing_that_does_not_fit_leaves_the_stack_as_it_was(tmp_path):
    stack = Stack(sheets=2, thickness=3, size=(100, 60))
    stack.extrude(Pos(50, 30) * Circle(5), sheets=1, name="existing")
    path = svg(tmp_path, layer("sheet 0", '<rect id="a" x="0" y="0" width="10" height="10"/>')
               + layer("sheet 1", '<rect id="b" x="40" y="20" width="20" height="20"/>'))
    with pytest.raises(DrawingError, match=r"layer 'sheet 1', element 'b' overlaps the stack's part 'existing' in sheet 1"):
        stackcad.import_svg(path, stack=stack)
    assert [p.name for p in stack.parts] == ["existing"]


def test_text_is_left_out_with_a_warning(tmp_path):
    body = '<rect id="r" x="10" y="10" width="20" height="20"/><text id="label" x="5" y="5">hi</text>'
    with pytest.warns(StackWarning, match="text 'label' is not imported: turn it into a path"):
        stackcad.import_svg(svg(tmp_path, body))


@pytest.mark.parametrize(
    ("body", "kwargs", "says"),
    [
        ('<path id="cut" d="M 10 10 L 50 10 L 50 40" fill="none" stroke="#000"/>', {},
         r"t.svg: element 'cut' is an open path from \(10.0, 50.0\) to \(50.0, 20.0\): close it"),
        ('<path id="bow" d="M 10 10 L 50 40 L 50 10 L 10 40 Z"/>', {},
         r"t.svg: element 'bow' crosses itself at \(30.0, 35.0\): split it"),
        (layer("sheet 0", '<rect id="a" x="1" y="1" width="5" height="5"/>') + layer("lid", '<rect id="b" x="1" y="1" width="5" height="5"/>'), {},
         r"layer 'lid', element 'b': the layer 'lid' names no sheet, while other layers do: rename it 'sheet N'"),
        (layer("sheet 0", '<rect id="a" x="1" y="1" width="5" height="5"/>') + '<rect id="stray" x="9" y="9" width="5" height="5"/>', {},
         r"element 'stray' lies outside every layer: move it into a layer"),
        ('<rect id="a" x="1" y="1" width="5" height="5"/>', {"sheets_by": "attribute"},
         r"element 'a' has no data-sheets attribute .*: give it data-sheets=\"0\""),
        ('<text id="t" x="1" y="1">hi</text>', {}, r"t.svg: no closed shapes"),
        (layer("sheets 0-1", '<rect id="tall" x="10" y="10" width="20" height="20"/>')
         + layer("sheet 1", '<rect id="over" x="20" y="20" width="20" height="20"/>'), {},
         r"element 'tall' \(sheets 0-1\) and .*element 'over' \(sheet 1\) overlap in sheet 1 at \(25.0, 35.0\)"),
        ('<path id="o" d="M 10 10 H 50 V 50 H 10 Z" fill="none" stroke="#000"/>'
         '<path id="p" d="M 30 30 H 70 V 55 H 30 Z" fill="none" stroke="#000"/>', {},
         r"element 'o' and .*element 'p' cross at .*: closed outlines of one layer and colour"),
    ],
)
@pytest.mark.filterwarnings("ignore::stackcad.model.parts.StackWarning")
def test_bad_drawings_get_located_errors(tmp_path, body, kwargs, says):
    with pytest.raises(DrawingError, match=says):
        stackcad.import_svg(svg(tmp_path, body), **kwargs)


def test_unknown_units_and_sheets_the_stack_lacks(tmp_path):
    with pytest.raises(DrawingError, match=r"page width '100furlong' has units stackcad does not know: give it in mm"):
        stackcad.import_svg(svg(tmp_path, '<rect id="a" x="1" y="1" width="5" height="5"/>', w="100furlong"))
    path = svg(tmp_path, layer("sheet 4", '<rect id="a" x="1" y="1" width="5" height="5"/>'))
    with pytest.raises(DrawingError, match=r"layer 'sheet 4', element 'a' is on sheet 4, but the stack has sheets 0..2"):
        stackcad.import_svg(path, stack=Stack(sheets=3, thickness=3, size=(100, 60)))
    with pytest.raises(DrawingError, match="sheets_by must be 'layer' or 'attribute'"):
        stackcad.import_svg(path, sheets_by="colour")


# -- DXF ---------------------------------------------------------------------------------------


def test_dxf_units_and_a_layer_mapping(tmp_path, modelled):
    path = MAKE["dial_dxf"](tmp_path / "inches.dxf", units="in", layers={"sheet 0": "base", "sheet 2": "CAP"})
    stack = stackcad.import_dxf(path, layers={"base": 0, "CAP": "sheet 2"})
    diffs, limit = differences(stack, modelled), bounds(modelled, TOL)
    assert all(diffs[k] <= limit[k] for k in diffs), diffs
    with pytest.raises(DrawingError, match=r"inches.dxf: layer 'CAP' names no sheet: rename it 'sheet 0' .* or pass layers=\{'CAP': 0\}"):
        stackcad.import_dxf(path, layers={"base": 0})


def dxf(tmp_path, draw, units: int = 4) -> Path:
    import ezdxf

    doc = ezdxf.new("R2010", units=units)
    draw(doc.modelspace())
    path = tmp_path / "t.dxf"
    doc.saveas(path)
    return path


def test_dxf_chains_splines_ellipses_and_blocks(tmp_path):
    import ezdxf

    def draw(msp):
        on = {"layer": "sheet 0"}
        # a D: a LINE and an ARC, the arc's ends meeting the line's
        msp.add_line((10, 10), (10, 30), dxfattribs=on)
        msp.add_arc((10, 20), 10, -90, 90, dxfattribs=on)
        msp.add_ellipse((50, 20), major_axis=(10, 0), ratio=0.5, dxfattribs=on)
        msp.add_spline([(70, 10), (90, 10), (90, 30), (70, 30), (70, 10)], dxfattribs=on)
    path = dxf(tmp_path, draw)
    stack = stackcad.import_dxf(path)
    areas = sorted(round(p.footprints[0].area, 1) for p in stack.parts)
    assert areas[0] == pytest.approx(math.pi * 10 * 5, abs=0.2)  # the ellipse
    assert areas[1] == pytest.approx(math.pi * 100 / 2, abs=0.2)  # the D
    # a block inserted twice: two parts, each named after its INSERT
    doc = ezdxf.new("R2010", units=4)
    block = doc.blocks.new("peg")
    block.add_circle((0, 0), 3)
    for x in (10, 30):
        doc.modelspace().add_blockref("peg", (x, 10), dxfattribs={"layer": "sheet 1"})
    doc.saveas(tmp_path / "pegs.dxf")
    pegs = stackcad.import_dxf(tmp_path / "pegs.dxf")
    assert [p.lo for p in pegs.parts] == [1, 1]
    assert [p.footprints[1].area for p in pegs.parts] == pytest.approx([math.pi * 9] * 2, abs=2 * math.pi * 3 * TOL)
    assert pegs.parts[0].footprints[1].centroid.distance(pegs.parts[1].footprints[1].centroid) == pytest.approx(20)


@pytest.mark.parametrize(
    ("draw", "says"),
    [
        (lambda m: (m.add_line((0, 0), (10, 0), dxfattribs={"layer": "sheet 0"}),
                    m.add_line((10, 0), (10, 10), dxfattribs={"layer": "sheet 0"})),
         r"t.dxf: layer 'sheet 0': the outline through LINE \w+, LINE \w+ is open: its ends at \(0.0, 0.0\) and "
         r"\(10.0, 10.0\) do not meet"),
        (lambda m: m.add_lwpolyline([(0, 0), (10, 10), (10, 0), (0, 10)], close=True, dxfattribs={"layer": "sheet 0"}),
         r"t.dxf: layer 'sheet 0', LWPOLYLINE \w+ crosses itself at \(5.0, 5.0\)"),
        (lambda m: m.add_circle((5, 5), 3, dxfattribs={"layer": "cut"}),
         r"t.dxf: layer 'cut' names no sheet: rename it 'sheet 0' or 'sheets 0-2', or pass layers=\{'cut': 0\}"),
        (lambda m: m.add_text("hi", dxfattribs={"layer": "sheet 0"}), r"t.dxf: no closed outlines"),
        (lambda m: (m.add_circle((5, 5), 3, dxfattribs={"layer": "sheet 0", "color": 1}),
                    m.add_circle((7, 5), 3, dxfattribs={"layer": "sheet 0", "color": 3})),
         r"layer 'sheet 0', CIRCLE \w+ \(sheet 0\) and .*CIRCLE \w+ \(sheet 0\) overlap in sheet 0"),
    ],
)
@pytest.mark.filterwarnings("ignore::stackcad.model.parts.StackWarning")
def test_bad_dxf_files_get_located_errors(tmp_path, draw, says):
    with pytest.raises(DrawingError, match=says):
        stackcad.import_dxf(dxf(tmp_path, draw))


def test_dxf_units_it_cannot_cut_in_are_refused(tmp_path):
    path = dxf(tmp_path, lambda m: m.add_circle((5, 5), 3, dxfattribs={"layer": "sheet 0"}), units=3)
    with pytest.raises(DrawingError, match=r"t.dxf: the drawing's units \(\$INSUNITS 3, 'mi'\) are not lengths"):
        stackcad.import_dxf(path)
    (tmp_path / "bad.dxf").write_text("not a dxf")
    with pytest.raises(DrawingError, match="bad.dxf: not readable as DXF"):
        stackcad.import_dxf(tmp_path / "bad.dxf")


def test_colours_are_bodies_true_colour_and_aci_alike(tmp_path):
    from ezdxf import colors

    def draw(msp):
        msp.add_circle((20, 20), 10, dxfattribs={"layer": "sheet 0", "color": 1})  # ACI red
        red = msp.add_circle((20, 20), 5, dxfattribs={"layer": "sheet 1"})
        red.dxf.true_color = colors.rgb2int((255, 0, 0))  # the same red
        msp.add_circle((20, 20), 3, dxfattribs={"layer": "sheet 2", "color": 5})  # blue
    stack = stackcad.import_dxf(dxf(tmp_path, draw))
    assert body_parts(stack) == [1, 2]


# -- STEP --------------------------------------------------------------------------------------


def coloured(box, label, colour):
    box.label, box.color = label, Color(colour)
    return box


def test_step_thickness_labels_and_refusals(tmp_path, dial_files, modelled):
    from build123d import export_step

    stack = stackcad.import_step(dial_files["step"], thickness=3)
    assert stack.thicknesses == [3, 3, 3]
    with pytest.raises(DrawingError, match=r"dial.step: the assembly is 9.000 mm tall, not a whole number of 2 mm sheets"):
        stackcad.import_step(dial_files["step"], thickness=2)
    # labels sanitised and made unique; sheets of different thicknesses from the heights
    a = coloured(Box(20, 20, 2, align=MIN), "plate #1", "red")
    b = coloured(Pos(0, 0, 2) * Box(10, 10, 4, align=MIN), "plate #1", "red")
    c = coloured(Pos(12, 0, 2) * Box(5, 5, 4, align=MIN), "", "blue")
    export_step(Compound(children=[a, b, c]), str(tmp_path / "twins.step"))
    twins = stackcad.import_step(tmp_path / "twins.step")
    assert [p.name for p in twins.parts] == ["plate_1", "plate_1-2", "solid"]  # the file says 'plate #1' twice
    assert twins.thicknesses == pytest.approx([2, 4])
    assert body_parts(twins) == [1, 2]
    # a sphere is no prism: the stack's own error, naming the file and the part
    ball = coloured(Pos(40, 10, 10) * Sphere(5), "ball", "green")
    export_step(Compound(children=[coloured(Box(50, 20, 3, align=MIN), "plate", "red"), ball]), str(tmp_path / "ball.step"))
    with pytest.raises(PartError, match=r"ball.step: part 'ball'"):
        stackcad.import_step(tmp_path / "ball.step", stack=Stack(sheets=5, thickness=3, size=(60, 30)))


def test_step_without_colours_welds_what_touches(tmp_path):
    from build123d import export_step

    a, b = Box(20, 20, 3, align=MIN), Pos(30, 0, 0) * Box(10, 10, 3, align=MIN)
    a.label, b.label = "left", "right"
    export_step(Compound(children=[a, b]), str(tmp_path / "plain.step"))
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no 'none has a colour' warning for a file
        stack = stackcad.import_step(tmp_path / "plain.step")
    assert [p.name for p in stack.parts] == ["left", "right"] and body_parts(stack) == [1, 1]


def test_stack_add_takes_the_childrens_names():
    stack = Stack(sheets=2, thickness=3, size=(60, 30))
    red = coloured(Box(10, 10, 3, align=MIN), "", "red")
    blue = coloured(Pos(20, 0, 0) * Box(10, 10, 3, align=MIN), "", "blue")
    stack.add(Compound(children=[red, blue]), name="pair", bodies_by="color", names=["r", "b"])
    assert [p.name for p in stack.parts] == ["r", "b"]
    with pytest.raises(BodyError, match="names= gives 1 names for 2 solids"):
        stack.add(Compound(children=[red, blue]), name="again", bodies_by="color", names=["x"])
    with pytest.raises(BodyError, match="give bodies_by='color' too"):
        stack.add(red, names=["x"])


# -- the command line --------------------------------------------------------------------------


def test_the_command_line_takes_a_thickness_for_drawings_only(tmp_path):
    path = svg(tmp_path, '<rect id="r" x="10" y="10" width="20" height="20"/>')
    result = CliRunner().invoke(main, ["build", str(path), "--thickness", "2"])
    assert result.exit_code == EXIT_OK, result.output
    assert "1 sheets (2 mm)" in result.output
    model = ROOT / "tests" / "cases" / "ok_two_sheets.py"
    result = CliRunner().invoke(main, ["build", str(model), "--thickness", "3"])
    assert result.exit_code == EXIT_ERROR and "--thickness is for drawings" in result.output
    bad = svg(tmp_path, '<path id="cut" d="M 10 10 L 50 10" fill="none" stroke="#000"/>', name="open.svg")
    result = CliRunner().invoke(main, ["build", str(bad)])
    assert result.exit_code == EXIT_ERROR and "open.svg: element 'cut' is an open path" in result.output


def test_import_stackcad_loads_no_importer():
    import subprocess
    import sys

    code = "import sys, stackcad; print(any(m.startswith(('stackcad.importers', 'svgelements', 'ezdxf')) for m in sys.modules))"
    assert subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.strip() == "False"
    assert stackcad.import_svg is stackcad.importers.import_svg


def test_model_file_error_for_a_missing_drawing(tmp_path):
    with pytest.raises(ModelFileError, match="does not exist"):
        from stackcad.cli.modelfile import load_stacks

        load_stacks(tmp_path / "none.svg")
