"""Heals only where the process is proven, and no self-declared cracks (docs/process.md).

- A heal bridges one kerf unless a calibrated ``heal_max_gap`` says more: a release beside
  the healed cut doubles the gap, and the simulator refuses that heal; the planner finds a
  plan without it (the sheet laid on after the cut).
- A heal's defocused pass keeps ``heal_keepout_below`` from a loose part's kerf in the
  sheets below.
- Only an axle spiral may declare a sever, whatever job.json says.
- The undersize check reads a release's side along its parent's direction.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from build123d import Circle, Pos, Rectangle
from shapely.geometry import LineString, box
from simhelpers import Ops, circle, one_stage, rect, sheet, spiral

from stackcad import Stack
from stackcad.job import Job
from stackcad.process.constants import DEFAULT_PROCESS, Process
from stackcad.process.ops import Op
from stackcad.simulate import UNDERSIZE, simulate
from stackcad.simulate.machine import is_spiral

SMALL, LARGE = box(7, 7, 13, 13), box(4, 4, 16, 16)


def _overhang(release=True) -> Ops:
    """A top sheet larger than its base; the base's cut is healed inside, where the top
    sheet's sliver is intact. The release outside (the frame of sheet 0 welded under the
    overhang) doubles the healed gap: 0.1 mm of the cut's kerf inside, 0.3 outside."""
    ops = Ops()
    base = ops.cut(0, rect(7, 7, 13, 13))
    if release:
        ops.release(base, "right", 1)
    ops.cut(1, rect(4, 4, 16, 16))
    ops.heal(1, rect(7, 7, 13, 13), "left")
    return ops


def test_a_heal_across_a_doubled_gap_is_refused_unless_calibrated():
    maps = [sheet(0, ("h", SMALL)), sheet(1, ("h", LARGE))]
    out = simulate(maps, _overhang().ops, one_stage(2))
    refused = next(p for p in out.errors if p.kind == "invalid op")
    assert refused.sheet == 1 and "heal 3 in sheet 1" in refused.message
    assert "bridge a 0.40 mm gap" in refused.message and "release 1's beside it" in refused.message
    assert "heal_max_gap, 0.2 mm" in refused.message and "stackcad calibrate heal" in refused.message
    wide = Process(heal_max_gap=0.4, calibrated=("heal_max_gap",))
    assert simulate(maps, _overhang().ops, one_stage(2), wide).ok
    # one kerf, as the paper's heal: no release, nothing refused
    assert not [p for p in simulate(maps, _overhang(release=False).ops, one_stage(2)).errors if p.kind == "invalid op"]


def _heal_over_a_loose_ring(gap: float):
    """A disc welded on a plate, a loose ring round it in sheet 1 ``gap`` mm outside its
    kerf... the heal in sheet 2 runs along a cut ``gap`` mm inside the ring's bore."""
    bore = 5.0
    maps = [
        sheet(0, ("a", LARGE)),
        sheet(1, ("ring", box(4, 4, 16, 16).difference(box(10 - bore, 10 - bore, 10 + bore, 10 + bore)))),
        sheet(2, ("a", LARGE)),
    ]
    ops = Ops()
    cut = ops.cut(2, rect(10 - bore + gap, 10 - bore + gap, 10 + bore - gap, 10 + bore - gap, grow=0))
    ops.heal(2, ops.ops[cut].points, "left")
    return maps, ops


def test_a_heal_keeps_the_keepout_from_a_loose_part_below():
    maps, ops = _heal_over_a_loose_ring(0.3)
    refused = [p for p in simulate(maps, ops.ops, one_stage(3)).errors if p.kind == "invalid op"]
    assert refused and "0.30 mm from the kerf of loose part 'ring' in sheet 1 below" in refused[0].message
    assert "heal_keepout_below, 0.6 mm" in refused[0].message and "stackcad calibrate heal" in refused[0].message
    safe = Process(heal_keepout_below=0.2, calibrated=("heal_keepout_below",))
    assert not [p for p in simulate(maps, ops.ops, one_stage(3), safe).errors if p.kind == "invalid op"]
    maps, ops = _heal_over_a_loose_ring(1.0)
    assert not [p for p in simulate(maps, ops.ops, one_stage(3)).errors if p.kind == "invalid op"]


