"""Heals bend the intact sliver over the gap (docs/process.md, heal): the planner picks the side
from the geometry, and the simulator refuses a heal whose sliver a release evaporated.

The symmetry test is the one that would have caught heals on a fixed side: mirroring a
design runs every circle the other way round, so a fixed "left" lands on the other side.
"""

from __future__ import annotations

import dataclasses
import os
import runpy
from pathlib import Path

import pytest
from shapely import affinity

from stackcad.job import Job
from stackcad.model.sheetmap import Region, SheetMap
from stackcad.plan import plan
from stackcad.simulate import simulate

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def _job(name: str, material) -> Job:
    """The example in its fewest stages (the horse as planned) with ``material``: "auto" would
    cut the lower sheets first where that saves time, and then the covers have no cut to heal."""
    stack = runpy.run_path(str(EXAMPLES / f"{name}.py"))["stack"]
    if name == "horse":
        return stack.compile(material=material)
    return stack.compile(material=material, stages=[list(range(len(stack.sheets)))])


@pytest.fixture(scope="module")
def jobs(wide_heals) -> dict[str, Job]:
    """The examples planned with a profile whose heal calibration allows a heal across a
    release's doubled gap and over a loose part below: the plans where the side matters."""
    wide = wide_heals
    return {name: _job(name, wide) for name in ("scissors", "pinball", "robot", "horse")}


def _flip(op):
    return dataclasses.replace(op, side={"left": "right", "right": "left"}[op.side])


@pytest.mark.parametrize("name", ["scissors", "pinball", "robot"])
def test_every_heal_is_on_its_intact_side(jobs, name):
    job = jobs[name]
    heals = [op for op in job.ops if op.kind == "heal"]
    assert heals and job.verify().ok
    for heal in heals:
        flipped = [_flip(op) if op.id == heal.id else op for op in job.ops]
        outcome = simulate(job.sheet_maps, flipped, job.stages, job.process)
        assert not outcome.ok, f"{name}: heal {heal.id} on its other side still verifies"


def test_pinball_flipper_covers_heal_inside_their_axle_circle(jobs):
    """Weld r 2.0, release r 2.2 outside it: the heal cut goes inside (r 1.6), where the
    cover is intact; outside, the gap would be 0.6 mm with nothing to bridge it."""
    job = jobs["pinball"]
    for heal in (op for op in job.ops if op.kind == "heal"):
        outcome = simulate(job.sheet_maps, [_flip(op) if op is heal else op for op in job.ops], job.stages, job.process)
        assert any("sliver" in p.message and "release" in p.message for p in outcome.errors)


def _transform(maps: list[SheetMap], turn: int, mirror: bool) -> list[SheetMap]:
    """The design turned ``turn`` quarter turns about the work area's centre, then mirrored in x."""
    out = []
    for m in maps:
        w, h = (m.height, m.width) if turn % 2 else (m.width, m.height)

        def move(poly, m=m, w=w, h=h):
            g = affinity.rotate(poly, 90 * turn, origin=(m.width / 2, m.height / 2))
            g = affinity.translate(g, (w - m.width) / 2, (h - m.height) / 2)
            return affinity.scale(g, -1, 1, origin=(w / 2, h / 2)) if mirror else g

        regions = [Region(r.label, move(r.polygon)) for r in m.regions]
        out.append(SheetMap(m.index, m.z, m.thickness, w, h, regions))
    return out


ORIENTATIONS = [(turn, mirror) for mirror in (False, True) for turn in range(4)]
SAMPLED = [(1, False), (0, True)]
"""Besides the design as drawn: the two generators of the square's symmetries (a quarter
turn, a mirror). Every orientation for the scissors, or for all with
``STACKCAD_FULL_SWEEP=1``: each orientation of the pinball or the horse is a whole plan."""
FULL = os.environ.get("STACKCAD_FULL_SWEEP") == "1"
TURNED = [
    (name, turn, mirror)
    for name in ("scissors", "pinball", "robot", "horse")
    for turn, mirror in ORIENTATIONS[1:]
    if FULL or name == "scissors" or (turn, mirror) in SAMPLED
]


