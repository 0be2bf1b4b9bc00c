"""The settings table: every pen of a set in the machine's own units, for people.

Written as ``<set>.settings.csv`` beside every set of files (a DXF carries no settings,
and newer ULS software may not read ``.las``) and as plain-text tables in README.txt.
Values are the pens' delivered settings, the ones the writers put in the files (speed on
the machine's steps, power matched to it: stackcad.job.pens), so the table can be checked
against the machine's settings screen.
"""

from __future__ import annotations

import csv
import io
from typing import TYPE_CHECKING

from ..job.pens import set_energy_problems
from .las import focus_height, zdisp
from .units import mm_per_min, num, per_mille, speed_percent

if TYPE_CHECKING:
    from ..job.job import Job
    from ..job.pens import Pen, PenSet
    from ..machine.profiles import Machine

COLUMNS = (
    "pen", "colour", "operation", "sheets", "depth mm", "power %", "speed mm/s",
    "machine speed", "PPI", "Z mm", "machine Z", "focus mm", "mode", "air", "passes", "paths", "length mm",
)
"""``focus mm``: where the pen's focus lies, mm above the bed (the stage's focus, the top of
the stack, plus its defocus)."""


def rows(job: "Job", pen_set: "PenSet", machine: "Machine") -> list[tuple[str, ...]]:
    """One row of ``COLUMNS`` per pen."""
    return [
        (
            str(pen.index),
            pen.color,
            pen.label,
            " ".join(str(s) for s in pen.sheets),
            num(pen.depth, 2),
            num(pen.power, 1),
            num(pen.speed, 2),
            machine_speed(pen, machine),
            str(pen.ppi),
            num(pen.z_offset, 2),
            machine_z(job, pen_set, pen, machine),
            num(focus_height(job, pen_set, pen), 2),
            "vector",
            "on" if pen.air else "off",
            str(pen.passes),
            str(len(pen.paths)),
            num(sum(p.length for p in pen.paths), 1),
        )
        for pen in pen_set.pens
    ]


def render(job: "Job", pen_set: "PenSet", machine: "Machine") -> bytes:
    """The table of one set as CSV."""
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(COLUMNS)
    writer.writerows(rows(job, pen_set, machine))
    return out.getvalue().encode("utf-8")


def text(job: "Job", pen_set: "PenSet", machine: "Machine", indent: str = "") -> str:
    """The table of one set as aligned plain text."""
    table = [COLUMNS, *rows(job, pen_set, machine)]
    widths = [max(len(row[i]) for row in table) for i in range(len(COLUMNS))]
    return "\n".join(indent + "  ".join(cell.ljust(w) for cell, w in zip(row, widths)).rstrip() for row in table)


def machine_speed(pen: "Pen", machine: "Machine") -> str:
    """The speed as the machine's software takes it."""
    if machine.speed_unit == "percent":
        return f"{per_mille(speed_percent(pen.speed, machine.max_speed)) / 10:.1f} %"
    if machine.speed_unit == "mm/min":
        return f"{num(mm_per_min(pen.speed), 1)} mm/min"
    return f"{num(pen.speed, 2)} mm/s"


def machine_z(job: "Job", pen_set: "PenSet", pen: "Pen", machine: "Machine") -> str:
    """The Z value the machine's file holds, or the manual table offset."""
    if not machine.per_pen_z:
        return f"by hand {num(pen_set.table_offset, 2)} mm" if pen_set.table_offset else "focus on top"
    if machine.las is not None:
        return f"{zdisp(job, pen_set, pen, machine)} mils"
    return f"{num(machine.z_sign * pen.z_offset, 2)} mm"


def warnings(pen_set: "PenSet", machine: "Machine") -> list[str]:
    """Pens whose delivered energy per mm is off the model's (stackcad.job.pens.energy_problems)."""
    return set_energy_problems(pen_set, machine)
