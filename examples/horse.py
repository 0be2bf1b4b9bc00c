"""A mechanical horse toy with a pair of gears (LaserStacker, Figure 12b: 2.5 min).

Three 3 mm sheets. Sheet 0 is the stand under the gearbox; sheet 1 its wall and two
meshing spur gears, each turning on an axle welded to the stand; sheet 2 the horse, whose
body closes the gearbox and holds the axles' tops. Each gear shows through a ring-shaped
window in the horse's side and carries a knob in it: turn the big gear by its knob and
the small one turns the other way, one and a half times as fast.

The horse is bigger than the stand (head, tail and legs stick out), and its body lies
over the gaps between the gears' teeth. Those gaps are surplus that could never come out
once the horse is on top, so the job runs in two stages, as in the paper: cut the stand,
the wall and the gears, take out the surplus between the gears, then lay the top sheet
on and cut the horse.

    stackcad build examples/horse.py -o out/horse
"""

from bd_warehouse.gear import SpurGearPlan
from build123d import Circle, Polygon, Pos, Rectangle, RectangleRounded

from stackcad import Stack

stack = Stack(sheets=3, thickness=3.0, size=(150, 120), name="horse")

# the gears: module 2, 18 and 12 teeth, a little play at the mesh
MODULE, TEETH_A, TEETH_B, PLAY = 2.0, 18, 12, 0.4
A = (55.0, 55.0)
B = (A[0] + MODULE * (TEETH_A + TEETH_B) / 2 + PLAY, A[1])
gears = {
    # name: (centre, teeth, axle radius, cap radius, window radius, knob radius)
    "a": (A, TEETH_A, 3.0, 6.0, 13.0, 2.8),
    "b": (B, TEETH_B, 2.5, 4.5, 8.5, 1.7),
}

# sheet 0: the stand, and sheet 1: the gearbox wall around both gears
stand = Pos(67, 55) * RectangleRounded(78, 54, 8)
chamber = Pos(*A) * Circle(MODULE * TEETH_A / 2 + MODULE + 1.5) + Pos(*B) * Circle(MODULE * TEETH_B / 2 + MODULE + 1.5)
chamber += Pos((A[0] + B[0]) / 2, A[1]) * Rectangle(B[0] - A[0], 2 * (MODULE * TEETH_B / 2 + MODULE + 1.5))
stack.extrude(stand, sheets=0, name="stand")
stack.extrude(stand - chamber, sheets=1, name="wall")

# sheet 2: the horse, body over the gearbox, with a window over each gear
horse = Pos(67, 55) * RectangleRounded(90, 66, 14)  # body
neck_and_head = ((94, 86), (108, 110), (116, 114), (122, 113), (140, 100), (146, 92), (142, 86), (130, 88), (118, 92), (112, 70))
horse += Polygon(*neck_and_head, align=None)
horse += Polygon((114, 112), (116.5, 117.5), (118.5, 117.5), (121, 112), align=None)  # ear
for x, y in ((95, 93), (99, 100), (103, 107)):
    horse += Pos(x, y) * Circle(3.5)  # mane
tail = ((26, 82), (14, 80), (6, 68), (4, 50), (8, 40), (12, 44), (12, 60), (18, 70), (26, 72))
horse += Polygon(*tail, align=None)
for x in (30, 44, 90, 104):
    horse += Pos(x, 14) * Rectangle(8, 24)  # legs
    horse += Pos(x + 1, 4) * RectangleRounded(11, 6, 2)  # hooves
horse -= Pos(134, 99) * Circle(2.2)  # eye
for centre, teeth, axle, cap, window, knob in gears.values():
    horse -= Pos(*centre) * Circle(window)
stack.extrude(horse, sheets=2, name="horse")

for name, (centre, teeth, axle, cap, window, knob) in gears.items():
    # the gear turns on an axle welded to the stand below and to a cap in the horse above
    # (stackcad.masters' gears and axle_with_cover were not ready yet: built by hand here)
    # the small gear turns half a tooth so that its gaps face the big gear's teeth
    turn = 180 / teeth if name == "b" else 0
    outline = Pos(*centre) * SpurGearPlan(module=MODULE, tooth_count=teeth, pressure_angle=20, rotation=turn)
    hole = Pos(*centre) * Circle(axle)
    gear = stack.extrude(outline - hole, sheets=1, name=f"gear_{name}")
    stack.extrude(hole, sheets=1, name=f"axle_{name}")
    stack.extrude(Pos(*centre) * Circle(cap), sheets=2, name=f"cap_{name}")
    # a knob on the gear, riding in the window between the cap and the horse
    handle = stack.extrude(Pos(centre[0], centre[1] + (cap + window) / 2) * Circle(knob), sheets=2, name=f"knob_{name}")
    stack.loosen(gear)
    stack.weld(gear, handle)
