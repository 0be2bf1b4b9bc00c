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

from build123d import Circle, Polygon, Pos, Rectangle, RectangleRounded

from stackcad import Stack
from stackcad.masters import axle_with_cover, gear_pair

stack = Stack(sheets=3, thickness=3.0, size=(150, 120), name="horse")

# the gears: module 2, 18 and 12 teeth, meshing with the backlash the kerf needs
MODULE, A = 2.0, (55.0, 55.0)
KNOBS = {"driver": 2.8, "driven": 1.7}  # knob radius on each gear
WINDOWS = {"driver": 13.0, "driven": 8.5}  # radius of the window in the horse over each gear
COVERS = {"driver": 6.0, "driven": 4.5}  # radius of each axle's cover, inside its window

# sheet 0: the stand; sheet 1: the gears, and the gearbox wall around them
stand = Pos(67, 55) * RectangleRounded(78, 54, 8)
stack.extrude(stand, sheets=0, name="stand")
pair = gear_pair(stack, A, module=MODULE, teeth=(18, 12), sheets=1, bores=(3.0, 2.5), name="gear")
B = pair.driven.center
ra, rb = pair.driver.addendum_radius + 1.5, pair.driven.addendum_radius + 1.5
chamber = Pos(*A) * Circle(ra) + Pos(*B) * Circle(rb) + Pos((A[0] + B[0]) / 2, A[1]) * Rectangle(B[0] - A[0], 2 * rb)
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
for gear in (pair.driver, pair.driven):
    horse -= Pos(*gear.center) * Circle(WINDOWS[gear.name.split(".")[-1]])
stack.extrude(horse, sheets=2, name="horse")

for role, gear in (("driver", pair.driver), ("driven", pair.driven)):
    # each gear turns on the paper's axle with cover: welded to the stand below, its cover
    # a disc in the middle of the window in the horse
    axle_with_cover(stack, gear, cover_size=2 * COVERS[role], name=f"axle_{role}")
    # a knob on the gear, riding in the window between the cover and the horse
    x, y = gear.center
    knob = stack.extrude(Pos(x, y + (COVERS[role] + WINDOWS[role]) / 2) * Circle(KNOBS[role]), sheets=2, name=f"knob_{role}")
    stack.weld(pair.parts[role], knob)
