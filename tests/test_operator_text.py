"""Operator text that cannot lay the wrong sheet: every instruction that lays sheets names
each sheet's thickness, bottom first, in the report, README.txt and the job sheet (and its
header), from one function (``stackcad.process.ops.thickness_text``).

Stacks of unequal sheets in every order: a floor, walls round a cavity and a lid, so the
lid's sheet is laid in a stage of its own after the surplus inside the walls comes out."""

from __future__ import annotations

import json
import re
from html import unescape
from pathlib import Path

import pytest
from build123d import Pos, Rectangle

from stackcad import Stack
from stackcad.process.ops import lay_text, thickness_text


def boxed(thickness: list[float]) -> Stack:
    """Floor (sheet 0), walls (sheets 1 to n-2), lid (the top sheet)."""
    n = len(thickness)
    stack = Stack(sheets=n, thickness=thickness, size=(100, 100), name="box")
    stack.extrude(Pos(50, 50) * Rectangle(60, 60), sheets=0, name="floor")
    walls = Pos(50, 50) * (Rectangle(60, 60) - Rectangle(40, 40))
    stack.extrude(walls, sheets=(1, n - 2) if n > 3 else 1, name="wall")
    stack.extrude(Pos(50, 50) * Rectangle(60, 60), sheets=n - 1, name="lid")
    return stack


def test_thickness_text_names_each_sheet_bottom_first():
    assert thickness_text([5, 3, 3, 2]) == "sheet 0: 5 mm, sheets 1-2: 3 mm, sheet 3: 2 mm"
    assert thickness_text([2, 3, 5]) == "sheet 0: 2 mm, sheet 1: 3 mm, sheet 2: 5 mm"
    assert thickness_text([3, 5, 3]) == "sheet 0: 3 mm, sheet 1: 5 mm, sheet 2: 3 mm"
    assert thickness_text({4: 3, 5: 2}) == "sheet 4: 3 mm, sheet 5: 2 mm"
    assert thickness_text([3, 3, 3]) == "3 mm each"
    assert thickness_text({2: 2.8}) == "2.8 mm"
    # the rattle tower's stage: the 5 mm sheet is the bottom one, not the last named
    steps = [{"do": "lay", "sheet": i, "thickness": t, "on": "bed" if i == 0 else "top"} for i, t in enumerate([5, 3, 3, 3])]
    assert lay_text(steps) == (
        "Lay sheets 0-3 (sheet 0: 5 mm, sheets 1-3: 3 mm) on the bed, bottom first, aligned to the origin corner."
    )


CASES = {
    "5-3-3-2": ([5, 3, 3, 2], "Lay sheets 0-2 (sheet 0: 5 mm, sheets 1-2: 3 mm) on the bed", "Lay sheet 3 (2 mm) on top"),
    "2-3-5": ([2, 3, 5], "Lay sheets 0-1 (sheet 0: 2 mm, sheet 1: 3 mm) on the bed", "Lay sheet 2 (5 mm) on top"),
    "3-5-3": ([3, 5, 3], "Lay sheets 0-1 (sheet 0: 3 mm, sheet 1: 5 mm) on the bed", "Lay sheet 2 (3 mm) on top"),
}


@pytest.mark.parametrize("case", CASES)
def test_every_text_lays_each_sheet_at_its_thickness(case, tmp_path):
    thickness, first, second = CASES[case]
    job = boxed(thickness).compile()
    assert [s.sheets[-1] for s in job.stages] == [len(thickness) - 2, len(thickness) - 1]
    header = f"{len(thickness)} sheets ({thickness_text(thickness)})"
    report = job.report()
    job.save(tmp_path / "out")
    readme = re.sub(r"\n +", " ", (tmp_path / "out" / "README.txt").read_text())
    sheet = unescape(re.sub(r"<[^>]+>", " ", (tmp_path / "out" / "index.html").read_text()))
    sheet = re.sub(r"\s+", " ", sheet)
    for name, text in (("report", report), ("README.txt", readme), ("index.html", sheet)):
        assert first in text and second in text, name
        # no sentence that lays sheets leaves a thickness unnamed or lists them out of order
        for lay in re.findall(r"Lay sheets? [^.]*\.", text):
            assert re.match(r"Lay (sheet \d+ \(\d+ mm\)|sheets [\d-]+ \((sheets? [\d-]+: \d+ mm(, )?)+\))", lay), (name, lay)
    assert f"job 'box': {header}" in report
    assert header in sheet


def test_stages_are_numbered_from_1_wherever_a_person_reads(tmp_path):
    """verify, the report and README.txt call the one break "after stage 1"; job.json keeps
    the 0-based index."""
    from click.testing import CliRunner

    from stackcad.cli import EXIT_OK, main

    model = tmp_path / "box.py"
    model.write_text(
        "import sys\n"
        f"sys.path.insert(0, {str(Path(__file__).parent)!r})\n"
        "from test_operator_text import boxed\n"
        "stack = boxed([3, 3, 3])\n"
    )
    out = CliRunner().invoke(main, ["verify", str(model)])
    assert out.exit_code == EXIT_OK, out.output
    assert "removed after stage 1: surplus in sheet 1" in out.output
    assert not re.search(r"stage 0\b", out.output)
    built = CliRunner().invoke(main, ["build", str(model), "-o", str(tmp_path / "out")])
    assert built.exit_code == EXIT_OK, built.output
    readme = (tmp_path / "out" / "README.txt").read_text()
    for text in (built.output, readme):
        assert "stage 2" in text.lower() and not re.search(r"stage 0\b", text, re.IGNORECASE)
    job = json.loads((tmp_path / "out" / "job.json").read_text())
    assert [s["index"] for s in job["stages"]] == [0, 1]
