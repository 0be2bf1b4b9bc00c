"""The middle sheet has a thickness of 0 mm."""
# expect: StackDefinitionError | sheet 1 | must be a finite positive number of mm, at most 100, got 0 | give every sheet a positive thickness
from stackcad import Stack

stack = Stack(thickness=[3, 0, 3], size=(100, 50), name="bad_thickness")
