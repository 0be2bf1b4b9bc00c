"""LightBurn projects (``.lbrn2``): one file per pen set, normally one per stage.

Layout per FORMATS.md ("LightBurn .lbrn2"): a ``LightBurnProject`` root (FormatVersion 1),
one ``<CutSetting type="Cut">`` per pen, then one ``<Shape Type="Path">`` per toolpath.
Pen ``i`` uses palette slot ``C<i>`` and priority ``i``: LightBurn runs layers in list
order, then by priority, so both encode the run order. Coordinates are mm, y up, as in the
job (identity ``XForm``). Paths are ``VertList``/``PrimList``: lines as ``L i j``, circular
arcs as cubic Béziers (``B i j``, using vertex ``i``'s ``c0`` and vertex ``j``'s ``c1``
control points) within 1e-3 mm. ``VertID``/``PrimID`` are left out (reused ids have been
reported to draw garbage).

Focus: a comment after the first says where to focus, the top of the stack in mm above the
bed (the stage's ``focus``), and where each defocused layer's focus lies (the top plus its
defocus); ``zOffset`` is from the focused top, so the two agree. ``MaterialHeight`` stays 0:
the operator focuses by hand, as README.txt says.

``kerf`` is written as 0: the planner already moved cut paths by half a kerf, and a
LightBurn kerf offset would move them again.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from typing import TYPE_CHECKING

from ..errors import ProfileError
from ..machine.profiles.machine import PEN_LIMITS
from .arcs import Arc, segments
from .las import focus_height, top_of_stack
from .units import num

if TYPE_CHECKING:
    from ..job.job import Job
    from ..job.pens import Pen, PenSet, Toolpath
    from ..machine.profiles import Machine

APP_VERSION = "1.4.00"
"""Written into the project; LightBurn reads FormatVersion, not this."""
LAYERS = PEN_LIMITS["lbrn2"]
"""Palette slots C00..C29."""


def render(job: "Job", pen_set: "PenSet", machine: "Machine") -> bytes:
    """The ``.lbrn2`` project of one pen set."""
    if len(pen_set.pens) > LAYERS:
        raise ProfileError(f"machine {machine.name} offers {machine.pens} pens, but a LightBurn project holds {LAYERS}")
    root = ET.Element(
        "LightBurnProject",
        {"AppVersion": APP_VERSION, "FormatVersion": "1", "MaterialHeight": "0", "MirrorX": "False", "MirrorY": "False"},
    )
    root.append(ET.Comment(f" {job.name}: stage {pen_set.stage_number}, set {pen_set.number}; material {job.material} "))
    root.append(ET.Comment(f" {focus_note(job, pen_set, machine)} "))
    for pen in pen_set.pens:
        root.append(_cut_setting(pen, machine))
    for pen in pen_set.pens:
        for path in pen.paths:
            root.append(_shape(pen, path))
    ET.indent(root)
    return ET.tostring(root, encoding="utf-8", xml_declaration=True) + b"\n"


def focus_note(job: "Job", pen_set: "PenSet", machine: "Machine") -> str:
    """Where to focus for the set, and where each defocused layer's focus lies (mm above the bed)."""
    top = top_of_stack(job, pen_set)
    text = f"focus: the top of the stack, {num(top)} mm above the bed"
    for pen in pen_set.pens:
        if pen.z_offset:
            if machine.per_pen_z:
                how = f"zOffset {num(machine.z_sign * pen.z_offset)}"
            else:
                how = f"table lowered {num(-pen.z_offset)} mm by hand"
            text += f"; {pen.name}: {how}, focus {num(focus_height(job, pen_set, pen))} mm above the bed"
    return text


def _cut_setting(pen: "Pen", machine: "Machine") -> ET.Element:
    z = machine.z_sign * pen.z_offset if machine.per_pen_z else 0.0
    values = {
        "index": str(pen.index),
        "name": pen.name,
        "minPower": num(pen.power),
        "maxPower": num(pen.power),  # constant power: the speed model assumes it
        "speed": num(pen.speed),  # mm/s
        "numPasses": str(pen.passes),
        "zOffset": num(z),
        "priority": str(pen.index),
        "runBlower": str(int(pen.air)),
        "PPI": str(pen.ppi),
        "enablePPI": "1",
        "kerf": "0",
    }
    setting = ET.Element("CutSetting", {"type": "Cut"})
    for key, value in values.items():
        ET.SubElement(setting, key, {"Value": value})
    return setting


def _shape(pen: "Pen", path: "Toolpath") -> ET.Element:
    verts, prims = vert_prim_lists(path)
    shape = ET.Element("Shape", {"Type": "Path", "CutIndex": str(pen.index)})
    ET.SubElement(shape, "XForm").text = "1 0 0 1 0 0"
    ET.SubElement(shape, "VertList").text = verts
    ET.SubElement(shape, "PrimList").text = prims
    return shape


def vert_prim_lists(path: "Toolpath") -> tuple[str, str]:
    """``VertList`` and ``PrimList`` text for one toolpath."""
    starts: list[tuple[float, float]] = []
    c0: dict[int, tuple[float, float]] = {}  # control leaving vertex i
    c1: dict[int, tuple[float, float]] = {}  # control arriving at vertex j
    prims: list[tuple[str, int]] = []  # (L or B, start vertex); each ends at the next vertex
    for seg in segments(path.points, path.closed):
        curves = seg.beziers() if isinstance(seg, Arc) else [(seg.start, None, None, seg.end)]
        for start, a, b, _ in curves:
            i = len(starts)
            starts.append(start)
            if a is not None:
                c0[i], c1[i + 1] = a, b
            prims.append(("B" if a is not None else "L", i))
    if path.closed:
        if len(starts) in c1:
            c1[0] = c1.pop(len(starts))  # the closing curve arrives back at vertex 0
    else:
        starts.append(path.points[-1])
    count = len(starts)
    verts = []
    for i, (x, y) in enumerate(starts):
        text = f"V{num(x)} {num(y)}"
        if i in c0:
            text += f"c0x{num(c0[i][0])}c0y{num(c0[i][1])}"
        if i in c1:
            text += f"c1x{num(c1[i][0])}c1y{num(c1[i][1])}"
        verts.append(text)
    prim_text = "".join(f"{kind}{i} {(i + 1) % count}" for kind, i in prims)
    return "".join(verts), prim_text
