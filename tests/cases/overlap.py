"""Two parts share volume in sheet 0: the latch cuts 3 mm into the base."""
# expect: OverlapError | 'base' and 'latch' | sheet 0 | (28.5, 20.0) | make them disjoint
from build123d import Pos, Rectangle

from stackcad import Stack

stack = Stack(sheets=2, thickness=3, size=(100, 50), name="overlap")
stack.extrude(Pos(20, 20) * Rectangle(20, 20), sheets=0, name="base")  # x 10..30
stack.extrude(Pos(32, 20) * Rectangle(10, 10), sheets=0, name="latch")  # x 27..37
