"""No op goes deeper than the process allows (docs/process.md: 24 mm, bubbles beyond): "auto"
adds the stage breaks, explicit stages that break the limit are refused."""

from __future__ import annotations

import pytest
from build123d import Pos, Rectangle

from stackcad import Stack
from stackcad.errors import PlanError
from stackcad.plan import plan
from stackcad.process import DEFAULT_PROCESS


def tower(sheets: int, thickness: float = 3.0) -> Stack:
    """Plates stacked one per sheet, each smaller than the one below: one welded body."""
    stack = Stack(sheets=sheets, thickness=thickness, size=(80, 80), name="tower")
    for i in range(sheets):
        side = 70 - 5 * i
        stack.extrude(Pos(40, 40) * Rectangle(side, side), sheets=i, name=f"plate{i}")
    return stack


def depth(job, op) -> float:
    """mm of material ``op`` goes through in its stage."""
    top = job.stages[op.stage].top
    through = sum(job.thicknesses[op.sheet : top + 1])
    return through + (job.process.weld_depth * job.thicknesses[op.sheet - 1] if op.kind == "weld" else 0.0)


def test_ten_sheets_of_3_mm_are_cut_in_stages_within_24_mm():
    job = tower(10).compile(machine="lightburn-co2", stages="fewest")  # mm/s: every pen at its energy
    assert job.verify().ok
    assert len(job.stages) >= 2
    deepest = max(depth(job, op) for op in job.ops if op.kind in ("cut", "weld"))
    assert deepest <= job.process.max_stack_height + 1e-9
    assert any("more than the 24 mm one op can cut" in s.reason for s in job.stages[1:])


def test_eight_sheets_of_3_mm_fit_one_stage():
    """24 mm is the limit, so they fit; the ULS profile's slowest speed step cannot cut them
    at the energy the model asks in one pass (its max_passes is 1), a mm/s machine can."""
    job = tower(8).compile(machine="lightburn-co2", stages="fewest")
    assert len(job.stages) == 1 and job.verify().ok
    uls = tower(8).compile(stages="fewest")
    assert len(uls.stages) == 1 and uls.simulate().ok
    assert any(p.kind == "energy mismatch" for p in uls.verify().errors)


def test_explicit_stages_deeper_than_the_limit_are_refused():
    with pytest.raises(PlanError, match=r"adding sheets 0-9 would cut 30.0 mm deep, more than the 24 mm"):
        tower(10).compile(stages=[list(range(10))])


def test_a_sheet_thicker_than_the_limit_is_refused():
    """No shipped material is that thick, so the planner is asked directly."""
    stack = Stack(sheets=1, thickness=25, size=(40, 40))
    stack.extrude(Pos(20, 20) * Rectangle(10, 10), sheets=0, name="block")
    with pytest.raises(PlanError, match=r"sheet 0 is 25 mm thick: one op cannot go deeper than 24 mm"):
        plan(stack.sheet_maps(), DEFAULT_PROCESS)
