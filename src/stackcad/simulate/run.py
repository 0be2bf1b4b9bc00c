"""Running a job: ops stage by stage, surplus lifted out between stages, then the judge."""

from __future__ import annotations

from typing import Sequence

from shapely.geometry import Point

from ..model.sheetmap import SheetMap
from ..process.constants import DEFAULT_PROCESS, Process
from ..process.ops import Op, Stage
from .judge import Judge, invalid_op
from .machine import Machine
from .outcome import Lifted, Outcome
from .pieces import Design, Partition


def simulate(
    sheet_maps: list[SheetMap],
    ops: list[Op],
    stages: list[Stage],
    process: Process = DEFAULT_PROCESS,
    keep: Sequence[tuple[int, tuple[float, float]]] = (),
) -> Outcome:
    """Run ``ops`` stage by stage over the sheets and judge the pieces that come out.

    Between stages every surplus piece that nothing lies on is lifted out (``Outcome.lifted``)
    but those ``keep`` names, ``(stage index, point inside it)``, and what lies under them:
    what happens if the user leaves a piece in (the planner asks which pieces must come out).
    """
    stages = sorted(stages, key=lambda s: s.index) or [Stage(0, [m.index for m in sheet_maps])]
    machine = Machine(sheet_maps, process)
    design = Design(sheet_maps, process.kerf)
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
            for piece in part.liftable():  # top down: what lies on a piece comes before it
                if part.above.get(piece.index, set()) & kept or any(
                    poly.covers(p) for _, poly in piece.cells for p in points
                ):
                    kept.add(piece.index)
                    continue
                under = {body for k in part.below.get(piece.index, ()) for body in part.pieces[k].bodies}
                machine.lift(piece)
                lifted.append(Lifted(stage.index, piece, tuple(sorted(under))))
    part = Partition(machine, design, stages[-1].sheets)
    problems += Judge(part, machine, design).problems()
    return Outcome(part.pieces, problems, lifted)
