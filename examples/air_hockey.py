"""A table-top air hockey rink (LaserStacker, Figure 12c).

The paper's first class of objects: a pyramid, so no heals. Three 3 mm sheets: the rink's
floor with a grid of air holes (sheet 0), its rounded wall with a goal at each end
(sheets 1-2, welded to the floor, set in from the floor's edge by a small lip), and the
puck and two mallets, loose on the floor (sheet 1), each mallet with a knob to hold it by
(sheet 2). Air holes stay clear of the loose pieces: a hole cut under a mallet would also
cut through the mallet.

    stackcad build examples/air_hockey.py -o out/air_hockey
"""

from build123d import Circle, Pos, Rectangle, RectangleRounded

from stackcad import Stack

WIDTH, LENGTH, WALL, GOAL, LIP = 110.0, 190.0, 6.0, 36.0, 1.5
stack = Stack(sheets=3, thickness=3.0, size=(WIDTH + 10, LENGTH + 10), name="air_hockey")
cx, cy = stack.center

# the floor, with air holes on a 15 mm grid
floor = Pos(cx, cy) * RectangleRounded(WIDTH, LENGTH, 14)
puck_at, mallets_at = (cx, cy), [(cx, cy - 55), (cx, cy + 55)]
loose = [(puck_at, 10.0)] + [(at, 13.0) for at in mallets_at]
for i in range(-3, 4):
    for j in range(-5, 6):
        x, y = cx + 15 * i, cy + 15 * j
        if all((x - ax) ** 2 + (y - ay) ** 2 > (r + 4) ** 2 for (ax, ay), r in loose):
            floor -= Pos(x, y) * Circle(0.8)
stack.extrude(floor, sheets=0, name="floor")

# the wall: the floor's outline less the rink, open at both goals
outside = Pos(cx, cy) * RectangleRounded(WIDTH - 2 * LIP, LENGTH - 2 * LIP, 14 - LIP)
rink = Pos(cx, cy) * RectangleRounded(WIDTH - 2 * (LIP + WALL), LENGTH - 2 * (LIP + WALL), 14 - LIP - WALL)
wall = outside - rink
for end in (-1, 1):
    wall -= Pos(cx, cy + end * (LENGTH / 2 - LIP - WALL / 2)) * Rectangle(GOAL, WALL + 1)
stack.extrude(wall, sheets=(1, 2), name="wall")

# the puck and two mallets, loose on the floor
puck = stack.extrude(Pos(*puck_at) * Circle(10), sheets=1, name="puck")
stack.loosen(puck)
for k, at in enumerate(mallets_at):
    mallet = stack.extrude(Pos(*at) * Circle(13), sheets=1, name=f"mallet_{k}")
    stack.extrude(Pos(*at) * Circle(6), sheets=2, name=f"mallet_{k}_knob")  # welds to its mallet
    stack.loosen(mallet, "floor")
