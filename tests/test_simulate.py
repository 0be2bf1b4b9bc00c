"""The simulator on hand-built cases: each docs/process.md rule, and the verdicts it leads to."""

from __future__ import annotations

import re

import pytest
from shapely.geometry import Point, box
from simhelpers import Ops, circle, disc, one_stage, rect, sheet, spiral

from stackcad.process.constants import DEFAULT_PROCESS, Process
from stackcad.process.ops import Stage
from stackcad.simulate import Outcome, Piece, Problem, simulate

PLACE = re.compile(r"\(\d+\.\d, \d+\.\d\)")


def kinds(outcome: Outcome) -> list[str]:
    return sorted(p.kind for p in outcome.problems)


def labels(outcome: Outcome) -> list[tuple]:
    return sorted((p.labels for p in outcome.pieces), key=repr)


def run(maps, ops: Ops, stages=None, process=DEFAULT_PROCESS) -> Outcome:
    return simulate(maps, ops.ops, stages or one_stage(len(maps)), process)


# -- one sheet --------------------------------------------------------------------------


def test_square_cut_out_of_one_sheet():
    ops = Ops()
    ops.cut(0, rect(5, 5, 15, 15))
    out = run([sheet(0, ("a", box(5, 5, 15, 15)))], ops)
    assert out.ok and out.problems == []
    assert labels(out) == [("a",), (None,)]
    a = out.piece_of("a")
    assert isinstance(a, Piece) and a.bodies == ("a",) and a.sheets == (0,) and not a.is_surplus
    assert a.area == pytest.approx(10.2**2)
    assert [p.is_surplus for p in out.pieces] == [False, True]
    assert "piece 0: body 'a' in sheet 0" in out.summary() and str(out) == out.summary()


def test_uncut_body_is_stuck_in_surplus():
    out = run([sheet(0, ("a", box(5, 5, 15, 15)))], Ops())
    assert kinds(out) == ["stuck"]
    (p,) = out.problems
    assert p.severity == "error" and p.bodies == ("a",) and p.sheet == 0
    assert "body 'a'" in p.message and "sheet 0" in p.message and PLACE.search(p.message)
    with pytest.raises(LookupError):
        Outcome([], []).piece_of("a")


def test_circle_cut_out():
    ops = Ops()
    ops.cut(0, circle(10, 10, 5.1))
    out = run([sheet(0, ("disc", disc(10, 10, 5)))], ops)
    assert out.ok and labels(out) == [("disc",), (None,)]
    assert out.piece_of("disc").area == pytest.approx(3.14159 * 5.1**2, rel=1e-3)


def test_dangling_open_cut_does_not_split():
    ops = Ops()
    ops.cut(0, [(2, 2), (10, 12), (18, 3)], closed=False)
    out = run([sheet(0)], ops)
    assert out.ok and len(out.pieces) == 1 and out.pieces[0].is_surplus


def test_open_cut_from_edge_to_edge_splits():
    ops = Ops()
    ops.cut(0, [(0, 7), (10, 9), (20, 7)], closed=False)
    out = run([sheet(0)], ops)
    assert out.ok and len(out.pieces) == 2 and all(p.is_surplus for p in out.pieces)


def test_crossing_cuts_make_four_bodies():
    quads = [
        ("sw", box(0, 0, 10, 10)), ("se", box(10, 0, 20, 10)),
        ("nw", box(0, 10, 10, 20)), ("ne", box(10, 10, 20, 20)),
    ]
    ops = Ops()
    ops.cut(0, [(10, 0), (10, 20)], closed=False)
    ops.cut(0, [(0, 10), (20, 10)], closed=False)
    out = run([sheet(0, *quads)], ops)
    assert out.ok and labels(out) == [("ne",), ("nw",), ("se",), ("sw",)]


def test_coincident_cuts_of_two_ops_act_as_one():
    ops = Ops()
    ops.cut(0, rect(5, 5, 15, 15))
    ops.cut(0, rect(5, 5, 15, 15, ccw=False))
    out = run([sheet(0, ("a", box(5, 5, 15, 15)))], ops)
    assert out.ok and labels(out) == [("a",), (None,)]


