"""Operations and stages: what the laser is told to do, in execution order.

The kinds and their parameters are PROCESS.md's table:

- ``cut``: severs sheets ``sheet .. top`` along the path; fuses interfaces ``sheet .. top-1``
  on both sides (interface ``i`` joins sheet ``i`` and ``i+1``).
- ``weld``: ``sheet >= 1`` is the upper sheet of the welded interface; severs
  ``sheet .. top`` and fuses interfaces ``sheet-1 .. top-1`` on both sides.
- ``release``: an extra cut ``release_offset`` to ``side`` of its ``parent``'s path through
  ``sheet .. top``; removes the parent's fusions on that side at interfaces
  ``sheet-1 .. top-1``; its own sever merges with the parent's kerf.
- ``heal``: closes the sever of sheet ``sheet`` (the top sheet of its stage) along
  ``points``: an extra cut ``heal_offset`` to ``side``, then a defocused pass along the gap.

``top`` is the highest sheet present in the op's stage. ``points`` are (x, y) in mm; a
closed path does not repeat its first point. ``side`` is "left" or "right" of the
direction of travel through ``points`` (for a closed counter-clockwise path, left is inside).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

from shapely.geometry import LinearRing, LineString

Kind = Literal["cut", "weld", "release", "heal"]
Side = Literal["left", "right"]
KINDS: tuple[str, ...] = ("cut", "weld", "release", "heal")


@dataclass
class Op:
    """One laser operation."""

    id: int
    stage: int
    kind: str
    sheet: int
    points: list[tuple[float, float]]
    closed: bool = False
    side: str | None = None
    parent: int | None = None
    note: str = ""
    declared_severs: tuple[int, ...] = ()
    """Sheets where the op severs body material on purpose: an interior weld (the paper's
    spiral through an axle) cuts the sheets above the interface it welds. Verify lists such
    severs with their length instead of failing; every other sever through a body fails."""

    @property
    def line(self) -> LineString:
        """The path as shapely geometry (a closed path returns to its start)."""
        pts = list(self.points)
        if self.closed:
            return LinearRing(pts) if len(pts) >= 3 else LineString(pts)
        return LineString(pts)

    @property
    def length(self) -> float:
        return self.line.length

    def to_dict(self) -> dict:
        return {
            "id": self.id,
            "stage": self.stage,
            "kind": self.kind,
            "sheet": self.sheet,
            "side": self.side,
            "parent": self.parent,
            "closed": self.closed,
            "points": [[round(x, 6), round(y, 6)] for x, y in self.points],
            "note": self.note,
            **({"declared_severs": list(self.declared_severs)} if self.declared_severs else {}),
        }

    @classmethod
    def from_dict(cls, d: dict) -> "Op":
        return cls(
            id=int(d["id"]),
            stage=int(d["stage"]),
            kind=str(d["kind"]),
            sheet=int(d["sheet"]),
            points=[(float(x), float(y)) for x, y in d["points"]],
            closed=bool(d.get("closed", False)),
            side=d.get("side"),
            parent=d.get("parent"),
            note=d.get("note", ""),
            declared_severs=tuple(int(i) for i in d.get("declared_severs", ())),
        )


@dataclass
class Stage:
    """One run of the laser over the sheets present; ``instructions`` come before it."""

    index: int
    sheets: list[int]
    instructions: str = ""
    reason: str = ""
    removes: list[str] = field(default_factory=list)

    @property
    def top(self) -> int:
        return max(self.sheets)

    def to_dict(self) -> dict:
        return {
            "index": self.index,
            "sheets": list(self.sheets),
            "instructions": self.instructions,
            "reason": self.reason,
        }

    @classmethod
    def from_dict(cls, d: dict) -> "Stage":
        return cls(
            index=int(d["index"]),
            sheets=[int(s) for s in d["sheets"]],
            instructions=d.get("instructions", ""),
            reason=d.get("reason", ""),
        )
