"""Every op needed, and the plans issue 25 asked for: a lid welded along its outline, releases
whose slivers evaporate, and stage plans weighed against manual steps.

The sweep deletes each op with the releases and heals that hang on it and simulates the
rest (no recompile): a plan that still verifies wastes laser time. Here it runs over small
models, the heals of the scissors among them; ``scripts/every_op_needed.py`` runs it over
every example, master example and these models.
"""

from __future__ import annotations

import dataclasses
import runpy
import sys
from functools import cache
from pathlib import Path

import pytest
from shapely.geometry import LineString

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "scripts"))

import lidmodels  # noqa: E402
from every_op_needed import deletions, surviving  # noqa: E402

from stackcad.masters.examples import EXAMPLES as MASTERS  # noqa: E402
from stackcad.simulate import simulate  # noqa: E402


@cache
def compiled(name: str):
    """Each model compiled once per session."""
    if name == "scissors":
        return runpy.run_path(str(ROOT / "examples" / "scissors.py"), run_name="__stackcad__")["stack"].compile()
    if name in MASTERS:
        return MASTERS[name]()[0].compile()
    return lidmodels.MODELS[name]().compile()


SWEPT = ["boxlid", "rattle", "scissors"]


@pytest.mark.parametrize("name", SWEPT)
def test_no_op_can_be_deleted(name):
    job = compiled(name)
    assert job.verify().ok
    assert surviving(job) == [], f"{name}: the job still verifies without these"


def test_the_sweep_keeps_every_heal():
    """The subset swept holds heals: deleting one is a case the sweep decides."""
    heals = [op for name in SWEPT for op in compiled(name).ops if op.kind == "heal"]
    assert heals


def test_a_deletion_takes_its_children_and_a_needless_op_is_found():
    job = compiled("boxlid")
    weld = next(op for op in job.ops if op.kind == "weld")
    copy = dataclasses.replace(weld, id=99)
    doubled = dataclasses.replace(job, ops=job.ops + [copy])
    assert "weld 99" in surviving(doubled)
    release = dataclasses.replace(weld, id=100, kind="release", parent=99, side="left", sheet=2)
    gone = {op.id: {o.id for o in ops} for op, ops in deletions(doubled.ops + [release])}
    assert 99 not in gone[99] and 100 not in gone[99]  # the release goes with its parent
    assert 99 in gone[100]


def test_boxlid_welds_its_lid_along_the_outline():
    """The lid's outline lies over the wall cut in stage 1: it is the weld, no ring, no heal."""
    job = compiled("boxlid")
    assert [st.sheets for st in job.stages] == [[0, 1], [0, 1, 2]]
    kinds = sorted((op.kind, op.sheet, op.stage) for op in job.ops)
    assert kinds == [("cut", 0, 0), ("cut", 1, 0), ("weld", 2, 1)]
    (weld,) = [op for op in job.ops if op.kind == "weld"]
    assert "inside the body" not in weld.note
    # the weld runs along the lid's 60 x 40 outline, half a kerf out
    assert weld.line.length == pytest.approx(2 * (60 + 40) + 0.2 * 3.1416, abs=0.2)
    assert job.estimate() == pytest.approx(27.9, abs=0.5)  # 46.3 s with the ring and its heal


def test_lids_of_the_slider_and_rattle_are_outline_welds_without_heals():
    for name in ("slider", "rattle"):
        job = compiled(name)
        assert not [op for op in job.ops if op.kind == "heal"], name
        assert not [op for op in job.ops if "inside the body" in op.note], name
        assert not job.verify().warnings, name  # no 0.2 mm trims of rails or walls


def test_offset_paths_meet_at_a_change_of_setting():
    """No kerf-offset path runs back to the design line where the next one goes on: the
    slider's base corners are mitred, both paths ending on the same point."""
    job = compiled("slider")
    cuts = [op for op in job.ops if op.kind == "cut" and op.stage == 0 and not op.closed]
    ends = [p for op in cuts for p in (op.points[0], op.points[-1])]
    assert (90.1, 7.9) in ends and (90.0, 8.0) not in ends


