"""The calibration pattern: the paper's Figure 14 as a stackcad job, with a speed ladder.

The paper finds the fastest speed that still welds at each stacking height with "six
squares with different stacking heights from one to six layers". Here a square ``n``
sheets high is a column of the top ``n`` sheets welded onto a base plate in the sheet
below it, so its weld cuts through ``n`` sheets and the weld depth (30 %) of the base:
the weld at height ``n`` that ``stackcad.machine.speed`` models and a measurement records. The
tallest square sits on the bottom sheet, so a pattern for heights ``1..N`` is a stack of
``N + 1`` sheets. Each height is a row of ``speeds`` such squares (a ladder), whose welds
run at speeds spaced by a ratio ``step`` around the material profile's current
prediction, slowest on the left. The ladder's speeds reach the pens through
``job.extras["speed_overrides"]`` (see stackcad.job.pens), so everything else (base cuts,
releases, pens, sets, files) is the ordinary compiler's and exporter's work, and the job
is checked with the simulator like any other.

Layout (top view, x right, y up): row ``n`` (height ``n``) at ``y = margin + (n-1) *
pitch``; column ``j`` (step ``j``, 1 = slowest) at ``x = margin + (j-1) * pitch``.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Iterable

from .data import CalibrationError, write_template

if TYPE_CHECKING:
    from ..job.job import Job
    from ..job.pens import PenSet
    from ..machine.profiles import Machine, Material
    from ..model.stack import Stack

INSTRUCTIONS = "CALIBRATION.md"
"""File name of the instruction sheet written beside the job's files."""


@dataclass(frozen=True)
class TestSquare:
    """One square of the pattern: a column of ``height`` sheets welded onto a base plate.

    Attributes:
        height: sheets the weld goes through (the column's sheets).
        step: position in its height's ladder, 1 = slowest.
        speed: speed (mm/s) its weld runs at, as the machine can run it.
        predicted: the material profile's weld speed for this height, mm/s.
        name: its body's name, ``h<height>-<step>``.
        center: centre (x, y) of the square, mm.
        base_sheet: the sheet of its base plate (the column is the sheets above, to the top).
        op: id of its weld op in the job.
    """

    height: int
    step: int
    speed: float
    predicted: float
    name: str
    center: tuple[float, float]
    base_sheet: int
    op: int


@dataclass
class CalibrationPattern:
    """The calibration job and what each of its squares tests.

    Attributes:
        stack: the model (``heights + 1`` sheets).
        job: the compiled job, speed ladder included (``job.extras["speed_overrides"]``).
        squares: every test square, row by row (height 1 first), slowest first.
        thickness: sheet thickness, mm.
        material: the profile whose speed model centres the ladders.
        machine: the machine the files are for.
        material_ref, machine_ref: how they were named (for the instructions).
        warnings: things the operator should know before running it.
    """

    stack: "Stack"
    job: "Job"
    squares: tuple[TestSquare, ...]
    thickness: float
    material: "Material"
    machine: "Machine"
    material_ref: str = ""
    machine_ref: str = ""
    warnings: list[str] = field(default_factory=list)

    @property
    def heights(self) -> list[int]:
        """The weld heights tested, 1..N."""
        return sorted({s.height for s in self.squares})

    def squares_at(self, height: int) -> list[TestSquare]:
        """The squares of one height, slowest first."""
        return [s for s in self.squares if s.height == height]

    def ladder(self, height: int) -> list[float]:
        """The speeds (mm/s) tried at ``height``, slowest first."""
        return [s.speed for s in self.squares_at(height)]

    def pen_sets(self) -> list["PenSet"]:
        """The job's pen sets on the pattern's machine and material."""
        from ..job.pens import pen_plan

        return pen_plan(self.job, self.machine, self.material)

    def template(self) -> str:
        """The measurement CSV to fill in: a row per height, with its ladder in the notes."""
        notes = [f"ladder {' '.join(f'{v:g}' for v in self.ladder(n))} mm/s" for n in self.heights]
        return write_template(self.thickness, self.heights, notes)

    def instructions(self, name: str | None = None) -> str:
        """The instruction sheet (Markdown): how to run it, what to look for, how to record it."""
        return instructions(self, name or self.job.name)

    def outputs(self, formats: Iterable[str] | None = None, name: str | None = None) -> dict[str, bytes]:
        """Every file of the pattern's folder, in memory: the job's files (export.outputs),
        the instruction sheet and the measurement template."""
        from ..export import files, outputs

        stem = files.safe_name(name or self.job.name)
        out = outputs(self.job, self.machine, self.material, formats, stem)
        out[INSTRUCTIONS] = self.instructions(stem).encode("utf-8")
        out[measurement_file(stem)] = self.template().encode("utf-8")
        return out

    def save(self, directory: str | Path, formats: Iterable[str] | None = None, name: str | None = None) -> list[Path]:
        """Write the laser files, job.json, README.txt, CALIBRATION.md and the measurement template.

        All at once or nothing (stackcad.export.files.commit). A measurement file already
        in ``directory`` is kept, never overwritten: it may hold your results.

        Returns:
            The paths written.
        """
        from ..export import files

        directory = Path(directory)
        stem = files.safe_name(name or self.job.name)
        out = self.outputs(formats, stem)
        if (directory / measurement_file(stem)).exists():
            del out[measurement_file(stem)]
        return files.commit(directory, out, stem, keep=[measurement_file(stem)])


