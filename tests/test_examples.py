"""Every example in examples/ builds, verifies and keeps the paper's character.

Each example is run and compiled once per session (``compiled``); the tests read the
shared jobs. One test builds an example end to end through the CLI.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest
import shapely
from click.testing import CliRunner
from conftest import EXAMPLES, example

from stackcad.simulate import UNDERSIZE

NAMES = sorted(p.stem for p in EXAMPLES.glob("*.py"))
PAPER = ("scissors", "pinball", "campus", "robot", "horse", "air_hockey")


class Compiled:
    def __init__(self, name: str):
        built = example(name)  # shared with the other test files
        self.stack, self.job, self.outcome = built.stack, built.job, built.outcome

    def kinds(self) -> dict[str, int]:
        out: dict[str, int] = {}
        for op in self.job.ops:
            out[op.kind] = out.get(op.kind, 0) + 1
        return out


@pytest.fixture(scope="session")
def compiled():
    """``compiled(name)``: the example's stack, job and outcome, built once per session."""
    cache: dict[str, Compiled] = {}

    def get(name: str) -> Compiled:
        if name not in cache:
            cache[name] = Compiled(name)
        return cache[name]

    return get


def test_the_papers_objects_are_all_examples():
    assert set(PAPER) <= set(NAMES)


@pytest.mark.parametrize("name", NAMES)
def test_example_builds_and_verifies(compiled, name):
    c = compiled(name)
    assert c.outcome.ok, c.outcome
    # every body comes out as one piece of its own
    for body in c.job.bodies:
        assert len(c.outcome.pieces_of(body)) == 1, body


@pytest.mark.parametrize("name", NAMES)
def test_example_report_has_time_and_verdict(compiled, name):
    c = compiled(name)
    text = c.job.report()
    assert "verify: ok" in text
    assert re.search(r"\btime\b", text)  # the estimate, however it is formatted
    assert 0 < c.job.estimate() < 3600


@pytest.mark.parametrize(
    "name, loose",
    [
        ("scissors", {"top_blade"}),
        ("pinball", {"flipper_left", "flipper_right", "plunger"}),
        ("robot", {"left_arm", "right_arm"}),
        ("horse", {"gear.driver", "gear.driven"}),
        ("air_hockey", {"puck", "mallet_0", "mallet_1"}),
        ("campus", set()),
    ],
)
def test_moving_parts_come_out_loose(compiled, name, loose):
    c = compiled(name)
    frame = max(c.job.bodies, key=lambda b: len(c.job.bodies[b]))  # the body everything else sits in
    assert set(c.job.bodies) - {frame} == loose
    pieces = {c.outcome.piece_of(b).index for b in c.job.bodies}
    assert len(pieces) == len(c.job.bodies)


@pytest.mark.parametrize("name", ["campus", "air_hockey"])
def test_pyramids_need_no_heals(compiled, name):
    # the paper's first class of objects: every sheet stands on the one below
    c = compiled(name)
    assert c.kinds().get("heal", 0) == 0


@pytest.mark.parametrize("name", ["scissors", "pinball", "robot"])
def test_axle_covers_go_on_after_the_axles_cut(compiled, name):
    """In one stage the axle's cut through its cover would be healed across the gap its
    release doubles, over the moving part's clearance: neither is proven (docs/process.md),
    so the covers' sheet is laid on after the cut, and no heal is over a loose part."""
    c = compiled(name)
    assert [s.top for s in c.job.stages] == [1, 2]
    assert "heal_max_gap" in c.job.stages[1].reason
    assert all(op.stage == 1 for op in c.job.ops if op.kind == "heal")
    assert not [op for op in c.job.ops if op.declared_severs and "spiral" not in op.note]


