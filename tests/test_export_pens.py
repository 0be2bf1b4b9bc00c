"""Pens: settings per (kind, depth, defocus), run order, and sets a machine can hold."""

from __future__ import annotations

import math

import pytest
from test_export_jobs import T, demo_job, many_settings_job, sheets, two_stage_job

from stackcad.errors import PlanError, ProfileError
from stackcad.job import Job
from stackcad.job.pens import pen_plan
from stackcad.job.timing import run_time
from stackcad.machine.profiles import load_machine, load_material
from stackcad.process.ops import Op, Stage

S1, E = 28.3, -0.02 * T + 0.854  # acrylic-3mm: S_1 and the exponent of a 3 mm sheet
ACRYLIC = load_material("acrylic-3mm")


def plan(job, machine="uls-vls4.60"):
    return pen_plan(job, load_machine(machine), ACRYLIC)


def kinds(pen_set):
    return [p.kind for p in pen_set.pens]


def test_each_kind_gets_its_depth_and_speed():
    (only,) = plan(demo_job())
    cut, weld, release, heal_cut, defocus = only.pens
    assert kinds(only) == ["cut", "weld", "release", "heal-cut", "heal-defocus"]
    assert cut.sheets == (0, 1, 2) and cut.depth == 9.0
    assert cut.required_speed == pytest.approx(S1 ** (E**2))  # S_3
    assert weld.sheets == (1, 2) and weld.depth == pytest.approx(6.9)  # 1..2 and 30 % of 0
    assert weld.required_speed == pytest.approx(math.exp(math.log(S1) * E**1.3))
    assert release.sheets == (2,) and release.required_speed == pytest.approx(S1)
    assert heal_cut.sheets == (2,) and heal_cut.required_speed == pytest.approx(S1) and heal_cut.z_offset == 0
    assert defocus.z_offset == -3.0 and defocus.required_speed == ACRYLIC.heal.speed and defocus.depth == 0
    # delivered on the 0.1 % steps of 2032 mm/s; the weld's 11.90 mm/s runs at 10.16 and 85.4 % (tests/test_energy.py)
    assert [p.speed for p in only.pens] == pytest.approx([8.128, 10.16, 28.448, 28.448, 40.64])
    assert [p.power for p in only.pens] == pytest.approx([100, 85.4, 100, 100, 100])
    assert [p.color for p in only.pens] == ["#000000", "#FF0000", "#00FF00", "#FFFF00", "#0000FF"]
    assert [p.index for p in only.pens] == [0, 1, 2, 3, 4]
    assert all(p.required_power == 100 and p.ppi == ACRYLIC.ppi and not p.air and p.passes == 1 for p in only.pens)


def test_heal_becomes_an_offset_cut_and_a_pass_along_the_gap():
    (only,) = plan(demo_job())
    heal_cut, defocus = only.pens[3:]
    assert [c for p in heal_cut.paths[0].points for c in p] == pytest.approx([60, 20.4, 80, 20.4])  # 0.4 mm left
    assert defocus.paths[0].points == ((60, 20), (80, 20))
    assert heal_cut.paths[0].op == defocus.paths[0].op == 3


def test_without_per_pen_z_the_defocus_is_a_manual_set():
    first, second = plan(demo_job(), "uls-vls3.50")
    assert kinds(first) == ["cut", "weld", "release", "heal-cut"] and first.table_offset == 0
    assert kinds(second) == ["heal-defocus"] and second.table_offset == -3.0
    assert second.pens[0].index == 0 and second.pens[0].color == "#000000"  # each set is self-contained
    assert any("Lower the table by 3 mm" in step for step in second.before)
    assert any("Raise the table by 3 mm" in step for step in second.after)
    assert (first.number, second.number) == (1, 2) and first.stage_number == second.stage_number == 1


def test_rules_win_over_a_job_order_that_breaks_them():
    job = demo_job()
    heal, release, weld, cut = job.ops[3], job.ops[2], job.ops[1], job.ops[0]
    job.ops = [heal, release, weld, cut]  # heal first, release before its parent, shallow before deep
    (only,) = plan(job)
    assert kinds(only) == ["cut", "weld", "release", "heal-cut", "heal-defocus"]