def measurement_file(stem: str) -> str:
    """Name of the measurement template written beside a pattern's files."""
    return f"{stem}.measurements.csv"


def pattern(
    sheets: int = 6,
    thickness: float | None = None,
    *,
    material: str | Path | None = None,
    machine: str | Path | None = None,
    speeds: int = 5,
    step: float = 1.2,
    scale: float = 1.0,
    square: float = 10.0,
    base: float = 16.0,
    gap: float = 8.0,
    name: str = "calibration",
) -> CalibrationPattern:
    """Build, compile and check the calibration pattern.

    Args:
        sheets: the tallest square, in sheets: heights 1..``sheets`` are tested, on a stack
            of ``sheets + 1`` sheets. Defaults to 6 (the paper's six squares).
        thickness: sheet thickness in mm. Defaults to the material profile's.
        material: material profile name or TOML path whose speed model centres the
            ladders. Defaults to the shipped profile of that thickness, if any, else the
            default profile.
        machine: machine profile name or TOML path. Defaults to the default machine.
        speeds: squares (speeds) per height. Defaults to 5.
        step: ratio between neighbouring speeds of a ladder. Defaults to 1.2.
        scale: moves every ladder's centre: 0.7 tries slower, 1.4 faster. Defaults to 1.
        square: side (mm) of the upper square that is welded. Defaults to 10.
        base: side (mm) of its base plate. Defaults to 16.
        gap: space (mm) between neighbouring base plates. Defaults to 8.
        name: the job's name (file stem). Defaults to "calibration".

    Returns:
        The :class:`CalibrationPattern`; ``.save(directory)`` writes its files.

    Raises:
        CalibrationError: parameters that make no pattern, or a job that does not verify.
        ProfileError: an unknown profile, or a ladder speed above the machine's maximum.
    """
    import build123d as bd

    from ..job.pens import SPEED_OVERRIDES
    from ..machine.profiles import load_machine
    from ..model.stack import Stack

    mat_ref, mat = _material(material, thickness)
    mach_ref = str(machine) if machine is not None else "default"
    mach = load_machine(mach_ref)
    t = float(thickness) if thickness is not None else mat.thickness
    _check(sheets, t, speeds, step, scale, square, base, gap)
    notes: list[str] = []
    if abs(t - mat.thickness) > mat.speed.tolerance * mat.thickness:
        notes.append(
            f"the ladders are centred on {mat.name}'s model, made for {mat.thickness:g} mm sheets, not {t:g} mm: "
            f"expect the welding speeds anywhere in or beyond them (pass a material profile of {t:g} mm)"
        )
    depth = mat.weld_depth  # compile plans with this material's process numbers
    predicted = {n: mat.speed.weld([t] * n, t, depth) for n in range(1, sheets + 1)}
    ladders = {n: _ladder(predicted[n] * scale, speeds, step, mach) for n in predicted}
    resolution = (
        f"in steps of {mach.max_speed / 1000:.3g} mm/s (0.1 % of {mach.max_speed:g} mm/s)"
        if mach.speed_unit == "percent"
        else "to 0.01 mm/s"
    )
    for n, ladder in ladders.items():
        if len(ladder) < speeds:
            notes.append(
                f"height {n}: {mach.name} sets speed {resolution}, so around {predicted[n] * scale:.2f} mm/s it "
                f"can run only {len(ladder)} of the {speeds} speeds asked ({', '.join(f'{v:.2f}' for v in ladder)} "
                f"mm/s): that row has {len(ladder)} square{'s' if len(ladder) > 1 else ''}"
            )
    pitch = base + gap
    columns = max(len(ladder) for ladder in ladders.values())
    size = (2 * gap + (columns - 1) * pitch + base, 2 * gap + (sheets - 1) * pitch + base)
    top = sheets  # the stack's sheets are 0..sheets
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        stack = Stack(sheets + 1, thickness=t, size=size, name=name, process=mat.process)
    notes += [str(w.message) for w in caught]
    fits = int(mat.max_stack_height // t) - 1
    if stack.height_mm > mat.max_stack_height and fits >= 1:
        notes.append(
            f"welds through more than {mat.max_stack_height:g} mm of acrylic bubble (paper): with {t:g} mm sheets, "
            f"heights up to {fits} (sheets={fits}) keep the stack within it"
        )
    layout: list[tuple[int, int, tuple[float, float]]] = []
    for height in range(1, sheets + 1):
        for j in range(1, len(ladders[height]) + 1):
            c = (gap + (j - 1) * pitch + base / 2, gap + (height - 1) * pitch + base / 2)
            label = f"h{height}-{j}"
            stack.extrude(bd.Pos(*c) * bd.Rectangle(square, square), sheets=(top - height + 1, top), name=label)
            stack.extrude(bd.Pos(*c) * bd.Rectangle(base, base), sheets=top - height, name=f"{label}-base")
            layout.append((height, j, c))
    # fewest stages: a square of height h is welded through h sheets, as laid out
    job = stack.compile(material=mat_ref, machine=mach_ref, stages="fewest")
    if abs(job.process.weld_depth - depth) > 1e-12:
        raise CalibrationError(
            f"the job was planned with weld depth {job.process.weld_depth:g}, not the profile's {depth:g}: a stackcad bug"
        )
    squares = []
    overrides: dict[str, float] = {}
    for height, j, c in layout:
        op = _weld_op(job, c, square, top - height + 1, f"h{height}-{j}")
        speed = ladders[height][j - 1]
        overrides[str(op)] = speed
        squares.append(TestSquare(height, j, speed, predicted[height], f"h{height}-{j}", c, top - height, op))
    job.extras[SPEED_OVERRIDES] = overrides
    outcome = job.verify()
    if not outcome.ok:
        raise CalibrationError(f"the calibration job does not verify, which is a stackcad bug: {outcome}")
    result = CalibrationPattern(stack, job, tuple(squares), t, mat, mach, mat_ref, mach_ref, notes)
    result.pen_sets()  # a ladder speed above the machine's maximum fails here, not at save
    return result


def _material(material: str | Path | None, thickness: float | None) -> tuple[str, "Material"]:
    """The material profile (and how to name it to compile): given, or shipped of that thickness."""
    from ..machine.profiles import load_material, materials

    if material is not None:
        return str(material), load_material(material)
    if thickness is not None:
        for shipped in materials():
            m = load_material(shipped)
            if math.isclose(m.thickness, float(thickness)):
                return shipped, m
    return "default", load_material("default")


def _check(sheets, t: float, speeds, step: float, scale: float, square: float, base: float, gap: float) -> None:
    def whole(value, what: str) -> None:
        if isinstance(value, bool) or not isinstance(value, int) or value < 1:
            raise CalibrationError(f"{what} must be a whole number of at least 1, got {value!r}")

    whole(sheets, "sheets (the tallest square, in sheets)")
    whole(speeds, "speeds (squares per height)")
    if not t > 0:
        raise CalibrationError(f"thickness must be positive, got {t:g} mm")
    if speeds > 1 and not step > 1.0:
        raise CalibrationError(f"step is the ratio between neighbouring speeds of a ladder: give one above 1, got {step:g}")
    if not scale > 0:
        raise CalibrationError(f"scale must be positive, got {scale:g}")
    if not square > 0 or base - square < 4.0:
        raise CalibrationError(
            f"the base plate ({base:g} mm) must be at least 4 mm wider than the square ({square:g} mm) welded on it, "
            f"so the releases between the two have room"
        )
    if gap < 2.0:
        raise CalibrationError(f"gap must be at least 2 mm between base plates, got {gap:g}")


def _ladder(centre: float, speeds: int, step: float, machine: "Machine") -> list[float]:
    """Up to ``speeds`` speeds spaced by the ratio ``step`` around ``centre``, slowest first.

    Each is rounded to a speed the machine runs exactly: a 0.1 % step of ``max_speed`` on
    a percent-speed controller (``.las``), 0.01 mm/s otherwise. Speeds that round to the
    same value are kept once, so a coarse controller gives a shorter ladder.
    """
    from ..export.units import effective_speed

    raw = [centre * step ** (j - (speeds - 1) / 2) for j in range(speeds)]
    if machine.speed_unit == "percent":
        runnable = [effective_speed(v, machine.max_speed) for v in raw]
    else:
        runnable = [max(round(v, 2), 0.01) for v in raw]
    return sorted(set(runnable))


def _weld_op(job: "Job", centre: tuple[float, float], square: float, upper: int, label: str) -> int:
    """The id of the one weld the planner laid around the square at ``centre``."""
    half = square / 2 + 1.0  # the weld follows the square's outline, moved by up to half a kerf
    found = [
        op.id
        for op in job.ops
        if op.kind == "weld"
        and op.sheet == upper
        and all(abs(x - centre[0]) <= half and abs(y - centre[1]) <= half for x, y in op.points)
    ]
    if len(found) != 1:
        raise CalibrationError(
            f"the planner laid {len(found)} welds at sheet {upper} around square {label} at "
            f"({centre[0]:.1f}, {centre[1]:.1f}), not one, which is a stackcad bug: the ladder cannot set its speed"
        )
    return found[0]


def instructions(p: CalibrationPattern, stem: str) -> str:
    """The Markdown instruction sheet of pattern ``p`` whose files are named ``stem``."""
    from ..export.table import machine_speed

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


__all__ = ["CalibrationPattern", "INSTRUCTIONS", "TestSquare", "measurement_file", "pattern"]
