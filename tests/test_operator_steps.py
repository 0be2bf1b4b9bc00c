"""The operator's steps between and during stages are what the simulation did, with focus.

Each stage records (job.json ``stages[i]``): ``remove``, exactly the pieces the simulation
lifts out at the break before it, each once, the ones that must come out flagged;
``focus``, the height of the top of the stack above the bed; and ``steps``, remove / lay /
focus / lower table / raise table in order, from which ``instructions`` are written. The
laser files' Z settings, README.txt, the report, the settings table, the time estimate
and the preview say the same.

Jobs: the horse (two stages, examples/horse.py), a box with a drawer (two stages: sheets
0-2, then the lid, healed) and the slider master's example (two stages).
"""

from __future__ import annotations

import configparser
import csv
import dataclasses
import json
import re
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
from conftest import example
from build123d import Pos, Rectangle
from shapely.geometry import Point
from stackcad.masters.examples import EXAMPLES

from stackcad import Job, Stack
from stackcad.machine.profiles import load_machine
from stackcad.preview import to_svg

ROOT = Path(__file__).resolve().parents[1]
DEFOCUS = 3.0  # the acrylic profiles' heal_defocus


def drawer_box() -> Stack:
    """Bottom plate (sheet 0), walls (sheets 1-2) round a cavity, a loose drawer in it
    (sheet 1), a lid (sheet 3): the surplus round the drawer and above it must come out
    before the lid goes on."""
    stack = Stack(sheets=4, thickness=3, size=(100, 80), name="drawer_box")
    stack.extrude(Pos(50, 40) * Rectangle(80, 60), sheets=0, name="bottom")
    stack.extrude(Pos(50, 40) * (Rectangle(80, 60) - Rectangle(60, 40)), sheets=(1, 2), name="walls")
    drawer = stack.extrude(Pos(50, 40) * Rectangle(50, 30), sheets=1, name="drawer")
    stack.loosen(drawer)
    # the lid overhangs the walls: its outline lies over nothing to weld to, so an inset
    # ring welds it and is healed (a lid flush with the walls is welded along its outline)
    stack.extrude(Pos(50, 40) * Rectangle(90, 70), sheets=3, name="lid")
    return stack


@pytest.fixture(scope="module")
def horse() -> Job:
    return example("horse").job


@pytest.fixture(scope="module")
def box() -> Job:
    return drawer_box().compile()


@pytest.fixture(scope="module")
def slider() -> Job:
    stack, _ = EXAMPLES["slider_in_rail"]()
    return stack.compile()


@pytest.fixture(scope="module")
def jobs(horse, box, slider) -> dict[str, Job]:
    return {"horse": horse, "box": box, "slider": slider}


NAMES = ["horse", "box", "slider"]


def inside(piece, point) -> bool:
    return any(poly.buffer(1e-6).covers(Point(point)) for _, poly in piece.cells)


# -- what is removed: the simulation's pieces, each once -------------------------------
@pytest.mark.parametrize("name", NAMES)
def test_remove_is_what_the_simulation_lifts_out(jobs, name):
    job = jobs[name]
    outcome = job.simulate()
    assert outcome.ok, outcome
    assert job.stages[0].remove == []
    listed = 0
    for before, stage in zip(job.stages, job.stages[1:]):
        lifted = outcome.lifted_after(before.index)
        assert len(stage.remove) == len(lifted)  # the slider's break lifts nothing: nothing must come out
        for entry, lift in zip(stage.remove, lifted):
            assert entry["sheets"] == list(lift.sheets)
            assert entry["area"] == pytest.approx(lift.area, abs=0.1)
            assert inside(lift.piece, entry["point"])
            # the point names this piece and no other lifted one
            others = [other for other in outcome.lifted if other is not lift and inside(other.piece, entry["point"])]
            assert not [o for o in others if set(o.sheets) & set(entry["sheets"])]
        listed += len(stage.remove)
        # the remove steps are the remove list, in order, first
        steps = [s for s in stage.steps if s["do"] == "remove"]
        assert [{k: v for k, v in s.items() if k != "do"} for s in steps] == stage.remove
        assert stage.steps[: len(steps)] == steps
    assert listed == len(outcome.lifted)  # none left out, none twice


