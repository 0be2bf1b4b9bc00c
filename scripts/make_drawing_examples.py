"""Write examples/dial.dxf and examples/dial.step: the dial of examples/dial.svg, drawn the
way a CAD user would, for ``stackcad build examples/dial.dxf`` and ``... dial.step``.

    python scripts/make_drawing_examples.py

The dial: a 90 x 60 mm base plate with rounded corners (r 6) and a hanger hole (r 3), a
red dial (r 20) turning on a blue axle (r 4), and a blue cap (a 12 mm square turned 45°)
over the axle; three 3 mm sheets. tests/test_importers.py writes the same files with these
functions and compares them with the dial modelled in build123d.
"""

from __future__ import annotations

import math
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
CENTRE = (50.0, 35.0)
BASE = (5.0, 5.0, 95.0, 65.0)  # x0, y0, x1, y1
CORNER = 6.0
HANGER = ((14.0, 56.0), 3.0)
DIAL, AXLE, CAP = 20.0, 4.0, 12.0


def cap_corners() -> list[tuple[float, float]]:
    """The cap: a CAP mm square turned 45° about the centre."""
    h = CAP / math.sqrt(2)
    cx, cy = CENTRE
    return [(cx + h, cy), (cx, cy + h), (cx - h, cy), (cx, cy - h)]


def dial_dxf(path, units: str = "mm", layers: dict[str, str] | None = None) -> Path:
    """The dial as a DXF: the base plate a chain of LINEs and ARCs, CIRCLEs for the holes,
    the dial and the axle, the cap a closed LWPOLYLINE in true colour; layers 'sheet 0',
    'sheet 1', 'sheet 2' (renamed by ``layers``); ``units`` 'mm' or 'in' ($INSUNITS)."""
    import ezdxf
    from ezdxf import colors

    layers = layers or {}
    s = {"mm": 1.0, "in": 1 / 25.4}[units]
    doc = ezdxf.new("R2010", units={"mm": 4, "in": 1}[units])
    for name in ("sheet 0", "sheet 1", "sheet 2"):
        doc.layers.add(layers.get(name, name), color=5)  # blue: BYLAYER entities are blue
    msp = doc.modelspace()
    x0, y0, x1, y1 = BASE
    r = CORNER
    on = {"layer": layers.get("sheet 0", "sheet 0")}
    for a, b in (((x0 + r, y0), (x1 - r, y0)), ((x1, y0 + r), (x1, y1 - r)), ((x1 - r, y1), (x0 + r, y1)), ((x0, y1 - r), (x0, y0 + r))):
        msp.add_line((a[0] * s, a[1] * s), (b[0] * s, b[1] * s), dxfattribs=on)
    for (cx, cy), start in (((x1 - r, y0 + r), 270), ((x1 - r, y1 - r), 0), ((x0 + r, y1 - r), 90), ((x0 + r, y0 + r), 180)):
        msp.add_arc((cx * s, cy * s), r * s, start, start + 90, dxfattribs=on)
    (hx, hy), hr = HANGER
    msp.add_circle((hx * s, hy * s), hr * s, dxfattribs=on)
    cx, cy = CENTRE
    mid = {"layer": layers.get("sheet 1", "sheet 1")}
    msp.add_circle((cx * s, cy * s), DIAL * s, dxfattribs={**mid, "color": 1})  # red: loose
    msp.add_circle((cx * s, cy * s), AXLE * s, dxfattribs={**mid, "color": 1})  # the dial's hole
    msp.add_circle((cx * s, cy * s), AXLE * s, dxfattribs=mid)  # the axle, blue by layer
    cap = msp.add_lwpolyline([(x * s, y * s) for x, y in cap_corners()], close=True,
                             dxfattribs={"layer": layers.get("sheet 2", "sheet 2")})
    cap.dxf.true_color = colors.rgb2int((0, 0, 255))
    path = Path(path)
    doc.saveas(path)
    return path


def dial_solids():
    """The dial as labelled, coloured build123d solids: (base, dial, axle, cap)."""
    from build123d import Circle, Color, Polygon, Pos, RectangleRounded, extrude

    x0, y0, x1, y1 = BASE
    base_sketch = Pos((x0 + x1) / 2, (y0 + y1) / 2) * RectangleRounded(x1 - x0, y1 - y0, CORNER)
    base_sketch -= Pos(*HANGER[0]) * Circle(HANGER[1])
    base = extrude(base_sketch, 3)
    dial = Pos(0, 0, 3) * extrude(Pos(*CENTRE) * (Circle(DIAL) - Circle(AXLE)), 3)
    axle = Pos(0, 0, 3) * extrude(Pos(*CENTRE) * Circle(AXLE), 3)
    cap = Pos(0, 0, 6) * extrude(Polygon(*cap_corners(), align=None), 3)
    blue, red = Color(0.23, 0.44, 0.82), Color(0.82, 0.23, 0.23)
    for solid, label, colour in ((base, "base plate", blue), (dial, "dial", red), (axle, "axle", blue), (cap, "cap", blue)):
        solid.label, solid.color = label, colour
    return base, dial, axle, cap


def dial_step(path) -> Path:
    """The dial as a STEP assembly: the base plate, and a sub-assembly 'turning' of the dial,
    the axle and the cap; labels are part names, colours are bodies."""
    from build123d import Compound, export_step

    base, dial, axle, cap = dial_solids()
    turning = Compound(children=[dial, axle, cap], label="turning")
    path = Path(path)
    export_step(Compound(children=[base, turning], label="dial"), str(path))
    return path


if __name__ == "__main__":
    print(dial_dxf(ROOT / "examples" / "dial.dxf"))
    print(dial_step(ROOT / "examples" / "dial.step"))
