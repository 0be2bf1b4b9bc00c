"""Compile does each piece of work once: the releases a plan does not need are judged in a
few simulations (the failure names the fusions to keep released), a break set that failed
is not planned again, a stage's fusion reach is worked out once per segment, and the
distance helpers agree with GEOS. Counts of work, not times: these machines are noisy."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import shapely
from shapely.geometry import LineString

from lidmodels import perforated, slider

import stackcad.plan.arrangement as arrangement
import stackcad.plan.stages as stages_mod
from stackcad.model.geometry import distances, interpolated, tangent_stations
from stackcad.model.sheetmap import SheetMap
from stackcad.plan.stages import _idle_releases, plan
from stackcad.process.constants import Process
from stackcad.simulate import simulate
from stackcad.simulate.machine import _widest_gap


def _counting(monkeypatch, module, name):
    calls = []
    real = getattr(module, name)

    def counted(*args, **kwargs):
        calls.append(args)
        return real(*args, **kwargs)

    monkeypatch.setattr(module, name, counted)
    return calls


def test_the_slider_keeps_only_the_releases_a_failure_names_in_a_few_simulations(monkeypatch):
    maps, process = slider().sheet_maps(), Process()
    sims = _counting(monkeypatch, stages_mod, "simulate")
    ops, stage_list, warnings = plan(maps, process, stages=[[0, 1], [2]])
    # the 12 candidates: all dropped (fails), the plan whole (passes), the 6 the failure
    # names kept (passes), and the removals' run: not one bisection per release
    assert len(sims) <= 4
    assert not [w for w in warnings if "smaller than designed" in w]  # no 0.2 mm trims
    kept = _idle_releases(maps, ops, stage_list, process)
    assert kept, "the slider's rails need some of their releases"
    for release in kept:  # each release kept is needed: without it the job fails
        assert not simulate(maps, [op for op in ops if op is not release], stage_list, process).ok, release.id


def test_a_stuck_piece_names_the_fusions_that_join_it():
    maps, process = slider().sheet_maps(), Process()
    ops, stage_list, _ = plan(maps, process, stages=[[0, 1], [2]])
    released = {(op.parent, op.side) for op in ops if op.kind == "release"}
    parents = {op.id: op for op in ops}
    outcome = simulate(maps, [op for op in ops if op.kind != "release"], stage_list, process)
    stuck = [p for p in outcome.errors if p.kind == "stuck"]
    assert stuck and all(p.fusions for p in stuck)
    for p in stuck:
        for op_id, side in p.fusions:
            assert parents[op_id].kind in ("cut", "weld") and side in ("left", "right")
            assert (op_id, side) in released  # the plan releases exactly that side
    # the fusions ride along for the planner, not in what the problem compares or prints
    assert dataclasses.replace(stuck[0], fusions=()) == stuck[0]
    assert "fusions" not in str(stuck[0])


def test_a_break_set_that_failed_is_not_planned_again(monkeypatch):
    from lidmodels import MODELS

    planned = _counting(monkeypatch, stages_mod, "_plan_stages")
    plan(MODELS["rattle"]().sheet_maps(), Process())
    tops = [tuple(s.top for s in call[2]) for call in planned]
    assert len(tops) == len(set(tops)), tops


def test_a_stage_works_out_each_segments_reach_once(monkeypatch):
    stack = slider()
    maps, process = stack.sheet_maps(), Process()
    from stackcad.process.ops import Stage

    arr = arrangement.Arrangement(maps, process, Stage(0, [0, 1, 2]), 0)
    strips = _counting(monkeypatch, arrangement, "side_strips")
    first = arr.segments([])
    n = len(strips)
    again = arr.segments([])
    assert len(strips) == n  # nothing new to band
    fresh = arrangement.Arrangement(maps, process, Stage(0, [0, 1, 2]), 0).segments([])
    assert [(s.near_left, s.near_right, s.shifted_left) for s in again] == [
        (s.near_left, s.near_right, s.shifted_left) for s in first
    ] == [(s.near_left, s.near_right, s.shifted_left) for s in fresh]
    # a weld line across the stage: only the segments it cuts are banded again
    bounds = maps[0].work_area.bounds
    cross = LineString([(bounds[0] + 1, bounds[1] + 1), (bounds[2] - 1, bounds[3] - 1)])
    welded = arr.segments([(cross, 1)])
    assert len(welded) > len(first)
    fresh = arrangement.Arrangement(maps, process, Stage(0, [0, 1, 2]), 0).segments([(cross, 1)])
    assert [(s.line.wkb, s.near_left, s.near_right) for s in welded] == [
        (s.line.wkb, s.near_left, s.near_right) for s in fresh
    ]


def test_a_new_sheet_s_labels_near_a_strip_are_worked_out_once_per_design(monkeypatch):
    """Another arrangement over the same maps (the next plan's stage) reads a new sheet's
    labels near each strip it has seen from the map: no strip is banded or overlaid again
    where every sheet is new, and the labels are the ones worked out afresh (new maps)."""
    from stackcad.process.ops import Stage

    maps, process = slider().sheet_maps(), Process()
    first = arrangement.Arrangement(maps, process, Stage(0, [0, 1, 2]), 0).segments([])
    strips = _counting(monkeypatch, arrangement, "side_strips")
    from stackcad.model.regionindex import RegionIndex

    overlays = _counting(monkeypatch, RegionIndex, "overlap_areas")
    again = arrangement.Arrangement(maps, process, Stage(0, [0, 1, 2]), 0).segments([])
    assert not strips and all(len(args[1]) == 0 for args in overlays)
    fresh = arrangement.Arrangement(slider().sheet_maps(), process, Stage(0, [0, 1, 2]), 0).segments([])
    assert [(s.near_left, s.near_right, s.shifted_left) for s in again] == [
        (s.near_left, s.near_right, s.shifted_left) for s in first
    ] == [(s.near_left, s.near_right, s.shifted_left) for s in fresh]
    # a stage over sheets cut before reads the old ones afresh: only they are overlaid
    overlays.clear()
    arrangement.Arrangement(maps, process, Stage(1, [0, 1, 2]), 2).segments([])
    assert overlays


@pytest.mark.parametrize("first_new", [0, 1])
def test_a_segment_s_reach_is_worked_out_in_the_sheets_the_planner_reads_alone(monkeypatch, first_new):
    """The planner reads a segment's reach from the sheet under the lowest it can sever
    (``StagePlanner.fused``), and a weld's left side shifted by the kerf compensation only
    in the sheet under it (``fusion_sets``): each is worked out there alone (None in the
    other sheets), as the full reach (both sides, every sheet) finds it, and no right strip
    is made for the shifted side."""
    from stackcad.process.ops import Stage

    maps, process = slider().sheet_maps(), Process()
    arr = arrangement.Arrangement(maps, process, Stage(first_new, [0, 1, 2]), first_new)
    made = []  # (lines, right) of each side_strips call
    real = arrangement.side_strips
    monkeypatch.setattr(arrangement, "side_strips", lambda lines, *a, **kw: made.append(
        (len(lines), kw.get("right", True))) or real(lines, *a, **kw))
    segments = arr.segments([])
    assert not shapely.get_precision([s.line for s in segments]).any()  # on the grid, but floating: no snap-rounding
    calls = list(made)  # not the full reach's below
    half = process.kerf / 2
    full = arrangement.Arrangement(maps, process, Stage(first_new, [0, 1, 2]), first_new)
    junctions = arrangement.junctions_of(segments)
    lows, shifted = set(), 0
    for s in segments:
        req = [i for i in s.required if i >= first_new]
        low = max(min(req + [s.weld_at if s.weld_at is not None else 2]), 1) - 1
        lows.add(low)
        (left,), (right,) = full.near([s.line], None, junctions)
        assert s.near_left == tuple(None if i < low else left[i] for i in range(3))
        assert s.near_right == tuple(None if i < low else right[i] for i in range(3))
        if s.shifted_left:
            shifted += 1
            k = min(req)
            (moved,), _ = full.near([s.line], [half], junctions)
            assert k > low and s.shifted_left == tuple(moved[i] if low <= i < k else None for i in range(3))
    assert shifted and 0 < sum(s.near_left.count(None) for s in segments)
    # one plain call per lowest sheet read, then the shifted side's, left alone
    plain = [n for n, right in calls if right]
    assert len(plain) == len(lows) and sum(plain) == len(segments)
    assert sum(n for n, right in calls if not right) == shifted


@pytest.mark.parametrize("vertices", [5, 40, 300, 1200])
def test_distances_agree_with_geos(vertices):
    rng = np.random.default_rng(vertices)
    t = np.linspace(0, 6 * np.pi, vertices)
    line = LineString(np.c_[t * np.cos(t), t * np.sin(t)] + rng.normal(scale=0.05, size=(vertices, 2)))
    points = shapely.points(rng.uniform(-20, 20, size=(500, 2)))
    assert distances(points, line) == pytest.approx(shapely.distance(points, line), abs=1e-9)


@pytest.mark.parametrize("seed", range(6))
def test_points_along_a_line_are_geos_s_to_the_last_bit(seed):
    # zero-length segments, a closed line, scales from microns to metres, and the distances
    # at every vertex and one ulp either side of it, where the segment a point lies on changes
    rng = np.random.default_rng(seed)
    for scale in (1e-3, 1.0, 300.0):
        pts = np.cumsum(rng.normal(scale=scale, size=(40, 2)), axis=0)
        pts[7] = pts[6]
        for line in (LineString(pts), LineString(np.vstack([pts, pts[:1]]))):
            c = shapely.get_coordinates(line)
            step = np.diff(c, axis=0)
            vertices = np.concatenate([[0.0], np.cumsum(np.sqrt(step[:, 0] ** 2 + step[:, 1] ** 2))])
            at = np.concatenate([rng.uniform(0, line.length, 200), [0.0, line.length, 2 * line.length], vertices,
                                 np.nextafter(vertices, 0.0), np.nextafter(vertices, np.inf)])
            geos = shapely.get_coordinates(shapely.line_interpolate_point(line, at))
            assert np.array_equal(interpolated(line, at), geos)
            before, after, mid = tangent_stations(line, at[:200], 0.01)
            ends = np.maximum(at[:200] - 0.01, 0), np.minimum(at[:200] + 0.01, line.length)
            for got, where in zip((before, after), ends):
                assert np.array_equal(got, shapely.get_coordinates(shapely.line_interpolate_point(line, where)))
            assert np.array_equal(mid, geos[:200])


def _widest_gap_by_brute_force(release, parent, reach, step=0.05):
    rel = np.asarray(shapely.segmentize(release, step).coords)
    d = shapely.distance(shapely.points(rel), parent)
    par = np.asarray(shapely.segmentize(parent, step).coords)
    pts = shapely.points(par)
    e = shapely.distance(pts, release)
    beside = e < reach
    if not release.is_closed:
        at = shapely.line_locate_point(release, pts)
        beside &= (at > 1e-6) & (at < release.length - 1e-6)
    return max(d.max(), np.where(beside, e, 0.0).max())


def test_the_widest_sliver_gap_is_what_every_point_says():
    rng = np.random.default_rng(3)
    tried = 0
    while tried < 60:
        parent = LineString(np.cumsum(rng.normal(size=(int(rng.integers(3, 10)), 2)) * 4, axis=0))
        release = parent.offset_curve(float(rng.choice([-0.15, 0.15])), join_style="mitre")
        if release.is_empty or release.geom_type != "LineString" or release.length < 3:
            continue
        release = shapely.ops.substring(release, rng.uniform(0, 1), release.length - rng.uniform(0, 1))
        tried += 1
        brute = _widest_gap_by_brute_force(release, parent, 0.8)
        width, _ = _widest_gap(release, parent, 0.8)
        assert width == pytest.approx(brute, abs=1e-9)
        width, _ = _widest_gap(release, parent, 0.8, within=0.3)  # exact above 0.3
        assert width == pytest.approx(brute, abs=1e-9) if brute > 0.3 else width <= 0.3


def test_an_old_sheet_s_parts_are_grown_by_the_half_kerf_once():
    """A strip beside a cut sheet finds a part within the half kerf of surplus the part kept
    (0.1 mm here), not one beyond it; the grown parts are built once per sheet and distance,
    and surplus is never among them."""
    from shapely.geometry import box

    from stackcad.model.sheetmap import Region, SheetMap

    part, frame = box(10, 10, 20, 20), box(0, 0, 30, 30).difference(box(10, 10, 20, 20))
    m = SheetMap(0, 0.0, 3.0, 30.0, 30.0, [Region("part", part), Region(None, frame)])
    grown, labels = m.grown_index(0.1)
    assert m.grown_index(0.1)[0] is grown and labels == ["part"]
    strips = np.array([box(20.05, 12, 20.15, 18), box(20.15, 12, 20.25, 18)], dtype=object)
    probe, region, area = grown.overlap_areas(strips)
    assert probe.tolist() == [0] and region.tolist() == [0]
    assert area[0] == pytest.approx(0.05 * 6, rel=1e-6)


def test_the_design_bound_s_boundary_pieces_are_worked_out_once_per_design_and_stages(monkeypatch):
    """Every estimate and plan of a compile is another Job over the same sheet maps: the
    bound's boundary pieces are kept on the maps, not per Job, and new maps get their own."""
    import stackcad.job.bound as bound

    built = _counting(monkeypatch, bound, "Arrangement")
    stack = slider()
    job = stack.compile(stages=[[0, 1], [2]])
    first = len(built)
    assert first == 2  # one arrangement per stage, for every estimate and plan of that set
    job.timing()
    dataclasses.replace(job, ops=[]).timing()
    assert len(built) == first
    again = slider().compile(stages=[[0, 1], [2]])  # the same design, new maps
    assert len(built) == first + 2
    assert again.timing().design.seconds == pytest.approx(job.timing().design.seconds)


def test_the_plan_after_a_draft_reuses_the_draft_s_stage_plans(monkeypatch):
    """``stages="auto"`` weighs the fewest stages as drafted; where they must be simulated
    after all, ``plan`` reads the stage plans the draft made instead of planning them again,
    and comes to the draft's ops less the releases judging dropped (here, all it tries)."""
    from stackcad.plan import draft

    maps, process = perforated().sheet_maps(), Process()
    calls = _counting(monkeypatch, stages_mod, "_plan_stages")
    rounds = {}
    drafted = draft(maps, process, rounds=rounds)
    assert drafted is not None and len(calls) == len(rounds) >= 1
    made = len(calls)
    ops, stage_list, _ = plan(maps, process, rounds=rounds)
    assert len(calls) == made  # every round read back
    assert [s.top for s in stage_list] == [s.top for s in drafted[1]]
    assert {op.id for op in ops} <= {op.id for op in plan(maps, process)[0]}
    # the slider's covers need a heal its profile does not prove: no draft, it is simulated
    assert draft(slider().sheet_maps(), process) is None


def test_compile_collects_young_garbage_less_often_and_sets_the_thresholds_back(monkeypatch):
    """The cyclic collector's young threshold is ``YOUNG_GARBAGE`` during compile and what
    it was after, even where compile raises."""
    import gc

    import stackcad.job.compile as compile_module

    before = gc.get_threshold()
    seen = []
    real = compile_module._compile
    monkeypatch.setattr(compile_module, "_compile", lambda *a: seen.append(gc.get_threshold()) or real(*a))
    slider().compile()
    assert seen[0][0] == max(before[0], compile_module.YOUNG_GARBAGE) and seen[0][1:] == before[1:]
    assert gc.get_threshold() == before

    def fails(*a):
        raise RuntimeError("stop")

    monkeypatch.setattr(compile_module, "_compile", fails)
    with pytest.raises(RuntimeError):
        slider().compile()
    assert gc.get_threshold() == before


def test_a_design_s_plans_share_their_noding_release_paths_and_overlaps_keyed_by_the_process(monkeypatch):
    """The plans a compile weighs (a draft, a break's) and the design's bound ask for the same
    stages' noded boundaries, the same parents' release paths and the same overlaps between
    sheets: each is worked out once per design. Planned again over the same maps, none is
    worked out again; with another kerf, what depends on it is, and the ops are those of
    fresh maps with that kerf (the caches are keyed by what they depend on)."""
    import stackcad.plan.stage as stage_mod

    def ops_of(found):
        return [op.to_dict() for op in found[0]]

    maps, process = slider().sheet_maps(), Process()
    first = ops_of(plan(maps, process, stages=[[0, 1], [2]]))
    noded = _counting(monkeypatch, arrangement.Arrangement, "_noded")
    releases = _counting(monkeypatch, stage_mod, "release_path")
    overlaps = _counting(monkeypatch, arrangement, "polygons")
    joins = _counting(monkeypatch, SheetMap, "labels_at")  # beside a release's parent
    assert ops_of(plan(maps, process, stages=[[0, 1], [2]])) == first
    assert not releases and not overlaps and not joins
    assert all(args[1] for args in noded)  # only the stage's welds and spirals noded in anew
    wider = Process(kerf=0.3)
    again = ops_of(plan(maps, wider, stages=[[0, 1], [2]]))
    assert releases and overlaps and joins
    assert again == ops_of(plan(slider().sheet_maps(), wider, stages=[[0, 1], [2]])) != first



def test_a_plan_with_an_unproven_heal_that_the_machine_refuses_is_judged_for_trapped_surplus_only(monkeypatch):
    """The scissors' one-stage plan heals across a gap a release doubled: the machine refuses
    that heal, so the plan fails whatever else the judge finds, and the search reads only its
    trapped surplus. It is judged for that alone; the plan found is the one a full judging finds."""
    from conftest import example

    from stackcad.simulate.outcome import INVALID_OP, SPLIT_BODY, TRAPPED, UNWANTED_SEVER

    stack = example("scissors").stack
    maps, process, requests = stack.sheet_maps(), Process(), stack.weld_requests(Process())
    one_stage = stages_mod._stages(set(), len(maps), {})
    ops, hints = stages_mod._plan_stages(maps, process, one_stage, requests)
    assert any(h.soft for h in hints)
    full = simulate(maps, ops, one_stage, process)
    quick = simulate(maps, ops, one_stage, process, only=frozenset({TRAPPED}))
    assert {INVALID_OP, SPLIT_BODY, UNWANTED_SEVER} <= {p.kind for p in full.problems}
    assert INVALID_OP in {p.kind for p in quick.problems} <= {INVALID_OP, TRAPPED}
    for kind in (INVALID_OP, TRAPPED):
        assert [p.message for p in quick.problems if p.kind == kind] == [p.message for p in full.problems if p.kind == kind]

    real, asked = stages_mod.simulate, []

    def counted(*args, only=None, **kwargs):
        asked.append(only)
        return real(*args, only=only, **kwargs)

    monkeypatch.setattr(stages_mod, "simulate", counted)
    found = plan(maps, process, requests=requests)
    assert asked == [frozenset({TRAPPED}), None]  # the one stage for trapped surplus, the two in full
    monkeypatch.setattr(stages_mod, "simulate", lambda *a, only=None, **k: real(*a, **k))  # all in full
    in_full = plan(maps, process, requests=requests)
    assert [op.to_dict() for op in found[0]] == [op.to_dict() for op in in_full[0]]
    assert [s.to_dict() for s in found[1]] == [s.to_dict() for s in in_full[1]] and len(found[1]) == 2


def test_a_strip_inside_its_one_slivered_part_leaves_nothing_beyond_it_without_an_overlay(monkeypatch):
    """An old sheet's strips less the parts grown by the half kerf: a strip inside one part is
    settled by the prepared part, with no overlay; the rest are overlaid as before, and every
    strip's remainder has the area of the plain difference."""
    from shapely.geometry import box

    from stackcad.model.sheetmap import Region, SheetMap
    from stackcad.plan.arrangement import Arrangement
    from stackcad.process.ops import Stage

    part, other = box(10, 10, 20, 20), box(20.5, 10, 25, 20)
    frame = box(0, 0, 30, 30).difference(part).difference(other)
    old = SheetMap(0, 0.0, 3.0, 30.0, 30.0, [Region("part", part), Region("other", other), Region(None, frame)])
    new = SheetMap(1, 3.0, 3.0, 30.0, 30.0, [Region(None, box(0, 0, 30, 30))])
    arr = Arrangement([old, new], Process(), Stage(1, [0, 1]), first_new=1)
    strips = np.array([box(12, 12, 13, 18), box(19.5, 12, 20.05, 18), box(19.5, 12, 21, 18), box(26, 1, 27, 2)], dtype=object)
    overlaid = []
    real = shapely.difference
    monkeypatch.setattr(shapely, "difference", lambda a, b: overlaid.append(len(np.atleast_1d(a))) or real(a, b))
    beyond = arr._beyond_sliver(0, strips)
    monkeypatch.undo()
    grown = shapely.union_all([part, other]).buffer(Process().kerf / 2)
    assert [g.area for g in beyond] == pytest.approx([s.difference(grown).area for s in strips], abs=1e-9)
    assert beyond[0].is_empty and beyond[1].is_empty  # inside the part grown by 0.1 mm
    assert overlaid == [0, 1]  # one strip meets one part and leaves it; the third meets two (the loop's)


def test_op_points_are_rounded_as_python_rounds_them_ties_and_signs_included():
    """``rounded`` (the planner's op points, worked out in numpy) gives the very doubles
    Python's ``round(x, 6)`` gives: random coordinates, decimals a hair off a half (where
    x·10⁶ itself rounds), exact halves, negative zeros and coordinates too large to scale."""
    import math

    from stackcad.process.ops import rounded

    rng = np.random.default_rng(7)
    grid = rng.integers(-10**9, 10**9, 20_000) / 1e6
    values = np.concatenate([
        rng.uniform(-1000, 1000, 40_000), grid + 5e-7, grid - 5e-7, grid + 4.9999999e-7,
        [0.0, -0.0, 5e-7, -5e-7, 1.2345675, 2.5e-6, -1e-7, 123.4567895, 1e12, -3e9],
    ])
    xy = values[: len(values) // 2 * 2].reshape(-1, 2)
    got = rounded(xy)
    want = [(round(x, 6), round(y, 6)) for x, y in xy.tolist()]
    assert all(type(v) is float for p in got[:3] for v in p)
    assert got == want
    assert [math.copysign(1, v) for p in got for v in p] == [math.copysign(1, v) for p in want for v in p]


def test_the_simulator_s_kept_shapes_and_cells_never_carry_one_plan_into_another(monkeypatch):
    """A design's simulations share what each op makes of its path and each sheet's cells
    (``Machine.kept``): a plan simulated after others on the same maps comes out as it does
    on fresh maps, and simulating it again cuts no sheet into cells anew."""
    import stackcad.simulate.pieces as pieces

    process = Process()
    plans = []
    for stages in ([[0, 1], [2]], "incremental"):
        ops, stage_list, _ = plan(slider().sheet_maps(), process, stages=stages)
        plans.append((ops, stage_list))
    # the same plans, their releases dropped: they fail, stuck
    plans += [([op for op in ops if op.kind != "release"], stage_list) for ops, stage_list in plans]

    def told(outcome):
        return [p.message for p in outcome.problems], [(p.labels, round(p.area, 6)) for p in outcome.pieces]

    shared = slider().sheet_maps()
    for ops, stage_list in plans:  # the plans' ops were made on other maps: the paths are what count
        alone = told(simulate(slider().sheet_maps(), ops, stage_list, process))
        assert told(simulate(shared, ops, stage_list, process)) == alone
    cells = _counting(monkeypatch, pieces, "_sheet_cells")
    for ops, stage_list in plans:
        simulate(shared, ops, stage_list, process)
    assert not cells
