"""A box whose top edges are rounded (r = 1 mm): a laser cannot cut a rounded top."""
# expect: PartError | 'pebble' | filleted | sheet 0 | (15.3, 20.0) | fillet
from build123d import Axis, Box, Pos, fillet

from stackcad import Stack

stack = Stack(sheets=2, thickness=3, size=(100, 50), name="filleted")
block = Pos(20, 20, 1.5) * Box(10, 10, 3)
stack.add(fillet(block.edges().group_by(Axis.Z)[-1], radius=1), name="pebble")
