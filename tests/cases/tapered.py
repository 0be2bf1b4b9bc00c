"""A drafted extrusion: its side faces lean 10 degrees inwards."""
# expect: PartError | 'wedge' | tapered | sheet 0 | (15.3, 20.0) | remove the taper
from build123d import Pos, Rectangle, extrude

from stackcad import Stack

stack = Stack(sheets=2, thickness=3, size=(100, 50), name="tapered")
stack.add(extrude(Pos(20, 20) * Rectangle(10, 10), amount=3, taper=10), name="wedge")
