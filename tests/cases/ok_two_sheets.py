"""A working model: a 60 x 40 mm plate in sheet 0 with a 30 x 20 mm block welded on top.

Also a loose 10 x 10 mm tile beside the block in sheet 1, on the plate but not welded to it.
"""
# expect: ok | bodies plate, tile
from build123d import Pos, Rectangle

from stackcad import Stack

stack = Stack(sheets=2, thickness=3, size=(100, 60), name="two_sheets")
plate = stack.extrude(Pos(50, 30) * Rectangle(60, 40), sheets=0, name="plate")
block = stack.extrude(Pos(45, 30) * Rectangle(30, 20), sheets=1, name="block")
tile = stack.extrude(Pos(70, 30) * Rectangle(10, 10), sheets=1, name="tile")
stack.loosen(tile)
