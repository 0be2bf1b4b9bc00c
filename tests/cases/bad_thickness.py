"""The middle sheet has a thickness of 0 mm."""
# expect: StackDefinitionError | sheet 1 | thickness 0 mm | give every sheet a positive thickness
from stackcad import Stack

stack = Stack(thickness=[3, 0, 3], size=(100, 50), name="bad_thickness")