def _sliver_specks(release: LineString, parent: LineString, kerf: float) -> float:
    """The widest stretch of sliver that neither kerf clears, measured apart from the planner
    and the simulator: along the shortest line from each release point to the parent and from
    each parent point beside the release to it, how much lies over half a kerf from both."""
    import numpy as np
    import shapely

    def across(a: LineString, b: LineString) -> float:
        pts = shapely.points(np.asarray(shapely.get_coordinates(shapely.segmentize(a, 0.1))))
        lines = shapely.shortest_line(pts, b)
        t = np.linspace(0.0, 1.0, 21)
        worst = 0.0
        for line in lines:
            samples = shapely.line_interpolate_point(line, t, normalized=True)
            out = (shapely.distance(samples, release) > kerf / 2) & (shapely.distance(samples, parent) > kerf / 2)
            worst = max(worst, out.sum() * line.length / 20)
        return worst

    beside = shapely.intersection(parent, release.buffer(2 * kerf))
    return max(across(release, parent), across(beside, release) if not beside.is_empty else 0.0)


def test_the_ratchets_release_slivers_all_evaporate():
    job = compiled("ratchet_and_pawl")
    by_id = {op.id: op for op in job.ops}
    releases = [op for op in job.ops if op.kind == "release"]
    assert releases
    for release in releases:
        parent = by_id[release.parent]
        assert _sliver_specks(release.line, parent.line, job.process.kerf) < 0.02, release.id
    assert job.verify().ok


def test_the_simulator_refuses_a_release_whose_sliver_does_not_evaporate(wide_heals):
    """The pawl's release offset as a plain ring cannot follow the pawl's sharp inside
    corners (more than 1.5 kerfs from them); the planner dents it in. (With the shipped
    profile the pawl's sheet is laid on after its cut and needs no such release: the plan
    where heals may bridge a release's gap has them.)"""
    from stackcad.plan.paths import offset_path

    job = MASTERS["ratchet_and_pawl"]()[0].compile(material=wide_heals)
    by_id = {op.id: op for op in job.ops}
    refused = []
    for release in [op for op in job.ops if op.kind == "release" and by_id[op.parent].closed]:
        parent = by_id[release.parent]
        d = job.process.release_offset * (1 if release.side == "left" else -1)
        plain = offset_path(parent.line, d, set())
        ops = [dataclasses.replace(o, points=[tuple(c) for c in plain.coords][:-1]) if o is release else o
               for o in job.ops]
        out = simulate(job.sheet_maps, ops, job.stages, job.process)
        if any("does not evaporate" in p.message and f"release {release.id}" in p.message for p in out.errors):
            refused.append(release.id)
            assert _sliver_specks(plain, parent.line, job.process.kerf) > 0.05
    assert refused


class _Timed:
    """A stand-in Job for the stage weighing: its stages, ops and time, nothing else."""

    def __init__(self, groups, seconds, releases=10, bound=None):
        from types import SimpleNamespace

        from stackcad.process.ops import Op

        top, self.stages = -1, []
        for g in groups:
            top += len(g)
            self.stages.append(SimpleNamespace(top=top))
        self.sheet_maps = [None] * (top + 1)
        line = [(0.0, 0.0), (10.0, 0.0)]
        self.ops = [Op(0, 0, "cut", 0, line)] + [
            Op(1 + i, 0, "release", 1, line, side="left", parent=0) for i in range(releases)
        ]
        self.extras = {}
        self.seconds = seconds
        self.bound = seconds if bound is None else bound  # what no order of its paths beats

    def timing(self):
        from types import SimpleNamespace

        total = SimpleNamespace(seconds=self.seconds, bound=self.bound)
        return SimpleNamespace(all_seconds=self.seconds, total=total, manual_steps=0, manual_seconds=0.0)


def _stub(monkeypatch, times: dict, estimates: dict | None = None, ordered: dict | None = None):
    """compile's weighing over stand-in plans: ``times`` per stages planned (groups, seconds,
    and optionally the bound no order of its paths beats), ``estimates`` per stages estimated
    (default: every break estimated at no time, so each is planned), ``ordered`` the seconds
    per stages once their paths are ordered (default: as planned). ``planned`` lists what was
    planned, ``finished`` what was ordered."""
    import stackcad.job.compile as compile_module

    planned, finished = [], []

    def compiled(context, stages, options, ordered_now=True):
        key = "auto" if stages == "auto" else repr(stages)
        planned.append(key)
        groups, seconds, *bound = times[key]
        job = _Timed(groups, seconds, bound=bound[0] if bound else None)
        job.key = key
        return finish(context, job) if ordered_now else job

    def finish(context, job):
        finished.append(job.key)
        job.seconds = (ordered or {}).get(job.key, job.seconds)
        return job

    def estimated(fewest, t0, breaks):
        groups = compile_module._groups(breaks, len(fewest.sheet_maps))
        seconds = (estimates or {}).get(repr(groups), 0.0)
        return compile_module._Estimate(seconds, 1, seconds)

    monkeypatch.setattr(
        compile_module, "_compiled", lambda c, st, o, ordered=True, rounds=None: compiled(c, st, o, ordered)
    )
    monkeypatch.setattr(compile_module, "_drafted", lambda c, rounds: None)  # planned and simulated at once
    monkeypatch.setattr(compile_module, "_finished", finish)
    monkeypatch.setattr(compile_module, "merged_time", lambda job: job.timing())
    monkeypatch.setattr(compile_module, "_estimated", estimated)
    compile_module.planned, compile_module.finished = planned, finished
    return compile_module