_PLANNED: dict[tuple[str, int, bool], tuple[list[str], float]] = {}


def _planned(job: Job, turn: int, mirror: bool) -> tuple[list[str], float]:
    """The op kinds and the laser time of ``job``'s design planned anew turned and mirrored
    (once per test process: the design as drawn is every test's reference)."""
    key = (job.name, turn, mirror)
    if key not in _PLANNED:
        _PLANNED[key] = _plan_turned(job, turn, mirror)
    return _PLANNED[key]


def _plan_turned(job: Job, turn: int, mirror: bool) -> tuple[list[str], float]:
    where = f"{job.name} turned {90 * turn} degrees{', mirrored' if mirror else ''}"
    maps = _transform(job.sheet_maps, turn, mirror)
    ops, stages, _ = plan(maps, job.process)
    outcome = simulate(maps, ops, stages, job.process)
    assert outcome.ok, f"{where}: {outcome.summary()}"
    turned = Job(job.name, maps, job.bodies, stages, ops, job.process, job.material, job.machine).optimise()
    return sorted(op.kind for op in ops), turned.estimate()


@pytest.mark.slow
@pytest.mark.parametrize("name, turn, mirror", TURNED)
def test_mirrored_and_turned_designs_plan_the_same(jobs, name, turn, mirror):
    counts, seconds = _planned(jobs[name], 0, False)
    kinds, t = _planned(jobs[name], turn, mirror)
    assert kinds == counts, f"{kinds} != {counts}"
    assert t == pytest.approx(seconds, rel=0.01), f"{t:.1f} s, not {seconds:.1f} s"


def _tab_beside_a_heal(gap: float):
    """A top plate overhanging its base (the base's cut is healed in the top sheet) with a
    loose tab in the top sheet ``gap`` mm outside the base's outline."""
    from build123d import Pos, Rectangle

    from stackcad import Stack

    stack = Stack(sheets=2, thickness=3, size=(80, 60), name="keepout")
    stack.extrude(Pos(30, 30) * Rectangle(20, 20), sheets=0, name="base")
    tab = Pos(40 + gap + 2.5, 30) * Rectangle(5, 6)
    stack.extrude(Pos(40, 30) * Rectangle(50, 40) - tab, sheets=1, name="top")
    stack.loosen(stack.extrude(tab, sheets=1, name="tab"))
    return stack


def test_no_heal_passes_within_the_keepout_of_another_body():
    from stackcad.errors import PlanError

    with pytest.raises(PlanError, match=r"heal of sheet 1 .* from body 'tab', nearer than the 0.6 mm .*move the parts apart"):
        _tab_beside_a_heal(0.3).compile()
    job = _tab_beside_a_heal(1.0).compile()
    assert job.verify().ok and [op.sheet for op in job.ops if op.kind == "heal"] == [1]


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(4))
def test_random_stacks_plan_the_same_in_every_orientation(seed):
    """The symmetry property on random stacks (walls, cavities, loose blocks, lids): the
    design turned and mirrored plans the same ops and verifies."""
    import sys

    sys.path.insert(0, str(Path(__file__).parent))
    from test_fewest_stages import random_stack

    stack = random_stack(seed)
    try:
        job = stack.compile(machine="lightburn-co2")
    except Exception as e:  # a random design no plan makes: nothing to compare
        pytest.skip(f"seed {seed}: {e}")
    counts = seconds = None
    for turn, mirror in ORIENTATIONS:
        where = f"seed {seed} turned {90 * turn} degrees{', mirrored' if mirror else ''}"
        maps = _transform(job.sheet_maps, turn, mirror)
        ops, stages, _ = plan(maps, job.process, requests=())
        assert simulate(maps, ops, stages, job.process).ok, where
        kinds = sorted(op.kind for op in ops)
        assert counts is None or kinds == counts, f"{where}: {kinds} != {counts}"
        t = Job(job.name, maps, job.bodies, stages, ops, job.process, job.material, job.machine).optimise().estimate()
        assert seconds is None or t == pytest.approx(seconds, rel=0.01), f"{where}: {t:.1f} s, not {seconds:.1f} s"
        counts, seconds = kinds, t