def test_release_sliver_evaporates_and_a_wider_one_stays():
    # Two closed cuts 0.2 mm apart leave a ring narrower than the release offset: gone.
    body = ("a", box(5, 5, 15, 15))
    ops = Ops()
    ops.cut(0, rect(5, 5, 15, 15))
    ops.cut(0, rect(5, 5, 15, 15, grow=0.3))
    out = run([sheet(0, body)], ops)
    assert out.ok and labels(out) == [("a",), (None,)]
    assert sum(p.area for p in out.pieces) == pytest.approx(400 - (10.6**2 - 10.2**2), rel=1e-4)
    # 0.5 mm apart: an offcut ring stays, a surplus piece of its own.
    ops = Ops()
    ops.cut(0, rect(5, 5, 15, 15))
    ops.cut(0, rect(5, 5, 15, 15, grow=0.6))
    out = run([sheet(0, body)], ops)
    assert out.ok and labels(out) == [("a",), (None,), (None,)]


# -- welds and releases -----------------------------------------------------------------

BASE, TOP = box(5, 5, 15, 15), box(7, 7, 13, 13)


def pyramid_ops(weld=True, release_base=True) -> Ops:
    """Cut the base at depth 0 (welds all above), cut the top at depth 1, weld the top on."""
    ops = Ops()
    base = ops.cut(0, rect(5, 5, 15, 15))
    if release_base:  # the base cut welds the sheet-1 surplus ring onto the base
        ops.release(base, "left", 1)
    ops.cut(1, rect(7, 7, 13, 13))
    if weld:
        w = ops.weld(1, rect(7, 7, 13, 13))  # coincident with the top's cut
        ops.release(w, "right", 1)  # the weld's outside joins the surplus ring to the base
    return ops


def test_pyramid_comes_out_in_one_piece():
    maps = [sheet(0, ("p", BASE)), sheet(1, ("p", TOP))]
    out = run(maps, pyramid_ops())
    assert out.ok and out.problems == [], out.summary()
    assert labels(out) == [("p",), (None,), (None,)]
    assert out.piece_of("p").sheets == (0, 1)


def test_missing_weld_splits_the_body():
    maps = [sheet(0, ("p", BASE)), sheet(1, ("p", TOP))]
    out = run(maps, pyramid_ops(weld=False))
    assert kinds(out) == ["split body"]
    (p,) = out.errors
    assert p.bodies == ("p",) and p.sheet == 0 and len(out.pieces_of("p")) == 2
    assert "body 'p' falls into 2 pieces" in p.message and "sheets 0 and 1" in p.message
    assert TOP.contains(Point(p.location)) and PLACE.search(p.message)


def test_cut_welds_body_to_surplus_unless_released():
    maps = [sheet(0, ("a", BASE)), sheet(1)]
    ops = Ops()
    cut = ops.cut(0, rect(5, 5, 15, 15))
    out = run(maps, ops)
    assert kinds(out) == ["stuck"]
    (p,) = out.errors
    assert p.bodies == ("a",) and out.piece_of("a").labels == ("a", None)
    assert "cut 0 welds body 'a' in sheet 0 to surplus in sheet 1" in p.message
    assert "on its left side" in p.message
    ops.release(cut, "left", 1)
    out = run(maps, ops)
    assert out.ok and out.piece_of("a").labels == ("a",)


def test_partial_release_leaves_the_rest_of_the_weld():
    maps = [sheet(0, ("a", BASE)), sheet(1)]
    ops = Ops()
    cut = ops.cut(0, rect(5, 5, 15, 15))
    ops.add("release", 1, [(5.3, 4.9), (14.7, 4.9)], closed=False, side="left", parent=cut)
    assert kinds(run(maps, ops)) == ["stuck"]


def test_release_without_path_releases_the_whole_side():
    maps = [sheet(0, ("a", BASE)), sheet(1)]
    ops = Ops()
    cut = ops.cut(0, rect(5, 5, 15, 15))
    ops.add("release", 1, [], side="left", parent=cut)
    assert run(maps, ops).ok


def test_weld_between_two_bodies_is_stuck():
    maps = [sheet(0, ("a", BASE)), sheet(1, ("b", BASE))]
    ops = Ops()
    ops.cut(0, rect(5, 5, 15, 15))
    out = run(maps, ops)
    stuck = [p for p in out.errors if p.kind == "stuck"]
    assert [p.bodies for p in stuck] == [("a", "b")]
    assert "body 'a' and body 'b'" in stuck[0].message


def test_circular_pyramid():
    maps = [sheet(0, ("p", disc(10, 10, 6))), sheet(1, ("p", disc(10, 10, 4)))]
    ops = Ops()
    base = ops.cut(0, circle(10, 10, 6.1))
    ops.release(base, "left", 1)
    w = ops.weld(1, circle(10, 10, 4.1))
    ops.release(w, "right", 1)
    out = run(maps, ops)
    assert out.ok and out.problems == [], out.summary()
    assert labels(out) == [("p",), (None,), (None,)]