def test_box_removes_only_the_surplus_the_lid_would_trap(box):
    """Two stages (the fewest: the lid alone after sheets 0-2), and at the break only what
    would be trapped under the lid: the cavity over the drawer and the ring round it. The
    frame stays in place, keeping the stack from shifting (docs/process.md, Stages)."""
    assert [s.sheets for s in box.stages] == [[0, 1, 2], [0, 1, 2, 3]]
    second = box.stages[1].remove
    assert all(e["forces_break"] and "trapped under body 'bottom' in sheet 3" in e["why"] for e in second)
    (cavity,) = [e for e in second if e["sheets"] == [2]]
    assert cavity["point"] == pytest.approx([50.0, 40.0], abs=0.5)
    assert cavity["area"] == pytest.approx(50 * 30, rel=0.05)  # over the drawer, less the kerf
    assert "'drawer'" in cavity["why"]  # the drawer lies under it
    (ring,) = [e for e in second if e["sheets"] == [1, 2]]
    assert ring["area"] == pytest.approx(2 * (60 * 40) - 2 * 50 * 30, rel=0.05)  # round the drawer, both sheets
    assert sum(e["area"] for e in second) < 60 * 40 * 2  # no frame (about 9500 mm^2) among them


def test_horse_names_the_surplus_between_the_gears_as_the_reason(horse):
    first, second = horse.stages
    m = re.search(r"sheet (\d+) at \(([-\d.]+), ([-\d.]+)\)", second.reason)
    assert m and "trapped" in second.reason
    lifted = horse.simulate().lifted_after(first.index)
    reason_point = (float(m[2]), float(m[3]))
    flagged = [e for e in second.remove if e["forces_break"]]
    assert len(flagged) == 1 and flagged[0]["sheets"] == [int(m[1])]
    (piece,) = [lift for lift in lifted if lift.to_dict()["point"] == flagged[0]["point"]]
    assert piece.piece.cells[0][1].distance(Point(reason_point)) < 0.5  # the piece the reason names
    assert "must come out" in second.instructions


def test_slider_break_removes_nothing_that_can_stay(slider):
    """The slider's break exists because a cut would need a heal below the top sheet (an
    interior ring weld's, which may not stay a crack), not for a piece: the channel's surplus may
    stay in (it comes out with the rest at the end), so the operator is asked to remove
    nothing, and the simulation, which follows the instructions, agrees."""
    _, second = slider.stages
    assert second.remove == [] and "would need healing under sheet 2" in second.reason
    assert not [s for s in second.steps if s["do"] == "remove"]
    outcome = slider.simulate()
    assert outcome.ok and outcome.lifted == []
    assert any(p["sheets"] == [1] and not p["bodies"] for p in slider.stages[-1].out)  # taken out at the end


# -- focus --------------------------------------------------------------------------------
def test_focus_is_the_height_of_the_stack(horse, box, slider):
    assert [s.focus for s in horse.stages] == [6.0, 9.0]
    assert [s.focus for s in box.stages] == [9.0, 12.0]
    assert [s.focus for s in slider.stages] == [6.0, 9.0]
    for job in (horse, box, slider):
        for s in job.stages:
            (focus,) = [step for step in s.steps if step["do"] == "focus"]
            assert focus["height"] == s.focus


