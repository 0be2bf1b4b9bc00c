"""Running a job: ops stage by stage, surplus lifted out between stages, then the judge."""

from __future__ import annotations

from ..model.sheetmap import SheetMap
from ..process.constants import DEFAULT_PROCESS, Process
from ..process.ops import Op, Stage
from .judge import Judge, invalid_op
from .machine import Machine
from .outcome import Outcome
from .pieces import Design, Partition


def simulate(
    sheet_maps: list[SheetMap],
    ops: list[Op],
    stages: list[Stage],
    process: Process = DEFAULT_PROCESS,
) -> Outcome:
    """Run ``ops`` stage by stage over the sheets and judge the pieces that come out."""
    stages = sorted(stages, key=lambda s: s.index) or [Stage(0, [m.index for m in sheet_maps])]
    machine = Machine(sheet_maps, process)
    design = Design(sheet_maps, process.kerf)
    removed: list[tuple[int, str]] = []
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
            for piece in part.liftable():
                machine.lift(piece)
                removed.append((stage.index, piece.describe()))
    part = Partition(machine, design, stages[-1].sheets)
    problems += Judge(part, machine, design).problems()
    return Outcome(part.pieces, problems, removed)
