"""The planner's acceptance cases (issue: Process compiler), each checked by simulation."""

from __future__ import annotations

import pytest
from build123d import Circle, Pos, Rectangle

from stackcad import Job, Stack, StackError
from stackcad.errors import PlanError


def _kinds(job):
    out = {}
    for op in job.ops:
        out[op.kind] = out.get(op.kind, 0) + 1
    return out


def _square(stack, size, sheet, name, at=(50, 50)):
    return stack.extrude(Pos(*at) * Rectangle(size, size), sheets=sheet, name=name)


def test_pyramid_passes_without_heals_in_one_stage():
    stack = Stack(sheets=3, thickness=3, size=(100, 100), name="pyramid")
    for i, size in enumerate((80, 60, 40)):
        _square(stack, size, i, f"level{i}")
    assert len(stack.bodies) == 1
    job = stack.compile()
    outcome = job.verify()
    assert outcome.ok, outcome
    assert len(job.stages) == 1
    kinds = _kinds(job)
    assert kinds.get("heal", 0) == 0
    assert kinds["weld"] == 2  # each upper outline becomes the weld to the sheet below
    assert kinds["release"] >= 2  # ...released outside, where the lower sheet meets surplus above
    # the whole pyramid is one piece with nothing else in it
    (piece,) = outcome.pieces_of("level0")
    assert piece.labels == ["level0"] or set(piece.labels) == {"level0"}


def test_overhang_heals_the_top_sheet():
    stack = Stack(sheets=2, thickness=3, size=(100, 100), name="overhang")
    _square(stack, 40, 0, "stem")
    _square(stack, 60, 1, "cap")
    job = stack.compile()
    outcome = job.verify()
    assert outcome.ok, outcome
    # in one stage the stem's cut through the cap would be healed across the gap its release
    # doubles (an assumption the default profile does not make): the cap goes on after it,
    # welded by a ring that is healed in one kerf's gap
    assert len(job.stages) == 2 and "heal_max_gap" in job.stages[1].reason
    heals = [op for op in job.ops if op.kind == "heal"]
    assert heals and all(op.sheet == 1 and op.stage == 1 for op in heals)
    assert not [w for w in outcome.warnings if w.kind == "unwanted sever"]


def test_scissors_blades_come_out_loose(scissors):
    job = scissors.compile()
    outcome = job.verify()
    assert outcome.ok, outcome
    bottom = outcome.pieces_of("bottom_blade")
    top = outcome.pieces_of("top_blade")
    assert len(bottom) == 1 and len(top) == 1 and bottom[0] is not top[0]
    assert set(bottom[0].sheets) == {0, 1, 2}  # blade, axle and cover in one piece
    assert set(top[0].sheets) == {1}
    kinds = _kinds(job)
    # the paper's steps (c) and (e), with the cover laid on after the axle's cut: its heal
    # would bridge the gap a release doubles, over the top blade's clearance
    assert kinds["weld"] == 2 and kinds["heal"] == 1 and len(job.stages) == 2
    # the paper's axle: its circle is cut, a spiral inside it welds it to the bottom blade
    weld = next(op for op in job.ops if op.kind == "weld")
    assert weld.sheet == 1 and not weld.closed and weld.declared_severs == (1,)  # the cover goes on later
    heal = next(op for op in job.ops if op.kind == "heal")
    ring = job.op(heal.parent)  # the cover welded to the axle in stage 2, its ring healed
    assert heal.sheet == 2 and heal.stage == 1 and ring.kind == "weld" and ring.sheet == 2
    circle = next(op for op in job.ops if op.kind == "cut" and op.sheet == 1 and op.closed and op.length < 30)
    # so nothing releases the circle in sheet 1: the top blade's bore keeps its size
    assert not [op for op in job.ops if op.kind == "release" and op.parent == circle.id and op.sheet == 1]
    # releases run after their parents, heals last
    pos = {op.id: i for i, op in enumerate(job.ops)}
    for op in job.ops:
        if op.parent is not None:
            assert pos[op.parent] < pos[op.id]
    assert job.ops[-1].kind == "heal"


def test_closed_box_needs_two_stages():
    stack = Stack(sheets=3, thickness=3, size=(100, 100), name="box")
    _square(stack, 60, 0, "floor")
    stack.extrude(Pos(50, 50) * (Rectangle(60, 60) - Rectangle(40, 40)), sheets=1, name="wall")
    _square(stack, 60, 2, "lid")
    job = stack.compile()
    outcome = job.verify()
    assert outcome.ok, outcome
    assert len(job.stages) == 2
    assert job.stages[0].sheets == [0, 1] and job.stages[1].sheets == [0, 1, 2]
    text = job.stages[1].instructions.lower()
    assert "remove" in text and "sheet 1" in text and "(50.0, 50.0)" in text
    # the cavity's surplus would be trapped, and the lid's heal would bridge a doubled gap
    assert "trapped" in job.stages[1].reason or "heal_max_gap" in job.stages[1].reason


