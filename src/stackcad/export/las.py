"""ULS print-driver settings (``.las``): one file per pen set, beside its SVG.

There is no published specification. FORMATS.md describes the layout of the one public
writer: an INI file with a section naming the model (``[VLS3.50]``), ``Key=value`` lines,
every per-pen key holding 8 space-separated integers for pens 0..7, Windows line ends.
Pens the set does not use get power 0, so a stray colour cannot fire the laser.

Units: ``PenPowers`` and ``PenSpeedsCips`` in tenths of a percent (speed as a share of
the machine's ``max_speed``), ``PenRates`` in pulses per inch, ``PenZDisp`` in mils.
When the machine profile says ``PenZDisp`` is measured from the table (``zdisp_from =
"table"``, what the public writer implies by setting it to the material thickness),
each pen's value is the top of the stack (the stage's ``focus``) plus its defocus
(``focus_height``); machines without per-pen Z
get ``UseZPos=0`` and zeros, and the user focuses on the top of the stack by hand.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from ..errors import ProfileError
from ..machine.profiles.machine import PEN_LIMITS
from .units import mils, per_mille, speed_percent

if TYPE_CHECKING:
    from ..job.job import Job
    from ..job.pens import Pen, PenSet
    from ..machine.profiles import Machine

SLOTS = PEN_LIMITS["las"]
"""Per-pen keys always hold eight values, pens 0..7."""
VECTOR = 2
"""``PenMode`` of a vector (cutting) pen; 1 is raster."""


def render(job: "Job", pen_set: "PenSet", machine: "Machine") -> bytes:
    """The ``.las`` text of one pen set, CRLF line ends."""
    if machine.las is None:
        raise ProfileError(f"machine {machine.name} has no [las] table: it does not take .las files")
    pens = pen_set.pens
    if len(pens) > SLOTS:
        raise ProfileError(f"machine {machine.name} offers {machine.pens} pens, but a .las file holds {SLOTS}")

    def per_pen(key: str, values: list[int], unused: int) -> str:
        return f"{key}=" + " ".join(str(v) for v in [*values, *[unused] * (SLOTS - len(values))])

    lines = [
        f"[{machine.las.section}]",
        f"LaserWatts1={machine.laser_watts:.0f}",
        "MetricPage=1",
        f"PageWidth={round(job.width * 10)}",
        f"PageHeight={round(job.height * 10)}",
        f"UseZPos={int(machine.per_pen_z)}",
        per_pen("PenPowers", [per_mille(p.power) for p in pens], 0),
        per_pen("PenSpeedsCips", [per_mille(speed_percent(p.speed, machine.max_speed)) for p in pens], 1000),
        per_pen("PenRates", [p.ppi for p in pens], pens[0].ppi),
        per_pen("PenKHz", [0 for _ in pens], 0),
        per_pen("PenSimmer", [200 for _ in pens], 200),
        per_pen("PenWaveform", [0 for _ in pens], 0),
        per_pen("PenZDisp", [zdisp(job, pen_set, p, machine) for p in pens], 0),
        per_pen("PenColorOrder", list(range(SLOTS)), 0),
        per_pen("PenAirAssist", [int(p.air) for p in pens], 0),
        per_pen("PenLaser", [1 for _ in pens], 1),
        per_pen("PenMode", [VECTOR for _ in pens], VECTOR),
    ]
    return ("\r\n".join(lines) + "\r\n").encode("ascii")


def zdisp(job: "Job", pen_set: "PenSet", pen: "Pen", machine: "Machine") -> int:
    """``PenZDisp`` (mils) of one pen: 0 without per-pen Z, else its Z from the profile's reference."""
    if not machine.per_pen_z or machine.las is None:
        return 0
    base = top_of_stack(job, pen_set) if machine.las.zdisp_from == "table" else 0.0
    return mils(base + machine.z_sign * pen.z_offset)


def top_of_stack(job: "Job", pen_set: "PenSet") -> float:
    """Height (mm above the bed) of the top surface of the stack in the set's stage: the
    stage's ``focus`` (its sheets' thicknesses summed), what its steps say to focus on."""
    stage = pen_set.stage
    if stage.focus is not None:
        return stage.focus
    return sum(m.thickness for m in job.sheet_maps if m.index in stage.sheets)


def focus_height(job: "Job", pen_set: "PenSet", pen: "Pen") -> float:
    """Where a pen's focus lies (mm above the bed): the top of the stack, raised by its
    defocus (a negative ``z_offset`` moves the focus away from the material)."""
    return top_of_stack(job, pen_set) - pen.z_offset