def test_job_order_is_kept_where_the_rules_allow():
    ops = [
        Op(0, 0, "cut", 0, [(10, 10), (20, 10)]),
        Op(1, 0, "weld", 1, [(10, 30), (20, 30)]),
        Op(2, 0, "release", 2, [(10, 30.2), (20, 30.2)], side="left", parent=1),
        Op(3, 0, "release", 1, [(10, 10.2), (20, 10.2)], side="left", parent=0),
    ]
    (only,) = plan(Job("j", sheets(3), {}, [Stage(0, [0, 1, 2])], ops))
    assert [(p.kind, p.sheets[0]) for p in only.pens] == [("cut", 0), ("weld", 1), ("release", 2), ("release", 1)]


def test_grouping_never_runs_a_release_before_its_parent():
    ops = [
        Op(0, 0, "cut", 0, [(10, 10), (20, 10)]),
        Op(1, 0, "release", 1, [(10, 10.2), (20, 10.2)], side="left", parent=0),
        Op(2, 0, "cut", 1, [(10, 30), (20, 30)]),
        Op(3, 0, "release", 1, [(10, 30.2), (20, 30.2)], side="left", parent=2),
    ]
    (only,) = plan(Job("j", sheets(3), {}, [Stage(0, [0, 1, 2])], ops))
    assert [(p.kind, [t.op for t in p.paths]) for p in only.pens] == [("cut", [0]), ("cut", [2]), ("release", [1, 3])]


def test_more_settings_than_pens_split_into_consecutive_sets():
    job = many_settings_job()
    uls = plan(job, "uls-vls4.60")
    lightburn = plan(job, "lightburn-co2")
    assert len(lightburn) == 1 and len(lightburn[0].pens) == 13  # 6 cuts, 5 welds, heal cut, defocus
    assert [len(s.pens) for s in uls] == [8, 5]
    assert [p.label for s in uls for p in s.pens] == [p.label for p in lightburn[0].pens]
    assert all([p.index for p in s.pens] == list(range(len(s.pens))) for s in uls)
    assert any("Do not move the stack" in step for step in uls[1].before)
    cuts = [p for p in lightburn[0].pens if p.kind in ("cut", "weld")]
    assert [p.depth for p in cuts] == sorted((p.depth for p in cuts), reverse=True)  # deepest first


def test_stages_get_their_own_sets():
    first, second = plan(two_stage_job())
    assert (first.stage_number, second.stage_number) == (1, 2)
    assert kinds(first) == ["cut", "heal-cut", "heal-defocus"] and first.pens[0].sheets == (0, 1)
    assert kinds(second) == ["cut", "weld"] and second.pens[0].sheets == (2, 3)
    assert second.pens[0].required_speed == pytest.approx(S1**E)  # two sheets: S_2


def test_time_estimate_by_hand():
    job = Job("line", sheets(1), {}, [Stage(0, [0])], [Op(0, 0, "cut", 0, [(0, 0), (100, 0)])])
    machine = load_machine("uls-vls3.50")
    (only,) = pen_plan(job, machine, ACRYLIC)
    speed = 14 / 1000 * 2032  # S1 = 28.3 mm/s runs at the nearest 0.1 % step, 28.448 mm/s (0.5 % off)
    assert run_time(only, machine, bound=False).seconds == pytest.approx(100 / speed + speed / machine.acceleration)


@pytest.mark.parametrize(
    "op, message",
    [
        (Op(9, 0, "heal", 1, [(0, 0), (1, 0)], side="left"), "top sheet"),
        (Op(9, 0, "heal", 2, [(0, 0), (1, 0)]), "needs a side"),
        (Op(9, 0, "weld", 0, [(0, 0), (1, 0)]), "below it"),
        (Op(9, 0, "cut", 5, [(0, 0), (1, 0)]), "does not hold"),
        (Op(9, 0, "engrave", 1, [(0, 0), (1, 0)]), "unknown kind"),
    ],
)
def test_ops_the_pens_cannot_express(op, message):
    job = demo_job()
    job.ops.append(op)
    with pytest.raises(PlanError, match=message):
        plan(job)


def test_a_pen_faster_than_the_machine_is_refused(tmp_path):
    from importlib import resources

    text = (resources.files("stackcad.machine.profiles") / "machines" / "grbl-z.toml").read_text()
    path = tmp_path / "slow.toml"
    path.write_text(text.replace("max_speed = 100.0", "max_speed = 20.0"))
    with pytest.raises(ProfileError, match="at most 20 mm/s"):
        pen_plan(demo_job(), load_machine(path), ACRYLIC)
