"""Two parts called 'gear'."""
# expect: PartError | 'gear' | used twice | sheet 0 | (20.0, 20.0) | give each part its own name
from build123d import Circle, Pos

from stackcad import Stack

stack = Stack(sheets=2, thickness=3, size=(100, 50), name="name_twice")
stack.extrude(Pos(20, 20) * Circle(8), sheets=0, name="gear")
stack.extrude(Pos(60, 20) * Circle(8), sheets=1, name="gear")
