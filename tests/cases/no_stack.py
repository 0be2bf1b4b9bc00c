"""A model script that builds geometry but defines no Stack at module level."""
# expect: no Stack
from build123d import Pos, Rectangle, extrude

plate = extrude(Pos(50, 25) * Rectangle(30, 20), amount=3)
