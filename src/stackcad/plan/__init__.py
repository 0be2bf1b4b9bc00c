"""The planner: sheet maps -> cut, weld, release and heal operations, in stages (docs/process.md).

The planner works on the *arrangement* of a stage: every boundary between different
labels in the stage's new sheets (plus interior weld paths), noded into segments. A
segment has one label per sheet on each side, so each question docs/process.md asks becomes a
lookup along the segment's column of sheets:

- which sheets need a sever here (labels differ) -> the op's depth ``k`` (the lowest);
- which interfaces the op fuses, on which side, and whether that fusion is wanted
  (one body on both sheets), unwanted (needs a release) or harmless;
- which sheets above ``k`` it severs through one body (needs a heal, only on the top).

Welds come from the design's overlaps: every connected overlap of one body between two
adjacent sheets gets a weld, preferably by turning a boundary cut on its edge into a weld,
otherwise by an open interior weld path (open, so it cannot cut a piece out of the sheet).
Segments with the same decisions merge back into paths, kerf compensation moves paths on
part/surplus boundaries into the surplus, and releases and heals follow their parents.

Stages: one, unless a heal would be needed below the top or surplus would be trapped; the
planner then splits the stack after that sheet and plans again (fewest stages first).

Modules: ``stages`` (the search over stage breaks), ``stage`` (one stage: rules, welds,
emitting ops), ``arrangement`` (segments and their labels), ``paths`` (path geometry),
``checks`` (what no plan can make).
"""

from .checks import check_connected
from .stages import draft, plan

__all__ = ["plan", "draft", "check_connected"]