def test_focus_with_unequal_sheets():
    stack = Stack(sheets=3, thickness=(3, 5, 3), size=(100, 100), name="box")
    stack.extrude(Pos(50, 50) * Rectangle(60, 60), sheets=0, name="floor")
    stack.extrude(Pos(50, 50) * (Rectangle(60, 60) - Rectangle(40, 40)), sheets=1, name="wall")
    stack.extrude(Pos(50, 50) * Rectangle(60, 60), sheets=2, name="lid")
    job = stack.compile()
    assert [s.focus for s in job.stages] == [3 + 5, 3 + 5 + 3]
    assert "8 mm above the bed" in job.stages[0].instructions
    assert "11 mm above the bed" in job.stages[1].instructions


# -- steps --------------------------------------------------------------------------------
@pytest.mark.parametrize("name", NAMES)
def test_steps_come_in_order(jobs, name):
    from stackcad.process.ops import STEP_KINDS, steps_text

    job = jobs[name]
    previous_top = -1
    for stage in job.stages:
        kinds = [s["do"] for s in stage.steps]
        assert set(kinds) <= set(STEP_KINDS)
        heals = any(op.kind == "heal" for op in job.ops_in(stage.index))
        tail = ", lower table, raise table" if heals else ""
        assert re.fullmatch(r"(remove, )*(lay, )+focus" + tail, ", ".join(kinds)), kinds
        laid = [s for s in stage.steps if s["do"] == "lay"]
        assert [s["sheet"] for s in laid] == list(range(previous_top + 1, stage.top + 1))
        assert [s["on"] for s in laid][:1] == (["bed"] if previous_top < 0 else ["top"])
        if heals:
            lower, back = stage.steps[-2:]
            assert lower["mm"] == back["mm"] == DEFOCUS
            assert lower["height"] == stage.focus + DEFOCUS and back["height"] == stage.focus
            assert lower["unless"] == back["unless"] == "per-pen Z"
        assert stage.instructions == steps_text(stage.steps, stage.reason)  # text from the data
        previous_top = stage.top


def test_steps_on_machines_with_and_without_per_pen_z(box):
    stage = box.stages[1]
    assert [s["do"] for s in stage.steps_for(True)][-1] == "focus"
    assert [s["do"] for s in stage.steps_for(False)][-2:] == ["lower table", "raise table"]


# -- job.json -----------------------------------------------------------------------------
def test_job_json_carries_the_stage_keys_and_reads_back(box, tmp_path):
    data = json.loads(box.to_json())
    second = data["stages"][1]
    assert list(second)[:4] == ["index", "sheets", "instructions", "reason"]
    assert second["focus"] == 12.0 and second["remove"] and second["steps"]
    assert data["stages"][-1]["out"] and "out" not in data["stages"][0]
    again = Job.from_json(box.to_json())
    assert again.stages == box.stages
    assert again.to_json() == box.to_json()


def test_a_version_1_file_without_the_new_keys_still_loads(box, tmp_path):
    data = json.loads(box.to_json())
    for s in data["stages"]:
        for key in ("focus", "remove", "steps", "out"):
            s.pop(key, None)
    path = tmp_path / "job.json"
    path.write_text(json.dumps(data))
    old = Job.from_json(path)
    assert [s.focus for s in old.stages] == [None] * 2 and not old.stages[1].steps
    report = old.report()
    assert "focus 12 mm above the bed" in report
    assert "the simulation lifts out the surplus in sheet 2 at (50.0, 40.0)" in report
    assert "Lower the table by 3 mm" in report
    old.save(tmp_path / "out", machine="uls-vls3.50")
    readme = (tmp_path / "out" / "README.txt").read_text()
    assert "Stage 2 of 2 (sheets 0-3): focus 12 mm above the bed" in readme
    flat = re.sub(r"\n +", " ", readme)
    assert "Raise the table by 3 mm after the heal defocus pass and focus again on the top of the stack, 12" in flat


# -- the laser files agree -------------------------------------------------------------
def read_las(path: Path):
    parser = configparser.ConfigParser()
    parser.optionxform = str
    parser.read_string(path.read_bytes().decode("ascii"))
    (section,) = parser.sections()
    return parser[section]


def mils(mm: float) -> int:
    return round(mm / 0.0254)


