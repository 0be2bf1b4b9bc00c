"""README.txt: what each file in the folder is, and the order to run them in.

The operator at the machine reads this, not the code: the profiles' calibration status
comes first, then the files, then stage by stage the manual steps, the files of each set,
how to load them, and the settings table.
"""

from __future__ import annotations

import textwrap
from typing import TYPE_CHECKING

from . import table
from .files import stem

if TYPE_CHECKING:
    from ..job import Job
    from ..pens import PenSet
    from ..profiles import Machine, Material

DESCRIPTIONS = {
    "svg": "toolpaths, one layer per pen in run order (mm, hairlines)",
    "las": "ULS print-driver pen settings for the SVG of the same set",
    "lbrn2": "LightBurn project: layers in run order with their settings",
    "gcode": "G-code for GRBL (laser mode $32=1)",
    "dxf": "toolpaths, one layer per pen (no settings: see the settings table)",
    "settings.csv": "the settings table of the set",
}
HOW_TO_RUN = {
    "las": "ULS: load {stem}.las in the print driver's settings, then print {stem}.svg at 100 % scale.",
    "svg": "SVG: import {stem}.svg at 1 user unit = 1 mm; run the layers in order, paths in file order.",
    "lbrn2": (
        "LightBurn: open {stem}.lbrn2; keep the layer order (optimisation: by layer, then priority; "
        "no reordering within a layer); frame, then start."
    ),
    "gcode": "G-code: set X0 Y0 at the stack's corner and Z0 with the focus on its top, then send {stem}.gcode.",
    "dxf": "DXF: import {stem}.dxf; give each layer the settings of {stem}.settings.csv; run layers in table order.",
}


def render(
    job: "Job",
    sets: list["PenSet"],
    machine: "Machine",
    material: "Material",
    name: str,
    formats: list[str],
    files: list[str],
) -> bytes:
    """README.txt for a folder holding ``files``, written for ``formats`` under the stem ``name``."""
    out = [f"{job.name}: laser files written by stackcad", ""]
    for kind, profile in (("material", material), ("machine", machine)):
        out.append(f"{kind.capitalize()}: {profile.name} - {profile.description}")
        if not profile.calibrated:
            out += _wrap(f"UNCALIBRATED: {profile.note}", "  ")
    out += ["", "Files"]
    width = max(len(f) for f in files)
    for file_name in files:
        out.append(f"  {file_name.ljust(width)}  {_describe(file_name)}")
    out += ["", "Order of work"]
    for number, stage in enumerate(job.stages, start=1):
        stage_sets = [s for s in sets if s.stage_number == number]
        span = f"sheets {stage.sheets[0]}-{stage.sheets[-1]}" if len(stage.sheets) > 1 else f"sheet {stage.sheets[0]}"
        out += ["", f"Stage {number} of {len(job.stages)} ({span})"]
        if stage.instructions:
            out += _wrap(f"Before: {stage.instructions}", "  ")
        if stage.reason:
            out += _wrap(f"Why a stage: {stage.reason}", "  ")
        if not stage_sets:
            out.append("  Nothing to run in this stage.")
        for s in stage_sets:
            minutes, seconds = divmod(round(s.seconds(machine)), 60)
            out += ["", f"  Set {s.number} of {len(stage_sets)}: files {stem(name, s)}.*  (about {minutes} min {seconds:02d} s)"]
            for step in s.before:
                out += _wrap(step, "    ")
            shown = [f for f in formats if not (f == "svg" and "las" in formats)]
            for f in shown:
                out += _wrap(HOW_TO_RUN[f].format(stem=stem(name, s)), "    ")
            out += [table.text(job, s, machine, indent="    ")]
            for step in s.after:
                out += _wrap(step, "    ")
    notes = [w for s in sets for w in table.warnings(s, machine)] + list(getattr(job, "warnings", []))
    if notes:
        out += ["", "Warnings"]
        for note in notes:
            out += _wrap(f"- {note}", "  ")
    if job.provenance:
        out += ["", "Provenance"]
        out += [f"  {key}: {job.provenance[key]}" for key in sorted(job.provenance)]
    return ("\n".join(out) + "\n").encode("utf-8")


def _describe(file_name: str) -> str:
    if file_name == "job.json":
        return "the job: stack, bodies, regions, stages, ops and pens (stackcad reads it back)"
    if file_name == "README.txt":
        return "this file"
    parts = file_name.split(".")
    where = next((f"stage {p[5:]}" for p in parts if p.startswith("stage")), "")
    which = next((f", set {p[3:]}" for p in parts if p.startswith("set") and p[3:].isdigit()), "")
    kind = "settings.csv" if file_name.endswith(".settings.csv") else parts[-1]
    return f"{where}{which}: {DESCRIPTIONS.get(kind, kind)}"


def _wrap(text: str, indent: str) -> list[str]:
    return textwrap.wrap(text, width=96, initial_indent=indent, subsequent_indent=indent + "  ")
