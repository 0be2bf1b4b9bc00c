"""The material follows the sheets: compile takes the shipped profile of the top sheet's
thickness, and refuses a profile made for other sheets (its speeds would cut the wrong depth)."""

from __future__ import annotations

import pytest
from build123d import Pos, Rectangle

from stackcad import Stack
from stackcad.errors import ProfileError, StackError
from stackcad.machine.profiles import load_machine, load_material, material_for


def two_plates(thickness) -> Stack:
    stack = Stack(sheets=2, thickness=thickness, size=(60, 40), name="plates")
    stack.extrude(Pos(30, 20) * Rectangle(40, 20), sheets=0, name="base")
    stack.extrude(Pos(30, 20) * Rectangle(20, 10), sheets=1, name="boss")
    return stack


@pytest.mark.parametrize(("thickness", "profile"), [(3, "acrylic-3mm"), (2.8, "acrylic-3mm"), (5, "acrylic-5mm"), (2, "acrylic-2mm")])
def test_no_material_given_takes_the_profile_of_the_sheets(thickness, profile):
    job = two_plates(thickness).compile()
    assert job.material == profile and job.verify().ok
    releases = [p for s in job.pen_plan() for p in s.pens if p.kind == "release" and p.sheets == (1,)]
    assert releases, "the boss's release cuts the top sheet alone"
    assert all(p.required_speed == pytest.approx(load_material(profile).speed.cut([thickness])) for p in releases)


def test_five_mm_sheets_get_five_mm_speeds():
    """The issue's case: 5 mm sheets were cut at 3 mm speeds (release 28.3 mm/s, not 17)."""
    job = two_plates(5).compile()
    releases = [p for s in job.pen_plan() for p in s.pens if p.kind == "release"]
    s1_5mm, s1_3mm = load_material("acrylic-5mm").speed.s1, load_material("acrylic-3mm").speed.s1
    assert releases and all(p.speed <= s1_5mm + 1e-9 for p in releases)
    assert all(p.speed < s1_3mm for p in releases)


def test_a_thickness_without_a_profile_is_refused_with_the_list():
    with pytest.raises(ProfileError) as err:
        two_plates(4).compile()
    text = str(err.value)
    assert "4 mm sheets" in text and "acrylic-3mm (3 +- 0.3 mm)" in text and "acrylic-5mm" in text
    assert isinstance(err.value, StackError)


def test_an_explicit_profile_for_other_sheets_is_refused_naming_both():
    with pytest.raises(ProfileError) as err:
        two_plates(5).compile(material="acrylic-3mm")
    text = str(err.value)
    assert "acrylic-3mm is for 3 mm sheets" in text and "top sheet is 5 mm" in text and "too shallow" in text


def test_material_for_picks_the_nearest_nominal_thickness():
    assert material_for(3.2).name == "acrylic-3mm"
    assert material_for(2.1).name == "acrylic-2mm"
    with pytest.raises(ProfileError):
        material_for(3.31)
    assert load_machine("default")  # machines are not chosen by thickness


def test_unequal_thicknesses_follow_the_recursion_sheet_by_sheet():
    """thickness=[3, 2, 3]: S_1 of the top sheet (3 mm), then S_{n+1} = S_n^(a t + b) with
    each next sheet's t going down: 2 mm, then 3 mm (docs/process.md, Settings). By hand, with
    acrylic-3mm's S_1 = 28.3, a = -0.020, b = 0.854:
    S_2 = 28.3^(0.814) = 15.20 mm/s, S_3 = S_2^(0.794) = 8.68 mm/s."""
    stack = Stack(sheets=3, thickness=[3, 2, 3], size=(60, 40), name="unequal")
    stack.extrude(Pos(30, 20) * Rectangle(40, 20), sheets=0, name="plate")
    job = stack.compile()
    assert job.material == "acrylic-3mm" and job.verify().ok
    through_all = [p for s in job.pen_plan() for p in s.pens if p.kind == "cut" and p.sheets == (0, 1, 2)]
    assert through_all
    s2 = 28.3 ** (-0.020 * 2 + 0.854)
    s3 = s2 ** (-0.020 * 3 + 0.854)
    assert s2 == pytest.approx(15.20, abs=0.01) and s3 == pytest.approx(8.68, abs=0.01)
    assert all(p.required_speed == pytest.approx(s3, rel=1e-6) for p in through_all)
