"""Hand-built jobs for the export tests, the geometry each one must produce, and checks of both.

Jobs are built from SheetMaps, Stages and Ops directly (no model, no planner), so the
writers are tested on exactly what they receive. ``expected_runs`` states, by hand, the
toolpaths a job must become in run order: what every reader test compares against.
"""

from __future__ import annotations

import math

import shapely
from shapely.geometry import LineString, box

from stackcad.job import Job
from stackcad.model.sheetmap import Region, SheetMap
from stackcad.process.ops import Op, Stage

W, H = 100.0, 60.0
T = 3.0


def pts(*xy: tuple[float, float]) -> list[tuple[float, float]]:
    """Points as floats, as the planner makes them (job.json writes ints without a ".0")."""
    return [(float(x), float(y)) for x, y in xy]


def circle(cx: float, cy: float, r: float, n: int = 64) -> list[tuple[float, float]]:
    """A counter-clockwise circle as ``n`` points, first not repeated."""
    return [(cx + r * math.cos(2 * math.pi * i / n), cy + r * math.sin(2 * math.pi * i / n)) for i in range(n)]


def sheets(count: int, thickness: float = T) -> list[SheetMap]:
    """``count`` sheets, all surplus (the writers do not read regions)."""
    return [SheetMap(i, thickness * i, thickness, W, H, [Region(None, box(0, 0, W, H))]) for i in range(count)]


def demo_job() -> Job:
    """Three 3 mm sheets, one stage, one op of each kind: a cut through all, a weld of sheet
    1 to 0, a release of the weld's top sheet and a heal of the top sheet."""
    ops = [
        Op(0, 0, "cut", 0, circle(30, 30, 10), closed=True),
        Op(1, 0, "weld", 1, pts((50, 10), (90, 10), (90, 50), (50, 50)), closed=True),
        Op(2, 0, "release", 2, pts((50.2, 10.2), (89.8, 10.2)), side="left", parent=1),
        Op(3, 0, "heal", 2, pts((60, 20), (80, 20)), side="left", parent=0),
    ]
    return Job("demo", sheets(3), {"a": ["a"]}, [Stage(0, [0, 1, 2])], ops, material="acrylic-3mm",
               provenance={"stackcad": "test", "command": "pytest"})


def demo_runs() -> list[tuple[list[tuple[float, float]], bool]]:
    """demo_job's toolpaths in run order: the ops in job order, the heal as its cut 0.4 mm to
    the left of the gap, then the defocused pass along the gap."""
    job = demo_job()
    runs = [(list(op.points), op.closed) for op in job.ops[:3]]
    runs.append(([(60, 20.4), (80, 20.4)], False))
    runs.append(([(60, 20), (80, 20)], False))
    return runs


def two_stage_job() -> Job:
    """Four sheets in two stages: sheets 0-1 first (with a heal of sheet 1), then 2-3 on top."""
    ops = [
        Op(0, 0, "cut", 0, pts((10, 10), (40, 10), (40, 40), (10, 40)), closed=True),
        Op(1, 0, "heal", 1, pts((15, 10), (35, 10)), side="left", parent=0),
        Op(2, 1, "cut", 2, circle(70, 30, 8, 48), closed=True),
        Op(3, 1, "weld", 3, pts((60, 10), (90, 10))),
    ]
    stages = [Stage(0, [0, 1], instructions="Lay sheets 0 and 1."), Stage(1, [0, 1, 2, 3], instructions="Remove the surplus; lay sheets 2 and 3.", reason="a heal below the top sheet")]
    return Job("two", sheets(4), {"a": ["a"]}, stages, ops, material="acrylic-3mm")


def many_settings_job() -> Job:
    """Six sheets, one stage, 11 settings (cuts from every sheet, welds at every interface)
    and a heal: more pens than a ULS driver offers."""
    ops, i = [], 0
    for k in range(6):
        ops.append(Op(i, 0, "cut", k, pts((5 + 8 * k, 5), (5 + 8 * k, 25))))
        i += 1
    for k in range(1, 6):
        ops.append(Op(i, 0, "weld", k, pts((5 + 8 * k, 35), (5 + 8 * k, 55))))
        i += 1
    ops.append(Op(i, 0, "heal", 5, pts((60, 40), (90, 40)), side="right"))
    return Job("many", sheets(6), {"a": ["a"]}, [Stage(0, list(range(6)))], ops, material="acrylic-3mm")


def hausdorff(a: list[tuple[float, float]], b: list[tuple[float, float]]) -> float:
    """Hausdorff distance between two polylines (densified: shapely otherwise compares vertices only)."""
    return float(shapely.hausdorff_distance(LineString(a), LineString(b), densify=0.001))


def closed_ring(points: list[tuple[float, float]], closed: bool) -> list[tuple[float, float]]:
    """The polyline a path draws: a closed path returns to its start."""
    return list(points) + ([points[0]] if closed else [])


def test_demo_job_ops_stay_in_their_stage():
    job = demo_job()
    for op in job.ops:
        stage = job.stages[op.stage]
        assert op.sheet in stage.sheets


def test_demo_runs_follow_the_job_order():
    runs = demo_runs()
    assert len(runs) == len(demo_job().ops) + 1  # a heal runs twice: offset cut, defocus
    assert math.isclose(runs[3][0][0][1] - runs[4][0][0][1], 0.4)  # the heal cut is 0.4 mm left of the gap
