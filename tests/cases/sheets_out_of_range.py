"""A part on sheet 2 of a two-sheet stack."""
# expect: PartError | 'lid' | sheets=2 | sheets 0..1 | (50.0, 25.0) | choose sheets between 0 and 1
from build123d import Pos, Rectangle

from stackcad import Stack

stack = Stack(sheets=2, thickness=3, size=(100, 50), name="out_of_range")
stack.extrude(Pos(50, 25) * Rectangle(30, 20), sheets=2, name="lid")