@pytest.mark.parametrize("name", ["campus", "air_hockey"])
def test_a_break_that_saves_over_15_percent_is_taken(compiled, name):
    """One stage would do, but cutting the lowest sheets first spares releases: the break
    saves more than 15 % of the job's time, so "auto" takes it and lists both plans. (The
    pinball's and robot's break is the covers', test_axle_covers_go_on_after_the_axles_cut.)"""
    job = compiled(name).job
    assert len(job.stages) == 2
    options = job.extras["stage_options"]
    fewest = next(o for o in options if len(o["stages"]) == 1)
    (chosen,) = [o for o in options if o["chosen"]]
    assert len(chosen["stages"]) == 2 and chosen["total_seconds"] < 0.85 * fewest["total_seconds"]
    # the break saves 15 % of any order of the one stage's draft: it was never simulated nor ordered
    assert fewest["simulated"] is False and fewest["ordered"] is False
    assert "drafted: not simulated nor ordered" in job.report(verify=False)


def test_horse_needs_two_stages_for_the_surplus_between_its_gears(compiled):
    c = compiled("horse")
    first, second = c.job.stages
    assert first.sheets == [0, 1] and second.sheets == [0, 1, 2]
    assert "trapped" in second.reason
    text = second.instructions.lower()
    assert "remove" in text and "sheet 1" in text
    # the gears and their knobs come out as two pieces that turn on the stand's axles
    for gear in ("gear.driver", "gear.driven"):
        assert set(c.outcome.piece_of(gear).sheets) == {1, 2}
    assert "stage 2" in c.job.report()


def test_gears_mesh_without_touching(compiled):
    c = compiled("horse")
    gears = c.stack.sheet_map(1)
    a, b = gears.geometry("gear.driver"), gears.geometry("gear.driven")
    assert 0 < a.distance(b) < 1.0  # close enough to mesh, apart enough to turn


def test_cli_builds_an_example_end_to_end(tmp_path):
    from stackcad.cli import main

    out = tmp_path / "robot"
    picture = tmp_path / "robot.svg"
    result = CliRunner().invoke(main, ["build", str(EXAMPLES / "robot.py"), "-o", str(out), "--preview", str(picture)])
    assert result.exit_code == 0, result.output
    assert "verify: ok" in result.output
    job = json.loads((out / "job.json").read_text())
    assert job["name"] == "robot" and len(job["sheets"]) == 3
    assert any(Path(p).suffix == ".svg" for p in out.iterdir())
    assert picture.read_text(encoding="utf-8").lstrip().startswith("<?xml")
    assert 'id="sheet-2"' in picture.read_text(encoding="utf-8")


def _as_made(sheet_map, body: str, kerf: float):
    """What a round kerf can make of ``body`` in one sheet: its design, with the corners of
    the surplus sharper than the kerf's radius left on it, less half a kerf where it meets
    another body (the cut between two bodies runs on the line)."""
    half = kerf / 2
    design = sheet_map.geometry(body).buffer(0.01, join_style="mitre").buffer(-0.01, join_style="mitre")
    reach = sheet_map.work_area.difference(design).buffer(-half).buffer(half)
    design = design.union(sheet_map.work_area.difference(reach).intersection(design.buffer(4 * half)))
    others = [r.polygon for r in sheet_map.regions if r.label is not None and r.label != body]
    return design.difference(shapely.union_all(others).buffer(half)) if others else design


def _farthest(a, b, skip, step: float = 0.05):
    """The point of ``a``'s boundary farthest from ``b``'s (points near ``skip`` left out), and how far."""
    line = a.boundary
    pts = [line.interpolate(t) for t in np.arange(0.0, line.length, step)]
    pts = [p for p in pts if skip.is_empty or p.distance(skip) > 0.3]
    return max(((p.distance(b.boundary), p) for p in pts), key=lambda t: t[0], default=(0.0, None))