def test_auto_plans_only_the_breaks_whose_estimate_could_pay(monkeypatch):
    """A break estimated to save under 12.5 % is listed, estimated, and not planned; of the
    rest, the most promising is planned first, and one estimated well above it is not."""
    cm = _stub(
        monkeypatch,
        {"auto": ([[0, 1, 2, 3]], 100.0), "[[0, 1], [2, 3]]": ([[0, 1], [2, 3]], 60.0)},
        {"[[0], [1, 2, 3]]": 92.0, "[[0, 1], [2, 3]]": 58.0, "[[0, 1, 2], [3]]": 70.0},
    )
    monkeypatch.setattr(cm, "_break_candidates", lambda job: [0, 1, 2])
    job = cm._weighed((None, [None] * 4), {})
    assert [s.top for s in job.stages] == [1, 3]
    assert cm.planned == ["auto", "[[0, 1], [2, 3]]"]
    options = {repr(o["stages"]): o for o in job.extras["stage_options"]}
    assert options["[[0, 1], [2, 3]]"]["chosen"] and not options["[[0, 1], [2, 3]]"].get("estimated")
    assert options["[[0], [1, 2, 3]]"]["estimated"] and options["[[0], [1, 2, 3]]"]["total_seconds"] == 92.0
    assert options["[[0, 1, 2], [3]]"]["estimated"]  # 70 s: more than 2.5 s above the 60 s planned


def test_auto_plans_a_second_break_only_where_it_could_save_a_plan_s_worth(monkeypatch):
    """After a break planned at 60 s of the fewest stages' 100 s, one estimated at 61 s could
    at best save 1.5 s (its estimate less the 2.5 % margin): under ``WORTH_A_PLAN`` (2.5 s),
    so it is listed as estimated, not planned; one estimated at 59.9 s is planned."""
    for second, planned in ((61.0, False), (59.9, True)):
        cm = _stub(
            monkeypatch,
            {"auto": ([[0, 1, 2, 3]], 100.0), "[[0, 1], [2, 3]]": ([[0, 1], [2, 3]], 60.0),
             "[[0], [1, 2, 3]]": ([[0], [1, 2, 3]], 61.0)},
            {"[[0, 1], [2, 3]]": 58.0, "[[0], [1, 2, 3]]": second},
        )
        monkeypatch.setattr(cm, "_break_candidates", lambda job: [0, 1])
        job = cm._weighed((None, [None] * 4), {})
        assert [s.top for s in job.stages] == [1, 3]
        assert ("[[0], [1, 2, 3]]" in cm.planned) == planned
        options = {repr(o["stages"]): o for o in job.extras["stage_options"]}
        assert bool(options["[[0], [1, 2, 3]]"].get("estimated")) != planned


def test_auto_takes_a_break_that_saves_over_15_percent(monkeypatch):
    cm = _stub(monkeypatch, {"auto": ([[0, 1, 2]], 392.6), "[[0], [1, 2]]": ([[0], [1, 2]], 239.1),
                             "[[0, 1], [2]]": ([[0, 1], [2]], 380.0)})
    job = cm._weighed((None, [None] * 3), {})
    assert [s.top for s in job.stages] == [0, 2]
    options = job.extras["stage_options"]
    assert [o["stages"] for o in options][0] == [[0, 1, 2]] and [o["chosen"] for o in options][:2] == [False, True]


def test_auto_keeps_the_fewest_stages_when_a_break_saves_less(monkeypatch):
    cm = _stub(monkeypatch, {"auto": ([[0, 1, 2]], 100.0), "[[0], [1, 2]]": ([[0], [1, 2]], 90.0)})
    job = cm._weighed((None, [None] * 3), {})
    assert [s.top for s in job.stages] == [2]
    assert [(o["stages"], o["chosen"]) for o in job.extras["stage_options"]] == [
        ([[0, 1, 2]], True), ([[0], [1, 2]], False)]