def test_the_assumed_figures_follow_the_kerf_and_keepout():
    p = Process(kerf=0.3, heal_keepout=0.7)
    assert p.heal_max_gap == 0.3 and p.heal_keepout_below == 0.7
    assert [name for name, *_ in p.assumptions()] == ["heal_max_gap", "heal_keepout_below"]
    measured = Process.from_dict({**p.to_dict(), "heal_max_gap": 0.35, "calibrated": ["heal_max_gap"]})
    assert measured.heal_max_gap == 0.35 and [n for n, *_ in measured.assumptions()] == ["heal_keepout_below"]
    assert Process.from_dict({"kerf": 0.25}).heal_max_gap == 0.25  # an older job.json


# -- declared severs: the axle spiral only ----------------------------------------------


def _interior(points) -> list[Op]:
    ops = Ops()
    outline = ops.cut(0, rect(4, 4, 16, 16))
    ops.release(outline, "right", 1)
    weld = ops.add("weld", 1, points, False, None)
    ops.ops[weld].declared_severs = (1,)
    return ops.ops


def test_only_a_spiral_may_declare_a_sever():
    maps = [sheet(0, ("h", LARGE)), sheet(1, ("h", LARGE))]
    ok = simulate(maps, _interior(spiral(10, 10, 4.0)[::-1]), one_stage(2))  # path order reversed it
    assert ok.ok and [p.kind for p in ok.problems] == ["declared sever"]
    ring = circle(10, 10, 4.0)[:-12]  # an interior ring's weld, open at its gap
    out = simulate(maps, _interior(ring), one_stage(2))
    (e,) = out.errors
    assert not out.ok and e.kind == "unwanted sever" and e.sheet == 1
    assert "weld 2 severs body 'h' in sheet 1" in e.message and "only an axle spiral may" in e.message


def test_spirals_and_rings_told_apart():
    def op(points, closed=False):
        return Op(0, 0, "weld", 1, points, closed)

    assert is_spiral(op(spiral(10, 10, 4.0))) and is_spiral(op(spiral(10, 10, 1.5)[::-1]))
    assert not is_spiral(op(circle(10, 10, 4.0)[:-10]))
    assert not is_spiral(op(circle(10, 10, 4.0), closed=True))
    assert not is_spiral(op(rect(5, 5, 15, 15) + [(4.9, 6.0)]))
    assert not is_spiral(op([(0, 0), (5, 0), (10, 0), (15, 0), (20, 0), (25, 0), (30, 0), (35, 0)]))


def test_a_job_json_that_declares_a_ring_weld_fails_verify():
    """Earlier versions declared the sever of every interior ring weld: such a job.json
    must fail verify now, with the reason."""
    maps = [sheet(0, ("h", LARGE)), sheet(1, ("h", LARGE))]
    ops = _interior(circle(10, 10, 4.0)[:-12])
    job = Job("old", maps, {"h": ["h"]}, one_stage(2), ops, DEFAULT_PROCESS)
    again = Job.from_dict(job.to_dict())
    out = again.verify()
    assert not out.ok and any("only an axle spiral may" in p.message for p in out.errors)


# -- the undersize check reads the parent's side -----------------------------------------


@pytest.mark.parametrize("reverse", [False, True])
def test_a_reversed_release_trims_the_same_side(reverse):
    """Two bodies sharing an outline: the cut of the lower one fuses the upper one to it,
    and the release inside (the parent's left) trims the upper body, however path order ran
    the release."""
    maps = [sheet(0, ("a", LARGE)), sheet(1, ("b", LARGE))]
    ops = Ops()
    outline = ops.cut(0, rect(4, 4, 16, 16))
    rel = ops.release(outline, "left", 1)
    if reverse:
        ops.ops[rel].points = ops.ops[rel].points[::-1]
    out = simulate(maps, ops.ops, one_stage(2))
    trims = [p for p in out.warnings if p.kind == UNDERSIZE]
    assert [(p.bodies, p.sheet) for p in trims] == [(("b",), 1)], out.summary()
    assert "release 1 frees it from what cut 0 fused to it" in trims[0].message


# -- plans -------------------------------------------------------------------------------


def pivot() -> Stack:
    """A lever turning on an axle between a plate and the axle's cover (the scissors' joint)."""
    stack = Stack(sheets=3, thickness=3, size=(100, 60), name="pivot")
    stack.extrude(Pos(50, 30) * Rectangle(90, 50), sheets=0, name="plate")
    hole = Pos(30, 30) * Circle(4)
    lever = stack.extrude(Pos(45, 30) * Rectangle(50, 14) - hole, sheets=1, name="lever")
    stack.extrude(hole, sheets=1, name="axle")
    stack.extrude(Pos(30, 30) * Rectangle(14, 10), sheets=2, name="cover")
    stack.loosen(lever)
    return stack


