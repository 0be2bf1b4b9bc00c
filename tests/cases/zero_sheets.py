"""A stack of no sheets."""
# expect: StackDefinitionError | sheets must be a whole number from 1 to 100, got 0 | give at least one sheet
from stackcad import Stack

stack = Stack(sheets=0, thickness=3, size=(100, 50), name="zero_sheets")
