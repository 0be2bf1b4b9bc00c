""""auto" uses the fewest stages: for small random stacks (up to 5 sheets), no break set
that verifies has fewer stages than the one "auto" chose (every break set is tried)."""

from __future__ import annotations

import random
from itertools import combinations

import pytest
from build123d import Pos, Rectangle

from stackcad import Stack
from stackcad.errors import PlanError
from stackcad.plan import plan
from stackcad.process import DEFAULT_PROCESS
from stackcad.simulate import simulate


def random_stack(seed: int) -> Stack:
    """Walls round a cavity in some middle sheets, a floor under them, a lid over them
    (or not), and a loose block in the cavity (or not): designs that may need stages."""
    rng = random.Random(seed)
    n = rng.randint(3, 5)
    stack = Stack(sheets=n, thickness=3, size=(100, 80), name=f"random{seed}")
    lo, hi = 1, rng.randint(1, n - 2)
    stack.extrude(Pos(50, 40) * Rectangle(80, 60), sheets=0, name="floor")
    w, h = rng.choice([(60, 40), (50, 30)])
    stack.extrude(Pos(50, 40) * (Rectangle(80, 60) - Rectangle(w, h)), sheets=(lo, hi), name="walls")
    if rng.random() < 0.7:
        stack.loosen(stack.extrude(Pos(50, 40) * Rectangle(w - 10, h - 10), sheets=rng.randint(lo, hi), name="block"))
    for top in range(hi + 1, n):
        if rng.random() < 0.6:
            side = rng.choice([80, 70])
            stack.extrude(Pos(50, 40) * Rectangle(side, side - 20), sheets=top, name=f"lid{top}")
    return stack


def stages_of(breaks: tuple[int, ...], n: int) -> list[list[int]]:
    bounds = [-1, *breaks, n - 1]
    return [list(range(a + 1, b + 1)) for a, b in zip(bounds, bounds[1:])]


def fewest_that_verify(maps, requests) -> int | None:
    n = len(maps)
    for size in range(n):
        for breaks in combinations(range(n - 1), size):
            try:
                ops, stages, _ = plan(maps, DEFAULT_PROCESS, stages=stages_of(breaks, n), requests=requests)
            except PlanError:
                continue
            if simulate(maps, ops, stages).ok:
                return size + 1
    return None


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(8))
def test_auto_never_uses_more_stages_than_needed(seed):
    stack = random_stack(seed)
    maps, requests = stack.sheet_maps(), stack.weld_requests()
    best = fewest_that_verify(maps, requests)
    try:
        ops, stages, _ = plan(maps, DEFAULT_PROCESS, requests=requests)
    except PlanError:
        assert best is None, f"auto found no plan, but {best} stages verify"
        return
    assert simulate(maps, ops, stages).ok
    assert best is not None and len(stages) == best, f"auto: {len(stages)} stages, {best} verify"


def test_the_drawer_box_gets_two_stages_not_three():
    """The issue's case: "auto" gave the 4-sheet box with a drawer 3 stages; [[0, 1, 2], [3]] verifies."""
    stack = Stack(sheets=4, thickness=3, size=(100, 80), name="drawer_box")
    stack.extrude(Pos(50, 40) * Rectangle(80, 60), sheets=0, name="bottom")
    stack.extrude(Pos(50, 40) * (Rectangle(80, 60) - Rectangle(60, 40)), sheets=(1, 2), name="walls")
    stack.loosen(stack.extrude(Pos(50, 40) * Rectangle(50, 30), sheets=1, name="drawer"))
    stack.extrude(Pos(50, 40) * Rectangle(80, 60), sheets=3, name="lid")
    job = stack.compile()
    assert [s.sheets for s in job.stages] == [[0, 1, 2], [0, 1, 2, 3]] and job.verify().ok


def test_a_trapped_piece_asks_for_a_break_under_the_sheet_that_covers_it():
    """[[0, 1], [2, 3]] traps the surplus over the drawer in sheet 2 under the lid: the
    advice is a break after sheet 2, not after sheet 3, the top."""
    stack = Stack(sheets=4, thickness=3, size=(100, 80), name="drawer_box")
    stack.extrude(Pos(50, 40) * Rectangle(80, 60), sheets=0, name="bottom")
    stack.extrude(Pos(50, 40) * (Rectangle(80, 60) - Rectangle(60, 40)), sheets=(1, 2), name="walls")
    stack.loosen(stack.extrude(Pos(50, 40) * Rectangle(50, 30), sheets=1, name="drawer"))
    stack.extrude(Pos(50, 40) * Rectangle(80, 60), sheets=3, name="lid")
    with pytest.raises(PlanError) as err:
        stack.compile(stages=[[0, 1], [2, 3]])
    assert "add a stage break after sheet 2 so it can be taken out before sheet 3 goes on" in str(err.value)
    assert "after sheet 3" not in str(err.value)


def test_fastest_stages_is_the_quickest_plan_tried_and_says_what_each_costs():
    """stages="fastest": from the fewest breaks, one break at a time while the job gets faster."""

    from conftest import example

    stack, auto = example("scissors").stack, example("scissors").job
    fast = stack.compile(stages="fastest")
    assert fast.verify().ok
    options = fast.extras["stage_options"]
    # the fewest breaks first: the cover's sheet goes on after the axle's cut (docs/process.md, heal)
    assert options[0]["stages"] == [[0, 1], [2]] and options[0]["total_seconds"] == pytest.approx(
        auto.timing().all_seconds, abs=0.1
    )
    (chosen,) = [o for o in options if o["chosen"]]
    assert chosen["total_seconds"] == min(o["total_seconds"] for o in options)
    assert chosen["total_seconds"] == pytest.approx(fast.timing().all_seconds, abs=0.1)
    assert [st.top for st in fast.stages] == [g[-1] for g in chosen["stages"]]
    # one more break (one stage per sheet) cuts each sheet alone: less laser time, but its
    # operator steps cost more than it saves, so the fewest-break plan stays
    more = options[1]
    assert more["stages"] == [[0], [1], [2]] and len(fast.stages) == len(auto.stages)
    assert more["laser_seconds"] < options[0]["laser_seconds"] and more["manual_steps"] > options[0]["manual_steps"]
    assert "stage plans tried" in fast.report() and "<- chosen" in fast.report()
