"""A little robot whose arms swing at the shoulders (LaserStacker, Figure 12a: 2.5 min).

Three 3 mm sheets. Sheet 0 is the robot's silhouette: antenna, head, neck, torso, legs
and feet. Sheet 1 adds the face plate, the chest panel, the feet's toe caps and the two
arms; sheet 2 the eyes, the mouth, the chest's display and buttons, and a cover on each
shoulder. Each arm turns on the paper's axle with cover (``stackcad.masters``), welded
to the torso below and to its cover above: the arms are loose, everything else is one
welded body.

The paper's robot is a plain pyramid (no heals). Here the shoulder covers go on in a second
stage, after the arms and axles are cut: in one stage the axle's cut would pass through the
cover, and its heal would bridge the gap the release beside it doubles, over the arm's
clearance (docs/process.md). Each cover is welded to its axle by a ring healed inside the
cover. Each arm is cut lying on the torso, inside its outline: an arm reaching past the
torso's edge would be cut through by the torso's outline in sheet 0.

    stackcad build examples/robot.py -o out/robot
"""

from build123d import Circle, Pos, Rectangle, RectangleRounded

from stackcad import Stack
from stackcad.masters import axle_with_cover

stack = Stack(sheets=3, thickness=3.0, size=(110, 140), name="robot")
X = 55.0  # the robot's axis of symmetry


def pair(dx: float):
    """The x of a left and a right feature, ``dx`` either side of the axis."""
    return (X - dx, X + dx)


# sheet 0: the silhouette
silhouette = Pos(X, 56) * RectangleRounded(60, 48, 6)  # torso
silhouette += Pos(X, 83) * Rectangle(16, 8)  # neck
silhouette += Pos(X, 100) * RectangleRounded(44, 32, 6)  # head
silhouette += Pos(X, 121) * Rectangle(3, 10)  # antenna
silhouette += Pos(X, 128) * Circle(4)
for x in pair(24):
    silhouette += Pos(x, 100) * RectangleRounded(6, 14, 2)  # ears
for x in pair(12):
    silhouette += Pos(x, 23) * Rectangle(12, 22)  # legs
    silhouette += Pos(x + (x - X) * 0.15, 10) * RectangleRounded(24, 10, 3)  # feet
stack.extrude(silhouette, sheets=0, name="robot")

# sheet 1: face, chest, toe caps
stack.extrude(Pos(X, 100) * RectangleRounded(36, 24, 4), sheets=1, name="face")
stack.extrude(Pos(X, 57) * RectangleRounded(32, 34, 3), sheets=1, name="chest")
for side, x in zip(("left", "right"), pair(12)):
    stack.extrude(Pos(x + (x - X) * 0.15, 10) * RectangleRounded(18, 6, 2), sheets=1, name=f"{side}_toe")

# sheet 1: the arms, hanging from the shoulders along the torso's sides, each turning on
# the paper's axle with cover: the axle is welded to the torso below and to the cover above.
# The planner welds each axle to the torso with the paper's spiral (11.8 mm of weld, 17.3 N),
# not along its circle (15.7 mm, 23.1 N): a circle weld's release would trim the arm's bore,
# while the spiral leaves the kerf as the only clearance. stack.weld(..., spiral=False) trades back.
PIVOT_Y = 72.0
for side, x in zip(("left", "right"), pair(23)):
    shoulder = axle_with_cover(stack, (x, PIVOT_Y), radius=2.5, sheets=1, cover_size=9, name=f"{side}_axle")
    arm = Pos(x, PIVOT_Y) * Circle(6) + Pos(x, 54) * Rectangle(10, 36)  # shoulder and arm
    shoulder.host(arm - Pos(x, 36.5) * Rectangle(4, 5), name=f"{side}_arm")  # with a claw; loose

# sheet 2: eyes, mouth, display and buttons
for side, x in zip(("left", "right"), pair(8)):
    stack.extrude(Pos(x, 104) * Circle(4.5), sheets=2, name=f"{side}_eye")
stack.extrude(Pos(X, 93) * Rectangle(18, 4), sheets=2, name="mouth")
stack.extrude(Pos(X, 51) * RectangleRounded(22, 12, 2), sheets=2, name="display")
for i, x in enumerate((X - 8, X, X + 8)):
    stack.extrude(Pos(x, 66) * Circle(2.5), sheets=2, name=f"button_{i}")
