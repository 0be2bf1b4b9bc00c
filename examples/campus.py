"""An architectural model of a university campus (LaserStacker, Figure 1b: 7 min).

The paper's first class of objects: a pyramid. Every sheet's material stands on material
of the sheet below, so the whole model is one welded body and needs no heals. Four 3 mm
sheets on a 240 x 160 mm site: a main building with three wings and a raised centre, a
round lecture hall stepping up like a dome, a library with a roof box, a tower through
all four sheets, a hexagonal pavilion and a row of trees along the lawn.

    stackcad build examples/campus.py -o out/campus
"""

from build123d import Circle, Pos, Rectangle, RectangleRounded, RegularPolygon

from stackcad import Stack

stack = Stack(sheets=4, thickness=3.0, size=(240, 160), name="campus")

# sheet 0: the site, one plate with rounded corners
stack.extrude(Pos(120, 80) * RectangleRounded(232, 152, 8), sheets=0, name="site")

# the main building: a long range along the north edge with three wings to the south,
# two storeys (sheets 1-2); its centre block rises one more (sheet 3)
main = Pos(105, 128) * Rectangle(150, 20)
for x in (45, 105, 165):
    main += Pos(x, 106) * Rectangle(18, 26)
stack.extrude(main, sheets=(1, 2), name="main_building")
stack.extrude(Pos(105, 128) * Rectangle(40, 14), sheets=3, name="main_roof")

# the lecture hall: a drum that steps in at every sheet
for sheet, radius in ((1, 20), (2, 15), (3, 9)):
    stack.extrude(Pos(200, 48) * Circle(radius), sheets=sheet, name=f"hall_{sheet}")

# the library: a block of two storeys with a plant room on the roof
stack.extrude(Pos(60, 40) * Rectangle(56, 34), sheets=(1, 2), name="library")
stack.extrude(Pos(66, 40) * Rectangle(22, 16), sheets=3, name="library_roof")

# the tower: square, through all four sheets, on a wider podium
stack.extrude(Pos(212, 124) * Rectangle(26, 26), sheets=1, name="tower_podium")
stack.extrude(Pos(212, 124) * Rectangle(14, 14), sheets=(2, 3), name="tower")

# a hexagonal pavilion on the lawn
stack.extrude(Pos(138, 50) * RegularPolygon(12, 6), sheets=1, name="pavilion")
stack.extrude(Pos(138, 50) * RegularPolygon(6, 6), sheets=2, name="pavilion_roof")

# trees along the path between the library and the lawn
for i, x in enumerate(range(22, 112, 15)):
    stack.extrude(Pos(x, 72) * Circle(3.5), sheets=1, name=f"tree_{i}")
