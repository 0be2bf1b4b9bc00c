"""Running a job: ops stage by stage, surplus lifted out between stages, then the judge."""

from __future__ import annotations

from typing import Sequence

import shapely
from shapely.geometry import Point

from ..model.sheetmap import SheetMap
from ..process.constants import DEFAULT_PROCESS, Process
from ..process.ops import Op, Stage
from .judge import Judge, invalid_op
from .machine import TINY, Machine
from .outcome import UNDERSIZE, Lifted, Outcome
from .pieces import Design, Partition
from .size import trims


def simulate(
    sheet_maps: list[SheetMap],
    ops: list[Op],
    stages: list[Stage],
    process: Process = DEFAULT_PROCESS,
    keep: Sequence[tuple[int, tuple[float, float]]] = (),
    only: frozenset[str] | None = None,
) -> Outcome:
    """Run ``ops`` stage by stage over the sheets and judge the pieces that come out.

    Between stages the user lifts out what the next stage's instructions name
    (``Stage.remove``, when the stage has steps); without instructions, only the surplus
    that must come out (docs/process.md, Stages): free pieces (nothing lies on them) that a later
    sheet's body would cover. The frame and other loose surplus stay, keeping the stack
    from shifting. ``keep`` names
    pieces to leave in all the same, ``(stage index, point inside it)``, with what lies
    under them: what happens if the user leaves a piece in (the planner asks which pieces
    must come out). ``Outcome.lifted`` lists what was lifted. ``only``: the kinds of problem
    to judge (every op the machine refuses is reported all the same), for a search that reads
    no others: the outcome says nothing of the rest.
    """
    stages = sorted(stages, key=lambda s: s.index) or [Stage(0, [m.index for m in sheet_maps])]
    machine = Machine(sheet_maps, process)
    design = machine.kept(("design",), lambda: Design(sheet_maps, process.kerf))  # the same for every plan
    lifted: list[Lifted] = []
    known = {s.index for s in stages}
    by_id = {op.id: op for op in ops}
    problems = [
        invalid_op(op, "its stage does not exist", by_id)
        for op in ops if op.stage not in known
    ]
    for n, stage in enumerate(stages):
        for op in (op for op in ops if op.stage == stage.index):
            reason = machine.run(op, stage)
            if reason:
                problems.append(invalid_op(op, reason, by_id))
        if n < len(stages) - 1:
            part = Partition(machine, design, stage.sheets)
            points = [Point(p) for i, p in keep if i == stage.index]
            kept: set[int] = set()
            later = _later_bodies(sheet_maps, stage.top)
            asked = _asked(stages[n + 1])
            for piece in part.liftable():  # top down: what lies on a piece comes before it
                if asked is not None:
                    leave = not any(poly.covers(p) for _, poly in piece.cells for p in asked)
                else:
                    leave = not _covered(piece, later)
                if leave or part.above.get(piece.index, set()) & kept or any(
                    poly.covers(p) for _, poly in piece.cells for p in points
                ):
                    kept.add(piece.index)
                    continue
                under = {body for k in part.below.get(piece.index, ()) for body in part.pieces[k].bodies}
                machine.lift(piece)
                lifted.append(Lifted(stage.index, piece, tuple(sorted(under))))
    part = Partition(machine, design, stages[-1].sheets)
    problems += Judge(part, machine, design).problems(only)
    if only is None or UNDERSIZE in only:
        problems += trims(machine, sheet_maps, frozenset(s.top for s in stages[:-1]))
    return Outcome(part.pieces, problems, lifted, machine)


def _later_bodies(sheet_maps: list[SheetMap], top: int):
    """Where body material of the sheets laid on after the stage ending at ``top`` will lie."""
    bodies = [r.polygon for m in sheet_maps if m.index > top for r in m.regions if r.label is not None]
    return shapely.union_all(bodies) if bodies else None


def _covered(piece, later) -> bool:
    """A later body lies over the piece: left in, it would be trapped under it or welded to it."""
    return later is not None and any(poly.intersection(later).area > TINY for _, poly in piece.cells)


def _asked(stage: Stage) -> list[Point] | None:
    """The points of the pieces a stage's instructions ask to take out, or None where the
    stage has no instructions (a plan still being searched, or an older job.json)."""
    if not stage.steps:
        return None
    return [Point(r["point"]) for r in stage.remove]