def test_closed_box_in_one_stage_is_refused():
    stack = Stack(sheets=3, thickness=3, size=(100, 100), name="box")
    _square(stack, 60, 0, "floor")
    stack.extrude(Pos(50, 50) * (Rectangle(60, 60) - Rectangle(40, 40)), sheets=1, name="wall")
    _square(stack, 60, 2, "lid")
    with pytest.raises(PlanError, match="trapped"):
        stack.compile(stages=[[0, 1, 2]])


def _middle_overhang():
    stack = Stack(sheets=3, thickness=3, size=(100, 100), name="middle")
    _square(stack, 30, 0, "stem")
    _square(stack, 50, 1, "shelf")
    _square(stack, 50, 2, "lid")
    stack.loosen("shelf", "lid")
    return stack


def test_middle_sheet_overhang_is_infeasible_in_one_stage():
    with pytest.raises(PlanError) as err:
        _middle_overhang().compile(stages=[[0, 1, 2]])
    message = str(err.value)
    assert "stem" in message and "sheet 1" in message and "(65.0, 65.0)" in message
    assert "two stages" in message


def test_middle_sheet_overhang_solved_with_two_stages():
    job = _middle_overhang().compile()
    outcome = job.verify()
    assert outcome.ok, outcome
    # a third stage: the top sheet's heal would bridge the gap a release doubles
    assert len(job.stages) == 3
    assert all("heal" in s.reason for s in job.stages[1:])
    heals = [op for op in job.ops if op.kind == "heal"]
    assert heals and all(op.sheet == job.stages[op.stage].top for op in heals)


def test_incremental_mode_has_one_stage_per_sheet(scissors):
    job = scissors.compile(stages="incremental")
    assert [s.sheets for s in job.stages] == [[0], [0, 1], [0, 1, 2]]
    assert job.verify().ok


def test_kerf_moves_part_outlines_into_the_surplus():
    stack = Stack(sheets=1, thickness=3, size=(100, 100))
    _square(stack, 40, 0, "tile")
    job = stack.compile()
    (cut,) = [op for op in job.ops if op.kind == "cut"]
    half = job.process.kerf / 2
    xs = [x for x, _ in cut.points]
    assert min(xs) == pytest.approx(30 - half, abs=1e-6)
    assert max(xs) == pytest.approx(70 + half, abs=1e-6)


def test_two_bodies_sharing_an_edge_are_cut_on_the_line():
    stack = Stack(sheets=1, thickness=3, size=(100, 100))
    stack.extrude(Pos(40, 50) * Rectangle(20, 20), sheets=0, name="left")
    stack.extrude(Pos(60, 50) * Rectangle(20, 20), sheets=0, name="right")
    stack.loosen("left", "right")
    job = stack.compile()
    outcome = job.verify()
    assert outcome.ok, outcome
    on_line = [op for op in job.ops if all(abs(x - 50) < 1e-6 for x, _ in op.points)]
    assert on_line, "the shared edge x = 50 is cut on the line (the kerf is the clearance)"


def test_json_round_trip_resimulates_the_same(scissors, tmp_path):
    job = scissors.compile()
    path = tmp_path / "job.json"
    job.to_json(path)
    again = Job.from_json(path)
    a, b = job.verify(), again.verify()
    assert a.ok == b.ok
    assert sorted(tuple(sorted(map(str, p.labels))) for p in a.pieces) == sorted(
        tuple(sorted(map(str, p.labels))) for p in b.pieces
    )
    assert again.to_json() == job.to_json()


def test_report_lists_ops_stages_and_joint_strengths(scissors):
    job = scissors.compile()
    text = job.report()
    assert "weld" in text and "stage 1" in text and "verify: ok" in text
    joints = job.joints()
    axle = [j for j in joints if j.body == "bottom_blade" and j.kind == "weld" and j.sheets == (0, 1)]
    assert axle, joints
    # the paper's spiral inside the axle circle (r = 4) welds it: the length of that spiral
    spiral = next(op for op in job.ops if op.kind == "weld")
    assert "spiral" in spiral.note and axle[0].length == pytest.approx(spiral.length, rel=0.05)
    assert axle[0].strength_n(job.process) == pytest.approx(axle[0].length * 1.47, rel=1e-6)


def test_unknown_stages_value_is_an_error(scissors):
    with pytest.raises(StackError, match="stages"):
        scissors.compile(stages="sometimes")


