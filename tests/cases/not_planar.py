"""A curved face (the side of a cylinder) given to stack.extrude as a sketch."""
# expect: SketchError | 'drum' | sheet 0 | not planar | (15.0, 20.0) | draw it on Plane.XY
from build123d import Cylinder, GeomType, Pos

from stackcad import Stack

stack = Stack(sheets=2, thickness=3, size=(100, 50), name="not_planar")
side = (Pos(20, 20, 1.5) * Cylinder(5, 3)).faces().filter_by(GeomType.CYLINDER)[0]
stack.extrude(side, sheets=0, name="drum")
