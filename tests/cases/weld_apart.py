"""A weld asked between parts that do not overlap: the error names the request and its line, and says to move them."""
# expect: PlanError | weld_apart.py:10 | stack.weld('left', 'right') cannot be made | sheet 1 at (70.0, 30.0) | move the parts
from build123d import Pos, Rectangle

from stackcad import Stack

stack = Stack(sheets=2, thickness=3, size=(100, 60), name="apart")
left = stack.extrude(Pos(20, 30) * Rectangle(20, 20), sheets=0, name="left")
right = stack.extrude(Pos(70, 30) * Rectangle(20, 20), sheets=1, name="right")
stack.weld(left, right)
