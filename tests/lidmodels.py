"""Small boxes with lids, 3 mm sheets: the models of the plan tests (every op needed, the
lid's outline weld, the stage plan). Each function returns a fresh ``Stack``."""

from __future__ import annotations

from build123d import Circle, Pos, Rectangle

from stackcad import Stack


def boxlid() -> Stack:
    """A 60 x 40 base, a ring wall round a 40 x 20 cavity and a 60 x 40 lid: one body, whose
    cavity's surplus must come out before the lid goes on (2 stages)."""
    stack = Stack(sheets=3, thickness=3.0, size=(100, 80), name="boxlid")
    outline = Pos(50, 40) * Rectangle(60, 40)
    stack.extrude(outline, sheets=0, name="base")
    stack.extrude(outline - Pos(50, 40) * Rectangle(40, 20), sheets=1, name="wall")
    stack.extrude(outline, sheets=2, name="lid")
    return stack


def drawerbox() -> Stack:
    """A floor, walls in sheets 1-2 round a cavity with a slot at the front, a lid with a
    finger hole; all one body. A loose drawer tray in sheet 1 inside the cavity."""
    stack = Stack(sheets=4, thickness=3.0, size=(120, 90), name="drawerbox")
    outline = Pos(60, 45) * Rectangle(100, 70)
    cavity = Pos(60, 45) * Rectangle(80, 50)
    slot = Pos(60, 15) * Rectangle(30, 12)
    stack.extrude(outline, sheets=0, name="floor")
    stack.extrude(outline - cavity - slot, sheets=(1, 2), name="walls")
    stack.extrude(outline - Pos(60, 45) * Circle(6), sheets=3, name="lid")
    tray = stack.extrude(Pos(60, 47) * Rectangle(70, 40), sheets=1, name="tray")
    stack.loosen(tray)
    return stack


def slider() -> Stack:
    """A base, two rails, a loose block between them, two covers lapping over its edges."""
    stack = Stack(sheets=3, thickness=3.0, size=(100, 60), name="slider")
    stack.extrude(Pos(50, 30) * Rectangle(80, 44), sheets=0, name="base")
    for name, y in (("rail_a", 14), ("rail_b", 46)):
        stack.extrude(Pos(50, y) * Rectangle(80, 12), sheets=1, name=name)
    block = stack.extrude(Pos(50, 30) * Rectangle(20, 19.6), sheets=1, name="block")
    stack.loosen(block)
    for name, y in (("cover_a", 15), ("cover_b", 45)):
        stack.extrude(Pos(50, y) * Rectangle(80, 14), sheets=2, name=name)
    return stack


def rattle() -> Stack:
    """A closed box across 4 sheets (floor, ring wall, a lid two sheets thick), a loose puck
    in the wall's sheet."""
    stack = Stack(sheets=4, thickness=3.0, size=(80, 80), name="rattle")
    outline = Pos(40, 40) * Rectangle(50, 50)
    stack.extrude(outline, sheets=0, name="floor")
    stack.extrude(outline - Pos(40, 40) * Circle(15), sheets=1, name="wall")
    stack.extrude(outline, sheets=(2, 3), name="lid")
    puck = stack.extrude(Pos(40, 40) * Circle(10), sheets=1, name="puck")
    stack.loosen(puck)
    return stack


def perforated() -> Stack:
    """A floor with 25 air holes under a two-sheet ring wall (air hockey's floor in small):
    cut from sheet 0 up, every hole fuses the floor to the surplus over it and needs a
    release; cut with sheet 0 alone, none does."""
    stack = Stack(sheets=3, thickness=3.0, size=(80, 80), name="perforated")
    outline = Pos(40, 40) * Rectangle(70, 70)
    floor = outline
    for i in range(5):
        for j in range(5):
            floor = floor - Pos(16 + 12 * i, 16 + 12 * j) * Circle(1.5)
    stack.extrude(floor, sheets=0, name="floor")
    stack.extrude(outline - Pos(40, 40) * Rectangle(62, 62), sheets=(1, 2), name="wall")
    return stack


MODELS = {"boxlid": boxlid, "drawerbox": drawerbox, "slider": slider, "rattle": rattle, "perforated": perforated}