# -- heals --------------------------------------------------------------------------------

SMALL, LARGE = box(7, 7, 13, 13), box(4, 4, 16, 16)


def overhang_ops(heal=True, heal_side="left") -> Ops:
    """A top sheet larger than the base: the base's cut severs the top, which a heal closes.

    The release outside the base (right of the counterclockwise ring) evaporates the top
    sheet's sliver there, so the heal bends the sliver inside it (left) over the gap."""
    ops = Ops()
    base = ops.cut(0, rect(7, 7, 13, 13))
    ops.release(base, "right", 1)  # the frame of sheet 0 is welded under the overhang
    ops.cut(1, rect(4, 4, 16, 16))
    if heal:
        ops.heal(1, rect(7, 7, 13, 13), heal_side)
    return ops


# the release beside the healed cut doubles its gap: only a calibrated heal_max_gap allows it
WIDE_HEALS = Process(heal_max_gap=0.4, calibrated=("heal_max_gap",))


def test_overhang_healed_is_ok_without_warning():
    maps = [sheet(0, ("h", SMALL)), sheet(1, ("h", LARGE))]
    out = run(maps, overhang_ops(), process=WIDE_HEALS)
    assert out.ok and out.problems == [], out.summary()
    assert out.piece_of("h").sheets == (0, 1)


def test_a_heal_on_the_released_side_closes_nothing():
    maps = [sheet(0, ("h", SMALL)), sheet(1, ("h", LARGE))]
    out = run(maps, overhang_ops(heal_side="right"))
    assert not out.ok
    refused = next(p for p in out.errors if p.kind == "invalid op")
    assert "sliver on the right is gone: release 1 evaporated it" in refused.message
    assert "split body" in kinds(out)


def test_overhang_unhealed_splits_the_body():
    maps = [sheet(0, ("h", SMALL)), sheet(1, ("h", LARGE))]
    out = run(maps, overhang_ops(heal=False))
    assert kinds(out) == ["split body", "unwanted sever"]
    split, sever = sorted(out.problems, key=lambda p: p.kind)
    assert "severed in sheet 1" in split.message and split.sheet == 1
    assert sever.severity == "error" and sever.sheet == 1 and sever.bodies == ("h",)
    assert "cut 0 severs body 'h' in sheet 1" in sever.message and "cuts it apart" in sever.message
    assert PLACE.search(sever.message)


def test_unwanted_sever_that_leaves_the_body_whole_is_a_crack_and_fails():
    """docs/process.md (corrected): the object would come out cracked, so verify fails."""
    maps = [sheet(0, ("h", LARGE)), sheet(1, ("h", LARGE))]
    ops = Ops()
    outline = ops.cut(0, rect(4, 4, 16, 16))
    ops.release(outline, "right", 1)
    ops.cut(0, [(6, 10), (14, 10)], closed=False)  # dangling: cuts sheet 1 but nothing out
    out = run(maps, ops)
    assert not out.ok and kinds(out) == ["unwanted sever"] * 2  # sheet 0 and sheet 1
    for e, s in zip(out.errors, (0, 1)):
        assert e.severity == "error" and e.sheet == s and e.bodies == ("h",)
        assert f"cut 2 severs body 'h' in sheet {s} along 8.0 mm near (10.5, 10.0) and leaves it cracked" in e.message
    ops.heal(1, [(6, 10), (14, 10)], "left", closed=False)
    assert [p.sheet for p in run(maps, ops).errors] == [0]


def test_a_declared_sever_is_listed_not_failed():
    maps = [sheet(0, ("h", LARGE)), sheet(1, ("h", LARGE))]
    ops = Ops()
    outline = ops.cut(0, rect(4, 4, 16, 16))
    ops.release(outline, "right", 1)
    weld = ops.add("weld", 1, spiral(10, 10, 4.0), False, None)
    ops.ops[weld].declared_severs = (1,)  # the axle spiral: cuts sheet 1 on purpose
    out = run(maps, ops)
    assert out.ok and kinds(out) == ["declared sever"]
    (d,) = out.declared
    assert d.sheet == 1 and "weld 2 cuts body 'h' in sheet 1 along" in d.message and "on purpose" in d.message


def test_heal_below_the_top_is_invalid():
    maps = [sheet(0, ("h", LARGE)), sheet(1)]
    ops = Ops()
    ops.heal(0, rect(7, 7, 13, 13), "left")
    out = run(maps, ops)
    (p,) = [p for p in out.problems if p.kind == "invalid op"]
    assert p.severity == "error" and p.sheet == 0 and not out.ok
    assert "heal 0 in sheet 0" in p.message and "not the top sheet" in p.message
    assert PLACE.search(p.message)


