"""A part pokes 5 mm out of the 200 x 50 mm work area, past x = 200."""
# expect: PartError | 'tab' | sheet 1 | (202.5, 25.0) | move it inside
from build123d import Pos, Rectangle

from stackcad import Stack

stack = Stack(sheets=2, thickness=3, size=(200, 50), name="outside")
stack.extrude(Pos(195, 25) * Rectangle(20, 10), sheets=1, name="tab")  # x 185..205
