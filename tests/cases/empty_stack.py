"""A stack with sheets but no parts: it loads, and fails when it is sliced."""
# expect: StackDefinitionError | 'empty' | has no parts | add some with stack.extrude
from stackcad import Stack

stack = Stack(sheets=2, thickness=3, size=(100, 50), name="empty")
