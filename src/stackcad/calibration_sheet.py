"""The calibration pattern's instruction sheet (CALIBRATION.md): run, judge, record.

Written for the person at the machine: what to lay on the bed, which files to run (the
export's README.txt has the file-by-file order), a map of the squares with the speed of
each, how to tell a weld that holds from one that does not, and how to fill in the
measurement file for ``stackcad calibrate fit``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from .calibration_pattern import CalibrationPattern


def instructions(p: "CalibrationPattern", stem: str) -> str:
    """The Markdown instruction sheet of pattern ``p`` whose files are named ``stem``."""
    from .calibration_pattern import measurement_file
    from .export.table import machine_speed

    t, heights, n_sheets = p.thickness, p.heights, len(p.stack.sheets)
    where: dict[int, str] = {}
    for s in p.pen_sets():
        for pen in s.pens:
            for path in pen.paths:
                where[path.op] = f"set {s.number}, pen {pen.index} ({pen.color}), {machine_speed(pen, p.machine)}"
    steps = max(sq.step for sq in p.squares)
    sets = len(p.pen_sets())
    csv_name = measurement_file(stem)
    out = [
        f"# Calibration pattern: {t:g} mm sheets, weld heights {heights[0]}-{heights[-1]}",
        "",
        f"Written by stackcad for material profile `{p.material.name}` (its speed model centres the speed "
        f"ladders{'' if p.material.calibrated else '; uncalibrated'}) on machine `{p.machine.name}`.",
        "",
        "This is the paper's calibration pattern (LaserStacker, Figure 14): squares stacked one to "
        f"{heights[-1]} sheets high, each welded onto a base plate. A square *n* sheets high is a column of the "
        f"top *n* sheets; its weld cuts through those *n* sheets and {p.job.process.weld_depth:g} of the base "
        f"plate below, which is a weld at **height n**. Each height is a row of {steps} squares whose welds run at "
        f"different speeds (a ladder, slowest on the left). You find, for every height, the fastest speed that "
        f"still welds, write it down, and fit the speed model to it.",
        "",
        "## Run it",
        "",
        f"1. Lay **{n_sheets} sheets** of {t:g} mm acrylic, from one batch, flat on the bed in the corner the "
        f"files start from (stack height {n_sheets * t:g} mm; the job needs "
        f"{p.stack.width:g} x {p.stack.height:g} mm). Measure the sheets: the thickness you record is the "
        f"real one, not the nominal.",
        "2. Focus on the **top** of the stack. Power stays at 100 % for every pen; only the speed changes.",
        f"3. Run the files as `README.txt` says: {sets} set(s) of files, one after the other, **without moving "
        f"the stack**. Every pen's speed is in the settings table of its set.",
        "4. Let the stack cool for a few minutes before touching it: warm welds are weak.",
        "",
        "## Map (top view as the laser software shows it: x to the right, y up)",
        "",
        "Each cell gives the square's weld speed in mm/s. The base plate of height *n* lies in sheet "
        f"{n_sheets - 1} - *n* (sheet 0 is on the table).",
        "",
        "| height (sheets) | " + " | ".join(f"step {j}" for j in range(1, steps + 1)) + " | model predicts |",
        "|---|" + "---|" * steps + "---|",
    ]
    for n in reversed(heights):
        row = sorted((sq for sq in p.squares if sq.height == n), key=lambda sq: sq.step)
        cells = " | ".join([f"{sq.speed:.2f}" for sq in row] + ["-"] * (steps - len(row)))
        out.append(f"| {n} | {cells} | {row[0].predicted:.2f} |")
    out += [
        "",
        "Where each square is and which pen welds it:",
        "",
        "| square | height | speed mm/s | centre (x, y) mm | base plate in sheet | weld pen |",
        "|---|---|---|---|---|---|",
    ]
    for sq in p.squares:
        x, y = sq.center
        out.append(
            f"| {sq.name} | {sq.height} | {sq.speed:.2f} | ({x:.1f}, {y:.1f}) | {sq.base_sheet} | {where.get(sq.op, '?')} |"
        )
    out += [
        "",
        "## What to look for",
        "",
        "Test each square where it lies (the map tells them apart), then take it out:",
        "",
        "- **Welded**: the column is cut free all round, its sheets hold together, and the upper square "
        "**cannot be pried off** its base plate with a fingernail or a thin blade (it breaks before the weld does).",
        "- **Not welded**: the column lifts off the base plate, or its sheets come apart, or it is not cut free "
        "at all (too fast to get through).",
        "- Note bubbles, burnt or yellowed edges: the speed is well below what is needed (too much heat).",
        "",
        "For each height, the **fastest speed that still welded** is the measurement. If every square of a row "
        "welded, the true limit is faster than the ladder; if none did, it is slower. Run the pattern again with "
        "`--scale 1.4` (faster) or `--scale 0.7` (slower), or with a finer `--step` around your first result.",
        "",
        "## Record it",
        "",
        f"Fill in `{csv_name}` (a CSV file; any spreadsheet or text editor): one row per height.",
        "",
        "| column | meaning |",
        "|---|---|",
        "| `thickness_mm` | the measured sheet thickness, mm |",
        "| `height_sheets` | the row's height: sheets the weld went through (1, 2, ...) |",
        "| `speed_mm_s` | the fastest speed, mm/s, at which the square still welded; leave empty if you have none |",
        "| `notes` | optional: \"all welded\", \"bubbles\", the sheet batch |",
        "",
        "Lines starting with `#` are comments. Repeat the pattern with other thicknesses (2 to 5 mm, as the "
        "paper did) and add their rows to the same file: `a` and `b` can only be told apart with two "
        "thicknesses or more; with one, the fit keeps `a` from the profile and fits `b`.",
        "",
        "## Fit it",
        "",
        "```",
        f"stackcad calibrate fit {csv_name} -o my-acrylic.toml --plot fit.png",
        "stackcad build model.py --material my-acrylic.toml",
        "```",
        "",
        "The fit prints `S_1`, `a` and `b` with their standard errors and every measurement's residual; "
        "`fit.png` compares measured and fitted speeds per thickness. See docs/calibration.md.",
    ]
    if p.warnings:
        out += ["", "## Warnings", ""] + [f"- {w}" for w in p.warnings]
    return "\n".join(out) + "\n"


__all__ = ["instructions"]
