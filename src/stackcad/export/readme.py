"""README.txt: what each file in the folder is, and the order to run them in.

The operator at the machine reads this, not the code: the profiles' calibration status comes
first (with the machine facts not yet checked on the machine, and the machine check that
settles them; docs/formats.md has the sources of every format fact), then the files, then
stage by stage its focus and the manual steps (the stage's ``steps``, as job.json has them),
the files of each set, how to load them, the settings table and the table moves around a
defocused pass; last, what to take out.
"""

from __future__ import annotations

import textwrap
from typing import TYPE_CHECKING

from ..job.report import final_pieces
from ..machine.profiles.machine import FACTS
from ..process.ops import piece_text, sheets_text
from . import table
from .work import StageWork, folder_files, stage_work

if TYPE_CHECKING:
    from ..job.job import Job
    from ..job.pens import PenSet
    from ..machine.profiles import Machine, Material


def render(
    job: "Job",
    sets: list["PenSet"],
    machine: "Machine",
    material: "Material",
    name: str,
    formats: list[str],
) -> bytes:
    """README.txt for the files of ``sets`` in ``formats`` under the stem ``name``."""
    out = [
        f"{job.name}: laser files written by stackcad",
        "(every format fact they rely on, with its public source: docs/formats.md in stackcad)",
        "",
    ]
    for kind, profile in (("Material", material), ("Machine", machine)):
        out.append(f"{kind}: {profile.name} - {profile.description}")
        if not profile.calibrated:
            out += _wrap(f"UNCALIBRATED: {profile.note}", "  ")
    for figure, value, how in job.process.assumptions():  # docs/process.md: assumed, not measured
        out += _wrap(f"ASSUMED: {figure} = {value:g} mm, not measured; settled by {how}.", "  ")
    if machine.unverified:
        facts = "; ".join(FACTS[f] for f in machine.unverified)
        out += _wrap(
            f"UNVERIFIED on this machine ({', '.join(machine.unverified)}): {facts}. No public source settles "
            f"these (docs/formats.md): run 'stackcad calibrate machine --machine {machine.name} -o check/' "
            f"first and record its results.",
            "  ",
        )
    out += ["", "Files", *_listing(sets, name, formats), "", "Order of work"]
    for number in range(1, len(job.stages) + 1):
        work = stage_work(job, number, [s for s in sets if s.stage_number == number], machine, name, formats)
        out += _stage(work, job, machine)
    out += _after(job)
    notes = [w for s in sets for w in table.warnings(s, machine)] + list(job.warnings)
    if notes:
        out += ["", "Warnings", *(line for note in notes for line in _wrap(f"- {note}", "  "))]
    if job.provenance:
        out += ["", "Provenance", *(f"  {key}: {job.provenance[key]}" for key in sorted(job.provenance))]
    return ("\n".join(out) + "\n").encode("utf-8")


def _listing(sets: list["PenSet"], name: str, formats: list[str]) -> list[str]:
    """One line per file of the folder: its name and what it is."""
    entries = [(f, "this file" if f == "README.txt" else what) for f, what in folder_files(sets, name, formats)]
    width = max(len(f) for f, _ in entries)
    return [f"  {f.ljust(width)}  {what}" for f, what in entries]


def _stage(work: StageWork, job: "Job", machine: "Machine") -> list[str]:
    """A stage: why it exists, its focus, the manual steps before it (numbered), then each
    set: how to load it, its settings, and the table moves around the defocused pass."""
    stage = work.stage
    span = sheets_text(stage.sheets)
    out = ["", f"Stage {work.number} of {work.count} ({span}): focus {work.focus:g} mm above the bed"]
    if stage.reason:
        out += _wrap(f"Why a stage: {stage.reason}", "  ")
    if work.own_words:
        out += _wrap(f"Before: {work.own_words}", "  ")
    if work.before:
        out.append("  Before it:" if stage.steps else "  Then:")
        for k, text in enumerate(work.before, start=1):
            out += _wrap(f"{k}. {text}", "    ")
    if not work.sets:
        out.append("  Nothing to run in this stage.")
    for s in work.sets:
        out += ["", f"  Set {s.pen_set.number} of {len(work.sets)}: files {s.stem}.*  ({s.time_text})"]
        for line in s.before:
            out += _wrap(line, "    ")
        out.append(table.text(job, s.pen_set, machine, indent="    "))
        for line in s.after:
            out += _wrap(line, "    ")
    return out


def _after(job: "Job") -> list[str]:
    """What comes out after the last stage (``Stage.out``): the bodies, then the surplus."""
    pieces = final_pieces(job)
    if not pieces:
        return []
    out = ["", f"After stage {len(job.stages)}: take out"]
    for p in pieces:
        out += _wrap(f"- {piece_text(p)}", "  ")
    return out


def _wrap(text: str, indent: str) -> list[str]:
    return textwrap.wrap(text, width=96, initial_indent=indent, subsequent_indent=indent + "  ")