def test_spiral_weld_in_the_axle(scissors):
    scissors.weld("bottom_blade", "axle", spiral=True)
    job = scissors.compile()
    assert job.verify().ok
    assert len(job.stages) == 2  # the cover goes on after the axle's cut (see the blades' test)
    (spiral,) = [op for op in job.ops if op.kind == "weld" and "spiral" in op.note]
    assert spiral.sheet == 1
    # inside the axle (r = 4 at (112, 25)), at least 0.5 mm from its edge
    for x, y in spiral.points:
        assert ((x - 112) ** 2 + (y - 25) ** 2) ** 0.5 <= 3.5 + 1e-6
    # a 1 mm pitch spiral out to r = 3.5 is about pi r^2 / pitch long
    assert spiral.length == pytest.approx(3.14159 * 3.5**2, rel=0.15)
    # the paper cuts the spiral through its axle on purpose (the cover goes on later): declared, never
    # healed (a heal's defocused pass would come within a kerf of the turning blade)
    assert spiral.declared_severs == (1,)
    assert not any(op.kind == "heal" and op.parent == spiral.id for op in job.ops)
    declared = job.verify().declared
    assert {p.sheet for p in declared} == {1} and all(f"weld {spiral.id} cuts" in p.message for p in declared)


def test_weld_strength_adds_weld_length(scissors):
    scissors.weld("bottom_blade", "axle", strength=80)
    job = scissors.compile()
    assert job.verify().ok
    (joint,) = [j for j in job.joints() if j.kind == "weld" and j.sheets == (0, 1)]
    assert joint.strength_n(job.process) >= 80
    assert joint.length >= 80 / 1.47


def test_weld_strength_beyond_the_axle_overlap_is_refused(scissors):
    """The axle (r 4) on the blade: its 25 mm outline and the densest spiral inside carry
    about 92 N; 100 N used to pass silently, counting the blade's other welds."""
    scissors.weld("bottom_blade", "axle", strength=100)
    with pytest.raises(StackError, match=r"100 N asked, but their overlap .* carries at most 9\d N"):
        scissors.compile()


def test_weld_strength_must_be_positive(scissors):
    with pytest.raises(StackError, match="strength"):
        scissors.weld("bottom_blade", "axle", strength=-5)


# -- regressions found by the masters and examples (each failed before its fix) ------------


def _rect(stack, x0, y0, x1, y1, sheet, name):
    return stack.extrude(Pos((x0 + x1) / 2, (y0 + y1) / 2) * Rectangle(x1 - x0, y1 - y0), sheets=sheet, name=name)


def test_releases_reach_the_legs_of_t_junctions():
    stack = Stack(sheets=3, thickness=3, size=(100, 50))
    _rect(stack, 20, 20, 80, 30, 1, "a")  # a loose bar
    _rect(stack, 30, 14, 70, 20, 1, "b")  # T-junctions at (30, 20) and (70, 20)
    _rect(stack, 30, 14, 70, 17, 2, "c")  # sheet 2 over the junctions is surplus
    stack.loosen("a", "b")
    stack.loosen("a", "c")
    job = stack.compile(stages=[[0, 1, 2]])
    assert job.verify().ok


def test_a_loose_part_around_the_upper_half_of_a_pin():
    stack = Stack(sheets=4, thickness=3, size=(60, 40))
    stack.extrude(Pos(30, 20) * Rectangle(30, 12), sheets=0, name="arm")
    stack.extrude(Pos(30, 20) * Circle(2), sheets=(1, 2), name="pin")
    link = stack.extrude(Pos(40, 20) * Rectangle(30, 8) - Pos(30, 20) * Circle(2), sheets=2, name="link")
    stack.extrude(Pos(30, 20) * Circle(5), sheets=3, name="head")
    stack.loosen(link)
    job = stack.compile()
    outcome = job.verify()
    assert outcome.ok, outcome
    assert outcome.pieces_of("link")[0] is not outcome.pieces_of("arm")[0]


def test_one_more_stage_break_is_tried_before_incremental():
    from stackcad.masters.examples import slider_in_rail_example

    stack, _ = slider_in_rail_example()
    job = stack.compile()
    assert job.verify().ok
    assert len(job.stages) < len(stack.sheets)  # not incremental


def test_a_hole_narrower_than_the_kerf_is_cut_on_its_line(tmp_path):
    from importlib import resources

    # compile refuses a sub-kerf hole unless the material allows it (tests/test_subkerf.py)
    text = (resources.files("stackcad.machine.profiles") / "materials" / "acrylic-3mm.toml").read_text()
    lenient = tmp_path / "lenient.toml"
    lenient.write_text(text.replace("allow_subkerf = false", "allow_subkerf = true"))
    stack = Stack(sheets=1, thickness=3, size=(60, 40))
    stack.extrude(Pos(30, 20) * (Rectangle(30, 20) - Rectangle(10, 0.15)), sheets=0, name="plate")
    job = stack.compile(material=lenient)
    assert any("narrower than the 0.2 mm kerf" in w for w in job.warnings)
    assert job.verify().ok
    slot = [op for op in job.ops if op.closed and op.length < 25]
    assert slot and abs(slot[0].length - 2 * (10 + 0.15)) < 0.01