@pytest.fixture(scope="module")
def saved(box, tmp_path_factory) -> dict[str, Path]:
    root = tmp_path_factory.mktemp("operator")
    out = {}
    for machine in ("uls-vls3.50", "uls-vls4.60", "lightburn-co2", "grbl-z"):
        out[machine] = root / machine
        box.save(out[machine], machine=machine)
    return out


def test_las_per_pen_z_is_the_focus_and_the_defocus(box, saved):
    for number, stage in enumerate(box.stages, start=1):
        (las_file,) = sorted(saved["uls-vls4.60"].glob(f"*.stage{number}.set*.las"))
        las = read_las(las_file)
        zdisp = [int(v) for v in las["PenZDisp"].split()]
        pens = json.loads((saved["uls-vls4.60"] / "job.json").read_text())["extras"]["pens"]
        kinds = next(p for p in pens if p["stage"] == stage.index)["pens"]
        want = [mils(stage.focus + (DEFOCUS if p["kind"] == "heal-defocus" else 0.0)) for p in kinds]
        assert zdisp[: len(kinds)] == want
        assert las["UseZPos"] == "1"
        table = las_file.parent / las_file.name.replace(".las", ".settings.csv")
        rows = list(csv.DictReader(table.open()))
        assert [float(r["focus mm"]) for r in rows] == [
            stage.focus + (DEFOCUS if p["kind"] == "heal-defocus" else 0.0) for p in kinds
        ]
    # the defocused pass of stage 2 is 9 + 3 = 12 mm above the bed: 472 mils
    assert mils(12.0) == 472


def test_uls_without_per_pen_z_says_the_table_moves_with_heights(box, saved):
    folder = saved["uls-vls3.50"]
    (las_file,) = [f for f in folder.glob("drawer_box.stage2.set*.las") if "PenZDisp" in f.read_text()][-1:]
    las = read_las(las_file)
    assert las["UseZPos"] == "0" and set(las["PenZDisp"].split()) == {"0"}
    readme = (folder / "README.txt").read_text()
    flat = re.sub(r"\n +", " ", readme)
    stage2 = flat[flat.index("Stage 2 of 2"):flat.index("After stage 2: take out")]
    order = [stage2.index(s) for s in (
        "focus 12 mm above the bed",
        "Remove the surplus in sheets 1-2 at (77.5, 40.0)",
        "Remove the surplus in sheet 2 at (50.0, 40.0)",
        "Lay sheet 3 (3 mm) on top",
        "Focus the laser on the top of the stack, 12 mm above the bed.",
        "Set 1 of 2",
        "Set 2 of 2",
        "Lower the table by 3 mm before the heal defocus pass (focus 3 mm above the stack, 15 mm above the bed).",
        "Raise the table by 3 mm after the heal defocus pass and focus again on the top of the stack, 12 mm above the bed.",
    )]
    assert order == sorted(order)
    assert "focus back on the top of the stack" not in stage2  # the set's own words, without a height, are replaced
    stage1 = flat[flat.index("Stage 1 of 2"):flat.index("Stage 2 of 2")]
    assert "Lower the table" not in stage1  # no heal in stage 1
    assert "Remove the surplus in sheets 0-1" not in flat  # the frame stays
    after = flat[flat.index("After stage 2: take out"):]
    assert "body 'drawer' in sheet 1" in after and "body 'bottom' in sheets 0-3" in after
    assert "the surplus in sheet 3" in after


