"""What comes out of the machine: pieces, the problems found, and the outcome of a simulation."""

from __future__ import annotations

from dataclasses import dataclass, field

from shapely.geometry import Polygon

from ..errors import fmt_point
from ..process.ops import sheets_text

SPLIT_BODY = "split body"


STUCK = "stuck"


TRAPPED = "trapped surplus"


UNWANTED_SEVER = "unwanted sever"


INVALID_OP = "invalid op"


DECLARED_SEVER = "declared sever"
ENERGY = "energy mismatch"
"""A pen the machine cannot run at the energy per mm the speed model asks (Job.verify)."""
WEAK = "weak weld"
"""A strength asked with stack.weld(..., strength=) that the ops do not give (Job.verify)."""
UNDERSIZE = "undersize"
"""A release trims a body: it comes out smaller than designed (a warning: it still works)."""
PROBLEM_KINDS = (SPLIT_BODY, STUCK, TRAPPED, UNWANTED_SEVER, INVALID_OP, DECLARED_SEVER, ENERGY, WEAK, UNDERSIZE)


@dataclass
class Piece:
    """One rigid piece that comes out of the machine: connected cells of one or more sheets."""

    index: int
    labels: tuple[str | None, ...]
    """Body names it holds (sorted), then ``None`` if it holds surplus. Material of no
    label at all (offcuts narrower than two kerfs) counts as surplus."""
    cells: list[tuple[int, Polygon]]
    """(sheet, polygon) of each cell, in the work-plane frame."""

    @property
    def bodies(self) -> tuple[str, ...]:
        return tuple(label for label in self.labels if label is not None)

    @property
    def is_surplus(self) -> bool:
        return not self.bodies

    @property
    def sheets(self) -> tuple[int, ...]:
        return tuple(sorted({sheet for sheet, _ in self.cells}))

    @property
    def area(self) -> float:
        """Material area summed over its sheets (mm²)."""
        return sum(poly.area for _, poly in self.cells)

    @property
    def location(self) -> tuple[float, float]:
        """A point inside its largest cell."""
        _, poly = max(self.cells, key=lambda cell: cell[1].area)
        p = poly.representative_point()
        return (p.x, p.y)

    def describe(self) -> str:
        what = " + ".join(name_of(label) for label in self.labels)
        return f"{what} in {sheets_text(self.sheets)} near {fmt_point(*self.location)}"


@dataclass(frozen=True)
class Lifted:
    """A surplus piece the user takes out at the stage break after stage ``stage``, as the
    simulation lifts it (nothing lies on it: docs/process.md, "Stages")."""

    stage: int
    """Index of the stage it is lifted out after."""
    piece: Piece
    under: tuple[str, ...] = ()
    """Bodies with material under it when it is lifted (sorted)."""

    @property
    def sheets(self) -> tuple[int, ...]:
        return self.piece.sheets

    @property
    def point(self) -> tuple[float, float]:
        """A point inside it (inside its largest cell)."""
        return self.piece.location

    @property
    def area(self) -> float:
        """Material area summed over its sheets (mm²)."""
        return self.piece.area

    def to_dict(self) -> dict:
        """``{"sheets", "point", "area"}``, what job.json's ``stages[i].remove`` holds."""
        return piece_dict(self.piece)


def piece_dict(piece: Piece, bodies: bool = False) -> dict:
    """A piece as job.json writes it: its sheets, a point inside it, its area (mm², 0.1);
    with ``bodies``, the bodies it holds first."""
    x, y = piece.location
    head = {"bodies": list(piece.bodies)} if bodies else {}
    return {**head, "sheets": list(piece.sheets), "point": [round(x, 3), round(y, 3)], "area": round(piece.area, 1)}


@dataclass(frozen=True)
class Problem:
    """One way the outcome differs from the design."""

    kind: str
    """One of PROBLEM_KINDS."""
    severity: str
    """"error" (the job fails) or "warning" (the job passes, a body is weakened)."""
    bodies: tuple[str, ...]
    sheet: int | None
    location: tuple[float, float] | None
    message: str
    fusions: tuple[tuple[int, str], ...] = field(default=(), compare=False)
    """(op id, side) of each fusion that joins what comes out stuck (a release there parts it)."""

    def __str__(self) -> str:
        return f"{self.severity}: {self.message}"


@dataclass
class Outcome:
    """What comes out of the machine, compared with the design."""

    pieces: list[Piece]
    problems: list[Problem]
    lifted: list[Lifted] = field(default_factory=list)
    """Each surplus piece lifted out at a stage break, in the order it was lifted."""
    machine: object = field(default=None, repr=False, compare=False)
    """The simulated machine after the last op (for ``material``)."""

    def material(self, body: str, sheet: int) -> Polygon:
        """What comes out of ``body`` in ``sheet``, as drawn by the laser: its cells less every
        kerf that stays open (healed gaps are bridged; declared severs inside it are left out)."""
        cells = [poly for piece in self.pieces_of(body) for s, poly in piece.cells if s == sheet]
        return self.machine.material(cells, sheet)

    @property
    def removed(self) -> list[tuple[int, str]]:
        """(stage index, description) of each surplus piece lifted out after that stage."""
        return [(lift.stage, lift.piece.describe()) for lift in self.lifted]

    def lifted_after(self, stage: int) -> list[Lifted]:
        """The pieces lifted out at the break after stage ``stage`` (its index)."""
        return [lift for lift in self.lifted if lift.stage == stage]

    @property
    def ok(self) -> bool:
        """Every body is one clean piece, no surplus is stuck or trapped, every op ran."""
        return not self.errors

    @property
    def errors(self) -> list[Problem]:
        return [p for p in self.problems if p.severity == "error"]

    @property
    def warnings(self) -> list[Problem]:
        return [p for p in self.problems if p.severity == "warning"]

    @property
    def declared(self) -> list[Problem]:
        """Severs through a body that the plan makes on purpose (an interior weld's cut)."""
        return [p for p in self.problems if p.severity == "declared"]

    def pieces_of(self, body: str) -> list[Piece]:
        return [p for p in self.pieces if body in p.bodies]

    def piece_of(self, body: str) -> Piece:
        """The piece that holds ``body``; LookupError unless exactly one does."""
        found = self.pieces_of(body)
        if len(found) != 1:
            raise LookupError(f"body {body!r} is in {len(found)} pieces, not one")
        return found[0]

    def summary(self) -> str:
        """What comes out, piece by piece, then what was removed and what is wrong."""
        if self.ok:
            head = f"OK: {len(self.pieces)} pieces come out"
        else:
            head = f"FAILS: {len(self.errors)} error(s)"
        if self.warnings:
            head += f", {len(self.warnings)} warning(s)"
        lines = [head]
        lines += [f"  piece {p.index}: {p.describe()}, {p.area:.1f} mm²" for p in self.pieces]
        lines += [f"  removed after stage {stage + 1}: {what}" for stage, what in self.removed]
        lines += [f"  {p.severity} ({p.kind}): {p.message}" for p in self.problems]
        return "\n".join(lines)

    def __str__(self) -> str:
        return self.summary()


def label_order(label: str | None):
    return (label is None, label or "")


def name_of(label: str | None) -> str:
    return "surplus" if label is None else f"body {label!r}"


def names(labels, most: int = 3) -> str:
    """"body 'a' and surplus", "body 'a', body 'b', body 'c' and 4 more"."""
    words = [name_of(label) for label in labels]
    if len(words) > most:
        words = words[:most] + [f"{len(words) - most} more"]
    return ", ".join(words[:-1]) + " and " + words[-1] if len(words) > 1 else "".join(words)


