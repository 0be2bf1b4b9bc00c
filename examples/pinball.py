"""A pinball table with a spring-loaded plunger (LaserStacker, Figure 1a: 10 min).

Three 3 mm sheets on a 120 x 170 mm table with an arched top. Sheet 0 is the playfield;
sheets 1-2 its rim, the plunger lane's wall, the inlane guides, two slingshots and three
bumpers, all welded to it. Loose in sheet 1: two flippers, each turning on an axle under
a cover (the paper's axle with cover), and the plunger in its lane: a head with a grip
on top (sheet 2) and a flexure spring, cut in one piece with the head, whose foot stops
1 mm short of the rim. Pull the grip down until the spring presses on the rim, let go,
and it shoots the ball up the lane. Both mechanisms are stackcad.masters.

The rim stands 1.5 mm in from the playfield's edge, leaving a lip around the table.

    stackcad build examples/pinball.py -o out/pinball
"""

import math

from build123d import Circle, Polygon, Pos, Rectangle, Rot, fillet

from stackcad import Stack
from stackcad.masters import axle_with_cover, flexure_spring

stack = Stack(sheets=3, thickness=3.0, size=(130, 192), name="pinball")


def box(x0, y0, x1, y1):
    """A rectangle from its corners."""
    return Pos((x0 + x1) / 2, (y0 + y1) / 2) * Rectangle(x1 - x0, y1 - y0)


def table(inset: float):
    """The table's outline (a rectangle under a half-circle arch), ``inset`` mm in."""
    return box(5 + inset, 20 + inset, 125 - inset, 130) + Pos(65, 130) * Circle(60 - inset)


# sheet 0: the playfield; sheets 1-2: the rim, 5 mm wide
stack.extrude(table(0), sheets=0, name="playfield")
stack.extrude(table(1.5) - table(6.5), sheets=(1, 2), name="rim")

# the plunger lane's wall, the inlane guides above the flippers, slingshots and bumpers
stack.extrude(box(101, 26.5, 104, 116) + Pos(102.5, 116) * Circle(1.5), sheets=(1, 2), name="lane_wall")
for name, a, b in (("guide_left", (11, 80), (23, 60)), ("guide_right", (101, 80), (89, 60))):
    length, angle = math.dist(a, b), math.degrees(math.atan2(b[1] - a[1], b[0] - a[0]))
    mid = ((a[0] + b[0]) / 2, (a[1] + b[1]) / 2)
    guide = Pos(*mid) * Rot(0, 0, angle) * Rectangle(length + 4, 3) + Pos(*b) * Circle(1.5)
    stack.extrude((guide & table(6.5)) - box(101, 0, 130, 192), sheets=(1, 2), name=name)  # butts on the walls
for name, corners in (("sling_left", ((22, 70), (22, 90), (33, 74))), ("sling_right", ((88, 70), (88, 90), (77, 74)))):
    stack.extrude(fillet(Polygon(*corners, align=None).vertices(), 2.5), sheets=(1, 2), name=name)
for i, (x, y) in enumerate(((42, 145), (65, 162), (86, 140))):
    stack.extrude(Pos(x, y) * Circle(6), sheets=1, name=f"bumper_{i}")
    stack.extrude(Pos(x, y) * Circle(4), sheets=2, name=f"bumper_{i}_cap")

# the flippers: each turns on the paper's axle with cover, welded to the playfield below
# and to its cover above. The planner welds the axle down with the paper's spiral (6.3 mm of
# weld, 9.2 N), not along its circle (12.6 mm, 18.5 N), so that no release trims the
# flipper's bore; stack.weld(..., spiral=False) trades the size back for the strength.
for side, pivot, angle in (("left", (30, 48), -25), ("right", (80, 48), 205)):
    tip = (pivot[0] + 22 * math.cos(math.radians(angle)), pivot[1] + 22 * math.sin(math.radians(angle)))
    bar = Pos((pivot[0] + tip[0]) / 2, (pivot[1] + tip[1]) / 2) * Rot(0, 0, angle) * Rectangle(22, 6)
    axle = axle_with_cover(stack, pivot, radius=2, sheets=1, cover_size=9, name=f"axle_{side}")
    axle.host(Pos(*pivot) * Circle(5.5) + bar + Pos(*tip) * Circle(3), name=f"flipper_{side}")

# the plunger: a head with a grip, pushed back by a flexure spring whose anchor pad is a
# foot standing 1 mm above the rim. The whole plunger is loose, so nothing under it needs
# cutting away; pull the grip and the foot meets the rim, let go and the spring fires.
# 14 beams of 0.9 mm: 0.42 N/mm over 4.5 mm of travel (spring.stiffness, .max_travel).
spring = flexure_spring(stack, (111.25, 27.5), sheet=1, angle=90, beams=14, span=11.5, width=0.9, gap=1.0, name="plunger")
head_y = spring.end[1]
head = stack.extrude(box(105, head_y, 117.5, head_y + 8), sheets=1, name="plunger_head")
grip = stack.extrude(box(106.5, head_y + 2, 116, head_y + 6.5), sheets=2, name="plunger_grip")
stack.loosen(spring.parts["spring"])  # free of the playfield...
stack.loosen(head)
stack.weld(head, spring.parts["spring"], grip)  # ...but one piece with its head and grip