def test_lightburn_and_gcode_z_agree_with_the_focus(box, saved):
    for number, stage in enumerate(box.stages, start=1):
        (lbrn,) = saved["lightburn-co2"].glob(f"*.stage{number}.set1.lbrn2")
        root = ET.parse(lbrn, parser=ET.XMLParser(target=ET.TreeBuilder(insert_comments=True))).getroot()
        comments = [c.text for c in root if c.tag is ET.Comment]
        note = next(c for c in comments if "focus" in c)
        assert f"the top of the stack, {stage.focus:g} mm above the bed" in note
        offsets = [float({c.tag: c.get("Value") for c in cs}["zOffset"]) for cs in root.iter("CutSetting")]
        heals = any(op.kind == "heal" for op in box.ops_in(stage.index))
        assert offsets[-1] == (-DEFOCUS if heals else 0.0) and set(offsets[:-1]) == {0.0}
        if heals:
            assert f"focus {stage.focus + DEFOCUS:g} mm above the bed" in note
        (gcode,) = saved["grbl-z"].glob(f"*.stage{number}.set1.gcode")
        text = gcode.read_text()
        assert f"Z0 = focus on the top of the stack, {stage.focus:g} mm above the bed" in text
        moves = re.findall(r"^G0 Z([-\d.]+) ; focus ([\d.]+) mm above the bed$", text, re.MULTILINE)
        assert moves and all(float(f) == pytest.approx(stage.focus + float(z)) for z, f in moves)  # +Z is away
        assert [float(z) for z, _ in moves][-1] == (DEFOCUS if heals else 0.0)


# -- report, time, preview ----------------------------------------------------------------
def test_report_shows_focus_removals_and_what_comes_out(box, horse):
    text = box.report()
    for line in (
        "stage 1: sheets 0-2, 4 ops, focus 9 mm above the bed",
        "stage 2: sheets 0-3, 3 ops, focus 12 mm above the bed",
        "2. Remove the surplus in sheet 2 at (50.0, 40.0)",
        "after stage 2, take out:",
        "body 'drawer' in sheet 1",
        "Raise the table by 3 mm after the heal defocus pass and focus again on the top of the stack, 12 mm above the bed.",
    ):
        assert line in text, line
    horse_text = horse.report()
    assert "focus 9 mm above the bed" in horse_text and "Remove the surplus in sheet 1 at (97.5, 55.0)" in horse_text


def test_time_adds_an_allowance_per_manual_step(box):
    uls = load_machine("uls-vls3.50")
    t = box.timing(uls)
    steps = sum(len(s.steps_for(uls.per_pen_z)) for s in box.stages)
    assert t.manual_steps == steps == 4 + 6
    assert t.manual_seconds == steps * uls.manual_step_seconds == steps * 30
    assert t.all_seconds == pytest.approx(t.total.seconds + t.manual_seconds)
    assert t.to_dict()["seconds"] == round(t.total.seconds, 1)  # laser time stays as it was
    assert t.to_dict()["manual_seconds"] == steps * 30
    fast = dataclasses.replace(uls, manual_step_seconds=10.0)
    assert box.timing(fast).manual_seconds == steps * 10
    with_z = box.timing(load_machine("uls-vls4.60"))
    assert with_z.manual_steps == steps - 2  # the machine moves Z for the heal stage itself
    lines = box.report()
    assert "manual steps: 10 at 0:30 each, 5:00 (not laser time" in lines and "in all: " in lines


def test_profile_reads_manual_step_seconds(tmp_path):
    source = (ROOT / "src" / "stackcad" / "machine" / "profiles" / "machines" / "uls-vls3.50.toml").read_text()
    assert "manual_step_seconds = 30.0" in source
    path = tmp_path / "mine.toml"
    path.write_text(source.replace("manual_step_seconds = 30.0", "manual_step_seconds = 12.5"))
    assert load_machine(path).manual_step_seconds == 12.5
    path.write_text(source.replace("manual_step_seconds = 30.0", "manual_step_seconds = -1"))
    with pytest.raises(Exception, match="manual_step_seconds"):
        load_machine(path)


def test_preview_marks_the_pieces_to_remove_per_break(box):
    svg = to_svg(box)
    assert 'id="remove-stage-1"' not in svg
    assert svg.count('id="remove-stage-2"') == 1 and 'id="remove-stage-3"' not in svg
    assert "remove 2 pieces first" in svg and 'id="legend-remove"' in svg
