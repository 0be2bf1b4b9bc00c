"""A sketch drawn on the vertical XZ plane."""
# expect: SketchError | 'fin' | sheet 1 | not horizontal | (20.0, 0.0) | draw it on Plane.XY
from build123d import Plane, Pos, Rectangle

from stackcad import Stack

stack = Stack(sheets=2, thickness=3, size=(100, 50), name="not_horizontal")
stack.extrude(Plane.XZ * Pos(20, 10) * Rectangle(10, 4), sheets=1, name="fin")