def test_partial_heal_keeps_crossing_and_outer_severs():
    # A cut across the whole sheet splits body 'a' and the frame; the heal closes it only
    # inside the frame, ending mid-line: the crossing outline and the ends stay severed.
    a = box(2, 2, 18, 18)
    ops = Ops()
    ops.cut(0, rect(2, 2, 18, 18))
    ops.cut(0, [(0, 10), (20, 10)], closed=False)
    out = run([sheet(0, ("a", a))], ops)
    assert kinds(out) == ["split body", "unwanted sever"] and len(out.pieces) == 4
    ops.heal(0, [(1, 10), (19, 10)], "left", closed=False)
    out = run([sheet(0, ("a", a))], ops)
    assert out.ok and out.problems == [] and labels(out) == [("a",), (None,)]


def test_heal_across_a_separating_cut_keeps_it():
    halves = [("l", box(0, 0, 10, 20)), ("r", box(10, 0, 20, 20))]
    ops = Ops()
    ops.cut(0, [(10, 0), (10, 20)], closed=False)
    ops.cut(0, [(0, 10), (20, 10)], closed=False)
    ops.heal(0, [(0, 10), (20, 10)], "left", closed=False)
    out = run([sheet(0, *halves)], ops)
    assert out.ok and out.problems == [] and labels(out) == [("l",), ("r",)]


# -- stages and trapped surplus -----------------------------------------------------------

OUTER, HOLE = box(4, 4, 16, 16), box(8, 8, 12, 12)


def cavity_maps():
    ring = OUTER.difference(HOLE)
    return [sheet(0, ("box", OUTER)), sheet(1, ("box", ring)), sheet(2, ("box", OUTER))]


def test_closed_cavity_in_one_stage_traps_its_surplus():
    ops = Ops()
    outline = ops.cut(0, rect(4, 4, 16, 16))
    ops.release(outline, "right", 1)
    hole = ops.cut(1, rect(8, 8, 12, 12, grow=-0.1, ccw=False))  # clockwise: left is outside
    ops.release(hole, "right", 2)  # the lid would hold the cavity's surplus
    # the release took the lid's sliver inside the hole: the heal bends the one outside it
    ops.heal(2, rect(8, 8, 12, 12, grow=-0.1, ccw=False), "left")
    out = run(cavity_maps(), ops, process=WIDE_HEALS)  # the heal's gap is doubled by release 3
    assert kinds(out) == ["trapped surplus"], out.summary()
    (p,) = out.errors
    assert p.sheet == 1 and p.bodies == ("box",) and HOLE.contains(Point(p.location))
    assert "surplus in sheet 1 near (10.0, 10.0) is trapped" in p.message
    assert "body 'box' lies above it and body 'box' below" in p.message
    assert out.piece_of("box").sheets == (0, 1, 2)


def test_closed_cavity_in_two_stages_is_ok():
    ops = Ops()
    outline = ops.cut(0, rect(4, 4, 16, 16))
    ops.release(outline, "right", 1)
    ops.cut(1, rect(8, 8, 12, 12, grow=-0.1))  # top of stage 0: welds nothing
    lid = ops.weld(2, rect(4, 4, 16, 16), stage=1)  # cuts the lid, welds it onto the ring
    stages = [Stage(0, [0, 1]), Stage(1, [0, 1, 2])]
    out = run(cavity_maps(), ops, stages)
    assert out.ok and out.problems == [], out.summary()
    # only the cavity's surplus, which the lid would cover, comes out at the break; the
    # frame stays in place (docs/process.md, Stages) and comes out at the end
    assert labels(out) == [("box",), (None,), (None,)]
    assert out.piece_of("box").sheets == (0, 1, 2)
    removed = [what for stage, what in out.removed]
    assert [stage for stage, _ in out.removed] == [0]
    assert "sheet 1 near (10.0, 10.0)" in removed[0], removed
    assert lid == 3


# -- invalid ops ----------------------------------------------------------------------------


@pytest.mark.parametrize(
    "make, reason",
    [
        (lambda o: o.weld(0, rect(5, 5, 15, 15)), "sheet >= 1"),
        (lambda o: o.add("release", 1, rect(5, 5, 15, 15), side="left", parent=7), "has not run"),
        (lambda o: o.add("scribble", 0, rect(5, 5, 15, 15)), "unknown kind"),
        (lambda o: o.cut(2, rect(5, 5, 15, 15)), "not in the stack"),
        (lambda o: o.release(o.cut(0, rect(5, 5, 15, 15)), "left", 0), "sheet >= 1"),
    ],
)
def test_invalid_ops(make, reason):
    ops = Ops()
    make(ops)
    out = run([sheet(0, ("a", BASE)), sheet(1)], ops)
    invalid = [p for p in out.problems if p.kind == "invalid op"]
    assert len(invalid) == 1 and reason in invalid[0].message and not out.ok