@pytest.mark.parametrize("name", NAMES)
def test_bodies_come_out_at_their_designed_size(compiled, name):
    """Each body's simulated outline, sheet by sheet, against its design: within 0.05 mm,
    except where verify warns that a release trims it (then by what the warning says).

    Left out: the ends of open paths, where the kerf-offset paths run back to their
    junction and nick the corner by up to half a kerf."""
    c = compiled(name)
    job, out = c.job, c.outcome
    warned = {(p.bodies[0], p.sheet): p for p in out.warnings if p.kind == UNDERSIZE}
    ends = shapely.MultiPoint([op.points[i] for op in job.ops if not op.closed for i in (0, -1)])
    off = []
    for m in job.sheet_maps:
        for body in sorted({r.label for r in m.regions if r.label is not None}):
            made, expected = out.material(body, m.index), _as_made(m, body, job.process.kerf)
            d, at = max(_farthest(made, expected, ends), _farthest(expected, made, ends), key=lambda t: t[0])
            problem = warned.get((body, m.index))
            allowed = 0.05 if problem is None else float(re.search(r"up to ([\d.]+) mm", problem.message)[1]) + 0.05
            if d > allowed:
                off.append(f"{body} in sheet {m.index}: {d:.3f} mm off near ({at.x:.2f}, {at.y:.2f})")
    assert not off, off


@pytest.mark.parametrize("name", NAMES)
def test_no_plan_cuts_faster_than_the_design_bound(compiled, name):
    """stackcad.job.bound: the design's bound leaves out travel and heals and counts every
    boundary once, at its shallowest cut, so the pens' cutting time is at least the bound."""
    t = compiled(name).job.timing()
    assert t.design.seconds > 0
    assert t.total.cutting >= t.design.seconds * (1 - 1e-9)
    assert compiled(name).job.extras["time"]["design_bound_s"] == round(t.design.seconds, 1)
    assert f"laser time is {t.total.seconds / t.design.seconds:.2f}x it" in "\n".join(t.lines())


def test_the_campus_plate_s_release_follows_its_offset_and_a_sharp_tip_s_is_dented(compiled):
    """A release is dented toward its parent only where the sliver between them is wider
    than a kerf by more than ``SLIVER_TOL``. The campus's rounded site plate has vertices a
    few 1e-5 mm past its release's edges (the arcs' vertices, kerf-offset): the release is
    the plain offset of its parent, vertex for vertex. A sharp tip, which the offset inside
    it cuts off by more than a kerf, still gets its dent."""
    from stackcad.plan.paths import SLIVER_TOL, offset_path, release_path
    from stackcad.process.ops import Op

    job = compiled("campus").job
    kerf, offset = job.process.kerf, job.process.release_offset
    by_id = {op.id: op for op in job.ops}
    plate = max((op for op in job.ops if op.kind == "cut" and op.closed), key=lambda op: shapely.Polygon(op.points).area)
    (release,) = [op for op in job.ops if op.kind == "release" and op.parent == plate.id]
    line = shapely.LineString(list(plate.points) + [plate.points[0]])
    sign = 1 if release.side == "left" else -1
    plain = offset_path(line, sign * offset, set())
    gaps = shapely.distance(plain, shapely.points(np.asarray(shapely.segmentize(line, 0.05).coords)))
    assert ((gaps > kerf + 1e-6) & (gaps < 4 * kerf)).sum() > 100  # what the old 1e-6 dented
    assert gaps[gaps < 4 * kerf].max() < kerf + SLIVER_TOL
    assert shapely.equals_exact(release_path(by_id[plate.id], sign * offset, kerf), plain, 0)
    saw = [(0, 0), (40, 0), (40, 20), (20, 2), (0, 20)]  # counter-clockwise: the release inside
    tip = shapely.Point(40, 20)  # 42 degrees
    assert offset_path(shapely.LineString(saw + [saw[0]]), offset, set()).distance(tip) > 1.5 * kerf
    assert release_path(Op(1, 0, "cut", 0, saw, True), offset, kerf).distance(tip) < kerf
