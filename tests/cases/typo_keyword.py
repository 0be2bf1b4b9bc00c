"""A mistyped keyword: ``sheet=`` for ``sheets=``; the error names this file's line and the keyword meant."""
# expect: KeywordError | typo_keyword.py:9 | Stack.extrude() takes no keyword 'sheet' | did you mean 'sheets'?
from build123d import Pos, Rectangle

from stackcad import Stack

stack = Stack(sheets=2, thickness=3, size=(100, 60), name="typo")
stack.extrude(Pos(50, 30) * Rectangle(60, 40), sheets=0, name="plate")
stack.extrude(Pos(50, 30) * Rectangle(20, 20), sheet=1, name="block")