@pytest.fixture(scope="module")
def pivot_job() -> Job:
    return pivot().compile()


def test_the_pivot_plans_no_heal_over_its_lever(pivot_job):
    """The axle's cut would need healing in the cover over the lever's running clearance,
    across the gap its release doubles: the cover goes on after the cut instead."""
    job = pivot_job
    assert job.verify().ok
    assert [s.top for s in job.stages] == [1, 2]
    assert "heal_max_gap" in job.stages[1].reason or "heal_keepout_below" in job.stages[1].reason
    for heal in (op for op in job.ops if op.kind == "heal"):
        assert heal.stage == 1 and heal.sheet == 2
    for op in job.ops:
        assert not op.declared_severs or is_spiral(op)


def test_fixed_stages_with_no_proven_heal_name_the_calibration():
    from stackcad.errors import PlanError

    with pytest.raises(PlanError, match=r"heal \d+ in sheet 2 .*cannot run: .*stackcad calibrate heal"):
        pivot().compile(stages=[[0, 1, 2]])


def bearing_block() -> Stack:
    """The issue's held-out model: a five-sheet block, 6 mm bores in sheets 1, 3 and 4, a
    10 mm bore in sheet 2, and a loose shaft (radius 6, collar radius 10 in sheet 2) trapped
    in them; every clearance is the kerf. Here at half size: bores 3 and 5, shaft 3, collar 5."""
    stack = Stack(sheets=5, thickness=3, size=(40, 40), name="bearing")
    block = Pos(20, 20) * Rectangle(30, 30)
    parts = [stack.extrude(block, sheets=0, name="base")]
    for s, r in ((1, 3), (2, 5), (3, 3), (4, 3)):
        parts.append(stack.extrude(block - Pos(20, 20) * Circle(r), sheets=s, name=f"ring{s}"))
    for s in range(1, 5):
        shaft = stack.extrude(Pos(20, 20) * Circle(5 if s == 2 else 3), sheets=s, name=f"shaft{s}")
        for part in parts:
            stack.loosen(shaft, part)
    return stack


def test_the_bearing_block_declares_no_crack():
    job = bearing_block().compile()
    out = job.verify()
    assert out.ok, out.summary()
    # the shaft's own spiral only: nothing cut through the block on purpose
    assert out.declared and all(p.bodies == ("shaft1",) for p in out.declared)
    assert not [op for op in job.ops if op.declared_severs and not is_spiral(op)]


# -- the heal calibration ----------------------------------------------------------------


@pytest.fixture(scope="module")
def heal_files() -> dict[str, bytes]:
    from stackcad.calibration.heal import heal_calibration

    return heal_calibration().outputs()


def test_the_heal_calibration_job_and_its_files(heal_files):
    from stackcad.calibration.heal import GAPS, heal_calibration

    cal = heal_calibration()
    heals = [op for op in cal.job.ops if op.kind == "heal"]
    assert len(heals) == len(GAPS) + 5 and all(op.sheet == 1 and op.stage == 1 for op in heals)
    widening = [op for op in cal.job.ops if "widens it" in op.note]
    # the second cut's kerf merges with the first: gaps of 1.5 and 2 kerfs
    for op, g in zip(widening, GAPS[1:]):
        square = next(o for o in cal.job.ops if o.note == f"gap {g:g} kerf: the square")
        assert op.points[0][0] == pytest.approx(square.points[0][0] - (g - 1) * 0.2)
    # each keep-out heal comes d from its tab's cut (the rule's distance) along one edge only
    from stackcad.calibration.heal import DISTANCES

    tabs = [op for op in cal.job.ops if op.note.startswith("tab for")]
    kept = [op for op in heals if op.note.startswith("keep-out")]
    for tab, heal, d in zip(tabs, kept, DISTANCES):
        assert tab.line.distance(heal.line) == pytest.approx(d)
        far = [LineString(e) for e in zip(heal.points, heal.points[1:] + heal.points[:1])]
        assert sorted(round(tab.line.distance(e), 3) for e in far)[1] >= 4.0
    text = heal_files["HEAL-CALIBRATION.txt"].decode()
    assert "1.5 kerf (0.30 mm)" in text and "stackcad calibrate heal --results" in text
    assert heal_files["heal.measurements.csv"].decode().splitlines()[0] == "test,value_mm,result,notes"