def test_release_on_the_wrong_side_of_its_parent_is_invalid():
    ops = Ops()
    cut = ops.cut(0, rect(5, 5, 15, 15))
    ops.add("release", 1, rect(5, 5, 15, 15, grow=0.3), side="left", parent=cut)  # lies outside
    out = run([sheet(0, ("a", BASE)), sheet(1)], ops)
    assert "invalid op" in kinds(out)
    assert "lies on the right of cut 0 but says left" in out.errors[0].message


def test_problem_is_printable():
    p = Problem("stuck", "error", ("a",), 0, (1.0, 2.0), "body 'a' ...")
    assert str(p) == "error: body 'a' ..."


def test_release_in_a_later_stage_severs_the_sheets_laid_on_since():
    # The cut of stage 0 never went through sheet 1; its release, run in stage 1, does.
    maps = [sheet(0, ("a", BASE)), sheet(1, ("lid", box(2, 2, 18, 18)))]
    ops = Ops()
    cut = ops.cut(0, rect(5, 5, 15, 15))
    ops.cut(1, rect(2, 2, 18, 18), stage=1)
    ops.release(cut, "right", 1, stage=1)
    out = run(maps, ops, [Stage(0, [0]), Stage(1, [0, 1])])
    (sever,) = [p for p in out.problems if p.kind == "unwanted sever"]
    assert "release 2 severs body 'lid' in sheet 1" in sever.message


def test_body_too_thin_to_survive_does_not_come_out():
    ops = Ops()
    ops.cut(0, rect(5, 5, 5.1, 15, grow=0))
    out = run([sheet(0, ("wire", box(5, 5, 5.1, 15)))], ops)
    (p,) = out.errors
    assert p.kind == "split body" and "body 'wire' does not come out" in p.message
    assert out.pieces_of("wire") == []


def test_summary_lists_pieces_removals_and_problems():
    ops = Ops()
    outline = ops.cut(0, rect(4, 4, 16, 16))
    ops.release(outline, "right", 1)
    ops.cut(1, rect(8, 8, 12, 12, grow=-0.1))
    ops.cut(2, rect(4, 4, 16, 16), stage=1)  # a cut in the top sheet welds nothing: lid loose
    out = run(cavity_maps(), ops, [Stage(0, [0, 1]), Stage(1, [0, 1, 2])])
    text = out.summary().splitlines()
    assert text[0] == "FAILS: 1 error(s)"
    assert "piece 0: body 'box' in sheets 0-1" in text[1]
    assert "piece 1: body 'box' in sheet 2" in text[2]
    assert sum(line.startswith("  removed after stage 1: surplus") for line in text) == 1  # the cavity only
    assert text[-1].startswith("  error (split body): body 'box' falls into 2 pieces: sheets 1")


def test_long_lists_of_bodies_are_cut_short():
    bodies = [(f"b{k}", box(1 + 3 * k, 5, 3 + 3 * k, 15)) for k in range(5)]
    out = run([sheet(0, *bodies)], Ops())
    (p,) = out.errors
    assert p.kind == "stuck" and "body 'b0', body 'b1', body 'b2' and 3 more" in p.message


def test_a_release_zone_is_made_round_as_well_only_where_its_line_turns_back():
    """A mitred buffer holds the round one wherever the line turns by a right angle or less:
    only a line that turns back (a spur's tip) needs the union of both."""
    from shapely.geometry import LineString

    from stackcad.simulate.machine import _turns_back

    gentle = [LineString([(0, 0), (10, 0), (10, 10), (0, 10), (0, 0)]), LineString([(0, 0), (10, 0), (15, 3), (15, 9)])]
    spur = LineString([(0, 0), (10, 0), (5, 0)])  # back along itself: the mitre leaves a notch at the tip
    assert not any(_turns_back(line) for line in gentle) and _turns_back(spur)
    assert _turns_back(LineString([(0, 0), (10, 0), (0, 0.5)]))
    for line in [*gentle, spur]:
        mitre = line.buffer(0.3, cap_style="round", join_style="mitre")
        both = mitre.union(line.buffer(0.3, cap_style="round", join_style="round"))
        assert (both.difference(mitre).area > 1e-3) == (line is spur)