def test_auto_orders_the_fewest_stages_only_where_they_could_be_chosen(monkeypatch):
    """The fewest stages take 100 s as planned, and no order of their paths gets them under
    80 s. A break of 60 s saves 15 % of any of them (under 68 s): taken, the fewest stages'
    paths never ordered, their entry marked so. A break of 70 s might not: the fewest stages
    are ordered (95 s) and weighed as delivered; 70 s still saves 15 % of 95 s."""
    for brk, ordered in ((60.0, False), (70.0, True)):
        cm = _stub(
            monkeypatch,
            {"auto": ([[0, 1, 2]], 100.0, 80.0), "[[0], [1, 2]]": ([[0], [1, 2]], brk)},
            ordered={"auto": 95.0},
        )
        job = cm._weighed((None, [None] * 3), {})
        assert [s.top for s in job.stages] == [0, 2]
        assert ("auto" in cm.finished) == ordered and "[[0], [1, 2]]" in cm.finished
        fewest = job.extras["stage_options"][0]
        assert fewest["stages"] == [[0, 1, 2]] and not fewest["chosen"]
        assert fewest["total_seconds"] == (95.0 if ordered else 100.0)
        assert fewest.get("ordered", True) == ordered


def test_auto_weighs_the_fewest_stages_as_drafted_where_a_break_clearly_pays(monkeypatch):
    """The fewest stages' draft (not simulated) takes 100 s, at least 80 s whatever the
    order. A break of 60 s saves 15 % of that: taken, the draft never simulated nor ordered.
    A break of 70 s might not: the fewest stages are planned and simulated (from the draft's
    stage plans), ordered, and weighed as delivered. Where that plan needs a break the draft
    did not have (it failed), the weighing starts again from the plan that passed."""
    import stackcad.job.compile as cm

    def drafting(groups, seconds, bound):
        def drafted(context, rounds):
            job = _Timed(groups, seconds, bound=bound)
            job.key = "draft"
            job.__dict__[cm.DRAFT] = True
            return job
        return drafted

    for brk, judged in ((60.0, False), (70.0, True)):
        m = _stub(monkeypatch, {"auto": ([[0, 1, 2]], 100.0), "[[0], [1, 2]]": ([[0], [1, 2]], brk)})
        monkeypatch.setattr(m, "_drafted", drafting([[0, 1, 2]], 100.0, 80.0))
        job = m._weighed((None, [None] * 3), {})
        assert [s.top for s in job.stages] == [0, 2]
        assert ("auto" in m.planned) == judged and ("auto" in m.finished) == judged
        fewest = job.extras["stage_options"][0]
        assert fewest.get("simulated", True) == judged and fewest.get("ordered", True) == judged
    # the draft in one stage failed: the plan that passes ends a stage after sheet 1, and the
    # breaks weighed are those beside it
    m = _stub(monkeypatch, {"auto": ([[0, 1], [2]], 100.0), "[[0], [1], [2]]": ([[0], [1], [2]], 90.0),
                            "[[0], [1, 2]]": ([[0], [1, 2]], 90.0), "[[0, 1], [2]]": ([[0, 1], [2]], 95.0)})
    monkeypatch.setattr(m, "_drafted", drafting([[0, 1, 2]], 100.0, 95.0))
    monkeypatch.setattr(m, "_break_candidates", lambda job: [0, 1] if len(job.stages) == 1 else [0])
    job = m._weighed((None, [None] * 3), {})
    assert m.planned[0] == "[[0], [1, 2]]" and "auto" in m.planned and m.planned[-1] == "[[0], [1], [2]]"
    assert [o["stages"] for o in job.extras["stage_options"]][:2] == [[[0, 1], [2]], [[0], [1], [2]]]
    assert [s.top for s in job.stages] == [1, 2]  # 90 s saves under 15 % of 100 s


def test_fastest_also_moves_a_break(monkeypatch):
    """The rattle: [[0, 1, 2], [3]] found first, [[0, 1], [2, 3]] quicker (a two-sheet lid at once)."""
    times = {"auto": ([[0, 1, 2], [3]], 79.1), "[[0], [1, 2, 3]]": ([[0], [1, 2, 3]], 90.0),
             "[[0, 1], [2, 3]]": ([[0, 1], [2, 3]], 74.7)}
    for groups in ([[0], [1, 2], [3]], [[0], [1], [2, 3]], [[0, 1], [2], [3]]):
        times[repr(groups)] = (groups, 200.0)
    cm = _stub(monkeypatch, times)
    job = cm._fastest((None, [None] * 4), {})
    assert [s.top for s in job.stages] == [1, 3]

