"""A 2 mm tall box added to 3 mm sheets: its top lies inside sheet 0."""
# expect: PartError | 'short' | sheet 0 | z = 2.000 | (20.0, 20.0) | snap it to a sheet boundary
from build123d import Box, Pos

from stackcad import Stack

stack = Stack(sheets=2, thickness=3, size=(100, 50), name="not_snapped")
stack.add(Pos(20, 20, 1) * Box(10, 10, 2), name="short")
