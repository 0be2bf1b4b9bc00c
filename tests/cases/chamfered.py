"""A box whose top edges are chamfered by 1 mm."""
# expect: PartError | 'bevel' | chamfered | sheet 0 | (15.5, 20.0) | chamfer
from build123d import Axis, Box, Pos, chamfer

from stackcad import Stack

stack = Stack(sheets=2, thickness=3, size=(100, 50), name="chamfered")
block = Pos(20, 20, 1.5) * Box(10, 10, 3)
stack.add(chamfer(block.edges().group_by(Axis.Z)[-1], length=1), name="bevel")
