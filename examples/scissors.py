"""The paper's scissors (LaserStacker, Figures 2-4): three 2.8 mm sheets, 200 x 50 mm.

Sheet 0 holds the bottom blade, sheet 1 the top blade (the same outline) and the axle
it turns on, sheet 2 the cover that keeps the top blade on. The axle is welded to the
bottom blade and to the cover; the top blade is loose from all three.

    stackcad build examples/scissors.py -o out/scissors
"""

from build123d import Circle, Pos, Rectangle, Polygon

from stackcad import Stack

PIVOT = (112.0, 25.0)
AXLE_RADIUS = 4.0

stack = Stack(sheets=3, thickness=2.8, size=(200, 50), name="scissors")

# one blade: finger ring, shank and a tapered blade ending in a point
ring = Pos(32, 25) * (Circle(15) - Circle(9.5))
shank = Pos(70, 25) * Rectangle(50, 12)
blade = Polygon((92, 19), (118, 18), (192, 24.2), (192, 25.4), (118, 31.5), (92, 31), align=None)
outline = ring + shank + blade
axle_hole = Pos(*PIVOT) * Circle(AXLE_RADIUS)

bottom_blade = stack.extrude(outline, sheets=0, name="bottom_blade")
top_blade = stack.extrude(outline - axle_hole, sheets=1, name="top_blade")
axle = stack.extrude(axle_hole, sheets=1, name="axle")
cover = stack.extrude(Pos(*PIVOT) * Rectangle(18, 10), sheets=2, name="cover")

# touching parts weld by default; the top blade must turn freely
stack.loosen(top_blade)