def test_the_job_sheet_and_readme_list_the_assumed_figures(heal_files):
    readme = heal_files["README.txt"].decode()
    assert "ASSUMED: heal_max_gap = 0.2 mm" in readme and "ASSUMED: heal_keepout_below = 0.6 mm" in readme
    sheet = heal_files["index.html"].decode()
    assert "heal_max_gap = 0.2 mm is an assumption" in sheet and "stackcad calibrate heal" in sheet


def test_the_heal_fit_writes_the_measured_figures(tmp_path):
    from click.testing import CliRunner

    from stackcad.cli import main
    from stackcad.machine.profiles import load_material

    results = tmp_path / "heal.measurements.csv"
    results.write_text(
        "test,value_mm,result,notes\ngap,0.2,held,\ngap,0.3,held,\ngap,0.4,open,\n"
        "keepout,1,free,\nkeepout,0.8,free,\nkeepout,0.6,stuck,\nkeepout,0.4,,not run\n"
    )
    out = tmp_path / "mine.toml"
    run = CliRunner().invoke(main, ["calibrate", "heal", "--results", str(results), "-o", str(out)])
    assert run.exit_code == 0, run.output
    p = load_material(out).process
    assert (p.heal_max_gap, p.heal_keepout_below) == (0.3, 0.8) and not p.assumptions()
    results.write_text("test,value_mm,result\ngap,0.2,maybe\n")
    bad = CliRunner().invoke(main, ["calibrate", "heal", "--results", str(results), "-o", str(out)])
    assert bad.exit_code != 0 and "line 2" in bad.output and "held or open" in bad.output


def test_a_profile_may_list_only_figures_it_sets(tmp_path):
    from stackcad.errors import ProfileError
    from stackcad.machine.profiles import load_material

    shipped = (Path(__file__).resolve().parents[1] / "src/stackcad/machine/profiles/materials/acrylic-3mm.toml").read_text()
    path = tmp_path / "bad.toml"
    path.write_text(shipped.replace("[heal]\n", '[heal]\ncalibrated = ["max_gap"]\n', 1))
    with pytest.raises(ProfileError, match=r"calibrated.*'max_gap'.*only where this file also sets it"):
        load_material(path)


def test_the_boxlid_needs_two_stages_and_no_unproven_heal():
    """The issue's boxlid: a base, a ring wall round a cavity, a lid; one body. The cavity's
    surplus comes out before the lid goes on; no heal bridges a doubled gap, nothing is
    declared severed."""
    stack = Stack(sheets=3, thickness=3, size=(100, 80), name="boxlid")
    outline = Pos(50, 40) * Rectangle(60, 40)
    stack.extrude(outline, sheets=0, name="base")
    stack.extrude(outline - Pos(50, 40) * Rectangle(40, 20), sheets=1, name="wall")
    stack.extrude(outline, sheets=2, name="lid")
    job = stack.compile()
    out = job.verify()
    assert out.ok, out.summary()
    assert len(job.stages) == 2 and not out.declared
    assert not [op for op in job.ops if op.declared_severs]


def test_a_calibrated_profile_keeps_the_one_stage_plan():
    """An overhang (a cap wider than its stem): the stem's cut through the cap is healed
    across the gap its release doubles. Where the heal calibration measured that a heal
    bridges that, the planner keeps the one-stage plan; by default the cap goes on later."""
    from stackcad.plan import plan

    stack = Stack(sheets=2, thickness=3, size=(100, 100), name="overhang")
    stack.extrude(Pos(50, 50) * Rectangle(40, 40), sheets=0, name="stem")
    stack.extrude(Pos(50, 50) * Rectangle(60, 60), sheets=1, name="cap")
    maps = stack.sheet_maps()
    proven = Process(heal_max_gap=0.4, calibrated=("heal_max_gap",))
    ops, stages, _ = plan(maps, proven)
    assert len(stages) == 1 and simulate(maps, ops, stages, proven).ok
    heals = [op for op in ops if op.kind == "heal"]
    assert sum(op.length for op in heals) == pytest.approx(4 * 40, rel=0.02)  # the stem's outline
    assert not simulate(maps, ops, stages).ok  # the default profile refuses that heal
    ops, stages, _ = plan(maps, DEFAULT_PROCESS)
    assert len(stages) == 2 and simulate(maps, ops, stages).ok
