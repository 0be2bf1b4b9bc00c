"""A model script that is not valid Python (line 8)."""
# expect: SyntaxError | line 8
from build123d import Pos, Rectangle

from stackcad import Stack

stack = Stack(sheets=2, thickness=3, size=(100, 50), name="syntax_error")
stack.extrude(Pos(50, 25) * Rectangle(30, 20), sheets=0, name="plate"
